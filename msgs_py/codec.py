"""The one codec: the records of ``msgs_py.records`` <-> the serialized CDR bytes of their messages.

What ``publisher.publish(bytes)`` sends, what a ``raw=True`` subscription delivers and what a bag holds;
padding is zeroed, so equal messages are equal bytes. A :class:`Codec` holds the scenario epoch as a ROS
stamp (``nodes.astro.time.Epoch.ros_stamp()``: whole seconds and nanoseconds since 1970-01-01 on the GPS
scale), so model time ``t`` (SI seconds since the epoch, GPS scale) and stamps convert exactly both ways
(stamps carry whole nanoseconds), and the spacecraft name that odometry carries as ``child_frame_id``.

Each topic of the contract (``msgs_py.contract``) names the pair of methods that map its record.
``tests/msgs`` checks every mapping against message objects built field by field and against rosbags'
and rclpy's serializers.
"""

from __future__ import annotations

import datetime as dt

import numpy as np

from msgs_py import cdr
from msgs_py.records import (
    CLOCK_DTYPE,
    GEONS_STATE_DTYPE,
    N_STATE,
    PSEUDORANGE_DTYPE,
    RESIDUAL_DTYPE,
    AveragedAcceleration,
    Diagnostic,
    Estimate,
    OrbitState,
    Progress,
    PseudorangeSet,
    Residuals,
    Thrust,
    TruthClock,
)

_STAMP_ORIGIN = dt.datetime(1970, 1, 1, tzinfo=dt.UTC)  # stamps count from 1970-01-01 on the GPS scale
FRAME_ID = "eme2000"  # header.frame_id of every message: inertial vectors are EME2000
_ZERO3, _ZERO36, _Q_IDENTITY = (0.0, 0.0, 0.0), np.zeros(36), (0.0, 0.0, 0.0, 1.0)
_UPPER = np.triu_indices(N_STATE)  # row-major upper triangle: the order of the cov_i_j fields
_N_FLOATS = N_STATE + len(_UPPER[0])  # the leading float64 fields of GEONS_STATE_DTYPE


def _floats(rows: np.ndarray) -> np.ndarray:
    """The leading float64 fields (state, covariance upper triangle) of geons/state rows, as one array."""
    return rows.view(np.uint8).reshape(len(rows), -1)[:, : 8 * _N_FLOATS].view("<f8")


def geons_row(est: Estimate) -> np.ndarray:
    """The one GEONS_STATE_DTYPE point of an estimate."""
    row = np.zeros(1, GEONS_STATE_DTYPE)
    floats = _floats(row)[0]
    floats[:N_STATE], floats[N_STATE:] = est.state, est.covariance[_UPPER]
    row["n_used"], row["n_edited"] = est.n_used, est.n_edited
    return row


