"""The live view's cost: one scenario run without the view, then with ``--foxglove`` and a viewer that
subscribes to every channel and reads promptly, then with one that subscribes and never reads; and what
the alternative placement would cost: a run without the view beside a separate ROS node that
subscribes to every recorded topic as the recorder does (what a viewer node would have to do).

    python tests/benchmarks/bench_view.py [SCENARIO] [--cases N ...]
    (default scenarios/phase2b_30km_mms1.yaml, 6 days; cases: none, prompt, stalled, node; all by default)

Run it inside a private network namespace (``unshare -n sh -c 'ip link set lo up; ...'``): the server
binds 127.0.0.1 only, and nothing of the run leaves the machine. Prints, per run, wall and CPU time (all
processes, and the recorder), messages the viewer received, and the bag size; then, from the first
run's bag, the CPU per message of writing it (MCAP) and of handing it to the Foxglove server with a
client subscribed: the rest of the recorder's CPU per message is what receiving it over DDS costs, which
a separate viewer node would pay once more (and every publisher with it, for one more reader).
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests" / "emulator"))

from foxglove_client import Viewer  # noqa: E402

from nodes.bag.reader import raw_messages, topic_types  # noqa: E402

DEFAULT = "scenarios/phase2b_30km_mms1.yaml"


def _port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def subscriber() -> None:
    """A ROS node subscribing to the topics on stdin's line as the recorder does, until SIGTERM; prints
    its CPU time and the messages it received."""
    import signal

    import rclpy

    from nodes.rosenv import init_rclpy
    from nodes.sim.node import SimNode, make_executor
    from nodes.sim.qos import reliable_keep_all

    init_rclpy()
    node, received, stop = rclpy.create_node("bench_subscriber"), [0], []
    for item in sys.stdin.readline().split():
        name, _, type_name = item.partition("=")
        cb = lambda data: received.__setitem__(0, received[0] + 1)  # noqa: E731
        node.create_subscription(SimNode._type(type_name), name, cb, reliable_keep_all(), raw=True)
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    executor = make_executor()
    executor.add_node(node)
    print("ready", flush=True)
    while not stop:
        executor.spin_once(timeout_sec=0.1)
    print(json.dumps({"cpu_s": time.process_time(), "received": received[0]}), flush=True)


def run(scenario: str, out: Path, viewer: str | None) -> dict:
    import os

    from nodes.launch.graph import recorded_topics
    from nodes.scenario import load_scenario

    cmd = [sys.executable, "-m", "nodes.cli", "run", str(ROOT / scenario), "--out", str(out), "--quiet"]
    port, env, node = _port(), dict(os.environ), None
    if viewer in ("prompt", "stalled"):
        cmd += ["--foxglove", f"127.0.0.1:{port}"]
    if viewer == "node":
        env["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 60)  # the run's domain, given to the extra node too
        node = subprocess.Popen([sys.executable, __file__, "--subscriber"], cwd=ROOT, env=env, text=True,
                                stdin=subprocess.PIPE, stdout=subprocess.PIPE)  # fmt: skip
        node.stdin.write(" ".join(recorded_topics(load_scenario(ROOT / scenario).names)) + "\n")
        node.stdin.flush()
        assert node.stdout.readline().strip() == "ready"
    proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
    client = None
    if viewer in ("prompt", "stalled"):
        client = Viewer("127.0.0.1", port, [], stalled=viewer == "stalled", subscribe_all=True)
    if proc.wait() != 0:
        raise SystemExit(f"{scenario}: navloop run failed, see {out}/logs")
    summary = json.loads((out / "run.json").read_text())
    received = None
    if client is not None:
        client.closed.wait(30)
        client.close()
        received = sum(len(m) for m in client.messages.values())
    if node is not None:
        node.terminate()
        extra = json.loads(node.communicate(timeout=60)[0].strip().splitlines()[-1])
        summary["cpu_s"]["bench_subscriber"] = extra["cpu_s"]
        received = extra["received"]
    size = sum(f.stat().st_size for f in out.glob("*.mcap"))
    return {**summary, "received": received, "bag_mb": size / 1e6}


def per_message_costs(bag: Path) -> tuple[float, float, int]:
    """(CPU µs per message to write it into an MCAP bag, to log it to a Foxglove server a client
    subscribes to everything on, messages)."""
    from nodes.bag.writer import BagWriter
    from nodes.roles.view.server import LiveView
    from nodes.sim.qos import RECORDED_QOS

    types = topic_types(bag)
    messages = [(t, s, bytes(d)) for t, _, s, d in raw_messages(bag)]
    with tempfile.TemporaryDirectory() as tmp:
        writer = BagWriter(Path(tmp) / "copy")
        for name, typ in types.items():
            writer.add_topic(name, typ, RECORDED_QOS)
        t0 = time.process_time()
        for topic, stamp, data in messages:
            writer.write(topic, stamp, data)
        writer.close()
        write = time.process_time() - t0
    port = _port()
    live = LiveView("127.0.0.1", port, types)
    client = Viewer("127.0.0.1", port, [], subscribe_all=True)
    while not live.subscribed.wait(0.1):
        pass
    t0 = time.process_time()
    for topic, stamp, data in messages:
        live.log(topic, stamp, data)
    log = time.process_time() - t0
    client.close()
    live.close()
    return 1e6 * write / len(messages), 1e6 * log / len(messages), len(messages)


def main(scenario: str, cases: list[str]) -> None:
    with open("/proc/loadavg") as f:
        print(f"== {scenario}; load average before: {f.read().split()[:3]}")
    with tempfile.TemporaryDirectory() as tmp:
        runs = {}
        chosen = (
            ("no view", None),
            ("viewer connected", "prompt"),
            ("viewer stalled", "stalled"),
            ("subscriber node", "node"),
        )
        for label, viewer in [c for c in chosen if (c[1] or "none") in cases]:
            r = runs[label] = run(scenario, Path(tmp) / label.replace(" ", "_"), viewer)
            cpu = sum(r["cpu_s"].values())
            rec = r["cpu_s"].get("/navloop/recorder", 0.0)
            got = "" if r["received"] is None else f", viewer received {r['received']}"
            if viewer == "node":
                got += f" (its CPU {r['cpu_s']['bench_subscriber']:.1f} s)"
            print(
                f"{label:>16}: wall {r['wall_s']:6.1f} s, CPU {cpu:6.1f} s (recorder {rec:5.1f} s), "
                f"{r['messages_recorded']} messages recorded{got}, bag {r['bag_mb']:.0f} MB"
            )
        base = runs.get("no view")
        if base is None:
            return
        write_us, log_us, n = per_message_costs(Path(tmp) / "no_view")
        rec_us = 1e6 * base["cpu_s"]["/navloop/recorder"] / base["messages_recorded"]
        print(
            f"per message (of {n}): recorder {rec_us:.0f} µs CPU, of which MCAP writing {write_us:.0f} µs; "
            f"logging to the Foxglove server (a client subscribed to all) {log_us:.1f} µs"
        )
        with open("/proc/loadavg") as f:
            print(f"load average after: {f.read().split()[:3]}")


if __name__ == "__main__":
    if sys.argv[1:] == ["--subscriber"]:
        subscriber()
    else:
        import argparse

        parser = argparse.ArgumentParser()
        parser.add_argument("scenario", nargs="?", default=DEFAULT)
        parser.add_argument("--cases", nargs="+", default=["none", "prompt", "stalled", "node"])
        args = parser.parse_args()
        main(args.scenario, args.cases)
