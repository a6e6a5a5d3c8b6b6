"""A lincov study: reference trajectory, visibility, schedules, and a batch lincov per case and
spacecraft, with the figures the seed tabulates (Tables 2, 4 and 5) and the requirement verdicts.

All four spacecraft fly the same reference orbit from the same epoch (the seed: "the same epoch is
applied for all MMS spacecraft; the chosen tracking schedule differentiates the cases"), so the
trajectory, its partials and the visibility are computed once and only the schedules differ.
Reported uncertainties are 3-sigma, as in the seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nodes.astro.constants import MU_EARTH, RE
from nodes.astro.elements import brouwer_lyddane_to_cartesian, keplerian_to_cartesian, true_to_mean_anomaly
from nodes.astro.frames import EarthRotation, rotation_eme2000_to_rtn, rotation_eme2000_to_vnb
from nodes.astro.maneuvers import FiniteBurn
from nodes.astro.time import Epoch
from nodes.errors import ConfigError
from nodes.ground import errors, schedule
from nodes.ground.dynamics import GroundDynamics
from nodes.ground.lincov import Arc, BatchSolution, Parameter, batch_lincov
from nodes.ground.measurements import Measurements, contact_measurements, stack, weighted
from nodes.ground.relative import relative_covariance, rss
from nodes.ground.scenario import Case, Orbit, Scenario, Tracking, Variant
from nodes.ground.tdrs import RELAYS
from nodes.ground.variational import interpolate_arc, propagate_arc
from nodes.ground.visibility import TrackerGeometry, build_trackers, windows

HOUR = 3600.0
ACQ_LIMIT_DEG = 0.125
MANEUVER_PLANNING_LIMIT = 5e-3  # m/s
RELATIVE_LIMIT = 1e3  # m
RELATIVE_HORIZON = 5 * 86400.0  # s
OUTPUT_STEP = 300.0  # s, history sampling


def orbit_state(o: Orbit) -> tuple[np.ndarray, float, float]:
    """EME2000 state at the epoch from the scenario's elements (osculating, or Brouwer-Lyddane mean:
    then a period is the orbit's own), semi-major axis (m) and eccentricity."""
    rp = RE + o.perigee_altitude_km * 1e3
    if o.apogee_radius_re is not None:
        a = 0.5 * (rp + o.apogee_radius_re * RE)
    else:
        a = (MU_EARTH * (o.period_h * HOUR / (2 * math.pi)) ** 2) ** (1 / 3)
    e = 1.0 - rp / a
    i, raan, argp, nu = np.radians([o.inclination_deg, o.raan_deg, o.arg_perigee_deg, o.true_anomaly_deg])
    if o.elements == "mean":
        r, v = brouwer_lyddane_to_cartesian((a, e, i, raan, argp, true_to_mean_anomaly(nu, e)))
    else:
        r, v = keplerian_to_cartesian(a, e, i, raan, argp, nu)
    return np.concatenate([r, v]), a, e


@dataclass
class Reference:
    epoch: Epoch
    arc: Arc  # on the data-interval grid
    rot: np.ndarray  # ITRF -> EME2000 (N, 3, 3)
    trackers: dict[str, TrackerGeometry]
    visible: dict[str, np.ndarray]
    period_s: float
    apogees: list[float]
    perigees: list[float]
    t_exec: float
    t_plan: float
    burn: FiniteBurn
    dt: float

    def index(self, t: float) -> int:
        return round(float(t - self.arc.t[0]) / self.dt)


