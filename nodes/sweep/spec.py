"""Sweep files: one base scenario, cases overriding its fields, and the seeds every case runs on.

Sweep file (YAML)::

    name: table5_clock                 # optional (default: the file's stem)
    base: ../phase2b_30km_mms1.yaml    # the base scenario, relative to the sweep file
    seeds: 20                          # a count (seeds 1..N) or a list ([1, 2, 7]); default: [seed]
    seed: 1                            # one seed (the older form of ``seeds: [1]``; not with ``seeds``);
                                       # without either, the base scenario's own seed
    spacecraft: mms1                   # whose maxima the summary and bar charts show (default: first)
    settle_h: 1.0                      # analyze --settle-h (default: the scenario's analysis.settle_s)
    baseline: baseline                 # the case the others are compared with (default: the case named
                                       # "baseline", else the first)
    cases:
      - name: baseline                 # unique; the case directory is this name made file-safe
        set: {}                        # dotted path -> value, merged into the base scenario
      - name: "h-2*100"
        set: {uso_clock.case: "h-2*100"}

Every case runs on the same seeds (common random numbers: each seed derives the same random stream per
spacecraft and component in every case, ``nodes/rng.py``, so case differences are not draw differences);
a case may therefore not set ``seed`` itself. A dotted path walks mappings by key and lists by index or,
for lists of mappings with a ``name``, by name (``spacecraft.mms1.burns.0.thrust_n``); missing mapping
levels are created; a mapping value merges into a mapping target. Every merged case scenario is
validated when the file is loaded, so a bad override is reported before anything runs.
"""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from nodes.errors import UserError

MAX_SEEDS = 100_000


class SweepError(UserError):
    """A bad sweep file: the message names the file, the field and the problem."""


@dataclass(frozen=True)
class Case:
    name: str
    overrides: dict[str, Any]

    @property
    def slug(self) -> str:
        return re.sub(r"[^A-Za-z0-9_-]", "_", self.name)


@dataclass
class Sweep:
    path: Path
    name: str
    base_path: Path
    base: dict[str, Any]
    cases: list[Case]
    seeds: list[int]
    spacecraft: str | None = None
    settle_h: float | None = None  # None: each case scenario's analysis.settle_s
    baseline: str | None = None  # case name

    def scenario(self, case: Case) -> dict[str, Any]:
        return case_scenario(self.base, case)


