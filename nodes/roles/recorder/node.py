"""Recorder ROS node: every topic of the run into a rosbag2 MCAP bag, serialized bytes as received
from another process (zero-padded to 4 bytes, as the middleware delivers them between processes: a
message from a node composed in the recorder's process comes unpadded).

Messages are written with their header stamp (simulated GPS time) as log time, so a bag's content
does not depend on wall-clock timing. The node trusts each producer's progress only once it holds as
many messages as the producer says it published; its own watermark (for the clock driver's window) is
the smallest trusted one. When every producer is done it closes the bag and writes ``counts.json``
(published and recorded message counts per topic); on SIGINT/SIGTERM it closes the bag validly too.

External nodes (``--external``: the user's own, not started by the launcher) are waited for at
start until their estimate topic (``external_outputs``) has a publisher matched with the recorder, so
that none of their outputs can be published before the recorder hears them; they are recorded until
they are done: if one publishes progress records (``<node>/progress``, as a ``SimNode`` does), its done
record ends it and its counts are checked like any producer's; otherwise, once every navloop producer
is done, recording ends when none of its topics has brought a message for ``quiet_s`` wall seconds.

If the bag cannot be written (a full disk), the recorder releases the disk space it held in reserve,
closes the bag in place with every complete chunk (``nodes.bag.recover``) and stops with one line
saying so: the launcher then stops the run.

The live view (``nodes.roles.view``) is its side channel: with ``view_interval_s`` > 0 it runs the view
model on the records it writes, in stamp order up to its trusted watermark, and writes the scene and
plot series into the bag; with ``foxglove`` = ``HOST:PORT`` it also serves every message it writes on a
Foxglove WebSocket server, and the simulated time with each ``/clock`` message.
"""

from __future__ import annotations

import contextlib
import json
import struct
import time
from pathlib import Path
from typing import Any

from msgs_py.contract import CLOCK, PROGRESS, outputs_of, progress_topic
from msgs_py.view import SCENE_TOPIC, encode_scene, encode_series, view_topics
from nodes.bag import EPOCH_KEY, SCENARIO_KEY
from nodes.bag.recover import recover
from nodes.bag.writer import BagWriter
from nodes.errors import ConfigError, UserError
from nodes.sim.cpu import thread_time
from nodes.sim.flow import Inbox, ProducerView
from nodes.sim.node import SimNode, run_node
from nodes.sim.qos import RECORDED_QOS, reliable_keep_all


class BagWriteError(UserError):
    """The bag could not be written (disk full, I/O error)."""


def cdr_stamp_ns(data: bytes) -> int:
    """The leading ``builtin_interfaces/Time`` of a CDR message, in ns (every navloop type starts with one)."""
    little = data[1] == 1  # encapsulation: CDR_LE = 0x0001, CDR_BE = 0x0000
    sec, nanosec = struct.unpack_from("<iI" if little else ">iI", data, 4)
    return sec * 1_000_000_000 + nanosec


