"""Pseudorange model: partials vs finite differences, receive-time (light-time) handling, ray height."""

from __future__ import annotations

import numpy as np
import pytest
from geons_oracle import PointMass
from geons_sim import elliptic_state, gps_positions

from nodes.astro.constants import C_LIGHT, R_EARTH
from nodes.roles.geons.measurement import min_ray_height, pseudorange_model


def _state(bias_s=3.0e-3):
    x6 = elliptic_state(1.2 * R_EARTH, 25 * R_EARTH, 28.0, -40.0)
    return np.concatenate((x6, [C_LIGHT * bias_s, 40.0, 1e-6]))


def test_partials_match_central_differences():
    x = _state()
    sv = gps_positions(0.0)[:8]
    _, H, _ = pseudorange_model(x, sv)
    steps = np.array([1.0] * 3 + [100.0] * 3 + [1.0, 1e-3, 1e-6])  # v: partial ~3e-3, needs a big step
    for k, h in enumerate(steps):
        dx = np.zeros(9)
        dx[k] = h
        fd = (pseudorange_model(x + dx, sv)[0] - pseudorange_model(x - dx, sv)[0]) / (2 * h)
        assert fd == pytest.approx(H[:, k], rel=1e-5, abs=1e-9), k


def test_receiver_position_at_true_receive_time():
    """rho = |r_sv - r(t_tag - bias)| + c·bias, with r(t_tag - bias) integrated back by the dynamics."""
    bias = 4.0e-3  # s: at ~6 km/s the receiver moves ~24 m during the bias, well above the check
    x = _state(bias)
    sv = gps_positions(0.0)[:8]
    x_rx, _ = PointMass().rk4_step(0.0, x[:6], -bias)
    expected = np.linalg.norm(sv - x_rx[:3], axis=1) + C_LIGHT * bias
    rho, _, _ = pseudorange_model(x, sv)
    assert np.max(np.abs(rho - expected)) < 1e-3
    naive = np.linalg.norm(sv - x[:3], axis=1) + C_LIGHT * bias
    assert np.max(np.abs(naive - expected)) > 1.0  # the correction matters


def test_min_ray_height_geometry():
    a = 20_000_000.0
    rx = np.array([a, 0.0, 0.0])
    sv = np.array([[0.0, a, 0.0], [2 * a, 0.0, 0.0], [-a, 1.0, 0.0]])
    h = min_ray_height(rx, sv)
    assert h[0] == pytest.approx(a / np.sqrt(2) - R_EARTH, rel=1e-12)  # closest point mid-segment
    assert h[1] == pytest.approx(a - R_EARTH, rel=1e-12)  # outward ray: closest at the receiver
    assert h[2] == pytest.approx(0.5 - R_EARTH, abs=1e-3)  # passes 0.5 m from the geocentre
