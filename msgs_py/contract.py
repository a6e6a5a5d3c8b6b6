"""The topic contract as data: one row per topic, and everything else derived from the rows.

A row gives the topic's name (relative to the spacecraft namespace, or absolute), its message type,
the role that publishes it, the roles that consume it (``ANALYSIS``: ``navloop analyze`` reads it from
bags), its rank in the processing order at equal stamps, and the pair of ``msgs_py.codec.Codec``
methods that map its record (``msgs_py.records``). The launcher's node graph, each node's inputs and
outputs, the batch runner's event order, the recorder's topic list and the analysis reader all read
this table, so adding a topic is one row here plus its two codec methods.

All inertial vectors EME2000, SI units, ``header.frame_id = "eme2000"``; stamps are GPS time written
as seconds since 1970-01-01 on the GPS scale (GPS seconds since 1980-01-06 + 315 964 800).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from msgs_py.codec import Codec

ANALYSIS = "analysis"  # a consumer that is not a node: the analysis of recorded bags
EVERY_NODE = "*"  # the producer of a topic every spacecraft node publishes
RUN_NAMESPACE = "/navloop"  # the run-wide nodes: /navloop/sim_clock, /navloop/recorder, ...
SIM_CLOCK = f"{RUN_NAMESPACE}/sim_clock"
RECORDER = f"{RUN_NAMESPACE}/recorder"


@dataclass(frozen=True)
class Topic:
    name: str  # relative to the spacecraft namespace, or absolute ("/clock")
    type: str
    producer: str  # role
    consumers: tuple[str, ...]  # roles subscribing to it in a run, and ANALYSIS
    order: int  # a node with several inputs processes equal stamps in ascending order
    encode: Callable[[Codec, Any], bytes]
    decode: Callable[[Codec, bytes], Any]
    content: str
    recorded: bool = True

    @property
    def per_spacecraft(self) -> bool:
        return not self.name.startswith("/")


CLOCK = Topic(
    "/clock", "rosgraph_msgs/msg/Clock", "sim_clock", ("truth_world",), 0, Codec.clock, Codec.from_clock,
    "simulated time",
)  # fmt: skip
TRUTH_ODOM = Topic(
    "truth/odom", "nav_msgs/msg/Odometry", "truth_world", ("navigator", "gnc_averager", ANALYSIS), 2,
    Codec.truth_odom, Codec.from_odometry, "true position/velocity at the truth output step",
)  # fmt: skip
TRUTH_CLOCK = Topic(
    "truth/clock", "sensor_msgs/msg/PointCloud2", "truth_world", ("navigator", ANALYSIS), 3,
    Codec.truth_clock, Codec.from_truth_clock, "true receiver clock: bias, drift, drift_rate",
)  # fmt: skip
TRUTH_THRUST = Topic(
    "truth/thrust", "geometry_msgs/msg/AccelStamped", "truth_world", ("gnc_averager", ANALYSIS), 1,
    Codec.thrust, Codec.from_thrust, "true thrust acceleration, mean over the truth step ending at the stamp",
)  # fmt: skip
PSEUDORANGES = Topic(
    "gps/pseudoranges", "sensor_msgs/msg/PointCloud2", "navigator", ("geons", ANALYSIS), 5,
    Codec.pseudoranges, Codec.from_pseudoranges, "one point per tracked SV every 30 s",
)  # fmt: skip
GNC_ACCEL = Topic(
    "gnc/accel", "geometry_msgs/msg/AccelWithCovarianceStamped", "gnc_averager", ("geons", ANALYSIS), 4,
    Codec.gnc_accel, Codec.from_gnc_accel, "10-s averaged measured acceleration",
)  # fmt: skip
GEONS_STATE = Topic(
    "geons/state", "sensor_msgs/msg/PointCloud2", "geons", (ANALYSIS,), 6,
    Codec.geons_state, Codec.from_geons_state, "estimate: state, full covariance, n_used, n_edited",
)  # fmt: skip
GEONS_ODOM = Topic(
    "geons/odom", "nav_msgs/msg/Odometry", "geons", (), 7,
    Codec.geons_odom, Codec.from_odometry, "the estimate for ROS tools",
)  # fmt: skip
GEONS_RESIDUALS = Topic(
    "geons/residuals", "sensor_msgs/msg/PointCloud2", "geons", (ANALYSIS,), 8,
    Codec.residuals, Codec.from_residuals, "per measurement: prn, prefit, postfit, edited",
)  # fmt: skip
DIAGNOSTICS = Topic(
    "diagnostics", "diagnostic_msgs/msg/DiagnosticArray", EVERY_NODE, (), 9,
    Codec.diagnostics, Codec.from_diagnostics, "node health",
)  # fmt: skip
# Flow control: every node publishes the time through which its outputs are complete and how many
# messages it has published per topic (see nodes.sim.flow), on a topic of its own.
PROGRESS = Topic(
    "<node>/progress", "diagnostic_msgs/msg/DiagnosticArray", EVERY_NODE, (), 10,
    Codec.progress, Codec.from_progress,
    "stamp = watermark; status[0].name = node, values = published count per topic (and _done)", False,
)  # fmt: skip

# The table: in the order the recorder lists the topics (its bags' metadata order).
TOPICS: tuple[Topic, ...] = (
    CLOCK,
    TRUTH_ODOM,
    TRUTH_CLOCK,
    TRUTH_THRUST,
    PSEUDORANGES,
    GNC_ACCEL,
    GEONS_STATE,
    GEONS_ODOM,
    GEONS_RESIDUALS,
    DIAGNOSTICS,
    PROGRESS,
)


# ---- derived from the table ------------------------------------------------------------------------
def topic(name: str) -> Topic:
    """The row of a topic by its contract name (``"gps/pseudoranges"``, ``"/clock"``)."""
    for row in TOPICS:
        if row.name == name:
            return row
    raise KeyError(f"{name}: not a topic of the contract")


def spacecraft_topics() -> tuple[Topic, ...]:
    """The recorded topics of each spacecraft namespace, in table order."""
    return tuple(t for t in TOPICS if t.per_spacecraft and t.recorded)


def spacecraft_roles() -> tuple[str, ...]:
    """The roles with one node per spacecraft, in the order their first topic appears in the table."""
    roles = [t.producer for t in TOPICS if t.per_spacecraft and t.producer != EVERY_NODE]
    return tuple(dict.fromkeys(roles))


def outputs_of(role: str) -> tuple[Topic, ...]:
    """What a node of ``role`` publishes (every spacecraft node also publishes diagnostics)."""
    every = role in spacecraft_roles()
    return tuple(t for t in TOPICS if t.producer == role or (every and t is DIAGNOSTICS))


def inputs_of(role: str) -> tuple[Topic, ...]:
    """What a node of ``role`` subscribes to, in the processing order at equal stamps."""
    return tuple(sorted((t for t in TOPICS if role in t.consumers), key=lambda t: t.order))


def node_name(role: str, spacecraft: str | None) -> str:
    """A node's full name: ``/mms1/navigator``, or ``/navloop/sim_clock`` for a run-wide role."""
    return f"/{spacecraft}/{role}" if spacecraft else f"{RUN_NAMESPACE}/{role}"


