"""Repair, in place, the MCAP file of a recorder that did not close it (killed, or out of disk space).

The recorder's file is a data section (header, metadata, zstd chunks each followed by its message
indexes) that stops wherever the writer stopped. :func:`recover` keeps every chunk that is complete
and passes its CRC, cuts the incomplete tail off, and appends what the writer's ``finish`` would have
written (rosbag2 metadata record, data end, summary with schemas, channels, statistics, chunk and
metadata indexes, summary offsets, footer), then writes ``metadata.yaml``. Nothing is copied: it needs
only a few tens of kB of free space (and cutting the tail frees some), so it works on the disk that
filled up. Run again after a failure, it starts from what the file holds then.
"""

from __future__ import annotations

import io
import os
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.data_stream import ReadDataStream, RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import get_chunk_data_stream

from nodes.bag.writer import RESERVE, Qos, _Topic, bag_information, write_metadata_yaml
from nodes.errors import UserError

MAGIC = b"\x89MCAP0\r\n"
_RECORD_HEAD = struct.Struct("<BQ")  # opcode, content length


@dataclass
class Scan:
    """What the complete part of an MCAP file holds."""

    keep: int = len(MAGIC)  # bytes to keep: the end of the last complete record group
    complete: bool = False  # the file ends with a footer and the magic: nothing to repair
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    counts: dict[int, int] = field(default_factory=dict)  # channel id -> messages
    chunk_indexes: list[ChunkIndex] = field(default_factory=list)
    metadata_indexes: list[MetadataIndex] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    start_ns: int | None = None
    end_ns: int = 0
    missing_indexes: list[MessageIndex] = field(default_factory=list)  # of the last chunk, to write


@dataclass(frozen=True)
class Recovered:
    counts: dict[str, int]  # topic -> messages kept
    cut_bytes: int  # incomplete tail removed
    repaired: bool  # False: the MCAP file was complete already (only metadata.yaml written, if missing)


def _definition(opcode: int, stream: ReadDataStream, scan: Scan) -> bool:
    """Register a schema or channel record (whether the record was one)."""
    if opcode == Opcode.SCHEMA:
        schema = Schema.read(stream)
        scan.schemas[schema.id] = schema
    elif opcode == Opcode.CHANNEL:
        channel = Channel.read(stream)
        scan.channels[channel.id] = channel
    else:
        return False
    return True


def _chunk_contents(chunk: Chunk, scan: Scan) -> dict[int, list[tuple[int, int]]]:
    """Register the chunk's schemas, channels and messages; the message index entries per channel.
    Raises on a CRC mismatch or a malformed record (the chunk is then not complete)."""
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    entries: dict[int, list[tuple[int, int]]] = {}
    while stream.count < size:
        offset = stream.count
        opcode, length = stream.read1(), stream.read8()
        if _definition(opcode, stream, scan):
            continue
        if opcode == Opcode.MESSAGE:
            msg = Message.read(stream, length)
            entries.setdefault(msg.channel_id, []).append((msg.log_time, offset))
        else:
            stream.read(length)
    return entries


def _count(scan: Scan, entries: dict[int, list[tuple[int, int]]]) -> None:
    for cid, rows in entries.items():
        scan.counts[cid] = scan.counts.get(cid, 0) + len(rows)
        times = [t for t, _ in rows]
        scan.start_ns = min(times) if scan.start_ns is None else min(scan.start_ns, *times)
        scan.end_ns = max(scan.end_ns, *times)


def scan(path: Path) -> Scan:
    """Walk the data section record by record, keeping track of the last point the file is valid at."""
    out = Scan()
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            raise UserError(f"{path}: not an MCAP file (no MCAP magic at the start)")
        pending: dict[int, list[tuple[int, int]]] | None = None  # last chunk's indexes still to come
        pos = len(MAGIC)
        while True:
            head = f.read(_RECORD_HEAD.size)
            if len(head) < _RECORD_HEAD.size:
                break
            opcode, length = _RECORD_HEAD.unpack(head)
            body = f.read(length)
            if len(body) < length:
                break
            end = pos + _RECORD_HEAD.size + length
            stream = ReadDataStream(io.BytesIO(body))
            if opcode == Opcode.MESSAGE_INDEX and pending is not None:
                index = MessageIndex.read(stream)
                out.chunk_indexes[-1].message_index_offsets[index.channel_id] = pos
                out.chunk_indexes[-1].message_index_length += end - pos
                pending.pop(index.channel_id, None)
                if not pending:
                    out.keep, pending = end, None
                pos = end
                continue
            if pending:  # the last chunk's indexes are cut short: write them afresh
                break
            pending = None
            if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                out.complete = opcode == Opcode.FOOTER or _ends_with_footer(f)
                break
            if opcode == Opcode.CHUNK:
                try:
                    chunk = Chunk.read(stream)
                    entries = _chunk_contents(chunk, out)
                except Exception:
                    break
                _count(out, entries)
                out.chunk_indexes.append(
                    ChunkIndex(
                        message_start_time=chunk.message_start_time,
                        message_end_time=chunk.message_end_time,
                        chunk_start_offset=pos,
                        chunk_length=end - pos,
                        message_index_offsets={},
                        message_index_length=0,
                        compression=chunk.compression,
                        compressed_size=len(chunk.data),
                        uncompressed_size=chunk.uncompressed_size,
                    )
                )
                pending = entries
                out.keep = end if not entries else out.keep
                out.missing_indexes = [MessageIndex(cid, rows) for cid, rows in entries.items()]
            elif opcode == Opcode.METADATA:
                md = Metadata.read(stream)
                if md.name == "rosbag2":  # written just before the data end: part of the closing tail
                    pos = end
                    continue
                out.metadata[md.name] = md.metadata
                out.metadata_indexes.append(MetadataIndex(pos, end - pos, md.name))
                out.keep = end
            else:  # header, or schemas and channels outside chunks
                _definition(opcode, stream, out)
                out.keep = end
            pos = end
        if pending and out.chunk_indexes:  # cut inside the last chunk's message indexes
            last = out.chunk_indexes[-1]
            out.keep = last.chunk_start_offset + last.chunk_length
            last.message_index_offsets, last.message_index_length = {}, 0
        else:
            out.missing_indexes = []
    return out


