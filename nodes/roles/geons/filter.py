"""The GEONS-like onboard estimator: a UD-factorised extended Kalman filter (seed 000, Tables 1, 3, 4).

State (``state.NAV9``): EME2000 position and velocity, receiver clock bias, drift and drift rate (carried
internally in metres-equivalent). Covariance P = U·D·Uᵀ throughout: Thornton time update, Bierman
scalar measurement update.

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
G = [dt²/2·I; dt·I]. (An output interval that is not a multiple of 10 s would split an interval in two
steps whose noise is then taken as independent: slightly optimistic.) An average must be applied before
the filter propagates past its interval's start (``LateAccelerationError`` otherwise).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from msgs_py.records import (
    EDIT_INVALID,
    EDIT_LOW_RAY,
    EDIT_NONE,
    EDIT_RESIDUAL,
    RESIDUAL_DTYPE,
    AveragedAcceleration,
    PseudorangeSet,
)
from nodes.astro.constants import C_LIGHT
from nodes.roles.geons.config import GeonsConfig
from nodes.roles.geons.measurement import min_ray_height, pseudorange_model
from nodes.roles.geons.outputs import GeonsOutput
from nodes.roles.geons.state import NAV9, StateLayout
from nodes.roles.geons.ud import bierman_update, thornton_update, ud_factor, ud_to_cov
from nodes.roles.truth_world.uso_clock import clock_noise_covariance, clock_transition_matrix

ACCEL_AVERAGE_S = 10.0  # length of one GN&C acceleration average (seed 000, Table 1)
_T_EPS = 1e-9  # s; time comparisons tolerance (far below any step)


class Dynamics(Protocol):
    def rk4_step(
        self, t: float, x6: np.ndarray, dt: float, a_extra: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of EME2000 position/velocity from t over dt: (new state, 6x6 STM)."""
        ...


class LateAccelerationError(ValueError):
    """An acceleration average arrived for an interval the filter has already propagated into."""


