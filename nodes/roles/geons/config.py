"""GEONS filter settings (seed 000 Tables 3 and 4), constructible from a scenario's plain dict.

Defaults are the seed's figures where it gives them; the tuning values it leaves to the analyst
(orbit process noise, clock process-noise variance rates) are marked as such.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from nodes.config import parameters, require

_POSITIVE = ("step_s", "sigma_pseudorange_m", "edit_ratio")  # and every init_sigma_*


@dataclass(frozen=True)
class GeonsConfig:
    # Integration (Table 1: 4th-order fixed-step Runge-Kutta, 30 s).
    step_s: float = 30.0
    # Fixed output interval (s) besides the output at every measurement epoch; 0 disables it.
    output_interval_s: float = 600.0

    # Measurements (Table 3).
    sigma_pseudorange_m: float = 40.0
    # If true, use the sigma the receiver assigns to each pseudorange instead of sigma_pseudorange_m.
    use_receiver_sigma: bool = False
    min_ray_height_m: float = 1_000_000.0  # minimum height of ray path above R_EARTH
    edit_ratio: float = 9.0  # edit when residual^2 / innovation variance exceeds this ("3-sigma")

    # Clock process-noise variance rates (seed eqs. 6-8). Table 4's GEONS column gives none ("PNVRs
    # were modified as necessary"), so the defaults are the truth USO's Table 4 values: a tuning choice.
    clock_q1_s2_per_s: float = 1.2e-22
    clock_q2_s2_per_s3: float = 1.58e-26
    clock_q3_s2_per_s5: float = 1.0e-38
    # White-noise acceleration per axis, power spectral density (m^2/s^3): Q = q·[[dt³/3, dt²/2],
    # [dt²/2, dt]] per axis. A tuning value (not in the seed): 1e-11 keeps the position NEES consistent
    # through a 3.3-day Phase 2b run of the onboard models against this project's truth models (analytic
    # vs DE421 Moon dominates the mismatch near apogee); 1e-14 left it overconfident (NEES ~ 300).
    accel_noise_psd_m2_per_s3: float = 1.0e-11
    # Maneuver acceleration knowledge 1-sigma per axis (m/s^2) used as process noise over each 10-s
    # average; None means use the covariance carried by each AveragedAcceleration. Each average's error
    # is taken as independent of the others': for an error constant over a burn of N averages (a
    # direction or magnitude bias) a sigma of about bias·sqrt(N) gives the right velocity variance.
    maneuver_accel_sigma_m_per_s2: float | None = None

    # Initial 1-sigma errors (Table 3).
    init_sigma_position_m: float = 300.0
    init_sigma_velocity_m_per_s: float = 0.015
    init_sigma_clock_bias_s: float = 500e-6
    init_sigma_clock_drift_m_per_s: float = 0.046
    init_sigma_clock_drift_rate_m_per_s2: float = 2.3e-6
    # Initial clock estimate (Table 4, GEONS filter column).
    init_clock_bias_s: float = 3.0655e-3
    init_clock_drift: float = 0.0  # s/s
    init_clock_drift_rate: float = 0.0  # s/s^2
    # false: the initial estimate is the truth (the covariance stays Table 3's, the draws are still made),
    # the "initial errors off" run of an error budget (``navloop budget``)
    initial_errors: bool = True

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, int | float) or isinstance(value, bool):
                continue  # the flags and the optional sigma (None) have no sign to check
            if f.name in _POSITIVE or f.name.startswith("init_sigma_"):
                require(value > 0, f.name, value, "> 0")
            elif not f.name.startswith("init_clock_"):
                require(value >= 0, f.name, value, ">= 0")

    @classmethod
    def from_dict(cls, d: dict[str, Any] | None) -> GeonsConfig:
        """Build from a scenario mapping, each field checked against its annotation (``nodes.config``):
        unknown keys are an error (a typo must not be ignored), and numbers are YAML numbers."""
        return parameters(cls, d, "geons")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
