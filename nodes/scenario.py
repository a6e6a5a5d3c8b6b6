"""Scenario files: one YAML file describes a whole run. Validated completely before anything starts.

Schema (SI units, the unit in each field's name; angles in degrees where the name says ``_deg``)::

    name: phase2b_30km_mms1          # required, [A-Za-z0-9_-]
    description: free text
    epoch: "2017-05-15T00:00:00"     # required, GPS time scale
    duration_s: 518400               # required, > 0
    seed: 1                          # scenario seed of every random stream (default 0)
    truth:
      output_step_s: 10              # truth/odom cadence; 1, 2, 5 or 10 s (divides the 10-s GN&C marks)
      force_model: {...}             # nodes.astro.forces.ForceModelConfig fields; default: Table 1 truth
    onboard:
      force_model: {...}             # default: Table 1 GEONS column
      spacecraft: {srp_area_m2: 2.02}  # the filter's spacecraft model (other fields from the truth's)
    gps: {...}                       # GPS constellation (nodes.roles.navigator)
    receiver: {...}                  # Navigator receiver (nodes.roles.navigator)
    uso_clock: {...}                 # USO truth clock (nodes.roles.truth_world.uso_clock.UsoClockParams)
    accelerometer: {...}             # thrust-acceleration knowledge errors (nodes.roles.gnc_averager)
    geons: {...}                     # the onboard filter (nodes.roles.geons.config.GeonsConfig)
    analysis:
      settle_s: 31919                # estimates before this (the filter's initial convergence) are left
                                     # out of verdicts, maxima and consistency (default 0)
    spacecraft:                      # required, 1..4 of mms1..mms4
      - name: mms1
        initial:                     # exactly one of:
          keplerian: {a_m, e, i_deg, raan_deg, argp_deg, nu_deg}   # osculating, EME2000
          cartesian: {r_m: [x, y, z], v_m_per_s: [vx, vy, vz]}      # EME2000
        properties: {mass_kg, cd, drag_area_m2, cr, srp_area_m2}   # default: Table 1 truth
        burns:
          - {start_s, duration_s, thrust_n, isp_s, frame: vnb|inertial, direction: [.., .., ..],
             kind: formation_maintenance|apogee_raising, label: M1}
        uso_clock: {...}             # any model section again: overrides the scenario-wide one

Every problem is reported as ``<file>: <field>: <problem>`` (:class:`ScenarioError`).
"""

from __future__ import annotations

import copy
import importlib
import itertools
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from nodes.errors import UserError

SPACECRAFT_NAMES = ("mms1", "mms2", "mms3", "mms4")
# Model sections and the constructor that validates each one (a mapping -> parameters object).
MODEL_SECTIONS: dict[str, str] = {
    "uso_clock": "nodes.roles.truth_world.uso_clock:UsoClockParams.from_mapping",
    "geons": "nodes.roles.geons.config:GeonsConfig.from_dict",
    "gps": "nodes.roles.navigator.constellation:gps_options",
    "receiver": "nodes.roles.navigator.receiver:ReceiverConfig.from_mapping",
    "accelerometer": "nodes.roles.gnc_averager.accelerometer:AccelerometerParams.from_mapping",
}
TOP_LEVEL = {
    "name",
    "description",
    "epoch",
    "duration_s",
    "seed",
    "truth",
    "onboard",
    "spacecraft",
    "analysis",
    *MODEL_SECTIONS,
}
TRUTH_STEPS = (1.0, 2.0, 5.0, 10.0)


class _ScenarioLoader(yaml.SafeLoader):
    """Safe YAML, plus: floats like ``1e-14`` or ``5.184e5`` (YAML 1.1 wants a dot and a signed
    exponent), and a repeated key is an error instead of the last one silently winning."""

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep)


_ScenarioLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


class ScenarioError(UserError):
    """A scenario file problem, naming the file and the field."""


@dataclass(frozen=True)
class SpacecraftConfig:
    name: str
    initial_state: np.ndarray  # (6,) EME2000 position (m) and velocity (m/s) at the epoch
    properties: Any  # nodes.astro.spacecraft.SpacecraftProperties (truth)
    onboard_properties: Any  # the filter's SpacecraftProperties
    burns: tuple  # nodes.astro.maneuvers.FiniteBurn, by start time
    burn_labels: tuple[str, ...]
    sections: Mapping[str, Mapping[str, Any]]  # model sections, scenario-wide merged with overrides


