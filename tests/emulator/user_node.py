"""A user's own ROS 2 node, as the tests start it: plain rclpy, nothing of navloop imported, joined to
a run only through the variables ``navloop env`` prints.

``count TOPIC N``: subscribe (RELIABLE) and exit once N messages have arrived, printing their number.
``estimator N DELAY``: a slow stand-in for a user's estimator: it subscribes to the estimator's inputs
(/mms1/gps/pseudoranges, /mms1/gnc/accel) and, for each of the first N pseudorange sets, waits DELAY s
and publishes a one-point PointCloud2 on /mms1/geons/state (packed by hand: the PyPI wheels have no
sensor_msgs_py); then waits until the recorder has acknowledged them all and prints how many it
published.
"""

from __future__ import annotations

import struct
import sys
import time

import rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2, PointField

QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


def _count(node, topic: str, n: int) -> int:
    got = []
    node.create_subscription(PointCloud2, topic, got.append, QOS)
    print("subscribed", flush=True)
    while len(got) < n:
        rclpy.spin_once(node, timeout_sec=0.1)
    print(f"received {len(got)}", flush=True)
    return 0


def _state(stamp, xyz: tuple[float, float, float]) -> PointCloud2:
    fields = [
        PointField(name=c, offset=8 * k, datatype=PointField.FLOAT64, count=1) for k, c in enumerate("xyz")
    ]
    msg = PointCloud2(height=1, width=1, fields=fields, is_bigendian=False, point_step=24, row_step=24)
    msg.header.stamp, msg.header.frame_id = stamp, "eme2000"
    msg.data = struct.pack("<3d", *xyz)
    msg.is_dense = True
    return msg


def _estimator(node, n: int, delay: float) -> int:
    from geometry_msgs.msg import AccelWithCovarianceStamped

    inputs: list[PointCloud2] = []
    node.create_subscription(PointCloud2, "/mms1/gps/pseudoranges", inputs.append, QOS)
    node.create_subscription(AccelWithCovarianceStamped, "/mms1/gnc/accel", lambda m: None, QOS)
    pub = node.create_publisher(PointCloud2, "/mms1/geons/state", QOS)
    print("subscribed", flush=True)
    published = 0
    while published < n:
        rclpy.spin_once(node, timeout_sec=0.1)
        while inputs and published < n:
            msg = inputs.pop(0)
            time.sleep(delay)  # the user's filter at work
            pub.publish(_state(msg.header.stamp, (float(published), 0.0, 0.0)))
            published += 1
    from rclpy.duration import Duration

    acked = pub.wait_for_all_acked(Duration(seconds=60))
    print(f"published {published} acked {acked}", flush=True)
    return 0


def main(argv: list[str]) -> int:
    rclpy.init()
    node = rclpy.create_node("user_node")
    try:
        if argv[0] == "count":
            return _count(node, argv[1], int(argv[2]))
        return _estimator(node, int(argv[1]), float(argv[2]))
    finally:
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
