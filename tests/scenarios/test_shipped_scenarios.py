"""The shipped scenario files say what scenarios/README.md says they do.

Checked independently of scenarios/design/formation.py (which wrote the files): the orbits and the
formation with the scenario's own truth force model (nodes.astro.propagators.TruthPropagator, the model the
emulator's truth node flies), the reference orbit with two-body elements and ``kepler_propagate``, burn sizes
with the rocket equation and against vis-viva, and the README's timeline tables against the trajectories.
"""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.optimize import brentq

from nodes.astro.constants import G0, MU_EARTH, RE
from nodes.astro.elements import cartesian_to_keplerian, kepler_propagate
from nodes.astro.propagators import TruthPropagator
from nodes.astro.time import Epoch
from nodes.scenario import Scenario, load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
REQUIRED = ("phase2b_30km", "phase2b_30km_mms1", "phase2b_400km", "phase2a_apogee_raising")
PHASE2B = ("phase2b_30km", "phase2b_30km_mms1", "phase2b_400km")
SIDE_M = {"phase2b_30km": 30e3, "phase2b_400km": 400e3}
DV_RANGE = {"phase2b_30km": (1.0, 3.0), "phase2b_30km_mms1": (1.0, 3.0), "phase2b_400km": (6.0, 11.0)}
ROI_M = 15.0 * RE


@functools.cache
def scenario(name: str) -> Scenario:
    return load_scenario(SCENARIOS / f"{name}.yaml")


@functools.cache
def truth(name: str, span_s: float) -> TruthPropagator:
    """The scenario's truth trajectories (its force model, spacecraft properties and burns) over span_s."""
    s = scenario(name)
    return TruthPropagator(s.epoch, s.truth_force_model, list(s.spacecraft)).propagate(span_s)


def radius(prop: TruthPropagator, i: int, t: float) -> float:
    return float(np.linalg.norm(prop.states(np.array([t]))[i, 0, :3]))


def radial_rate(prop: TruthPropagator, i: int, t: float) -> float:
    x = prop.states(np.array([t]))[i, 0]
    return float(x[:3] @ x[3:]) / np.linalg.norm(x[:3])


def apsides(prop: TruthPropagator, i: int, kind: str) -> list[float]:
    """Times of spacecraft i's perigees or apogees (zeros of r . v) inside the propagation."""
    t = np.arange(0.0, prop.duration, 60.0)
    x = prop.states(t)[i]
    g = np.einsum("nk,nk->n", x[:, :3], x[:, 3:])
    want = -1 if kind == "perigee" else 1  # sign of r . v before the apsis
    k = np.flatnonzero((np.sign(g[:-1]) == want) & (np.sign(g[1:]) == -want))
    return [brentq(lambda s: radial_rate(prop, i, s), t[j], t[j + 1], xtol=1e-6) for j in k]


def crossing(prop: TruthPropagator, i: int, level_m: float, t0: float, t1: float) -> float:
    return brentq(lambda s: radius(prop, i, s) - level_m, t0, t1, xtol=1e-6)


def sides(prop: TruthPropagator, t: float) -> np.ndarray:
    r = prop.states(np.array([t]))[:, 0, :3]
    i, j = np.triu_indices(len(r), 1)
    return np.linalg.norm(r[i] - r[j], axis=1)


def rocket_dvs(sc) -> list[float]:
    """Each burn's delta-v (m/s) from the rocket equation, the mass falling burn after burn."""
    mass, out = sc.properties.mass_kg, []
    for b in sc.burns:
        used = b.thrust_n / (b.isp_s * G0) * b.duration_s
        out.append(b.isp_s * G0 * math.log(mass / (mass - used)))
        mass -= used
    return out


# ---- loading ---------------------------------------------------------------------------------------
def test_the_required_scenarios_are_shipped() -> None:
    assert set(REQUIRED) <= {p.stem for p in SCENARIOS.glob("*.yaml")}


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_scenario_loads(path: Path) -> None:
    s = load_scenario(path)
    assert s.name == path.stem
    assert s.epoch == Epoch.from_iso("2017-05-15T00:00:00", "GPS")
    for sc in s.spacecraft:
        assert sc.burns and len(sc.burn_labels) == len(sc.burns)
        for section in ("uso_clock", "accelerometer", "receiver", "gps", "geons"):
            s.model_params(sc.name, section)  # every model section builds