def _ends_with_footer(f) -> bool:
    """After a data end record: whether the file goes on to a footer and the closing magic."""
    f.seek(-len(MAGIC), os.SEEK_END)
    return f.read(len(MAGIC)) == MAGIC


def _topics(s: Scan) -> list[_Topic]:
    topics = []
    for cid, ch in sorted(s.channels.items()):
        q = (yaml.safe_load(ch.metadata.get("offered_qos_profiles", "[]")) or [{}])[0]
        qos = Qos(q.get("reliability", "reliable"), q.get("durability", "volatile"),
                  q.get("history", "keep_all"), q.get("depth", 0))  # fmt: skip
        topics.append(_Topic(ch.topic, s.schemas[ch.schema_id].name, qos, cid, s.counts.get(cid, 0)))
    return topics


def _tail(s: Scan, info: dict) -> bytes:
    """Bytes appended at ``s.keep``: the last chunk's message indexes if they were cut, the rosbag2
    metadata record, data end, summary, footer, magic."""
    data = RecordBuilder()
    for index in s.missing_indexes:
        s.chunk_indexes[-1].message_index_offsets[index.channel_id] = s.keep + data.count
        index.write(data)
    if s.missing_indexes:
        s.chunk_indexes[-1].message_index_length = data.count
    rosbag2 = Metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(info, sort_keys=False)})
    metadata_indexes = [*s.metadata_indexes]
    before = data.count
    rosbag2.write(data)
    metadata_indexes.append(MetadataIndex(s.keep + before, data.count - before, rosbag2.name))
    DataEnd(0).write(data)
    summary_start = s.keep + data.count
    summary = RecordBuilder()
    offsets = []

    def group(opcode: int, records: list) -> None:
        start = summary.count
        for record in records:
            record.write(summary)
        offsets.append(SummaryOffset(opcode, summary_start + start, summary.count - start))

    stats = Statistics(
        message_count=sum(s.counts.values()),
        schema_count=len(s.schemas),
        channel_count=len(s.channels),
        attachment_count=0,
        metadata_count=len(metadata_indexes),
        chunk_count=len(s.chunk_indexes),
        message_start_time=s.start_ns or 0,
        message_end_time=s.end_ns,
        channel_message_counts=dict(s.counts),
    )
    group(Opcode.SCHEMA, list(s.schemas.values()))
    group(Opcode.CHANNEL, list(s.channels.values()))
    group(Opcode.STATISTICS, [stats])
    group(Opcode.CHUNK_INDEX, s.chunk_indexes)
    group(Opcode.ATTACHMENT_INDEX, [])
    group(Opcode.METADATA_INDEX, metadata_indexes)
    offset_start = summary_start + summary.count
    for offset in offsets:
        offset.write(summary)
    summary_bytes = summary.end()
    crc = zlib.crc32(summary_bytes)
    crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, offset_start), crc)
    footer = RecordBuilder()
    Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc).write(footer)
    return data.end() + summary_bytes + footer.end() + MAGIC


def mcap_file(bag_dir: Path) -> Path:
    """The bag's ``<name>_0.mcap`` (one left as ``.damaged`` by an older navloop is taken back)."""
    bag_dir = Path(bag_dir)
    found = sorted(bag_dir.glob("*_0.mcap"))
    if found:
        return found[0]
    old = sorted(bag_dir.glob("*_0.mcap.damaged"))
    if old:
        path = old[0].with_name(old[0].name.removesuffix(".damaged"))
        old[0].replace(path)
        return path
    raise UserError(f"{bag_dir}: no *_0.mcap file to recover")


def recover(bag_dir: Path) -> Recovered:
    """Make ``bag_dir`` a valid rosbag2 bag again, in place; what it holds now."""
    bag_dir = Path(bag_dir)
    path = mcap_file(bag_dir)
    (bag_dir / RESERVE).unlink(missing_ok=True)  # the space a killed recorder held for this
    s = scan(path)
    size = path.stat().st_size
    topics = _topics(s)
    counts = {t.name: t.count for t in topics}
    custom = s.metadata.get("navloop", {})
    info = bag_information(path.name, topics, s.start_ns or 0, s.end_ns, custom)
    if s.complete and (bag_dir / "metadata.yaml").exists():
        return Recovered(counts, 0, False)
    try:
        if not s.complete:
            tail = _tail(s, info)
            with open(path, "r+b") as f:
                f.truncate(s.keep)  # first: frees the incomplete tail's space
                f.seek(s.keep)
                f.write(tail)
                f.flush()
                os.fsync(f.fileno())
        write_metadata_yaml(bag_dir, info)
    except OSError as exc:
        raise UserError(
            f"{path}: cannot write the bag's index: {exc.strerror}; every complete chunk is still in the file: "
            f"free some space (a few tens of kB) and run 'navloop recover {bag_dir}' again"
        ) from None
    return Recovered(counts, 0 if s.complete else size - s.keep, not s.complete)
