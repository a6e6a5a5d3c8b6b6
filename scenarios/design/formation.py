"""Design of the shipped scenarios: formation initial states, maneuver timing and burn durations.

Run from the repository root::

    python scenarios/design/formation.py            # print the design (timelines, burns, geometry)
    python scenarios/design/formation.py --write    # also rewrite scenarios/phase2*.yaml

Everything is deterministic; the YAML files are this script's output, so re-running ``--write`` gives
byte-identical files (tests/scenarios checks the figures independently, not through this script).

Reference orbit (seed 000: Phase 2b, 1.2 x 25 Re; orientation i = 28, RAAN = 10, argp = 150 deg as in
the project's Orekit reference case), EME2000, epoch 2017-05-15T00:00:00 GPS. a and e follow from the radii
exactly (Re = 6378136.3 m). The Phase 2b runs start where the reference orbit descends through 15 Re
before its perigee (osculating true anomaly from r = 15 Re), as the receiver switches on: the filter tracks
a whole perigee pass (inbound 15 Re, perigee, outbound 15 Re) before the first coast, so every coast the
verdicts judge begins from a converged filter. The analysis leaves the estimates before the first perigee
out of the verdicts (``analysis.settle_s``, written into the files).

Formation (a regular tetrahedron of side s at mms1's first apogee in the truth dynamics):
mms1 flies the reference orbit; in mms1's apogee frame (R radial, N orbit normal, T = N x R, along the
velocity) the others sit at mms2 = s T, mms3 = s (T/2 + sqrt(3)/2 N), mms4 = s (T/2 + sqrt(3)/6 N +
sqrt(2/3) R): the base triangle mms1-mms2-mms3 lies in the local horizontal plane, mms4 is the apex radially
outward. Each velocity is parallel to mms1's with the speed that gives mms1's two-body orbital energy (equal
periods). mms2..mms4 are integrated backwards to the epoch under the scenario's truth force model (seed
Table 1: JGM-2 21x21, Sun, Moon, drag, SRP; DOP853 at the truth propagator's tolerances), so the truth run
meets the tetrahedron at the first apogee. A two-body back-propagation would not: at the 1.2-Re perigee J2
makes equal osculating energies unequal mean periods (the printout shows those states flown two-body).

Maneuvers (per spacecraft, identical for the four): M1 along -V starts ``margin_s`` after the last
spacecraft descends through 15 Re after the first apogee; M2 along +V ends ``margin_s`` before the first
spacecraft ascends through 15 Re after the next perigee. Equal delta-v magnitudes, so M2 restores the
period M1 lowered (mms1's second apogee comes 20 s later than without the pair, 30-km case); being common
to the four, the pair leaves the tetrahedron essentially as it was (the printout measures it). The
crossings come from the truth trajectories, each burn's duration from the rocket equation for the chosen
delta-v at the mass it starts with.

Thruster figures (assumptions, not published MMS numbers): 4 x 4.4 N (1-lbf class) hydrazine thrusters
firing together, 17.6 N; Isp 229 s (typical of that class in steady state); mass 1140 kg (the seeds'
MMS figure). Burn starts are on whole 10-s marks (the GN&C averaging grid), durations whole seconds.

Phase 2a (MMS1 alone): the last two apogee-raising burns, 21 -> 23 -> 25 Re at 1.2 Re perigee, each along
+V and centred on the truth perigee, durations root-found so that the apogee radius that follows in the truth
dynamics is the target (finite-burn losses included).
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from nodes.astro import forces  # noqa: E402
from nodes.astro.constants import G0, MU_EARTH, RE  # noqa: E402
from nodes.astro.elements import cartesian_to_keplerian, keplerian_to_cartesian  # noqa: E402
from nodes.astro.maneuvers import FiniteBurn  # noqa: E402
from nodes.astro.propagators import (  # noqa: E402
    TRUTH_ATOL_POS,
    TRUTH_ATOL_VEL,
    TRUTH_RTOL,
    TruthPropagator,
    TruthSpacecraft,
)
from nodes.astro.spacecraft import SpacecraftProperties  # noqa: E402
from nodes.astro.time import Epoch  # noqa: E402

EPOCH = "2017-05-15T00:00:00"
PERIGEE_RE = 1.2
APOGEE_RE = 25.0
ANGLES_DEG = (28.0, 10.0, 150.0)  # i, RAAN, argp
ROI_RE = 15.0  # Phase 2b science region and receiver power limit (seed Table 2)
START_RE = 15.0  # Phase 2b runs start descending through this radius, before the first perigee
THRUST_N = 17.6
ISP_S = 229.0
MASS_KG = 1140.0
NAMES = ("mms1", "mms2", "mms3", "mms4")
TWO_BODY = forces.ForceModelConfig(0, 0, (), "de421", None, False, False)
EPOCH_GPS = Epoch.from_iso(EPOCH, "GPS")


@dataclass(frozen=True)
class FormationCase:
    file: str
    side_m: float
    dv_m_per_s: float  # each of M1 and M2
    margin_s: float  # M1 start after / M2 end before the 15-Re crossings
    duration_s: float = 550800.0  # 6.375 days: the third perigee pass and the climb out after it


CASES = (
    FormationCase("phase2b_30km", 30e3, 2.0, 300.0),
    FormationCase("phase2b_400km", 400e3, 8.0, 600.0),
)


# ---- orbit and formation geometry ------------------------------------------------------------------
def ellipse(perigee_re: float, apogee_re: float) -> tuple[float, float]:
    """Semi-major axis (m) and eccentricity from perigee and apogee radii (Earth radii)."""
    return 0.5 * (perigee_re + apogee_re) * RE, (apogee_re - perigee_re) / (apogee_re + perigee_re)


def period_s(a_m: float) -> float:
    return 2.0 * math.pi * math.sqrt(a_m**3 / MU_EARTH)


REF_PERIOD_S = period_s(ellipse(PERIGEE_RE, APOGEE_RE)[0])


def inbound_true_anomaly_deg(radius_re: float, apogee_re: float = APOGEE_RE) -> float:
    """Osculating true anomaly (deg, in (180, 360)) where the reference ellipse descends through radius_re."""
    a, e = ellipse(PERIGEE_RE, apogee_re)
    cos_nu = (a * (1.0 - e * e) / (radius_re * RE) - 1.0) / e
    return 360.0 - math.degrees(math.acos(cos_nu))


def reference_state(apogee_re: float = APOGEE_RE, nu_deg: float = 0.0) -> np.ndarray:
    """(6,) EME2000 state of the reference orbit at the epoch, at true anomaly nu_deg (0: perigee)."""
    r, v = keplerian_to_cartesian(*ellipse(PERIGEE_RE, apogee_re), *np.radians([*ANGLES_DEG, nu_deg]))
    return np.concatenate([r, v])


START_NU_DEG = inbound_true_anomaly_deg(START_RE)


def tetrahedron_offsets(side_m: float, r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(4, 3) EME2000 offsets from mms1 of a regular tetrahedron (module docstring) at the state (r, v)."""
    R = r / np.linalg.norm(r)
    N = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    T = np.cross(N, R)
    rtn = np.array(
        [[0, 0, 0], [0, 1, 0], [0, 0.5, math.sqrt(3) / 2], [math.sqrt(2 / 3), 0.5, math.sqrt(3) / 6]]
    )
    return side_m * rtn @ np.array([R, T, N])


