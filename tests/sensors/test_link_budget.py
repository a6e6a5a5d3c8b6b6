"""Link budget (facts file, ODTBX heritage) and Earth blockage with the 1000 km minimum ray height."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nodes.astro.constants import R_EARTH
from nodes.roles.navigator.antenna import gps_transmit_gain_dbi, toroidal_receive_gain_dbi
from nodes.roles.navigator.link_budget import cn0_dbhz
from nodes.roles.navigator.receiver import ReceiverConfig
from nodes.roles.navigator.visibility import off_boresight_rad, ray_clear, ray_height_m, spin_plane_angle_rad

A_GPS = 26_559_700.0


def _chain_cn0(off_boresight_deg: float, out_of_spin_plane_deg: float, range_m: float) -> float:
    """C/N0 through the model's functions with the receiver defaults: SV at (a, 0, 0), receiver in the
    x-y plane ``off_boresight_deg`` from the SV's nadir at ``range_m``, spin axis tilted so that the
    line of sight is ``out_of_spin_plane_deg`` out of the spin plane."""
    cfg = ReceiverConfig()
    th, be = math.radians(off_boresight_deg), math.radians(out_of_spin_plane_deg)
    r_sv = np.array([A_GPS, 0.0, 0.0])
    r_rx = r_sv + range_m * np.array([-math.cos(th), math.sin(th), 0.0])
    los = (r_sv - r_rx) / range_m
    spin_axis = math.sin(be) * los + math.cos(be) * np.array([0.0, 0.0, 1.0])  # z is normal to los
    tx_angle = off_boresight_rad(r_sv, r_rx)
    assert math.degrees(tx_angle) == pytest.approx(off_boresight_deg, abs=1e-9)
    beta = spin_plane_angle_rad(r_sv - r_rx, spin_axis)
    assert math.degrees(beta) == pytest.approx(out_of_spin_plane_deg, abs=1e-9)
    g_tx = gps_transmit_gain_dbi(tx_angle)
    g_rx = toroidal_receive_gain_dbi(
        beta, cfg.rx_peak_gain_dbi, cfg.rx_pattern_exponent, cfg.rx_floor_gain_dbi
    )
    return float(cn0_dbhz(13.4, g_tx, g_rx, np.linalg.norm(r_sv - r_rx), cfg.system_temperature_k,
                          cfg.noise_figure_db, cfg.implementation_loss_db))  # fmt: skip


def test_hand_worked_cn0_at_the_main_lobe_peak() -> None:
    # 10 deg off boresight: IIA table peak 14.73 dBi; line of sight in the spin plane: rx peak 7 dBi;
    # R = 20 000 km: lambda = 0.190294 m, 20 log10(lambda / (4 pi R)) = -182.4163 dB; 10 log10(290) = 24.6240.
    # C/N0 = 13.4 + 14.73 + 7 - 182.4163 - 24.6240 + 228.6 - 3 - 1.5 = 52.1897 dB-Hz.
    assert _chain_cn0(10.0, 0.0, 20_000e3) == pytest.approx(52.1897, abs=0.01)


def test_hand_worked_cn0_interpolated_and_off_spin_plane() -> None:
    # 15 deg off boresight: halfway 10-20 deg, (14.73 + 6.40) / 2 = 10.565 dBi; 30 deg out of the spin
    # plane: 7 + 10 * 2 * log10(cos 30 deg) = 5.7506 dBi; R = 40 000 km: free space -188.4369 dB.
    # C/N0 = 13.4 + 10.565 + 5.7506 - 188.4369 - 24.6240 + 228.6 - 4.5 = 40.7547 dB-Hz.
    assert _chain_cn0(15.0, 30.0, 40_000e3) == pytest.approx(40.7547, abs=0.01)
    # beyond the 65 deg end of the table there is no signal
    assert _chain_cn0(70.0, 0.0, 40_000e3) == -math.inf


def test_ray_grazing_exactly_the_minimum_ray_height() -> None:
    h = R_EARTH + 1000e3
    for x_rx, x_sv in ((20_000e3, -20_000e3), (60_000e3, -A_GPS)):  # symmetric and receiver far out
        r_rx, r_sv = np.array([x_rx, h, 0.0]), np.array([x_sv, h, 0.0])
        assert ray_height_m(r_rx, r_sv, R_EARTH) == pytest.approx(1000e3, abs=1e-6)
        assert ray_clear(r_rx, r_sv, 1000e3, R_EARTH)  # exactly at the limit: visible
        assert not ray_clear(r_rx - [0, 1.0, 0], r_sv - [0, 1.0, 0], 1000e3, R_EARTH)  # 1 m lower: blocked
    # the ray's nearest point is the receiver itself (looking up): height = receiver altitude
    r_rx, r_sv = np.array([R_EARTH + 900e3, 0.0, 0.0]), np.array([A_GPS, 1000e3, 0.0])
    assert ray_height_m(r_rx, r_sv, R_EARTH) == pytest.approx(900e3, abs=1e-6)
    assert not ray_clear(r_rx, r_sv, 1000e3, R_EARTH)
    # straight through the Earth
    assert not ray_clear(np.array([4 * R_EARTH, 0, 0]), np.array([-A_GPS, 0, 0]), 1000e3, R_EARTH)
