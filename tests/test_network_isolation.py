"""navloop's network modes keep DDS traffic on this machine unless asked, and the check would catch a leak.

In a private network namespace that also holds a veth pair with a private address (the project's own
test host), the doctor's two-process exchange runs under navloop's default (shared memory only), under
``NAVLOOP_NETWORK=loopback`` and under ``subnet``; the veth transmit counter must stay at 0 for the first
two and grow for the third. The counter is read with ``ip -s -j link`` inside the namespace (sysfs would show the
outer one). IPv6 is disabled and the link left to settle first, so the kernel's own chatter is not counted.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap

import pytest

pytestmark = [pytest.mark.ros, pytest.mark.netns]

NETNS_OK = os.geteuid() == 0 and shutil.which("unshare") and shutil.which("ip")

PROBE = textwrap.dedent(
    """
    set -e
    for f in /proc/sys/net/ipv6/conf/*/disable_ipv6; do echo 1 > "$f"; done
    ip link set lo up
    ip link add nlveth0 type veth peer name nlveth1
    ip addr add 10.213.7.1/24 dev nlveth0
    ip link set nlveth0 up
    ip link set nlveth1 up
    # wait for the carrier (the pair comes up asynchronously) rather than for a fixed time
    i=0; until ip link show nlveth0 | grep -q "state UP"; do i=$((i+1)); [ $i -lt 600 ]; sleep 0.05; done
    ip -s -j link show nlveth0
    "$@" >&2
    ip -s -j link show nlveth0
    """
)


def _tx_packets_during_exchange(network: str | None) -> int:
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "NAVLOOP_NETWORK")}
    if network:
        env["NAVLOOP_NETWORK"] = network
    selftest = [sys.executable, "-m", "nodes.doctor.selftest", "--pings", "20"]
    out = subprocess.run(
        ["unshare", "-n", "--", "sh", "-c", PROBE, "sh", *selftest],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    before, after = (json.loads(line)[0] for line in out.stdout.strip().splitlines())
    assert "ok=True" in out.stderr, out.stderr
    return after["stats64"]["tx"]["packets"] - before["stats64"]["tx"]["packets"]


@pytest.mark.skipif(not NETNS_OK, reason="needs root, unshare and ip to build a private network namespace")
def test_default_and_loopback_send_nothing_on_other_interfaces() -> None:
    assert _tx_packets_during_exchange(None) == 0
    assert _tx_packets_during_exchange("loopback") == 0


@pytest.mark.skipif(not NETNS_OK, reason="needs root, unshare and ip to build a private network namespace")
def test_subnet_discovery_would_be_caught() -> None:
    assert _tx_packets_during_exchange("subnet") > 0