class Codec:
    """Encodes and decodes the contract's messages for one scenario epoch (and one spacecraft)."""

    def __init__(self, epoch_stamp: tuple[int, int], child_frame_id: str = "") -> None:
        self._sec0, self._ns0 = epoch_stamp
        self.child_frame_id = child_frame_id

    @classmethod
    def at_epoch(cls, iso_gps: str, child_frame_id: str = "") -> Codec:
        """The codec of a scenario epoch as a scenario file writes it (ISO 8601, GPS time scale,
        e.g. ``"2017-05-15T00:00:00"``): what an external node needs, without navloop's time library.
        The GPS scale has no leap seconds, so its stamp is plain calendar arithmetic from 1970."""
        since = dt.datetime.fromisoformat(iso_gps).replace(tzinfo=dt.UTC) - _STAMP_ORIGIN
        whole = since.days * 86400 + since.seconds
        return cls((whole, since.microseconds * 1000), child_frame_id)

    # ---- time -----------------------------------------------------------------------------------
    def stamp_parts(self, t: float) -> tuple[int, int]:
        """(sec, nanosec) of model time ``t``, rounded to the nanosecond."""
        whole = int(np.floor(t))
        ns = self._ns0 + round((t - whole) * 1e9)
        extra, ns = divmod(ns, 1_000_000_000)
        return self._sec0 + whole + extra, ns

    def time_of_parts(self, sec: int, nanosec: int) -> float:
        return float(sec - self._sec0) + (nanosec - self._ns0) * 1e-9

    def time_from_ns(self, ns: int) -> float:
        """Model time of a stamp given as integer nanoseconds (a bag's log time)."""
        sec, nanosec = divmod(int(ns), 1_000_000_000)
        return self.time_of_parts(sec, nanosec)

    def time_of(self, data: bytes) -> float:
        """Model time of the leading stamp (header or clock) of any contract message."""
        return self.time_of_parts(*cdr.decode_stamp(data))

    # ---- /clock ---------------------------------------------------------------------------------
    def clock(self, t: float) -> bytes:
        return cdr.encode_clock(*self.stamp_parts(t))

    def from_clock(self, data: bytes) -> float:
        return self.time_of(data)

    # ---- odometry (truth/odom, geons/odom) -------------------------------------------------------
    def odometry(self, t: float, r, v, cov6: np.ndarray | None = None) -> bytes:
        """Position (pose) and EME2000 velocity (twist, expressed in eme2000, not the child frame);
        orientation is not estimated (identity, zero covariance)."""
        pose_cov, twist_cov = _ZERO36, _ZERO36
        if cov6 is not None:
            pose, twist = np.zeros((6, 6)), np.zeros((6, 6))
            pose[:3, :3], twist[:3, :3] = cov6[:3, :3], cov6[3:, 3:]
            pose_cov, twist_cov = pose.ravel(), twist.ravel()
        sec, ns = self.stamp_parts(t)
        return cdr.encode_odometry(
            sec, ns, FRAME_ID, self.child_frame_id, r, _Q_IDENTITY, pose_cov, v, _ZERO3, twist_cov
        )

    def from_odometry(self, data: bytes) -> OrbitState:
        m = cdr.decode_odometry(data)
        return OrbitState(self.time_of_parts(m.sec, m.nanosec), m.position, m.linear)

    def truth_odom(self, state: OrbitState) -> bytes:
        return self.odometry(state.t, state.r, state.v)

    def geons_odom(self, est: Estimate) -> bytes:
        return self.odometry(est.t, est.state[:3], est.state[3:6], est.covariance[:6, :6])

    # ---- truth/clock, truth/thrust ----------------------------------------------------------------
    def truth_clock(self, rec: TruthClock) -> bytes:
        return self.cloud(rec.t, np.array([tuple(rec.clock)], CLOCK_DTYPE))

    def from_truth_clock(self, data: bytes) -> TruthClock:
        t, points = self.points(data, CLOCK_DTYPE)
        return TruthClock(t, np.array(points[0].tolist()))

    def thrust(self, rec: Thrust) -> bytes:
        return cdr.encode_accel_stamped(*self.stamp_parts(rec.t), FRAME_ID, rec.accel, _ZERO3)

    def from_thrust(self, data: bytes) -> Thrust:
        a = cdr.decode_accel_stamped(data)
        return Thrust(self.time_of_parts(a.sec, a.nanosec), a.linear)

    # ---- gps/pseudoranges, gnc/accel ---------------------------------------------------------------
    def pseudoranges(self, pset: PseudorangeSet) -> bytes:
        return self.cloud(pset.t_tag, pset.points.astype(PSEUDORANGE_DTYPE, copy=False))

    def from_pseudoranges(self, data: bytes) -> PseudorangeSet:
        return PseudorangeSet(*self.points(data, PSEUDORANGE_DTYPE))

    def gnc_accel(self, avg: AveragedAcceleration) -> bytes:
        cov = np.zeros((6, 6))
        cov[:3, :3] = avg.covariance
        sec, ns = self.stamp_parts(avg.t_mark)
        return cdr.encode_accel_with_covariance_stamped(sec, ns, FRAME_ID, avg.accel, _ZERO3, cov.ravel())

    def from_gnc_accel(self, data: bytes) -> AveragedAcceleration:
        a = cdr.decode_accel_with_covariance_stamped(data)
        cov = a.covariance.reshape(6, 6)[:3, :3].copy()
        return AveragedAcceleration(self.time_of_parts(a.sec, a.nanosec), a.linear, cov)

    # ---- geons/state, geons/residuals ----------------------------------------------------------------
    def geons_state(self, est: Estimate) -> bytes:
        return self.cloud(est.t, geons_row(est))

    def from_geons_state(self, data: bytes) -> Estimate:
        t, rows = self.points(data, GEONS_STATE_DTYPE)
        floats = _floats(rows)[0]
        cov = np.empty((N_STATE, N_STATE))
        cov[_UPPER] = cov[_UPPER[::-1]] = floats[N_STATE:]
        row = rows[0]
        return Estimate(t, floats[:N_STATE].copy(), cov, int(row["n_used"]), int(row["n_edited"]))

    def residuals(self, rec: Residuals) -> bytes:
        return self.cloud(rec.t, rec.rows.astype(RESIDUAL_DTYPE, copy=False))

    def from_residuals(self, data: bytes) -> Residuals:
        return Residuals(*self.points(data, RESIDUAL_DTYPE))

    # ---- diagnostics, <node>/progress ---------------------------------------------------------------
    def diagnostics(self, rec: Diagnostic) -> bytes:
        """One DiagnosticStatus named after the node, with its key/value counters."""
        values = [(k, str(v)) for k, v in rec.values.items()]
        status = cdr.DiagnosticStatus(rec.level, rec.node, rec.message, rec.node, values)
        return cdr.encode_diagnostic_array(*self.stamp_parts(rec.t), FRAME_ID, [status])

    def from_diagnostics(self, data: bytes) -> Diagnostic:
        d = cdr.decode_diagnostic_array(data)
        s = d.status[0]
        return Diagnostic(self.time_of_parts(d.sec, d.nanosec), s.name, s.level, s.message, dict(s.values))

    def progress(self, rec: Progress) -> bytes:
        values = {**rec.published, "_done": int(rec.done)}
        return self.diagnostics(Diagnostic(rec.t, rec.node, 0, rec.run, values))

    def from_progress(self, data: bytes) -> Progress:
        d = self.from_diagnostics(data)
        values = {k: int(v) for k, v in d.values.items()}
        done = bool(values.pop("_done", 0))
        return Progress(d.node, d.t, values, done, d.message)

    # ---- point clouds ---------------------------------------------------------------------------------
    def cloud(self, t: float, points: np.ndarray) -> bytes:
        """A PointCloud2 stamped t holding ``points`` (a 1-D structured array of scalar fields)."""
        return cdr.encode_pointcloud2(*self.stamp_parts(t), FRAME_ID, points)

    def points(self, data: bytes, dtype: np.dtype) -> tuple[float, np.ndarray]:
        """(t, the points in ``dtype``'s layout) of a PointCloud2 that has every field of ``dtype``."""
        pc = cdr.decode_pointcloud2(data, dtype)
        return self.time_of_parts(pc.sec, pc.nanosec), pc.points
