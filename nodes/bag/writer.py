"""A rosbag2 (version 9) bag directory holding one MCAP file, written incrementally; and its recovery.

The MCAP file follows rosbag2's ``mcap`` storage plugin: profile ``ros2``, ``ros2msg`` schemas with the
full concatenated definitions, ``cdr`` messages, channel metadata ``offered_qos_profiles`` and
``topic_type_hash``, a ``rosbag2`` metadata record, statistics and summary, zstd-compressed chunks.
Chunks reach the disk as they fill, so after a crash everything up to the last complete chunk can be
read back (``nodes.bag.recover``). ``metadata.yaml`` is written on :meth:`BagWriter.close`.
While it records, the writer keeps RESERVE_BYTES of the disk in a file of its own (``RESERVE``): when
the disk fills up, freeing it leaves room to close the bag in place.
"""

from __future__ import annotations

import contextlib
import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.writer import CompressionType, Writer

from nodes.bag.msgdefs import message_definition, type_hash

FOREVER = {"sec": 9223372036, "nsec": 854775807}  # rmw's "infinite" duration
RESERVE = ".navloop-reserve"  # disk space held while recording, released to close the bag on a full disk
RESERVE_BYTES = 256 << 10  # a summary and metadata.yaml take a few tens of kB


def hold_reserve(path: Path, size: int = RESERVE_BYTES) -> None:
    """A file of ``size`` allocated bytes (zeros written where fallocate is not supported)."""
    with open(path, "wb") as f:
        try:
            os.posix_fallocate(f.fileno(), 0, size)
        except OSError as exc:
            if exc.errno == 28:  # ENOSPC: no room for it, so none for a bag either
                raise
            f.write(bytes(size))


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
        self.reserve = self.bag_dir / RESERVE
        hold_reserve(self.reserve)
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

    def abandon(self) -> None:
        """Stop without finishing the file (it could not be written): it stays as ``recover`` needs it."""
        with contextlib.suppress(OSError):  # the buffered tail could not be written either: recover cuts it
            self._file.close()
        self.reserve.unlink(missing_ok=True)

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
        self.reserve.unlink(missing_ok=True)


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
