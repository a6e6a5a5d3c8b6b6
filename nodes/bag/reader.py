"""Reading navloop bags without a ROS runtime (rosbags): metadata, custom data, raw messages in order.

Anything that is not a readable bag is a :class:`nodes.errors.BagError` naming the path and the problem.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

from nodes.errors import BagError


def open_reader(bag: Path):
    """A rosbags Reader of a bag directory, opened."""
    from rosbags.rosbag2 import Reader
    from rosbags.rosbag2.errors import ReaderError

    bag = Path(bag)
    if not (bag / "metadata.yaml").is_file():
        hint = " (a crashed run? try 'navloop recover')" if any(bag.glob("*.mcap")) else ""
        raise BagError(f"{bag}: not a bag directory: no metadata.yaml{hint}")
    try:
        reader = Reader(bag)
        reader.open()
    except ReaderError as exc:
        raise BagError(f"{bag}: cannot read the bag: {exc}") from None
    return reader


def metadata(bag: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a bag directory's metadata.yaml."""
    import yaml

    path = Path(bag) / "metadata.yaml"
    if not path.is_file():
        open_reader(bag)  # the error that says what is there instead
    try:
        return yaml.safe_load(path.read_text())["rosbag2_bagfile_information"]
    except (yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(f"{path}: not rosbag2 metadata ({exc})") from None


def custom_data(bag: Path) -> dict[str, str]:
    """metadata.yaml's ``custom_data`` (navloop writes the epoch, seed and scenario there)."""
    open_reader(bag).close()  # a readable bag, or a clear error
    return dict(metadata(bag).get("custom_data") or {})


def raw_messages(
    bag: Path, topics: set[str] | None = None, start_ns: int | None = None, stop_ns: int | None = None
) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, type, log time ns, CDR bytes) in log-time order; all topics or the chosen ones, logged in
    [start_ns, stop_ns) if given."""
    reader = open_reader(bag)
    try:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for con, t_ns, data in reader.messages(connections=connections, start=start_ns, stop=stop_ns):
            yield con.topic, con.msgtype, t_ns, data
    except Exception as exc:  # rosbags raises several unrelated types for damaged files
        raise BagError(f"{bag}: cannot read the bag: {exc}") from exc
    finally:
        reader.close()


def topic_types(bag: Path) -> dict[str, str]:
    reader = open_reader(bag)
    try:
        return {c.topic: c.msgtype for c in reader.connections}
    finally:
        reader.close()
