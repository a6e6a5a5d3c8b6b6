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
        (UsoClockParams.from_mapping, {"h0": "big"}, "uso_clock.h0: expected a number, got 'big'"),
        (UsoClockParams.from_mapping, {"h0": -1.0}, "uso_clock.h0 = -1.0: must be >= 0"),
        (UsoClockParams.from_mapping, {"case": "worse"}, "uso_clock.case = 'worse'"),
        (
            AccelerometerParams.from_mapping,
            {"scale_factor": 1},
            "accelerometer: unknown field(s) ['scale_factor']",
        ),
        (
            ReceiverConfig.from_mapping,
            {"p_acquire_weak": 1.5},
            "navigator.p_acquire_weak = 1.5: must be in [0, 1]",
        ),
        (
            ReceiverConfig.from_mapping,
            {"spin_axis": [1, 0]},
            "navigator.spin_axis = [1, 0]: must be 3 finite numbers",
        ),
        (ReceiverConfig.from_mapping, {"noise": "yes"}, "navigator.noise: expected true/false, got 'yes'"),
        (gps_options, {"amplitude": 2}, "gps: unknown field(s) ['amplitude']"),
    ],
)
def test_bad_values_name_field_and_value(build, mapping, message: str) -> None:
    with pytest.raises(ValueError) as err:
        build(mapping)
    assert message in str(err.value)
