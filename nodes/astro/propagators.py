"""Orbit propagators: the truth integrator and the onboard (GEONS-like) fixed-step dynamics.

Truth (seed 000, Table 1: 8(9) variable-step Runge-Kutta): scipy's adaptive DOP853 with its dense
output, all spacecraft of a formation in one vectorised state (one force-model call evaluates the four
spacecraft together; their step sizes are alike since they fly in formation). The integration is split
into segments at every burn start and end, and inside a segment it stops at every Earth-shadow boundary
(penumbra entry/exit, umbra entry/exit): a step found to cross one is discarded, the boundary located on
its dense output (to 1e-10 s) and the integration redone up to it, so no step mixes stages from both
sides of a discontinuity of the force's derivatives. Measured on the oracle's L3 case: without the redo
the 3-day trajectory moved by 0.54 m between rtol 1e-13 and 3e-14; with it by 0.5 mm, the same as
without SRP. During burns the state also carries the mass and the thrust delta-v (3 integrated
components), which give ``mean_thrust_accel`` exactly.

Onboard (Table 1: 4th-order fixed-step Runge-Kutta, 30 s): ``OnboardDynamics.rk4_step`` integrates the
state and the 6x6 state transition matrix together, the STM by the variational equations
dPhi/dt = A(t) Phi with A = [[0, I], [da/dr, da/dv]] evaluated at each RK stage. Its truncation error on
the 1.2 x 25 Re orbit (against this module's DOP853 on the same onboard force model) is ~0.9 m over the
first perigee pass, 15 m after one day and 150 m after six (along-track drift from each perigee); it
scales as step^4 (10-s steps: 0.18 m after one day).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from scipy.integrate import DOP853
from scipy.optimize import brentq

from nodes.astro import srp
from nodes.astro.constants import EARTH_SHADOW_RADIUS
from nodes.astro.forces import _DRAG_CEILING_RADIUS2, _TERMINATOR_MARGIN, ForceModel, ForceModelConfig
from nodes.astro.srp import P_D2

if TYPE_CHECKING:
    from nodes.astro.maneuvers import FiniteBurn
    from nodes.astro.spacecraft import SpacecraftProperties
    from nodes.astro.time import Epoch

# Default truth tolerances: relative 1e-13 (|r| ~ 1e7..1e8 m -> ~1e-6..1e-5 m per step), absolute
# 1e-7 m and 1e-10 m/s, close to the Orekit reference case's (dP = 1e-7 m).
TRUTH_RTOL = 1e-13
TRUTH_ATOL_POS = 1e-7
TRUTH_ATOL_VEL = 1e-10
_EYE6 = np.eye(6)
_ZERO3 = np.zeros(3)


@dataclass
class TruthSpacecraft:
    """What the truth propagator needs of a spacecraft (the scenario's spacecraft objects also fit)."""

    name: str
    initial_state: np.ndarray  # (6,) EME2000 m, m/s at t = 0
    properties: SpacecraftProperties
    burns: list[FiniteBurn] = field(default_factory=list)


@dataclass
class _Segment:
    """One burn-free or burn-containing stretch: its steps' dense outputs and the constant extras."""

    t0: float
    t1: float
    burning: bool  # state is (n, 10) [r, v, m, dv] if True, else (n, 6) with mass/dv constant
    mass: np.ndarray  # (n,) constant mass in a coast segment
    dv: np.ndarray  # (n, 3) constant accumulated thrust delta-v in a coast segment
    t_nodes: list[float] = field(default_factory=list)
    dense: list = field(default_factory=list)

    def evaluate(self, t: np.ndarray, n: int) -> np.ndarray:
        """(n, len(t), 10) [r, v, m, dv] at times t inside the segment."""
        edges = np.asarray(self.t_nodes)
        k = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(self.dense) - 1)
        out = np.empty((n, len(t), 10))
        for j in np.unique(k):
            sel = k == j
            y = self.dense[j](t[sel])  # (dim, m)
            width = 10 if self.burning else 6
            out[:, sel, :width] = y.reshape(n, width, -1).transpose(0, 2, 1)
        if not self.burning:
            out[:, :, 6] = self.mass[:, None]
            out[:, :, 7:] = self.dv[:, None, :]
        return out


