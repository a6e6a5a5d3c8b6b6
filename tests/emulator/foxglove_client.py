"""A minimal Foxglove WebSocket client (subprotocol ``foxglove.websocket.v1``) for the tests: it reads
the advertised channels, subscribes, and collects binary message data; messages are decoded with a
typestore built from the schema text the server advertised, not from navloop's own definitions."""

from __future__ import annotations

import json
import struct
import threading
import time

from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import get_types_from_msg
from websockets.sync.client import connect

# The protocol's subprotocol name, and the name foxglove-sdk gives the same protocol (it accepts only
# that one): a client offers both, as Foxglove and Lichtblick do.
SUBPROTOCOLS = ["foxglove.websocket.v1", "foxglove.sdk.v1"]
MESSAGE_DATA, TIME = 0x01, 0x02


def typestore_of(schema_name: str, schema: str):
    """A typestore holding the types of a ros2msg schema (the root, then ``MSG: pkg/Type`` sections)."""
    store, types = get_typestore(Stores.EMPTY), {}
    name, lines = schema_name, []
    for line in [*schema.splitlines(), "=" * 80]:
        if line.startswith("=" * 10):
            types |= get_types_from_msg("\n".join(lines), name)
            name, lines = None, []
        elif name is None and line.startswith("MSG: "):
            package, _, typ = line[5:].strip().partition("/")
            name = f"{package}/msg/{typ}"
        else:
            lines.append(line)
    store.register(types)
    return store


class Viewer:
    """Connects to ``ws://host:port`` (retrying while ``alive()``, e.g. the server's process runs), subscribes to ``topics`` once they
    are advertised; ``messages[topic]`` collects (log time ns, CDR bytes); ``times`` the broadcast times.
    ``stalled``: never read after subscribing (the socket's buffers fill: the server must drop);
    ``subscribe_all``: every advertised channel."""

    def __init__(
        self,
        host: str,
        port: int,
        topics: list[str],
        alive=lambda: True,
        stalled: bool = False,
        sock=None,
        subscribe_all: bool = False,
    ):
        while True:
            try:
                url, options = (
                    f"ws://{host}:{port}",
                    {"max_size": None, "max_queue": 1, "proxy": None, "sock": sock, "ping_interval": None},
                )
                self.ws = connect(url, subprotocols=SUBPROTOCOLS, **options).__enter__()
                break
            except OSError:
                if not alive():
                    raise
                time.sleep(0.1)
        assert self.ws.subprotocol in SUBPROTOCOLS
        self.channels: dict[str, dict] = {}
        self.messages: dict[str, list[tuple[int, bytes]]] = {t: [] for t in topics}
        self.times: list[int] = []
        self._subs: dict[int, str] = {}
        self._wanted, self.stalled, self._all = set(topics), stalled, subscribe_all
        self.closed = threading.Event()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        try:
            for frame in self.ws:
                if isinstance(frame, str):
                    self._control(json.loads(frame))
                elif frame[0] == MESSAGE_DATA:
                    sub, t_ns = struct.unpack_from("<IQ", frame, 1)
                    self.messages[self._subs[sub]].append((t_ns, bytes(frame[13:])))
                elif frame[0] == TIME:
                    self.times.append(struct.unpack_from("<Q", frame, 1)[0])
                if self.stalled and self._subs:
                    self.closed.wait()  # stop reading: the receive buffers fill up
        except Exception:
            pass
        finally:
            self.closed.set()

    def _control(self, msg: dict) -> None:
        if msg.get("op") != "advertise":
            return
        subs = []
        for ch in msg["channels"]:
            self.channels[ch["topic"]] = ch
            if self._all or ch["topic"] in self._wanted:
                self.messages.setdefault(ch["topic"], [])
                sub = len(self._subs) + 1
                self._subs[sub] = ch["topic"]
                subs.append({"id": sub, "channelId": ch["id"]})
        if subs:
            self.ws.send(json.dumps({"op": "subscribe", "subscriptions": subs}))

    def decode(self, topic: str, data: bytes):
        ch = self.channels[topic]
        assert ch["encoding"] == "cdr" and ch["schemaEncoding"] == "ros2msg"
        return typestore_of(ch["schemaName"], ch["schema"]).deserialize_cdr(data, ch["schemaName"])

    def close(self) -> None:
        self.closed.set()
        self.ws.close()
        self._thread.join(timeout=10)