def formation_initial_states(side_m: float) -> tuple[np.ndarray, float]:
    """(4, 6) EME2000 states at the epoch: mms1 the reference orbit at the inbound 15-Re point, the others
    placed so that at mms1's first apogee under the truth force model they form the tetrahedron (module
    docstring); and that apogee's time (s)."""
    x0 = reference_state(nu_deg=START_NU_DEG)
    t_apo = next(
        t for t, kind in apsides(propagate(x0[None], [[]], 0.8 * REF_PERIOD_S), 0) if kind == "apogee"
    )
    x1 = propagate(x0[None], [[]], t_apo).states(np.array([t_apo]))[0, 0]
    r1, v1 = x1[:3], x1[3:]
    r = r1 + tetrahedron_offsets(side_m, r1, v1)
    speed2 = v1 @ v1 + 2.0 * MU_EARTH * (1.0 / np.linalg.norm(r, axis=1) - 1.0 / np.linalg.norm(r1))
    v = v1 / np.linalg.norm(v1) * np.sqrt(speed2)[:, None]
    states = np.concatenate([r, v], axis=1)
    states[1:] = truth_backward(states[1:], t_apo)
    states[0] = x0  # mms1 is the reference orbit exactly
    return states, t_apo


def truth_backward(states: np.ndarray, t_from: float) -> np.ndarray:
    """(n, 6) states at t = 0 from states at ``t_from`` under the truth force model, integrated backwards
    (DOP853, the truth propagator's tolerances; no burns)."""
    fm = forces.ForceModel(forces.truth_default(), EPOCH_GPS, chunk_s=t_from + 86400.0)
    p = SpacecraftProperties(mass_kg=MASS_KG)
    n = len(states)
    cd_a, cr_a = np.full(n, p.cd * p.drag_area_m2 / p.mass_kg), np.full(n, p.cr * p.srp_area_m2 / p.mass_kg)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        Y = y.reshape(n, 6)
        return np.concatenate([Y[:, 3:], fm.accel(t, Y[:, :3], Y[:, 3:], cd_a, cr_a)], axis=1).ravel()

    atol = np.tile([TRUTH_ATOL_POS] * 3 + [TRUTH_ATOL_VEL] * 3, n)
    sol = solve_ivp(rhs, (t_from, 0.0), states.ravel(), method="DOP853", rtol=TRUTH_RTOL, atol=atol)
    return sol.y[:, -1].reshape(n, 6)