def topic_name(spacecraft: str, topic: Topic) -> str:
    """Full name of a topic for a spacecraft (``/mms1/truth/odom``); absolute topics stay as they are."""
    return topic.name if not topic.per_spacecraft else f"/{spacecraft}/{topic.name}"


def split_topic(full_name: str) -> tuple[str | None, str]:
    """(``"mms1"``, ``"truth/odom"``) from ``/mms1/truth/odom``; (None, name) for a global topic."""
    parts = full_name.strip("/").split("/", 1)
    if len(parts) == 2 and any(t.per_spacecraft and t.name == parts[1] for t in TOPICS):
        return parts[0], parts[1]
    return None, full_name


def producer_of(full_name: str) -> str:
    """The node that publishes a contract topic in a live run (``/mms1/gps/pseudoranges`` -> ``/mms1/navigator``)."""
    sc, rel = split_topic(full_name)
    row = next((t for t in TOPICS if t.name == rel and t.producer != EVERY_NODE), None)
    if row is None:
        raise KeyError(f"{full_name}: not a topic a navloop node publishes")
    return node_name(row.producer, sc)


def progress_topic(node_name: str) -> str:
    """Each node's progress records go on ``<node>/progress`` (e.g. ``/mms1/geons/progress``), so
    that only its consumers, the clock driver and the recorder receive them."""
    return f"{node_name}/progress"
