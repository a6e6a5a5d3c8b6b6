"""``navloop recover`` repairs a recorder's MCAP file in place, wherever the file was cut.

A bag is written with small chunks and never closed (what a killed recorder, or one out of disk space,
leaves); the file is then cut at many points. After recovery it must open in the mcap reader (summary,
indexes) and in rosbags, hold exactly the messages of the complete chunks, in order, byte for byte, and
a second recovery must find nothing to do.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

from nodes.bag.reader import raw_messages
from nodes.bag.recover import recover
from nodes.bag.writer import BagWriter
from nodes.sim.qos import RECORDED_QOS

pytestmark = pytest.mark.ros  # message definitions come from the installed ROS interface packages

TOPICS = {"/clock": "rosgraph_msgs/msg/Clock", "/mms1/truth/odom": "nav_msgs/msg/Odometry"}


def _navloop(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "nodes.cli", *args], capture_output=True, text=True)


def _unclosed_bag(bag_dir: Path, n: int = 400) -> list[tuple[str, int, bytes]]:
    """A bag whose writer is dropped without close(); the messages written, in order."""
    rng = np.random.default_rng(3)
    writer = BagWriter(bag_dir, {"navloop.epoch": "2017-05-15T00:00:00"}, chunk_size=4096)
    for topic, type_name in TOPICS.items():
        writer.add_topic(topic, type_name, RECORDED_QOS)
    sent = []
    for k in range(n):
        topic = list(TOPICS)[k % 2]
        data = b"\x00\x01\x00\x00" + rng.bytes(int(rng.integers(20, 300)))
        writer.write(topic, 1_000_000_000 * (k + 1), data)
        sent.append((topic, 1_000_000_000 * (k + 1), data))
    writer._file.flush()  # what the kernel holds when the process is killed
    writer._file.close()
    return sent


def _check_valid(bag_dir: Path, sent: list[tuple[str, int, bytes]]) -> int:
    """The bag reads in both readers; its messages are a prefix of ``sent``; their number."""
    mcap_path = next(bag_dir.glob("*_0.mcap"))
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        got = [(ch.topic, m.log_time, m.data) for _, ch, m in reader.iter_messages(log_time_order=False)]
    assert summary.statistics.message_count == len(got)
    assert got == sent[: len(got)]
    via_rosbags = [(t, ns, bytes(d)) for t, _, ns, d in raw_messages(bag_dir)]
    assert via_rosbags == got
    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == len(got)
    assert info["custom_data"]["navloop.epoch"] == "2017-05-15T00:00:00"
    return len(got)


def test_recover_keeps_every_complete_chunk_wherever_the_file_is_cut(tmp_path: Path) -> None:
    sent = _unclosed_bag(tmp_path / "whole")
    whole = tmp_path / "whole" / "whole_0.mcap"
    size = whole.stat().st_size
    first = tmp_path / "first"
    shutil.copytree(tmp_path / "whole", first)
    recover(first)
    with open(first / "whole_0.mcap", "rb") as f:  # the navloop metadata (epoch) is written before it
        first_chunk = make_reader(f).get_summary().chunk_indexes[0].chunk_start_offset
    kept = []
    for cut in sorted({size, size - 1, *np.linspace(first_chunk, size - 2, 14).astype(int).tolist()}):
        bag = tmp_path / f"cut{cut}"
        bag.mkdir()
        (bag / f"cut{cut}_0.mcap").write_bytes(whole.read_bytes()[:cut])
        result = recover(bag)
        assert result.repaired
        kept.append(_check_valid(bag, sent))
        again = recover(bag)
        assert not again.repaired and sum(again.counts.values()) == kept[-1]
    assert kept == sorted(kept) and kept[-1] > 0.9 * len(sent)  # a longer file never loses messages


def test_recover_after_an_interrupted_recovery(tmp_path: Path) -> None:
    """A recovery that ran out of space while writing the index: running it again finishes the job."""
    sent = _unclosed_bag(tmp_path / "b")
    path = tmp_path / "b" / "b_0.mcap"
    n = sum(recover(tmp_path / "b").counts.values())
    data = path.read_bytes()
    for cut in (len(data) - 8, len(data) - 200):  # footer or summary missing
        path.write_bytes(data[:cut])
        (tmp_path / "b" / "metadata.yaml").unlink()
        assert recover(tmp_path / "b").repaired
        assert _check_valid(tmp_path / "b", sent) == n


def test_recover_command_lines(tmp_path: Path) -> None:
    sent = _unclosed_bag(tmp_path / "ok")
    path = tmp_path / "ok" / "ok_0.mcap"
    path.write_bytes(path.read_bytes()[:-100])
    (tmp_path / "ok" / "metadata.yaml").write_text("stale: from before the cut\n")  # a lying leftover
    out = _navloop("recover", str(tmp_path / "ok"))
    assert out.returncode == 0, out.stderr
    assert "recovered" in out.stdout and "cut off" in out.stdout
    assert _check_valid(tmp_path / "ok", sent) > 0
    out = _navloop("recover", str(tmp_path / "ok"))
    assert out.returncode == 0 and "nothing to repair" in out.stdout

    junk = tmp_path / "junk"
    junk.mkdir()
    (junk / "junk_0.mcap").write_bytes(os.urandom(5000))
    out = _navloop("recover", str(junk))
    assert out.returncode == 2
    assert out.stderr.strip().splitlines() == [
        f"navloop recover: {junk / 'junk_0.mcap'}: not an MCAP file (no MCAP magic at the start)"
    ]
    empty = tmp_path / "empty"
    empty.mkdir()
    out = _navloop("recover", str(empty))
    assert out.returncode == 2 and "no *_0.mcap" in out.stderr


def test_a_file_left_by_an_older_recover_is_taken_back(tmp_path: Path) -> None:
    sent = _unclosed_bag(tmp_path / "old")
    path = tmp_path / "old" / "old_0.mcap"
    shutil.move(path, path.with_name(path.name + ".damaged"))
    assert recover(tmp_path / "old").repaired
    assert _check_valid(tmp_path / "old", sent) > 0
