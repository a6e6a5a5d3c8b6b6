"""The lincov scenario file (YAML, schema in scenarios/lincov/README.md) and its validation.

Read with the shared configuration machinery (``nodes.config``): every problem is one line
``file: field: value: problem`` (``nodes.errors.ConfigError``, exit status 2), numbers like ``1.0e6`` are
numbers and a repeated key is an error, as in every navloop file.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from nodes.astro.atmosphere import DRAG_MODELS
from nodes.astro.ephemeris import SOURCES
from nodes.astro.forces import THIRD_BODIES
from nodes.astro.gravity import FIELDS, SHIPPED_DEGREE
from nodes.config import Fields, load_mapping
from nodes.ground.dynamics import DynamicsConfig
from nodes.ground.errors import GROUPS, group_of
from nodes.ground.stations import DSN_STATIONS
from nodes.ground.tdrs import RELAYS
from nodes.scenario import deep_merge

TYPES = ("range", "rate", "rate1")
SEED_FIGURES = (
    "maneuver_planning_mmps", "thruster_calibration_mmps", "relative_pos_m", "relative_vel_mmps",
    "acquisition_bound_m",
)  # fmt: skip


@dataclass(frozen=True)
class Orbit:
    perigee_altitude_km: float
    apogee_radius_re: float | None
    period_h: float | None
    inclination_deg: float
    raan_deg: float
    arg_perigee_deg: float
    true_anomaly_deg: float
    elements: str = "osculating"  # or "mean" (Brouwer-Lyddane)


@dataclass(frozen=True)
class Maneuver:
    apogee: int  # executed at this apogee after the epoch (1 = first)
    delta_v_mps: float
    thrust_n: float


@dataclass(frozen=True)
class Tracking:
    dsn_stations: tuple[str, ...]
    relays: tuple[str, ...]
    dsn_contacts_per_rev: tuple[int, ...]
    contact_min: float
    handover_min: float
    budget_h_per_6h: float


@dataclass(frozen=True)
class ExtraContact:
    """One more DSN contact per spacecraft on ``tracker``, at the earliest feasible time after
    ``after_h`` hours from the arc start (the seed's "intense" 24-h schedules)."""

    tracker: str
    after_h: float


@dataclass(frozen=True)
class ExplicitContact:
    """A contact given in the scenario file instead of the scheduling rules (times in h from the epoch)."""

    spacecraft: str
    tracker: str
    start_h: float
    duration_min: float


# Noise and weight overrides: key "dsn", "sn" or a tracker name -> {"range": m, "rate": m/s} (1-sigma)
LinkSigmas = Mapping[str, Mapping[str, float]]


@dataclass(frozen=True)
class Case:
    name: str
    label: str  # the seed's scenario number or description
    arc_h: float
    use_sn: bool
    dsn_types: tuple[str, ...]
    sn_types: tuple[str, ...]
    solve_for: tuple[str, ...]
    extra_contacts: tuple[ExtraContact, ...] = ()
    weights: LinkSigmas | str | None = None  # replaces the scenario's; "noise": weights = noise
    noise: LinkSigmas = field(default_factory=dict)  # over the scenario's
    consider: Mapping[str, float] = field(default_factory=dict)  # the switches, scenario's included
    tracking: Tracking | None = None  # own scheduling rules (None: the scenario's)


@dataclass(frozen=True)
class Variant:
    """The scenario again with some fields changed (``set``), for the cases named: an assumption's
    sensitivity (orbit orientation, epoch, ...)."""

    name: str
    label: str
    cases: tuple[str, ...]
    scenario: Scenario


@dataclass(frozen=True)
class Scenario:
    path: str
    name: str
    description: str
    epoch_utc: str
    orbit: Orbit
    spacecraft: tuple[str, ...]
    maneuver: Maneuver
    planning_lead_h: float
    predictions_h: tuple[float, ...]
    relative_horizon_h: float
    tracking: Tracking
    cases: tuple[Case, ...]
    dynamics: DynamicsConfig = field(default_factory=DynamicsConfig)
    step_s: float = 60.0
    data_interval_s: float = 10.0
    light_time: bool = True
    apriori_pos_m: float = 10_000.0
    apriori_vel_mps: float = 10.0
    noise: LinkSigmas = field(default_factory=dict)  # over Table A-3
    weights: LinkSigmas | str = field(default_factory=dict)  # over Table A-3; "noise": weights = noise
    seed_comparison: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)
    schedule: tuple[ExplicitContact, ...] = ()  # explicit contacts replace the rule-based schedule
    variants: tuple[Variant, ...] = ()
    schedule_arc_h: float = 0.0  # the rule-based schedule spans the file's longest arc (0: this one's)

    def only(self, names) -> Scenario:
        """The scenario restricted to the cases named (in file order); the schedule they extract from
        stays the one over the file's longest arc."""
        longest = max(self.schedule_arc_h, *(c.arc_h for c in self.cases))
        return replace(
            self, cases=tuple(c for c in self.cases if c.name in set(names)), schedule_arc_h=longest
        )


