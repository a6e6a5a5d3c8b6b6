"""A user's own estimator in place of navloop's GEONS filter: a worked example of an external node.

It is a snapshot GPS point solution, the simplest estimator there is: for every pseudorange set with
four or more SVs, Gauss-Newton least squares for the receiver position (EME2000, m) and clock bias
(c * bias, m), weighted by the sigma the receiver assigns; velocity and clock drift are differenced
between consecutive fixes. It is here to show the plumbing, not to navigate at 25 Re (where fewer than
four SVs are in view most of the time and a filter such as GEONS is needed).

Plumbing, all through ``msgs_py`` (``msgs_py/README.md``): raw subscriptions deliver the messages' CDR
bytes, ``Codec.from_pseudoranges`` turns them into a ``PseudorangeSet`` record, ``Codec.geons_state``
turns an ``Estimate`` record into the bytes of a ``geons/state`` PointCloud2, and ``publish`` sends
bytes as they are. Model time is GPS seconds since the scenario epoch, which the codec is built from.

Run (inside a private network namespace, see the README's "Network safety")::

    navloop run tests/emulator/short_mms1.yaml --external geons --domain 150 &
    eval "$(navloop env --domain 150)"
    python examples/point_solution_estimator.py --epoch 2017-05-15T00:00:00

It ends by itself once no input has arrived for ``--idle-s`` wall seconds after the first (or on
Ctrl-C), after the recorder has acknowledged every estimate, and prints what it did.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import rclpy
from geometry_msgs.msg import AccelWithCovarianceStamped
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from msgs_py.codec import Codec
from msgs_py.records import N_STATE, Estimate, PseudorangeSet

C = 299_792_458.0  # m/s
MU_EARTH = 3.986004415e14  # m^3/s^2, for the velocity's uncertainty (gravity over a fix interval)
QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)  # none dropped


def point_solution(pset: PseudorangeSet, iterations: int = 20) -> tuple[np.ndarray, np.ndarray] | None:
    """(position and c*bias (4,), their covariance (4, 4)), or None without a fix (fewer than four SVs,
    a singular geometry, no convergence). Pseudorange = |r_sv - r| + c*bias + noise, r_sv the SV position
    the receiver reports."""
    p = pset.points
    if len(p) < 4:
        return None
    sv = np.column_stack([p["x"], p["y"], p["z"]])
    rho, w = p["pseudorange"], 1.0 / np.asarray(p["sigma"], float) ** 2
    x = np.zeros(4)  # the centre of the Earth: Gauss-Newton converges from there for any orbit in view
    for _ in range(iterations):
        los = x[:3] - sv
        ranges = np.linalg.norm(los, axis=1)
        h = np.column_stack([los / ranges[:, None], np.ones(len(p))])
        normal = h.T @ (w[:, None] * h)
        try:
            dx = np.linalg.solve(normal, h.T @ (w * (rho - ranges - x[3])))
        except np.linalg.LinAlgError:
            return None
        x += dx
        if np.linalg.norm(dx) < 1e-4:
            return x, np.linalg.inv(normal)
    return None


class PointSolutionEstimator:
    """Fixes in, ``Estimate`` records out (pure: no ROS), in the state order of ``msgs_py.records``."""

    def __init__(self) -> None:
        self.previous: tuple[float, np.ndarray, np.ndarray] | None = None  # t, fix, covariance

    def estimate(self, pset: PseudorangeSet) -> Estimate | None:
        solved = point_solution(pset)
        if solved is None:
            return None
        fix, cov = solved
        t = pset.t_tag - fix[3] / C  # the true receive time: the tag is the receiver clock's reading
        state, p = np.zeros(N_STATE), np.zeros((N_STATE, N_STATE))
        state[:3], state[6] = fix[:3], fix[3] / C
        p[:3, :3], p[6, 6] = cov[:3, :3], cov[3, 3] / C**2
        p[:3, 6] = p[6, :3] = cov[:3, 3] / C
        if self.previous is not None:
            t0, fix0, cov0 = self.previous
            dt = t - t0
            gravity = MU_EARTH / float(fix[:3] @ fix[:3])  # what differencing misses: ~ g dt / 2
            state[3:6] = (fix[:3] - fix0[:3]) / dt
            state[7] = (fix[3] - fix0[3]) / (C * dt)
            p[3:6, 3:6] = (cov[:3, :3] + cov0[:3, :3]) / dt**2 + np.eye(3) * (gravity * dt / 2) ** 2
            p[7, 7] = (cov[3, 3] + cov0[3, 3]) / (C * dt) ** 2
        else:
            p[3:6, 3:6], p[7, 7] = np.eye(3) * 1e8, 1e-12  # no velocity yet: (10 km/s)^2, (1e-6 s/s)^2
        p[8, 8] = 1e-30  # the drift rate is not estimated
        self.previous = (t, fix, cov)
        return Estimate(t, state, p, len(pset.points), 0)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--epoch", required=True, help="the scenario's epoch, as its file writes it (GPS)")
    parser.add_argument("--spacecraft", default="mms1")
    parser.add_argument("--idle-s", type=float, default=10.0, help="end after this long without input")
    args = parser.parse_args(argv)
    codec = Codec.at_epoch(args.epoch)
    estimator = PointSolutionEstimator()
    rclpy.init()
    node = rclpy.create_node("point_solution_estimator", namespace=f"/{args.spacecraft}")
    state_pub = node.create_publisher(PointCloud2, "geons/state", QOS)
    counts = {"inputs": 0, "estimates": 0, "no_fix": 0}
    last_input = [0.0]

    def on_pseudoranges(data: bytes) -> None:
        counts["inputs"] += 1
        last_input[0] = time.monotonic()
        est = estimator.estimate(codec.from_pseudoranges(data))
        if est is None:
            counts["no_fix"] += 1
            return
        state_pub.publish(codec.geons_state(est))  # bytes: published as they are
        counts["estimates"] += 1

    node.create_subscription(PointCloud2, "gps/pseudoranges", on_pseudoranges, QOS, raw=True)
    # subscribed so that the run starts (it waits for every input of the estimator); a snapshot fix
    # needs no accelerations
    node.create_subscription(AccelWithCovarianceStamped, "gnc/accel", lambda data: None, QOS, raw=True)
    print(f"subscribed; publishing /{args.spacecraft}/geons/state", flush=True)
    try:
        while not last_input[0] or time.monotonic() - last_input[0] < args.idle_s:
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    acked = state_pub.wait_for_all_acked(Duration(seconds=30))
    print(
        f"{counts['inputs']} pseudorange sets, {counts['estimates']} estimates published "
        f"({'all acknowledged' if acked else 'NOT all acknowledged'}), {counts['no_fix']} without a fix (fewer than 4 SVs, or no convergence)",
        flush=True,
    )
    node.destroy_node()
    rclpy.try_shutdown()
    return 0 if acked else 1


if __name__ == "__main__":
    raise SystemExit(main())