def build_reference(scen: Scenario) -> Reference:
    epoch = Epoch.from_iso(scen.epoch_utc, "UTC")
    x0, a, _ = orbit_state(scen.orbit)
    dyn = GroundDynamics(scen.dynamics, epoch)
    n = scen.maneuver.apogee
    apogees = dyn.apogee_times(x0, max(n, 2), 2 * math.pi * math.sqrt(a**3 / MU_EARTH))
    t_exec = apogees[n - 1]
    period = (apogees[-1] - apogees[0]) / (len(apogees) - 1)  # anomalistic, of the reference itself
    t_plan = t_exec - scen.planning_lead_h * HOUR
    longest = schedule_span_h(scen) * HOUR
    if t_plan - longest < 0:
        raise ConfigError(
            f"{scen.path}: cases: {longest / HOUR:g}: the longest arc (h) starts before the epoch "
            f"(planning time is {t_plan / HOUR:.2f} h after it); move the epoch or the maneuver apogee"
        )
    dur = scen.maneuver.delta_v_mps * scen.dynamics.mass_kg / scen.maneuver.thrust_n
    burn = FiniteBurn(t_exec - dur / 2, dur, scen.maneuver.thrust_n, 220.0, np.array([1.0, 0, 0]), "vnb")
    dt = scen.data_interval_s
    t_first = math.floor((t_plan - longest) / dt) * dt
    t_last = t_plan + max([*scen.predictions_h, scen.relative_horizon_h]) * HOUR
    t_fine = np.arange(t_first, t_last + 0.5 * dt, dt)
    h = scen.step_s
    t_coarse = np.arange(0.0, t_last + 4 * h, h)
    dyn.burn = burn
    coarse = propagate_arc(dyn.step, dyn.accel_partials, t_coarse, x0, dyn.names)
    arc = interpolate_arc(coarse, t_fine)
    rot = np.swapaxes(EarthRotation(epoch, (t_first, t_last)).matrix(t_fine), 1, 2)
    names = [*scen.tracking.dsn_stations, *scen.tracking.relays]
    trackers = build_trackers(names, rot)
    r = arc.x[:, :3]
    visible = {n: g.visible(r) for n, g in trackers.items()}
    rn = np.linalg.norm(r, axis=1)
    inner = np.arange(1, len(rn) - 1)
    apo = inner[(rn[1:-1] > rn[:-2]) & (rn[1:-1] >= rn[2:])]
    peri = inner[(rn[1:-1] < rn[:-2]) & (rn[1:-1] <= rn[2:])]
    return Reference(
        epoch,
        arc,
        rot,
        trackers,
        visible,
        period,
        list(t_fine[apo]),
        list(t_fine[peri]),
        t_exec,
        t_plan,
        burn,
        dt,
    )


def schedule_span_h(scen: Scenario) -> float:
    """The arc the common schedule covers: the longest of the file's cases (h)."""
    return max(scen.schedule_arc_h, *(c.arc_h for c in scen.cases))


def error_sources(scen: Scenario) -> list[Parameter]:
    """Every Table A-2 error source of the scenario's trackers and dynamics, at the table's values."""
    out = errors.dynamic_parameters(scen.dynamics.parameter_names())
    for name in scen.tracking.dsn_stations:
        out += errors.site_parameters(name, "dsn", None)
    for name in scen.tracking.relays:
        out += errors.site_parameters(RELAYS[name].terminal, "sn", name)
    return out + errors.clock_parameters()


def apriori_sigmas(scen: Scenario, solve_for: tuple[str, ...]) -> np.ndarray:
    """A priori 1-sigma of the solve-for vector: state, then the extra parameters (dynamic ones at the
    seed's 500 % or their Table A-2 value, measurement ones at their Table A-2/A-3 uncertainty)."""
    known = {p.name: p for p in error_sources(scen)}
    extra = [errors.apriori_sigma(known[n]) for n in solve_for]
    return np.array([scen.apriori_pos_m] * 3 + [scen.apriori_vel_mps] * 3 + extra)


def case_sigmas(scen: Scenario, case: Case, tracker: str, kind: str) -> tuple[dict, dict]:
    """(noise, weight) 1-sigma per measurement type for one tracker in one case."""
    noise = errors.link_sigmas(errors.TABLE_A3_NOISE, kind, tracker, [scen.noise, case.noise])
    w = scen.weights if case.weights is None else case.weights
    return noise, noise if w == "noise" else errors.link_sigmas(errors.TABLE_A3_WEIGHT, kind, tracker, [w])


@dataclass
class SpacecraftResult:
    name: str
    contacts: list[schedule.Contact]
    solution: BatchSolution
    k_out: np.ndarray  # output grid indices
    p_total: np.ndarray  # (n, 6, 6) at k_out
    p_noise: np.ndarray
    contrib: np.ndarray  # (n, 6, q) signed 1-sigma
    figures: dict = field(default_factory=dict)