def _positive(x) -> bool:
    return x > 0


def load(path: str | Path) -> Scenario:
    """Read and validate a lincov scenario file, its variants included."""
    return parse(load_mapping(path, "lincov scenario fields").data, str(path))


TOP_FIELDS = {
    "name", "description", "epoch_utc", "orbit", "spacecraft", "maneuver", "planning_lead_h",
    "predictions_h", "relative_horizon_h", "tracking", "cases", "dynamics", "step_s", "data_interval_s",
    "light_time", "apriori_pos_m", "apriori_vel_mps", "noise", "weights", "consider", "seed_comparison",
    "schedule", "variants",
}  # fmt: skip


def parse(raw, p: str, prefix: str = "") -> Scenario:
    """Validate a scenario mapping read from file ``p``; ``prefix`` starts every field name."""
    top = Fields(p, raw, prefix)
    top.known(TOP_FIELDS)
    orbit = _orbit(top.sub("orbit"))
    m = top.sub("maneuver")
    m.known({"apogee", "delta_v_mps", "thrust_n"})
    maneuver = Maneuver(
        m.get("apogee", int, check=lambda x: x >= 1, problem="must be >= 1"),
        m.number("delta_v_mps", check=_positive, problem="must be > 0"),
        m.number("thrust_n", 18.0, check=_positive, problem="must be > 0"),
    )
    tracking = _tracking(top.sub("tracking", {}), None)
    sc = top.get("spacecraft", list, check=lambda x: len(x) >= 1 and all(isinstance(s, str) for s in x),
                 problem="expected a non-empty list of names")  # fmt: skip
    trackers = [*tracking.dsn_stations, *tracking.relays]
    sites = [*tracking.dsn_stations, *(RELAYS[r].terminal for r in tracking.relays)]
    dynamics = _dynamics(top.sub("dynamics", {}))
    noise = _link_sigmas(top, "noise", trackers, allow_noise=False)
    weights = _link_sigmas(top, "weights", trackers, allow_noise=True)
    consider = _switches(top, "consider", sites, tracking.relays, {})
    solvable = [*dynamics.parameter_names(), "CLKDRIFT", "CLKACCEL",
                *(f"{a}-{s}" for s in sites for a in ("MEASBI", "TRP", "ION", "XLT", "YLT", "ZLT"))]  # fmt: skip
    top.get("cases", list, check=lambda x: len(x) >= 1, problem="expected at least one case")
    cases = [_case(item, tracking, trackers, sites, solvable, consider) for item in top.each("cases")]
    names = [c.name for c in cases]
    if len(set(names)) != len(names):
        top.fail("cases", "case names must be unique", names)
    predictions = top.get("predictions_h", list, [5.0])
    for h in predictions:
        if not isinstance(h, (int, float)) or isinstance(h, bool) or h < 0:
            top.fail("predictions_h", "expected a list of hours >= 0", predictions)
    scen = Scenario(
        p,
        top.get("name", str),
        top.get("description", str, ""),
        top.get("epoch_utc", str),
        orbit,
        tuple(sc),
        maneuver,
        top.number("planning_lead_h", 5.0, check=lambda x: x >= 0, problem="must be >= 0"),
        tuple(float(h) for h in predictions),
        top.number("relative_horizon_h", 0.0, check=lambda x: x >= 0, problem="must be >= 0"),
        tracking,
        tuple(cases),
        dynamics,
        top.number("step_s", 60.0, check=lambda x: 0 < x <= 120, problem="must be in (0, 120]"),
        top.number("data_interval_s", 10.0, check=_positive, problem="must be > 0"),
        top.get("light_time", bool, True),
        top.number("apriori_pos_m", 10_000.0, check=_positive, problem="must be > 0"),
        top.number("apriori_vel_mps", 10.0, check=_positive, problem="must be > 0"),
        noise,
        weights,
        _seed_comparison(top, names),
        _explicit_schedule(top, tuple(sc), trackers),
    )
    ratio = scen.step_s / scen.data_interval_s
    if abs(ratio - round(ratio)) > 1e-9:
        top.fail("step_s", "must be a whole multiple of data_interval_s", scen.step_s)
    try:
        from nodes.astro.time import Epoch

        Epoch.from_iso(scen.epoch_utc, "UTC")
    except ValueError as exc:
        top.fail("epoch_utc", f"not an ISO UTC instant ({exc})", scen.epoch_utc)
    return replace(scen, variants=_variants(top, raw, names))