def side_lengths(positions: np.ndarray) -> np.ndarray:
    """The six pairwise distances (m) of four (4, 3) positions."""
    i, j = np.triu_indices(len(positions), 1)
    return np.linalg.norm(positions[i] - positions[j], axis=1)


# ---- burns -----------------------------------------------------------------------------------------
def burn_delta_v(duration_s: float, mass_kg: float) -> float:
    """Rocket equation: delta-v (m/s) of a burn of the scenario thrusters starting at ``mass_kg``."""
    flow = THRUST_N / (ISP_S * G0)
    return ISP_S * G0 * math.log(mass_kg / (mass_kg - flow * duration_s))


def burn_duration(dv: float, mass_kg: float) -> float:
    """Whole seconds of burn giving the delta-v closest to ``dv`` (m/s) from ``mass_kg``."""
    exact = mass_kg * (1.0 - math.exp(-dv / (ISP_S * G0))) / (THRUST_N / (ISP_S * G0))
    return float(round(exact))


def mass_after(duration_s: float, mass_kg: float) -> float:
    return mass_kg - THRUST_N / (ISP_S * G0) * duration_s


def burn(start_s: float, duration_s: float, sign: float, kind: str = "formation_maintenance") -> FiniteBurn:
    return FiniteBurn(start_s, duration_s, THRUST_N, ISP_S, np.array([sign, 0.0, 0.0]), "vnb", kind)


# ---- trajectories ----------------------------------------------------------------------------------
def propagate(
    states: np.ndarray,
    burns: list[list[FiniteBurn]],
    span_s: float,
    model=None,
    t0: float = 0.0,
    mass_kg: float = MASS_KG,
) -> TruthPropagator:
    """Truth (or ``model``) trajectories from ``states`` at model time ``t0`` over ``span_s``; the
    propagator's own times (``states(t)``) count from ``t0``, burns are given in model time."""
    props = SpacecraftProperties(mass_kg=mass_kg)
    shifted = [[replace(b, start_s=b.start_s - t0) for b in bs] for bs in burns]
    sc = [TruthSpacecraft(n, x, props, b) for n, x, b in zip(NAMES, states, shifted, strict=False)]
    return TruthPropagator(EPOCH_GPS + t0, model or forces.truth_default(), sc).propagate(span_s)


def radius_crossings(prop: TruthPropagator, level_m: float, step_s: float = 60.0) -> list[list[tuple]]:
    """Per spacecraft, the (t, +1 ascending | -1 descending) times where |r| crosses ``level_m``."""
    t = np.arange(0.0, prop.duration, step_s)
    out = []
    for i, rad in enumerate(np.linalg.norm(prop.states(t)[:, :, :3], axis=2)):
        f = lambda s, i=i: np.linalg.norm(prop.states(np.array([s]))[i, 0, :3]) - level_m  # noqa: E731
        k = np.flatnonzero(np.diff(np.sign(rad - level_m)))
        out.append([(brentq(f, t[j], t[j + 1], xtol=1e-6), int(np.sign(rad[j + 1] - rad[j]))) for j in k])
    return out


