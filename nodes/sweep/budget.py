"""Error budgets: what each error source contributes to each requirement, by switching sources.

A budget is a sweep of one scenario whose cases switch the error sources (``SOURCES``) on and off, on
the same seeds: every source draws from its own random stream (``nodes/rng.py``), so switching one off
leaves every other source's draws as they were and the cases differ only by the switched source
(``tests/sweep/test_budget_switches.py`` holds the models to it). The cases:

- ``all``: the scenario as it is, every source on;
- ``none``: every source off, the floor (what no listed source covers: RK4 integration error, the
  averages' 10-s piecewise-constant thrust, the filter's own transients);
- ``only:<source>`` (method ``alone``): the floor plus that one source;
- ``without:<source>`` (method ``off``): everything but that source.

Each task is analysed as ``navloop analyze`` does, and each requirement's quantity is read per spacecraft
or pair (``QUANTITIES``) and over the seeds as the RMS. For a quantity with value ``A`` (all on), ``F``
(floor), ``a_k`` (only source k) and ``o_k`` (without k), the contributions are

    on alone  c_k = sqrt(a_k^2 - F^2)      without  d_k = sqrt(A^2 - o_k^2)

(signed: a negative radicand gives a negative contribution, a source that made the quantity smaller),
and the budget adds them as independent errors add, in RSS: ``sqrt(F^2 + sum c_k^2)`` (and the same with
``d_k``) against ``A``. For errors that enter linearly and are uncorrelated the three agree; the
difference shown measures how far the worst-case quantities are from that (a maximum over time is not
additive, sources can partly cancel, the filter's editing is nonlinear). The driver of a quantity is the
source with the largest contribution.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from nodes.errors import UserError
from nodes.sweep.spec import Case, Sweep

METHODS = ("alone", "off", "both")
ALL, NONE = "all", "none"


@dataclass(frozen=True)
class Source:
    name: str
    label: str
    # the scenario mapping and its parsed Scenario -> dotted overrides (nodes/sweep/spec.py) switching it off
    off: Callable[[Mapping[str, Any], Any], dict[str, Any]]


def _sections(mapping: Mapping[str, Any], section: str, values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` set in a model section scenario-wide and in every spacecraft's own override of it (so
    a per-spacecraft setting cannot switch the source back on)."""
    out = {f"{section}.{k}": v for k, v in values.items()}
    for sc in mapping.get("spacecraft", []):
        if isinstance(sc, Mapping) and section in sc:
            out |= {f"spacecraft.{sc['name']}.{section}.{k}": v for k, v in values.items()}
    return out


def _onboard_as_truth(*names: str) -> Callable[[Mapping[str, Any], Any], dict[str, Any]]:
    """The onboard force model's fields ``names`` set to the truth's."""

    def off(mapping: Mapping[str, Any], scenario) -> dict[str, Any]:
        truth = scenario.truth_force_model
        return {f"onboard.force_model.{n}": _plain(getattr(truth, n)) for n in names}

    return off


def _srp_area_off(mapping: Mapping[str, Any], scenario) -> dict[str, Any]:
    """The filter's SRP area and coefficient set to the truth spacecraft's (one value for all: the
    onboard spacecraft model is scenario-wide), and its SRP and shadow switches to the truth model's."""
    out = _onboard_as_truth("srp", "shadow")(mapping, scenario)
    for field in ("srp_area_m2", "cr"):
        values = {getattr(sc.properties, field) for sc in scenario.spacecraft}
        if len(values) > 1:
            raise UserError(
                f"{scenario.path}: spacecraft properties {field}: {sorted(values)}: the budget's SRP switch "
                "needs one truth value for all spacecraft (the onboard spacecraft model is scenario-wide)"
            )
        out[f"onboard.spacecraft.{field}"] = values.pop()
    return out


def _accelerometer_off(mapping: Mapping[str, Any], scenario) -> dict[str, Any]:
    from dataclasses import asdict

    from nodes.roles.gnc_averager.accelerometer import AccelerometerParams

    zero, default = asdict(AccelerometerParams.zero()), asdict(AccelerometerParams())
    return _sections(mapping, "accelerometer", {k: v for k, v in zero.items() if v != default[k]})


USO_NOISE_FIELDS = ("h0", "h_minus2", "q3", "b1", "b3")  # eqs. 1-8: noise, aging and umbra-event terms

