"""Thrust-acceleration knowledge errors and the GN&C 10-s averages (seed 000, eqs. 9-18, Tables 6-7).

The truth propagator gives, for each 10-s interval [t_mark - 10 s, t_mark] touched by a burn, the exact
delta-v of the thrust; its mean acceleration dv / 10 s is the true average the GN&C subsystem would
form. This module turns those true averages into the measured ones: the magnitude error of eq. 10
(bias eq. 11, scale factor eqs. 12-13, temperature eq. 14, random-walk drift eq. 15) and the
cone-and-clock direction error of eqs. 16-18, expressed in EME2000.

Random draws per maneuver, in this order: the magnitude-bias, scale-factor and cone-angle normals,
the clock-angle uniform, then one drift normal per interval. Bias, scale-factor and direction errors are
constant over a maneuver (the seed applies them "at every acceleration time throughout the maneuver");
the drift is a random walk within the maneuver starting from zero. Eq. 14 is written as an acceleration;
it is multiplied by the 10-s interval here so that every term of eq. 10 is a delta-v (m/s).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from msgs_py.records import AveragedAcceleration
from nodes.config import require, with_case

G_SEED = 9.81  # m/s^2 per g, the value the seed's eqs. 11 and 14 use
KINDS = ("formation_maintenance", "apogee_raising")

# seed 000 Table 7 (Table 6 holds the "increased" 1-sigma values): case ->
# (dir FM deg, dir AR deg, magnitude bias ug, drift um/s/sqrt(s), scale factor %, temperature ug/degC)
TABLE7_CASES = {
    "baseline": (0.0681, 0.0447, 0.15, 2.25, 0.001625, 0.3),
    "direction_fm_increased": (0.681, 0.0447, 0.15, 2.25, 0.001625, 0.3),
    "direction_ar_increased": (0.0681, 0.447, 0.15, 2.25, 0.001625, 0.3),
    "magnitude_bias_increased": (0.0681, 0.0447, 1.5, 2.25, 0.001625, 0.3),
    "magnitude_drift_increased": (0.0681, 0.0447, 0.15, 22.5, 0.001625, 0.3),
    "scale_factor_increased": (0.0681, 0.0447, 0.15, 2.25, 0.01625, 0.3),
    "temperature_increased": (0.0681, 0.0447, 0.15, 2.25, 0.001625, 3.0),
    "all_increased": (0.681, 0.447, 1.5, 22.5, 0.01625, 3.0),
}
_TABLE7_FIELDS = (
    "direction_bias_fm_deg",
    "direction_bias_ar_deg",
    "magnitude_bias_ug",
    "magnitude_drift_um_s_sqrt_s",
    "scale_factor_percent",
    "temperature_bias_ug_per_c",
)


@dataclass(frozen=True)
class AccelerometerParams:
    """Knowledge-error settings (1-sigma values of eqs. 11-16); defaults: Table 7 baseline."""

    direction_bias_fm_deg: float = 0.0681
    direction_bias_ar_deg: float = 0.0447
    magnitude_bias_ug: float = 0.15
    magnitude_drift_um_s_sqrt_s: float = 2.25
    scale_factor_percent: float = 0.001625
    temperature_bias_ug_per_c: float = 0.3  # eq. 14's bias sensitivity (the seed's 3 ug/degC at Table 6)
    scale_factor_per_c: float = 3e-6  # eq. 13's scale-factor sensitivity
    temperature_amplitude_c: float = 0.5
    temperature_period_s: float = 3600.0
    interval_s: float = 10.0

    def __post_init__(self) -> None:
        for name in (*_TABLE7_FIELDS, "scale_factor_per_c", "temperature_amplitude_c"):
            require(getattr(self, name) >= 0.0, f"accelerometer.{name}", getattr(self, name), ">= 0")
        for name in ("temperature_period_s", "interval_s"):
            require(getattr(self, name) > 0.0, f"accelerometer.{name}", getattr(self, name), "> 0")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None) -> AccelerometerParams:
        """From a scenario section; ``case: <Table 7 case>`` selects the row, other fields override it."""
        return with_case(cls, mapping, "accelerometer", TABLE7_CASES, _TABLE7_FIELDS)

    @classmethod
    def zero(cls) -> AccelerometerParams:
        """All knowledge errors off (the measured averages equal the truth)."""
        return cls(*(0.0,) * len(_TABLE7_FIELDS), scale_factor_per_c=0.0, temperature_amplitude_c=0.0)

    def direction_sigma_rad(self, kind: str) -> float:
        require(kind in KINDS, "maneuver kind", kind, f"one of {KINDS}")
        deg = self.direction_bias_fm_deg if kind == "formation_maintenance" else self.direction_bias_ar_deg
        return math.radians(deg)


def averaging_marks(start_s: float, end_s: float, interval_s: float = 10.0) -> np.ndarray:
    """The whole 10-s marks whose intervals [mark - 10 s, mark] overlap the burn [start_s, end_s]."""
    first = math.floor(start_s / interval_s) + 1
    last = math.ceil(end_s / interval_s)
    return np.arange(first, max(last, first) + 1) * interval_s


def _unit(x: np.ndarray) -> np.ndarray:
    return x / np.linalg.norm(x, axis=-1, keepdims=True)


class AccelerometerErrorModel:
    """The measured GN&C averages of one spacecraft's maneuvers.

    ``rng``: ``nodes.rng.component_rng(seed, spacecraft, "accelerometer")``; call ``measure_maneuver``
    for the maneuvers in time order (the draws are consumed per maneuver).
    """

    def __init__(self, params: AccelerometerParams, rng: np.random.Generator) -> None:
        self.params = params
        self._rng = rng

    def measure_maneuver(
        self,
        t_marks: np.ndarray,
        true_mean_accel: np.ndarray,
        orbit_normal: np.ndarray,
        kind: str,
        start_s: float,
    ) -> list[AveragedAcceleration]:
        """Measured 10-s averages for one maneuver.

        ``t_marks`` (n,): the whole 10-s marks (model s); ``true_mean_accel`` (n, 3): the true mean thrust
        acceleration over each [mark - 10 s, mark] (EME2000, m/s^2); ``orbit_normal`` (3,) or (n, 3): the
        orbital angular momentum direction (EME2000); ``kind``: "formation_maintenance" or
        "apogee_raising" (Table 6's direction bias); ``start_s``: burn start (model s, for eqs. 13-15).
        """
        p, dt = self.params, self.params.interval_s
        t_marks = np.asarray(t_marks, dtype=float)
        a = np.asarray(true_mean_accel, dtype=float).reshape(-1, 3)
        require(
            len(a) == len(t_marks) > 0, "true_mean_accel rows", len(a), f"= len(t_marks) = {len(t_marks)} > 0"
        )
        a_mag = np.linalg.norm(a, axis=-1)
        thrusting = a_mag > 0.0  # an interval without thrust stays zero (and still steps the drift)
        sigma_dir = p.direction_sigma_rad(kind)

        z_bias, z_scale, z_cone = self._rng.standard_normal(3)
        clock = 2.0 * math.pi * self._rng.random()  # eq. 17
        z_drift = self._rng.standard_normal(len(t_marks))

        elapsed = t_marks - start_s
        temp_sine = p.temperature_amplitude_c * np.sin(2.0 * math.pi * elapsed / p.temperature_period_s)
        dv_bias = p.magnitude_bias_ug * 1e-6 * G_SEED * dt * z_bias  # eq. 11
        scale = p.scale_factor_percent / 100.0 + p.scale_factor_per_c * temp_sine  # eq. 13
        dv_scale = scale * a_mag * dt * z_scale  # eq. 12
        dv_temp = p.temperature_bias_ug_per_c * 1e-6 * G_SEED * temp_sine * dt  # eq. 14 (x 10 s)
        steps = np.diff(np.concatenate(([start_s], t_marks)))
        dv_drift = np.cumsum(
            p.magnitude_drift_um_s_sqrt_s * 1e-6 * np.sqrt(np.maximum(steps, 0.0)) * z_drift
        )  # eq. 15
        dv_err = dv_bias + dv_scale + dv_temp + dv_drift  # eq. 10

        normal = np.broadcast_to(np.asarray(orbit_normal, dtype=float), a.shape)
        frame = np.zeros((len(a), 3, 3))
        frame[thrusting] = self._frame(a[thrusting], normal[thrusting])  # columns u1, u2, u3
        cone = abs(sigma_dir * z_cone)  # eq. 16
        e = np.array([math.cos(cone), math.sin(cone) * math.sin(clock), math.sin(cone) * math.cos(clock)])
        u_pert = frame @ e  # eq. 18: [u1 u2 u3] R1(phi) R2(theta) [1 0 0]^T
        measured = u_pert * ((a_mag * dt + dv_err) / dt)[:, None]  # eq. 9

        cov = self._covariance(frame, a_mag, elapsed, sigma_dir) * thrusting[:, None, None]
        return [AveragedAcceleration(float(t), m, c) for t, m, c in zip(t_marks, measured, cov, strict=True)]

    @staticmethod
    def _frame(a: np.ndarray, orbit_normal: np.ndarray) -> np.ndarray:
        u1 = _unit(a)
        u2 = _unit(np.cross(u1, orbit_normal))
        u3 = np.cross(u1, u2)
        return np.stack((u1, u2, u3), axis=-1)

    def _covariance(
        self, frame: np.ndarray, a_mag: np.ndarray, elapsed: np.ndarray, sigma_dir: float
    ) -> np.ndarray:
        """The model's own 1-sigma statistics as a covariance (m/s^2)^2: magnitude terms along u1
        (bias, nominal scale factor, temperature amplitude, drift accumulated since the start), the
        cone angle across (E[theta^2] = sigma^2 split over u2 and u3)."""
        p, dt = self.params, self.params.interval_s
        along = (
            (p.magnitude_bias_ug * 1e-6 * G_SEED) ** 2
            + (p.scale_factor_percent / 100.0 * a_mag) ** 2
            + (p.temperature_bias_ug_per_c * 1e-6 * G_SEED * p.temperature_amplitude_c) ** 2
            + (p.magnitude_drift_um_s_sqrt_s * 1e-6) ** 2 * np.maximum(elapsed, 0.0) / dt**2
        )
        across = 0.5 * (a_mag * sigma_dir) ** 2
        diag = np.stack((along, across, across), axis=-1)
        return np.einsum("nij,nj,nkj->nik", frame, diag, frame)
