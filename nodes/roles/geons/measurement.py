"""GPS pseudorange measurement model of the onboard filter.

The receiver reports each SV's EME2000 position at the transmit time it assumed, so the SV side needs
no light-time iteration here. The receiver side is at the true receive time t_tag - bias, where t_tag is
the receiver's time tag and the filter's state epoch: r_rx = r(t_tag) - v·bias to first order (the
second-order term a·bias²/2 is below 1e-4 m for millisecond biases). So, with c·b the clock bias in
metres (the internal clock unit, see ``state``):

    rho = |r_sv - r + v·(c·b)/c| + c·b

SV clock, ionosphere and relativistic terms are taken as corrected by the receiver (none is estimated).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from msgs_py.records import EDIT_INVALID, EDIT_LOW_RAY, EDIT_NONE
from nodes.astro.constants import C_LIGHT, R_EARTH
from nodes.roles.geons.state import NAV9, StateLayout


def pseudorange_model(
    x: np.ndarray, sv_pos: np.ndarray, layout: StateLayout = NAV9
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Predicted pseudoranges (m,), their partials H (m, n) w.r.t. the internal state, and the
    receiver positions' line-of-sight unit vectors (m, 3), for SV positions ``sv_pos`` (m, 3) EME2000."""
    r, v = x[layout["position"]], x[layout["velocity"]]
    cb = x[layout.blocks["clock"].start]
    los = sv_pos - (r - v * (cb / C_LIGHT))
    rng = np.sqrt(np.einsum("ij,ij->i", los, los))
    u = los / rng[:, None]
    H = np.zeros((sv_pos.shape[0], layout.n))
    H[:, layout["position"]] = -u
    H[:, layout["velocity"]] = u * (cb / C_LIGHT)
    H[:, layout.blocks["clock"].start] = 1.0 + (u @ v) / C_LIGHT
    return rng + cb, H, u


def min_ray_height(r_rx: np.ndarray, sv_pos: np.ndarray) -> np.ndarray:
    """Minimum height above a sphere of radius R_EARTH (m) of each straight ray from the receiver
    ``r_rx`` (3,) to the SVs ``sv_pos`` (m, 3), EME2000: the closest point of the segment to the geocentre."""
    los = sv_pos - r_rx
    length2 = np.einsum("ij,ij->i", los, los)
    s = np.clip(-(los @ r_rx) / length2, 0.0, 1.0)  # fraction along the segment of the closest point
    closest = r_rx + s[:, None] * los
    return np.sqrt(np.einsum("ij,ij->i", closest, closest)) - R_EARTH


@dataclass(frozen=True)
class Linearized:
    """One measurement set linearised about the filter's a-priori state (internal units)."""

    z: np.ndarray  # (m,) measured values
    predicted: np.ndarray  # (m,) h(x) at the a-priori state
    H: np.ndarray  # (m, n) partials dh/dx there
    variance: np.ndarray  # (m,) noise variances
    edits: np.ndarray  # (m,) the model's own edit code per measurement (EDIT_NONE: test it)
    ids: np.ndarray  # (m,) what identifies each measurement in the residuals (PRN)
    geometry: np.ndarray  # what ``predict`` needs again (the SV positions)


class PseudorangeModel:
    """The onboard filter's measurement model of a pseudorange set: predicted values and partials
    (``pseudorange_model``), the noise (the configured sigma, or the receiver's), and the edit rules
    that need no innovation: an invalid value (non-finite, sigma <= 0) and a ray below the minimum
    height (``min_ray_height``)."""

    def __init__(self, config, layout: StateLayout = NAV9) -> None:
        self.config, self.layout = config, layout

    def linearize(self, x: np.ndarray, ps) -> Linearized:
        cfg, lay = self.config, self.layout
        pts = ps.points
        sv = np.column_stack((pts["x"], pts["y"], pts["z"])).astype(float)
        z = pts["pseudorange"].astype(float)
        sigma = (
            pts["sigma"].astype(float) if cfg.use_receiver_sigma else np.full(z.size, cfg.sigma_pseudorange_m)
        )
        valid = np.isfinite(z) & np.isfinite(sv).all(axis=1) & (sigma > 0)
        sv_safe = np.where(valid[:, None], sv, 1.0e8)  # keeps the geometry finite for invalid rows
        rho0, H, _ = pseudorange_model(x, sv_safe, lay)
        r_rx = x[:3] - x[3:6] * (x[lay.blocks["clock"].start] / C_LIGHT)
        low_ray = min_ray_height(r_rx, sv_safe) < cfg.min_ray_height_m
        edits = np.where(~valid, EDIT_INVALID, np.where(low_ray, EDIT_LOW_RAY, EDIT_NONE))
        return Linearized(z, rho0, H, sigma**2, edits, pts["prn"], sv_safe)

    def predict(self, x: np.ndarray, lin: Linearized) -> np.ndarray:
        """h(x) for the set's measurements (e.g. the post-update residuals)."""
        return pseudorange_model(x, lin.geometry, self.layout)[0]