SOURCES: tuple[Source, ...] = (
    Source("noise", "measurement noise", lambda m, s: _sections(m, "receiver", {"noise": False})),
    Source(
        "gps_ephemeris",
        "GPS broadcast ephemeris and clock errors",
        lambda m, s: _sections(m, "gps", {"amplitude_m": 0.0}),
    ),
    Source("ionosphere", "ionosphere", lambda m, s: _sections(m, "receiver", {"ionosphere": False})),
    Source(
        "uso_clock",
        "USO clock noise, aging and umbra events",
        lambda m, s: _sections(m, "uso_clock", dict.fromkeys(USO_NOISE_FIELDS, 0.0)),
    ),
    Source("accelerometer", "accelerometer knowledge errors", _accelerometer_off),
    Source(
        "gravity",
        "onboard gravity field (8x8 vs truth)",
        _onboard_as_truth("gravity_degree", "gravity_order", "gravity_model"),
    ),
    Source("drag", "onboard drag (Harris-Priester vs truth)", _onboard_as_truth("drag")),
    Source(
        "sun_moon",
        "onboard Sun/Moon ephemeris (vs JPL DE421)",
        _onboard_as_truth("third_bodies", "ephemeris"),
    ),
    Source("srp_area", "onboard SRP area and model", _srp_area_off),
    Source("initial", "initial errors", lambda m, s: _sections(m, "geons", {"initial_errors": False})),
)
SOURCE_NAMES = tuple(s.name for s in SOURCES)


