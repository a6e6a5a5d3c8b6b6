"""Recorder ROS node: every topic of the run into a rosbag2 MCAP bag, serialized bytes as received.

Messages are written with their header stamp (simulated GPS time) as log time, so a bag's content
does not depend on wall-clock timing. The node trusts each producer's progress only once it holds as
many messages as the producer says it published; its own watermark (for the clock driver's window) is
the smallest trusted one. When every producer is done it closes the bag and writes ``counts.json``
(published and recorded message counts per topic); on SIGINT/SIGTERM it closes the bag validly too.

The live view (``nodes.roles.view``) is its side channel: with ``view_interval_s`` > 0 it runs the view
model on the records it writes, in stamp order up to its trusted watermark, and writes the scene and
plot series into the bag; with ``foxglove`` = ``HOST:PORT`` it also serves every message it writes on a
Foxglove WebSocket server, and the simulated time with each ``/clock`` message.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

from msgs_py.contract import CLOCK
from msgs_py.view import SCENE_TOPIC, encode_scene, encode_series, view_topics
from nodes.bag import EPOCH_KEY, SCENARIO_KEY
from nodes.bag.writer import BagWriter
from nodes.errors import ConfigError
from nodes.sim.flow import Inbox
from nodes.sim.node import SimNode, run_node
from nodes.sim.qos import RECORDED_QOS, reliable_keep_all


def cdr_stamp_ns(data: bytes) -> int:
    """The leading ``builtin_interfaces/Time`` of a CDR message, in ns (every navloop type starts with one)."""
    little = data[1] == 1  # encapsulation: CDR_LE = 0x0001, CDR_BE = 0x0000
    sec, nanosec = struct.unpack_from("<iI" if little else ">iI", data, 4)
    return sec * 1_000_000_000 + nanosec


class RecorderNode(SimNode):
    role = "recorder"

    def extra_parameters(self) -> dict[str, Any]:
        return {"bag": "", "topics": [""], "nodes": [""], "view_interval_s": 0.0, "foxglove": ""}

    def setup(self) -> None:
        self.required("bag", "the output bag directory")
        custom = {EPOCH_KEY: self.scenario.epoch.to_iso("GPS"), SCENARIO_KEY: self.scenario.to_yaml()}
        self.bag = BagWriter(Path(self.param["bag"]), custom)
        qos = reliable_keep_all()
        topics = dict(i.partition("=")[::2] for i in self.param["topics"] if i)
        self.view = self._view()
        self.live = self._live_view(topics)
        for name, type_name in topics.items():
            self.bag.add_topic(name, type_name, RECORDED_QOS)
            # raw: the serialized bytes are written as they are; no publisher is required to exist
            self.node.create_subscription(self._type(type_name), name, self._writer_for(name), qos, raw=True)
        for name, type_name in view_topics(self.scenario.names).items() if self.view else ():
            self.bag.add_topic(name, type_name, RECORDED_QOS)
        self.final_published: dict[str, int] = {}

    def _view(self):
        """The view model if the view is on; its inputs go through the inbox, ranked as it says."""
        if self.param["view_interval_s"] <= 0:
            return None
        from nodes.roles.navigator.constellation import GpsConstellation
        from nodes.roles.view.model import ViewModel

        gps = GpsConstellation.from_epoch(self.scenario.epoch)
        view = ViewModel(
            self.scenario.names, self.param["view_interval_s"], self.scenario.duration_s, gps.positions
        )
        self.inbox = Inbox(view.topics)
        self.view_decoders = {full: row.decode for full, (_, row) in view.inputs.items()}
        return view

    def _live_view(self, topics: dict[str, str]):
        if not self.param["foxglove"]:
            return None
        from nodes.roles.view.server import LiveView, parse_address

        host, port = parse_address(self.param["foxglove"])
        if self.view:
            topics = {**topics, **view_topics(self.scenario.names)}
        try:
            live = LiveView(host, port, topics)
        except Exception as exc:  # foxglove raises its own error types for a busy or invalid address
            raise ConfigError(
                f"{self.name}: parameter foxglove: {host}:{port}: cannot serve: {exc}"
            ) from None
        self.log.info(f"Foxglove WebSocket server on ws://{host}:{live.port}")
        return live

    def producers(self) -> dict[str, None]:
        """Every producer, counting all the topics its records list."""
        return {n: None for n in self.param["nodes"] if n}

    def _writer_for(self, topic: str):
        decode = self.view_decoders.get(topic) if self.view else None
        live, clock = self.live, topic == CLOCK.name

        def write(data: bytes) -> None:
            stamp = cdr_stamp_ns(data)
            self.bag.write(topic, stamp, data)
            if decode is not None:
                self.inbox.push(self.codec.time_of(data), topic, decode(self.codec, data))
            if live is not None:
                live.log(topic, stamp, data)
                if clock:
                    live.time(stamp)
            self.watermarks.on_message(topic)

        return write

    def _on_progress(self, msg: Any) -> None:
        rec = self._checked(self.codec.from_progress(msg))
        if rec.done:
            for topic, n in rec.published.items():
                self.final_published[topic] = self.final_published.get(topic, 0) + n
        self.watermarks.on_progress(rec)

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        if self.view is not None:
            for topic, record in self.view.step(events, through):
                data = (encode_scene if topic == SCENE_TOPIC else encode_series)(self.codec, record)
                stamp = cdr_stamp_ns(data)
                self.bag.write(topic, stamp, data)
                if self.live is not None:
                    self.live.log(topic, stamp, data)
        self.set_watermark(through)

    def finish(self) -> None:
        self.close()

    def close(self) -> None:
        if getattr(self, "live", None) is not None:
            self.live.close()
            self.live = None
        if getattr(self, "bag", None) is None:
            return
        recorded = self.bag.counts()
        self.bag.close()
        counts = {
            topic: {"published": self.final_published.get(topic), "recorded": n}
            for topic, n in sorted(recorded.items())
        }
        (self.bag.bag_dir / "counts.json").write_text(json.dumps(counts, indent=1))
        self.bag = None


def main() -> int:
    return run_node(RecorderNode)


if __name__ == "__main__":
    raise SystemExit(main())
