"""The GEONS-like onboard estimator: a UD-factorised extended Kalman filter (seed 000, Tables 1, 3, 4).

State (``state.NAV9``): EME2000 position and velocity, receiver clock bias, drift and drift rate (carried
internally in metres-equivalent). Covariance P = U·D·Uᵀ throughout: Thornton time update, Bierman
scalar measurement update.

The time stepping, the measurement loop and the outputs are the estimators' shared base
(``estimator.OnboardEstimator``); this class keeps the covariance as UD factors.

Time stepping. Model time ``t`` is GPS seconds since the scenario epoch. RK4 steps of ``step_s`` are
aligned to absolute multiples of ``step_s``; a step is cut short only to stop at a requested time, a
fixed output time or a maneuver mark. The trajectory therefore depends on where the caller stops:
stops on the grid (the 30-s measurement tags, outputs at multiples of 30 s) never change it, and a
restart from ``to_dict`` continues exactly as the uninterrupted run.

Maneuvers. Each GN&C 10-s average covers [t_mark - 10, t_mark] with t_mark a whole 10-s mark, so its
interval lies inside one 30-s grid cell (30 is a multiple of 10). ``apply_acceleration`` coasts to
t_mark - 10 (cutting that cell there) and integrates exactly the 10-s interval as one RK4 step with the
average as a constant extra acceleration; the next interval or the coast resumes from t_mark. The
average's knowledge error, constant over the interval, enters as process noise G·Σ·Gᵀ with
G = [dt²/2·I; dt·I], Σ from the accelerometer's knowledge errors correlated over the burn
(``burn_noise``; a burn is a run of averages whose marks are 10 s apart). (An output interval that is
not a multiple of 10 s would split an interval in two steps whose noise is then taken as independent:
slightly optimistic.) An average must be applied before the filter propagates past its interval's start
(``LateAccelerationError`` otherwise).

Measurements: sequential scalar updates with the residual edit against the full innovation variance,
each set also tested jointly against its a-priori covariance, underweighting when the prior dominates a
measurement's noise, and the re-acquisition rule after a run of rejected sets (``editing``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from nodes.roles.geons.editing import scale_ud
from nodes.roles.geons.estimator import OnboardEstimator
from nodes.roles.geons.ud import bierman_update, thornton_update, ud_factor, ud_to_cov


class GeonsFilter(OnboardEstimator):
    """UD EKF. ``x0``/``P0`` are in SI output units (m, m/s, s, s/s, s/s²; the layout's order)."""

    FORMAT = "navloop.geons.v2"

    def __init__(self, *args, **kwargs) -> None:
        self._noise_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}  # dt -> UD factors of Q
        super().__init__(*args, **kwargs)

    def _set_covariance(self, P: np.ndarray) -> None:
        self.U, self.d = ud_factor(P)

    def _time_update(self, phi: np.ndarray, dt: float, accel_cov: np.ndarray | None) -> None:
        G, q = self._process_noise(dt, accel_cov)
        self.U, self.d = thornton_update(self.U, self.d, phi, G, q)

    def _process_noise(self, dt: float, accel_cov: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Q over one step as (G, q) with Q = G·diag(q)·Gᵀ: the UD factors of the white-noise and clock
        parts (zero-variance columns dropped, cached per dt), plus, during a maneuver, one column per
        eigenvector of the average's 3x3 covariance (a constant acceleration error over the step:
        G = [dt²/2·v; dt·v], exact and positive semi-definite whatever the covariance's rank)."""
        if dt not in self._noise_cache:
            G, q = ud_factor(self.process_noise(dt, None))
            keep = q > 0.0
            if len(self._noise_cache) >= 16:
                self._noise_cache.clear()
            self._noise_cache[dt] = (np.ascontiguousarray(G[:, keep]), q[keep])
        G, q = self._noise_cache[dt]
        if accel_cov is None:
            return G, q
        lam, vec = np.linalg.eigh(0.5 * (accel_cov + accel_cov.T))
        keep = lam > 0.0
        cols = np.zeros((self.layout.n, int(keep.sum())))
        cols[:3] = 0.5 * dt * dt * vec[:, keep]
        cols[3:6] = dt * vec[:, keep]
        return np.concatenate((G, cols), axis=1), np.concatenate((q, lam[keep]))

    def _innovation(self, h: np.ndarray, r: float) -> tuple[float, Any]:
        f = self.U.T @ h
        return r + f @ (self.d * f), f

    def _measurement_update(self, h: np.ndarray, r: float, residual: float, reuse: Any) -> None:
        gain, _ = bierman_update(self.U, self.d, h, r, reuse)
        self.x += gain * residual

    def _hph(self, H: np.ndarray) -> np.ndarray:
        F = self.U.T @ H.T  # (n, m): H·P·Hᵀ = Fᵀ·D·F
        return F.T @ (self.d[:, None] * F)

    def _ud(self) -> tuple[np.ndarray, np.ndarray]:
        return self.U, self.d

    def _scale_covariance(self, s: np.ndarray) -> None:
        scale_ud(self.U, self.d, s)

    @property
    def covariance(self) -> np.ndarray:
        """Current covariance, SI output units."""
        s = self.layout.to_output
        return ud_to_cov(self.U, self.d) * np.outer(s, s)

    def _covariance_fields(self) -> dict[str, Any]:
        return {"U": self.U.tolist(), "d": self.d.tolist()}

    def _restore_covariance(self, data: dict[str, Any]) -> None:
        self.U = np.array(data["U"], dtype=float)
        self.d = np.array(data["d"], dtype=float)
