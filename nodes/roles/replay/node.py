"""Replay ROS node: republishes a bag's messages (serialized, as recorded) in stamp order.

It speaks for the nodes that produced them: after each stamp it publishes their progress records
(watermark and per-topic counts, under the original node names), so navloop nodes — or any node that
follows the same protocol — consume a replay exactly as they would the live run. With ``nodes`` given,
it runs at most ``window_s`` ahead of their watermarks (like the clock driver); with ``rate`` > 0 it is
paced to ``rate`` x real time.
"""

from __future__ import annotations

import contextlib
import math
import time
from typing import Any

from msgs_py.contract import PROGRESS, producer_of, progress_topic
from msgs_py.records import Progress
from nodes.bag.reader import raw_messages, topic_types
from nodes.errors import ConfigError
from nodes.sim.node import SimNode, run_node
from nodes.sim.qos import reliable_keep_all


class ReplayNode(SimNode):
    role = "replay"
    progress_period_s = 300.0  # sim seconds between the records it publishes for the original producers

    def extra_parameters(self) -> dict[str, Any]:
        return {"bag": "", "topics": [""], "rate": 0.0, "window_s": 1800.0, "nodes": [""]}

    def setup(self) -> None:
        bag = self.param["bag"]
        types = topic_types(bag)
        chosen = [t for t in self.param["topics"] if t] or sorted(types)
        unknown = [t for t in chosen if t not in types]
        if unknown:
            raise ConfigError(
                f"{self.name}: parameter topics: {unknown}: not in {bag}; it has {sorted(types)}"
            )
        qos = reliable_keep_all()
        for topic in chosen:
            self.publishers[topic] = self.node.create_publisher(self._type(types[topic]), topic, qos)
            self.published[topic] = 0
        self.speaks_for: dict[str, list[str]] = {}
        for topic in chosen:
            with contextlib.suppress(KeyError):  # diagnostics, progress: republished, nobody to speak for
                self.speaks_for.setdefault(producer_of(topic), []).append(topic)
        qos_progress = reliable_keep_all()
        self.speaker_pubs = {
            producer: self.node.create_publisher(
                self._type(PROGRESS.type), progress_topic(producer), qos_progress
            )
            for producer in self.speaks_for
        }
        self.flow_publishers.update({progress_topic(p): pub for p, pub in self.speaker_pubs.items()})
        self.messages = raw_messages(bag, set(chosen))
        self.pending = next(self.messages, None)
        self.rate, self.window = float(self.param["rate"]), float(self.param["window_s"])
        self.t_start_wall = time.monotonic()
        self.stamp_t = -math.inf  # stamp of the messages being published

    def producers(self) -> dict[str, set[str]]:
        """The consumers to stay within ``window_s`` of."""
        return {n: set() for n in self.param["nodes"] if n}

    def _pump(self) -> None:
        lowest = max(self.watermarks.advance(), 0.0)
        while self.pending is not None:
            topic, _, t_ns, data = self.pending
            t = self.codec.time_from_ns(t_ns)
            if t > self.stamp_t:
                # every message stamped before t is out: say so each progress period, and before waiting
                wait = (self.watermarks.views and t > lowest + self.window) or (
                    self.rate > 0 and time.monotonic() - self.t_start_wall < t / self.rate
                )
                period = self.progress_period_s
                if wait or not math.isfinite(self.stamp_t) or t // period > self.stamp_t // period:
                    self._speak(self.stamp_t)
                if wait:
                    return
                self.stamp_t = t
            self.publishers[topic].publish(data)
            self.published[topic] += 1
            self.pending = next(self.messages, None)
        if not self.done:
            self._speak(self.stamp_t, done=True)
            self.done = True

    def _send_progress(self, done: bool = False) -> None:
        """The replay's own record lists no topics: it speaks for the original producers (``_speak``)."""
        rec = Progress(self.name, self.watermark, {}, done, self.param["run_id"])
        self.progress_pub.publish(self.codec.progress(rec))

    def _speak(self, t: float, done: bool = False) -> None:
        if not math.isfinite(t) or (t <= self.watermark and not done):
            return
        for producer, topics in self.speaks_for.items():
            rec = Progress(producer, t, {tp: self.published[tp] for tp in topics}, done, self.param["run_id"])
            self.speaker_pubs[producer].publish(self.codec.progress(rec))
        self.watermark = t
        if done:
            self._send_progress(done=True)


def main() -> int:
    return run_node(ReplayNode)


if __name__ == "__main__":
    raise SystemExit(main())
