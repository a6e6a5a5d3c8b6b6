"""Sensor parameters from scenario mappings: table cases, and errors that name the field and value."""

from __future__ import annotations

import pytest

from nodes.roles.gnc_averager.accelerometer import AccelerometerParams
from nodes.roles.navigator.constellation import gps_options
from nodes.roles.navigator.receiver import ReceiverConfig
from nodes.roles.truth_world.uso_clock import UsoClockParams


def test_table_cases_and_overrides() -> None:
    clock = UsoClockParams.from_mapping({"case": "h-2*100", "b3": 1e-15})
    assert (clock.h_minus2, clock.b3, clock.h0) == (8e-26, 1e-15, 2.4e-22)
    assert clock.q[1] == pytest.approx(1.58e-24, rel=1e-3)  # Table 4's q2 = 1.58e-26 at h-2 = 8e-28, x 100
    acc = AccelerometerParams.from_mapping({"case": "all_increased"})
    assert (acc.direction_bias_fm_deg, acc.magnitude_drift_um_s_sqrt_s, acc.temperature_bias_ug_per_c) == (
        0.681,
        22.5,
        3.0,
    )
    assert (
        ReceiverConfig.from_mapping({"power_limit_re": None, "spin_axis": [0, 0, 2]}).power_limit_re is None
    )


@pytest.mark.parametrize(
    ("build", "mapping", "message"),
    [
        (UsoClockParams.from_mapping, {"h0": "big"}, "h0: 'big': expected a finite number"),
        (UsoClockParams.from_mapping, {"h0": -1.0}, "h0: -1.0: must be >= 0"),
        (UsoClockParams.from_mapping, {"case": "worse"}, "case: 'worse': must be one of"),
        (
            AccelerometerParams.from_mapping,
            {"scale_factor": 1},
            "scale_factor: 1: unknown field (known: direction_bias_ar_deg,",
        ),
        (
            ReceiverConfig.from_mapping,
            {"p_acquire_weak": 1.5},
            "p_acquire_weak: 1.5: must be in [0, 1]",
        ),
        (
            ReceiverConfig.from_mapping,
            {"spin_axis": [1, 0]},
            "spin_axis: [1, 0]: expected a list of 3 numbers",
        ),
        (ReceiverConfig.from_mapping, {"noise": "yes"}, "noise: 'yes': expected true or false"),
        (
            gps_options,
            {"amplitude": 2},
            "amplitude: 2: unknown field (known: amplitude_m, blocks, error_period_s)",
        ),
    ],
)
def test_bad_values_name_field_and_value(build, mapping, message: str) -> None:
    with pytest.raises(ValueError) as err:
        build(mapping)
    assert message in str(err.value)
