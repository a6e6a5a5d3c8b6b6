"""Helpers of the emulator tests: running navloop, comparing bags message by message."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from msgs_py.codec import Codec
from msgs_py.contract import DIAGNOSTICS, PROGRESS, split_topic
from nodes.bag.reader import raw_messages

SCENARIO = Path(__file__).with_name("short_mms1.yaml")


def navloop(*args: str, timeout: float = 240, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "nodes.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=env or os.environ,
    )


def messages_by_topic(bag: Path) -> dict[str, list[bytes]]:
    """Every message's CDR bytes per topic, in recorded order; flow-control progress left out (its
    records carry the recorder's own view of arrival, which is timing). A topic several nodes publish
    (diagnostics) is split by node: the order between publishers is arrival order, timing too."""
    out: dict[str, list[bytes]] = {}
    names = Codec((0, 0))
    for topic, _, _, data in raw_messages(bag):
        if topic == PROGRESS.name:
            continue
        if split_topic(topic)[1] == DIAGNOSTICS.name:
            topic = f"{topic} {names.from_diagnostics(data).node}"
        out.setdefault(topic, []).append(bytes(data))
    return out
