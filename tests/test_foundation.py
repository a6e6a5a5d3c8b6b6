"""The command line, the ROS environment defaults, the doctor and the random streams."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
from progress_wait import navloop

from nodes.rng import component_rng
from nodes.rosenv import child_env, discovery_range, domain_id, network


def _navloop(*args: str, env: dict[str, str] | None = None) -> subprocess.CompletedProcess:
    return navloop(*args, env=env or dict(os.environ))


def test_network_modes_decide_transport_and_range() -> None:
    env = child_env(base={"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_LOCALHOST_ONLY": "1"})
    # shared memory only; LOCALHOST would make rmw add a UDP transport, so the user's range is replaced
    assert (
        env["FASTDDS_BUILTIN_TRANSPORTS"] == "SHM"
        and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    )
    assert "ROS_LOCALHOST_ONLY" not in env and env["NAVLOOP_NETWORK"] == "shm"
    env = child_env(base={"NAVLOOP_NETWORK": "loopback", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert (env["FASTDDS_BUILTIN_TRANSPORTS"], env["ROS_AUTOMATIC_DISCOVERY_RANGE"]) == ("UDPv4", "LOCALHOST")
    env = child_env(base={"NAVLOOP_NETWORK": "subnet"})
    assert (env["FASTDDS_BUILTIN_TRANSPORTS"], env["ROS_AUTOMATIC_DISCOVERY_RANGE"]) == ("DEFAULT", "SUBNET")
    assert (
        child_env(base={"FASTRTPS_DEFAULT_PROFILES_FILE": "/mine.xml"})["FASTRTPS_DEFAULT_PROFILES_FILE"]
        == "/mine.xml"
    )
    with pytest.raises(ValueError, match="NAVLOOP_NETWORK='wifi'"):
        network({"NAVLOOP_NETWORK": "wifi"})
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
    assert _range_seen_by(navloop_command) == "SYSTEM_DEFAULT"


@pytest.mark.ros
def test_rclpy_started_by_navloop_gets_the_default() -> None:
    code = "from nodes.rosenv import init_rclpy; import rclpy; init_rclpy(); rclpy.shutdown()"
    assert _range_seen_by(code) == "SYSTEM_DEFAULT"


def test_env_prints_what_a_node_needs_to_join() -> None:
    out = _navloop("env", "--domain", "150")
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines() == [
        "export ROS_DOMAIN_ID=150",
        "export FASTDDS_BUILTIN_TRANSPORTS=SHM",
        "export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT",
        "unset ROS_LOCALHOST_ONLY FASTRTPS_DEFAULT_PROFILES_FILE",
    ]
    out = _navloop("env", "--domain", "150", "--network", "loopback")
    assert "export FASTDDS_BUILTIN_TRANSPORTS=UDPv4" in out.stdout
    out = _navloop("env", "--domain", "300")
    assert out.returncode == 2 and out.stderr.strip() == "navloop env: --domain 300: outside 0..232"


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
    assert "network          shm: shared memory only" in out.stdout
    assert "self-test inet   none" in out.stdout  # the two processes held no IPv4/IPv6 socket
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


@pytest.mark.ros
def test_string_parameters_reach_the_node_as_strings() -> None:
    """A run id such as 2481085759e6 (hex digits) once arrived as a float and killed every node."""
    import rclpy

    from nodes.launch.graph import Process

    values = {"run_id": "2481085759e6", "scenario": "/tmp/a b/it's.yaml", "nodes": ["12", "/mms1/geons"]}
    argv = Process("nodes.x", "/probe", "/ns", values).argv("python")
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("probe", cli_args=argv[argv.index("--ros-args") :], context=context)
        got = {k: node.declare_parameter(k, [""] if k == "nodes" else "").value for k in values}
        node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    assert got == values
