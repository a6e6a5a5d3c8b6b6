"""GEONS filter settings (seed 000 Tables 3 and 4), constructible from a scenario's plain dict.

Defaults are the seed's figures where it gives them; the tuning values it leaves to the analyst
(orbit process noise, clock process-noise variance rates) are marked as such.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from nodes.config import parameters, require

BURN_NOISE_MODES = ("knowledge", "reported")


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
    # were modified as necessary to ensure proper tuning"): q1 and q2 are the truth USO's Table 4 noise;
    # q3 adds to Table 4's 1e-38 what the filter's clock model leaves out (it has no aging or umbra
    # term): the per-orbit umbra term swings the drift rate by 2·b3 (b3 = 2e-15 s/s², Table 4) over an
    # orbit, and a random run covering that swing within one 48-h coast (T = 1.74e5 s) is
    # (2·b3)²/T = 9.2e-35; the aging (eq. 1, b1 = 5e-9, b2 = 10 d) changes the drift rate at
    # b1/b2² = 6.7e-21 s/s³, (b1/b2²)²·T = 7.8e-36. Total 1.0e-34 (with Table 4's q3 alone the clock
    # bias error left its 3 sigma 10-15 % of the time after each coast).
    clock_q1_s2_per_s: float = 1.2e-22
    clock_q2_s2_per_s3: float = 1.58e-26
    clock_q3_s2_per_s5: float = 1.0e-34
    # White-noise acceleration per axis, power spectral density (m^2/s^3): Q = q·[[dt³/3, dt²/2],
    # [dt²/2, dt]] per axis. A tuning value (not in the seed): 1e-11 keeps the position NEES consistent
    # through a 3.3-day Phase 2b run of the onboard models against this project's truth models (then with
    # the low-precision analytic Moon, whose error dominated the mismatch near apogee; the default is now
    # the uploaded DE421 fit); 1e-14 left it overconfident (NEES ~ 300).
    accel_noise_psd_m2_per_s3: float = 1.0e-11
    # Process noise of the GN&C 10-s averages during a burn (``burn_noise``):
    # "knowledge": from the accelerometer's knowledge errors below, correlated over the burn as they
    #   are (nodes/roles/geons/burn_noise.py: the k-th average gets the increment of the summed error's
    #   variance); "reported": the covariance each average carries, taken as independent from one
    #   average to the next (its errors are not: over a long burn this is an order of magnitude
    #   optimistic). ``maneuver_accel_sigma_m_per_s2``, if set, overrides both with a fixed 1-sigma per
    #   axis and average, independent.
    burn_noise: str = "knowledge"
    # Knowledge 1-sigma (seed 000 Table 6, the GN&C team's figures with their 50 % margin): direction
    # bias (the formation-maintenance value, the larger: the filter is not told a burn's kind), magnitude
    # bias, scale factor, temperature term (3 ug/degC x the 0.5 degC swing of eq. 14), magnitude drift.
    burn_direction_sigma_deg: float = 0.681
    burn_magnitude_bias_ug: float = 1.5
    burn_scale_factor_percent: float = 0.01625
    burn_temperature_ug: float = 1.5
    burn_magnitude_drift_um_s_sqrt_s: float = 22.5
    maneuver_accel_sigma_m_per_s2: float | None = None

    # Re-acquisition (nodes/roles/geons/editing.py): after this many consecutive rejected measurement
    # sets (every residual-tested measurement edited, or the set failing its joint test against the
    # a-priori covariance), the next set inflates the covariance by the smallest factor that lets it pass,
    # so no run of rejected sets is longer than this. 0 disables the rule. 5 sets (2.5 min): a
    # consistent filter rejects a set with probability ~0.003, five in a row essentially never, while an
    # overconfident one is caught minutes after GPS returns.
    reacquire_after_sets: int = 5
    # Measurement underweighting (nodes/roles/geons/editing.py): when a pseudorange's a-priori variance
    # h·P·hᵀ exceeds underweight_ratio·r, its update uses the variance r + underweight_beta·h·P·hᵀ (the
    # edit test keeps h·P·hᵀ + r). 0.5: with a mistuned filter (Phase 2a, Table 6 errors, the averages'
    # own sigma as burn noise) single-SV updates after the coast no longer double the error (time-mean
    # NEES 3440 -> 16, NIS 33 -> 0.3), and the consistent runs do not change (NEES 1.02 -> 0.96).
    underweight_beta: float = 0.5
    underweight_ratio: float = 1.0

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
        require(
            self.burn_noise in BURN_NOISE_MODES, "burn_noise", self.burn_noise, f"one of {BURN_NOISE_MODES}"
        )
        require(self.reacquire_after_sets >= 0, "reacquire_after_sets", self.reacquire_after_sets, ">= 0")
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
        """From a scenario section, each field checked against its annotation (nodes.config)."""
        return parameters(cls, d, "geons")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)
