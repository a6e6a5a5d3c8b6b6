"""The nodes are thin adapters: every topic of the ROS run equals the models run alone, byte for byte."""

from __future__ import annotations

from pathlib import Path

import pytest
from emulator_helpers import SCENARIO, messages_by_topic

from msgs_py import contract
from msgs_py.codec import Codec
from nodes.launch.batch import run_models
from nodes.scenario import load_scenario

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_every_topic_equals_the_batch_run(base_run: Path) -> None:
    scenario = load_scenario(SCENARIO)
    batch = run_models(scenario, "mms1")
    recorded = messages_by_topic(base_run)
    codec = Codec(scenario.epoch.ros_stamp(), child_frame_id="mms1")
    for topic in contract.spacecraft_topics():
        # as the middleware sends them: the payload zero-padded to a multiple of 4 bytes
        ours = [_padded(topic.encode(codec, r)) for r in batch.records.get(topic.name, [])]
        if topic is contract.DIAGNOSTICS:  # split by node, as messages_by_topic does
            for node, messages in _by_node(codec, ours).items():
                assert messages == recorded[f"/mms1/{topic.name} {node}"], node
        else:
            assert ours == recorded.get(contract.topic_name("mms1", topic), []), topic.name
    assert len(batch.outputs) > 100 and len(batch.records[contract.DIAGNOSTICS.name]) > 5


def _padded(data: bytes) -> bytes:
    return data + bytes(-len(data) % 4)


def _by_node(codec: Codec, messages: list[bytes]) -> dict[str, list[bytes]]:
    out: dict[str, list[bytes]] = {}
    for data in messages:
        out.setdefault(codec.from_diagnostics(data).node, []).append(data)
    return out
