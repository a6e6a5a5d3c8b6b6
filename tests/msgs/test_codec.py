"""Every contract message round-trips exactly, built with rclpy or rosbags, and both decode each other's CDR."""

from __future__ import annotations

import numpy as np
import pytest

from msgs_py.contract import SPACECRAFT_TOPICS, split_topic, topic_name
from msgs_py.convert import Codec, Estimate
from msgs_py.records import PSEUDORANGE_DTYPE, AveragedAcceleration, PseudorangeSet
from msgs_py.types import MessageTypes, rosbags_typestore
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "GPS")
rng = np.random.default_rng(3)


def _pset() -> PseudorangeSet:
    pts = np.zeros(5, PSEUDORANGE_DTYPE)
    for f in ("x", "y", "z", "pseudorange"):
        pts[f] = rng.normal(0, 2e7, 5)
    pts["prn"] = [2, 5, 9, 17, 31]
    pts["sigma"], pts["cn0"] = 10.0, rng.uniform(25, 45, 5)
    return PseudorangeSet(30.0 * 1234, pts)


def _estimate() -> Estimate:
    a = rng.normal(size=(9, 9))
    return Estimate(86400.0 + 30.0, rng.normal(size=9) * 1e7, a @ a.T, 7, 1)


def _roundtrips(codec: Codec) -> None:
    ps = _pset()
    back = codec.from_pseudoranges(codec.pseudoranges(ps))
    assert back.t_tag == ps.t_tag and np.array_equal(back.points, ps.points)
    est = _estimate()
    e2 = codec.from_geons_state(codec.geons_state(est))
    assert (
        e2.t == est.t
        and np.array_equal(e2.state, est.state)
        and np.array_equal(e2.covariance, est.covariance)
    )
    assert (e2.n_used, e2.n_edited) == (7, 1)
    r, v = np.array([1e7, -2e7, 3.3e6]), np.array([1.0, -2.5, 3e3])
    t, r2, v2 = codec.from_odometry(codec.odometry(10.0, r, v, "mms1"))
    assert t == 10.0 and np.array_equal(r, r2) and np.array_equal(v, v2)
    avg = AveragedAcceleration(120.0, np.array([1e-3, 2e-4, -3e-5]), np.diag([1e-12, 2e-12, 3e-12]))
    a2 = codec.from_gnc_accel(codec.gnc_accel(avg))
    assert (
        a2.t_mark == 120.0
        and np.array_equal(a2.accel, avg.accel)
        and np.array_equal(a2.covariance, avg.covariance)
    )
    t, clk = codec.from_truth_clock(codec.truth_clock(5.0, 3.6e-3, 1.5e-10, 2e-15))
    assert t == 5.0 and np.array_equal(clk, [3.6e-3, 1.5e-10, 2e-15])


def test_rosbags_roundtrip() -> None:
    _roundtrips(Codec(EPOCH.ros_stamp(), MessageTypes.rosbags()))


@pytest.mark.ros
def test_rclpy_roundtrip_and_cross_decoding() -> None:
    from rclpy.serialization import serialize_message

    _roundtrips(Codec(EPOCH.ros_stamp(), MessageTypes.rclpy()))
    live = Codec(EPOCH.ros_stamp(), MessageTypes.rclpy())
    store = rosbags_typestore()
    ps = _pset()
    cdr = serialize_message(live.pseudoranges(ps))
    decoded = store.deserialize_cdr(cdr, "sensor_msgs/msg/PointCloud2")
    back = live.from_pseudoranges(decoded)  # a rosbags message read with the same code
    assert np.array_equal(back.points, ps.points)
    diag = live.diagnostics(3.0, "mms1/geons", 1, "edits", {"n_edited": 4})
    d2 = store.deserialize_cdr(serialize_message(diag), "diagnostic_msgs/msg/DiagnosticArray")
    assert d2.status[0].level == 1 and d2.status[0].values[0].value == "4"


def test_stamps_are_gps_seconds_since_1970_and_exact() -> None:
    codec = Codec(EPOCH.ros_stamp())
    sec, ns = codec.stamp_parts(0.0)
    assert sec == round(EPOCH.gps_seconds()) + 315964800 and ns == 0
    for t in (0.0, 10.0, 29.999999999, 518400.0, 1e-9):
        sec, ns = codec.stamp_parts(t)
        assert 0 <= ns < 10**9
        stamp = type("T", (), {"sec": sec, "nanosec": ns})
        assert abs(codec.time_of(stamp) - t) < 1e-9


def test_topic_names() -> None:
    assert topic_name("mms3", SPACECRAFT_TOPICS[0]) == "/mms3/truth/odom"
    assert split_topic("/mms3/gps/pseudoranges") == ("mms3", "gps/pseudoranges")
    assert split_topic("/clock") == (None, "/clock")
