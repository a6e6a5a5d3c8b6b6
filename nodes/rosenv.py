"""The ROS 2 environment navloop runs under: the network mode, and child-process environments.

Hard rule: DDS traffic never leaves this machine unless the user asks for it. navloop's network mode
(``NAVLOOP_NETWORK``, or ``--network`` on the commands that start ROS processes) decides how its
processes talk:

- ``shm`` (default): Fast DDS's shared-memory transport only. No process opens an IPv4/IPv6 socket, so
  nothing can be sent on any network, whatever the interfaces. The discovery range is SYSTEM_DEFAULT
  because rmw_fastrtps's LOCALHOST range adds a UDP transport bound to 0.0.0.0 (its localhost peer).
  Processes meet through ``/dev/shm``, which network namespaces share: distinct runs need distinct
  ROS domains (``nodes.launch.domain`` locks them machine-wide).
- ``loopback``: UDPv4 only, discovery range LOCALHOST (for a node that cannot share this machine's
  ``/dev/shm``, e.g. in a container). Fast DDS binds its receive ports on 0.0.0.0 but sends only to
  127.0.0.1.
- ``subnet``: Fast DDS's default transports (UDPv4 + shared memory), discovery range SUBNET: traffic
  goes on every interface. Only on the user's explicit request (e.g. a node on another host).

Every navloop process also loads navloop's Fast DDS profile (``nodes/sim/fastdds_profile.xml``:
prompt retransmission, and participants that are never dropped for silence, so a paused process
rejoins its run) unless ``FASTRTPS_DEFAULT_PROFILES_FILE`` is set already.

The PyPI ROS wheels install a ``.pth`` hook that re-executes every Python process once to set
``LD_LIBRARY_PATH``; children started with :func:`child_env` inherit the finished environment, so they
skip that second start-up.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Mapping
from pathlib import Path

FASTDDS_PROFILE = os.path.join(os.path.dirname(__file__), "sim", "fastdds_profile.xml")
NETWORK_VAR = "NAVLOOP_NETWORK"
DEFAULT_NETWORK = "shm"
# network mode -> the variables that select it (Fast DDS's builtin transports, rmw's discovery range)
NETWORKS: dict[str, dict[str, str]] = {
    "shm": {"FASTDDS_BUILTIN_TRANSPORTS": "SHM", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT"},
    "loopback": {"FASTDDS_BUILTIN_TRANSPORTS": "UDPv4", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
    "subnet": {"FASTDDS_BUILTIN_TRANSPORTS": "DEFAULT", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},
}
_BOOTSTRAP_DONE = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"


def network(env: Mapping[str, str] = os.environ) -> str:
    """The network mode ``env`` asks for; ValueError naming the variable when it is not one."""
    mode = env.get(NETWORK_VAR, "").strip() or DEFAULT_NETWORK
    if mode not in NETWORKS:
        raise ValueError(f"{NETWORK_VAR}={mode!r}: not one of {', '.join(NETWORKS)}")
    return mode


def network_variables(mode: str) -> dict[str, str]:
    """What a process needs in its environment to talk in network mode ``mode``."""
    return {NETWORK_VAR: mode, **NETWORKS[mode]}


def apply_safe_defaults(env: dict[str, str] | os._Environ = os.environ) -> None:
    """Put the network mode's variables in ``env`` (the process environment by default), and navloop's
    Fast DDS profile unless one is set. The mode decides the transport and the discovery range: a
    ``ROS_AUTOMATIC_DISCOVERY_RANGE`` set by the user is replaced (``navloop doctor`` shows what is in
    force); ``ROS_LOCALHOST_ONLY`` (deprecated) would override the range, so it is removed."""
    try:
        mode = network(env)
    except ValueError:
        mode = DEFAULT_NETWORK  # reported by the commands (nodes.cli) before anything starts
    env.update(network_variables(mode))
    env.pop("ROS_LOCALHOST_ONLY", None)
    env.setdefault("FASTRTPS_DEFAULT_PROFILES_FILE", FASTDDS_PROFILE)


def init_rclpy(**kwargs) -> None:
    """``rclpy.init(**kwargs)`` after the safe defaults: every navloop process starts rclpy this way."""
    apply_safe_defaults()
    import rclpy

    rclpy.init(**kwargs)


def create_node(*args, **kwargs):
    """``rclpy.create_node`` one process at a time per domain.

    Fast DDS creates a context's participant with its first node, taking the first free participant
    id of the domain by opening that id's shared-memory ports. Participants created at the same
    instant on a loaded machine can both end up on one id, and one of them then never hears some of
    the others. So navloop's processes create their first node under a lock file beside the domain
    locks."""
    import rclpy

    with participant_creation(domain_id()):
        return rclpy.create_node(*args, **kwargs)


@contextlib.contextmanager
def participant_creation(domain: int):
    """Hold the domain's participant-creation lock (machine-wide, ``/dev/shm``) for the ``with`` body."""
    import fcntl

    directory = locks_dir()
    with open(directory / f"{domain}.participants", "a") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        yield


def locks_dir() -> Path:
    """navloop's lock files: in ``/dev/shm``, whose scope is the scope of Fast DDS's shared memory
    (every process that shares it, across network namespaces)."""
    base = Path("/dev/shm") if Path("/dev/shm").is_dir() else Path(tempfile.gettempdir())
    path = base / "navloop-domains"
    if not path.is_dir():
        path.mkdir(exist_ok=True)
        os.chmod(path, 0o1777)  # shared by every user's processes, like /tmp
    return path


def child_env(
    overrides: Mapping[str, str] | None = None, base: Mapping[str, str] | None = None
) -> dict[str, str]:
    """Environment for a navloop child process: ``base`` (this process's) + the network mode's
    variables + ``overrides``."""
    env = dict(os.environ if base is None else base)
    apply_safe_defaults(env)
    env.update(overrides or {})
    return env


def join_variables(domain: int, mode: str | None = None) -> dict[str, str]:
    """The variables another ROS 2 process (a user's own node, ``ros2 topic echo``) needs to join a
    navloop run on ``domain``. Its participant keeps Fast DDS's default 20-s lease, so a run drops it
    when it dies (a dead reader of a KEEP_ALL writer would otherwise hold that writer's history)."""
    return {"ROS_DOMAIN_ID": str(domain), **NETWORKS[mode or network()]}


def discovery_range(env: Mapping[str, str] = os.environ) -> str:
    """The discovery range a process started with ``env`` uses (rmw's own default is SUBNET)."""
    return env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET") or "SUBNET"


def domain_id(env: Mapping[str, str] = os.environ) -> int:
    """``ROS_DOMAIN_ID`` as an int (0 when unset); ValueError naming the variable when malformed."""
    raw = env.get("ROS_DOMAIN_ID", "").strip()
    if not raw:
        return 0
    try:
        value = int(raw)
    except ValueError:
        raise ValueError(f"ROS_DOMAIN_ID={raw!r} is not an integer") from None
    if not 0 <= value <= 232:
        raise ValueError(f"ROS_DOMAIN_ID={value} is outside 0..232")
    return value
