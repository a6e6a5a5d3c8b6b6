"""Two-process loopback publish/subscribe self-test.

The parent publishes numbered pings; an echo child (``python -m nodes.doctor.selftest --echo``)
returns each one on a second topic. Round-trip times are measured in the parent only, so clock
differences between processes do not enter.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass

from nodes.rosenv import child_env, create_node, init_rclpy

PING, PONG = "navloop_doctor/ping", "navloop_doctor/pong"


@dataclass
class SelfTestResult:
    ok: bool
    reason: str = ""
    round_trips_ms: tuple[float, ...] = ()
    discovery_s: float = float("nan")
    sockets: tuple[str, ...] = ()  # IPv4/IPv6 sockets the two processes held during the exchange

    @property
    def median_ms(self) -> float:
        return statistics.median(self.round_trips_ms) if self.round_trips_ms else float("nan")


def _reliable_qos():
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)


def _echo(namespace: str) -> int:
    """Child side: return every ping on the pong topic until killed."""
    import rclpy
    from std_msgs.msg import Header

    init_rclpy()
    node = create_node("navloop_doctor_echo", namespace=namespace)
    pub = node.create_publisher(Header, PONG, _reliable_qos())
    node.create_subscription(Header, PING, pub.publish, _reliable_qos())
    with contextlib.suppress(Exception):  # ended by a signal: nothing to report
        rclpy.spin(node)
    return 0


def run_selftest(
    n_pings: int = 50, timeout_s: float = 15.0, env: dict[str, str] | None = None
) -> SelfTestResult:
    """Start an echo process, exchange ``n_pings`` messages with it, and time each round trip."""
    import rclpy
    from std_msgs.msg import Header

    namespace = f"/navloop_doctor_{os.getpid()}"
    child = subprocess.Popen(
        [sys.executable, "-m", "nodes.doctor.selftest", "--echo", namespace],
        env=child_env(base=env),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    context = rclpy.Context()
    init_rclpy(context=context)
    node = create_node("navloop_doctor", namespace=namespace, context=context)
    executor = rclpy.executors.SingleThreadedExecutor(context=context)
    executor.add_node(node)
    received: dict[int, float] = {}
    node.create_subscription(
        Header, PONG, lambda m: received.setdefault(int(m.frame_id), time.perf_counter()), _reliable_qos()
    )
    pub = node.create_publisher(Header, PING, _reliable_qos())
    try:
        result = _exchange(node, executor, pub, received, child, n_pings, timeout_s)
        from nodes.doctor.procnet import inet_sockets

        result.sockets = tuple(
            f"{who} {sock}"
            for who, pid in (("doctor", os.getpid()), ("echo", child.pid))
            for sock in inet_sockets(pid)
        )
        return result
    finally:
        child.terminate()
        try:
            child.wait(timeout=5)
        except subprocess.TimeoutExpired:
            child.kill()
        node.destroy_node()
        rclpy.shutdown(context=context)


def _exchange(node, executor, pub, received, child, n_pings, timeout_s) -> SelfTestResult:
    from std_msgs.msg import Header

    start = time.perf_counter()
    deadline = start + timeout_s
    # Wait until the echo's subscription and publisher are matched with ours.
    while pub.get_subscription_count() == 0 or node.count_publishers(PONG) == 0:
        if child.poll() is not None:
            err = child.stderr.read().decode(errors="replace").strip().splitlines()
            return SelfTestResult(
                False, f"echo process exited with {child.returncode}: {err[-1] if err else ''}"
            )
        if time.perf_counter() > deadline:
            return SelfTestResult(False, f"no discovery of the echo process within {timeout_s:.0f} s")
        executor.spin_once(timeout_sec=0.01)
    discovery_s = time.perf_counter() - start
    executor.spin_once(timeout_sec=0.2)  # let the matched subscriber settle its reader state
    sent: dict[int, float] = {}
    for seq in range(n_pings):
        msg = Header(frame_id=str(seq))
        sent[seq] = time.perf_counter()
        pub.publish(msg)
        while seq not in received and time.perf_counter() < deadline:
            executor.spin_once(timeout_sec=0.05)
        if seq not in received:
            return SelfTestResult(
                False, f"ping {seq} got no reply within {timeout_s:.0f} s", discovery_s=discovery_s
            )
    rtts = tuple((received[s] - sent[s]) * 1e3 for s in range(n_pings))
    return SelfTestResult(True, round_trips_ms=rtts, discovery_s=discovery_s)


def main() -> int:
    parser = argparse.ArgumentParser(description="navloop doctor self-test")
    parser.add_argument("--echo", metavar="NAMESPACE", help="run as the echo child in NAMESPACE")
    parser.add_argument("--pings", type=int, default=50)
    args = parser.parse_args()
    if args.echo:
        return _echo(args.echo)
    result = run_selftest(args.pings)
    print(
        f"ok={result.ok} median_rtt_ms={result.median_ms:.3f} inet_sockets={len(result.sockets)} reason={result.reason}"
    )
    return 0 if result.ok else 1


if __name__ == "__main__":
    sys.exit(main())
