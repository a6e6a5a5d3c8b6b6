"""Domain records <-> messages of the topic contract (see ``msgs_py.contract``).

A :class:`Codec` holds the scenario epoch as a ROS stamp (``nodes.astro.time.Epoch.ros_stamp()``: whole
seconds and nanoseconds since 1970-01-01 on the GPS scale), so model time ``t`` (SI seconds since the
epoch, GPS scale) and message stamps convert exactly both ways (stamps carry whole nanoseconds).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from msgs_py import cdr
from msgs_py.contract import FRAME_ID
from msgs_py.pointcloud import pack, unpack
from msgs_py.records import PSEUDORANGE_DTYPE, AveragedAcceleration, Progress, PseudorangeSet
from msgs_py.types import MessageTypes

CLOCK_DTYPE = np.dtype([("bias", "<f8"), ("drift", "<f8"), ("drift_rate", "<f8")])
STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "clock_bias", "clock_drift", "clock_drift_rate")
N_STATE = len(STATE_NAMES)
_COV_INDEX = [(i, j) for i in range(N_STATE) for j in range(i, N_STATE)]
GEONS_STATE_DTYPE = np.dtype(
    [(n, "<f8") for n in STATE_NAMES]
    + [(f"cov_{i}_{j}", "<f8") for i, j in _COV_INDEX]
    + [("n_used", "<u4"), ("n_edited", "<u4")]
)
RESIDUAL_DTYPE = np.dtype(
    [("prn", "<u2"), ("prefit", "<f8"), ("postfit", "<f8"), ("edited", "u1"), ("innovation_sigma", "<f8")]
)


@dataclass(frozen=True)
class Estimate:
    """One onboard estimate: state (SI: m, m/s, s, s/s, s/s^2) in STATE_NAMES order and its covariance."""

    t: float
    state: np.ndarray  # (9,)
    covariance: np.ndarray  # (9, 9)
    n_used: int
    n_edited: int


class Codec:
    """Builds and reads contract messages for one scenario epoch."""

    def __init__(self, epoch_stamp: tuple[int, int], types: MessageTypes | None = None) -> None:
        self._sec0, self._ns0 = epoch_stamp
        self._types = types

    @property
    def types(self) -> MessageTypes:
        if self._types is None:
            raise RuntimeError("this Codec only reads messages: give it MessageTypes to build them")
        return self._types

    # ---- time -----------------------------------------------------------------------------------
    def stamp_parts(self, t: float) -> tuple[int, int]:
        """(sec, nanosec) of model time ``t``, rounded to the nanosecond."""
        whole = int(np.floor(t))
        ns = self._ns0 + round((t - whole) * 1e9)
        extra, ns = divmod(ns, 1_000_000_000)
        return self._sec0 + whole + extra, ns

    def time_of(self, stamp: Any) -> float:
        """Model time of a ``builtin_interfaces/Time``."""
        return self.time_of_parts(stamp.sec, stamp.nanosec)

    def time_of_parts(self, sec: int, nanosec: int) -> float:
        return float(sec - self._sec0) + (nanosec - self._ns0) * 1e-9

    def time_from_ns(self, ns: int) -> float:
        """Model time of a stamp given as integer nanoseconds (a bag's log time)."""
        sec, nanosec = divmod(int(ns), 1_000_000_000)
        return float(sec - self._sec0) + (nanosec - self._ns0) * 1e-9

    def stamp(self, t: float) -> Any:
        sec, ns = self.stamp_parts(t)
        return self.types("builtin_interfaces/msg/Time", sec=sec, nanosec=ns)

    def header(self, t: float, frame_id: str = FRAME_ID) -> Any:
        return self.types("std_msgs/msg/Header", stamp=self.stamp(t), frame_id=frame_id)

    def clock(self, t: float) -> Any:
        return self.types("rosgraph_msgs/msg/Clock", clock=self.stamp(t))

    def from_clock(self, msg: Any) -> float:
        return self.time_of(msg.clock)

    # ---- vectors ----------------------------------------------------------------------------------
    def _vector3(self, v: np.ndarray) -> Any:
        return self.types("geometry_msgs/msg/Vector3", x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def _accel(self, a: np.ndarray) -> Any:
        return self.types(
            "geometry_msgs/msg/Accel", linear=self._vector3(a), angular=self._vector3(np.zeros(3))
        )

    @staticmethod
    def _xyz(v: Any) -> np.ndarray:
        return np.array([v.x, v.y, v.z])

    # ---- odometry (truth/odom, geons/odom) -----------------------------------------------------------
    def odometry(
        self, t: float, r: np.ndarray, v: np.ndarray, child_frame_id: str, cov6: np.ndarray | None = None
    ) -> Any:
        """Position (pose) and EME2000 velocity (twist, expressed in eme2000, not the child frame);
        orientation is not estimated (identity, zero covariance)."""
        pose_cov, twist_cov = np.zeros((6, 6)), np.zeros((6, 6))
        if cov6 is not None:
            pose_cov[:3, :3], twist_cov[:3, :3] = cov6[:3, :3], cov6[3:, 3:]
        T = self.types
        pose = T(
            "geometry_msgs/msg/Pose",
            position=T("geometry_msgs/msg/Point", x=float(r[0]), y=float(r[1]), z=float(r[2])),
            orientation=T("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=0.0, w=1.0),
        )
        twist = T("geometry_msgs/msg/Twist", linear=self._vector3(v), angular=self._vector3(np.zeros(3)))
        return T(
            "nav_msgs/msg/Odometry",
            header=self.header(t),
            child_frame_id=child_frame_id,
            pose=T("geometry_msgs/msg/PoseWithCovariance", pose=pose, covariance=pose_cov.ravel()),
            twist=T("geometry_msgs/msg/TwistWithCovariance", twist=twist, covariance=twist_cov.ravel()),
        )

    def from_odometry(self, msg: Any) -> tuple[float, np.ndarray, np.ndarray]:
        """(t, r, v) of an Odometry message."""
        return (
            self.time_of(msg.header.stamp),
            self._xyz(msg.pose.pose.position),
            self._xyz(msg.twist.twist.linear),
        )

    # ---- truth/clock -------------------------------------------------------------------------------
    def truth_clock(self, t: float, bias: float, drift: float, drift_rate: float) -> Any:
        return pack(self.types, self.header(t), np.array([(bias, drift, drift_rate)], CLOCK_DTYPE))

    def from_truth_clock(self, msg: Any) -> tuple[float, np.ndarray]:
        """(t, [bias s, drift s/s, drift_rate s/s^2])."""
        row = unpack(msg, CLOCK_DTYPE)[0]
        return self.time_of(msg.header.stamp), np.array([row["bias"], row["drift"], row["drift_rate"]])

    # ---- truth/thrust ---------------------------------------------------------------------------------
    def thrust(self, t: float, accel: np.ndarray) -> Any:
        return self.types("geometry_msgs/msg/AccelStamped", header=self.header(t), accel=self._accel(accel))

    def from_thrust(self, msg: Any) -> tuple[float, np.ndarray]:
        return self.time_of(msg.header.stamp), self._xyz(msg.accel.linear)

    # ---- gps/pseudoranges --------------------------------------------------------------------------------
    def pseudoranges(self, pset: PseudorangeSet) -> Any:
        return pack(self.types, self.header(pset.t_tag), pset.points.astype(PSEUDORANGE_DTYPE, copy=False))

    def from_pseudoranges(self, msg: Any) -> PseudorangeSet:
        return PseudorangeSet(self.time_of(msg.header.stamp), unpack(msg, PSEUDORANGE_DTYPE))

    # ---- gnc/accel ---------------------------------------------------------------------------------------
    def gnc_accel(self, avg: AveragedAcceleration) -> Any:
        cov = np.zeros((6, 6))
        cov[:3, :3] = avg.covariance
        body = self.types(
            "geometry_msgs/msg/AccelWithCovariance", accel=self._accel(avg.accel), covariance=cov.ravel()
        )
        return self.types(
            "geometry_msgs/msg/AccelWithCovarianceStamped", header=self.header(avg.t_mark), accel=body
        )

    def from_gnc_accel(self, msg: Any) -> AveragedAcceleration:
        cov = np.asarray(msg.accel.covariance, float).reshape(6, 6)[:3, :3].copy()
        return AveragedAcceleration(self.time_of(msg.header.stamp), self._xyz(msg.accel.accel.linear), cov)

    # ---- geons/state, geons/odom, geons/residuals --------------------------------------------------------
    def geons_state(self, est: Estimate) -> Any:
        return pack(self.types, self.header(est.t), _geons_row(est))

    def from_geons_state(self, msg: Any) -> Estimate:
        row = unpack(msg, GEONS_STATE_DTYPE)[0]
        cov = np.empty((N_STATE, N_STATE))
        for i, j in _COV_INDEX:
            cov[i, j] = cov[j, i] = row[f"cov_{i}_{j}"]
        state = np.array([row[n] for n in STATE_NAMES])
        return Estimate(self.time_of(msg.header.stamp), state, cov, int(row["n_used"]), int(row["n_edited"]))

    def geons_odom(self, est: Estimate, spacecraft: str) -> Any:
        return self.odometry(est.t, est.state[:3], est.state[3:6], spacecraft, est.covariance[:6, :6])

    def residuals(self, t: float, rows: np.ndarray) -> Any:
        return pack(self.types, self.header(t), rows.astype(RESIDUAL_DTYPE, copy=False))

    def from_residuals(self, msg: Any) -> tuple[float, np.ndarray]:
        return self.time_of(msg.header.stamp), unpack(msg, RESIDUAL_DTYPE)

    # ---- diagnostics ----------------------------------------------------------------------------------------
    def diagnostics(self, t: float, name: str, level: int, message: str, values: dict[str, Any]) -> Any:
        """One DiagnosticStatus (level 0 OK, 1 WARN, 2 ERROR) with its key/value counters."""
        T = self.types
        kv = [T("diagnostic_msgs/msg/KeyValue", key=k, value=str(v)) for k, v in values.items()]
        status = T(
            "diagnostic_msgs/msg/DiagnosticStatus",
            level=T.byte(level),
            name=name,
            message=message,
            hardware_id=name,
            values=kv,
        )
        return T("diagnostic_msgs/msg/DiagnosticArray", header=self.header(t), status=[status])

    # ---- /navloop/progress ----------------------------------------------------------------------------------
    def progress(self, rec: Progress) -> Any:
        values = {**rec.published, "_done": int(rec.done)}
        return self.diagnostics(rec.t, rec.node, 0, rec.run, values)

    def from_progress(self, msg: Any) -> Progress:
        status = msg.status[0]
        values = {kv.key: int(kv.value) for kv in status.values}
        done = bool(values.pop("_done", 0))
        return Progress(status.name, self.time_of(msg.header.stamp), values, done, status.message)


_ZERO3, _ZERO36, _Q_IDENTITY = (0.0, 0.0, 0.0), np.zeros(36), (0.0, 0.0, 0.0, 1.0)
_UPPER = np.triu_indices(N_STATE)  # row-major upper triangle: the order of the cov_i_j fields
_N_FLOATS = N_STATE + len(_UPPER[0])  # the leading float64 fields of GEONS_STATE_DTYPE


def _floats(rows: np.ndarray) -> np.ndarray:
    """The leading float64 fields (state, covariance upper triangle) of geons/state rows, as one array."""
    return rows.view(np.uint8).reshape(len(rows), -1)[:, : 8 * _N_FLOATS].view("<f8")


def _geons_row(est: Estimate) -> np.ndarray:
    row = np.zeros(1, GEONS_STATE_DTYPE)
    floats = _floats(row)[0]
    floats[:N_STATE], floats[N_STATE:] = est.state, est.covariance[_UPPER]
    row["n_used"], row["n_edited"] = est.n_used, est.n_edited
    return row


class CdrCodec(Codec):
    """The contract on serialized CDR bytes: what ``publisher.publish(bytes)`` sends and what a
    ``raw=True`` subscription (or a bag) delivers; the same records as :class:`Codec`, ~10x cheaper
    than building rclpy messages, and with zeroed padding (rclpy leaves it random), so equal messages
    are equal bytes. The nodes use it."""

    def time_of_cdr(self, data: bytes) -> float:
        """Model time of the leading stamp (header or clock) of any contract message."""
        return self.time_of_parts(*cdr.decode_stamp(data))

    def clock(self, t: float) -> bytes:
        return cdr.encode_clock(*self.stamp_parts(t))

    def from_clock(self, data: bytes) -> float:
        return self.time_of_cdr(data)

    def odometry(self, t: float, r, v, child_frame_id: str, cov6: np.ndarray | None = None) -> bytes:
        pose_cov, twist_cov = _ZERO36, _ZERO36
        if cov6 is not None:
            pose, twist = np.zeros((6, 6)), np.zeros((6, 6))
            pose[:3, :3], twist[:3, :3] = cov6[:3, :3], cov6[3:, 3:]
            pose_cov, twist_cov = pose.ravel(), twist.ravel()
        sec, ns = self.stamp_parts(t)
        return cdr.encode_odometry(
            sec, ns, FRAME_ID, child_frame_id, r, _Q_IDENTITY, pose_cov, v, _ZERO3, twist_cov
        )

    def from_odometry(self, data: bytes) -> tuple[float, np.ndarray, np.ndarray]:
        m = cdr.decode_odometry(data)
        return self.time_of_parts(m.sec, m.nanosec), m.position, m.linear

    def truth_clock(self, t: float, bias: float, drift: float, drift_rate: float) -> bytes:
        return self._cloud(t, np.array([(bias, drift, drift_rate)], CLOCK_DTYPE))

    def from_truth_clock(self, data: bytes) -> tuple[float, np.ndarray]:
        t, points = self._points(data, CLOCK_DTYPE)
        return t, np.array(points[0].tolist())

    def thrust(self, t: float, accel) -> bytes:
        return cdr.encode_accel_stamped(*self.stamp_parts(t), FRAME_ID, accel, _ZERO3)

    def from_thrust(self, data: bytes) -> tuple[float, np.ndarray]:
        a = cdr.decode_accel_stamped(data)
        return self.time_of_parts(a.sec, a.nanosec), a.linear

    def pseudoranges(self, pset: PseudorangeSet) -> bytes:
        return self._cloud(pset.t_tag, pset.points.astype(PSEUDORANGE_DTYPE, copy=False))

    def from_pseudoranges(self, data: bytes) -> PseudorangeSet:
        return PseudorangeSet(*self._points(data, PSEUDORANGE_DTYPE))

    def gnc_accel(self, avg: AveragedAcceleration) -> bytes:
        cov = np.zeros((6, 6))
        cov[:3, :3] = avg.covariance
        sec, ns = self.stamp_parts(avg.t_mark)
        return cdr.encode_accel_with_covariance_stamped(sec, ns, FRAME_ID, avg.accel, _ZERO3, cov.ravel())

    def from_gnc_accel(self, data: bytes) -> AveragedAcceleration:
        a = cdr.decode_accel_with_covariance_stamped(data)
        cov = a.covariance.reshape(6, 6)[:3, :3].copy()
        return AveragedAcceleration(self.time_of_parts(a.sec, a.nanosec), a.linear, cov)

    def geons_state(self, est: Estimate) -> bytes:
        return self._cloud(est.t, _geons_row(est))

    def from_geons_state(self, data: bytes) -> Estimate:
        t, rows = self._points(data, GEONS_STATE_DTYPE)
        floats = _floats(rows)[0]
        cov = np.empty((N_STATE, N_STATE))
        cov[_UPPER] = cov[_UPPER[::-1]] = floats[N_STATE:]
        row = rows[0]
        return Estimate(t, floats[:N_STATE].copy(), cov, int(row["n_used"]), int(row["n_edited"]))

    def residuals(self, t: float, rows: np.ndarray) -> bytes:
        return self._cloud(t, rows.astype(RESIDUAL_DTYPE, copy=False))

    def from_residuals(self, data: bytes) -> tuple[float, np.ndarray]:
        return self._points(data, RESIDUAL_DTYPE)

    def diagnostics(self, t: float, name: str, level: int, message: str, values: dict[str, Any]) -> bytes:
        status = cdr.DiagnosticStatus(level, name, message, name, [(k, str(v)) for k, v in values.items()])
        return cdr.encode_diagnostic_array(*self.stamp_parts(t), FRAME_ID, [status])

    def from_progress(self, data: bytes) -> Progress:
        d = cdr.decode_diagnostic_array(data)
        status = d.status[0]
        values = {k: int(v) for k, v in status.values}
        done = bool(values.pop("_done", 0))
        return Progress(status.name, self.time_of_parts(d.sec, d.nanosec), values, done, status.message)

    def _cloud(self, t: float, points: np.ndarray) -> bytes:
        return cdr.encode_pointcloud2(*self.stamp_parts(t), FRAME_ID, points)

    def _points(self, data: bytes, dtype: np.dtype) -> tuple[float, np.ndarray]:
        pc = cdr.decode_pointcloud2(data, dtype)
        return self.time_of_parts(pc.sec, pc.nanosec), pc.points
