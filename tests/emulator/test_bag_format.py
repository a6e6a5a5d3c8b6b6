"""Bags open with both rosbags and the mcap reader and carry what ROS 2 tools and Foxglove expect."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader

from nodes.bag.msgdefs import message_definition, msg_text, type_hash

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def test_mcap_layout(base_run: Path) -> None:
    mcap_path = base_run / f"{base_run.name}_0.mcap"
    with open(mcap_path, "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        summary = reader.get_summary()
        assert header.profile == "ros2"
        assert summary.statistics.message_count > 0 and summary.chunk_indexes
        assert all(ci.compression == "zstd" for ci in summary.chunk_indexes)
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert channel.message_encoding == "cdr" and schema.encoding == "ros2msg"
            assert schema.data.decode() == message_definition(schema.name)
            assert schema.data.decode().startswith(msg_text(schema.name))
            assert channel.metadata["topic_type_hash"] == type_hash(schema.name).strip()
            assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
            qos = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert qos[0]["reliability"] == "reliable" and qos[0]["history"] == "keep_all"
        names = [m.name for m in reader.iter_metadata()]
        assert "rosbag2" in names and "navloop" in names
        n = sum(1 for _ in reader.iter_messages())
    assert n == summary.statistics.message_count


def test_metadata_yaml(base_run: Path) -> None:
    info = yaml.safe_load((base_run / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == [f"{base_run.name}_0.mcap"]
    assert info["custom_data"]["navloop.epoch"].startswith("2017-05-15T00:00:00")
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert topics["/mms1/truth/odom"]["message_count"] == 361
    assert topics["/mms1/truth/odom"]["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
    assert sum(t["message_count"] for t in topics.values()) == info["message_count"]
