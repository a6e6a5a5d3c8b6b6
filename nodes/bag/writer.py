"""A rosbag2 (version 9) bag directory holding one MCAP file, written incrementally; and its recovery.

The MCAP file follows rosbag2's ``mcap`` storage plugin: profile ``ros2``, ``ros2msg`` schemas with the
full concatenated definitions, ``cdr`` messages, channel metadata ``offered_qos_profiles`` and
``topic_type_hash``, a ``rosbag2`` metadata record, statistics and summary, zstd-compressed chunks.
Chunks reach the disk as they fill, so after a crash everything up to the last complete chunk can be
read back by :func:`recover`. ``metadata.yaml`` is written on :meth:`BagWriter.close`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.writer import CompressionType, Writer

from nodes.bag.msgdefs import message_definition, type_hash

FOREVER = {"sec": 9223372036, "nsec": 854775807}  # rmw's "infinite" duration


@dataclass(frozen=True)
class Qos:
    """The QoS a topic's publishers offer, in rosbag2's metadata vocabulary."""

    reliability: str = "reliable"  # reliable | best_effort
    durability: str = "volatile"  # volatile | transient_local
    history: str = "keep_all"  # keep_all | keep_last
    depth: int = 0

    def as_dict(self) -> dict:
        return {
            "history": self.history,
            "depth": self.depth,
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": dict(FOREVER),
            "lifespan": dict(FOREVER),
            "liveliness": "automatic",
            "liveliness_lease_duration": dict(FOREVER),
            "avoid_ros_namespace_conventions": False,
        }


def qos_yaml(profiles: list[Qos]) -> str:
    return yaml.safe_dump([q.as_dict() for q in profiles], sort_keys=False)


@dataclass
class _Topic:
    name: str
    type: str
    qos: Qos
    channel_id: int
    count: int = 0


@dataclass
class BagWriter:
    """Write ``<bag_dir>/<name>_0.mcap`` and, on close, ``<bag_dir>/metadata.yaml``."""

    bag_dir: Path
    custom_data: dict[str, str] = field(default_factory=dict)
    chunk_size: int = 1 << 20
    name: str = ""  # file stem; the directory's name by default

    def __post_init__(self) -> None:
        self.bag_dir = Path(self.bag_dir)
        self.bag_dir.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.bag_dir / f"{self.name or self.bag_dir.name}_0.mcap"
        if self.mcap_path.exists() or (self.bag_dir / "metadata.yaml").exists():
            raise FileExistsError(f"{self.bag_dir}: holds a bag already; choose another output directory")
        self._file = open(self.mcap_path, "wb")  # noqa: SIM115  (closed in close())
        self._writer = Writer(self._file, chunk_size=self.chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="navloop recorder (mcap-python)")
        # Written before the first chunk, so a recovered bag keeps it even when close() never ran.
        self._writer.add_metadata("navloop", dict(self.custom_data))
        self._schemas: dict[str, int] = {}
        self.topics: dict[str, _Topic] = {}
        self.start_ns: int | None = None
        self.end_ns = 0

    def add_topic(self, name: str, type_name: str, qos: Qos) -> None:
        if name in self.topics:
            return
        if type_name not in self._schemas:
            self._schemas[type_name] = self._writer.register_schema(
                name=type_name, encoding="ros2msg", data=message_definition(type_name).encode()
            )
        metadata = {"offered_qos_profiles": qos_yaml([qos]), "topic_type_hash": type_hash(type_name)}
        cid = self._writer.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schemas[type_name], metadata=metadata
        )
        self.topics[name] = _Topic(name, type_name, qos, cid)

    def write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        t = self.topics[topic]
        self._writer.add_message(
            t.channel_id, log_time=log_time_ns, data=data, publish_time=log_time_ns, sequence=t.count
        )
        t.count += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = max(self.end_ns, log_time_ns)

    def counts(self) -> dict[str, int]:
        return {name: t.count for name, t in self.topics.items()}

    def close(self) -> None:
        info = bag_information(
            self.mcap_path.name, list(self.topics.values()), self.start_ns or 0, self.end_ns, self.custom_data
        )
        self._writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(info, sort_keys=False)})
        self._writer.finish()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        write_metadata_yaml(self.bag_dir, info)


def bag_information(
    file_name: str, topics: list[_Topic], start_ns: int, end_ns: int, custom_data: dict
) -> dict:
    """The ``rosbag2_bagfile_information`` mapping (version 9)."""
    count = sum(t.count for t in topics)
    duration = max(0, end_ns - start_ns)
    return {
        "version": 9,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start_ns},
        "message_count": count,
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": [t.qos.as_dict()],
                    "type_description_hash": type_hash(t.type),
                },
                "message_count": t.count,
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [
            {
                "path": file_name,
                "starting_time": {"nanoseconds_since_epoch": start_ns},
                "duration": {"nanoseconds": duration},
                "message_count": count,
            }
        ],
        "custom_data": dict(custom_data),
        "ros_distro": "jazzy",
    }


def write_metadata_yaml(bag_dir: Path, info: dict) -> None:
    tmp = bag_dir / "metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
    tmp.replace(bag_dir / "metadata.yaml")


def recover(bag_dir: Path) -> dict[str, int]:
    """Rebuild a valid bag from an MCAP file whose writer died (e.g. ``kill -9``).

    Every message of every complete chunk is kept; the damaged file is kept beside the new one as
    ``<name>_0.mcap.damaged``. Returns the recovered message count per topic."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.stream_reader import StreamReader

    bag_dir = Path(bag_dir)
    candidates = sorted(bag_dir.glob("*_0.mcap"))
    if not candidates:
        raise FileNotFoundError(f"{bag_dir}: no *_0.mcap file to recover")
    damaged = candidates[0].with_name(candidates[0].name + ".damaged")
    candidates[0].replace(damaged)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    messages: list[Message] = []
    custom: dict[str, str] = {}
    with open(damaged, "rb") as f:
        try:
            for record in StreamReader(f, skip_magic=False, emit_chunks=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    messages.append(record)
                elif isinstance(record, Metadata) and record.name == "navloop":
                    custom = dict(record.metadata)
        except (McapError, EOFError, ValueError, OSError):
            pass  # the damaged tail: everything before it is kept
    tmp_dir = bag_dir.with_name(bag_dir.name + ".recovering")
    writer = BagWriter(tmp_dir, custom, name=bag_dir.name)
    for ch in channels.values():
        qos = yaml.safe_load(ch.metadata.get("offered_qos_profiles", "[]")) or [{}]
        q = qos[0]
        writer.add_topic(
            ch.topic,
            schemas[ch.schema_id].name,
            Qos(
                q.get("reliability", "reliable"),
                q.get("durability", "volatile"),
                q.get("history", "keep_all"),
                q.get("depth", 0),
            ),
        )
    for m in messages:
        writer.write(channels[m.channel_id].topic, m.log_time, m.data)
    writer.close()
    for path in tmp_dir.iterdir():
        path.replace(bag_dir / path.name)
    tmp_dir.rmdir()
    return writer.counts()
