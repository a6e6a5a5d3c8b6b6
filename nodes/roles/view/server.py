"""The Foxglove WebSocket side channel: every topic as a channel with its ros2msg schema and CDR bytes.

foxglove-sdk serves the Foxglove WebSocket protocol (subprotocol ``foxglove.websocket.v1``) from a
thread of its own. ``log`` only hands the bytes to it: each client has a bounded queue (``BACKLOG``
messages) from which the oldest message is dropped when the client does not keep up, so a slow or
vanished viewer loses frames for itself and never holds up the caller. The server broadcasts simulated
time (the Time capability), and binds exactly the address it is given.
"""

from __future__ import annotations

import ipaddress
import threading
from collections.abc import Mapping

from nodes.bag.msgdefs import message_definition

DEFAULT_ADDRESS = ("127.0.0.1", 8765)
BACKLOG = 1024  # messages queued per client before its oldest are dropped


def parse_address(text: str, default_host: str = DEFAULT_ADDRESS[0]) -> tuple[str, int]:
    """(host, port) of ``[HOST:]PORT``; a ValueError naming the value if it is not one."""
    host, sep, port = text.rpartition(":")
    host = host.strip("[]") if sep else default_host
    if not port.isdigit() or not 0 < int(port) < 65536 or not host:
        raise ValueError(f"{text!r}: expected [HOST:]PORT with a port in 1..65535")
    return host, int(port)


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False  # a host name: it may resolve to anything


class LiveView:
    """A Foxglove WebSocket server on (``host``, ``port``) with one channel per topic (name -> type)."""

    def __init__(self, host: str, port: int, topics: Mapping[str, str]) -> None:
        from foxglove.websocket import Capability

        import foxglove

        self.subscribed = threading.Event()  # set once a client has subscribed to any channel
        self.context = foxglove.Context()  # a context of its own: nothing else logs to this server
        self.server = foxglove.start_server(
            name="navloop",
            host=host,
            port=port,
            capabilities=[Capability.Time],
            supported_encodings=["cdr"],
            server_listener=_listener(self.subscribed),
            context=self.context,
            message_backlog_size=BACKLOG,
        )
        self.channels: dict[str, object] = {}
        for name, type_name in topics.items():
            self.add(name, type_name)

    def add(self, name: str, type_name: str) -> None:
        import foxglove

        schema = foxglove.Schema(
            name=type_name, encoding="ros2msg", data=message_definition(type_name).encode()
        )
        self.channels[name] = foxglove.Channel(
            name, schema=schema, message_encoding="cdr", context=self.context
        )

    @property
    def port(self) -> int:
        return self.server.port

    def log(self, topic: str, stamp_ns: int, data: bytes) -> None:
        self.channels[topic].log(data, log_time=stamp_ns)

    def time(self, stamp_ns: int) -> None:
        """Broadcast the simulated time (ns since 1970 on the GPS scale, as the stamps)."""
        self.server.broadcast_time(stamp_ns)

    def close(self) -> None:
        self.server.stop()


def _listener(subscribed: threading.Event):
    """A server listener that sets ``subscribed`` when a client subscribes (the rest: the SDK's no-ops)."""
    from foxglove.websocket import ServerListener

    class Listener(ServerListener):
        def on_subscribe(self, client, channel) -> None:
            subscribed.set()

    return Listener()
