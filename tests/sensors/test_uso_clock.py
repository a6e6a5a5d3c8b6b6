"""USO truth clock (seed 000 eqs. 1-8, Tables 4-5)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nodes.roles.truth_world.uso_clock import (
    TABLE5_CASES,
    UsoClockParams,
    UsoTruthClock,
    clock_noise_covariance,
    clock_noise_factor,
    clock_transition_matrix,
)


@pytest.mark.parametrize("case", sorted(TABLE5_CASES))
@pytest.mark.parametrize("dt", [1.0, 10.0, 30.0, 600.0])
def test_eq7_factor_reproduces_eq6_covariance(case: str, dt: float) -> None:
    q = UsoClockParams.from_mapping({"case": case}).q
    factor = clock_noise_factor(*q, dt)
    assert np.all(np.tril(factor, -1) == 0.0)
    np.testing.assert_allclose(factor @ factor.T, clock_noise_covariance(*q, dt), rtol=1e-13, atol=0.0)


def _overlapping_adev(x: np.ndarray, m: int, tau0: float) -> float:
    d2 = x[2 * m :] - 2 * x[m:-m] + x[: -2 * m]
    return math.sqrt(np.mean(d2**2) / (2 * (m * tau0) ** 2))


def test_allan_deviation_matches_h0_and_h_minus2() -> None:
    """sigma_y^2(tau) = h0/(2 tau) + (2 pi^2/3) h-2 tau for white + random-walk frequency noise."""
    p = UsoClockParams(drift0=0.0, drift_rate0=0.0, q3=0.0, b1=0.0, b3=0.0)
    clock = UsoTruthClock(p, np.random.default_rng(20240607), step_s=10.0)
    _, x = clock.grid(10.0 * 1_000_000)
    # tau = 10 s: white FM dominates, ~1e6 terms (2 % >> 4 sigma); tau = 1e4 s: random walk dominates,
    # ~1000 independent second differences (spread of the deviation over seeds 1.6 %, bound 8 %).
    for m, tol in ((1, 0.02), (1000, 0.08)):
        tau = 10.0 * m
        expected = math.sqrt(p.h0 / (2 * tau) + 2 * math.pi**2 / 3 * p.h_minus2 * tau)
        measured = _overlapping_adev(x[:, 0], m, 10.0)
        print(f"tau {tau:8.0f} s: ADEV {measured:.4e}, expected {expected:.4e}")
        assert measured == pytest.approx(expected, rel=tol)


def test_aging_and_umbra_terms_add_exactly_eq1_and_eq2() -> None:
    intervals = [(1000.0, 1000.0 + 3.7 * 3600), (200_000.0, 213_320.0)]
    p = UsoClockParams(h0=0.0, h_minus2=0.0, q3=0.0, aging_turn_on_s=-5 * 86400.0)
    clock = UsoTruthClock(p, np.random.default_rng(1), intervals, step_s=10.0)
    t, x = clock.grid(250_000.0)

    aging = p.b1 / (t - p.aging_turn_on_s + p.b2_s)
    event = np.zeros_like(t)
    for start, end in intervals:
        inside = (t > start) & (t <= end)
        event[inside] = p.b3 * np.cos(2 * math.pi * (t[inside] - start) / (end - start))
    expected_rate = p.drift_rate0 + (aging - aging[0]) + event
    np.testing.assert_allclose(x[:, 2], expected_rate, rtol=0, atol=1e-28)
    assert np.ptp(event) == pytest.approx(2 * p.b3)  # both events sampled through their full cosine

    # Bias and drift: eq. 4 stepped one transition at a time (independent of the vectorised unrolling).
    phi = clock_transition_matrix(10.0)
    state = x[0].copy()
    for k in range(1, len(t)):
        state = phi @ state + np.array([0.0, 0.0, expected_rate[k] - expected_rate[k - 1]])
    np.testing.assert_allclose(x[-1], state, rtol=1e-12)
