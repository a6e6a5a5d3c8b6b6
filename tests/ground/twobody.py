"""Test-only point-mass dynamics with a GM-scale parameter, vectorised over many states, so the lincov
machinery can be checked against Monte Carlo batch solutions quickly (the issue allows simple dynamics
in this test; the production path uses nodes.astro)."""

from __future__ import annotations

import numpy as np

MU = 3.986004415e14


def _f(x: np.ndarray, mu) -> np.ndarray:
    mu = np.asarray(mu)[..., None]
    r = x[..., :3]
    rn = np.linalg.norm(r, axis=-1, keepdims=True)
    return np.concatenate([x[..., 3:], -mu * r / rn**3], axis=-1)


def _gradient(r: np.ndarray, mu) -> np.ndarray:
    mu = np.asarray(mu)[..., None, None]
    rn2 = np.sum(r * r, axis=-1)[..., None, None]
    outer = r[..., :, None] * r[..., None, :]
    return mu * (3.0 * outer / rn2 - np.eye(3)) / rn2**1.5


def _fphi(x, phi, mu):
    a = np.zeros((*x.shape[:-1], 6, 6))
    a[..., :3, 3:] = np.eye(3)
    a[..., 3:, :3] = _gradient(x[..., :3], mu)
    return _f(x, mu), a @ phi


def rk4(x: np.ndarray, h: float, mu=MU) -> tuple[np.ndarray, np.ndarray]:
    """One RK4 step of states (..., 6) and their step STMs (..., 6, 6); ``mu`` scalar or (...)."""
    phi = np.broadcast_to(np.eye(6), (*x.shape[:-1], 6, 6)).copy()
    k1, p1 = _fphi(x, phi, mu)
    k2, p2 = _fphi(x + 0.5 * h * k1, phi + 0.5 * h * p1, mu)
    k3, p3 = _fphi(x + 0.5 * h * k2, phi + 0.5 * h * p2, mu)
    k4, p4 = _fphi(x + h * k3, phi + h * p3, mu)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), phi + h / 6 * (p1 + 2 * p2 + 2 * p3 + p4)


def trajectory(x0: np.ndarray, t: np.ndarray, mu=MU) -> tuple[np.ndarray, np.ndarray]:
    """States (N, ..., 6) and cumulative STMs (N, ..., 6, 6) on the uniform grid t."""
    xs, phis = [x0], [np.broadcast_to(np.eye(6), (*x0.shape[:-1], 6, 6))]
    for h in np.diff(t):
        x, p = rk4(xs[-1], h, mu)
        xs.append(x)
        phis.append(p @ phis[-1])
    return np.stack(xs), np.stack(phis)


class TwoBody:
    """step/accel_partials for nodes.ground.variational.propagate_arc; parameter: fractional GM error."""

    def step(self, t: float, x: np.ndarray, h: float):
        return rk4(x, h)

    def accel_partials(self, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        r = x[:, :3]
        return (-MU * r / np.linalg.norm(r, axis=1, keepdims=True) ** 3)[:, :, None]