def _orbit(o: Fields) -> Orbit:
    o.known({"perigee_altitude_km", "apogee_radius_re", "period_h", "inclination_deg", "raan_deg",
               "arg_perigee_deg", "true_anomaly_deg", "elements"})  # fmt: skip
    orbit = Orbit(
        o.number("perigee_altitude_km", check=_positive, problem="must be > 0"),
        o.number("apogee_radius_re", None, check=lambda x: x > 1, problem="must be > 1"),
        o.number("period_h", None, check=_positive, problem="must be > 0"),
        o.number("inclination_deg", check=lambda x: 0 <= x <= 180, problem="must be in [0, 180]"),
        o.number("raan_deg", 0.0),
        o.number("arg_perigee_deg", 0.0),
        o.number("true_anomaly_deg", 0.0),
        o.get("elements", str, "osculating", check=lambda x: x in ("osculating", "mean"),
              problem="must be osculating or mean"),
    )  # fmt: skip
    if (orbit.apogee_radius_re is None) == (orbit.period_h is None):
        o.fail(
            "apogee_radius_re", "give exactly one of apogee_radius_re and period_h", orbit.apogee_radius_re
        )
    return orbit


def _tracking(tr: Fields, base: Tracking | None) -> Tracking:
    """Tracking rules; with ``base`` (a case's override) every field defaults to the scenario's."""
    tr.known(
        {"dsn_stations", "relays", "dsn_contacts_per_rev", "contact_min", "handover_min", "budget_h_per_6h"}
    )

    def dflt(name, value):
        return value if base is None else getattr(base, name)

    per_rev = tr.get("dsn_contacts_per_rev", list, list(dflt("dsn_contacts_per_rev", [3])))
    if not per_rev or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in per_rev):
        tr.fail("dsn_contacts_per_rev", "expected a non-empty list of integers >= 0", per_rev)
    stations = DSN_STATIONS if base is None else base.dsn_stations
    relays = tuple(RELAYS) if base is None else base.relays
    return Tracking(
        tr.names("dsn_stations", stations, list(dflt("dsn_stations", DSN_STATIONS))),
        tr.names("relays", relays, list(dflt("relays", RELAYS))),
        tuple(per_rev),
        tr.number("contact_min", dflt("contact_min", 20.0), check=_positive, problem="must be > 0"),
        tr.number("handover_min", dflt("handover_min", 10.0), check=lambda x: x >= 0, problem="must be >= 0"),
        tr.number("budget_h_per_6h", dflt("budget_h_per_6h", 2.5), check=lambda x: 0 < x <= 6,
                  problem="must be in (0, 6]"),
    )  # fmt: skip


def _off(value) -> bool:
    """``drag: off`` / ``srp: false`` (YAML reads off/no/false as False)."""
    return value is False or value is None


