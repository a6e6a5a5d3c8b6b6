"""Antenna gain patterns: the GPS Block IIA L1 transmit pattern and the spinning-spacecraft receive
pattern (seed 000, Table 2)."""

from __future__ import annotations

import numpy as np

# Mean Block IIA L1 pattern after Czopek (ION GPS 1993), as tabulated in NASA GSFC's ODTBX
# (GPSIIA_L1MEAN), quoted in the project's facts file: off-boresight angle (deg) -> gain (dBi).
IIA_ANGLE_DEG = np.array([0.0, 10.0, 20.0, 22.0, 25.0, 31.0, 44.0, 54.0, 65.0])
IIA_GAIN_DBI = np.array([12.80, 14.73, 6.40, 0.05, -10.52, -0.08, -9.57, -6.61, -13.52])
MAIN_LOBE_DEG = 26.0  # facts file: main lobe within ~26 deg of boresight; side lobes beyond


def gps_transmit_gain_dbi(off_boresight_rad: np.ndarray) -> np.ndarray:
    """IIA transmit gain (dBi), linear in angle between tabulated points; -inf beyond 65 deg (no signal)."""
    deg = np.degrees(off_boresight_rad)
    return np.where(deg <= IIA_ANGLE_DEG[-1], np.interp(deg, IIA_ANGLE_DEG, IIA_GAIN_DBI), -np.inf)


def toroidal_receive_gain_dbi(
    spin_plane_angle_rad: np.ndarray, peak_dbi: float, exponent: float, floor_dbi: float
) -> np.ndarray:
    """Composite toroidal receive pattern of a spinning spacecraft (a documented parametric choice).

    Over a spin the body-mounted antennas average to a pattern symmetric about the spin axis with its
    peak in the spin plane: linear gain ``10**(peak/10) * cos(beta)**exponent`` (beta = angle of the
    arrival direction out of the spin plane; exponent 2 is the dipole-like torus), never below
    ``floor_dbi`` (the composite has no deep null along the axis).
    """
    cos_beta = np.abs(np.cos(spin_plane_angle_rad))
    with np.errstate(divide="ignore"):
        gain = peak_dbi + 10.0 * exponent * np.log10(cos_beta)
    return np.maximum(gain, floor_dbi)