class TruthPropagator:
    """Truth trajectories of several spacecraft: ``propagate(duration_s)``, then ``states(t)``.

    After ``propagate``: ``evaluations`` counts force-model calls, ``shadow_events`` lists the located
    shadow boundaries as (t, spacecraft index, "penumbra_entry" | "umbra_entry" | "umbra_exit" |
    "penumbra_exit").
    """

    def __init__(
        self,
        epoch: Epoch,
        force_config: ForceModelConfig | ForceModel,
        spacecraft_list: list,
        rtol: float = TRUTH_RTOL,
        atol_pos: float = TRUTH_ATOL_POS,
        atol_vel: float = TRUTH_ATOL_VEL,
    ):
        if not spacecraft_list:
            raise ValueError("TruthPropagator: spacecraft_list is empty")
        self.epoch = epoch
        # a ready ForceModel may be passed instead of a configuration (tests use simplified Earth rotation)
        self._given_model = force_config if isinstance(force_config, ForceModel) else None
        self.config = force_config.config if self._given_model else force_config
        self.spacecraft = list(spacecraft_list)
        self.n = len(self.spacecraft)
        self._x0 = np.array([np.asarray(sc.initial_state, float).reshape(6) for sc in self.spacecraft])
        self._props = [sc.properties for sc in self.spacecraft]
        self._cd_a = np.array([p.cd * p.drag_area_m2 for p in self._props])
        self._cr_a = np.array([p.cr * p.srp_area_m2 for p in self._props])
        self._rtol, self._tol_pv = rtol, (atol_pos, atol_vel)
        self._segments: list[_Segment] = []
        self.force_model: ForceModel | None = None
        self.evaluations = 0
        self.duration = 0.0

    # -- set-up ----------------------------------------------------------------------------------
    def _abs_tol(self, width: int) -> np.ndarray:
        per_sc = [self._tol_pv[0]] * 3 + [self._tol_pv[1]] * 3 + [1e-6] + [1e-10] * 3
        return np.tile(per_sc[:width], self.n)

    def _burns_active(self, t_mid: float) -> list[list[FiniteBurn]]:
        return [[b for b in sc.burns if b.start_s <= t_mid < b.end_s] for sc in self.spacecraft]

    def _rhs(self, active: list[list[FiniteBurn]], burning: bool, mass: np.ndarray):
        fm, n, width = self.force_model, self.n, 10 if burning else 6
        cd_a, cr_a = self._cd_a, self._cr_a

        def fun(t: float, y: np.ndarray) -> np.ndarray:
            self.evaluations += 1
            Y = y.reshape(n, width)
            r, v = Y[:, :3], Y[:, 3:6]
            m = Y[:, 6] if burning else mass
            out = np.empty_like(Y)
            out[:, :3] = v
            out[:, 3:6] = fm.accel(t, r, v, cd_a / m, cr_a / m)
            if burning:
                out[:, 6:] = 0.0
                for i, burns in enumerate(active):
                    for b in burns:
                        a_thr = (b.thrust_n / m[i]) * b.unit_vector_eme2000(r[i], v[i])
                        out[i, 3:6] += a_thr
                        out[i, 7:10] += a_thr
                        out[i, 6] -= b.mass_flow_kg_s
            return out.ravel()

        return fun

    def _gates(self, width: int):
        """Shadow-boundary functions of all spacecraft at (t, y), or None without shadowed SRP."""
        if not (self.config.srp and self.config.shadow):
            return None
        fm, n = self.force_model, self.n

        def gates(t: float, y: np.ndarray) -> np.ndarray:
            return srp.shadow_gates(y.reshape(n, width)[:, :3], fm.sun_moon(t)[:3]).ravel()

        return gates

    # -- propagation -----------------------------------------------------------------------------
    def propagate(self, duration_s: float) -> TruthPropagator:
        """Integrate from t = 0 to ``duration_s`` (model seconds); returns self."""
        if not duration_s > 0.0:
            raise ValueError(f"TruthPropagator.propagate: duration_s must be > 0, got {duration_s!r}")
        self.force_model = self._given_model or ForceModel(
            self.config, self.epoch, chunk_s=duration_s + 86400.0
        )
        cuts = {0.0, float(duration_s)}
        for sc in self.spacecraft:
            for b in sc.burns:
                cuts.update(t for t in (b.start_s, b.end_s) if 0.0 < t < duration_s)
        cuts = sorted(cuts)
        x = np.hstack([self._x0, np.array([[p.mass_kg] for p in self._props]), np.zeros((self.n, 3))])
        self._segments, self.evaluations, h = [], 0, None
        self.shadow_events: list[tuple[float, int, str]] = []
        for t0, t1 in itertools.pairwise(cuts):
            active = self._burns_active(0.5 * (t0 + t1))
            burning = any(active)
            seg = _Segment(t0, t1, burning, x[:, 6].copy(), x[:, 7:].copy())
            width = 10 if burning else 6
            y_end, h = self._integrate(
                seg, x[:, :width].ravel().copy(), self._rhs(active, burning, seg.mass), width, h
            )
            x[:, :width] = y_end.reshape(self.n, width)
            self._segments.append(seg)
        self.duration = float(duration_s)
        return self

    def _integrate(self, seg: _Segment, y0: np.ndarray, fun, width: int, h: float | None):
        """Integrate one segment, stopping at shadow boundaries; fills seg.t_nodes/dense; returns (y, h)."""
        gates, atol = self._gates(width), self._abs_tol(width)
        t, y = seg.t0, y0
        seg.t_nodes.append(t)
        side = np.where(gates(t, y) < 0.0, -1.0, 1.0) if gates else None
        while t < seg.t1:
            t, y, h, hit = self._run(fun, t, y, seg.t1, h, atol, seg, gates, side)
            if hit is not None:
                # The step that crossed the boundary mixed lit and shadowed stages: redo it up to the
                # boundary (located on its dense output, good to ~1e-10 s), then restart from there.
                t_old, y_old, t_root, k = hit
                t, y = t_old, y_old
                if t_root > t_old:
                    t, y, h, _ = self._run(fun, t_old, y_old, t_root, h, atol, seg, None, None)
                side[k] = -side[k]
                kind = ("penumbra", "umbra")[k % 2] + ("_exit" if side[k] > 0 else "_entry")
                self.shadow_events.append((t_root, k // 2, kind))
        seg.t_nodes[-1] = seg.t1  # the last node is the segment end exactly
        return y, h

    def _run(self, fun, t0, y0, t1, h, atol, seg, gates, side):
        """DOP853 from t0 to t1, storing the steps in seg, until t1 or the first step whose end lies
        across a shadow boundary (that step is not stored). Returns (t, y, h, hit) where hit is None or
        (t_old, y_old, t_root, gate index) of that step."""
        solver = DOP853(fun, t0, y0, t1, rtol=self._rtol, atol=atol, first_step=min(h or np.inf, t1 - t0))
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed":
                raise RuntimeError(f"TruthPropagator: integration failed at t = {solver.t}: {message}")
            dense = solver.dense_output()
            if gates is not None:
                crossed = np.nonzero(np.where(gates(solver.t, solver.y) < 0.0, -1.0, 1.0) != side)[0]
                if crossed.size:
                    roots = [
                        brentq(
                            lambda s, k=k, dense=dense: gates(s, dense(s))[k],
                            solver.t_old,
                            solver.t,
                            xtol=1e-10,
                            rtol=1e-15,
                        )
                        for k in crossed
                    ]
                    first = int(np.argmin(roots))
                    hit = (solver.t_old, dense(solver.t_old), roots[first], int(crossed[first]))
                    return solver.t_old, hit[1], solver.step_size, hit
            seg.dense.append(dense)
            seg.t_nodes.append(solver.t)
        return solver.t, solver.y, solver.step_size, None

    # -- results ---------------------------------------------------------------------------------
    def _full_states(self, t: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, float))
        if not self._segments:
            raise RuntimeError("TruthPropagator: call propagate() first")
        if np.any(t < 0.0) or np.any(t > self.duration):
            raise ValueError(f"TruthPropagator: times must lie in [0, {self.duration}] s")
        out = np.empty((self.n, len(t), 10))
        starts = np.array([s.t0 for s in self._segments])
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self._segments) - 1)
        for j in np.unique(k):
            sel = k == j
            out[:, sel] = self._segments[j].evaluate(t[sel], self.n)
        return out

    def states(self, t: np.ndarray) -> np.ndarray:
        """(n_sc, N, 6) EME2000 position and velocity (m, m/s) at model times t."""
        return self._full_states(t)[:, :, :6]

    def masses(self, t: np.ndarray) -> np.ndarray:
        """(n_sc, N) spacecraft masses, kg."""
        return self._full_states(t)[:, :, 6]

    def thrust_delta_v(self, t: np.ndarray) -> np.ndarray:
        """(n_sc, N, 3) thrust delta-v accumulated since t = 0, EME2000, m/s."""
        return self._full_states(t)[:, :, 7:]

    def mean_thrust_accel(self, i_sc: int, t_start: float, t_end: float) -> np.ndarray:
        """Mean thrust acceleration over [t_start, t_end] of spacecraft i_sc: delta-v / duration, (3,) m/s^2."""
        if not t_end > t_start:
            raise ValueError(f"mean_thrust_accel: t_end ({t_end!r}) must exceed t_start ({t_start!r})")
        dv = self.thrust_delta_v(np.array([t_start, t_end]))[i_sc]
        return (dv[1] - dv[0]) / (t_end - t_start)