def _dynamics(d: Fields) -> DynamicsConfig:
    """The ``dynamics`` section (defaults: seed 001 Table A-1)."""
    d.known({"gravity", "gravity_error", "third_bodies", "ephemeris", "drag", "srp", "mass_kg"})
    base = DynamicsConfig()
    out = {}
    g = d.sub("gravity", {})
    g.known({"model", "degree", "order"})
    out["gravity_model"] = g.get("model", str, base.gravity_model, check=lambda x: x in FIELDS,
                                 problem=f"must be one of {', '.join(FIELDS)}")  # fmt: skip
    deg = g.get("degree", int, base.gravity_degree, check=lambda x: 0 <= x <= SHIPPED_DEGREE,
                problem=f"must be in 0..{SHIPPED_DEGREE}")  # fmt: skip
    out["gravity_degree"] = deg
    out["gravity_order"] = g.get(
        "order", int, deg, check=lambda x: 0 <= x <= deg, problem=f"must be in 0..{deg}"
    )
    if _off(d.data.get("gravity_error", True)):
        out["error_model"] = None
    else:
        e = d.sub("gravity_error", {})
        e.known({"model", "degree"})
        out["error_model"] = e.get("model", str, base.error_model,
                                   check=lambda x: x in FIELDS and x != out["gravity_model"],
                                   problem=f"must be one of {', '.join(FIELDS)}, not the gravity model")  # fmt: skip
        out["error_degree"] = e.get("degree", int, min(base.error_degree, SHIPPED_DEGREE),
                                    check=lambda x: 2 <= x <= SHIPPED_DEGREE, problem=f"must be in 2..{SHIPPED_DEGREE}")  # fmt: skip
    out["third_bodies"] = d.names("third_bodies", THIRD_BODIES, list(base.third_bodies))
    out["ephemeris"] = d.get("ephemeris", str, base.ephemeris, check=lambda x: x in SOURCES,
                             problem=f"must be one of {', '.join(SOURCES)}")  # fmt: skip
    if _off(d.data.get("drag", True)):
        out["drag"] = None
    else:
        dr = d.sub("drag", {})
        dr.known({"model", "cd", "area_m2"})
        out["drag"] = dr.get("model", str, base.drag, check=lambda x: x in DRAG_MODELS,
                             problem=f"must be one of {', '.join(DRAG_MODELS)}")  # fmt: skip
        out["cd"] = dr.number("cd", base.cd, check=_positive, problem="must be > 0")
        out["drag_area_m2"] = dr.number("area_m2", base.drag_area_m2, check=_positive, problem="must be > 0")
    if _off(d.data.get("srp", True)):
        out["srp"] = False
    else:
        sr = d.sub("srp", {})
        sr.known({"cr", "area_m2", "shadow"})
        out["cr"] = sr.number("cr", base.cr, check=_positive, problem="must be > 0")
        out["srp_area_m2"] = sr.number("area_m2", base.srp_area_m2, check=_positive, problem="must be > 0")
        out["shadow"] = sr.get("shadow", bool, base.shadow)
    out["mass_kg"] = d.number("mass_kg", base.mass_kg, check=_positive, problem="must be > 0")
    return replace(base, **out)


def _link_sigmas(r: Fields, key: str, trackers: list[str], allow_noise: bool) -> LinkSigmas | str:
    """``noise`` / ``weights``: {dsn|sn|<tracker>: {range_m, rate_mps}} (1-sigma); ``weights: noise``."""
    value = r.data.get(key, {})
    if allow_noise and value == "noise":
        return "noise"
    s = r.sub(key, {})
    s.known({"dsn", "sn", *trackers})
    out = {}
    for who in s.data:
        w = s.sub(who)
        w.known({"range_m", "rate_mps"})
        out[who] = {
            typ: w.number(f"{typ}_{unit}", check=_positive, problem="must be > 0")
            for typ, unit in (("range", "m"), ("rate", "mps"))
            if f"{typ}_{unit}" in w.data
        }
    return out


def _switches(r: Fields, key: str, sites, relays, base: Mapping[str, float]) -> dict[str, float]:
    """``consider``: all | none | {ALL|<group>|<parameter>: true|false|factor}, merged over ``base``
    (a case's over the scenario's; a case's ``ALL`` or ``none`` starts afresh)."""
    value = r.data.get(key, {})
    if value in ("all", "none"):
        return {"ALL": 1.0 if value == "all" else 0.0}
    s = r.sub(key, {})
    out = {} if "ALL" in s.data else dict(base)
    for name, v in s.data.items():
        if name != "ALL" and name not in GROUPS:
            try:
                group_of(name)
            except KeyError:
                s.fail(name, f"not an error source or group (groups: ALL, {', '.join(GROUPS)})", v)
            tag = name.split("-", 1)[-1]
            if name.startswith("EPHERTDR-") and tag.rsplit("-", 1)[0] not in relays:
                s.fail(name, f"no such relay in tracking.relays ({', '.join(relays)})", v)
            at_site = name[:4] in ("XLT-", "YLT-", "ZLT-", "TRP-", "ION-") or name.startswith("MEASBI-")
            if at_site and tag not in sites:
                s.fail(name, f"no such station or terminal ({', '.join(sites)})", v)
        if isinstance(v, bool):
            out[name] = 1.0 if v else 0.0
        elif isinstance(v, (int, float)) and v >= 0:
            out[name] = float(v)
        else:
            s.fail(name, "expected true, false or a factor >= 0 on the 3-sigma", v)
    return out