def test_mms1_alone_is_the_formation_mms1() -> None:
    four = yaml.safe_load((SCENARIOS / "phase2b_30km.yaml").read_text())
    one = yaml.safe_load((SCENARIOS / "phase2b_30km_mms1.yaml").read_text())
    assert one["spacecraft"] == four["spacecraft"][:1]
    ignore = {"name", "description", "spacecraft"}
    assert {k: v for k, v in one.items() if k not in ignore} == {
        k: v for k, v in four.items() if k not in ignore
    }


# ---- orbit and formation ---------------------------------------------------------------------------
@pytest.mark.parametrize("name", PHASE2B)
def test_mms1_starts_on_the_1p2_by_25_re_reference_orbit_inbound_at_15_re(name: str) -> None:
    """The run starts as the receiver switches on, descending through 15 Re, so that the filter tracks a
    whole perigee pass before the first coast; the verdicts start at the first perigee."""
    s = scenario(name)
    x0 = s.spacecraft_named("mms1").initial_state
    k = cartesian_to_keplerian(x0[:3], x0[3:])
    assert k.a * (1 - k.e) / RE == pytest.approx(1.2, rel=1e-12)
    assert k.a * (1 + k.e) / RE == pytest.approx(25.0, rel=1e-12)
    assert np.degrees([k.i, k.raan, k.argp]) == pytest.approx([28.0, 10.0, 150.0], abs=1e-9)
    assert np.linalg.norm(x0[:3]) / RE == pytest.approx(15.0, rel=1e-12) and x0[:3] @ x0[3:] < 0  # inbound
    n = math.sqrt(MU_EARTH / k.a**3)
    ecc = 2 * math.atan(math.sqrt((1 - k.e) / (1 + k.e)) * math.tan(k.nu / 2))
    to_perigee = (2 * math.pi - (ecc - k.e * math.sin(ecc)) % (2 * math.pi)) / n  # two-body
    r, _ = kepler_propagate(x0[:3], x0[3:], to_perigee)
    assert np.linalg.norm(r) / RE == pytest.approx(1.2, rel=1e-9)
    r, _ = kepler_propagate(x0[:3], x0[3:], to_perigee + math.pi / n)
    assert np.linalg.norm(r) / RE == pytest.approx(25.0, rel=1e-9)
    prop = truth(name, s.duration_s)
    first_perigee = apsides(prop, 0, "perigee")[0]
    assert 8 * 3600 < first_perigee < 10 * 3600
    assert s.settle_s == math.floor(first_perigee)


@pytest.mark.parametrize("name", list(SIDE_M))
def test_regular_tetrahedron_at_the_first_apogee_in_the_truth_dynamics(name: str) -> None:
    prop = truth(name, 200_000.0)  # before M1
    t_apo = apsides(prop, 0, "apogee")[0]
    assert 40 * 3600 < t_apo < 45 * 3600
    np.testing.assert_allclose(sides(prop, t_apo), SIDE_M[name], rtol=1e-3)
    assert (
        24.5 < radius(prop, 0, t_apo) / RE < 25.5
    )  # the Moon and J2 move it off two-body's 25 (+0.006 here)


@pytest.mark.parametrize("name", list(SIDE_M))
def test_the_maneuvers_keep_the_tetrahedron_for_the_second_apogee(name: str) -> None:
    prop = truth(name, scenario(name).duration_s)
    t_apo = apsides(prop, 0, "apogee")[1]
    assert t_apo > scenario(name).spacecraft[0].burns[1].end_s
    np.testing.assert_allclose(sides(prop, t_apo), SIDE_M[name], rtol=0.03)


# ---- maneuvers -------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", PHASE2B)
def test_m1_right_after_leaving_and_m2_right_before_reentering_the_science_region(name: str) -> None:
    s = scenario(name)
    prop = truth(name, s.duration_s)
    for i, sc in enumerate(s.spacecraft):
        m1, m2 = sc.burns
        assert sc.burn_labels == ("M1", "M2")
        assert {m1.kind, m2.kind} == {"formation_maintenance"}
        apogee, perigee = apsides(prop, i, "apogee")[0], apsides(prop, i, "perigee")[1]
        assert apogee < m1.start_s < m1.end_s < perigee < m2.start_s
        for t in (m1.start_s, m1.end_s, m2.start_s, m2.end_s):
            assert 14.0 * RE < radius(prop, i, t) < ROI_M, (sc.name, t)
        assert radial_rate(prop, i, m1.start_s) < 0 < radial_rate(prop, i, m2.end_s)
        exit_roi = crossing(prop, i, ROI_M, apogee, m1.start_s)
        reenter = crossing(prop, i, ROI_M, m2.end_s, m2.end_s + 3600.0)
        assert 0 < m1.start_s - exit_roi < 1200.0  # "immediately after exiting"
        assert 0 < reenter - m2.end_s < 1200.0  # "immediately before re-entering"
        gps_back = crossing(prop, i, ROI_M, apsides(prop, i, "apogee")[1], apsides(prop, i, "perigee")[2])
        assert 45 * 3600 < gps_back - reenter < 52 * 3600  # the ~50-h coast without GPS, inside the run
        assert s.duration_s > gps_back + 6 * 3600