def seed_list(value: Any, where: str) -> list[int]:
    """``seeds:`` as written (a count N -> 1..N, or a list of distinct integers >= 0); ValueError
    naming ``where`` otherwise."""

    def is_int(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    if is_int(value):
        if not 1 <= value <= MAX_SEEDS:
            raise ValueError(f"{where}: {value!r}: a count must be 1..{MAX_SEEDS}")
        return list(range(1, value + 1))
    if isinstance(value, list) and value and all(is_int(v) and v >= 0 for v in value):
        if len(set(value)) != len(value):
            raise ValueError(f"{where}: {value!r}: seeds repeat")
        return list(value)
    raise ValueError(f"{where}: {value!r}: a count (N: seeds 1..N) or a non-empty list of integers >= 0")


def load_sweep(path: str | Path) -> Sweep:
    path = Path(path)

    def fail(where: str, problem: str) -> SweepError:
        return SweepError(f"{path}: {where}: {problem}")

    try:
        spec = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise SweepError(f"{path}: cannot read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise SweepError(f"{path}: malformed YAML: {exc}") from None
    if not isinstance(spec, dict):
        raise fail("(top level)", "expected a mapping with 'base' and 'cases'")
    known = ("name", "base", "seed", "seeds", "spacecraft", "settle_h", "baseline", "cases", "description")
    unknown = set(spec) - set(known)
    if unknown:
        raise fail(sorted(unknown)[0], f"unknown field (known: {', '.join(known)})")
    if not isinstance(spec.get("base"), str):
        raise fail("base", "required: the base scenario's path, relative to the sweep file")
    base_path = (path.parent / spec["base"]).resolve()
    try:
        base = yaml.safe_load(base_path.read_text())
    except OSError as exc:
        raise fail("base", f"{spec['base']!r}: cannot read {base_path}: {exc.strerror}") from None
    if not isinstance(base, dict):
        raise fail("base", f"{base_path} is not a scenario mapping")
    seeds = _seeds(spec, base, fail)
    settle = spec.get("settle_h")
    if settle is not None and (
        isinstance(settle, bool) or not isinstance(settle, int | float) or not settle >= 0
    ):
        raise fail("settle_h", f"{settle!r}: must be a number of hours >= 0")
    cases_spec = spec.get("cases")
    if not isinstance(cases_spec, list) or not cases_spec:
        raise fail("cases", "required: a non-empty list of {name, set}")
    cases = [_case(base, entry, i, fail) for i, entry in enumerate(cases_spec)]
    slugs = [c.slug for c in cases]
    for i, case in enumerate(cases):
        if slugs.index(case.slug) != i:
            raise fail(
                f"cases[{i}].name", f"{case.name!r} clashes with another case's directory {case.slug!r}"
            )
    names = [c.name for c in cases]
    baseline = spec.get("baseline", "baseline" if "baseline" in names else names[0])
    if baseline not in names:
        raise fail("baseline", f"{baseline!r}: no case of that name (cases: {', '.join(names)})")
    spacecraft = spec.get("spacecraft")
    if spacecraft is not None and not isinstance(spacecraft, str):
        raise fail("spacecraft", f"{spacecraft!r}: a spacecraft name")
    name = spec.get("name") or path.stem
    settle = None if settle is None else float(settle)
    return Sweep(path, str(name), base_path, base, cases, seeds, spacecraft, settle, baseline)


def _seeds(spec: dict, base: dict, fail) -> list[int]:
    if "seed" in spec and "seeds" in spec:
        raise fail("seed", "give 'seeds' (a count or a list) or 'seed' (one), not both")
    if "seeds" in spec:
        try:
            return seed_list(spec["seeds"], "seeds")
        except ValueError as exc:
            raise fail(*str(exc).split(": ", 1)) from None
    seed = spec.get("seed", base.get("seed", 0))
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise fail("seed", f"{seed!r}: must be an integer >= 0")
    return [seed]


def _case(base: dict, entry: Any, i: int, fail) -> Case:
    """One case entry, its merged scenario validated."""
    from nodes.scenario import parse_scenario

    if not isinstance(entry, dict) or not isinstance(entry.get("name"), str) or not entry["name"]:
        raise fail(f"cases[{i}]", "each case needs a non-empty 'name'")
    where = f"cases[{i}] ({entry['name']})"
    overrides = entry.get("set") or {}
    if not isinstance(overrides, dict) or set(entry) - {"name", "set", "description"}:
        raise fail(where, "a case holds 'name', 'set' (a mapping) and 'description'")
    if "seed" in overrides:
        raise fail(f"{where}.set.seed", "cases share the sweep's seeds (set 'seeds' at the top level)")
    case = Case(entry["name"], overrides)
    try:
        scenario = case_scenario(base, case)
    except KeyError as exc:
        raise fail(f"{where}.set", exc.args[0]) from None
    try:
        parse_scenario(scenario, Path("(merged case scenario)"))
    except UserError as exc:
        raise fail(f"{where}.set", str(exc).removeprefix("(merged case scenario): ")) from None
    return case


def set_path(mapping: dict[str, Any], dotted: str, value: Any) -> None:
    """Set ``dotted`` (see the module docstring) in ``mapping`` in place; KeyError naming the problem."""
    parts = dotted.split(".")
    node: Any = mapping
    for k, part in enumerate(parts):
        last = k == len(parts) - 1
        where = ".".join(parts[: k + 1])
        if isinstance(node, list):
            index = _list_index(node, part, where)
            if last:
                node[index] = _merged(node[index], value)
            node = node[index]
        elif isinstance(node, dict):
            if last:
                node[part] = _merged(node.get(part), value)
            else:
                node = node.setdefault(part, {})
        else:
            raise KeyError(
                f"{dotted}: {'.'.join(parts[:k])} is a {type(node).__name__}, not a mapping or list"
            )


def _list_index(items: list, part: str, where: str) -> int:
    if re.fullmatch(r"\d+", part):
        if int(part) >= len(items):
            raise KeyError(f"{where}: index {part} is beyond the list's {len(items)} entries")
        return int(part)
    for i, item in enumerate(items):
        if isinstance(item, dict) and item.get("name") == part:
            return i
    raise KeyError(f"{where}: no list entry named {part!r}")


def _merged(old: Any, new: Any) -> Any:
    if isinstance(old, Mapping) and isinstance(new, Mapping):
        out = dict(old)
        for key, value in new.items():
            out[key] = _merged(out.get(key), value)
        return out
    return copy.deepcopy(new)


def case_scenario(base: dict[str, Any], case: Case) -> dict[str, Any]:
    """The base scenario with the case's overrides applied (and a case-specific name)."""
    out = copy.deepcopy(base)
    for dotted, value in case.overrides.items():
        set_path(out, str(dotted), value)
    out["name"] = f"{base.get('name', 'case')}-{case.slug}"
    return out