def _case(c: Fields, tracking: Tracking, trackers, sites, solvable, consider) -> Case:
    c.known({"name", "label", "arc_h", "sn", "dsn_types", "sn_types", "solve_for", "extra_contacts",
               "weights", "noise", "consider", "tracking"})  # fmt: skip
    extras = []
    for er in c.each("extra_contacts", []):
        er.known({"tracker", "after_h"})
        extras.append(ExtraContact(er.get("tracker", str, check=lambda s: s in tracking.dsn_stations,
                                          problem=f"not among {', '.join(tracking.dsn_stations)}"),
                                   er.number("after_h", 0.0)))  # fmt: skip
    return Case(
        c.get("name", str),
        str(c.get("label", (str, int), "")),
        c.number("arc_h", check=_positive, problem="must be > 0"),
        c.get("sn", bool, True),
        c.names("dsn_types", TYPES, ["range", "rate"]),
        c.names("sn_types", TYPES, ["range", "rate"]),
        c.names("solve_for", solvable, []),
        tuple(extras),
        _link_sigmas(c, "weights", trackers, allow_noise=True) if "weights" in c.data else None,
        _link_sigmas(c, "noise", trackers, allow_noise=False),
        _switches(c, "consider", sites, tracking.relays, consider),
        _tracking(c.sub("tracking"), tracking) if "tracking" in c.data else None,
    )


def _seed_comparison(top: Fields, cases: list[str]) -> dict:
    s = top.sub("seed_comparison", {})
    out = {}
    for name in s.data:
        if name not in cases:
            s.fail(name, f"no such case ({', '.join(cases)})", name)
        e = s.sub(name)
        e.known({*SEED_FIGURES, "note"})
        out[name] = {
            k: e.number(k, check=_positive, problem="must be > 0") for k in SEED_FIGURES if k in e.data
        }
        if "note" in e.data:
            out[name]["note"] = " ".join(e.get("note", str).split())
    return out


def _explicit_schedule(
    top: Fields, spacecraft: tuple[str, ...], trackers: list[str]
) -> tuple[ExplicitContact, ...]:
    out = []
    for r in top.each("schedule", []):
        r.known({"spacecraft", "tracker", "start_h", "duration_min"})
        out.append(
            ExplicitContact(
                r.get("spacecraft", str, check=lambda x: x in spacecraft, problem="not in spacecraft"),
                r.get(
                    "tracker", str, check=lambda x: x in trackers, problem=f"not among {', '.join(trackers)}"
                ),
                r.number("start_h", check=lambda x: x >= 0, problem="must be >= 0"),
                r.number("duration_min", 20.0, check=_positive, problem="must be > 0"),
            )
        )
    return tuple(out)


def _variants(top: Fields, raw: dict, cases: list[str]) -> tuple[Variant, ...]:
    """Each variant: the file's mapping with its ``set`` (dotted field -> value) merged in, validated
    like the file itself (errors name the variant), restricted to its cases."""
    out, seen = [], set()
    for i, v in enumerate(top.each("variants", [])):
        v.known({"name", "label", "set", "cases"})
        name = v.get("name", str, check=lambda x: x not in seen, problem="variant names must be unique")
        seen.add(name)
        changes = v.get("set", dict, check=lambda x: len(x) > 0, problem="expected a mapping of field: value")
        nested: dict = {}
        for dotted, value in changes.items():
            keys = str(dotted).split(".")
            if "variants" in keys or "cases" in keys:
                v.fail(f"set.{dotted}", "a variant changes scenario fields, not its cases or variants", value)
            node = nested
            for k in keys[:-1]:
                node = node.setdefault(k, {})
            node[keys[-1]] = copy.deepcopy(value)
        mapping = deep_merge({k: x for k, x in raw.items() if k != "variants"}, nested)
        scen = parse(mapping, top.source, f"{top.path('variants')}[{i}].set: ")
        picked = v.names("cases", cases, cases)
        out.append(Variant(name, v.get("label", str, ""), picked, scen.only(picked)))
    return tuple(out)