def rk4_step(derivs, t: float, y: np.ndarray, h: float, *args) -> np.ndarray:
    """The classical 4th-order Runge-Kutta step of dy/dt = derivs(t, y, *args) from t over h: the one
    fixed-step integrator of the onboard dynamics and of the analysis' predictions."""
    h2 = 0.5 * h
    k1 = derivs(t, y, *args)
    k2 = derivs(t + h2, y + h2 * k1, *args)
    k3 = derivs(t + h2, y + h2 * k2, *args)
    k4 = derivs(t + h, y + h * k3, *args)
    return y + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


class _KernelStep:
    """``OnboardDynamics.rk4_step`` by the compiled kernel (``nodes.astro.onboard_kernel``), for a force
    model it covers: a Chebyshev-evaluated gravity field and any of third bodies, drag, SRP."""

    def __init__(self, fm: ForceModel, cr_am: float) -> None:
        from nodes.astro import onboard_kernel

        plan = fm.gravity.field._plan(2)
        self.fm, self._step = fm, onboard_kernel.step
        self._grav = (plan.chebyshev, plan.rows_ri, plan.n.astype(np.int64), plan.m.astype(np.int64))
        self._radius = fm.gravity.field.radius
        self._cr_am = cr_am if fm.config.srp else 0.0
        drag2 = _DRAG_CEILING_RADIUS2 if fm.config.drag is not None else 0.0
        shadow = 1.0 if fm.config.srp and fm.config.shadow else 0.0
        self._limits = np.array([drag2, _TERMINATOR_MARGIN, EARTH_SHADOW_RADIUS, shadow])
        self._n_bodies = len(fm.config.third_bodies)

    @classmethod
    def of(cls, fm: ForceModel, cr_am: float) -> _KernelStep | None:
        field = fm.gravity.field
        return cls(fm, cr_am) if field is not None and field._plan(2).chebyshev is not None else None

    def __call__(self, t: float, x6: np.ndarray, h: float, a_extra: np.ndarray | None) -> np.ndarray | None:
        Rs = np.empty((3, 3, 3))
        bodies = np.empty((3, self._n_bodies, 5))
        suns = np.zeros((3, 6))
        for i, s in enumerate((t, t + 0.5 * h, t + h)):
            tt = self.fm._time_terms(s)
            Rs[i] = tt.R
            if self._n_bodies:
                bodies[i] = tt.bodies
            if tt.sun is not None:
                suns[i, :3], suns[i, 3:] = tt.sun, tt.sun_unit
        Y = np.empty((6, 7))
        extra = _ZERO3 if a_extra is None else a_extra
        ok = self._step(
            np.asarray(x6, float), float(h), Rs, bodies, suns, self._cr_am, P_D2, extra, *self._grav,
            self._radius, self._limits, Y,
        )  # fmt: skip
        return Y if ok else None


