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

import numpy as np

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
