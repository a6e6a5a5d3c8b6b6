"""Accelerometer knowledge errors and GN&C 10-s averages (seed 000, eqs. 9-18, Tables 6-7)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from nodes.roles.gnc_averager.accelerometer import (
    AccelerometerErrorModel,
    AccelerometerParams,
    averaging_marks,
)

A_TRUE = np.array([3.0e-3, -1.0e-3, 0.5e-3])  # m/s^2, a constant thrust
NORMAL = np.array([0.0, 0.0, 1.0])
N_MANEUVERS = 2000
N_INTERVALS = 30


def _run(params: AccelerometerParams, kind: str = "formation_maintenance") -> np.ndarray:
    """Measured averages (maneuvers, intervals, 3) for many identical 300-s burns starting at t = 0."""
    model = AccelerometerErrorModel(params, np.random.default_rng(7))
    marks = averaging_marks(0.0, 10.0 * N_INTERVALS)
    a = np.tile(A_TRUE, (len(marks), 1))
    runs = [model.measure_maneuver(marks, a, NORMAL, kind, 0.0) for _ in range(N_MANEUVERS)]
    return np.array([[m.accel for m in run] for run in runs])


def _only(**fields: float) -> AccelerometerParams:
    return dataclasses.replace(AccelerometerParams.zero(), **fields)


def test_zero_errors_reproduce_constant_thrust_to_rounding() -> None:
    marks = averaging_marks(3.0, 127.0)
    assert marks[0] == 10.0 and marks[-1] == 130.0
    model = AccelerometerErrorModel(AccelerometerParams.zero(), np.random.default_rng(1))
    out = model.measure_maneuver(marks, np.tile(A_TRUE, (len(marks), 1)), NORMAL, "apogee_raising", 3.0)
    for m in out:
        np.testing.assert_allclose(m.accel, A_TRUE, rtol=4e-16, atol=0.0)


@pytest.mark.parametrize(("kind", "field"), [("formation_maintenance", "direction_bias_fm_deg"),
                                             ("apogee_raising", "direction_bias_ar_deg")])  # fmt: skip
def test_cone_angle_statistics(kind: str, field: str) -> None:
    sigma_deg = 0.681 if kind == "formation_maintenance" else 0.447  # Table 6
    meas = _run(_only(**{field: sigma_deg}), kind)[:, 0]
    cos = meas @ A_TRUE / (np.linalg.norm(meas, axis=-1) * np.linalg.norm(A_TRUE))
    cone = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    # theta = |N(0, sigma)|: rms = sigma (rel. std of the rms 1/sqrt(2N) = 1.6 %), mean = sigma sqrt(2/pi)
    assert math.sqrt(np.mean(cone**2)) == pytest.approx(sigma_deg, rel=0.06)
    assert np.mean(cone) == pytest.approx(sigma_deg * math.sqrt(2 / math.pi), rel=0.06)
    np.testing.assert_allclose(np.linalg.norm(meas, axis=-1), np.linalg.norm(A_TRUE), rtol=1e-14)


def test_magnitude_bias_statistics() -> None:
    meas = _run(_only(magnitude_bias_ug=1.5))
    err = np.linalg.norm(meas, axis=-1) - np.linalg.norm(A_TRUE)  # m/s^2, constant within a maneuver
    assert np.ptp(err, axis=1).max() < 1e-15
    assert np.std(err[:, 0]) == pytest.approx(1.5e-6 * 9.81, rel=0.06)
    assert abs(np.mean(err[:, 0])) < 4 * 1.5e-6 * 9.81 / math.sqrt(N_MANEUVERS)


def test_drift_random_walk_statistics() -> None:
    drift = 22.5e-6  # m/s/sqrt(s), Table 6
    meas = _run(_only(magnitude_drift_um_s_sqrt_s=22.5))
    dv_err = (np.linalg.norm(meas, axis=-1) - np.linalg.norm(A_TRUE)) * 10.0  # delta-v error per interval
    for k in (0, 9, N_INTERVALS - 1):  # random walk: std grows as sqrt(elapsed)
        assert np.std(dv_err[:, k]) == pytest.approx(drift * math.sqrt(10.0 * (k + 1)), rel=0.06)
    steps = np.diff(dv_err, axis=1)
    assert abs(np.corrcoef(steps[:, 3], steps[:, 4])[0, 1]) < 4 / math.sqrt(N_MANEUVERS)  # independent steps
