"""Klobuchar broadcast ionosphere model (IS-GPS-200, 20.3.3.5.2.5), and where we evaluate it.

The model is for a user on the ground. For a receiver in orbit we evaluate it at the ray's point of
closest approach to the Earth (``visibility.closest_approach``): that point's geocentric latitude and
longitude stand in for the user's, and the elevation and azimuth are those of the ray seen from there
(0 elevation for a ray that passes by the Earth, the real elevation when the closest point is the
receiver itself). It is one pass of the model, deliberately simple: with the 1000 km minimum ray height
the rays never cross the dense F layer, and this stands for the topside delay the seed's DatSim adds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from nodes.astro.constants import C_LIGHT
from nodes.roles.navigator.visibility import dot

# A typical broadcast coefficient set (facts file).
TYPICAL_ALPHA = (1.118e-8, -7.451e-9, -5.961e-8, 1.192e-7)
TYPICAL_BETA = (1.167e5, -2.294e5, -1.311e5, 1.049e6)


def klobuchar_delay_s(
    lat_sc: np.ndarray,
    lon_sc: np.ndarray,
    elev_sc: np.ndarray,
    azim_sc: np.ndarray,
    gps_tow_s: np.ndarray,
    alpha: Sequence[float] = TYPICAL_ALPHA,
    beta: Sequence[float] = TYPICAL_BETA,
) -> np.ndarray:
    """L1 slant delay (s); angles in semicircles (angle / pi), as the interface specification writes it."""
    psi = 0.0137 / (elev_sc + 0.11) - 0.022
    lat_i = np.clip(lat_sc + psi * np.cos(azim_sc * math.pi), -0.416, 0.416)
    lon_i = lon_sc + psi * np.sin(azim_sc * math.pi) / np.cos(lat_i * math.pi)
    lat_m = lat_i + 0.064 * np.cos((lon_i - 1.617) * math.pi)
    t_local = np.mod(4.32e4 * lon_i + gps_tow_s, 86400.0)
    amp = np.maximum(np.polynomial.polynomial.polyval(lat_m, alpha), 0.0)
    per = np.maximum(np.polynomial.polynomial.polyval(lat_m, beta), 72000.0)
    x = 2.0 * math.pi * (t_local - 50400.0) / per
    slant = 1.0 + 16.0 * (0.53 - elev_sc) ** 3
    day = np.where(np.abs(x) < 1.57, amp * (1.0 - x * x / 2.0 + x**4 / 24.0), 0.0)
    return slant * (5e-9 + day)


def ray_delay_m(
    point_itrf: np.ndarray,
    direction_itrf: np.ndarray,
    gps_tow_s: np.ndarray,
    alpha: Sequence[float] = TYPICAL_ALPHA,
    beta: Sequence[float] = TYPICAL_BETA,
) -> np.ndarray:
    """Klobuchar delay (m) of a ray evaluated at ``point_itrf`` (its closest approach, Earth-fixed, m)
    for the unit propagation-reversed direction ``direction_itrf`` (from that point towards the SV)."""
    x, y, z = np.moveaxis(point_itrf, -1, 0)
    lat, lon = np.arctan2(z, np.hypot(x, y)), np.arctan2(y, x)
    up = point_itrf / np.linalg.norm(point_itrf, axis=-1, keepdims=True)
    east = np.stack((-np.sin(lon), np.cos(lon), np.zeros_like(lon)), axis=-1)
    north = np.cross(up, east)
    elev = np.arcsin(np.clip(dot(up, direction_itrf), -1.0, 1.0))
    azim = np.arctan2(dot(east, direction_itrf), dot(north, direction_itrf))
    semi = 1.0 / math.pi
    delay = klobuchar_delay_s(
        lat * semi, lon * semi, np.maximum(elev, 0.0) * semi, azim * semi, gps_tow_s, alpha, beta
    )
    return C_LIGHT * delay
