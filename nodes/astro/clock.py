"""The three-state receiver clock model, seed 000 eqs. 4-8: [bias s, drift s/s, drift rate s/s^2], its
transition over a step and its process noise from the variance rates q1, q2, q3.

The one place of this algebra: the truth clock (``nodes.roles.truth_world.uso_clock``) draws its random
walk from it, and the onboard estimator propagates its clock states and their covariance with it.
"""

from __future__ import annotations

import math

import numpy as np


def clock_transition_matrix(dt: float) -> np.ndarray:
    """Eq. 4's 3x3 state transition over ``dt`` seconds for [bias, drift, drift rate]."""
    return np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])


def clock_noise_covariance(q1: float, q2: float, q3: float, dt: float) -> np.ndarray:
    """Eq. 6: discrete process-noise covariance over ``dt`` s from the variance rates q1 [s^2/s],
    q2 [s^2/s^3], q3 [s^2/s^5] (frequency white noise, random walk, random run)."""
    return np.array(
        [
            [q1 * dt + q2 * dt**3 / 3 + q3 * dt**5 / 20, q2 * dt**2 / 2 + q3 * dt**4 / 8, q3 * dt**3 / 6],
            [q2 * dt**2 / 2 + q3 * dt**4 / 8, q2 * dt + q3 * dt**3 / 3, q3 * dt**2 / 2],
            [q3 * dt**3 / 6, q3 * dt**2 / 2, q3 * dt],
        ]
    )


def q_from_allan(h0: float, h_minus2: float) -> tuple[float, float]:
    """Eq. 8: process-noise variance rates q1 = h0/2, q2 = 2 pi^2 h-2 from the Allan-variance coefficients."""
    return h0 / 2.0, 2.0 * math.pi**2 * h_minus2


def clock_noise_factor(q1: float, q2: float, q3: float, dt: float) -> np.ndarray:
    """Eq. 7: the upper-triangular Q with Q Q^T = eq. 6's covariance (same units and arguments)."""
    a = math.sqrt(q1 * dt + q2 * dt**3 / 12 + q3 * dt**5 / 720)
    b = math.sqrt(q2 * dt + q3 * dt**3 / 12)
    c = math.sqrt(q3 * dt)
    return np.array([[a, b * dt / 2, c * dt * dt / 6], [0.0, b, c * dt / 2], [0.0, 0.0, c]])
