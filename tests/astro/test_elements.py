"""Elements: conversions, Kepler's equation, two-body propagation, Brouwer-Lyddane mean SMA vs Orekit."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from nodes.astro.constants import MU_EARTH, R_EARTH
from nodes.astro.elements import (
    JGM2_ZONALS,
    brouwer_lyddane_mean_elements,
    brouwer_lyddane_mean_sma,
    brouwer_lyddane_to_cartesian,
    cartesian_to_keplerian,
    kepler_propagate,
    keplerian_to_cartesian,
    mean_to_true_anomaly,
    solve_kepler,
    true_to_mean_anomaly,
)
from nodes.astro.gravity import load_coefficients

ORACLE = json.loads((Path(__file__).parent / "oracle_bl.json").read_text())  # provenance inside


def oracle_states(case: str) -> tuple[np.ndarray, ...]:
    states = ORACLE["cases"][case]["states"]
    pick = lambda key: np.array([s[key] for s in states])  # noqa: E731
    return (
        pick("t_s"),
        pick("pos_m"),
        pick("vel_mps"),
        pick("bl_mean_sma_m"),
        pick("bl_mean_e"),
        pick("bl_mean_i_deg"),
    )


def random_elements(n: int, seed: int) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    e = np.concatenate([[0.0, 1e-9, 0.9084, 0.99], rng.uniform(0.0, 0.95, n - 4)])
    a = rng.uniform(7.0e6, 1.6e8, n)
    i = np.concatenate([[0.3, 1e-9, 0.4887, math.pi - 1e-3], rng.uniform(0.0, math.pi, n - 4)])
    return a, e, i, *rng.uniform(0.0, 2 * math.pi, (3, n))


def test_keplerian_round_trip():
    a, e, i, raan, argp, nu = random_elements(300, 11)
    r, v = keplerian_to_cartesian(a, e, i, raan, argp, nu)
    k = cartesian_to_keplerian(r, v)
    r2, v2 = keplerian_to_cartesian(*k)
    assert np.all(np.linalg.norm(r2 - r, axis=1) < 1e-9 * np.linalg.norm(r, axis=1))
    assert np.all(np.linalg.norm(v2 - v, axis=1) < 1e-9 * np.linalg.norm(v, axis=1))
    ok = (e > 1e-6) & (i > 1e-6) & (i < math.pi - 1e-6)  # angles defined
    assert (
        np.allclose(k.a, a, rtol=1e-11)
        and np.allclose(k.e, e, atol=1e-12)
        and np.allclose(k.i, i, atol=1e-12)
    )
    for got, want in ((k.raan, raan), (k.argp, argp), (k.nu, nu)):
        assert np.abs(np.angle(np.exp(1j * (got[ok] - want[ok])))).max() < 1e-9
    # the oracle's initial elements (EME2000) give its initial state
    r0, v0 = keplerian_to_cartesian(83553600.0, 0.9084, *np.radians([28.0, 10.0, 150.0, 0.0]))
    _, pos, vel, *_ = oracle_states("L0")
    assert np.linalg.norm(r0 - pos[0]) < 1e-6 and np.linalg.norm(v0 - vel[0]) < 1e-9


def test_kepler_equation_and_anomalies():
    rng = np.random.default_rng(12)
    m = rng.uniform(-20.0, 20.0, 2000)
    e = np.concatenate([[0.0, 0.9084, 0.999, 0.999999], rng.uniform(0.0, 0.999, 1996)])
    ecc = solve_kepler(m, e)
    assert np.abs(ecc - e * np.sin(ecc) - m).max() < 2e-14 * 20
    assert np.abs(true_to_mean_anomaly(mean_to_true_anomaly(m, e), e) - m).max() < 1e-9
    with pytest.raises(ValueError, match=r"1\.0"):
        solve_kepler(0.1, 1.0)


def test_kepler_propagate_matches_orekit_point_mass():
    t, pos, vel, *_ = oracle_states("L0")  # Orekit DP853, dP = 1e-7 m, 3 days
    r, v = kepler_propagate(pos[0], vel[0], t)
    assert np.linalg.norm(r - pos, axis=1).max() < 0.005  # m (measured: 0.65 mm)
    assert np.linalg.norm(v - vel, axis=1).max() < 5e-6
    # and an independent analytic path: elements, mean anomaly n t, back
    k = cartesian_to_keplerian(pos[0], vel[0])
    m = true_to_mean_anomaly(k.nu, k.e) + np.sqrt(MU_EARTH / k.a**3) * t
    r2, _ = keplerian_to_cartesian(k.a, k.e, k.i, k.raan, k.argp, mean_to_true_anomaly(m, k.e))
    assert np.linalg.norm(r2 - r, axis=1).max() < 1e-3


def test_kepler_propagate_conservation_and_reversibility():
    a, e, i, raan, argp, nu = random_elements(200, 13)
    r0, v0 = keplerian_to_cartesian(a, e, i, raan, argp, nu)
    hyp_r, hyp_v = np.array([[7.0e6, 0.0, 0.0]]), np.array([[0.0, 12.0e3, 1.0e3]])  # e > 1
    r0, v0 = np.vstack([r0, hyp_r]), np.vstack([v0, hyp_v])
    dt = np.random.default_rng(14).uniform(-3.0e5, 3.0e5, len(r0))
    r1, v1 = kepler_propagate(r0, v0, dt)

    def energy(r, v):
        return 0.5 * np.sum(v * v, axis=1) - MU_EARTH / np.linalg.norm(r, axis=1)

    assert np.all(np.abs(energy(r1, v1) / energy(r0, v0) - 1.0) < 1e-12)
    h0, h1 = np.cross(r0, v0), np.cross(r1, v1)
    assert np.all(np.linalg.norm(h1 - h0, axis=1) < 1e-12 * np.linalg.norm(h0, axis=1))
    rb = kepler_propagate(r1, v1, -dt)[0]
    assert np.linalg.norm(rb - r0, axis=1).max() < 1e-3  # m, over up to ~40 revolutions
    assert kepler_propagate(r0[0], v0[0], 0.0)[0] == pytest.approx(r0[0], abs=1e-9)


def test_jgm2_zonals_are_the_shipped_field():
    c = load_coefficients(degree=5).c
    assert np.allclose(
        JGM2_ZONALS, [-math.sqrt(2 * n + 1) * c[n, 0] for n in range(2, 6)], rtol=1e-15, atol=0
    )
    zonals = ORACLE["mean_elements"]["zonals_unnormalized"]
    assert np.allclose(JGM2_ZONALS, [zonals[f"J{n}"] for n in range(2, 6)], rtol=1e-15, atol=0)


@pytest.mark.parametrize("case", ["L1", "BL_floor_J2J5", "L0"])
def test_brouwer_lyddane_matches_orekit(case):
    _, pos, vel, sma, ecc, inc_deg = oracle_states(case)
    mean = brouwer_lyddane_mean_elements(pos, vel)
    far = np.linalg.norm(pos, axis=1) > 3 * R_EARTH
    assert np.abs(mean.a - sma)[far].max() <= 1.0  # the requirement's domain (measured: 1.2e-6 m)
    assert np.abs(mean.a - sma).max() < 1e-3  # and near perigee too (measured: 4.7e-6 m)
    assert np.abs(mean.e - ecc).max() < 1e-12
    assert np.abs(np.degrees(mean.i) - inc_deg).max() < 1e-10
    iterations = [s["bl_iterations"] for s in ORACLE["cases"][case]["states"]]
    assert np.abs(mean.iterations - iterations).max() <= 1
    assert np.array_equal(brouwer_lyddane_mean_sma(pos[:3], vel[:3]), mean.a[:3])


def test_mean_elements_map_back_to_the_state():
    _, pos, vel, *_ = oracle_states("L1")
    mean = brouwer_lyddane_mean_elements(pos, vel)
    r, v = brouwer_lyddane_to_cartesian(mean)
    assert np.linalg.norm(r - pos, axis=1).max() < 1e-3  # the 1-mm round trip
    assert np.linalg.norm(v - vel, axis=1).max() < 1e-6
    # vectorised over a (2, n) block and scalar-like (3,) input
    block = brouwer_lyddane_mean_sma(pos[:10].reshape(2, 5, 3), vel[:10].reshape(2, 5, 3))
    assert block.shape == (2, 5) and np.allclose(block.ravel(), mean.a[:10], rtol=0, atol=1e-9)
    assert np.ndim(brouwer_lyddane_mean_sma(pos[4], vel[4])) == 0


def test_bad_states_are_rejected():
    with pytest.raises(ValueError, match="-5"):
        keplerian_to_cartesian(7.0e6, [0.1, -5.0], 0.1, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="elliptic"):
        brouwer_lyddane_mean_sma(np.array([7.0e6, 0, 0]), np.array([0.0, 12.0e3, 0]))
    with pytest.raises(ValueError, match="rectilinear"):
        cartesian_to_keplerian(np.array([7.0e6, 0, 0]), np.array([1.0e3, 0, 0]))
