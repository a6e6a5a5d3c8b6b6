"""msgs_py.cdr against rosbags' and rclpy's serializers, for random messages of every hot type.

rosbags zeroes alignment padding, so its bytes must match exactly; rclpy (Fast-CDR) leaves padding
uninitialized, so against rclpy every byte but the padding must match. Messages are built independently
of msgs_py.cdr, from the typestore's field definitions (and through the oracle's message objects for
the named functions), with string lengths 0..9 bytes and sequence lengths 0..5 to exercise all padding.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from oracle import MessageTypes, ObjectCodec
from rosbags.interfaces import Nodetype

from msgs_py import cdr
from msgs_py.cdr import rosbags_typestore
from msgs_py.codec import FRAME_ID
from msgs_py.records import (
    CLOCK_DTYPE,
    GEONS_STATE_DTYPE,
    PSEUDORANGE_DTYPE,
    RESIDUAL_DTYPE,
    AveragedAcceleration,
    Diagnostic,
    Estimate,
    PseudorangeSet,
    Residuals,
    Thrust,
    TruthClock,
)
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "GPS")
STORE = rosbags_typestore()
HOT = [
    cdr.ODOMETRY,
    cdr.POINTCLOUD2,
    cdr.CLOCK,
    cdr.ACCEL_STAMPED,
    cdr.ACCEL_WITH_COVARIANCE_STAMPED,
    cdr.DIAGNOSTIC_ARRAY,
    "std_msgs/msg/Float64MultiArray",  # a float64 sequence: padding even when empty
    "visualization_msgs/msg/MarkerArray",  # the live view's scene
    "geometry_msgs/msg/TransformStamped",  # the view's spacecraft frames
    "sensor_msgs/msg/JointState",  # the view's plot series: a string sequence
]
# bits of each integer type; byte is an octet (0..255) for rclpy but int8 for rosbags: 0..127 is common
INT_RANGES = {f"{s}int{n}": n for s in ("", "u") for n in (8, 16, 32, 64)} | {"byte": 7, "char": 8}
DTYPES = {"float64": "<f8", "float32": "<f4", "bool": "?", "byte": "u1", "char": "u1"}
DTYPES |= {f"{s}int{n}": f"<{s[:1] or 'i'}{n // 8}" for s in ("", "u") for n in (8, 16, 32, 64)}


def _string(rng: np.random.Generator) -> str:
    letters = np.array(list("abcxyz_/019é"))  # é: two UTF-8 bytes
    s = "".join(rng.choice(letters, rng.integers(0, 10)))
    return s.encode()[:9].decode(errors="ignore")


def _scalar(rng: np.random.Generator, kind: str):
    if kind == "string":
        return _string(rng)
    if kind == "bool":
        return bool(rng.integers(2))
    if kind in INT_RANGES:
        bits = INT_RANGES[kind]
        lo = -(2 ** (bits - 1)) if kind.startswith("int") else 0
        return lo + int(rng.integers(0, 2**bits, dtype=np.uint64))
    x = float(rng.normal() * 10.0 ** rng.integers(-12, 12))
    return float(np.float32(x)) if kind == "float32" else x


def _array(rng: np.random.Generator, kind: str, n: int) -> np.ndarray | list[str]:
    if kind == "string":
        return [_string(rng) for _ in range(n)]
    return np.array([_scalar(rng, kind) for _ in range(n)], DTYPES[kind])


def random_message(types: MessageTypes, typ: str, rng: np.random.Generator, leaves: list):
    """A random message of ``typ`` built with ``types``; its leaves (msgs_py.cdr's order) appended."""
    fields = {}
    for name, (node, desc) in STORE.fielddefs[typ][1]:
        if node == Nodetype.NAME:
            fields[name] = random_message(types, desc, rng, leaves)
        elif node == Nodetype.BASE:
            leaves.append(v := _scalar(rng, desc[0]))
            fields[name] = types.byte(v) if desc[0] == "byte" else v
        elif desc[0][0] == Nodetype.BASE:  # fixed array or sequence of primitives
            n = desc[1] if node == Nodetype.ARRAY else int(rng.integers(0, 6))
            leaves.append(v := _array(rng, desc[0][1][0], n))
            fields[name] = v
        else:  # sequence of messages
            elements, msgs = [], []
            for _ in range(rng.integers(0, 4)):
                el: list = []
                msgs.append(random_message(types, desc[0][1], rng, el))
                elements.append(tuple(el))
            leaves.append(elements)
            fields[name] = msgs
    return types(typ, **fields)


def leaves_of(msg, typ: str, out: list) -> list:
    """The leaves of a (deserialized) rclpy or rosbags message, read through the field definitions."""
    for name, (node, desc) in STORE.fielddefs[typ][1]:
        v = getattr(msg, name)
        if node == Nodetype.NAME:
            leaves_of(v, desc, out)
        elif node == Nodetype.BASE:
            out.append(v[0] if isinstance(v, bytes) else v)
        elif node == Nodetype.SEQUENCE and desc[0][0] == Nodetype.NAME:
            out.append([tuple(leaves_of(e, desc[0][1], [])) for e in v])
        else:
            out.append(np.asarray(v if not isinstance(v, bytes) else np.frombuffer(v, np.uint8)))
    return out


def same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.shape == b.shape and a.dtype.kind == b.dtype.kind and np.array_equal(a, b)
    if isinstance(a, list | tuple):
        return isinstance(b, list | tuple) and len(a) == len(b) and all(map(same, a, b))
    return type(a) is type(b) and a == b


class Backend:
    """Build, serialize and deserialize messages with rosbags or rclpy."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.types = MessageTypes.rclpy() if name == "rclpy" else MessageTypes.rosbags()
        self.codec = ObjectCodec(EPOCH.ros_stamp(), self.types)

    def serialize(self, msg, typ: str) -> bytes:
        if self.name == "rclpy":
            from rclpy.serialization import serialize_message

            return serialize_message(msg)
        return bytes(STORE.serialize_cdr(msg, typ))

    def deserialize(self, data: bytes, typ: str):
        if self.name == "rclpy":
            from rclpy.serialization import deserialize_message

            package, _, name = typ.split("/")
            return deserialize_message(data, getattr(importlib.import_module(f"{package}.msg"), name))
        return STORE.deserialize_cdr(data, typ)

    def assert_same_bytes(self, ours: bytes, theirs: bytes, typ: str, leaves) -> None:
        if self.name == "rclpy":
            # Fast-CDR's padding bytes are whatever was in its buffer, and its size counts the padding
            # an empty sequence of 8-byte values would have had: that many unused bytes at the end
            assert len(ours) <= len(theirs) <= len(ours) + 8 * _empty_wide_sequences(leaves)
            keep = ~cdr.layout(typ).padding_mask(leaves)
            ours, theirs = (
                np.frombuffer(ours, np.uint8)[keep],
                np.frombuffer(theirs, np.uint8)[: len(ours)][keep],
            )
            assert np.array_equal(ours, theirs)
        else:
            assert ours == theirs


def _empty_wide_sequences(leaves) -> int:
    """How many leaves (at any depth) are empty sequences of 8-byte values."""
    n = 0
    for v in leaves:
        if isinstance(v, np.ndarray) and v.dtype.itemsize == 8 and not v.size:
            n += 1
        elif isinstance(v, list):
            n += sum(_empty_wide_sequences(e) for e in v if isinstance(e, tuple))
    return n


BACKENDS = [pytest.param("rosbags"), pytest.param("rclpy", marks=pytest.mark.ros)]


@pytest.fixture(params=BACKENDS)
def backend(request) -> Backend:
    return Backend(request.param)


@pytest.mark.parametrize("typ", HOT)
def test_random_messages_match_the_reference_serializer(backend: Backend, typ: str) -> None:
    rng = np.random.default_rng(7)
    layout = cdr.layout(typ)
    for _ in range(150):
        leaves: list = []
        msg = random_message(backend.types, typ, rng, leaves)
        theirs = backend.serialize(msg, typ)
        ours = layout.encode(leaves)
        backend.assert_same_bytes(ours, theirs, typ, leaves)
        assert same(layout.decode(theirs), leaves)  # we read their bytes
        assert layout.encode(layout.decode(theirs)) == ours or backend.name == "rosbags"  # padding zeroed
        assert same(leaves_of(backend.deserialize(ours, typ), typ, []), leaves)  # they read ours


def test_padding_mask_marks_only_alignment_gaps() -> None:
    leaves = (1, 2, "ab", "xyz", *range(7), np.zeros(36), *range(6), np.zeros(36))
    mask = cdr.layout(cdr.ODOMETRY).padding_mask(leaves)
    # header: sec, nanosec, len 3 "ab\0" -> pad 1 at 19 (15 in the payload); child: len 4 "xyz\0" at 16..23 -> pad 0 before doubles
    assert np.flatnonzero(mask).tolist() == [19] and len(mask) == 4 + 24 + 85 * 8


# ---- the named functions, fed the Codec's messages ---------------------------------------------------------
def _cov6(rng: np.random.Generator) -> np.ndarray:
    a = rng.normal(size=(6, 6))
    return a @ a.T


def test_named_functions_match_the_codec(backend: Backend) -> None:
    rng, codec = np.random.default_rng(11), backend.codec
    for k in range(40):
        t = float(rng.uniform(0, 1e6))
        sec, ns = codec.stamp_parts(t)
        r, v, cov6 = rng.normal(size=3) * 1e7, rng.normal(size=3) * 1e3, _cov6(rng)
        child = _string(rng)
        pose_cov, twist_cov = np.zeros((6, 6)), np.zeros((6, 6))
        if k % 2:
            pose_cov[:3, :3], twist_cov[:3, :3] = cov6[:3, :3], cov6[3:, 3:]
        odom_args = (
            sec,
            ns,
            FRAME_ID,
            child,
            r,
            [0, 0, 0, 1.0],
            pose_cov.ravel(),
            v,
            [0, 0, 0],
            twist_cov.ravel(),
        )
        avg = AveragedAcceleration(t, rng.normal(size=3) * 1e-4, cov6[:3, :3] * 1e-12)
        gnc_cov = np.zeros((6, 6))
        gnc_cov[:3, :3] = avg.covariance
        counts = {
            _string(rng): int(rng.integers(0, 10 ** rng.integers(1, 10))) for _ in range(rng.integers(0, 4))
        }
        node, text = _string(rng), _string(rng)
        codec.child_frame_id = child
        cases = [
            (codec.odometry(t, r, v, cov6 if k % 2 else None), cdr.encode_odometry, odom_args),
            (codec.clock(t), cdr.encode_clock, (sec, ns)),
            (
                codec.thrust(Thrust(t, avg.accel)),
                cdr.encode_accel_stamped,
                (sec, ns, FRAME_ID, avg.accel, [0, 0, 0]),
            ),
            (
                codec.gnc_accel(avg),
                cdr.encode_accel_with_covariance_stamped,
                (sec, ns, FRAME_ID, avg.accel, [0, 0, 0], gnc_cov.ravel()),
            ),
            (
                codec.diagnostics(Diagnostic(t, node, k % 4, text, counts)),
                cdr.encode_diagnostic_array,
                (
                    sec,
                    ns,
                    FRAME_ID,
                    [cdr.DiagnosticStatus(k % 4, node, text, node, [(n, str(c)) for n, c in counts.items()])],
                ),
            ),
        ]
        for points in _clouds(rng, k):
            cases.append(
                (_cloud_message(codec, t, points), cdr.encode_pointcloud2, (sec, ns, FRAME_ID, points))
            )
        for msg, encode, args in cases:
            typ = _type_name(msg)
            ours = encode(*args)
            leaves = cdr.layout(typ).decode(ours)
            backend.assert_same_bytes(ours, backend.serialize(msg, typ), typ, leaves)


def _clouds(rng: np.random.Generator, k: int) -> list[np.ndarray]:
    clock = np.array([tuple(rng.normal(size=3))], CLOCK_DTYPE)
    prs = np.zeros(k % 13, PSEUDORANGE_DTYPE)
    for name in PSEUDORANGE_DTYPE.names:
        prs[name] = rng.uniform(0, 40, len(prs))
    state = np.zeros(1, GEONS_STATE_DTYPE)
    for name in GEONS_STATE_DTYPE.names:
        state[name] = rng.uniform(0, 1e6)
    res = np.zeros(k % 5, RESIDUAL_DTYPE)
    for name in RESIDUAL_DTYPE.names:
        res[name] = rng.uniform(0, 200, len(res))
    return [clock, prs, state, res]


def _cloud_message(codec: ObjectCodec, t: float, points: np.ndarray):
    if points.dtype == PSEUDORANGE_DTYPE:
        return codec.pseudoranges(PseudorangeSet(t, points))
    if points.dtype == GEONS_STATE_DTYPE:
        row = points[0]
        cov = np.zeros((9, 9))
        for i in range(9):
            for j in range(i, 9):
                cov[i, j] = cov[j, i] = row[f"cov_{i}_{j}"]
        state = np.array([row[n] for n in GEONS_STATE_DTYPE.names[:9]])
        return codec.geons_state(Estimate(t, state, cov, int(row["n_used"]), int(row["n_edited"])))
    if points.dtype == RESIDUAL_DTYPE:
        return codec.residuals(Residuals(t, points))
    return codec.truth_clock(TruthClock(t, np.array(points[0].tolist())))


def _type_name(msg) -> str:
    cls = type(msg)
    return getattr(cls, "__msgtype__", None) or f"{cls.__module__.split('.')[0]}/msg/{cls.__name__}"


def test_named_decoders_read_the_codec_messages(backend: Backend) -> None:
    rng, codec = np.random.default_rng(5), backend.codec
    t = 12345.678
    sec, ns = codec.stamp_parts(t)
    r, v, cov6 = rng.normal(size=3), rng.normal(size=3), _cov6(rng)
    codec.child_frame_id = "mms3"
    o = cdr.decode_odometry(backend.serialize(codec.odometry(t, r, v, cov6), cdr.ODOMETRY))
    assert (o.sec, o.nanosec, o.frame_id, o.child_frame_id) == (sec, ns, FRAME_ID, "mms3")
    assert np.array_equal(o.position, r) and np.array_equal(o.linear, v)
    assert np.array_equal(o.orientation, [0, 0, 0, 1]) and not o.angular.any()
    assert np.array_equal(o.pose_covariance.reshape(6, 6)[:3, :3], cov6[:3, :3])
    assert np.array_equal(o.twist_covariance.reshape(6, 6)[:3, :3], cov6[3:, 3:])
    assert cdr.decode_clock(backend.serialize(codec.clock(t), cdr.CLOCK)) == (sec, ns)
    assert cdr.decode_stamp(backend.serialize(codec.clock(t), cdr.CLOCK)) == (sec, ns)
    a = cdr.decode_accel_stamped(backend.serialize(codec.thrust(Thrust(t, r)), cdr.ACCEL_STAMPED))
    assert a[:3] == (sec, ns, FRAME_ID) and np.array_equal(a.linear, r) and not a.angular.any()
    avg = AveragedAcceleration(t, v, cov6[:3, :3])
    g = cdr.decode_accel_with_covariance_stamped(
        backend.serialize(codec.gnc_accel(avg), cdr.ACCEL_WITH_COVARIANCE_STAMPED)
    )
    assert np.array_equal(g.linear, v) and np.array_equal(g.covariance.reshape(6, 6)[:3, :3], cov6[:3, :3])
    diag = codec.diagnostics(Diagnostic(t, "/mms1/geons", 1, "edits", {"n_edited": 4, "n_used": 11}))
    d = cdr.decode_diagnostic_array(backend.serialize(diag, cdr.DIAGNOSTIC_ARRAY))
    values = (("n_edited", "4"), ("n_used", "11"))
    assert d == (sec, ns, FRAME_ID, [cdr.DiagnosticStatus(1, "/mms1/geons", "edits", "/mms1/geons", values)])
    for points in _clouds(rng, 7):
        for _ in range(2):  # the second time from the remembered fields section
            data = backend.serialize(_cloud_message(codec, t, points), cdr.POINTCLOUD2)
            pc = cdr.decode_pointcloud2(data)
            assert pc[:3] == (sec, ns, FRAME_ID) and pc.points.dtype == points.dtype
            assert np.array_equal(pc.points, points)
    reordered = np.dtype([("prn", "<u2"), ("pseudorange", "<f8")])
    prs = _clouds(rng, 3)[1]
    sub = cdr.decode_pointcloud2(
        backend.serialize(codec.pseudoranges(PseudorangeSet(t, prs)), cdr.POINTCLOUD2), reordered
    )
    assert sub.points.dtype == reordered and np.array_equal(sub.points["pseudorange"], prs["pseudorange"])


def test_remembered_pointcloud_fields_do_not_depend_on_where_they_start() -> None:
    rng = np.random.default_rng(2)
    for points in _clouds(rng, 3):
        for n in range(10):
            frame = "f" * n
            ours = cdr.encode_pointcloud2(1, 2, frame, points)  # fields pre-encoded once, as a Constant
            fields = [
                (name, points.dtype.fields[name][1], _code(points.dtype[name]), 1)
                for name in points.dtype.names
            ]
            step = points.dtype.itemsize
            leaves = (
                1,
                2,
                frame,
                1,
                len(points),
                fields,
                False,
                step,
                step * len(points),
                points.tobytes(),
                True,
            )
            assert ours == cdr.layout(cdr.POINTCLOUD2).encode(leaves)


def _code(dtype: np.dtype) -> int:
    return {"i1": 1, "u1": 2, "i2": 3, "u2": 4, "i4": 5, "u4": 6, "f4": 7, "f8": 8}[dtype.str[1:]]


# ---- bad input -----------------------------------------------------------------------------------------
def test_bad_input_is_named() -> None:
    z = np.zeros(36)
    with pytest.raises(ValueError, match=r"pose.covariance: 36 values required, got 35"):
        cdr.encode_odometry(1, 2, "a", "b", [0, 0, 0], [0, 0, 0, 1], z[:35], [0, 0, 0], [0, 0, 0], z)
    with pytest.raises(ValueError, match=r"clock.nanosec = -1"):
        cdr.encode_clock(1, -1)
    with pytest.raises(ValueError, match=r"header.frame_id = 3: a str is required"):
        cdr.encode_accel_stamped(1, 2, 3, [0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="9 leaves"):
        cdr.encode(cdr.ACCEL_STAMPED, (1, 2, "a"))
    short = (1, 2, "a", 1, 2, [("v", 0, 8, 1)], False, 8, 16, bytes(8), True)  # 2 points, 1 point's data
    with pytest.raises(ValueError, match="8 data bytes for 2 x 1 points of 8 bytes"):
        cdr.decode_pointcloud2(cdr.encode(cdr.POINTCLOUD2, short))
    with pytest.raises(ValueError, match="not a scalar numeric type"):
        cdr.encode_pointcloud2(1, 2, "a", np.zeros(1, [("v", "<f8", 3)]))
    data = cdr.encode_odometry(1, 2, "a", "b", [0, 0, 0], [0, 0, 0, 1], z, [0, 0, 0], [0, 0, 0], z)
    with pytest.raises(ValueError, match="truncated"):
        cdr.decode_odometry(data[:-1])
    with pytest.raises(ValueError, match="not little-endian CDR"):
        cdr.decode_odometry(b"\x00\x00" + data[2:])
