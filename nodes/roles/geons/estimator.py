"""The onboard estimator as the geons role drives it: the protocol, the shared base, and the choice.

``Estimator`` is what the role's model (``model.py``) calls, in stamp order: ``apply_acceleration`` for
each GN&C 10-s average, ``process`` for each pseudorange set, ``propagate_to`` to coast; each returns
the ``GeonsOutput`` records it passed, in time order; ``counters`` feeds the health diagnostics and
``to_dict`` is the checkpoint. A scenario picks the estimator with ``onboard.estimator``
(``nodes.roles.ESTIMATORS``; ``navloop run --estimator NAME``).

``OnboardEstimator`` is the part the estimators here share, over the same models: the time grid (RK4
steps of ``step_s`` on absolute multiples, cut only at requested stops, output times and maneuver
marks, so the trajectory never depends on where the caller stops), the state's time update (the onboard
dynamics and the clock transition, ``nodes.astro``), the process noise, the measurement loop over the
record's measurement model (``measurements``: predicted values, partials, noise and its own edit rules),
the outputs and the checkpoint. A subclass keeps the covariance its own way (``GeonsFilter``: UD factors;
``ekf.PlainEkf``: the full matrix) through its methods ``_set_covariance``, ``_time_update``,
``_innovation``, ``_measurement_update``, ``_hph``, ``_ud``, ``_scale_covariance`` and ``covariance``.

Maneuvers: the process noise of each GN&C 10-s average comes from the accelerometer's knowledge errors
correlated over the burn (``burn_noise``; a burn is a run of averages whose marks are 10 s apart).
Measurements: sequential scalar updates with the residual edit against the full innovation variance,
each set also tested jointly against its a-priori covariance, underweighting when the prior dominates a
measurement's noise, and the re-acquisition rule after a run of rejected sets (``editing``).
"""

from __future__ import annotations

import math
from typing import Any, Protocol

import numpy as np

from msgs_py.records import EDIT_NONE, EDIT_RESIDUAL, RESIDUAL_DTYPE, AveragedAcceleration, PseudorangeSet
from nodes.astro.clock import clock_noise_covariance, clock_transition_matrix
from nodes.astro.constants import C_LIGHT
from nodes.roles.geons.burn_noise import BurnKnowledge, burn_accel_covariance
from nodes.roles.geons.config import GeonsConfig
from nodes.roles.geons.editing import (
    RejectionRun,
    consistent_subset,
    reacquisition_scales,
    underweighted_variance,
)
from nodes.roles.geons.measurement import PseudorangeModel
from nodes.roles.geons.outputs import GeonsOutput
from nodes.roles.geons.state import NAV9, StateLayout

ACCEL_AVERAGE_S = 10.0  # length of one GN&C acceleration average (seed 000, Table 1)
_COUNTERS = ("n_steps", "n_sets", "n_used", "n_edited", "n_rejected", "n_reacquisitions")
_T_EPS = 1e-9  # s; time comparisons tolerance (far below any step)


class Estimator(Protocol):
    t: float  # model seconds of the current state

    def apply_acceleration(self, avg: AveragedAcceleration) -> list[GeonsOutput]: ...

    def process(self, ps: PseudorangeSet) -> list[GeonsOutput]: ...

    def propagate_to(self, t: float) -> list[GeonsOutput]: ...

    def counters(self) -> dict[str, int]: ...

    def to_dict(self) -> dict[str, Any]: ...


