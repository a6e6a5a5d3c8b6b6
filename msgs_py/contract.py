"""The topic contract: names, types and QoS of every topic navloop publishes.

All inertial vectors EME2000, SI units, ``header.frame_id = "eme2000"``; stamps are GPS time written
as seconds since 1970-01-01 on the GPS scale (GPS seconds since 1980-01-06 + 315 964 800).
"""

from __future__ import annotations

from dataclasses import dataclass

FRAME_ID = "eme2000"


@dataclass(frozen=True)
class Topic:
    name: str  # relative to the spacecraft namespace, or absolute ("/clock", "/navloop/...")
    type: str
    content: str


CLOCK = Topic("/clock", "rosgraph_msgs/msg/Clock", "simulated time")
# Flow control: every node publishes the time through which its outputs are complete and how many
# messages it has published per topic (see nodes.sim.flow).
PROGRESS = Topic(
    "<node>/progress",
    "diagnostic_msgs/msg/DiagnosticArray",
    "stamp = watermark; status[0].name = node, values = published count per topic (and _done)",
)


def progress_topic(node_name: str) -> str:
    """Each node's progress records go on ``<node>/progress`` (e.g. ``/mms1/geons/progress``), so
    that only its consumers, the clock driver and the recorder receive them."""
    return f"{node_name}/progress"


TRUTH_ODOM = Topic("truth/odom", "nav_msgs/msg/Odometry", "true position/velocity at the truth output step")
TRUTH_CLOCK = Topic(
    "truth/clock", "sensor_msgs/msg/PointCloud2", "true receiver clock: bias, drift, drift_rate"
)
TRUTH_THRUST = Topic(
    "truth/thrust",
    "geometry_msgs/msg/AccelStamped",
    "true thrust acceleration, mean over the truth step ending at the stamp",
)
PSEUDORANGES = Topic("gps/pseudoranges", "sensor_msgs/msg/PointCloud2", "one point per tracked SV every 30 s")
GNC_ACCEL = Topic(
    "gnc/accel", "geometry_msgs/msg/AccelWithCovarianceStamped", "10-s averaged measured acceleration"
)
GEONS_STATE = Topic(
    "geons/state", "sensor_msgs/msg/PointCloud2", "estimate: state, full covariance, n_used, n_edited"
)
GEONS_ODOM = Topic("geons/odom", "nav_msgs/msg/Odometry", "the estimate for ROS tools")
GEONS_RESIDUALS = Topic(
    "geons/residuals", "sensor_msgs/msg/PointCloud2", "per measurement: prn, prefit, postfit, edited"
)
DIAGNOSTICS = Topic("diagnostics", "diagnostic_msgs/msg/DiagnosticArray", "node health")

SPACECRAFT_TOPICS = (
    TRUTH_ODOM,
    TRUTH_CLOCK,
    TRUTH_THRUST,
    PSEUDORANGES,
    GNC_ACCEL,
    GEONS_STATE,
    GEONS_ODOM,
    GEONS_RESIDUALS,
    DIAGNOSTICS,
)


def topic_name(spacecraft: str, topic: Topic) -> str:
    """Full name of a topic for a spacecraft (``/mms1/truth/odom``); absolute topics stay as they are."""
    return topic.name if topic.name.startswith("/") else f"/{spacecraft}/{topic.name}"


def split_topic(full_name: str) -> tuple[str | None, str]:
    """(``"mms1"``, ``"truth/odom"``) from ``/mms1/truth/odom``; (None, name) for a global topic."""
    parts = full_name.strip("/").split("/", 1)
    if len(parts) == 2 and any(t.name == parts[1] for t in SPACECRAFT_TOPICS):
        return parts[0], parts[1]
    return None, full_name


# The spacecraft roles (one node each per spacecraft) and the run-wide nodes
ROLES = ("truth_world", "navigator", "gnc_averager", "geons")
# role -> topics it publishes / subscribes to, relative to its spacecraft namespace
PUBLISHES = {
    "truth_world": ("truth/odom", "truth/clock", "truth/thrust"),
    "navigator": ("gps/pseudoranges",),
    "gnc_averager": ("gnc/accel",),
    "geons": ("geons/state", "geons/odom", "geons/residuals"),
}
SUBSCRIBES = {
    "truth_world": (),
    "navigator": ("truth/odom", "truth/clock"),
    "gnc_averager": ("truth/thrust", "truth/odom"),
    "geons": ("gnc/accel", "gps/pseudoranges"),
}
SIM_CLOCK = "/navloop/sim_clock"
RECORDER = "/navloop/recorder"


def producer_of(topic: str) -> str:
    """The node that publishes a contract topic in a live run (``/mms1/gps/pseudoranges`` -> ``/mms1/navigator``)."""
    if topic == CLOCK.name:
        return SIM_CLOCK
    sc, _, rel = topic.strip("/").partition("/")
    for role, topics in PUBLISHES.items():
        if rel in topics:
            return f"/{sc}/{role}"
    raise KeyError(f"{topic}: not a topic a navloop node publishes")
