"""``navloop run --foxglove``: a real WebSocket client sees what the bag holds, and the view observes only.

One run serves a prompt viewer (three topics) and a stalled one (subscribed, a tiny receive buffer,
never read: the run must neither wait for it nor change); another run serves nobody. The prompt viewer's messages, decoded with the schema text the
server advertised, are the bag's; both bags are identical, and their contract topics are those of a run
without the view; the recorded scene is what the view model makes from the bag's own records (what a
replay serves); nothing listens beyond loopback.
"""

from __future__ import annotations

import math
import socket
import time
from pathlib import Path

import numpy as np
import pytest
from emulator_helpers import SCENARIO, STALL_S, messages_by_topic, start_navloop, wait_until
from foxglove_client import Viewer

from msgs_py.codec import Codec
from msgs_py.contract import CLOCK
from msgs_py.view import SCENE_TOPIC, decode_scene, view_topics
from nodes.bag.reader import custom_data, raw_messages
from nodes.scenario import load_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]
WATCHED = ["/mms1/gps/pseudoranges", "/mms1/geons/state", SCENE_TOPIC]
INTERVAL = "60"


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _listeners() -> set[tuple[str, int]]:
    """(address, port) of every listening TCP socket of this network namespace."""
    out = set()
    for path, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        for line in Path(path).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            if state == "0A":
                addr, port = local.split(":")
                raw = bytes.fromhex(addr)
                raw = b"".join(raw[i : i + 4][::-1] for i in range(0, len(raw), 4))  # per-word byte order
                out.add(
                    (socket.inet_ntop(socket.AF_INET if width == 8 else socket.AF_INET6, raw), int(port, 16))
                )
    return out


def _run(out: Path, port: int):
    args = ("--foxglove", f"127.0.0.1:{port}", "--view-interval", INTERVAL)
    return start_navloop("run", str(SCENARIO), "--out", str(out), *args)


def _alive(watched):
    return lambda: watched.proc.poll() is None and not watched.stalled(STALL_S)


def _small_buffer_socket(port: int) -> socket.socket:
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 2048)
    s.connect(("127.0.0.1", port))
    return s


@pytest.fixture(scope="module")
def viewed(tmp_path_factory) -> dict:
    out, port = tmp_path_factory.mktemp("live") / "viewed", _free_port()
    run = _run(out, port)
    try:
        viewer = Viewer("127.0.0.1", port, WATCHED, alive=_alive(run))
        stalled = Viewer("127.0.0.1", port, [*view_topics(["mms1"]), CLOCK.name, "/mms1/truth/odom"],
                         stalled=True, sock=_small_buffer_socket(port))  # fmt: skip
    except OSError:
        run.kill()
        raise AssertionError(f"no Foxglove server on port {port}: {run.output()}") from None
    listening = set()
    while run.proc.poll() is None and not run.stalled(STALL_S):
        listening |= _listeners()
        time.sleep(0.2)
    res = run.wait()
    assert res.returncode == 0, res.stdout + res.stderr
    wait_until(
        viewer.closed.is_set, lambda: sum(map(len, viewer.messages.values())), what="the server's close"
    )
    viewer.close()
    stalled.close()
    return {"bag": out, "viewer": viewer, "stalled": stalled, "port": port, "listening": listening}