@pytest.mark.parametrize("name", PHASE2B)
def test_burn_delta_v_in_the_seed_range(name: str) -> None:
    s = scenario(name)
    prop = truth(name, s.duration_s)
    lo, hi = DV_RANGE[name]
    for i, sc in enumerate(s.spacecraft):
        dvs = rocket_dvs(sc)
        assert all(lo <= dv <= hi for dv in dvs), dvs
        for b, dv in zip(sc.burns, dvs, strict=True):  # the truth's integrated thrust agrees
            integrated = np.diff(prop.thrust_delta_v(np.array([b.start_s, b.end_s]))[i], axis=0)
            assert np.linalg.norm(integrated) == pytest.approx(dv, rel=2e-4)


def test_phase2a_raises_the_apogee_21_23_25_re_with_perigee_burns_while_gps_is_on() -> None:
    s = scenario("phase2a_apogee_raising")
    (sc,) = s.spacecraft
    ar1, ar2 = sc.burns
    assert sc.burn_labels == ("AR1", "AR2") and {ar1.kind, ar2.kind} == {"apogee_raising"}
    assert s.model_params("mms1", "receiver").power_limit_re is None  # GPS available, no power cut
    assert ar2.end_s + 12 * 3600 < s.duration_s
    prop = truth("phase2a_apogee_raising", ar2.end_s + 0.6 * 240_000.0)
    perigees, apogees = apsides(prop, 0, "perigee"), apsides(prop, 0, "apogee")
    assert radius(prop, 0, 0.0) / RE == pytest.approx(1.2, rel=1e-9)
    assert radius(prop, 0, apogees[0]) / RE == pytest.approx(21.0, abs=0.2)
    for b, t_p, t_a, target in zip((ar1, ar2), perigees[1:], apogees[1:], (23.0, 25.0), strict=True):
        assert abs(0.5 * (b.start_s + b.end_s) - t_p) < 60.0  # centred on perigee
        assert radius(prop, 0, t_a) / RE == pytest.approx(target, abs=0.05)
    # finite burns need more than the impulsive vis-viva delta-v at 1.2 Re, but not much more
    rp = 1.2 * RE
    vp = [math.sqrt(MU_EARTH * (2 / rp - 2 / (rp + ra * RE))) for ra in (21.0, 23.0, 25.0)]
    for dv, impulsive in zip(rocket_dvs(sc), np.diff(vp), strict=True):
        assert impulsive < dv < 1.15 * impulsive


# ---- README ----------------------------------------------------------------------------------------
def readme_timeline(name: str) -> dict[str, tuple[float, float]]:
    """The README's timeline rows of one scenario: event -> (time s, radius Re)."""
    text = (SCENARIOS / "README.md").read_text()
    section = text.split(f"### {name}.yaml", 1)[1].split("\n### ", 1)[0]
    rows = re.findall(r"^\| ([^|]+?) \| (\d+) \| [\d.]+ \| ([\d.]+) \|$", section, flags=re.M)
    return {event: (float(t), float(r)) for event, t, r in rows}


@pytest.mark.parametrize("name", REQUIRED)
def test_the_readme_timeline_is_the_scenario(name: str) -> None:
    s = scenario(name)
    rows = readme_timeline(name)
    prop = truth(name, s.duration_s)
    for label, b in zip(s.spacecraft[0].burn_labels, s.spacecraft[0].burns, strict=True):
        assert rows[f"{label} start"][0] == b.start_s
        assert rows[f"{label} end"][0] == b.end_s
    assert rows["end"][0] == s.duration_s
    for event, (t, r) in rows.items():
        assert radius(prop, 0, min(t, s.duration_s)) / RE == pytest.approx(r, abs=0.0015), event
        if "15 Re" in event:
            assert r == pytest.approx(15.0, abs=1e-9)