def apsides(prop: TruthPropagator, i: int, step_s: float = 60.0) -> list[tuple[float, str]]:
    """(t, 'perigee' | 'apogee') of spacecraft i: the zeros of r . v."""
    t = np.arange(0.0, prop.duration, step_s)
    rv = lambda s: float(np.dot(*prop.states(np.array([s]))[i, 0].reshape(2, 3)))  # noqa: E731
    x = prop.states(t)[i]
    g = np.einsum("nk,nk->n", x[:, :3], x[:, 3:])
    k = np.flatnonzero(np.diff(np.sign(g)))
    return [(brentq(rv, t[j], t[j + 1], xtol=1e-6), "perigee" if g[j] < 0 else "apogee") for j in k]


def ceil10(t: float) -> float:
    return 10.0 * math.ceil(t / 10.0)


def floor10(t: float) -> float:
    return 10.0 * math.floor(t / 10.0)


def design_formation(case: FormationCase) -> dict:
    """Initial states, burns (truth-model timing) and the timeline of one formation scenario."""
    states, t_apo = formation_initial_states(case.side_m)
    level = ROI_RE * RE
    T = REF_PERIOD_S
    coast = radius_crossings(propagate(states, [[]] * len(states), 1.5 * T), level)
    m1_start = ceil10(max(next(t for t, d in c if d < 0 and t > t_apo) for c in coast) + case.margin_s)
    m1_dur = burn_duration(case.dv_m_per_s, MASS_KG)
    mass2 = mass_after(m1_dur, MASS_KG)
    m2_dur = burn_duration(case.dv_m_per_s, mass2)
    after_m1 = radius_crossings(
        propagate(states, [[burn(m1_start, m1_dur, -1.0)]] * len(states), 1.5 * T), level
    )
    m2_start = floor10(
        min(next(t for t, d in c if d > 0 and t > m1_start) for c in after_m1) - case.margin_s - m2_dur
    )
    burns = [burn(m1_start, m1_dur, -1.0), burn(m2_start, m2_dur, +1.0)]
    return {
        "case": case,
        "states": states,
        "burns": burns,
        "dv": [burn_delta_v(m1_dur, MASS_KG), burn_delta_v(m2_dur, mass2)],
        "mass_before": [MASS_KG, mass2],
        "final_prop": propagate(states, [burns] * len(states), case.duration_s),
    }


def timeline(prop: TruthPropagator, burns: list[FiniteBurn], labels: list[str], start: str) -> list:
    """mms1's events (name, t): apsides, 15-Re crossings and burn starts/ends, in time order; ``start``
    names the starting point (e.g. "perigee"); a Phase 2b start (inbound at 15 Re) adds receiver notes."""
    gps_cut = start != "perigee"
    events = [(t, kind) for t, kind in apsides(prop, 0) if t > 1.0]
    for t, d in radius_crossings(prop, ROI_RE * RE)[0]:
        note = f" (receiver {'off' if d > 0 else 'on'})" if gps_cut else ""
        if t > 1.0:
            events.append((t, f"{'ascends' if d > 0 else 'descends'} through 15 Re{note}"))
    for b, label in zip(burns, labels, strict=True):
        events += [(b.start_s, f"{label} start"), (b.end_s, f"{label} end")]
    events += [(0.0, f"start ({start})"), (prop.duration, "end")]
    return [(name, t) for t, name in sorted(events, key=lambda e: e[0])]


PHASE2B_START = "descending through 15 Re, receiver on"


def first_perigee_s(prop: TruthPropagator) -> float:
    """mms1's first perigee (whole seconds): the Phase 2b verdicts start there (``analysis.settle_s``)."""
    return float(math.floor(next(t for t, kind in apsides(prop, 0) if kind == "perigee")))


