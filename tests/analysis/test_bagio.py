"""Bag reading: point clouds decode whatever their field layout; unreadable bags get clear errors."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from oracle import MessageTypes, ObjectCodec, pack, unpack

from msgs_py.cdr import rosbags_typestore
from msgs_py.codec import Codec
from msgs_py.records import GEONS_STATE_DTYPE, Estimate
from nodes.analysis.bagio import read_bag
from nodes.astro.time import Epoch
from nodes.errors import BagError

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "GPS")


def test_state_clouds_decode_whatever_their_field_order() -> None:
    """Bags are decoded from CDR bytes: a producer laying the geons/state fields out in another order
    (same names) reads back to the same values."""
    typed = ObjectCodec(EPOCH.ros_stamp(), MessageTypes.rosbags())
    store = rosbags_typestore()
    raw = Codec(EPOCH.ros_stamp())
    rng = np.random.default_rng(5)
    est = Estimate(90.0, rng.normal(size=9), np.diag(np.arange(1.0, 10.0)), 3, 1)
    reversed_dtype = np.dtype([(n, GEONS_STATE_DTYPE[n]) for n in reversed(GEONS_STATE_DTYPE.names)])
    canonical = unpack(typed.geons_state(est), GEONS_STATE_DTYPE)
    row = np.zeros(1, reversed_dtype)
    for name in GEONS_STATE_DTYPE.names:
        row[name] = canonical[name]
    data = store.serialize_cdr(pack(typed.types, typed.header(est.t), row), "sensor_msgs/msg/PointCloud2")
    back = raw.from_geons_state(bytes(data))
    assert (
        back.t == est.t and np.array_equal(back.state, est.state) and (back.n_used, back.n_edited) == (3, 1)
    )
    assert np.array_equal(back.covariance, est.covariance)


def test_unreadable_bags_name_the_problem(tmp_path) -> None:
    with pytest.raises(BagError, match=r"no metadata\.yaml"):
        read_bag(tmp_path)
    (tmp_path / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": {"version": 9}}))
    with pytest.raises(BagError, match=r"custom_data lacks 'navloop\.epoch'"):
        read_bag(tmp_path)
    info = {"version": 9, "custom_data": {"navloop.epoch": "yesterday"}}
    (tmp_path / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}))
    with pytest.raises(BagError, match=r"navloop\.epoch = 'yesterday'"):
        read_bag(tmp_path)