@pytest.fixture(scope="module")
def unviewed(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("live") / "unviewed"
    res = _run(out, _free_port()).wait()
    assert res.returncode == 0, res.stdout + res.stderr
    return out


def test_the_viewer_receives_the_bag_s_messages(viewed) -> None:
    bag, viewer = messages_by_topic(viewed["bag"]), viewed["viewer"]
    for topic in WATCHED:
        got, sent = [data for _, data in viewer.messages[topic]], bag[topic]
        # what it got is the bag's messages in the bag's order; it may miss those sent before it
        # subscribed, the oldest it had queued if it fell behind, and those still queued when the run
        # ended (the server stops with the recorder)
        index = {data: k for k, data in enumerate(sent)}
        positions = [index.get(data, -1) for data in got]
        assert -1 not in positions and positions == sorted(set(positions)), f"{topic}: {positions}"
        print(f"{topic}: received {len(got)} of {len(sent)}, #{positions[0]}..#{positions[-1]}")
        assert len(got) >= len(sent) // 2, f"{topic}: the viewer received {len(got)} of {len(sent)}"
    codec = Codec(load_scenario_of(viewed["bag"]).epoch.ros_stamp())
    for stamp, data in viewer.messages["/mms1/geons/state"]:
        msg = viewer.decode("/mms1/geons/state", data)
        est = codec.from_geons_state(data)
        assert msg.width == 1 and stamp == msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        assert math.isclose(codec.time_of_parts(msg.header.stamp.sec, msg.header.stamp.nanosec), est.t)
        x = np.frombuffer(bytes(msg.data), "<f8", 1)[0]
        assert x == est.state[0]
    for _, data in viewer.messages["/mms1/gps/pseudoranges"][-5:]:
        msg = viewer.decode("/mms1/gps/pseudoranges", data)
        assert msg.width == len(codec.from_pseudoranges(data).points)
        assert [f.name for f in msg.fields][:4] == ["x", "y", "z", "prn"]
    _, data = viewer.messages[SCENE_TOPIC][-1]
    msg = viewer.decode(SCENE_TOPIC, data)
    markers = decode_scene(data)
    assert [m.ns for m in msg.markers] == [m["ns"] for m in markers] and "mms1/3sigma" in [
        m.ns for m in msg.markers
    ]
    assert msg.markers[0].header.frame_id == "eme2000_km"
    # simulated time: one broadcast per /clock message
    clock = [t for _, _, t, _ in raw_messages(viewed["bag"], {CLOCK.name})]
    assert viewer.times == clock[len(clock) - len(viewer.times) :] and viewer.times


def load_scenario_of(bag: Path):
    path = bag / "scenario.copy.yaml"
    path.write_text(custom_data(bag)["navloop.scenario"])
    return load_scenario(path)


def test_bags_are_identical_with_and_without_viewers(viewed, unviewed, base_run) -> None:
    a, b, base = messages_by_topic(viewed["bag"]), messages_by_topic(unviewed), messages_by_topic(base_run)
    assert a.keys() == b.keys() and set(view_topics(["mms1"])) <= a.keys()
    for topic in a:
        assert a[topic] == b[topic], topic
    assert {t: a[t] for t in base} == base  # the view changes no byte of the contract's topics


def test_only_the_given_loopback_address_listens(viewed) -> None:
    assert ("127.0.0.1", viewed["port"]) in viewed["listening"]
    assert all(addr in ("127.0.0.1", "::1") for addr, _ in viewed["listening"]), viewed["listening"]


def test_the_recorded_scene_is_the_view_of_the_bag_s_records(viewed) -> None:
    """What ``navloop replay --foxglove`` computes for a bag recorded without the view."""
    from nodes.roles.view.command import view_of_bag

    bag = viewed["bag"]
    recorded = {t: v for t, v in messages_by_topic(bag).items() if t in view_topics(["mms1"])}
    computed: dict[str, list[bytes]] = {}
    for topic, _, data in view_of_bag(bag, float(INTERVAL)):
        computed.setdefault(topic, []).append(data)
    assert computed == recorded


LAYOUT = Path(__file__).resolve().parents[2] / "foxglove" / "navloop.json"


def _resolve(msg, field: str) -> float:
    """A Foxglove message path's field (``position[0]``, ``header.stamp.sec``) on a decoded message."""
    for part in field.split("."):
        name, _, index = part.partition("[")
        msg = getattr(msg, name)
        if index:
            msg = msg[int(index.rstrip("]"))]
    return float(msg)


def test_the_shipped_layout_s_paths_resolve_on_real_messages(viewed) -> None:
    import json

    from msgs_py.cdr import rosbags_typestore

    layout, store = json.loads(LAYOUT.read_text()), rosbags_typestore()
    bag = {t: (typ, d) for t, typ, _, d in raw_messages(viewed["bag"])}  # the last message of each topic
    every = view_topics(["mms1", "mms2", "mms3", "mms4"])
    paths = [p["value"] for c in layout["configById"].values() for p in c.get("paths", [])]
    assert len(paths) == 4 * 2 + 4 * 2 + 4 + 4 + 6 * 2
    for value in paths:
        topic, _, field = value.partition(".")
        assert topic in every, value
        if topic in bag:  # the bag has one spacecraft: its paths are checked on its messages
            typ, data = bag[topic]
            assert math.isfinite(_resolve(store.deserialize_cdr(data, typ), field)), value
    checked = [v for v in paths if v.partition(".")[0] in bag]
    assert len(checked) == 2 + 2 + 1 + 1, checked
    scene = next(c for k, c in layout["configById"].items() if k.startswith("3D!"))
    assert set(scene["topics"]) <= bag.keys() and scene["followTf"] == "eme2000_km"
    diagnostics = [
        c["topicToRender"] for k, c in layout["configById"].items() if k.startswith("DiagnosticSummary")
    ]
    assert diagnostics and set(diagnostics) <= bag.keys()


def test_replay_serves_the_view_of_a_bag_recorded_without_it(base_run) -> None:
    import signal

    from nodes.roles.view.command import view_of_bag

    port = _free_port()
    replay = start_navloop(
        "replay", str(base_run), "--foxglove", f"127.0.0.1:{port}", "--view-interval", INTERVAL
    )
    try:
        viewer = Viewer("127.0.0.1", port, [SCENE_TOPIC], alive=_alive(replay))
        expected = [d for t, _, d in view_of_bag(base_run, float(INTERVAL)) if t == SCENE_TOPIC]
        got = viewer.messages[SCENE_TOPIC]
        wait_until(lambda: len(got) >= len(expected), lambda: len(got), what="the replay's scenes")
        viewer.close()
    finally:
        replay.proc.send_signal(signal.SIGINT)
        res = replay.wait()
    assert res.returncode == 0, res.stdout + res.stderr
    assert [d for _, d in viewer.messages[SCENE_TOPIC]] == expected and expected
