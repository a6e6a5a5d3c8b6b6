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
validated when the file is loaded, so a bad override is reported before anything runs. Problems are
``nodes.errors.ConfigError`` lines ``<file>: <field>: <value>: <problem>`` (``nodes.config``).
"""

from __future__ import annotations

import copy
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nodes.config import FieldError, Fields, load_mapping, parse_yaml
from nodes.errors import ConfigError

MAX_SEEDS = 100_000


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
    """``seeds:`` as written (a count N -> 1..N, or a list of distinct integers >= 0); FieldError
    naming ``where`` otherwise."""

    def is_int(v: Any) -> bool:
        return isinstance(v, int) and not isinstance(v, bool)

    if is_int(value):
        if not 1 <= value <= MAX_SEEDS:
            raise FieldError(where, value, f"a count must be 1..{MAX_SEEDS}")
        return list(range(1, value + 1))
    if isinstance(value, list) and value and all(is_int(v) and v >= 0 for v in value):
        if len(set(value)) != len(value):
            raise FieldError(where, value, "seeds repeat")
        return list(value)
    raise FieldError(where, value, "a count (N: seeds 1..N) or a non-empty list of integers >= 0")


KNOWN = ("name", "base", "seed", "seeds", "spacecraft", "settle_h", "baseline", "cases", "description")


def load_sweep(path: str | Path) -> Sweep:
    path = Path(path)
    spec = load_mapping(path, "sweep fields ('base', 'cases', ...)")
    spec.known(KNOWN)
    base_name = spec.get("base", str)
    base_path = (path.parent / base_name).resolve()
    try:
        base = parse_yaml(base_path.read_text(), base_path)
    except OSError as exc:
        spec.fail("base", f"cannot read {base_path}: {exc.strerror}", base_name)
    spec.check("base", base_name, isinstance(base, dict), f"{base_path} is not a scenario mapping")
    seeds = _seeds(spec, base)
    settle = spec.number("settle_h", None)
    if settle is not None:
        spec.check("settle_h", settle, settle >= 0, "must be a number of hours >= 0")
    entries = spec.each("cases")
    spec.check("cases", [], bool(entries), "a non-empty list of {name, set} is required")
    cases = [_case(base, entry) for entry in entries]
    slugs = [c.slug for c in cases]
    for i, case in enumerate(cases):
        if slugs.index(case.slug) != i:
            entries[i].fail("name", f"clashes with another case's directory {case.slug!r}", case.name)
    names = [c.name for c in cases]
    baseline = spec.get("baseline", str, "baseline" if "baseline" in names else names[0])
    spec.check("baseline", baseline, baseline in names, f"no case of that name (cases: {', '.join(names)})")
    spacecraft = spec.get("spacecraft", str, None)
    name = spec.get("name", str, path.stem) or path.stem
    return Sweep(path, name, base_path, base, cases, seeds, spacecraft, settle, baseline)


def _seeds(spec: Fields, base: dict) -> list[int]:
    if "seed" in spec.data and "seeds" in spec.data:
        spec.fail("seed", "give 'seeds' (a count or a list) or 'seed' (one), not both")
    if "seeds" in spec.data:
        return spec.call("seeds", seed_list, spec.data["seeds"], "seeds")
    seed = spec.get("seed", int, base.get("seed", 0))
    return [spec.check("seed", seed, seed >= 0, "must be an integer >= 0")]


def _case(base: dict, entry: Fields) -> Case:
    """One case entry, its merged scenario validated."""
    from nodes.scenario import parse_scenario

    entry.known({"name", "set", "description"})
    name = entry.get("name", str)
    entry.check("name", name, bool(name), "each case needs a non-empty name")
    where = Fields(entry.source, entry.data, f"{entry.where} ({name})")
    overrides = where.get("set", dict, {})
    if "seed" in overrides:
        where.at("set").fail(
            "seed", "cases share the sweep's seeds (set 'seeds' at the top level)", overrides["seed"]
        )
    case = Case(name, overrides)
    try:
        scenario = case_scenario(base, case)
    except KeyError as exc:
        where.fail("set", exc.args[0])
    try:
        parse_scenario(scenario, Path("(merged case scenario)"))
    except ConfigError as exc:
        where.fail("set", str(exc).removeprefix("(merged case scenario): "))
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
