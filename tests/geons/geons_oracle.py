"""Test oracles for the GEONS filter: a textbook full-covariance EKF (Joseph-form update, Φ·P·Φᵀ + Q
propagation) and a two-body point-mass dynamics with its STM, for tests only."""

from __future__ import annotations

import math

import numpy as np

from msgs_py.records import PseudorangeSet
from nodes.astro.constants import C_LIGHT, MU_EARTH
from nodes.roles.geons.config import GeonsConfig
from nodes.roles.geons.measurement import min_ray_height, pseudorange_model


class PointMass:
    """Two-body dynamics: RK4 of position/velocity with the variational equations (analytic gravity
    gradient), the same ``rk4_step`` interface as nodes.astro.propagators.OnboardDynamics."""

    def __init__(self, mu: float = MU_EARTH) -> None:
        self.mu = mu

    def _deriv(self, y: np.ndarray, a_extra: np.ndarray | None) -> np.ndarray:
        r, v = y[:3], y[3:6]
        phi = y[6:].reshape(6, 6)
        rn = math.sqrt(r @ r)
        k = self.mu / rn**3
        acc = -k * r if a_extra is None else -k * r + a_extra
        grad = k * (3.0 * np.outer(r, r) / rn**2 - np.eye(3))
        dphi = np.empty((6, 6))
        dphi[:3] = phi[3:]
        dphi[3:] = grad @ phi[:3]
        return np.concatenate((v, acc, dphi.ravel()))

    def rk4_step(self, t, x6, dt, a_extra=None):
        y = np.concatenate((x6, np.eye(6).ravel()))
        k1 = self._deriv(y, a_extra)
        k2 = self._deriv(y + 0.5 * dt * k1, a_extra)
        k3 = self._deriv(y + 0.5 * dt * k2, a_extra)
        k4 = self._deriv(y + dt * k3, a_extra)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return y[:6], y[6:].reshape(6, 6)


def joseph_update(x, P, h, r, resid):
    """Textbook scalar EKF update in Joseph form."""
    s = h @ P @ h + r
    K = P @ h / s
    A = np.eye(x.size) - np.outer(K, h)
    return x + K * resid, A @ P @ A.T + r * np.outer(K, K), s


def process_noise(cfg: GeonsConfig, dt: float, accel_cov=None) -> np.ndarray:
    """Q (internal units) written out independently of the filter's code."""
    Q = np.zeros((9, 9))
    qa = cfg.accel_noise_psd_m2_per_s3
    for i in range(3):
        Q[i, i] += qa * dt**3 / 3
        Q[i, i + 3] += qa * dt**2 / 2
        Q[i + 3, i] += qa * dt**2 / 2
        Q[i + 3, i + 3] += qa * dt
    if accel_cov is not None:
        g = np.vstack((dt**2 / 2 * np.eye(3), dt * np.eye(3)))
        Q[:6, :6] += g @ accel_cov @ g.T
    q1, q2, q3 = (
        C_LIGHT**2 * q for q in (cfg.clock_q1_s2_per_s, cfg.clock_q2_s2_per_s3, cfg.clock_q3_s2_per_s5)
    )
    Q[6:, 6:] = [
        [q1 * dt + q2 * dt**3 / 3 + q3 * dt**5 / 20, q2 * dt**2 / 2 + q3 * dt**4 / 8, q3 * dt**3 / 6],
        [q2 * dt**2 / 2 + q3 * dt**4 / 8, q2 * dt + q3 * dt**3 / 3, q3 * dt**2 / 2],
        [q3 * dt**3 / 6, q3 * dt**2 / 2, q3 * dt],
    ]
    return Q


class JosephEKF:
    """Full-covariance counterpart of GeonsFilter (internal units: clock in metres-equivalent), stepping
    the same way so that states and covariances can be compared to round-off."""

    def __init__(self, cfg, dynamics, x0_internal, P0_internal, t0):
        self.cfg, self.dyn = cfg, dynamics
        self.x, self.P, self.t = np.array(x0_internal, float), np.array(P0_internal, float), float(t0)

    def step(self, dt, accel=None, accel_cov=None):
        x6, phi6 = self.dyn.rk4_step(self.t, self.x[:6], dt, accel)
        phi = np.eye(9)
        phi[:6, :6] = phi6
        phi[6:, 6:] = [[1, dt, dt * dt / 2], [0, 1, dt], [0, 0, 1]]
        self.x = np.concatenate((x6, phi[6:, 6:] @ self.x[6:]))
        self.P = phi @ self.P @ phi.T + process_noise(self.cfg, dt, accel_cov)
        self.t += dt

    def propagate_to(self, t):
        while self.t < t - 1e-9:
            nxt = (math.floor(self.t / self.cfg.step_s + 1e-9) + 1) * self.cfg.step_s
            self.step(min(t, nxt) - self.t)

    def update(self, ps: PseudorangeSet):
        sv = np.column_stack((ps.points["x"], ps.points["y"], ps.points["z"]))
        z = ps.points["pseudorange"]
        r = self.cfg.sigma_pseudorange_m**2
        x_prior = self.x.copy()
        rho0, H, _ = pseudorange_model(x_prior, sv)
        r_rx = x_prior[:3] - x_prior[3:6] * x_prior[6] / C_LIGHT
        low = min_ray_height(r_rx, sv) < self.cfg.min_ray_height_m
        used = []
        for i in range(z.size):
            resid = z[i] - rho0[i] - H[i] @ (self.x - x_prior)
            if low[i] or resid**2 > self.cfg.edit_ratio * (H[i] @ self.P @ H[i] + r):
                continue
            self.x, self.P, _ = joseph_update(self.x, self.P, H[i], r, resid)
            used.append(i)
        return used
