"""CPU microseconds per message: msgs_py.cdr encode/decode vs rclpy (message object build, as the test
oracle does it, + serialize_message; deserialize_message + read) and rosbags (build + serialize_cdr,
deserialize_cdr + read).

Run: ``python tests/benchmarks/bench_msgs.py`` (rclpy columns need the ROS 2 runtime).
"""

from __future__ import annotations

import sys
import time
import timeit
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))  # the message-object oracle

from oracle import MessageTypes, ObjectCodec, unpack

from msgs_py import cdr
from msgs_py.cdr import rosbags_typestore
from msgs_py.codec import FRAME_ID
from msgs_py.records import (
    CLOCK_DTYPE,
    PSEUDORANGE_DTYPE,
    AveragedAcceleration,
    Diagnostic,
    Estimate,
    PseudorangeSet,
    Thrust,
    TruthClock,
)
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "GPS")
T = 86400.125
R, V = np.array([1.2e7, -3.4e7, 5.6e6]), np.array([1.1e3, 2.2e3, -3.3e2])
COV6 = np.diag(np.arange(1.0, 7.0))
ZERO3, Q_IDENTITY = np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])


def us(f: Callable[[], object]) -> float:
    """Process CPU microseconds per call, best of 5 repeats (CPU time: the machine is shared)."""
    timer = timeit.Timer(f, timer=time.process_time)
    n = max(timer.autorange()[0] // 4, 1)
    return min(timer.repeat(number=n, repeat=5)) / n * 1e6


def cases(codec: ObjectCodec) -> dict[str, tuple[Callable[[], object], Callable[[], bytes], Callable, Callable]]:
    """name -> (build the Codec message, cdr encode, cdr decode of bytes, Codec read of a message)."""
    sec, ns = codec.stamp_parts(T)
    pose_cov, twist_cov = np.zeros((6, 6)), np.zeros((6, 6))
    pose_cov[:3, :3], twist_cov[:3, :3] = COV6[:3, :3], COV6[3:, 3:]
    pose_cov, twist_cov = pose_cov.ravel(), twist_cov.ravel()
    a = np.random.default_rng(1).normal(size=(9, 9))
    est = Estimate(T, np.arange(9.0), a @ a.T, 8, 1)
    prs = np.zeros(8, PSEUDORANGE_DTYPE)
    prs["prn"] = np.arange(1, 9)
    avg = AveragedAcceleration(T, R * 1e-10, np.eye(3) * 1e-12)
    cov_a = np.zeros((6, 6))
    cov_a[:3, :3] = avg.covariance
    state_row = unpack(codec.geons_state(est))
    counts = {"/mms1/truth/odom": 12345, "/mms1/truth/clock": 12345, "/mms1/diagnostics": 2, "_done": 0}
    status = [
        cdr.DiagnosticStatus(
            0, "/mms1/truth_world", "progress", "/mms1/truth_world", [(k, str(v)) for k, v in counts.items()]
        )
    ]
    return {
        "Odometry": (
            lambda: codec.odometry(T, R, V, COV6),
            lambda: cdr.encode_odometry(
                sec, ns, FRAME_ID, "mms1", R, Q_IDENTITY, pose_cov, V, ZERO3, twist_cov
            ),
            cdr.decode_odometry,
            codec.from_odometry,
        ),
        "PointCloud2 clock (1 pt, 3 fields)": (
            lambda: codec.truth_clock(TruthClock(T, np.array([1e-3, 1e-10, 1e-15]))),
            lambda: cdr.encode_pointcloud2(sec, ns, FRAME_ID, np.array([(1e-3, 1e-10, 1e-15)], CLOCK_DTYPE)),
            cdr.decode_pointcloud2,
            codec.from_truth_clock,
        ),
        "PointCloud2 pseudoranges (8 pts)": (
            lambda: codec.pseudoranges(PseudorangeSet(T, prs)),
            lambda: cdr.encode_pointcloud2(sec, ns, FRAME_ID, prs),
            cdr.decode_pointcloud2,
            codec.from_pseudoranges,
        ),
        "PointCloud2 geons/state (1 pt, 56 fields)": (
            lambda: codec.geons_state(est),
            lambda: cdr.encode_pointcloud2(sec, ns, FRAME_ID, state_row),
            cdr.decode_pointcloud2,
            codec.from_geons_state,
        ),
        "Clock": (
            lambda: codec.clock(T),
            lambda: cdr.encode_clock(sec, ns),
            cdr.decode_clock,
            codec.from_clock,
        ),
        "AccelStamped": (
            lambda: codec.thrust(Thrust(T, R)),
            lambda: cdr.encode_accel_stamped(sec, ns, FRAME_ID, R, ZERO3),
            cdr.decode_accel_stamped,
            codec.from_thrust,
        ),
        "AccelWithCovarianceStamped": (
            lambda: codec.gnc_accel(avg),
            lambda: cdr.encode_accel_with_covariance_stamped(
                sec, ns, FRAME_ID, avg.accel, ZERO3, cov_a.ravel()
            ),
            cdr.decode_accel_with_covariance_stamped,
            codec.from_gnc_accel,
        ),
        "DiagnosticArray (progress, 4 values)": (
            lambda: codec.diagnostics(Diagnostic(T, "/mms1/truth_world", 0, "progress", counts)),
            lambda: cdr.encode_diagnostic_array(sec, ns, FRAME_ID, status),
            cdr.decode_diagnostic_array,
            lambda m: m.status[0].values,
        ),
    }


def main() -> None:
    store = rosbags_typestore()
    bags = ObjectCodec(EPOCH.ros_stamp(), MessageTypes.rosbags(), "mms1")
    try:
        from rclpy.serialization import deserialize_message, serialize_message

        live = ObjectCodec(EPOCH.ros_stamp(), MessageTypes.rclpy(), "mms1")
    except ImportError:
        live = None
    print("CPU us per message (best of 5)")
    head = (
        f"{'message':42s} {'cdr enc':>8s} {'cdr dec':>8s} {'rclpy build+ser':>16s} {'rclpy deser+read':>17s}"
    )
    print(head + f" {'rosbags build+ser':>18s} {'rosbags deser+read':>19s}")
    for name, (build, encode, decode, read) in cases(bags).items():
        msg = build()
        typ = msg.__msgtype__
        data = encode()
        assert data == bytes(store.serialize_cdr(msg, typ)), name
        row = f"{name:42s} {us(encode):8.2f} {us(lambda: decode(data)):8.2f}"  # noqa: B023
        if live is not None:
            lbuild, *_, lread = cases(live)[name]
            cls = type(lbuild())
            row += f" {us(lambda: serialize_message(lbuild())):16.2f}"  # noqa: B023
            row += f" {us(lambda: lread(deserialize_message(data, cls))):17.2f}"  # noqa: B023
        else:
            row += f" {'-':>16s} {'-':>17s}"
        row += f" {us(lambda: store.serialize_cdr(build(), typ)):18.2f}"  # noqa: B023
        row += f" {us(lambda: read(store.deserialize_cdr(data, typ))):19.2f}"  # noqa: B023
        print(row)


if __name__ == "__main__":
    main()
