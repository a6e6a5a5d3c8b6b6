"""Estimation errors over time for one spacecraft: estimate minus truth at the estimate times.

Position/velocity errors in EME2000 and in the radial / along-track / cross-track (RTN) frame of the
true orbit, clock bias / drift / drift-rate errors, the filter's formal 1-sigma for each (square roots of
the covariance diagonal, rotated to RTN for the RTN sigmas), the normalised estimation error squared of
position and velocity (NEES, eᵀ·P⁻¹·e with the 3x3 covariance block), orbit radius in Re, SVs tracked,
and the maneuver intervals seen on ``gnc/accel``.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, fields, replace

import numpy as np

from nodes.analysis.align import clock_at, truth_at
from nodes.analysis.bagio import SpacecraftSeries
from nodes.astro.constants import RE
from nodes.astro.frames import rotation_eme2000_to_rtn

ACCEL_STEP = 10.0  # s, the GN&C averaging interval: gnc/accel marks of one maneuver are this far apart


@dataclass(frozen=True)
class Maneuver:
    label: str  # M1, M2, ... in time order
    start: float  # model s: first 10-s mark minus the averaging interval
    end: float  # model s: last 10-s mark
    delta_v: float  # m/s, sum of |measured average acceleration| * 10 s


@dataclass
class ErrorSeries:
    """Errors of one spacecraft at its estimate times ``t`` (only those with truth on both sides)."""

    name: str
    t: np.ndarray  # (p,) model s
    truth_r: np.ndarray  # (p, 3) m, EME2000
    truth_v: np.ndarray  # (p, 3) m/s
    est_r: np.ndarray  # (p, 3)
    est_v: np.ndarray  # (p, 3)
    pos: np.ndarray  # (p, 3) estimate - truth, EME2000, m
    vel: np.ndarray  # (p, 3) m/s
    pos_rtn: np.ndarray  # (p, 3) radial, along, cross, m
    vel_rtn: np.ndarray  # (p, 3) m/s
    pos_sigma: np.ndarray  # (p, 3) formal 1-sigma, EME2000 axes, m
    vel_sigma: np.ndarray  # (p, 3) m/s
    pos_sigma_rtn: np.ndarray  # (p, 3) m
    vel_sigma_rtn: np.ndarray  # (p, 3) m/s
    clock: np.ndarray  # (p, 3) bias s, drift s/s, drift rate s/s^2 (estimate - truth)
    clock_sigma: np.ndarray  # (p, 3)
    pos_nees: np.ndarray  # (p,) eᵀ·P⁻¹·e of position (chi-square, 3 dof, for a consistent filter)
    vel_nees: np.ndarray  # (p,)
    radius_re: np.ndarray  # (p,) true orbit radius, Earth radii
    n_used: np.ndarray  # (p,)

    def since(self, t0: float) -> ErrorSeries:
        """The estimates at t >= t0 only."""
        keep = self.t >= t0
        return replace(
            self, **{f.name: getattr(self, f.name)[keep] for f in fields(self) if f.name != "name"}
        )

    @property
    def pos_rss(self) -> np.ndarray:
        return np.linalg.norm(self.pos, axis=1)

    @property
    def vel_rss(self) -> np.ndarray:
        return np.linalg.norm(self.vel, axis=1)

    @property
    def pos_rss_sigma(self) -> np.ndarray:
        """Formal RSS 1-sigma: sqrt(trace of the position covariance), m."""
        return np.linalg.norm(self.pos_sigma, axis=1)

    @property
    def vel_rss_sigma(self) -> np.ndarray:
        return np.linalg.norm(self.vel_sigma, axis=1)


def _rotated_sigma(R: np.ndarray, cov: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("pij,pjk,pik->pi", R, cov, R))


def _nees(err: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """eᵀ·P⁻¹·e per row; NaN where the block is singular."""
    if not len(err):
        return np.zeros(0)
    try:
        return np.einsum("pi,pi->p", err, np.linalg.solve(cov, err[..., None])[..., 0])
    except np.linalg.LinAlgError:  # some block singular: row by row
        out = np.full(len(err), np.nan)
        for k in range(len(err)):
            with contextlib.suppress(np.linalg.LinAlgError):
                out[k] = err[k] @ np.linalg.solve(cov[k], err[k])
        return out


def errors(series: SpacecraftSeries, max_gap: float = 60.0) -> ErrorSeries:
    """Errors of every estimate that has truth around it (others are dropped)."""
    r, v = truth_at(series.truth_t, series.truth_r, series.truth_v, series.est_t, max_gap)
    keep = np.isfinite(r[:, 0])
    t, r, v = series.est_t[keep], r[keep], v[keep]
    x, cov = series.est_state[keep], series.est_cov[keep]
    clock_true = clock_at(series.clock_t, series.clock, t, max_gap)
    R = rotation_eme2000_to_rtn(r, v)
    pos, vel = x[:, :3] - r, x[:, 3:6] - v
    sigma = np.sqrt(np.clip(np.diagonal(cov, axis1=1, axis2=2), 0.0, None))
    return ErrorSeries(
        name=series.name,
        t=t,
        truth_r=r,
        truth_v=v,
        est_r=x[:, :3],
        est_v=x[:, 3:6],
        pos=pos,
        vel=vel,
        pos_rtn=np.einsum("pij,pj->pi", R, pos),
        vel_rtn=np.einsum("pij,pj->pi", R, vel),
        pos_sigma=sigma[:, :3],
        vel_sigma=sigma[:, 3:6],
        pos_sigma_rtn=_rotated_sigma(R, cov[:, :3, :3]),
        vel_sigma_rtn=_rotated_sigma(R, cov[:, 3:6, 3:6]),
        clock=x[:, 6:9] - clock_true,
        clock_sigma=sigma[:, 6:9],
        pos_nees=_nees(pos, cov[:, :3, :3]),
        vel_nees=_nees(vel, cov[:, 3:6, 3:6]),
        radius_re=np.linalg.norm(r, axis=1) / RE,
        n_used=series.n_used[keep],
    )


def maneuvers(accel_t: np.ndarray, accel: np.ndarray, step: float = ACCEL_STEP) -> list[Maneuver]:
    """Maneuvers as runs of consecutive gnc/accel marks (a gap of more than 1.5 steps starts a new one)."""
    if len(accel_t) == 0:
        return []
    breaks = np.nonzero(np.diff(accel_t) > 1.5 * step)[0] + 1
    out = []
    for n, idx in enumerate(np.split(np.arange(len(accel_t)), breaks), start=1):
        dv = float(np.linalg.norm(accel[idx], axis=1).sum() * step)
        out.append(Maneuver(f"M{n}", float(accel_t[idx[0]] - step), float(accel_t[idx[-1]]), dv))
    return out
