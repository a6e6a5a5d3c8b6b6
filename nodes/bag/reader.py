"""Reading navloop bags without a ROS runtime (rosbags): metadata, scenario, raw messages in order."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

from nodes.errors import UserError


def open_reader(bag: Path):
    """A rosbags Reader of a bag directory, with a clear error for anything that is not one."""
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError

    bag = Path(bag)
    if not (bag / "metadata.yaml").is_file():
        hint = " (a crashed run? try 'navloop recover')" if any(bag.glob("*.mcap")) else ""
        raise UserError(f"{bag}: not a bag directory: no metadata.yaml{hint}")
    try:
        reader = Reader(bag)
        reader.open()
    except ReaderError as exc:
        raise UserError(f"{bag}: cannot read the bag: {exc}") from None
    return reader


def custom_data(bag: Path) -> dict[str, str]:
    """metadata.yaml's ``custom_data`` (navloop writes the epoch, seed and scenario there)."""
    import yaml

    open_reader(bag).close()  # a readable bag, or a clear error
    info = yaml.safe_load((Path(bag) / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return dict(info.get("custom_data") or {})


def raw_messages(bag: Path, topics: set[str] | None = None) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, type, log time ns, CDR bytes) in log-time order; all topics or the chosen ones."""
    reader = open_reader(bag)
    try:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for con, t_ns, data in reader.messages(connections=connections):
            yield con.topic, con.msgtype, t_ns, data
    finally:
        reader.close()


def topic_types(bag: Path) -> dict[str, str]:
    reader = open_reader(bag)
    try:
        return {c.topic: c.msgtype for c in reader.connections}
    finally:
        reader.close()