def timeline_table(prop: TruthPropagator, events: list[tuple[str, float]]) -> str:
    rows = ["| event | time (s) | time (h) | radius (Re) |", "|---|---:|---:|---:|"]
    for name, t in events:
        r = np.linalg.norm(prop.states(np.array([t]))[0, 0, :3]) / RE
        rows.append(f"| {name} | {t:.0f} | {t / 3600:.2f} | {r:.3f} |")
    return "\n".join(rows)


def burn_lines(labels: list[str], d: dict) -> list[str]:
    return [
        f"{label}: start {b.start_s:.0f} s, {b.duration_s:.0f} s x {THRUST_N} N, Isp {ISP_S} s, VNB "
        f"{b.direction.tolist()}, mass {m:.3f} kg -> delta-v {dv:.4f} m/s"
        for label, b, dv, m in zip(labels, d["burns"], d["dv"], d["mass_before"], strict=True)
    ]


def report_formation(d: dict) -> None:
    case, prop, burns = d["case"], d["final_prop"], d["burns"]
    print(f"\n## {case.file}  (side {case.side_m / 1e3:g} km)")
    print("\n".join(burn_lines(["M1", "M2"], d)))
    print(timeline_table(prop, timeline(prop, burns, ["M1", "M2"], PHASE2B_START)))
    print(f"analysis.settle_s (mms1's first perigee): {first_perigee_s(prop):.0f} s")
    two_body = propagate(d["states"], [burns] * 4, case.duration_s, TWO_BODY)
    for t, kind in apsides(prop, 0):
        if kind == "apogee":
            for model, p in (("truth", prop), ("two-body", two_body)):
                sides = side_lengths(p.states(np.array([t]))[:, 0, :3]) / 1e3
                print(f"sides at apogee t={t:.0f} s ({model}): {np.array2string(sides, precision=3)} km")
    for t, _ in radius_crossings(prop, ROI_RE * RE)[0]:
        sides = side_lengths(prop.states(np.array([t]))[:, 0, :3]) / 1e3
        print(f"sides at 15-Re crossing t={t:.0f} s (truth): {np.array2string(sides, precision=1)} km")
    for i, name in enumerate(NAMES):
        radii = [
            np.linalg.norm(prop.states(np.array([t]))[i, 0, :3]) / RE
            for b in burns
            for t in (b.start_s, b.end_s)
        ]
        print(
            f"{name} radius at M1 start/end, M2 start/end: {np.array2string(np.array(radii), precision=3)} Re"
        )


# ---- Phase 2a --------------------------------------------------------------------------------------
def phase2a_design() -> dict:
    """MMS1 alone: AR1 (21 -> 23 Re) and AR2 (23 -> 25 Re) along +V centred on the truth perigee, each
    duration root-found so that the truth apogee radius that follows is the target."""
    x0 = reference_state(21.0)  # start at the perigee before AR1: one orbit (with GPS) to converge
    burns: list[FiniteBurn] = []
    masses = [MASS_KG]
    t_x, x = 0.0, x0
    for target_re in (23.0, 25.0):
        coast = propagate(x[None], [[]], 1.2 * REF_PERIOD_S, t0=t_x, mass_kg=masses[-1])
        t_p = t_x + next(t for t, kind in apsides(coast, 0) if kind == "perigee" and t > 3600.0)
        x_before = coast.states(np.array([t_p - 3600.0 - t_x]))[0, 0]  # 1 h before perigee

        def apogee_miss(dur: float, t_p=t_p, x=x_before, target_re=target_re) -> float:
            b = burn(t_p - dur / 2, dur, +1.0, "apogee_raising")
            p = propagate(x[None], [[b]], 0.7 * REF_PERIOD_S, t0=t_p - 3600.0, mass_kg=masses[-1])
            t_a = next(t for t, kind in apsides(p, 0) if kind == "apogee")
            return float(np.linalg.norm(p.states(np.array([t_a]))[0, 0, :3])) / RE - target_re

        dur = float(round(brentq(apogee_miss, 300.0, 4000.0, xtol=0.5)))
        burns.append(burn(floor10(t_p - dur / 2), dur, +1.0, "apogee_raising"))
        masses.append(mass_after(dur, masses[-1]))
        t_x = burns[-1].end_s
        after = propagate(
            x_before[None], [[burns[-1]]], t_x - (t_p - 3600.0), t0=t_p - 3600.0, mass_kg=masses[-2]
        )
        x = after.states(np.array([after.duration]))[0, 0]
    dvs = [burn_delta_v(b.duration_s, m) for b, m in zip(burns, masses, strict=False)]
    return {
        "state": x0,
        "burns": burns,
        "dv": dvs,
        "mass_before": masses[:2],
        "duration_s": floor10(t_x + 86400.0),
    }


