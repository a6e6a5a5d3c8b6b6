"""Which node of a run stopped making progress (pure logic, no ROS).

Progress is a node's watermark (``nodes.sim.flow``), never wall-clock speed: on a loaded machine every
watermark moves slowly, and nothing is wrong. A node is *stalled* when it could advance and has not for
``stall_s`` seconds of wall time. It could advance when every node it waits for (its producers) is
ahead of it: past its watermark, or, for a node allowed to run ``lead_s`` ahead of its producers (the
clock driver, a replay: their flow-control window), past its watermark minus that lead. A node whose
inputs are not there is waiting, not stalled: the watchdog names the first node of the chain that has
what it needs and does nothing with it. Done nodes are never stalled, nor is a node whose end is open
(the recorder of a run with an external node, which records for as long as that node publishes) once
its producers are all done. At start-up, the nodes that have not announced themselves are named when
none has for ``startup_s``: at least ``STALL_S`` whatever ``stall_s`` is, because start-up time is
imports and DDS discovery, which a loaded machine stretches, not the nodes' progress. The launcher restarts a node's stall clock when its process resumes after
being stopped.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

UNSEEN = -math.inf  # a node that has published no progress yet
# Default threshold, wall seconds. A node's watermark normally moves many times a second (one clock tick
# is 30 s of model time); even with both cores of a 2-core machine loaded 15 times over, a node's batch
# takes seconds. Two minutes is far beyond that, and short of what a user would wait for a hung run.
STALL_S = 120.0


@dataclass
class _Node:
    producers: tuple[str, ...]
    lead_s: float
    pace_s: float  # wall seconds between two watermark steps when paced (--rate), added to the threshold
    open_end: bool = False
    watermark: float = UNSEEN
    done: bool = False
    since: float = 0.0  # wall time of the last watermark change (or of the start)


@dataclass(frozen=True)
class Stall:
    node: str
    watermark: float  # model seconds
    inputs_through: float  # its producers' smallest watermark (inf when they are all done)
    quiet_s: float  # wall seconds without progress


@dataclass
class Watchdog:
    stall_s: float
    # wall seconds allowed between start-up announcements (None: max(stall_s, STALL_S))
    startup_s: float | None = None
    nodes: dict[str, _Node] = field(default_factory=dict)
    last_start_event: float = 0.0  # wall time a node was last started or announced itself
    running: bool = False  # some node has a watermark in model time: every node had announced itself

    def __post_init__(self) -> None:
        if self.startup_s is None:
            self.startup_s = max(self.stall_s, STALL_S)

    def watch(
        self,
        name: str,
        producers: list[str],
        now: float,
        lead_s: float = 0.0,
        pace_s: float = 0.0,
        open_end: bool = False,
    ) -> None:
        producers = tuple(p for p in producers if p != name)
        self.nodes[name] = _Node(producers, lead_s, pace_s, open_end, since=now)
        self.last_start_event = max(self.last_start_event, now)

    def on_progress(self, name: str, watermark: float, done: bool, now: float) -> None:
        node = self.nodes.get(name)
        if node is None:
            return
        if watermark > node.watermark or (done and not node.done):
            node.since = now
        if node.watermark == UNSEEN:
            self.last_start_event = now
        self.running = self.running or watermark >= 0.0
        node.watermark = max(node.watermark, watermark)
        node.done = node.done or done

    def started(self) -> bool:
        """Every watched node has announced itself (or simulated time runs: the clock driver heard them
        all, though this process may not have heard each of them yet)."""
        return self.running or all(n.watermark > UNSEEN for n in self.nodes.values())

    def waiting_to_start(self) -> list[str]:
        return [name for name, n in self.nodes.items() if n.watermark == UNSEEN]

    def _inputs_through(self, node: _Node) -> float:
        marks = [
            math.inf if self.nodes[p].done else self.nodes[p].watermark
            for p in node.producers
            if p in self.nodes
        ]
        return min(marks, default=math.inf)

    def start_stalled(self, now: float) -> list[str]:
        """The nodes still to announce themselves when none has for ``startup_s``."""
        if self.started() or now - self.last_start_event <= self.startup_s:
            return []
        return self.waiting_to_start()

    def stalls(self, now: float) -> list[Stall]:
        """Nodes that could advance and have not for ``stall_s`` (after every node has started)."""
        if not self.started():
            return []
        out = []
        for name, node in self.nodes.items():
            if node.done or node.watermark == UNSEEN:  # not heard from yet: nothing to judge it by
                continue
            through = self._inputs_through(node)
            if node.open_end and through == math.inf:
                continue
            quiet = now - node.since
            if through > node.watermark - node.lead_s and quiet > self.stall_s + node.pace_s:
                out.append(Stall(name, node.watermark, through, quiet))
        return out
