"""The command line, the ROS environment defaults, the doctor and the random streams."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from nodes.rng import component_rng
from nodes.rosenv import child_env, discovery_range, domain_id


def _navloop(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "nodes.cli", *args], capture_output=True, text=True, timeout=60, env=env
    )


def test_safe_default_and_user_override() -> None:
    assert child_env(base={})["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert (
        child_env(base={"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})["ROS_AUTOMATIC_DISCOVERY_RANGE"]
        == "SUBNET"
    )
    assert discovery_range({}) == "SUBNET"  # rmw's own default, which navloop never leaves in place


def _range_seen_by(code: str) -> str:
    """ROS_AUTOMATIC_DISCOVERY_RANGE after running ``code`` in a process that starts without it."""
    env = {k: v for k, v in os.environ.items() if k != "ROS_AUTOMATIC_DISCOVERY_RANGE"}
    code += "\nimport os; print(os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE', 'unset'))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return out.stdout.strip().splitlines()[-1]


def test_processes_apply_the_default_and_imports_do_not() -> None:
    assert _range_seen_by("import nodes.cli, nodes.sim.node, nodes.roles.geons.model") == "unset"
    navloop_command = "import contextlib, nodes.cli\nwith contextlib.suppress(SystemExit): nodes.cli.main(['-h'])"
    assert _range_seen_by(navloop_command) == "LOCALHOST"


@pytest.mark.ros
def test_rclpy_started_by_navloop_gets_the_default() -> None:
    code = "from nodes.rosenv import init_rclpy; import rclpy; init_rclpy(); rclpy.shutdown()"
    assert _range_seen_by(code) == "LOCALHOST"


def test_domain_id_validation() -> None:
    assert domain_id({"ROS_DOMAIN_ID": " 42 "}) == 42
    assert domain_id({}) == 0
    with pytest.raises(ValueError, match="ROS_DOMAIN_ID='x1'"):
        domain_id({"ROS_DOMAIN_ID": "x1"})
    with pytest.raises(ValueError, match="outside"):
        domain_id({"ROS_DOMAIN_ID": "300"})


@pytest.mark.ros
def test_doctor_passes_with_a_measured_round_trip() -> None:
    out = _navloop("doctor", "--pings", "10")
    assert out.returncode == 0, out.stderr
    assert "discovery range  LOCALHOST" in out.stdout
    line = next(ln for ln in out.stdout.splitlines() if ln.startswith("self-test"))
    median_ms = float(line.split("median ")[1].split(" ms")[0])
    assert 0.0 < median_ms < 100.0


@pytest.mark.ros
def test_doctor_fails_with_one_line_reason() -> None:
    out = _navloop("doctor", env={**os.environ, "ROS_DOMAIN_ID": "abc"})
    assert out.returncode != 0
    assert out.stderr.strip().splitlines() == ["navloop doctor: FAIL: ROS_DOMAIN_ID='abc' is not an integer"]


def test_component_streams_are_independent_and_reproducible() -> None:
    a1 = component_rng(7, "mms1", "uso_clock").standard_normal(5)
    assert np.array_equal(a1, component_rng(7, "mms1", "uso_clock").standard_normal(5))
    others = [
        component_rng(7, "mms2", "uso_clock"),
        component_rng(7, "mms1", "receiver"),
        component_rng(8, "mms1", "uso_clock"),
    ]
    for g in others:
        assert not np.allclose(a1, g.standard_normal(5))