PHASE2A_SETTLE_S = 3600.0


def report_phase2a(d: dict) -> None:
    print("\n## phase2a_apogee_raising  (MMS1 alone)")
    print("\n".join(burn_lines(["AR1", "AR2"], d)))
    prop = propagate(d["state"][None], [d["burns"]], d["duration_s"])
    print(timeline_table(prop, timeline(prop, d["burns"], ["AR1", "AR2"], "perigee")))


# ---- YAML ------------------------------------------------------------------------------------------
def keplerian_yaml(x: np.ndarray) -> str:
    k = cartesian_to_keplerian(x[:3], x[3:])
    a, e, *angles = (float(v) for v in k)
    deg = [float(np.degrees(v)) for v in angles]
    return (
        f"{{a_m: {a!r}, e: {e!r}, i_deg: {deg[0]!r}, raan_deg: {deg[1]!r}, argp_deg: {deg[2]!r}, "
        f"nu_deg: {deg[3]!r}}}"
    )


def reference_keplerian_yaml(apogee_re: float, nu_deg: float = 0.0) -> str:
    a, e = ellipse(PERIGEE_RE, apogee_re)
    i, raan, argp = ANGLES_DEG
    return (
        f"{{a_m: {a!r}, e: {e!r}, i_deg: {i!r}, raan_deg: {raan!r}, argp_deg: {argp!r}, nu_deg: {nu_deg!r}}}"
    )


def description_yaml(text: str) -> str:
    return (
        "description: >-\n"
        + textwrap.fill(text, 100, initial_indent="  ", subsequent_indent="  ", break_on_hyphens=False)
        + "\n"
    )


def burns_yaml(burns: list[FiniteBurn], labels: list[str], notes: list[str]) -> str:
    out = []
    for b, label, note in zip(burns, labels, notes, strict=True):
        out.append(f"      # {label}: {note}")
        out.append(
            f"      - {{label: {label}, kind: {b.kind}, start_s: {b.start_s!r}, duration_s: {b.duration_s!r}, "
            f"thrust_n: {b.thrust_n!r}, isp_s: {b.isp_s!r}, frame: vnb, direction: {[int(c) for c in b.direction]}}}"
        )
    return "\n".join(out)


HEADER = """\
# {title}
# Generated by `python scenarios/design/formation.py --write`; the design, its assumptions and the
# timeline are in scenarios/README.md. Units are in the field names (SI, degrees where _deg).
"""

COMMON = """\
epoch: "{epoch}"  # GPS time scale
duration_s: {duration!r}
seed: 1
truth:
  output_step_s: 10  # force model: seed Table 1 truth column (the default)
receiver:
  power_limit_re: {power}
uso_clock:
  case: baseline  # seed Table 5, baseline MMS clock
accelerometer:
  case: baseline  # seed Table 7 baseline (10 % of the Table 6 1-sigma values)
analysis:
  settle_s: {settle!r}  # {settle_note}
spacecraft:
"""


def formation_yaml(d: dict, names: tuple[str, ...], file: str, title: str, description: str) -> str:
    case, burns = d["case"], d["burns"]

    def notes(i: int) -> list[str]:
        out = []
        for label, b, dv in zip(("M1", "M2"), burns, d["dv"], strict=True):
            r0, r1 = (
                np.linalg.norm(d["final_prop"].states(np.array([t]))[i, 0, :3]) / RE
                for t in (b.start_s, b.end_s)
            )
            way = "descending after the first apogee" if label == "M1" else "ascending after the perigee"
            out.append(f"{dv:.4f} m/s (rocket equation), {r0:.3f} -> {r1:.3f} Re (truth), {way}")
        return out

    text = HEADER.format(title=title) + f"name: {file}\n{description_yaml(description)}"
    text += COMMON.format(
        epoch=EPOCH,
        duration=case.duration_s,
        power="15.0  # Phase 2b: receiver off above 15 Re (seed Table 2)",
        settle=first_perigee_s(d["final_prop"]),
        settle_note="verdicts from mms1's first perigee: the filter has tracked the pass in from 15 Re",
    )
    for i, name in enumerate(names):
        init = reference_keplerian_yaml(APOGEE_RE, START_NU_DEG) if i == 0 else keplerian_yaml(d["states"][i])
        text += f"  - name: {name}\n    initial:\n      keplerian: {init}\n"
        text += f"    properties: {{mass_kg: {MASS_KG!r}}}\n    burns:\n{burns_yaml(burns, ['M1', 'M2'], notes(i))}\n"
    return text


