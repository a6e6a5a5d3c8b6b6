"""Deliveries between the nodes composed in one process (pure logic, no ROS).

As rclcpp's intra-process communication does for composed components: a message that one of the
nodes publishes reaches the callbacks of the others in the process directly, as its CDR bytes with the
record they encode (so no decoding), at the moment it is published; DDS carries it only to the
subscribers in other processes. The bus carries the topics the process's own nodes produce (their
contract outputs and their progress records); a topic every node of a spacecraft publishes
(diagnostics) when they all are here, else by DDS (a reader cannot tell whose message DDS brings).
Flow control is unchanged: a consumer counts the messages it receives, whichever way they come, and a
producer's progress record follows its messages on the same path, after them.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from msgs_py.contract import EVERY_NODE, node_name, producer_of, progress_topic, spacecraft_roles, split_topic
from msgs_py.contract import topic as contract_topic

Reader = Callable[[bytes | None, Any], None]  # (CDR bytes, the record they encode; a progress record's
# readers here get the record only)


class LocalBus:
    """The topics produced by the nodes ``local`` (full names), and their readers in this process."""

    def __init__(self, local: Iterable[str] = ()) -> None:
        self.nodes = frozenset(local)
        self.progress = frozenset(map(progress_topic, self.nodes))
        self.readers: dict[str, list[Reader]] = {}
        self.delivered = False  # since take_delivered()

    def carries(self, topic: str) -> bool:
        """Whether ``topic``'s producer is a node of this process."""
        if topic in self.progress:
            return True
        spacecraft, name = split_topic(topic)
        try:
            if contract_topic(name).producer == EVERY_NODE:
                return all(node_name(role, spacecraft) in self.nodes for role in spacecraft_roles())
            return producer_of(topic) in self.nodes
        except KeyError:  # a topic of no navloop node
            return False

    def subscribe(self, topic: str, reader: Reader) -> None:
        self.readers.setdefault(topic, []).append(reader)

    def count(self, topic: str) -> int:
        """The readers of ``topic`` in this process."""
        return len(self.readers.get(topic, ()))

    def deliver(self, topic: str, data: bytes | None, record: Any) -> None:
        for reader in self.readers.get(topic, ()):
            reader(data, record)
            self.delivered = True

    def take_delivered(self) -> bool:
        """Whether anything was delivered since the last call."""
        delivered, self.delivered = self.delivered, False
        return delivered