class OnboardDynamics:
    """The onboard filter's dynamics: fixed-step RK4 of the state and its 6x6 STM.

    ``force_model``: a ``ForceModel`` or a ``ForceModelConfig`` (built for ``epoch``);
    ``spacecraft_props``: the properties the filter assumes (drag and SRP area-to-mass).
    """

    def __init__(
        self, force_model: ForceModel | ForceModelConfig, spacecraft_props: SpacecraftProperties, epoch: Epoch
    ):
        self.force_model = (
            ForceModel(force_model, epoch) if isinstance(force_model, ForceModelConfig) else force_model
        )
        self.props, self.epoch = spacecraft_props, epoch
        self._cd_am = spacecraft_props.cd * spacecraft_props.drag_area_m2 / spacecraft_props.mass_kg
        self._cr_am = spacecraft_props.cr * spacecraft_props.srp_area_m2 / spacecraft_props.mass_kg
        self._kernel = _KernelStep.of(self.force_model, self._cr_am)

    def _derivs(self, t: float, Y: np.ndarray, a_extra) -> np.ndarray:
        """d/dt of Y = [x | Phi] (6 x 7): [[v | Phi_v], [a | G Phi_r + Dv Phi_v]]."""
        a, G, Dv = self.force_model.accel_and_jacobian_one(t, Y[:3, 0], Y[3:, 0], self._cd_am, self._cr_am)
        out = np.empty((6, 7))
        out[:3] = Y[3:]
        # whole columns, the state's included: column 0 is then replaced by the acceleration
        out[3:] = G @ Y[:3] if Dv is None else G @ Y[:3] + Dv @ Y[3:]
        out[3:, 0] = a if a_extra is None else a + a_extra
        return out

    def rk4_step(self, t: float, x6: np.ndarray, dt: float, a_extra: np.ndarray | None = None):
        """One RK4 step from model time t: returns (x6 at t + dt, STM Phi(t + dt, t) 6x6).

        ``a_extra``: an EME2000 acceleration (m/s^2) held constant over the step (e.g. the
        accelerometer's 10-s average), added to the modelled forces.
        """
        a_extra = None if a_extra is None else np.asarray(a_extra, float)
        Y = self._kernel(t, x6, dt, a_extra) if self._kernel else None
        if Y is None:  # no kernel for this force model, or a stage with drag or in possible shadow
            Y = np.empty((6, 7))
            Y[:, 0] = x6
            Y[:, 1:] = _EYE6
            Y = rk4_step(self._derivs, t, Y, dt, a_extra)
        return Y[:, 0].copy(), np.ascontiguousarray(Y[:, 1:])

    def propagate(self, t0: float, x0: np.ndarray, t1: float, step: float = 30.0):
        """RK4 from t0 to t1 in steps of ``step`` (the last one shortened to land on t1).

        Returns (times (K,), states (K, 6), Phi(t1, t0) 6x6); times include t0 and t1.
        """
        if not step > 0.0:
            raise ValueError(f"OnboardDynamics.propagate: step must be > 0, got {step!r}")
        n = int(np.ceil((t1 - t0) / step - 1e-9))
        times = [float(t0)]
        xs = [np.asarray(x0, float)]
        phi = np.eye(6)
        x, t = xs[0], float(t0)
        for k in range(n):
            dt = min(step, t1 - t) if k == n - 1 else step
            x, p = self.rk4_step(t, x, dt)
            phi = p @ phi
            t = t0 + step * (k + 1) if k < n - 1 else float(t1)
            times.append(t)
            xs.append(x)
        return np.array(times), np.array(xs), phi