def _plain(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def select_sources(names: Sequence[str] | None) -> tuple[Source, ...]:
    if not names:
        return SOURCES
    unknown = [n for n in names if n not in SOURCE_NAMES]
    if unknown:
        raise UserError(f"--sources {','.join(unknown)}: unknown (known: {', '.join(SOURCE_NAMES)})")
    return tuple(s for s in SOURCES if s.name in names)


def switch_overrides(mapping: Mapping[str, Any], scenario, sources: Sequence[Source]) -> dict[str, dict]:
    """Source name -> the dotted overrides that switch it off in this scenario."""
    return {s.name: s.off(mapping, scenario) for s in sources}


def _union(parts: Sequence[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for part in parts:
        clash = set(out) & set(part)
        if clash:
            raise ValueError(f"budget switches overlap on {sorted(clash)}")
        out |= part
    return out


def budget_cases(offs: Mapping[str, dict[str, Any]], method: str) -> list[Case]:
    """The cases of a budget (module docstring) from each source's switch-off overrides."""
    if method not in METHODS:
        raise UserError(f"--method {method!r}: one of {', '.join(METHODS)}")
    cases = [Case(ALL, {}), Case(NONE, _union(list(offs.values())))]
    if method in ("alone", "both"):
        cases += [Case(f"only:{k}", _union([v for j, v in offs.items() if j != k])) for k in offs]
    if method in ("off", "both"):
        cases += [Case(f"without:{k}", dict(v)) for k, v in offs.items()]
    return cases


def _models(scenario) -> tuple:
    """What the switches can change in a parsed scenario: the onboard models and every model section."""
    from nodes.scenario import MODEL_SECTIONS

    per_sc = [
        (sc.onboard_properties, *(scenario.model_params(sc.name, s) for s in MODEL_SECTIONS))
        for sc in scenario.spacecraft
    ]
    return scenario.onboard_force_model, per_sc


@dataclass(frozen=True)
class Plan:
    sweep: Sweep
    sources: tuple[Source, ...]  # those present in the scenario
    absent: tuple[Source, ...]  # switched off already (their switch changes nothing): not run


def budget_plan(
    path: Path,
    seeds: Sequence[int] | None,
    settle_h: float | None,
    sources: Sequence[Source],
    method: str,
) -> Plan:
    """The budget of scenario ``path`` as a sweep, every case validated before anything runs."""
    from nodes.config import load_mapping
    from nodes.scenario import parse_scenario
    from nodes.sweep.spec import case_scenario

    path = Path(path)
    mapping = dict(load_mapping(path, "scenario fields").data)
    scenario = parse_scenario(mapping, path)
    offs = switch_overrides(mapping, scenario, sources)
    present, absent = [], []
    for source in sources:
        switched = parse_scenario(case_scenario(mapping, Case(source.name, offs[source.name])), path)
        (present if _models(switched) != _models(scenario) else absent).append(source)
    cases = budget_cases({s.name: offs[s.name] for s in present}, method)
    for case in cases:
        parse_scenario(case_scenario(mapping, case), Path(f"{path} (budget case {case.name})"))
    if settle_h is None:
        settle_h = float(mapping.get("analysis", {}).get("settle_s", 0.0)) / 3600.0
    sweep = Sweep(
        path, f"{scenario.name}-budget", path.resolve(), mapping, cases,
        list(seeds or [scenario.seed]), None, settle_h, ALL,
    )  # fmt: skip
    return Plan(sweep, tuple(present), tuple(absent))


# ---- quantities of one report -----------------------------------------------------------------------
@dataclass(frozen=True)
class Quantity:
    id: str  # the requirement verdict's id ("position": no requirement, shown for orientation)
    label: str
    unit: str
    scale: float  # report.json value x scale = value in ``unit``
    threshold: float | None  # in ``unit``


QUANTITIES = (
    Quantity("clock_bias", "max clock bias error", "µs", 1e6, 325.0),
    Quantity("mean_sma", "max mean SMA error above 3 Re (definitive)", "m", 1.0, 100.0),
    Quantity("relative_position", "worst relative position error / threshold", "× threshold", 1.0, 1.0),
    Quantity("relative_prediction", "max relative predicted error growth", "m/day", 1.0, 200.0),
    Quantity("position", "max RSS position error (no requirement)", "m", 1.0, None),
)
WORST = "worst"  # the "where" of the verdict's own value: the worst over spacecraft or pairs


def _value(entry: Any, *keys: str) -> float | None:
    for k in keys:
        entry = entry.get(k) if isinstance(entry, Mapping) else None
    return None if entry is None else float(entry)


def report_quantities(report: Mapping[str, Any]) -> dict[str, dict[str, float | None]]:
    """Quantity id -> where (spacecraft, pair, or ``WORST``) -> value in the quantity's unit."""
    scale = {q.id: q.scale for q in QUANTITIES}
    sc = report["spacecraft"]
    per: dict[str, dict[str, float | None]] = {
        "clock_bias": {n: _value(s, "max", "clock_bias_s", "value") for n, s in sc.items()},
        "mean_sma": {n: _value(s, "max", "mean_sma_above_3re_m", "value") for n, s in sc.items()},
        "position": {n: _value(s, "max", "pos_rss_m", "value") for n, s in sc.items()},
        "relative_position": {p: _value(e, "worst_ratio") for p, e in report["pairs"].items()},
        "relative_prediction": {},
    }
    for p in report["predictions"]:
        old = per["relative_prediction"].get(p["pair"])
        per["relative_prediction"][p["pair"]] = (
            p["growth_m_per_day"] if old is None else max(old, p["growth_m_per_day"])
        )
    out = {}
    for qid, values in per.items():
        values = {w: None if v is None else v * scale[qid] for w, v in values.items()}
        if values:
            present = [v for v in values.values() if v is not None]
            out[qid] = {WORST: max(present) if present else None, **values} if len(values) > 1 else values
    return out


# ---- the bookkeeping --------------------------------------------------------------------------------
def signed_sqrt(x: float) -> float:
    return math.copysign(math.sqrt(abs(x)), x)


def rms(values: Sequence[float | None]) -> float | None:
    v = [x for x in values if x is not None and math.isfinite(x)]
    return math.sqrt(sum(x * x for x in v) / len(v)) if v else None


def budget_row(
    all_on: float, floor: float, alone: Mapping[str, float | None], without: Mapping[str, float | None]
) -> dict[str, Any]:
    """One quantity's budget (module docstring): the contributions and their RSS against ``all_on``."""
    c = {k: signed_sqrt(v * v - floor * floor) for k, v in alone.items() if v is not None}
    d = {k: signed_sqrt(all_on * all_on - v * v) for k, v in without.items() if v is not None}
    row: dict[str, Any] = {"all_on": all_on, "floor": floor, "alone": c, "without": d}
    for name, contrib in (("alone", c), ("without", d)):
        if contrib:
            total = signed_sqrt(floor * floor + sum(math.copysign(x * x, x) for x in contrib.values()))
            positive = sum(x * x for x in contrib.values() if x > 0)
            driver = max(contrib, key=contrib.get)
            row[f"rss_{name}"] = total
            row[f"rss_{name}_minus_all_on"] = total - all_on
            row[f"driver_{name}"] = driver
            row[f"driver_{name}_share"] = contrib[driver] ** 2 / positive if positive > 0 else None
    return row


def budget(
    values: Mapping[str, Sequence[Mapping[str, dict[str, float | None]] | None]], sources: Sequence[str]
) -> dict[str, dict[str, dict[str, Any]]]:
    """Quantity id -> where -> ``budget_row``, from each case's per-seed ``report_quantities`` (None for a
    seed without a result), the values over the seeds as RMS."""

    def over_seeds(case: str, qid: str, where: str) -> float | None:
        return rms([q.get(qid, {}).get(where) for q in values.get(case, []) if q is not None])

    first = next((q for q in values.get(ALL, []) if q is not None), None)
    if first is None:
        return {}
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for qid, per_where in first.items():
        for where in per_where:
            all_on, floor = over_seeds(ALL, qid, where), over_seeds(NONE, qid, where)
            if all_on is None or floor is None:
                continue
            alone = {k: over_seeds(f"only:{k}", qid, where) for k in sources if f"only:{k}" in values}
            without = {k: over_seeds(f"without:{k}", qid, where) for k in sources if f"without:{k}" in values}
            out.setdefault(qid, {})[where] = budget_row(all_on, floor, alone, without)
    return out
