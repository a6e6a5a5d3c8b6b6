"""Process noise of the GN&C 10-s averages during a burn, from the accelerometer's knowledge errors.

Seed 000 Table 6 lists the thrust-acceleration knowledge errors (1-sigma, with the GN&C team's 50 %
modelling margin): a direction bias, a magnitude bias and a scale factor that are constant over a
maneuver, a temperature term that varies over an hour (eqs. 13-14), and a magnitude drift that is a
random walk from the burn start (eq. 15), so each average's delta-v error carries all the drift
accumulated since then. None of them is independent from one average to the next. Taking each
average's error as independent (the covariance an average reports) lets the velocity variance grow like
N over a burn of N averages where the true error grows like N (constant terms) or N^1.5 (drift): over
Phase 2a's AR1 (166 averages) the filter's velocity sigma ended an order of magnitude too small, and the
filter diverged through the apogee coast that followed (#12).

White process noise cannot carry a correlated error, but it can carry its marginal variance: the k-th
average of a burn (k = 1, 2, ...) is given the increment Var(S_k) - Var(S_{k-1}) of the variance of the
summed delta-v error S_k = e_1 + ... + e_k. For a constant error of 1-sigma b per average,
Var(S_k) = k^2 b^2, increment (2k - 1) b^2. For the drift, e_i = W(i dt) with Var W(t) = q t, so
Var(S_k) = q dt (1^2 + ... + k^2), increment q dt k^2. At every average of the burn the filter's
velocity variance then equals the true error's (the cross-time correlation is lost: the filter treats
what it has learned of the error from GPS as not persisting, which is conservative).

The filter is not told a maneuver's kind, so one direction sigma serves both (default: Table 6's larger,
formation-maintenance value). The temperature term (eq. 14's sensitivity times the 0.5 degC swing) is
taken as a constant of its amplitude, its worst case over the burn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

G_SEED = 9.81  # m/s^2 per g, the value the seed's eqs. 11 and 14 use


@dataclass(frozen=True)
class BurnKnowledge:
    """1-sigma knowledge errors of the thrust acceleration (seed 000 Table 6 units)."""

    direction_deg: float  # cone angle of the direction bias
    magnitude_bias_ug: float
    scale_factor_percent: float
    temperature_ug: float  # amplitude of the temperature-driven bias (eq. 14: sensitivity x swing)
    drift_um_s_sqrt_s: float  # magnitude drift, random walk of the delta-v (eq. 15)


def burn_accel_covariance(
    knowledge: BurnKnowledge, accel: np.ndarray, k: int, interval_s: float
) -> np.ndarray:
    """(3, 3) EME2000 covariance (m/s^2)^2 of the k-th average (k >= 1) of a burn, constant over its
    interval: the variance increments of the module docstring, along the measured acceleration
    ``accel`` (magnitude terms) and isotropically across it (direction bias)."""
    if k < 1:
        raise ValueError(f"burn_accel_covariance: average index k must be >= 1, got {k}")
    a = np.asarray(accel, dtype=float)
    a_mag = float(np.linalg.norm(a))
    dt = interval_s
    constant = (  # per-average delta-v variances (m/s)^2 of the terms constant over the burn
        (knowledge.magnitude_bias_ug * 1e-6 * G_SEED * dt) ** 2
        + (knowledge.scale_factor_percent / 100.0 * a_mag * dt) ** 2
        + (knowledge.temperature_ug * 1e-6 * G_SEED * dt) ** 2
    )
    q_drift = (knowledge.drift_um_s_sqrt_s * 1e-6) ** 2  # (m/s)^2 per s
    along = ((2 * k - 1) * constant + q_drift * dt * k * k) / dt**2
    across = (2 * k - 1) * 0.5 * (a_mag * math.radians(knowledge.direction_deg)) ** 2  # per axis
    if a_mag == 0.0:
        return along * np.eye(3)
    u = a / a_mag
    uu = np.outer(u, u)
    return along * uu + across * (np.eye(3) - uu)
