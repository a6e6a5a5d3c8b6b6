"""GPS L1 carrier-to-noise density from the link budget (NASA GSFC ODTBX ``linkbudget.m`` heritage,
as given in the project's facts file)."""

from __future__ import annotations

import math

import numpy as np

from nodes.astro.constants import C_LIGHT

L1_FREQUENCY_HZ = 1575.42e6
L1_WAVELENGTH_M = C_LIGHT / L1_FREQUENCY_HZ
BOLTZMANN_DB = 228.6  # -10 log10(k), dB(W/K/Hz)


def cn0_dbhz(
    tx_power_dbw: np.ndarray,
    tx_gain_dbi: np.ndarray,
    rx_gain_dbi: np.ndarray,
    range_m: np.ndarray,
    system_temperature_k: float = 290.0,
    noise_figure_db: float = -3.0,
    implementation_loss_db: float = -1.5,
) -> np.ndarray:
    """C/N0 [dB-Hz] = P_tx + G_tx + G_rx + 20 log10(lambda / (4 pi R)) - 10 log10(T_sys) + 228.6 + N_f + L.

    Noise figure and loss enter as negative numbers (the facts file's convention).
    """
    free_space = 20.0 * np.log10(L1_WAVELENGTH_M / (4.0 * math.pi * np.asarray(range_m)))
    return (
        tx_power_dbw
        + tx_gain_dbi
        + rx_gain_dbi
        + free_space
        - 10.0 * math.log10(system_temperature_k)
        + BOLTZMANN_DB
        + noise_figure_db
        + implementation_loss_db
    )
