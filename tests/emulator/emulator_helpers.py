"""Helpers of the emulator tests: running navloop, comparing bags message by message."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from msgs_py.contract import PROGRESS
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
    records carry the recorder's own view of arrival, which is timing)."""
    out: dict[str, list[bytes]] = {}
    for topic, _, _, data in raw_messages(bag):
        if topic != PROGRESS.name:
            out.setdefault(topic, []).append(bytes(data))
    return out
