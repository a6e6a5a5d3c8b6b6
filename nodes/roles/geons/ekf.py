"""A deliberately simple second onboard estimator: a plain extended Kalman filter over GEONS's models.

The same time grid, dynamics, clock model, process noise, measurement model, edit rules, set test,
underweighting and re-acquisition as GEONS (``estimator.OnboardEstimator``), with the full covariance
matrix instead of its UD factors: P = Φ P Φᵀ + Q over a step, and Joseph's form
P = (I - K h) P (I - K h)ᵀ + K r Kᵀ for each scalar measurement. On the
same inputs it agrees with GEONS to rounding; a scenario selects it with ``onboard.estimator: ekf``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nodes.roles.geons.estimator import OnboardEstimator
from nodes.roles.geons.ud import ud_factor


class PlainEkf(OnboardEstimator):
    """Full-covariance EKF. ``x0``/``P0`` are in SI output units (m, m/s, s, s/s, s/s²)."""

    FORMAT = "navloop.ekf.v1"

    def _set_covariance(self, P: np.ndarray) -> None:
        self.P = np.array(P, dtype=float)

    def _time_update(self, phi: np.ndarray, dt: float, accel_cov: np.ndarray | None) -> None:
        P = phi @ self.P @ phi.T + self.process_noise(dt, accel_cov)
        self.P = 0.5 * (P + P.T)

    def _innovation(self, h: np.ndarray, r: float) -> tuple[float, Any]:
        ph = self.P @ h
        return r + h @ ph, ph

    def _measurement_update(self, h: np.ndarray, r: float, residual: float, reuse: Any) -> None:
        gain = reuse / (r + h @ reuse)
        self.x += gain * residual
        A = np.eye(len(gain)) - np.outer(gain, h)
        self.P = A @ self.P @ A.T + r * np.outer(gain, gain)

    def _hph(self, H: np.ndarray) -> np.ndarray:
        return H @ self.P @ H.T

    def _ud(self) -> tuple[np.ndarray, np.ndarray]:
        return ud_factor(self.P)

    def _scale_covariance(self, s: np.ndarray) -> None:
        root = np.sqrt(s)
        self.P *= np.outer(root, root)

    @property
    def covariance(self) -> np.ndarray:
        s = self.layout.to_output
        return self.P * np.outer(s, s)

    def _covariance_fields(self) -> dict[str, Any]:
        return {"P": self.P.tolist()}

    def _restore_covariance(self, data: dict[str, Any]) -> None:
        self.P = np.array(data["P"], dtype=float)
