"""``navloop env``: the environment a ROS 2 process of your own needs to join a navloop run.

Prints ``export`` lines for a POSIX shell: ``eval "$(navloop env --domain 150)"``. They select the run's
ROS domain and navloop's transport (shared memory only by default); rclpy, ``ros2`` and any Fast DDS
program then see the run's topics. Your process keeps Fast DDS's own participant lease (20 s), so a run
stops sending to it within 20 s if it dies; pausing it longer than that can lose it messages.
"""

from __future__ import annotations

import argparse
import shlex


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from nodes.launch.command import add_network_option

    parser.add_argument(
        "--domain", type=int, help="the run's ROS domain (default: ROS_DOMAIN_ID, as navloop run prints it)"
    )
    add_network_option(parser)


def run(args: argparse.Namespace) -> int:
    from nodes.errors import UserError
    from nodes.launch.command import apply_network
    from nodes.rosenv import domain_id, join_variables

    mode = apply_network(args)
    if args.domain is None:
        try:
            domain = domain_id()
        except ValueError as exc:
            raise UserError(str(exc)) from None
        if not domain:
            raise UserError("--domain: give the run's ROS domain (navloop run prints it as it starts)")
    else:
        domain = args.domain
    if not 0 <= domain <= 232:
        raise UserError(f"--domain {domain}: outside 0..232")
    for key, value in join_variables(domain, mode).items():
        print(f"export {key}={shlex.quote(value)}")
    print("unset ROS_LOCALHOST_ONLY FASTRTPS_DEFAULT_PROFILES_FILE")
    return 0
