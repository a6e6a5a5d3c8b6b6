"""Line-of-sight geometry between the receiver and a GPS SV (vectorised over leading axes, EME2000, m)."""

from __future__ import annotations

import numpy as np


def dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dot product over the last axis."""
    return np.einsum("...i,...i->...", a, b)


def closest_approach(r_rx: np.ndarray, r_sv: np.ndarray) -> np.ndarray:
    """The point of the segment receiver -> SV nearest the Earth's centre (..., 3)."""
    d = r_sv - r_rx
    s = np.clip(-dot(r_rx, d) / dot(d, d), 0.0, 1.0)
    return r_rx + s[..., None] * d


def ray_height_m(r_rx: np.ndarray, r_sv: np.ndarray, earth_radius_m: float) -> np.ndarray:
    """Minimum height of the ray path (HORP) above a spherical Earth of radius ``earth_radius_m``."""
    return np.linalg.norm(closest_approach(r_rx, r_sv), axis=-1) - earth_radius_m


def ray_clear(r_rx: np.ndarray, r_sv: np.ndarray, min_height_m: float, earth_radius_m: float) -> np.ndarray:
    """True where the ray clears the Earth: its minimum height is at least ``min_height_m`` (HORP)."""
    return ray_height_m(r_rx, r_sv, earth_radius_m) >= min_height_m


def off_boresight_rad(r_sv: np.ndarray, r_rx: np.ndarray) -> np.ndarray:
    """Angle at the SV between its boresight (the Earth's centre) and the direction to the receiver."""
    to_rx = r_rx - r_sv
    cos = -dot(r_sv, to_rx) / (np.linalg.norm(r_sv, axis=-1) * np.linalg.norm(to_rx, axis=-1))
    return np.arccos(np.clip(cos, -1.0, 1.0))


def spin_plane_angle_rad(line_of_sight: np.ndarray, spin_axis: np.ndarray) -> np.ndarray:
    """Angle of a line-of-sight vector out of the plane normal to the unit ``spin_axis``."""
    sin = dot(line_of_sight, spin_axis) / np.linalg.norm(line_of_sight, axis=-1)
    return np.arcsin(np.clip(sin, -1.0, 1.0))
