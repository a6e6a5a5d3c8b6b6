"""The nodes are thin adapters: the ROS run's estimates equal the models run alone, bit for bit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from emulator_helpers import SCENARIO

from msgs_py.convert import Codec
from msgs_py.types import rosbags_typestore
from nodes.bag.reader import raw_messages
from nodes.launch.batch import run_models
from nodes.scenario import load_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_geons_state_equals_the_batch_run(base_run: Path) -> None:
    scenario = load_scenario(SCENARIO)
    batch = run_models(scenario, "mms1")
    codec, store = Codec(scenario.epoch.ros_stamp()), rosbags_typestore()
    recorded = [
        codec.from_geons_state(store.deserialize_cdr(data, msgtype))
        for _, msgtype, _, data in raw_messages(base_run, {"/mms1/geons/state"})
    ]
    assert len(recorded) == len(batch.outputs) > 100
    for est, out in zip(recorded, batch.outputs, strict=True):
        assert est.t == out.t
        assert np.array_equal(est.state, out.state)
        assert np.array_equal(np.triu(est.covariance), np.triu(out.covariance))  # the message carries i <= j
    n_pseudoranges = sum(1 for _ in raw_messages(base_run, {"/mms1/gps/pseudoranges"}))
    assert n_pseudoranges == len(batch.pseudoranges)
