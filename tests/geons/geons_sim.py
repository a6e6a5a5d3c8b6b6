"""Simple simulated GPS pseudoranges for the GEONS tests (test-only; the real receiver model lives in
nodes/roles/navigator/).

Constellation: the nominal 24-slot GPS reference (GPS SPS Performance Standard 2001, Table 3-1, as
listed in the project's facts file): circular orbits, a = 26 559.7 km, i = 55°, six planes with the RAANs
and slot arguments of latitude below, placed directly in EME2000 at t = 0 (no Greenwich angle and no
nodal regression: only the geometry matters to these tests).
"""

from __future__ import annotations

import math

import numpy as np

from msgs_py.records import PSEUDORANGE_DTYPE, PseudorangeSet
from nodes.astro.constants import C_LIGHT, MU_EARTH, R_EARTH
from nodes.roles.geons.measurement import min_ray_height

GPS_A = 26_559_700.0  # m
GPS_INC = math.radians(55.0)
# plane RAAN (deg): slot arguments of latitude (deg), GPS SPS PS 2001 Table 3-1
GPS_SLOTS = {
    272.847: (268.126, 161.786, 11.676, 41.806),
    332.847: (80.956, 173.336, 309.976, 204.376),
    32.847: (111.876, 11.796, 339.666, 241.556),
    92.847: (135.226, 265.446, 35.156, 167.356),
    152.847: (197.046, 302.596, 66.066, 333.686),
    212.847: (238.886, 345.226, 105.206, 135.346),
}
_RAAN = np.radians(np.repeat(list(GPS_SLOTS), 4))
_U0 = np.radians(np.concatenate(list(GPS_SLOTS.values())))
_N = math.sqrt(MU_EARTH / GPS_A**3)


def gps_positions(t: np.ndarray | float) -> np.ndarray:
    """EME2000 positions (24, 3) of the 24 slots at model time t (s)."""
    u = _U0 + _N * t
    cu, su, co, so = np.cos(u), np.sin(u), np.cos(_RAAN), np.sin(_RAAN)
    ci, si = math.cos(GPS_INC), math.sin(GPS_INC)
    return GPS_A * np.column_stack((co * cu - so * su * ci, so * cu + co * su * ci, su * si))


def elliptic_state(rp: float, ra: float, inc_deg: float, nu_deg: float) -> np.ndarray:
    """EME2000 position/velocity (6,) on an orbit with perigee/apogee radii rp, ra (m), argument of
    perigee and RAAN zero, at true anomaly nu."""
    a, e = (rp + ra) / 2, (ra - rp) / (ra + rp)
    p = a * (1 - e * e)
    nu, inc = math.radians(nu_deg), math.radians(inc_deg)
    r = p / (1 + e * math.cos(nu))
    pos = np.array([r * math.cos(nu), r * math.sin(nu), 0.0])
    vel = math.sqrt(MU_EARTH / p) * np.array([-math.sin(nu), e + math.cos(nu), 0.0])
    rot = np.array([[1, 0, 0], [0, math.cos(inc), -math.sin(inc)], [0, math.sin(inc), math.cos(inc)]])
    return np.concatenate((rot @ pos, rot @ vel))


def simulate_set(
    t_tag: float,
    x6_at_tag: np.ndarray,
    bias_s: float,
    dynamics,
    rng: np.random.Generator,
    noise_m: float,
    max_sv: int = 12,
    max_offbore_deg: float = 42.0,
    min_ray_height_m: float = 1_000_000.0,
) -> PseudorangeSet:
    """The pseudorange set tagged t_tag for a receiver whose true state at model time t_tag is x6_at_tag
    and whose clock is ahead by bias_s: receive at t_tag - bias, transmit time by light-time iteration,
    SV positions reported at transmit time. Visible: ray above the minimum height, receiver within
    max_offbore_deg of the SV's nadir; lowest PRNs first, at most max_sv."""
    x_rx, _ = dynamics.rk4_step(t_tag, x6_at_tag, -bias_s)
    r_rx = x_rx[:3]
    t_rx = t_tag - bias_s
    sv = gps_positions(t_rx)
    for _ in range(3):  # light time
        rng_geo = np.linalg.norm(sv - r_rx, axis=1)
        sv = gps_positions(t_rx - rng_geo / C_LIGHT)
    rng_geo = np.linalg.norm(sv - r_rx, axis=1)
    to_rx = (r_rx - sv) / rng_geo[:, None]
    cos_off = np.einsum("ij,ij->i", to_rx, -sv / np.linalg.norm(sv, axis=1)[:, None])
    ok = (min_ray_height(r_rx, sv) >= min_ray_height_m) & (cos_off >= math.cos(math.radians(max_offbore_deg)))
    idx = np.flatnonzero(ok)[:max_sv]
    pts = np.zeros(idx.size, PSEUDORANGE_DTYPE)
    pts["x"], pts["y"], pts["z"] = sv[idx].T
    pts["prn"] = idx + 1
    pts["pseudorange"] = rng_geo[idx] + C_LIGHT * bias_s + noise_m * rng.standard_normal(idx.size)
    pts["sigma"] = noise_m
    pts["cn0"] = 45.0
    return PseudorangeSet(t_tag=t_tag, points=pts)


RE = R_EARTH


def truth_arc(x9_0: np.ndarray, t0: float, n: int, step: float, dynamics, Q=None, rng=None) -> np.ndarray:
    """Truth states (n + 1, 9) on the grid t0 + k·step, internal units (clock in metres-equivalent):
    the filter's own dynamics and clock model, plus a draw of the discrete process noise Q if given."""
    out = np.empty((n + 1, 9))
    out[0] = x9_0
    chol = None if Q is None else np.linalg.cholesky(Q + 1e-30 * np.eye(9))
    clock_phi = np.array([[1, step, step**2 / 2], [0, 1, step], [0, 0, 1]])
    for k in range(n):
        x6, _ = dynamics.rk4_step(t0 + k * step, out[k, :6], step)
        out[k + 1] = np.concatenate((x6, clock_phi @ out[k, 6:]))
        if chol is not None:
            out[k + 1] += chol @ rng.standard_normal(9)
    return out


def measurement_sets(truth: np.ndarray, t0: float, step: float, dynamics, rng, noise_m: float, **kw):
    """One simulated set per truth row (see ``simulate_set``); rows without a visible SV are skipped."""
    sets = []
    for k, x in enumerate(truth):
        ps = simulate_set(t0 + k * step, x[:6], x[6] / C_LIGHT, dynamics, rng, noise_m, **kw)
        sets.append(ps)
    return sets