@dataclass
class CaseResult:
    case: Case
    schedule: list[schedule.Contact]
    spacecraft: list[SpacecraftResult]
    relative: dict[str, np.ndarray]  # sc name -> (n, 6, 6) relative covariance w.r.t. the first
    figures: dict = field(default_factory=dict)


@dataclass
class Study:
    scenario: Scenario
    ref: Reference
    cases: list[CaseResult]
    windows: dict[str, list[tuple[float, float]]]
    params: list[Parameter]
    variants: list[tuple[Variant, Study]] = field(default_factory=list)


def _rules(tr: Tracking) -> schedule.ScheduleRules:
    return schedule.ScheduleRules(
        tr.contact_min * 60, tr.handover_min * 60, tr.dsn_contacts_per_rev, True, tr.budget_h_per_6h * HOUR
    )


def _explicit(scen: Scenario, ref: Reference) -> list[schedule.Contact]:
    """The scenario's explicit contacts, each checked to be visible throughout."""
    out = []
    for i, e in enumerate(scen.schedule):
        start = round(e.start_h * HOUR / ref.dt) * ref.dt
        c = schedule.Contact(
            e.spacecraft, e.tracker, ref.trackers[e.tracker].kind, start, start + e.duration_min * 60
        )
        k0, k1 = ref.index(c.start), ref.index(c.end)
        if k0 < 0 or k1 >= len(ref.arc.t) or not ref.visible[c.tracker][k0 : k1 + 1].all():
            raise ConfigError(
                f"file {scen.path}: field schedule[{i}]: {e.tracker} does not see {e.spacecraft} throughout "
                f"{e.start_h:g} h + {e.duration_min:g} min (got {e!r})"
            )
        out.append(c)
    return sorted(out, key=lambda c: (c.start, c.spacecraft))


def _schedule(scen: Scenario, ref: Reference, t0: float, extras=(), tracking=None) -> list[schedule.Contact]:
    tr = tracking or scen.tracking
    kinds = {n: g.kind for n, g in ref.trackers.items() if n in (*tr.dsn_stations, *tr.relays)}
    vis = {sc: {n: ref.visible[n] for n in kinds} for sc in scen.spacecraft}
    return schedule.build_schedule(
        ref.arc.t, vis, kinds, list(scen.spacecraft), (t0, ref.t_plan), ref.apogees, ref.period_s,
        _rules(tr), tuple((e.tracker, t0 + e.after_h * HOUR) for e in extras),
    )  # fmt: skip


def run_study(scen: Scenario, progress=None, variants: bool = True) -> Study:
    """Everything for one scenario file, its variants too (``variants``); ``progress(msg)`` is called
    between stages if given."""
    say = progress or (lambda msg: None)
    ref = build_reference(scen)
    say(f"reference: {len(ref.arc.t)} points, period {ref.period_s / HOUR:.2f} h")
    longest = schedule_span_h(scen) * HOUR
    base = _explicit(scen, ref) if scen.schedule else _schedule(scen, ref, ref.t_plan - longest)
    say(f"schedule: {len(base)} contacts over {longest / HOUR:g} h")
    cache: dict[tuple, Measurements] = {}
    results = []
    for case in scen.cases:
        own = (case.extra_contacts or case.tracking) and not scen.schedule
        t0 = ref.t_plan - case.arc_h * HOUR
        sched = _schedule(scen, ref, t0, case.extra_contacts, case.tracking) if own else base
        res = _run_case(scen, ref, case, sched, cache)
        results.append(res)
        say(f"case {case.name}: {sum(s.solution.m for s in res.spacecraft)} measurements")
    wins = {n: windows(ref.arc.t, m) for n, m in ref.visible.items()}
    study = Study(scen, ref, results, wins, error_sources(scen))
    for v in scen.variants if variants else ():
        say(f"variant {v.name}:")
        study.variants.append((v, run_study(v.scenario, lambda m, n=v.name: say(f"  {n}: {m}"), False)))
    return study