class GeonsFilter:
    """UD EKF. ``x0``/``P0`` are in SI output units (m, m/s, s, s/s, s/s²; the layout's order)."""

    def __init__(
        self,
        config: GeonsConfig,
        dynamics: Dynamics,
        x0: np.ndarray,
        P0: np.ndarray,
        t0: float,
        layout: StateLayout = NAV9,
    ) -> None:
        n = layout.n
        x0, P0 = np.asarray(x0, dtype=float), np.asarray(P0, dtype=float)
        if x0.shape != (n,) or P0.shape != (n, n):
            raise ValueError(f"GeonsFilter: x0 must be ({n},) and P0 ({n}, {n}), got {x0.shape}, {P0.shape}")
        if not (np.isfinite(x0).all() and np.isfinite(P0).all() and math.isfinite(t0)):
            raise ValueError(f"GeonsFilter: x0, P0 and t0 must be finite, got x0={x0}, t0={t0}")
        if not np.allclose(P0, P0.T, rtol=1e-12, atol=0.0):
            raise ValueError("GeonsFilter: P0 must be symmetric")
        if layout["position"] != slice(0, 3) or layout["velocity"] != slice(3, 6):
            raise ValueError("GeonsFilter: the layout must start with position then velocity")
        self.config = config
        self.dynamics = dynamics
        self.layout = layout
        self.t = float(t0)
        scale = 1.0 / layout.to_output
        self.x = x0 * scale
        self.U, self.d = ud_factor(P0 * np.outer(scale, scale))
        self._next_output = self._next_multiple(self.t, config.output_interval_s)
        self.n_steps = 0
        self.n_sets = 0
        self.n_used = 0
        self.n_edited = 0
        self.n_rejected = 0
        self._noise_cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}

    # ----- time update -------------------------------------------------------------------------
    @staticmethod
    def _next_multiple(t: float, period: float) -> float:
        """The first multiple of ``period`` strictly after t (inf if period is 0)."""
        if period <= 0:
            return math.inf
        return (math.floor(t / period + _T_EPS) + 1) * period

    def propagate_to(self, t: float) -> list[GeonsOutput]:
        """Coast through every grid point and fixed output time up to model time t; returns the
        fixed-interval outputs passed. The filter stops at the last of those <= t (``self.t <= t``), so
        the trajectory never depends on the times asked for; measurement and acceleration times are
        reached exactly by ``process``/``update`` and ``apply_acceleration``."""
        return self._advance(t, None, None, exact=False)

    def apply_acceleration(self, avg: AveragedAcceleration) -> list[GeonsOutput]:
        """Propagate to avg.t_mark - 10 s, then through the 10-s interval with the averaged acceleration
        as a known extra acceleration and its uncertainty as process noise. Returns periodic outputs."""
        t_start = avg.t_mark - ACCEL_AVERAGE_S
        if not math.isfinite(t_start):
            raise ValueError(f"acceleration average: t_mark must be finite, got {avg.t_mark!r}")
        if self.t > t_start + _T_EPS:
            raise LateAccelerationError(
                f"acceleration average for t_mark={avg.t_mark} starts at {t_start}, but the filter is "
                f"already at t={self.t}; apply averages before propagating past their interval"
            )
        accel = np.asarray(avg.accel, dtype=float)
        if self.config.maneuver_accel_sigma_m_per_s2 is None:
            cov = np.asarray(avg.covariance, dtype=float)
        else:
            cov = self.config.maneuver_accel_sigma_m_per_s2**2 * np.eye(3)
        if (
            accel.shape != (3,)
            or cov.shape != (3, 3)
            or not (np.isfinite(accel).all() and np.isfinite(cov).all())
        ):
            raise ValueError(
                f"acceleration average at t_mark={avg.t_mark}: bad accel {accel} or covariance {cov}"
            )
        outputs = self._advance(t_start, None, None)
        outputs += self._advance(avg.t_mark, accel, cov)
        return outputs

    def _advance(
        self, t_end: float, accel: np.ndarray | None, accel_cov: np.ndarray | None, exact: bool = True
    ) -> list[GeonsOutput]:
        """Step to t_end (``exact``: t_end becomes a step end) or to the last natural stop <= t_end."""
        if t_end < self.t - _T_EPS:
            raise ValueError(f"cannot propagate back from t={self.t} to t={t_end}")
        outputs = []
        while self.t < t_end - _T_EPS:
            t_next = min(self._next_multiple(self.t, self.config.step_s), self._next_output)
            if t_next > t_end + _T_EPS:
                if not exact:
                    break
                t_next = t_end
            self._step(t_next, accel, accel_cov)
            if self.t >= self._next_output - _T_EPS:
                outputs.append(self.output("periodic"))
                self._next_output = self._next_multiple(self.t, self.config.output_interval_s)
        return outputs

    def _step(self, t_next: float, accel: np.ndarray | None, accel_cov: np.ndarray | None) -> None:
        dt = t_next - self.t
        lay = self.layout
        x6, phi6 = self.dynamics.rk4_step(self.t, self.x[:6], dt, accel)
        phi = np.eye(lay.n)
        phi[:6, :6] = phi6
        clock = lay["clock"]
        phi[clock, clock] = clock_transition_matrix(dt)
        x = self.x.copy()
        x[:6] = x6
        x[clock] = phi[clock, clock] @ self.x[clock]
        G, q = self._process_noise(dt, accel_cov)
        self.U, self.d = thornton_update(self.U, self.d, phi, G, q)
        self.x = x
        self.t = t_next
        self.n_steps += 1

    def _process_noise(self, dt: float, accel_cov: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        """Q over one step as (G, q) with Q = G·diag(q)·Gᵀ (UD factors of Q, zero-variance columns
        dropped); cached per dt when there is no maneuver."""
        if accel_cov is None and dt in self._noise_cache:
            return self._noise_cache[dt]
        cfg, lay = self.config, self.layout
        Q = np.zeros((lay.n, lay.n))
        qa = cfg.accel_noise_psd_m2_per_s3
        blk = qa * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
        if accel_cov is not None:  # constant acceleration error over the step: G = [dt²/2; dt]
            g = np.array([dt**2 / 2, dt])
            Q[:6, :6] += np.kron(np.outer(g, g), accel_cov)
        Q[:6, :6] += np.kron(blk, np.eye(3))
        clock = lay["clock"]
        c2 = C_LIGHT**2  # s-based variance rates to metres-equivalent
        Q[clock, clock] = c2 * clock_noise_covariance(
            cfg.clock_q1_s2_per_s, cfg.clock_q2_s2_per_s3, cfg.clock_q3_s2_per_s5, dt
        )
        G, q = ud_factor(Q)
        keep = q > 0.0
        result = (np.ascontiguousarray(G[:, keep]), q[keep])
        if accel_cov is None and len(self._noise_cache) < 16:
            self._noise_cache[dt] = result
        return result

    # ----- measurement update ------------------------------------------------------------------
    def update(self, ps: PseudorangeSet) -> GeonsOutput:
        """Process one pseudorange set; the filter must stand at ps.t_tag (``process`` gets it there).

        Sequential scalar updates in the set's order; each measurement is first checked for a valid
        value, then for the minimum ray height, then by the residual ratio test.
        """
        if abs(self.t - ps.t_tag) > _T_EPS:
            raise ValueError(f"update: filter is at t={self.t}, measurement set at t_tag={ps.t_tag}")
        cfg = self.config
        pts = ps.points
        sv = np.column_stack((pts["x"], pts["y"], pts["z"])).astype(float)
        z = pts["pseudorange"].astype(float)
        sigma = (
            pts["sigma"].astype(float) if cfg.use_receiver_sigma else np.full(z.size, cfg.sigma_pseudorange_m)
        )
        res = np.zeros(z.size, RESIDUAL_DTYPE)
        res["prn"] = pts["prn"]
        valid = np.isfinite(z) & np.isfinite(sv).all(axis=1) & (sigma > 0)
        sv_safe = np.where(valid[:, None], sv, 1.0e8)  # keeps the geometry finite for invalid rows
        x_prior = self.x.copy()
        rho0, H, _ = pseudorange_model(x_prior, sv_safe, self.layout)
        r_rx = x_prior[:3] - x_prior[3:6] * (x_prior[self.layout.blocks["clock"].start] / C_LIGHT)
        low_ray = min_ray_height(r_rx, sv_safe) < cfg.min_ray_height_m
        var = sigma**2
        prefit, innov_var, edited = [], [], []
        for i in range(z.size):
            # Linearised about the set's a-priori state: the range curvature over one update (< 1 cm)
            # is negligible.
            resid = z[i] - rho0[i] - H[i] @ (self.x - x_prior)
            f = self.U.T @ H[i]
            s = var[i] + f @ (self.d * f)
            prefit.append(resid)
            innov_var.append(s)
            if not valid[i]:
                edited.append(EDIT_INVALID)
            elif low_ray[i]:
                edited.append(EDIT_LOW_RAY)
            elif resid * resid > cfg.edit_ratio * s:
                edited.append(EDIT_RESIDUAL)
            else:
                gain, _ = bierman_update(self.U, self.d, H[i], var[i], f)
                self.x += gain * resid
                edited.append(EDIT_NONE)
        res["prefit"], res["innovation_sigma"], res["edited"] = prefit, np.sqrt(innov_var), edited
        rho_post, _, _ = pseudorange_model(self.x, sv_safe, self.layout)
        res["postfit"] = z - rho_post
        n_used = int(np.count_nonzero(res["edited"] == EDIT_NONE))
        n_edited = int(np.count_nonzero(res["edited"] == EDIT_RESIDUAL))
        n_rejected = z.size - n_used - n_edited
        self.n_sets += 1
        self.n_used += n_used
        self.n_edited += n_edited
        self.n_rejected += n_rejected
        return self.output("measurement", res, n_used, n_edited, n_rejected)

    def process(self, ps: PseudorangeSet) -> list[GeonsOutput]:
        """Propagate to exactly ps.t_tag, then update(ps): the periodic outputs on the way, then the
        set's output."""
        outputs = self._advance(ps.t_tag, None, None)
        outputs.append(self.update(ps))
        return outputs

    # ----- outputs and checkpoint --------------------------------------------------------------
    @property
    def state(self) -> np.ndarray:
        """Current state, SI output units."""
        return self.x * self.layout.to_output

    @property
    def covariance(self) -> np.ndarray:
        """Current covariance, SI output units."""
        s = self.layout.to_output
        return ud_to_cov(self.U, self.d) * np.outer(s, s)

    def output(
        self,
        kind: str,
        residuals: np.ndarray | None = None,
        n_used: int = 0,
        n_edited: int = 0,
        n_rejected: int = 0,
    ) -> GeonsOutput:
        return GeonsOutput(
            t=self.t,
            kind=kind,
            names=self.layout.output_names,
            state=self.state,
            covariance=self.covariance,
            residuals=np.zeros(0, RESIDUAL_DTYPE) if residuals is None else residuals,
            n_used=n_used,
            n_edited=n_edited,
            n_rejected=n_rejected,
        )

    def to_dict(self) -> dict[str, Any]:
        """Everything needed to resume bit-identically (JSON/YAML-safe: floats round-trip exactly)."""
        return {
            "format": "navloop.geons.v1",
            "config": self.config.to_dict(),
            "names": list(self.layout.output_names),
            "t": self.t,
            "x": self.x.tolist(),
            "U": self.U.tolist(),
            "d": self.d.tolist(),
            "next_output": None if math.isinf(self._next_output) else self._next_output,
            "counters": {
                k: getattr(self, k) for k in ("n_steps", "n_sets", "n_used", "n_edited", "n_rejected")
            },
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], dynamics: Dynamics, layout: StateLayout = NAV9) -> GeonsFilter:
        """Rebuild a filter saved by ``to_dict`` (the dynamics object is supplied again by the caller)."""
        if data.get("format") != "navloop.geons.v1":
            raise ValueError(
                f"geons checkpoint: field format: expected 'navloop.geons.v1', got {data.get('format')!r}"
            )
        if tuple(data["names"]) != layout.output_names:
            raise ValueError(f"geons checkpoint: field names: {data['names']} do not match the layout")
        n = layout.n
        self = cls(GeonsConfig.from_dict(data["config"]), dynamics, np.zeros(n), np.eye(n), data["t"], layout)
        self.x = np.array(data["x"], dtype=float)
        self.U = np.array(data["U"], dtype=float)
        self.d = np.array(data["d"], dtype=float)
        self._next_output = math.inf if data["next_output"] is None else float(data["next_output"])
        for k, v in data["counters"].items():
            setattr(self, k, int(v))
        return self
