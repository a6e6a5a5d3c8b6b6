"""Flow control by watermarks (pure logic, no ROS).

Every node publishes, on ``/navloop/progress``, *progress records*: a watermark ``t`` (all its outputs
stamped <= t have been published) and how many messages it has published on each output topic so far.
DDS orders the messages of one writer but not those of different writers, so a consumer trusts a
producer's watermark only once it has itself received as many messages on each topic as the record
lists. The consumer then processes its buffered inputs up to the smallest trusted watermark over its
producers, in stamp order. Results therefore depend only on the inputs, never on timing or scheduling.
"""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from msgs_py.records import Progress

NEVER = float("-inf")


@dataclass
class ProducerView:
    """What one consumer knows of one producer: records not yet trusted, and the trusted watermark."""

    topics: frozenset[str] | None  # the producer's topics this consumer subscribes to; None: all of them
    pending: deque[Progress] = field(default_factory=deque)
    watermark: float = NEVER
    done: bool = False


class Watermarks:
    """Trusted watermarks of a consumer's producers, from progress records and received counts."""

    def __init__(self, producers: Mapping[str, set[str] | None]) -> None:
        self.views = {
            name: ProducerView(None if topics is None else frozenset(topics))
            for name, topics in producers.items()
        }
        self.received: dict[str, int] = {t: 0 for topics in producers.values() for t in topics or ()}

    def on_message(self, topic: str) -> None:
        self.received[topic] = self.received.get(topic, 0) + 1

    def on_progress(self, record: Progress) -> None:
        view = self.views.get(record.node)
        if view is not None:
            view.pending.append(record)

    def advance(self) -> float:
        """Trust every record whose counts have been received; return the minimum trusted watermark."""
        for view in self.views.values():
            while view.pending:
                rec = view.pending[0]
                topics = rec.published if view.topics is None else view.topics
                if any(self.received.get(t, 0) < rec.published.get(t, 0) for t in topics):
                    break
                view.pending.popleft()
                view.watermark = max(view.watermark, rec.t)
                view.done = view.done or rec.done
        return self.minimum()

    def minimum(self) -> float:
        if not self.views:
            return float("inf")
        return min(float("inf") if v.done else v.watermark for v in self.views.values())

    def all_done(self) -> bool:
        return all(v.done for v in self.views.values())


class Inbox:
    """Buffered inputs released in stamp order, ties broken by a fixed topic rank then arrival order."""

    def __init__(self, topic_rank: Mapping[str, int]) -> None:
        self._rank = dict(topic_rank)
        self._heap: list[tuple[float, int, int, str, Any]] = []
        self._seq = itertools.count()

    def push(self, t: float, topic: str, payload: Any) -> None:
        heapq.heappush(self._heap, (t, self._rank.get(topic, 99), next(self._seq), topic, payload))

    def pop_through(self, t_max: float) -> list[tuple[float, str, Any]]:
        out = []
        while self._heap and self._heap[0][0] <= t_max:
            t, _, _, topic, payload = heapq.heappop(self._heap)
            out.append((t, topic, payload))
        return out

    def __len__(self) -> int:
        return len(self._heap)