class Dynamics(Protocol):
    def rk4_step(
        self, t: float, x6: np.ndarray, dt: float, a_extra: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of EME2000 position/velocity from t over dt: (new state, 6x6 STM)."""
        ...


class LateAccelerationError(ValueError):
    """An acceleration average arrived for an interval the filter has already propagated into."""


def estimator_class(name: str) -> type:
    """The estimator class of a name of ``nodes.roles.ESTIMATORS``."""
    import importlib

    from nodes.roles import ESTIMATORS

    module, _, attr = ESTIMATORS[name].partition(":")
    return getattr(importlib.import_module(module), attr)


class OnboardEstimator:
    """The shared base (see the module docstring). ``x0``/``P0`` in SI output units (m, m/s, s, s/s,
    s/s²; the layout's order)."""

    FORMAT = ""  # the checkpoint's format name

    def __init__(
        self,
        config: GeonsConfig,
        dynamics: Dynamics,
        x0: np.ndarray,
        P0: np.ndarray,
        t0: float,
        layout: StateLayout = NAV9,
    ) -> None:
        n, name = layout.n, type(self).__name__
        x0, P0 = np.asarray(x0, dtype=float), np.asarray(P0, dtype=float)
        if x0.shape != (n,) or P0.shape != (n, n):
            raise ValueError(f"{name}: x0 must be ({n},) and P0 ({n}, {n}), got {x0.shape}, {P0.shape}")
        if not (np.isfinite(x0).all() and np.isfinite(P0).all() and math.isfinite(t0)):
            raise ValueError(f"{name}: x0, P0 and t0 must be finite, got x0={x0}, t0={t0}")
        if not np.allclose(P0, P0.T, rtol=1e-12, atol=0.0):
            raise ValueError(f"{name}: P0 must be symmetric")
        if layout["position"] != slice(0, 3) or layout["velocity"] != slice(3, 6):
            raise ValueError(f"{name}: the layout must start with position then velocity")
        self.config = config
        self.dynamics = dynamics
        self.layout = layout
        # the measurement model of each measurement record the estimator takes
        self.measurements = {PseudorangeSet: PseudorangeModel(config, layout)}
        self.t = float(t0)
        scale = 1.0 / layout.to_output
        self.x = x0 * scale
        self._set_covariance(P0 * np.outer(scale, scale))
        self._next_output = self._next_multiple(self.t, config.output_interval_s)
        self.n_steps = 0
        self.n_sets = 0
        self.n_used = 0
        self.n_edited = 0
        self.n_rejected = 0
        self.n_reacquisitions = 0
        self.rejections = RejectionRun(config.reacquire_after_sets)
        self._burn_mark = -math.inf  # the last acceleration average's mark, and its index in its burn
        self._burn_k = 0

    # ----- the covariance, the subclass's own ---------------------------------------------------
    def _set_covariance(self, P: np.ndarray) -> None:
        """Take P (internal units) as the current covariance."""
        raise NotImplementedError

    def _time_update(self, phi: np.ndarray, dt: float, accel_cov: np.ndarray | None) -> None:
        """P <- Phi P Phi^T + Q over a step of dt s (Q: ``process_noise``)."""
        raise NotImplementedError

    def _innovation(self, h: np.ndarray, r: float) -> tuple[float, Any]:
        """h P h^T + r, and what ``_measurement_update`` may reuse of its computation."""
        raise NotImplementedError

    def _measurement_update(self, h: np.ndarray, r: float, residual: float, reuse: Any) -> None:
        """The scalar update of x and P by one measurement z = h x + v, var(v) = r."""
        raise NotImplementedError

    def _hph(self, H: np.ndarray) -> np.ndarray:
        """H P H^T (m, m) for the partials H (m, n)."""
        raise NotImplementedError

    def _ud(self) -> tuple[np.ndarray, np.ndarray]:
        """UD factors of P (the re-acquisition searches its scale on them)."""
        raise NotImplementedError

    def _scale_covariance(self, s: np.ndarray) -> None:
        """P <- diag(sqrt(s)) P diag(sqrt(s)) for per-state variance scale factors s (n,)."""
        raise NotImplementedError

    @property
    def covariance(self) -> np.ndarray:
        """Current covariance, SI output units."""
        raise NotImplementedError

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
        cov = self._average_covariance(avg.t_mark, accel, np.asarray(avg.covariance, dtype=float))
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

    def _average_covariance(self, t_mark: float, accel: np.ndarray, reported: np.ndarray) -> np.ndarray:
        """The process-noise covariance (m/s²)² of one 10-s average (``GeonsConfig.burn_noise``)."""
        cfg = self.config
        new_burn = t_mark - self._burn_mark > 1.5 * ACCEL_AVERAGE_S
        self._burn_k = 1 if new_burn else self._burn_k + 1
        self._burn_mark = t_mark
        if cfg.maneuver_accel_sigma_m_per_s2 is not None:
            return cfg.maneuver_accel_sigma_m_per_s2**2 * np.eye(3)
        if cfg.burn_noise == "reported":
            return reported
        knowledge = BurnKnowledge(
            cfg.burn_direction_sigma_deg,
            cfg.burn_magnitude_bias_ug,
            cfg.burn_scale_factor_percent,
            cfg.burn_temperature_ug,
            cfg.burn_magnitude_drift_um_s_sqrt_s,
        )
        if not np.isfinite(accel).all():
            return np.full((3, 3), np.nan)  # reported as a bad average by the caller
        return burn_accel_covariance(knowledge, accel, self._burn_k, ACCEL_AVERAGE_S)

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
        self._time_update(phi, dt, accel_cov)
        self.x = x
        self.t = t_next
        self.n_steps += 1

    def process_noise(self, dt: float, accel_cov: np.ndarray | None) -> np.ndarray:
        """Q over one step of dt s (internal units): white-noise acceleration, the maneuver average's
        knowledge error held constant over the step (G = [dt²/2; dt]), the clock's eq. 6."""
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
        return Q

    # ----- measurement update ------------------------------------------------------------------
    def update(self, ps: PseudorangeSet) -> GeonsOutput:
        """Process one pseudorange set; the filter must stand at ps.t_tag (``process`` gets it there).

        Sequential scalar updates in the set's order, linearised about the set's a-priori state (the
        range curvature over one update, < 1 cm, is negligible); a measurement the model's own rules
        edit (invalid, ray too low) is not used, then the residual ratio test edits the rest. The set is
        first tested as a whole against the a-priori covariance, which after a run of
        ``reacquire_after_sets`` rejected sets is inflated first (``editing``); an update uses the
        underweighted variance when the prior dominates the measurement's noise.
        """
        if abs(self.t - ps.t) > _T_EPS:
            raise ValueError(f"update: filter is at t={self.t}, measurement set at t_tag={ps.t}")
        model = self.measurements[type(ps)]
        lin = model.linearize(self.x, ps)
        res = np.zeros(len(lin.z), RESIDUAL_DTYPE)
        res["prn"] = lin.ids
        cfg = self.config
        x_prior = self.x.copy()
        tested = lin.edits == EDIT_NONE
        nu = lin.z[tested] - lin.predicted[tested]
        consistent = self._test_set(nu, lin.H[tested], lin.variance[tested]) if tested.any() else None
        prior = (self.state, self.covariance)
        prefit, innov_var, edited = [], [], []
        for i in range(len(lin.z)):
            resid = lin.z[i] - lin.predicted[i] - lin.H[i] @ (self.x - x_prior)
            s, reuse = self._innovation(lin.H[i], lin.variance[i])
            prefit.append(resid)
            innov_var.append(s)
            if lin.edits[i] != EDIT_NONE:
                edited.append(lin.edits[i])
            elif resid * resid > cfg.edit_ratio * s:
                edited.append(EDIT_RESIDUAL)
            else:
                var = lin.variance[i]
                r = underweighted_variance(var, s - var, cfg.underweight_beta, cfg.underweight_ratio)
                self._measurement_update(lin.H[i], r, resid, reuse)
                edited.append(EDIT_NONE)
        res["prefit"], res["innovation_sigma"], res["edited"] = prefit, np.sqrt(innov_var), edited
        res["postfit"] = lin.z - model.predict(self.x, lin)
        n_used = int(np.count_nonzero(res["edited"] == EDIT_NONE))
        n_edited = int(np.count_nonzero(res["edited"] == EDIT_RESIDUAL))
        n_rejected = len(lin.z) - n_used - n_edited
        self.n_sets += 1
        self.n_used += n_used
        self.n_edited += n_edited
        self.n_rejected += n_rejected
        all_edited = n_used == 0 and n_edited > 0
        self.rejections.record(None if consistent is None else all_edited or not consistent)
        return self.output("measurement", res, n_used, n_edited, n_rejected, prior)

    def _test_set(self, nu: np.ndarray, H: np.ndarray, r: np.ndarray) -> bool:
        """The set's joint test against the a-priori covariance, and the re-acquisition after a run of
        rejected sets (``editing``): True if the set (now) passes."""
        consistent, keep = consistent_subset(nu, self._hph(H), r, self.config.edit_ratio)
        if not self.rejections.reacquire:
            return consistent
        lay = self.layout
        blocks = [np.zeros(lay.n, bool) for _ in range(3)]  # clock, orbit, all states
        blocks[0][lay["clock"]] = True
        blocks[1][lay["position"]] = blocks[1][lay["velocity"]] = True
        blocks[2][:] = True
        s = reacquisition_scales(*self._ud(), H[keep], nu[keep], r[keep], self.config.edit_ratio, blocks)
        if np.any(s > 1.0):
            self._scale_covariance(s)
            self.n_reacquisitions += 1
        return True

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

    def counters(self) -> dict[str, int]:
        """Measurement sets and measurements so far: used, residual-edited, rejected by the model's
        rules; the current run of rejected sets and the re-acquisitions."""
        return {
            "sets": self.n_sets,
            "used": self.n_used,
            "edited": self.n_edited,
            "rejected": self.n_rejected,
            "rejected_sets_in_a_row": self.rejections.length,
            "reacquisitions": self.n_reacquisitions,
        }

    def output(
        self,
        kind: str,
        residuals: np.ndarray | None = None,
        n_used: int = 0,
        n_edited: int = 0,
        n_rejected: int = 0,
        prior: tuple[np.ndarray, np.ndarray] | None = None,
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
            prior_state=None if prior is None else prior[0],
            prior_covariance=None if prior is None else prior[1],
        )

    def _covariance_fields(self) -> dict[str, Any]:
        """The checkpoint's covariance entries."""
        raise NotImplementedError

    def _restore_covariance(self, data: dict[str, Any]) -> None:
        raise NotImplementedError

    def to_dict(self) -> dict[str, Any]:
        """Everything needed to resume bit-identically (JSON/YAML-safe: floats round-trip exactly)."""
        return {
            "format": self.FORMAT,
            "config": self.config.to_dict(),
            "names": list(self.layout.output_names),
            "t": self.t,
            "x": self.x.tolist(),
            **self._covariance_fields(),
            "next_output": None if math.isinf(self._next_output) else self._next_output,
            "counters": {k: getattr(self, k) for k in _COUNTERS},
            "rejection_run": [self.rejections.length, self.rejections.longest],
            "burn": [None if math.isinf(self._burn_mark) else self._burn_mark, self._burn_k],
        }

    @classmethod
    def from_dict(cls, data: dict[str, Any], dynamics: Dynamics, layout: StateLayout = NAV9):
        """Rebuild an estimator saved by ``to_dict`` (the dynamics object is supplied again by the caller)."""
        if data.get("format") != cls.FORMAT:
            raise ValueError(
                f"{cls.__name__} checkpoint: field format: expected {cls.FORMAT!r}, got {data.get('format')!r}"
            )
        if tuple(data["names"]) != layout.output_names:
            raise ValueError(
                f"{cls.__name__} checkpoint: field names: {data['names']} do not match the layout"
            )
        n = layout.n
        self = cls(GeonsConfig.from_dict(data["config"]), dynamics, np.zeros(n), np.eye(n), data["t"], layout)
        self.x = np.array(data["x"], dtype=float)
        self._restore_covariance(data)
        self._next_output = math.inf if data["next_output"] is None else float(data["next_output"])
        for k, v in data["counters"].items():
            setattr(self, k, int(v))
        self.rejections.length, self.rejections.longest = (int(v) for v in data["rejection_run"])
        mark, self._burn_k = data["burn"]
        self._burn_mark = -math.inf if mark is None else float(mark)
        return self
