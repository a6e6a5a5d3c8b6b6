"""Test-session isolation: own ROS domain and loopback-only discovery, even when pytest is run directly."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).with_name("support")))  # helpers shared by the tests: oracle, synthetic

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ.setdefault("MPLBACKEND", "Agg")


def _have_rclpy() -> bool:
    try:
        import rclpy  # noqa: F401
    except ImportError:
        return False
    return True


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if _have_rclpy():
        return
    skip = pytest.mark.skip(reason="rclpy is not importable (install '.[ros]' or source ROS 2 Jazzy)")
    for item in items:
        if "ros" in item.keywords:
            item.add_marker(skip)