def _run_case(
    scen: Scenario, ref: Reference, case: Case, sched: list[schedule.Contact], cache: dict
) -> CaseResult:
    """The batch lincov of every spacecraft for one case, the relative errors and the figures."""
    t0 = ref.t_plan - case.arc_h * HOUR
    kinds = {"dsn", "sn"} if case.use_sn else {"dsn"}
    chosen = schedule.select(sched, t0, ref.t_plan, kinds)
    params = errors.switched([p for p in error_sources(scen) if p.name not in case.solve_for], case.consider)
    k0 = ref.index(t0)
    k_end = len(ref.arc.t) - 1
    k_out = np.unique(np.concatenate([np.arange(k0, k_end + 1, round(OUTPUT_STEP / ref.dt)), [k_end]]))
    apriori = apriori_sigmas(scen, case.solve_for)
    per_sc = []
    for sc in scen.spacecraft:
        mine = [c for c in chosen if c.spacecraft == sc]
        blocks = []
        for c in mine:
            types = case.dsn_types if c.kind == "dsn" else case.sn_types
            key = (c.tracker, c.start, c.end, types, t0 if "rate1" in types else None)
            if key not in cache:
                k = np.arange(ref.index(c.start), ref.index(c.end) + 1)
                x, t_clock = ref.arc.x[k], ref.arc.t[k] - t0  # clock terms referred to the arc epoch
                cache[key] = contact_measurements(
                    ref.trackers[c.tracker], k, x[:, :3], x[:, 3:], types, ref.rot[k], ref.dt, t_clock,
                    scen.light_time,
                )  # fmt: skip
            blocks.append(weighted(cache[key], *case_sigmas(scen, case, c.tracker, c.kind)))
        meas = stack(blocks)
        if meas.m == 0:
            raise ConfigError(f"{scen.path}: cases: {case.name!r}: spacecraft {sc} gets no measurements")
        sol = batch_lincov(ref.arc, meas, k0, list(case.solve_for), apriori, params)
        per_sc.append(
            SpacecraftResult(
                sc, mine, sol, k_out, sol.p_total(k_out), sol.p_noise(k_out), sol.contributions(k_out)
            )
        )
    corr = np.array([p.correlated for p in params], bool)
    first = per_sc[0]
    rel = {
        s.name: relative_covariance(first.contrib, s.contrib, corr, first.p_noise, s.p_noise)
        for s in per_sc[1:]
    }
    res = CaseResult(case, chosen, per_sc, rel)
    _figures(scen, ref, res)
    return res


def _nearest(k_out: np.ndarray, k: int) -> int:
    return int(np.argmin(np.abs(k_out - k)))


def _thruster_calibration(s: SpacecraftResult, ref: Reference, t_cal: float, dv: float) -> dict:
    """Velocity error at the definitive-arc apogee: RSS and VNB components against max(1 % of the
    delta-v component, 5 mm/s)."""
    k = ref.index(t_cal)
    p = s.solution.p_total(k)[0][3:, 3:]
    x = ref.arc.x[k]
    vnb = rotation_eme2000_to_vnb(x[:3], x[3:])
    comp = 3 * np.sqrt(np.diag(vnb @ p @ vnb.T))
    limit = np.maximum(0.01 * np.abs(np.array([dv, 0.0, 0.0])), 5e-3)
    return {
        "thruster_calibration_time_h": t_cal / HOUR,
        "thruster_calibration_vel_mps": float(3 * np.sqrt(np.trace(p))),
        "thruster_calibration_vnb_mps": comp.tolist(),
        "thruster_calibration_ok": bool(np.all(comp <= limit)),
    }


def _acquisition(s: SpacecraftResult, ref: Reference) -> dict:
    """24-h prediction: along- plus cross-track error as an angle seen from the ground (the altitude
    standing in for the station range, as in the seed's 400 m / 2.8 km / 153 km conversions)."""
    t = ref.arc.t[s.k_out]
    if t[-1] < ref.t_plan + 24 * HOUR - 1e-6:
        return {}
    acq = (t > ref.t_plan) & (t <= ref.t_plan + 24 * HOUR + 1e-6)
    x = ref.arc.x[s.k_out[acq]]
    rtn = rotation_eme2000_to_rtn(x[:, :3], x[:, 3:])
    p = rtn @ s.p_total[acq][:, :3, :3] @ np.swapaxes(rtn, 1, 2)
    at_ct = 3 * np.sqrt(p[:, 1, 1] + p[:, 2, 2])
    alt = np.linalg.norm(x[:, :3], axis=1) - RE
    ang = np.degrees(np.arctan2(at_ct, alt))
    return {
        "acquisition_max_deg": float(ang.max()),
        "acquisition_at_perigee_m": float(at_ct[np.argmin(alt)]),
        "acquisition_at_apogee_m": float(at_ct[np.argmax(alt)]),
        "acquisition_ok": bool(ang.max() <= ACQ_LIMIT_DEG),
    }