def phase2a_yaml(d: dict) -> str:
    notes = []
    for dv, target in zip(d["dv"], (23, 25), strict=True):
        notes.append(
            f"{dv:.4f} m/s (rocket equation) centred on perigee, raises the apogee to {target} Re (truth)"
        )
    text = HEADER.format(
        title="Phase 2a: the last two apogee-raising maneuvers (21 -> 23 -> 25 Re), MMS1 alone."
    )
    text += "name: phase2a_apogee_raising\n" + description_yaml(
        "Seed 000 Phase 2a: MMS1 from the perigee of the 1.2 x 21 Re orbit, AR1 at the next perigee "
        "(-> 23 Re), AR2 at the one after (-> 25 Re), one day past AR2. The receiver is always on; the "
        "perigee burns are tracked."
    )
    text += COMMON.format(
        epoch=EPOCH,
        duration=d["duration_s"],
        power="null  # always on: Table 2's 15-Re cut is Phase 2b's; the seed's AR burns have GPS",
        settle=PHASE2A_SETTLE_S,
        settle_note="the first hour at perigee (8-12 SVs): convergence from Table 3/4's initial errors",
    )
    text += f"  - name: mms1\n    initial:\n      keplerian: {reference_keplerian_yaml(21.0)}\n"
    text += f"    properties: {{mass_kg: {MASS_KG!r}}}\n    burns:\n{burns_yaml(d['burns'], ['AR1', 'AR2'], notes)}\n"
    return text


def write_all(designs: list[dict], p2a: dict) -> None:
    by_file = {d["case"].file: d for d in designs}
    d30, d400 = by_file["phase2b_30km"], by_file["phase2b_400km"]
    base = (
        "Seed 000 Phase 2b, 1.2 x 25 Re, from the inbound 15-Re crossing (the filter tracks a whole "
        "perigee pass before the first coast): "
    )
    files = {
        "phase2b_30km": formation_yaml(
            d30,
            NAMES,
            "phase2b_30km",
            "Phase 2b, 30-km tetrahedron: the seed's baseline, four spacecraft.",
            base
            + "the baseline, a 30-km regular tetrahedron at the first apogee, M1 after leaving and M2 before re-entering "
            "the 15-Re science region (2 m/s each), through the ~50-h coast until GPS returns.",
        ),
        "phase2b_30km_mms1": formation_yaml(
            d30,
            ("mms1",),
            "phase2b_30km_mms1",
            "Phase 2b, 30-km case, MMS1 alone (the mms1 entry of phase2b_30km.yaml).",
            base + "MMS1 of the 30-km formation alone: M1 and M2 of 2 m/s, the ~50-h coast, GPS return.",
        ),
        "phase2b_400km": formation_yaml(
            d400,
            NAMES,
            "phase2b_400km",
            "Phase 2b, 400-km tetrahedron, four spacecraft (8-m/s maneuvers).",
            base + "a 400-km regular tetrahedron at the first apogee, M1 and M2 of 8 m/s, through the ~50-h "
            "coast until GPS returns.",
        ),
        "phase2a_apogee_raising": phase2a_yaml(p2a),
    }
    for name, text in files.items():
        (ROOT / "scenarios" / f"{name}.yaml").write_text(text)
        print(f"wrote scenarios/{name}.yaml")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--write", action="store_true", help="rewrite scenarios/phase2*.yaml")
    args = parser.parse_args()
    designs = [design_formation(c) for c in CASES]
    for d in designs:
        report_formation(d)
    p2a = phase2a_design()
    report_phase2a(p2a)
    if args.write:
        write_all(designs, p2a)
