"""QoS of navloop's topics, and what they mean for other tools.

Every topic is RELIABLE + KEEP_ALL + VOLATILE: a publisher keeps each message until every matched
subscriber has acknowledged it (nothing is dropped; a slow subscriber makes the writer wait instead),
and flow control (``nodes.sim.flow``) bounds how far any node runs ahead, so the histories stay small.
VOLATILE means a late-joining tool (a Foxglove bridge, a user's node) receives messages published
after it joined, not the past: replay the bag for history.
"""

from __future__ import annotations

from nodes.bag.writer import Qos

RECORDED_QOS = Qos(reliability="reliable", durability="volatile", history="keep_all", depth=0)


def reliable_keep_all():
    """The rclpy QoSProfile of every navloop topic."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL,
        depth=1000,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.VOLATILE,
    )
