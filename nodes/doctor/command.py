"""``navloop doctor``: print the ROS 2 environment and prove a two-process loopback exchange works."""

from __future__ import annotations

import argparse
import os
import sys


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from nodes.launch.command import add_network_option

    parser.add_argument("--pings", type=int, default=50, help="round trips in the self-test (default 50)")
    parser.add_argument(
        "--timeout", type=float, default=15.0, help="self-test timeout in seconds (default 15)"
    )
    add_network_option(parser)
    parser.add_argument(
        "--clean", action="store_true", help="remove the stale Fast DDS shared-memory files it lists"
    )


def _fail(reason: str) -> int:
    print(f"navloop doctor: FAIL: {reason}", file=sys.stderr)
    return 1


def _ros_versions() -> tuple[str, str, str]:
    """(rclpy version, distro, where it comes from)."""
    from importlib import metadata

    import rclpy

    for dist in ("ros-jazzy-rclpy", "ros-rclpy"):
        try:
            return metadata.version(dist), "jazzy", f"PyPI wheels ({dist})"
        except metadata.PackageNotFoundError:
            continue
    distro = os.environ.get("ROS_DISTRO", "unknown")
    return (
        getattr(rclpy, "__version__", "unknown"),
        distro,
        f"ROS install ({os.path.dirname(rclpy.__file__)})",
    )


TRANSPORT = {
    "shm": "shared memory only (no IPv4/IPv6 socket)",
    "loopback": "UDPv4, sending to 127.0.0.1 only",
    "subnet": "UDPv4 on every interface + shared memory  <- traffic may leave this machine",
}


def _shm_report(clean: bool) -> None:
    from nodes.launch import shm

    stale = shm.stale()
    size = shm.size_bytes(stale)
    if clean and stale:
        removed = shm.remove(stale)
        print(
            f"shared memory    {len(stale)} stale Fast DDS segments/ports ({size / 1e6:.1f} MB): removed {removed} files"
        )
    elif stale:
        print(
            f"shared memory    {len(stale)} stale Fast DDS segments/ports in {shm.SHM_DIR} ({size / 1e6:.1f} MB, "
            "left by killed processes): navloop doctor --clean removes them"
        )
    else:
        print(f"shared memory    no stale Fast DDS segments in {shm.SHM_DIR}")


def _sockets_report() -> None:
    from nodes.doctor.procnet import inet_sockets, navloop_processes

    holders = {pid: inet_sockets(pid) for pid in navloop_processes() if pid != os.getpid()}
    holders = {pid: socks for pid, socks in holders.items() if socks}
    for pid, socks in holders.items():
        print(f"inet sockets     navloop process {pid}: {', '.join(socks)}")
    if not holders:
        print("inet sockets     none held by running navloop processes")


def run(args: argparse.Namespace) -> int:
    from nodes.doctor.interfaces import dds_interfaces, list_interfaces
    from nodes.launch.command import apply_network
    from nodes.rosenv import discovery_range, domain_id

    try:
        mode = apply_network(args)
    except Exception as exc:
        return _fail(str(exc))

    try:
        version, distro, origin = _ros_versions()
        from rclpy.utilities import get_rmw_implementation_identifier
    except ImportError as exc:
        return _fail(
            f"cannot import rclpy ({exc}); install with pip install -e '.[ros]' or source ROS 2 Jazzy"
        )
    try:
        dom = domain_id()
    except ValueError as exc:
        return _fail(str(exc))
    rng = discovery_range()
    print(f"rclpy            {version} (ROS 2 {distro}, {origin})")
    print(f"RMW              {get_rmw_implementation_identifier()}")
    print(f"ROS_DOMAIN_ID    {dom}")
    print(f"network          {mode}: {TRANSPORT[mode]}")
    print(f"discovery range  {rng}")
    profile = os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE", "")
    if profile:
        from nodes.rosenv import FASTDDS_PROFILE

        mine = (
            "" if os.path.samefile(profile, FASTDDS_PROFILE) else "  <- yours: it may choose other transports"
        )
        print(f"Fast DDS profile {profile}{mine}")
    peers = os.environ.get("ROS_STATIC_PEERS", "")
    if peers:
        print(f"static peers     {peers}")
    interfaces = list_interfaces()
    used = [] if mode == "shm" else dds_interfaces(rng, interfaces)
    print(
        "DDS interfaces   "
        + (", ".join(f"{i.name} ({' '.join(i.addresses) or 'no address'})" for i in used) or "none")
    )
    others = [i.name for i in interfaces if i not in used]
    if others:
        print(f"not used         {', '.join(others)}")

    from nodes.doctor.selftest import run_selftest

    _shm_report(args.clean)
    _sockets_report()
    result = run_selftest(n_pings=args.pings, timeout_s=args.timeout)
    if not result.ok:
        return _fail(f"loopback self-test: {result.reason}")
    rtts = sorted(result.round_trips_ms)
    print(
        f"self-test        ok: {len(rtts)} round trips between two processes, discovery {result.discovery_s:.2f} s, "
        f"round trip median {result.median_ms:.3f} ms (min {rtts[0]:.3f}, max {rtts[-1]:.3f})"
    )
    print(f"self-test inet   {', '.join(result.sockets) or 'none'}")
    if mode == "shm" and result.sockets:
        return _fail(
            f"network shm, yet the self-test processes held inet sockets: {', '.join(result.sockets)}"
        )
    return 0
