"""The live view's topics, records and messages: the 3D scene of the formation and the plot series.

These topics are derived from the contract's topics (``nodes.roles.view``) and written by the recorder
beside them; no node consumes them, so they are not rows of the contract.

- :class:`Scene` -> ``visualization_msgs/MarkerArray`` on ``/navloop/view/scene``, in the frame
  ``eme2000_km``: EME2000 axes and origin, in kilometres, a unit in which a renderer's default camera,
  grid and clipping ranges suit a 25-Re orbit. Precision does not come from the unit (float32 is as
  coarse in km as in m: ~10 m at 25 Re) but from the marker poses, which a renderer keeps in double
  precision: each spacecraft's ellipsoid and SV lines are placed by their pose, their vertices relative
  to it. The array opens with a DELETEALL, so every message is the whole scene at its stamp: a viewer
  that joins late, or seeks in a bag, shows it complete.
- :class:`Series` -> ``sensor_msgs/JointState``: common_interfaces' stamped vector of named float64
  values (``name[i]`` says what ``position[i]`` holds; velocity and effort stay empty), for the scalar
  series the plots need that no recorded message holds as a plain field (a PointCloud2's points are not
  plottable by path). ``header.frame_id`` names the spacecraft or the pair.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from msgs_py import cdr
from msgs_py.codec import Codec

MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
JOINT_STATE = "sensor_msgs/msg/JointState"
SCENE_FRAME = "eme2000_km"

SCENE_TOPIC = "/navloop/view/scene"
ERRORS = "view/errors"  # per spacecraft, at each estimate: ERROR_NAMES
STATUS = "view/status"  # per spacecraft, with each scene: STATUS_NAMES
ERROR_NAMES = (
    "position_error_m",  # |estimated - true position|
    "position_3sigma_m",  # 3 sqrt(trace of the position covariance): the formal 3-sigma of that RSS
    "clock_bias_error_m",  # c (estimated - true bias)
    "clock_bias_3sigma_m",
    "n_used",
    "n_edited",
)
STATUS_NAMES = ("radius_re", "svs_tracked")
PAIR_NAMES = ("relative_error_m", "threshold_m", "separation_km")


def errors_topic(spacecraft: str) -> str:
    return f"/{spacecraft}/{ERRORS}"


def status_topic(spacecraft: str) -> str:
    return f"/{spacecraft}/{STATUS}"


def pair_topic(a: str, b: str) -> str:
    """``/navloop/view/relative/mms1_mms2``: the relative position error of a pair, at their estimates."""
    return f"/navloop/view/relative/{a}_{b}"


def view_topics(spacecraft: Sequence[str]) -> dict[str, str]:
    """Every view topic of a run and its message type, in the order a bag lists them."""
    topics = {SCENE_TOPIC: MARKER_ARRAY}
    for sc in spacecraft:
        topics |= {errors_topic(sc): JOINT_STATE, status_topic(sc): JOINT_STATE}
    for i, a in enumerate(spacecraft):
        topics |= {pair_topic(a, b): JOINT_STATE for b in spacecraft[i + 1 :]}
    return topics


# visualization_msgs/Marker types and actions
SPHERE, LINE_STRIP, LINE_LIST, SPHERE_LIST, TEXT_VIEW_FACING = 2, 4, 5, 7, 9
ADD, DELETEALL = 0, 3

Rgba = tuple[float, float, float, float]


@dataclass(frozen=True)
class Shape:
    """One marker, in km in ``SCENE_FRAME``: ``position``/``orientation`` its pose; ``scale`` the full size
    (diameters of a sphere along its axes, width of a line, height of a text); ``points`` (n, 3) km
    relative to the pose, for lines and sphere lists."""

    ns: str
    id: int
    kind: int
    color: Rgba
    scale: tuple[float, float, float]
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)  # x, y, z, w
    points: np.ndarray | None = None
    text: str = ""


@dataclass(frozen=True)
class Scene:
    t: float  # model s
    shapes: tuple[Shape, ...]


@dataclass(frozen=True)
class Series:
    t: float  # model s
    frame_id: str  # the spacecraft or pair the values belong to
    names: tuple[str, ...]
    values: np.ndarray  # float64, one per name


_FOREVER = (0, 0)  # a marker lifetime of 0: until the next DELETEALL
_DELETE_ALL = Shape("", 0, 0, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def _marker_leaves(stamp: tuple[int, int], shape: Shape, action: int = ADD) -> tuple:
    points = () if shape.points is None else tuple(map(tuple, np.asarray(shape.points, float).tolist()))
    return (
        *stamp, SCENE_FRAME, shape.ns, shape.id, shape.kind, action,
        *map(float, shape.position), *map(float, shape.orientation), *map(float, shape.scale),
        *map(float, shape.color), *_FOREVER, False,
        points, (),  # points, per-point colours (none: the marker's colour)
        "", 0, 0, "", "", b"", (), shape.text, "", "", b"", False,  # texture, uv, text, mesh
    )  # fmt: skip


def encode_scene(codec: Codec, scene: Scene) -> bytes:
    stamp = codec.stamp_parts(scene.t)
    markers = [_marker_leaves(stamp, _DELETE_ALL, DELETEALL)]
    markers += [_marker_leaves(stamp, s) for s in scene.shapes]
    return cdr.encode(MARKER_ARRAY, (markers,))


def decode_scene(data: bytes) -> list[dict]:
    """The markers as dicts keyed by field path (``"pose.position.x"``), for tests and tools."""
    names = cdr.layout(MARKER_ARRAY).items[0].element.names
    (markers,) = cdr.decode(MARKER_ARRAY, data)
    return [dict(zip(names, m, strict=True)) for m in markers]


def encode_series(codec: Codec, s: Series) -> bytes:
    values = np.asarray(s.values, float)
    return cdr.encode(JOINT_STATE, (*codec.stamp_parts(s.t), s.frame_id, tuple(s.names), values, (), ()))


def decode_series(codec: Codec, data: bytes) -> Series:
    sec, ns, frame_id, names, values, _, _ = cdr.decode(JOINT_STATE, data)
    return Series(codec.time_of_parts(sec, ns), frame_id, tuple(names), values)
