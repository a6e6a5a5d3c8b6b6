"""Initial estimate and covariance (seed 000 Table 3 1-sigma errors, Table 4 GEONS initial clock)."""

from __future__ import annotations

import numpy as np

from nodes.astro.constants import C_LIGHT
from nodes.roles.geons.config import GeonsConfig

RNG_COMPONENT = "geons_init"  # the nodes.rng.component_rng component name for the initial errors


def initial_sigmas(config: GeonsConfig) -> np.ndarray:
    """The 9 initial 1-sigma errors in SI output units (m, m/s, s, s/s, s/s²)."""
    c = config
    return np.array(
        [c.init_sigma_position_m] * 3
        + [c.init_sigma_velocity_m_per_s] * 3
        + [
            c.init_sigma_clock_bias_s,
            c.init_sigma_clock_drift_m_per_s / C_LIGHT,
            c.init_sigma_clock_drift_rate_m_per_s2 / C_LIGHT,
        ]
    )


def initial_covariance(config: GeonsConfig) -> np.ndarray:
    """Diagonal initial covariance matching ``initial_sigmas`` (SI output units)."""
    return np.diag(initial_sigmas(config) ** 2)


def perturbed_initial_state(
    truth: np.ndarray, config: GeonsConfig, rng: np.random.Generator, clock_from_table4: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """(x0, P0): truth (9,) in SI output units plus one Gaussian draw of the initial errors, and the
    matching covariance. With ``clock_from_table4`` the clock estimate is the configured initial clock
    (Table 4, GEONS column) instead of perturbed truth; the covariance is the same. With
    ``config.initial_errors`` false the estimate is the truth itself (the draw is still made, so the
    generator is left as with the errors on)."""
    truth = np.asarray(truth, dtype=float)
    if truth.shape != (9,):
        raise ValueError(f"perturbed_initial_state: truth must have shape (9,), got {truth.shape}")
    sig = initial_sigmas(config)
    x0 = truth + sig * rng.standard_normal(9)
    if not config.initial_errors:
        x0 = truth.copy()
    elif clock_from_table4:
        x0[6:] = [config.init_clock_bias_s, config.init_clock_drift, config.init_clock_drift_rate]
    return x0, np.diag(sig**2)
