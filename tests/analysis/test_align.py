"""Truth alignment: the Hermite interpolation of 10-s truth is sub-millimetre at the Phase 2b perigee."""

from __future__ import annotations

import numpy as np
from synthetic import kepler_states

from nodes.analysis.align import clock_at, hermite, truth_at
from nodes.astro.constants import MU_EARTH, RE

# Phase 2b: 1.2 Re perigee, 25 Re apogee (seed 000); orientation arbitrary, perigee at t = 0.
RP, RA = 1.2 * RE, 25.0 * RE
ORBIT = dict(a=(RP + RA) / 2, e=(RA - RP) / (RA + RP), i=0.5, raan=0.2, argp=0.3, m0=0.0)


def test_kepler_states_are_two_body_motion() -> None:
    """The synthetic truth itself: perigee radius, energy and angular momentum as the elements say."""
    rv = kepler_states(np.linspace(-4000.0, 4000.0, 801), **ORBIT)
    r, v = np.linalg.norm(rv[:, :3], axis=1), np.linalg.norm(rv[:, 3:], axis=1)
    assert abs(r.min() - RP) < 1e-3
    energy = v**2 / 2 - MU_EARTH / r
    assert np.ptp(energy) / abs(energy[0]) < 1e-12
    assert abs(energy[0] + MU_EARTH / (2 * ORBIT["a"])) < 1e-6


def test_interpolation_below_1mm_at_perigee() -> None:
    t_truth = np.arange(-3000.0, 3000.0 + 1.0, 10.0)
    rv = kepler_states(t_truth, **ORBIT)
    # estimate times off the truth grid (receiver time tags ~3.6 ms off, and arbitrary output times)
    t = np.concatenate([np.arange(-2990.0, 2990.0, 30.0) + 3.6343e-3, np.linspace(-2995.0, 2995.0, 1777)])
    exact = kepler_states(t, **ORBIT)
    r, v = truth_at(t_truth, rv[:, :3], rv[:, 3:], t)
    pos_err = np.linalg.norm(r - exact[:, :3], axis=1)
    assert pos_err.max() < 1e-3, pos_err.max()
    assert pos_err.max() < 1e-4  # the quintic has margin here (a cubic through (r, v) gives 0.58 mm)
    # velocity: ~2e-6 m/s inside, ~1e-5 m/s in the end intervals (one-sided node accelerations)
    assert np.linalg.norm(v - exact[:, 3:], axis=1).max() < 5e-5


def test_hermite_reproduces_polynomials_and_flags_gaps() -> None:
    tn = np.array([0.0, 10.0, 20.0, 50.0])
    t = np.array([-1.0, 3.0, 17.5, 30.0, 51.0])
    quintic = hermite(tn, tn**5, 5 * tn**4, t, 15.0, d2y=20 * tn**3)
    cubic = hermite(tn, tn**3, 3 * tn**2, t, 15.0)
    assert np.allclose(quintic[1:3], t[1:3] ** 5, rtol=1e-13)
    assert np.allclose(cubic[1:3], t[1:3] ** 3, rtol=1e-13)
    assert np.isnan(quintic[[0, 3, 4]]).all() and np.isnan(cubic[[0, 3, 4]]).all()


def test_clock_alignment() -> None:
    tc = np.arange(0.0, 600.0, 10.0)
    b0, d0, a0 = 3.6e-3, 1.5e-10, 2e-15
    clock = np.column_stack([b0 + d0 * tc + a0 * tc**2 / 2, d0 + a0 * tc, np.full_like(tc, a0)])
    t = np.array([5.0036, 123.4, 589.9])
    got = clock_at(tc, clock, t)
    assert np.allclose(got[:, 0], b0 + d0 * t + a0 * t**2 / 2, rtol=0, atol=1e-18)
    assert np.allclose(got[:, 1], d0 + a0 * t, rtol=0, atol=1e-24)
    assert np.isnan(clock_at(tc[:1], clock[:1], t)).all()
