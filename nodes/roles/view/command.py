"""``navloop replay BAG --foxglove [HOST:]PORT``: serve a bag to Foxglove, paced in simulated time.

No ROS graph: the bag's messages go straight to the Foxglove server, with the view's scene and series.
A bag recorded with the view holds them; for one recorded without it, the view model makes them from
the bag's records, the same bytes the recorder would have written (``tests/emulator/test_live_view.py``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterator
from pathlib import Path

from msgs_py.cdr import decode_stamp
from msgs_py.codec import Codec
from msgs_py.contract import CLOCK
from msgs_py.view import SCENE_TOPIC, encode_scene, encode_series, view_topics
from nodes.bag.reader import raw_messages, topic_types
from nodes.sim.flow import Inbox


def stream(bag: Path, scenario, interval_s: float | None) -> Iterator[tuple[str, int, bytes]]:
    """(topic, stamp ns, CDR bytes) of every message of ``bag`` in stamp order; with ``interval_s``, the
    view's messages made from its records (each as soon as it is complete) instead of the bag's own."""
    from nodes.roles.navigator.constellation import GpsConstellation
    from nodes.roles.view.model import ViewModel

    codec = Codec(scenario.epoch.ros_stamp())
    model, replaced = None, set()
    if interval_s:
        replaced = set(view_topics(scenario.names))
        gps = GpsConstellation.from_epoch(scenario.epoch)
        model = ViewModel(scenario.names, interval_s, scenario.duration_s, gps.positions)
        inbox, stamp = Inbox(model.topics), -math.inf

    def view(through: float) -> Iterator[tuple[str, int, bytes]]:
        for topic, record in model.step(inbox.pop_through(through), through):
            data = (encode_scene if topic == SCENE_TOPIC else encode_series)(codec, record)
            sec, ns = decode_stamp(data)
            yield topic, sec * 1_000_000_000 + ns, data

    for topic, _, t_ns, data in raw_messages(bag):
        if topic in replaced:
            continue
        if model is not None and topic in model.inputs:
            t = codec.time_of(data)
            if t > stamp:  # the bag is in stamp order: every record stamped <= the last stamp is in
                yield from view(stamp)
                stamp = t
            inbox.push(t, topic, model.inputs[topic][1].decode(codec, data))
        yield topic, t_ns, bytes(data)
    if model is not None:
        yield from view(math.inf)


def view_of_bag(bag: Path, interval_s: float, scenario=None) -> Iterator[tuple[str, int, bytes]]:
    """The view's messages of a bag, as the recorder makes them during a run."""
    scenario = scenario or scenario_of(bag)
    topics = view_topics(scenario.names)
    return ((t, s, d) for t, s, d in stream(bag, scenario, interval_s) if t in topics)


def scenario_of(bag: Path):
    """The scenario a bag carries (read through a temporary file: nothing is written into the bag)."""
    import tempfile

    from nodes.roles.replay.command import _scenario_file
    from nodes.scenario import load_scenario

    with tempfile.TemporaryDirectory(prefix="navloop-view-") as tmp:
        return load_scenario(_scenario_file(bag, Path(tmp) / "scenario.yaml"))


def serve_bag(bag: Path, host: str, port: int, rate: float, interval_s: float) -> int:
    """Serve ``bag`` on ws://host:port once a client subscribes, at ``rate`` x real time (0: at once);
    then keep serving until interrupted."""
    from nodes.roles.view.server import LiveView

    scenario = scenario_of(bag)
    types = topic_types(bag)
    computed = interval_s if SCENE_TOPIC not in types else None
    live = LiveView(host, port, {**types, **(view_topics(scenario.names) if computed else {})})
    try:
        print(f"navloop replay: {bag} on ws://{host}:{live.port}; waiting for a Foxglove client to subscribe")
        while not live.subscribed.wait(0.5):
            pass
        start, t0 = time.monotonic(), Codec(scenario.epoch.ros_stamp()).stamp_parts(0.0)[0] * 10**9
        for topic, stamp, data in stream(bag, scenario, computed):
            ahead = (stamp - t0) * 1e-9 / rate - (time.monotonic() - start) if rate > 0 else 0.0
            if ahead > 0:
                time.sleep(ahead)
            live.log(topic, stamp, data)
            if topic == CLOCK.name:
                live.time(stamp)
        print("navloop replay: end of the bag; still serving (Ctrl-C ends)")
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        return 0
    finally:
        live.close()