class RecorderNode(SimNode):
    role = "recorder"

    def extra_parameters(self) -> dict[str, Any]:
        return {
            "bag": "",
            "topics": [""],
            "nodes": [""],
            "external": [""],
            "external_outputs": [""],
            "quiet_s": 30.0,
            "view_interval_s": 0.0,
            "foxglove": "",
        }

    def setup(self) -> None:
        self.required("bag", "the output bag directory")
        custom = {
            EPOCH_KEY: self.scenario.epoch.to_iso("GPS"),
            SCENARIO_KEY: self.scenario.to_yaml(),
            "navloop.seed": str(self.seed),
        }
        try:
            self.bag = BagWriter(Path(self.param["bag"]), custom)
        except OSError as exc:
            raise BagWriteError(f"{self.param['bag']}: cannot create the bag: {exc.strerror}") from None
        self.write_error: OSError | None = None
        self.external = {n: self._topics_of(n) for n in self.param["external"] if n}
        self.external_ended: dict[str, str] = {}  # node -> how its recording ended
        self.last_external_wall = time.monotonic()
        qos = reliable_keep_all()
        self.recording = {}
        topics = dict(i.partition("=")[::2] for i in self.param["topics"] if i)
        self.view = self._view()
        self.live = self._live_view(topics)
        for name, type_name in topics.items():
            self.bag.add_topic(name, type_name, RECORDED_QOS)
            # raw: the serialized bytes are written as they are; no publisher is required to exist
            self.recording[name] = self.listen(type_name, name, self._writer_for(name), qos)
        for name in self.external:
            self.listen(PROGRESS.type, progress_topic(name), self._on_progress, qos)
        for name, type_name in view_topics(self.scenario.names).items() if self.view else ():
            self.bag.add_topic(name, type_name, RECORDED_QOS)
        self.final_published: dict[str, int] = {}

    def _unmatched(self) -> list[str]:
        """As every node, plus a publisher on each external node's estimate topic."""
        outputs = [t for t in self.param["external_outputs"] if t]
        missing = [
            f"a publisher of {t} (external)" for t in outputs if self.recording[t].get_publisher_count() == 0
        ]
        return [*super()._unmatched(), *missing]

    @staticmethod
    def _topics_of(node: str) -> set[str]:
        namespace, _, role = node.rpartition("/")
        return {f"{namespace}/{t.name}" for t in outputs_of(role) if t.producer == role}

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
        """Every navloop producer, counting all the topics its records list."""
        return {n: None for n in self.param["nodes"] if n}

    def _writer_for(self, topic: str):
        external = any(topic in topics for topics in self.external.values())
        decode = self.view_decoders.get(topic) if self.view else None
        live, clock, seconds = self.live, topic == CLOCK.name, self.cpu.seconds

        def write(data: bytes, record: Any = None) -> None:
            if self.write_error is not None:
                return
            t0 = thread_time()
            stamp = cdr_stamp_ns(data)
            if len(data) % 4:  # delivered inside the process (composed): as another process receives it
                data = bytes(data) + bytes(-len(data) % 4)
            try:
                self.bag.write(topic, stamp, data)
            except OSError as exc:  # raised from the spin loop (_pump), not from inside the executor
                self.write_error = exc
            seconds["recorder"] += thread_time() - t0
            if decode is not None:
                self.inbox.push(self.codec.time_of(data), topic, decode(self.codec, data))
            if live is not None:
                live.log(topic, stamp, data)
                if clock:
                    live.time(stamp)
            self.watermarks.on_message(topic)
            if external:
                self.last_external_wall = time.monotonic()

        return write

    def _closed_after(self, exc: OSError) -> str:
        """Close the bag in place after a write error (counts.json: what it holds); the line to say."""
        bag, self.bag = self.bag, None
        bag.abandon()
        try:
            kept = recover(bag.bag_dir).counts
        except UserError as again:
            return f"{bag.bag_dir}: cannot write: {exc.strerror}; the run stops. {again}"
        counts = {t: {"published": None, "recorded": n} for t, n in sorted(kept.items())}
        with contextlib.suppress(OSError):
            (bag.bag_dir / "counts.json").write_text(json.dumps(counts, indent=1))
        return (
            f"{bag.bag_dir}: cannot write: {exc.strerror}; the run stops. The bag was closed with the "
            f"{sum(kept.values())} messages of its complete chunks"
        )

    def _on_progress(self, msg: bytes, rec: Any = None) -> None:
        rec = rec or self.codec.from_progress(msg)
        if rec.node not in self.external or rec.run:  # an external node started by hand knows no run id
            self._checked(rec)
        if rec.node in self.external:
            self.last_external_wall = time.monotonic()
            if rec.node not in self.watermarks.views:  # it follows the protocol: count it as a producer
                self.watermarks.views[rec.node] = ProducerView(None)
        if rec.done:
            for topic, n in rec.published.items():
                self.final_published[topic] = self.final_published.get(topic, 0) + n
            if rec.node in self.external:
                self.external_ended[rec.node] = "its done record"
        self.watermarks.on_progress(rec)

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        """The view's outputs up to ``through`` (its inputs are in the inbox), then the watermark."""
        if self.view is not None and self.write_error is None:
            for topic, record in self.view.step(self.inbox.pop_through(through), through):
                data = (encode_scene if topic == SCENE_TOPIC else encode_series)(self.codec, record)
                stamp = cdr_stamp_ns(data)
                try:
                    self.bag.write(topic, stamp, data)
                except OSError as exc:
                    self.write_error = exc
                    return
                if self.live is not None:
                    self.live.log(topic, stamp, data)
        self.set_watermark(through)

    def _pump(self) -> None:
        """As every node, plus the end of external nodes that publish no progress: a quiet period."""
        if self.write_error is not None and self.bag is not None:
            raise BagWriteError(self._closed_after(self.write_error))
        through = self.watermarks.advance()
        if through > self.watermark:
            self.process([], through)
        if self.done or not self.watermarks.all_done():
            return
        silent = [n for n in self.external if n not in self.external_ended and n not in self.watermarks.views]
        quiet = time.monotonic() - self.last_external_wall
        if silent and quiet < float(self.param["quiet_s"]):
            return
        for name in silent:
            self.external_ended[name] = f"no message for {quiet:.0f} s after the run"
        self.finish()
        self.done = True
        self._send_progress(done=True)

    def finish(self) -> None:
        self.close()

    def close(self) -> None:
        if getattr(self, "live", None) is not None:
            self.live.close()
            self.live = None
        if getattr(self, "bag", None) is None:
            return
        if self.write_error is not None:  # an interrupt before the spin loop saw it
            self._closed_after(self.write_error)
            return
        bag, self.bag = self.bag, None
        recorded = bag.counts()
        t0 = thread_time()
        bag.close()
        self.cpu.seconds["recorder"] += thread_time() - t0
        counts = {
            topic: {"published": self.final_published.get(topic), "recorded": n}
            for topic, n in sorted(recorded.items())
        }
        for node, topics in self.external.items():
            for topic in topics & counts.keys():
                counts[topic]["external"] = {
                    "node": node,
                    "ended_by": self.external_ended.get(node, "interrupt"),
                }
        (bag.bag_dir / "counts.json").write_text(json.dumps(counts, indent=1))


def main() -> int:
    return run_node(RecorderNode)


if __name__ == "__main__":
    raise SystemExit(main())
