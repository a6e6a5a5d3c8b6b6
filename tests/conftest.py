"""Test-session isolation: a ROS domain of the session's own, even when pytest is run directly.

Fast DDS's shared-memory transport meets every process on this machine that uses the same domain,
across network namespaces, so the session locks a free domain of 1..100 machine-wide (the launcher's
lock, ``nodes.launch.domain``) unless ``ROS_DOMAIN_ID`` is set. Processes the tests start directly use
it; every ``navloop run`` locks one of its own (the helpers leave ``ROS_DOMAIN_ID`` out of its
environment).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).with_name("support")))  # helpers shared by the tests: oracle, synthetic

os.environ.setdefault("MPLBACKEND", "Agg")
if not os.environ.get("ROS_DOMAIN_ID", "").strip():
    from nodes.launch.domain import acquire_domain

    _SESSION_DOMAIN = acquire_domain(domains=range(1, 101))  # held until the session's process ends
    os.environ["ROS_DOMAIN_ID"] = str(_SESSION_DOMAIN.domain)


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