@dataclass(frozen=True)
class Scenario:
    name: str
    path: Path
    epoch: Any  # nodes.astro.time.Epoch
    duration_s: float
    seed: int
    truth_output_step_s: float
    truth_force_model: Any  # nodes.astro.forces.ForceModelConfig
    onboard_force_model: Any
    spacecraft: tuple[SpacecraftConfig, ...]
    mapping: Mapping[str, Any] = field(repr=False)  # the file's content as loaded (for records and sweeps)
    settle_s: float = 0.0  # analysis.settle_s: the judged window starts here (model s)

    def spacecraft_named(self, name: str) -> SpacecraftConfig:
        for sc in self.spacecraft:
            if sc.name == name:
                return sc
        raise ScenarioError(f"{self.path}: spacecraft: no spacecraft named {name!r} (have {self.names})")

    @property
    def names(self) -> list[str]:
        return [sc.name for sc in self.spacecraft]

    def model_params(self, spacecraft: str, section: str) -> Any:
        """The validated parameters object of a model section for one spacecraft."""
        return _construct(section, self.spacecraft_named(spacecraft).sections.get(section, {}))

    def to_yaml(self) -> str:
        return yaml.safe_dump(_plain(self.mapping), sort_keys=False)


def load_scenario(path: str | Path, overrides: Mapping[str, Any] | None = None) -> Scenario:
    """Read, merge ``overrides`` (a nested mapping) into, and validate a scenario file."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ScenarioError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        mapping = yaml.load(text, Loader=_ScenarioLoader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise ScenarioError(f"{path}: malformed YAML: {where}{getattr(exc, 'problem', exc)}") from None
    if not isinstance(mapping, dict):
        raise ScenarioError(f"{path}: expected a mapping of scenario fields at the top level")
    if overrides:
        mapping = deep_merge(mapping, overrides)
    return parse_scenario(mapping, path)


def deep_merge(base: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """``base`` with ``overrides`` merged in (mappings merge recursively, anything else replaces)."""
    out = copy.deepcopy(dict(base))
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def parse_scenario(mapping: Mapping[str, Any], path: Path) -> Scenario:
    f = _Fields(path)
    f.known(mapping, TOP_LEVEL, "")
    name = f.get(mapping, "name", str, required=True)
    if not re.fullmatch(r"[A-Za-z0-9_-]+", name):
        f.fail("name", f"{name!r} may only hold letters, digits, '_' and '-'")
    from nodes.astro.time import Epoch

    epoch_text = f.get(mapping, "epoch", str, required=True)
    epoch = f.call("epoch", lambda: Epoch.from_iso(epoch_text, "GPS"))
    duration = f.number(mapping, "duration_s", required=True)
    if duration <= 0:
        f.fail("duration_s", f"{duration!r}: must be > 0")
    seed = f.get(mapping, "seed", int, default=0)
    truth = f.get(mapping, "truth", dict, default={})
    f.known(truth, {"output_step_s", "force_model"}, "truth")
    step = f.number(truth, "output_step_s", default=10.0, where="truth.")
    if step not in TRUTH_STEPS:
        f.fail(
            "truth.output_step_s",
            f"{step!r}: must be one of {TRUTH_STEPS} (it must divide the 10-s GN&C marks)",
        )
    analysis = f.get(mapping, "analysis", dict, default={})
    f.known(analysis, {"settle_s"}, "analysis")
    settle = f.number(analysis, "settle_s", default=0.0, where="analysis.")
    if not 0.0 <= settle < duration:
        f.fail("analysis.settle_s", f"{settle!r}: must be >= 0 and below duration_s ({duration!r})")
    onboard = f.get(mapping, "onboard", dict, default={})
    f.known(onboard, {"force_model", "spacecraft"}, "onboard")
    from nodes.astro import forces

    truth_fm = _force_model(f, truth, forces.truth_default(), "truth.force_model")
    onboard_fm = _force_model(f, onboard, forces.onboard_default(), "onboard.force_model")
    global_sections = {s: f.get(mapping, s, dict, default={}) for s in MODEL_SECTIONS}
    entries = f.get(mapping, "spacecraft", list, required=True)
    if not 1 <= len(entries) <= len(SPACECRAFT_NAMES):
        f.fail("spacecraft", f"{len(entries)} entries: need 1 to {len(SPACECRAFT_NAMES)}")
    spacecraft = tuple(
        _spacecraft(f, e, i, global_sections, onboard.get("spacecraft", {}), duration)
        for i, e in enumerate(entries)
    )
    names = [sc.name for sc in spacecraft]
    if len(set(names)) != len(names):
        f.fail("spacecraft", f"names {names}: each spacecraft may appear once")
    for section, params in global_sections.items():  # as written first, so errors name the right section
        f.call(section, _construct, section, params)
    for sc in spacecraft:  # every model section must build, for every spacecraft, before anything starts
        for section, params in sc.sections.items():
            if MODEL_SECTIONS[section]:
                f.call(f"spacecraft[{sc.name}].{section}", _construct, section, params)
    return Scenario(
        name, path, epoch, duration, seed, step, truth_fm, onboard_fm, spacecraft, dict(mapping), settle
    )


def _force_model(f: _Fields, section: Mapping, default: Any, where: str) -> Any:
    values = f.get(section, "force_model", dict, default={}, where=where.rsplit(".", 1)[0] + ".")
    known = {fl.name for fl in fields(default)}
    f.known(values, known, where)
    if "third_bodies" in values:
        bodies = values["third_bodies"]
        if bodies is not None and not isinstance(bodies, list):
            f.fail(f"{where}.third_bodies", f"{bodies!r}: expected a list, e.g. [sun, moon]")
        values = {**values, "third_bodies": tuple(bodies or ())}
    return f.call(where, lambda: default.with_(**values))


def _spacecraft(f: _Fields, entry: Any, i: int, global_sections: dict, onboard_sc: Mapping, duration: float):
    where = f"spacecraft[{i}]"
    if not isinstance(entry, dict):
        f.fail(where, "expected a mapping with name, initial, properties, burns")
    f.known(entry, {"name", "initial", "properties", "burns", *MODEL_SECTIONS}, where)
    name = f.get(entry, "name", str, required=True, where=where + ".")
    if name not in SPACECRAFT_NAMES:
        f.fail(f"{where}.name", f"{name!r}: unknown spacecraft, expected one of {SPACECRAFT_NAMES}")
    where = f"spacecraft[{name}]"
    from nodes.astro.spacecraft import SpacecraftProperties

    props_map = f.get(entry, "properties", dict, default={}, where=where + ".")
    f.known(props_map, {fl.name for fl in fields(SpacecraftProperties)}, f"{where}.properties")
    for key in props_map:
        f.number(props_map, key, where=f"{where}.properties.")
    props = f.call(f"{where}.properties", lambda: SpacecraftProperties(**props_map))
    f.known(onboard_sc, {fl.name for fl in fields(SpacecraftProperties)}, "onboard.spacecraft")
    for key in onboard_sc:
        f.number(onboard_sc, key, where="onboard.spacecraft.")
    onboard_props = f.call(
        "onboard.spacecraft", lambda: SpacecraftProperties(**{**props.__dict__, **onboard_sc})
    )
    state = _initial_state(
        f, f.get(entry, "initial", dict, required=True, where=where + "."), f"{where}.initial"
    )
    burns, labels = _burns(f, f.get(entry, "burns", list, default=[], where=where + "."), where, duration)
    sections = {
        s: deep_merge(global_sections[s], f.get(entry, s, dict, default={}, where=where + "."))
        for s in MODEL_SECTIONS
    }
    return SpacecraftConfig(name, state, props, onboard_props, burns, labels, sections)


def _initial_state(f: _Fields, initial: Mapping, where: str) -> np.ndarray:
    f.known(initial, {"keplerian", "cartesian"}, where)
    if len(initial) != 1:
        f.fail(where, "give exactly one of 'keplerian' or 'cartesian'")
    if "cartesian" in initial:
        c = f.get(initial, "cartesian", dict, where=where + ".")
        f.known(c, {"r_m", "v_m_per_s"}, f"{where}.cartesian")
        r = f.vector(c, "r_m", f"{where}.cartesian.")
        v = f.vector(c, "v_m_per_s", f"{where}.cartesian.")
        return np.concatenate([r, v])
    k = f.get(initial, "keplerian", dict, where=where + ".")
    keys = ("a_m", "e", "i_deg", "raan_deg", "argp_deg", "nu_deg")
    f.known(k, set(keys), f"{where}.keplerian")
    a, e, *angles = (f.number(k, key, required=True, where=f"{where}.keplerian.") for key in keys)
    if not (a > 6.4e6 and 0 <= e < 1 and a * (1 - e) > 6.4e6):
        f.fail(
            f"{where}.keplerian",
            f"a_m={a!r}, e={e!r}: need an ellipse with perigee above the Earth (a_m in metres)",
        )
    from nodes.astro.elements import keplerian_to_cartesian

    r, v = keplerian_to_cartesian(a, e, *np.radians(angles))
    return np.concatenate([r, v])


def _burns(f: _Fields, entries: list, where: str, duration: float) -> tuple[tuple, tuple[str, ...]]:
    from nodes.astro.maneuvers import FiniteBurn

    burns = []
    keys = {"start_s", "duration_s", "thrust_n", "isp_s", "frame", "direction", "kind", "label"}
    for j, b in enumerate(entries):
        w = f"{where}.burns[{j}]"
        if not isinstance(b, dict):
            f.fail(w, "expected a mapping")
        f.known(b, keys, w)
        values = {
            k: f.number(b, k, required=True, where=w + ".")
            for k in ("start_s", "duration_s", "thrust_n", "isp_s")
        }
        if not 0 <= values["start_s"] <= duration:
            f.fail(f"{w}.start_s", f"{values['start_s']!r}: outside the run [0, {duration}]")
        direction = f.vector(b, "direction", w + ".") if "direction" in b else np.array([1.0, 0.0, 0.0])
        if not np.linalg.norm(direction) > 0:
            f.fail(f"{w}.direction", f"{b['direction']!r}: a zero vector has no direction")
        burn = f.call(
            w,
            FiniteBurn,
            direction=direction / np.linalg.norm(direction),
            frame=b.get("frame", "vnb"),
            kind=b.get("kind", "formation_maintenance"),
            **values,
        )
        burns.append((burn, str(b.get("label", ""))))
    burns.sort(key=lambda p: p[0].start_s)
    for (b1, _), (b2, _) in itertools.pairwise(burns):
        if b2.start_s < b1.end_s:
            f.fail(f"{where}.burns", f"burns starting at {b1.start_s} s and {b2.start_s} s overlap")
    labels = tuple(label or f"M{k + 1}" for k, (_, label) in enumerate(burns))
    return tuple(b for b, _ in burns), labels


def _construct(section: str, params: Mapping[str, Any]) -> Any:
    target = MODEL_SECTIONS[section]
    if not target:
        return dict(params)
    module, _, attr = target.partition(":")
    obj: Any = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj(dict(params))


def _plain(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


class _Fields:
    """Typed access to scenario fields with errors naming the file and the field."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def fail(self, where: str, problem: str) -> None:
        raise ScenarioError(f"{self.path}: {where}: {problem}")

    def call(self, where: str, fn, *args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except (ValueError, TypeError) as exc:
            self.fail(where, str(exc))

    def known(self, mapping: Mapping, allowed: set[str], where: str) -> None:
        unknown = sorted(set(mapping) - set(allowed))
        if unknown:
            self.fail(where or "top level", f"unknown field(s) {unknown}; allowed: {sorted(allowed)}")

    def get(
        self,
        mapping: Mapping,
        key: str,
        kind: type,
        required: bool = False,
        default: Any = None,
        where: str = "",
    ):
        if key not in mapping or mapping[key] is None:
            if required:
                self.fail(where + key, "missing (required)")
            return copy.deepcopy(default)
        value = mapping[key]
        if (kind is int and isinstance(value, bool)) or not isinstance(value, kind):
            self.fail(where + key, f"{value!r}: expected {kind.__name__}")
        return value

    def number(
        self,
        mapping: Mapping,
        key: str,
        required: bool = False,
        default: float | None = None,
        where: str = "",
    ):
        if key not in mapping:
            if required:
                self.fail(where + key, "missing (required)")
            return default
        value = mapping[key]
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
            unit = key.rsplit("_", 1)[-1] if "_" in key else ""
            hint = (
                f" (a plain number, in the unit the name gives: '{unit}')" if isinstance(value, str) else ""
            )
            self.fail(where + key, f"{value!r}: expected a finite number{hint}")
        return float(value)

    def vector(self, mapping: Mapping, key: str, where: str) -> np.ndarray:
        value = mapping.get(key)
        if not (
            isinstance(value, list)
            and len(value) == 3
            and all(isinstance(x, int | float) and not isinstance(x, bool) for x in value)
        ):
            self.fail(where + key, f"{value!r}: expected a list of 3 numbers")
        return np.array(value, dtype=float)
