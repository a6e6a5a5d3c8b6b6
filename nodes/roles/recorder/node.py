"""Recorder ROS node: every topic of the run into a rosbag2 MCAP bag, serialized bytes as received.

Messages are written with their header stamp (simulated GPS time) as log time, so a bag's content
does not depend on wall-clock timing. The node trusts each producer's progress only once it holds as
many messages as the producer says it published; its own watermark (for the clock driver's window) is
the smallest trusted one. When every producer is done it closes the bag and writes ``counts.json``
(published and recorded message counts per topic); on SIGINT/SIGTERM it closes the bag validly too.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

from nodes.bag import EPOCH_KEY, SCENARIO_KEY
from nodes.bag.writer import BagWriter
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
        return {"bag": "", "topics": [""], "nodes": [""]}

    def setup(self) -> None:
        self.required("bag", "the output bag directory")
        custom = {EPOCH_KEY: self.scenario.epoch.to_iso("GPS"), SCENARIO_KEY: self.scenario.to_yaml()}
        self.bag = BagWriter(Path(self.param["bag"]), custom)
        qos = reliable_keep_all()
        for item in [i for i in self.param["topics"] if i]:
            name, _, type_name = item.partition("=")
            self.bag.add_topic(name, type_name, RECORDED_QOS)
            # raw: the serialized bytes are written as they are; no publisher is required to exist
            self.node.create_subscription(self._type(type_name), name, self._writer_for(name), qos, raw=True)
        self.final_published: dict[str, int] = {}

    def producers(self) -> dict[str, None]:
        """Every producer, counting all the topics its records list."""
        return {n: None for n in self.param["nodes"] if n}

    def _writer_for(self, topic: str):
        def write(data: bytes) -> None:
            self.bag.write(topic, cdr_stamp_ns(data), data)
            self.watermarks.on_message(topic)

        return write

    def _on_progress(self, msg: Any) -> None:
        rec = self._checked(self.codec.from_progress(msg))
        if rec.done:
            for topic, n in rec.published.items():
                self.final_published[topic] = self.final_published.get(topic, 0) + n
        self.watermarks.on_progress(rec)

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        self.set_watermark(through)

    def finish(self) -> None:
        self.close()

    def close(self) -> None:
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
