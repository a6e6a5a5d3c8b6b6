"""Several nodes in one process (``navloop run --compose``), as ROS 2 composes components.

    python -m nodes.sim.compose -m nodes.roles.truth_world --ros-args -r __ns:=/mms1 -p ... \\
                                -m nodes.roles.navigator --ros-args ...

Each ``-m MODULE ARGS...`` is one node, with the arguments ``python -m MODULE ARGS...`` would give it
alone. The nodes share one rclpy context (one DDS participant) and one executor, and stop together
(``nodes.sim.node.run_nodes``): signals, the start-up handshake, flow control and the CPU split (one for
the process) are those of a single node. Messages between them go by ``nodes.sim.bus`` (a direct
call, as rclcpp's intra-process communication), by DDS to and from the other processes.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

SEPARATOR = "-m"


def members(argv: Sequence[str]) -> list[tuple[str, list[str]]]:
    """(module, its arguments) of each node of a command line (``argv`` without the program name)."""
    out: list[tuple[str, list[str]]] = []
    for arg in argv:
        if arg == SEPARATOR:
            out.append(("", []))
        elif not out:
            raise SystemExit(f"nodes.sim.compose: {arg!r}: expected -m MODULE first")
        elif not out[-1][0]:
            out[-1] = (arg, [])
        else:
            out[-1][1].append(arg)
    if not out or not all(module for module, _ in out):
        raise SystemExit("nodes.sim.compose: usage: -m MODULE [ARGS...] [-m MODULE [ARGS...]]...")
    return out


def node_class(module: str) -> type:
    """The SimNode class that ``python -m module`` runs (a spacecraft role or a run-wide node)."""
    import importlib

    from nodes.roles import RUN_NODES, SPACECRAFT_ROLES
    from nodes.sim.node import ModelNode

    for role in SPACECRAFT_ROLES.values():
        if role.node == module:
            return ModelNode.of(role.model_class())
    if module not in RUN_NODES:
        raise KeyError(
            f"{module}: not a node a composed process runs ({', '.join(RUN_NODES)} or a spacecraft role)"
        )
    name, _, cls = RUN_NODES[module].partition(":")
    return getattr(importlib.import_module(name), cls)


def namespace_of(args: Sequence[str]) -> str:
    """The namespace a node's ROS arguments give it (``-r __ns:=/mms1``), "/" without one."""
    for arg in args:
        if arg.startswith("__ns:="):
            return arg.removeprefix("__ns:=")
    return "/"


def main(argv: Sequence[str] | None = None) -> int:
    from nodes.sim.bus import LocalBus
    from nodes.sim.node import run_nodes

    nodes = members(sys.argv[1:] if argv is None else argv)
    try:
        classes = [(node_class(module), [module, *args]) for module, args in nodes]
    except KeyError as exc:
        raise SystemExit(f"nodes.sim.compose: {exc.args[0]}") from None
    names = [f"{namespace_of(args).rstrip('/')}/{cls.role}" for cls, args in classes]
    return run_nodes(classes, bus=LocalBus(names))


if __name__ == "__main__":
    raise SystemExit(main())