def _spacecraft_figures(scen: Scenario, ref: Reference, s: SpacecraftResult, t_cal: float | None) -> dict:
    t = ref.arc.t[s.k_out]
    pos, vel = 3 * rss(s.p_total, "pos"), 3 * rss(s.p_total, "vel")
    k_plan = _nearest(s.k_out, ref.index(ref.t_plan))
    mp = float(3 * rss(s.solution.p_total(ref.index(ref.t_exec)), "vel")[0])
    f = {
        "max_pos_definitive_m": float(pos[t <= ref.t_plan + 1e-6].max()),
        "pos_at_planning_m": float(pos[k_plan]),
        "vel_at_planning_mps": float(vel[k_plan]),
        "maneuver_planning_vel_mps": mp,
        "maneuver_planning_ok": mp <= MANEUVER_PLANNING_LIMIT,
        "measurements": s.solution.m,
        "contacts": len(s.contacts),
        "tracked_h": sum(c.duration for c in s.contacts) / HOUR,
    }
    for h in scen.predictions_h:
        pred = (t > ref.t_plan) & (t <= ref.t_plan + h * HOUR + 1e-6)
        f[f"max_pos_prediction_{h:g}h_m"] = float(pos[pred].max()) if pred.any() else float("nan")
    if t_cal is not None:
        f.update(_thruster_calibration(s, ref, t_cal, scen.maneuver.delta_v_mps))
    f.update(_acquisition(s, ref))
    return f


def _relative_figures(ref: Reference, res: CaseResult) -> dict:
    """Appendix B relative errors w.r.t. the first spacecraft, averaged over the others."""
    if not res.relative:
        return {}
    k_out = res.spacecraft[0].k_out
    t = ref.arc.t[k_out]
    k_plan = _nearest(k_out, ref.index(ref.t_plan))
    horizon = (t >= ref.t_plan) & (t <= ref.t_plan + RELATIVE_HORIZON)
    pos = [3 * rss(p, "pos") for p in res.relative.values()]
    vel = [3 * rss(p, "vel") for p in res.relative.values()]
    worst = float(max(v[horizon].max() for v in pos))
    return {
        "relative_pos_at_planning_m": float(np.mean([v[k_plan] for v in pos])),
        "relative_vel_at_planning_mps": float(np.mean([v[k_plan] for v in vel])),
        "relative_max_pos_prediction_m": worst,
        "relative_horizon_h": float((t[horizon][-1] - ref.t_plan) / HOUR),
        "relative_ok": worst <= RELATIVE_LIMIT,
    }


def _figures(scen: Scenario, ref: Reference, res: CaseResult) -> None:
    """The seed's summary figures (3-sigma) per spacecraft and averaged, and the verdicts."""
    t_arc0 = ref.t_plan - res.case.arc_h * HOUR
    def_apogees = [a for a in ref.apogees if t_arc0 <= a <= ref.t_plan]
    t_cal = def_apogees[-1] if def_apogees else None
    for s in res.spacecraft:
        s.figures = _spacecraft_figures(scen, ref, s, t_cal)
    g = _relative_figures(ref, res)
    for key in res.spacecraft[0].figures:
        vals = [s.figures.get(key) for s in res.spacecraft]
        if all(isinstance(v, float) for v in vals):
            g[f"avg_{key}"] = float(np.mean(vals))
    for key in ("maneuver_planning_ok", "thruster_calibration_ok", "acquisition_ok"):
        vals = [s.figures.get(key) for s in res.spacecraft]
        if all(v is not None for v in vals):
            g[key] = bool(all(vals))
    res.figures = g
