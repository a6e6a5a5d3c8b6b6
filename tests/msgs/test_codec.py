"""Every topic of the contract: its codec's bytes are the message the oracle builds field by field, as
rosbags and rclpy serialize it, and every decoder reads them back to the record."""

from __future__ import annotations

import dataclasses
import importlib

import numpy as np
import pytest
from oracle import MessageTypes, ObjectCodec

from msgs_py import cdr, contract, records
from msgs_py.codec import Codec
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "GPS")


def _t(rng) -> float:
    return round(float(rng.uniform(0, 6e5)), 9)  # stamps carry whole nanoseconds


def _cov(rng, n: int) -> np.ndarray:
    a = rng.normal(size=(n, n))
    return a @ a.T


def _rows(rng, dtype: np.dtype, n: int) -> np.ndarray:
    rows = np.zeros(n, dtype)
    for name in dtype.names:
        rows[name] = rng.uniform(0, 200, n)
    return rows


# A random record of each topic; the test fails for a topic that has none.
RECORDS = {
    contract.CLOCK.name: _t,
    contract.TRUTH_ODOM.name: lambda rng: records.OrbitState(_t(rng), rng.normal(size=3) * 1e7, rng.normal(size=3) * 1e3),
    contract.TRUTH_CLOCK.name: lambda rng: records.TruthClock(_t(rng), rng.normal(size=3) * [1e-3, 1e-10, 1e-15]),
    contract.TRUTH_THRUST.name: lambda rng: records.Thrust(_t(rng), rng.normal(size=3) * 1e-3),
    contract.PSEUDORANGES.name: lambda rng: records.PseudorangeSet(_t(rng), _rows(rng, records.PSEUDORANGE_DTYPE, rng.integers(0, 13))),
    contract.GNC_ACCEL.name: lambda rng: records.AveragedAcceleration(_t(rng), rng.normal(size=3) * 1e-3, _cov(rng, 3) * 1e-12),
    contract.GEONS_STATE.name: lambda rng: records.Estimate(_t(rng), rng.normal(size=9) * 1e6, _cov(rng, 9), 7, 1),
    contract.GEONS_ODOM.name: lambda rng: records.Estimate(_t(rng), rng.normal(size=9) * 1e6, _cov(rng, 9), 0, 0),
    contract.GEONS_RESIDUALS.name: lambda rng: records.Residuals(_t(rng), _rows(rng, records.RESIDUAL_DTYPE, rng.integers(0, 9))),
    contract.DIAGNOSTICS.name: lambda rng: records.Diagnostic(_t(rng), "/mms2/geons", int(rng.integers(0, 3)), "edits", {"used": "11", "é": "x"}),
    contract.PROGRESS.name: lambda rng: records.Progress("/mms1/navigator", _t(rng), {"/mms1/gps/pseudoranges": 7}, bool(rng.integers(2)), "abc"),
}  # fmt: skip


def same(a, b) -> bool:
    """Records equal field by field (arrays exactly)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return np.shape(a) == np.shape(b) and np.array_equal(a, b)
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(
            same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    if isinstance(a, tuple):
        return type(a) is type(b) and len(a) == len(b) and all(map(same, a, b))
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    return a == b


def _decoded_geons_odom(est: records.Estimate) -> records.OrbitState:
    """geons/odom carries the estimate's position and velocity (and their covariance blocks)."""
    return records.OrbitState(est.t, est.state[:3], est.state[3:6])


def _expected(topic: contract.Topic, record):
    return _decoded_geons_odom(record) if topic is contract.GEONS_ODOM else record


def test_every_topic_has_a_record_generator() -> None:
    assert set(RECORDS) == {t.name for t in contract.TOPICS}


@pytest.mark.parametrize("topic", contract.TOPICS, ids=lambda t: t.name)
def test_codec_matches_the_oracle_and_rosbags(topic: contract.Topic) -> None:
    rng, store = np.random.default_rng(3), cdr.rosbags_typestore()
    codec = Codec(EPOCH.ros_stamp(), child_frame_id="mms2")
    oracle = ObjectCodec(EPOCH.ros_stamp(), MessageTypes.rosbags(), child_frame_id="mms2")
    for _ in range(20):
        record = RECORDS[topic.name](rng)
        ours = topic.encode(codec, record)
        theirs = bytes(store.serialize_cdr(getattr(oracle, topic.encode.__name__)(record), topic.type))
        assert ours == theirs
        assert same(topic.decode(codec, ours), _expected(topic, record))
        read_back = getattr(oracle, topic.decode.__name__)(store.deserialize_cdr(ours, topic.type))
        assert same(read_back, _expected(topic, record))
        assert codec.time_of(ours) == (record if isinstance(record, float) else record.t)


@pytest.mark.ros
@pytest.mark.parametrize("topic", contract.TOPICS, ids=lambda t: t.name)
def test_codec_matches_rclpy(topic: contract.Topic) -> None:
    from rclpy.serialization import deserialize_message, serialize_message

    package, _, name = topic.type.split("/")
    cls = getattr(importlib.import_module(f"{package}.msg"), name)
    rng = np.random.default_rng(4)
    codec = Codec(EPOCH.ros_stamp(), child_frame_id="mms2")
    oracle = ObjectCodec(EPOCH.ros_stamp(), MessageTypes.rclpy(), child_frame_id="mms2")
    layout = cdr.layout(topic.type)
    for _ in range(10):
        record = RECORDS[topic.name](rng)
        ours = topic.encode(codec, record)
        theirs = serialize_message(getattr(oracle, topic.encode.__name__)(record))
        keep = ~layout.padding_mask(layout.decode(ours))  # Fast-CDR leaves padding uninitialized
        assert len(ours) == len(theirs)
        assert np.array_equal(np.frombuffer(ours, np.uint8)[keep], np.frombuffer(theirs, np.uint8)[keep])
        assert same(topic.decode(codec, theirs), _expected(topic, record))
        assert same(
            getattr(oracle, topic.decode.__name__)(deserialize_message(ours, cls)), _expected(topic, record)
        )


def test_stamps_are_gps_seconds_since_1970_and_exact() -> None:
    codec = Codec(EPOCH.ros_stamp())
    sec, ns = codec.stamp_parts(0.0)
    assert sec == round(EPOCH.gps_seconds()) + 315964800 and ns == 0
    for t in (0.0, 10.0, 29.999999999, 518400.0, 1e-9):
        sec, ns = codec.stamp_parts(t)
        assert 0 <= ns < 10**9
        assert abs(codec.time_of_parts(sec, ns) - t) < 1e-9
        assert codec.time_from_ns(sec * 10**9 + ns) == codec.time_of_parts(sec, ns)


def test_topic_names() -> None:
    assert contract.topic_name("mms3", contract.TRUTH_ODOM) == "/mms3/truth/odom"
    assert contract.split_topic("/mms3/gps/pseudoranges") == ("mms3", "gps/pseudoranges")
    assert contract.split_topic("/clock") == (None, "/clock")
    assert contract.producer_of("/mms3/gps/pseudoranges") == "/mms3/navigator"
    assert contract.producer_of("/clock") == contract.SIM_CLOCK
