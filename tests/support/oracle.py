"""The test oracle of ``msgs_py.codec``: the contract's records mapped onto message *objects*, field by field.

The objects are built with rclpy's generated classes or rosbags' (``MessageTypes``) and serialized by
their own serializers, independently of ``msgs_py.cdr``; each method is named after the ``Codec`` method
whose bytes it must reproduce, and ``from_*`` reads a message object back into the record.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

import numpy as np

from msgs_py import records
from msgs_py.cdr import DATATYPES, DTYPES, rosbags_typestore, select_fields
from msgs_py.codec import FRAME_ID


class MessageTypes:
    """Message classes by ROS type name (``"sensor_msgs/msg/PointCloud2"``)."""

    def __init__(self, resolve: Callable[[str], type], byte_is_bytes: bool) -> None:
        self._resolve = resolve
        self._cache: dict[str, type] = {}
        self._byte_is_bytes = byte_is_bytes

    def byte(self, value: int) -> Any:
        """A ROS ``byte`` field value: ``bytes`` of length 1 for rclpy, an int for rosbags."""
        return bytes([value]) if self._byte_is_bytes else int(value)

    def __call__(self, type_name: str, **fields: Any) -> Any:
        """Build a message; every field must be given (rosbags' classes have no defaults)."""
        cls = self._cache.get(type_name)
        if cls is None:
            cls = self._cache[type_name] = self._resolve(type_name)
        return cls(**fields)

    @classmethod
    def rclpy(cls) -> MessageTypes:
        def resolve(name: str) -> type:
            package, _, type_ = name.split("/")
            return getattr(importlib.import_module(f"{package}.msg"), type_)

        return cls(resolve, byte_is_bytes=True)

    @classmethod
    def rosbags(cls) -> MessageTypes:
        store = rosbags_typestore()
        return cls(lambda name: store.types[name], byte_is_bytes=False)


def pack(types: MessageTypes, header: Any, points: np.ndarray) -> Any:
    """A PointCloud2 message holding ``points`` (1-D structured array of scalar numeric fields)."""
    points = np.ascontiguousarray(points)
    dtype = points.dtype
    fields = []
    for name in dtype.names:
        field_dtype, offset = dtype.fields[name][:2]
        code = DATATYPES[field_dtype.newbyteorder("<").str[1:]]
        fields.append(types("sensor_msgs/msg/PointField", name=name, offset=offset, datatype=code, count=1))
    data = points.astype(dtype.newbyteorder("<"), copy=False).tobytes()
    return types(
        "sensor_msgs/msg/PointCloud2",
        header=header,
        height=1,
        width=len(points),
        fields=fields,
        is_bigendian=False,
        point_step=dtype.itemsize,
        row_step=dtype.itemsize * len(points),
        data=np.frombuffer(data, np.uint8),
        is_dense=True,
    )


def unpack(msg: Any, dtype: np.dtype | None = None) -> np.ndarray:
    """The points of a PointCloud2 message object (rclpy or rosbags), in ``dtype``'s layout if given."""
    names, formats, offsets = [], [], []
    for f in msg.fields:
        names.append(f.name)
        formats.append(DTYPES[f.datatype].newbyteorder(">") if msg.is_bigendian else DTYPES[f.datatype])
        offsets.append(f.offset)
    described = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": msg.point_step})
    raw = np.frombuffer(bytes(msg.data), dtype=np.uint8)
    points = raw[: msg.width * msg.height * msg.point_step].view(described)
    return points.copy() if dtype is None else select_fields(points, dtype)


class ObjectCodec:
    """The contract's records as message objects for one epoch stamp and spacecraft (see module doc)."""

    def __init__(self, epoch_stamp: tuple[int, int], types: MessageTypes, child_frame_id: str = "") -> None:
        self._sec0, self._ns0 = epoch_stamp
        self.types, self.child_frame_id = types, child_frame_id

    # ---- time ---------------------------------------------------------------------------------------
    def stamp_parts(self, t: float) -> tuple[int, int]:
        whole = int(np.floor(t))
        extra, ns = divmod(self._ns0 + round((t - whole) * 1e9), 1_000_000_000)
        return self._sec0 + whole + extra, ns

    def stamp(self, t: float) -> Any:
        sec, ns = self.stamp_parts(t)
        return self.types("builtin_interfaces/msg/Time", sec=sec, nanosec=ns)

    def time_of(self, stamp: Any) -> float:
        return float(stamp.sec - self._sec0) + (stamp.nanosec - self._ns0) * 1e-9

    def header(self, t: float) -> Any:
        return self.types("std_msgs/msg/Header", stamp=self.stamp(t), frame_id=FRAME_ID)

    def _vector3(self, v) -> Any:
        return self.types("geometry_msgs/msg/Vector3", x=float(v[0]), y=float(v[1]), z=float(v[2]))

    def _accel(self, a) -> Any:
        return self.types(
            "geometry_msgs/msg/Accel", linear=self._vector3(a), angular=self._vector3(np.zeros(3))
        )

    @staticmethod
    def _xyz(v: Any) -> np.ndarray:
        return np.array([v.x, v.y, v.z])

    # ---- the topics -------------------------------------------------------------------------------------
    def clock(self, t: float) -> Any:
        return self.types("rosgraph_msgs/msg/Clock", clock=self.stamp(t))

    def from_clock(self, msg: Any) -> float:
        return self.time_of(msg.clock)

    def odometry(self, t: float, r, v, cov6: np.ndarray | None = None) -> Any:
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
            child_frame_id=self.child_frame_id,
            pose=T("geometry_msgs/msg/PoseWithCovariance", pose=pose, covariance=pose_cov.ravel()),
            twist=T("geometry_msgs/msg/TwistWithCovariance", twist=twist, covariance=twist_cov.ravel()),
        )

    def from_odometry(self, msg: Any) -> records.OrbitState:
        return records.OrbitState(
            self.time_of(msg.header.stamp),
            self._xyz(msg.pose.pose.position),
            self._xyz(msg.twist.twist.linear),
        )

    def truth_odom(self, rec: records.OrbitState) -> Any:
        return self.odometry(rec.t, rec.r, rec.v)

    def geons_odom(self, est: records.Estimate) -> Any:
        return self.odometry(est.t, est.state[:3], est.state[3:6], est.covariance[:6, :6])

    def truth_clock(self, rec: records.TruthClock) -> Any:
        return pack(self.types, self.header(rec.t), np.array([tuple(rec.clock)], records.CLOCK_DTYPE))

    def from_truth_clock(self, msg: Any) -> records.TruthClock:
        return records.TruthClock(
            self.time_of(msg.header.stamp), np.array(unpack(msg, records.CLOCK_DTYPE)[0].tolist())
        )

    def thrust(self, rec: records.Thrust) -> Any:
        return self.types(
            "geometry_msgs/msg/AccelStamped", header=self.header(rec.t), accel=self._accel(rec.accel)
        )

    def from_thrust(self, msg: Any) -> records.Thrust:
        return records.Thrust(self.time_of(msg.header.stamp), self._xyz(msg.accel.linear))

    def pseudoranges(self, pset: records.PseudorangeSet) -> Any:
        return pack(
            self.types, self.header(pset.t_tag), pset.points.astype(records.PSEUDORANGE_DTYPE, copy=False)
        )

    def from_pseudoranges(self, msg: Any) -> records.PseudorangeSet:
        return records.PseudorangeSet(self.time_of(msg.header.stamp), unpack(msg, records.PSEUDORANGE_DTYPE))

    def gnc_accel(self, avg: records.AveragedAcceleration) -> Any:
        cov = np.zeros((6, 6))
        cov[:3, :3] = avg.covariance
        body = self.types(
            "geometry_msgs/msg/AccelWithCovariance", accel=self._accel(avg.accel), covariance=cov.ravel()
        )
        return self.types(
            "geometry_msgs/msg/AccelWithCovarianceStamped", header=self.header(avg.t_mark), accel=body
        )

    def from_gnc_accel(self, msg: Any) -> records.AveragedAcceleration:
        cov = np.asarray(msg.accel.covariance, float).reshape(6, 6)[:3, :3].copy()
        return records.AveragedAcceleration(
            self.time_of(msg.header.stamp), self._xyz(msg.accel.accel.linear), cov
        )

    def geons_state(self, est: records.Estimate) -> Any:
        row = np.zeros(1, records.GEONS_STATE_DTYPE)
        for k, name in enumerate(records.GEONS_STATE_DTYPE.names[: records.N_STATE]):
            row[name] = est.state[k]
        for i in range(records.N_STATE):
            for j in range(i, records.N_STATE):
                row[f"cov_{i}_{j}"] = est.covariance[i, j]
        row["n_used"], row["n_edited"] = est.n_used, est.n_edited
        return pack(self.types, self.header(est.t), row)

    def from_geons_state(self, msg: Any) -> records.Estimate:
        row = unpack(msg, records.GEONS_STATE_DTYPE)[0]
        cov = np.empty((records.N_STATE, records.N_STATE))
        for i in range(records.N_STATE):
            for j in range(i, records.N_STATE):
                cov[i, j] = cov[j, i] = row[f"cov_{i}_{j}"]
        state = np.array([row[n] for n in records.GEONS_STATE_DTYPE.names[: records.N_STATE]])
        return records.Estimate(
            self.time_of(msg.header.stamp), state, cov, int(row["n_used"]), int(row["n_edited"])
        )

    def residuals(self, rec: records.Residuals) -> Any:
        return pack(self.types, self.header(rec.t), rec.rows.astype(records.RESIDUAL_DTYPE, copy=False))

    def from_residuals(self, msg: Any) -> records.Residuals:
        return records.Residuals(self.time_of(msg.header.stamp), unpack(msg, records.RESIDUAL_DTYPE))

    def diagnostics(self, rec: records.Diagnostic) -> Any:
        T = self.types
        kv = [T("diagnostic_msgs/msg/KeyValue", key=k, value=str(v)) for k, v in rec.values.items()]
        status = T(
            "diagnostic_msgs/msg/DiagnosticStatus",
            level=T.byte(rec.level),
            name=rec.node,
            message=rec.message,
            hardware_id=rec.node,
            values=kv,
        )
        return T("diagnostic_msgs/msg/DiagnosticArray", header=self.header(rec.t), status=[status])

    def from_diagnostics(self, msg: Any) -> records.Diagnostic:
        s = msg.status[0]
        level = s.level[0] if isinstance(s.level, bytes) else int(s.level)
        values = {kv.key: kv.value for kv in s.values}
        return records.Diagnostic(self.time_of(msg.header.stamp), s.name, level, s.message, values)

    def progress(self, rec: records.Progress) -> Any:
        return self.diagnostics(
            records.Diagnostic(rec.t, rec.node, 0, rec.run, {**rec.published, "_done": int(rec.done)})
        )

    def from_progress(self, msg: Any) -> records.Progress:
        d = self.from_diagnostics(msg)
        values = {k: int(v) for k, v in d.values.items()}
        done = bool(values.pop("_done", 0))
        return records.Progress(d.node, d.t, values, done, d.message)
