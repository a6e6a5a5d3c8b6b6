"""The ROS 2 environment navloop runs under: safe discovery defaults and child-process environments.

Hard rule: DDS discovery never leaves this machine unless the user explicitly overrides
``ROS_AUTOMATIC_DISCOVERY_RANGE``. The PyPI ROS wheels install a ``.pth`` hook that re-executes every
Python process once to set ``LD_LIBRARY_PATH``; children started with :func:`child_env` inherit the
finished environment, so they skip that second start-up.
"""

from __future__ import annotations

import os
from collections.abc import Mapping

SAFE_DEFAULTS = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
# Fast DDS tuning (prompt retransmission of lost samples; see the file's comment)
FASTDDS_PROFILE = os.path.join(os.path.dirname(__file__), "sim", "fastdds_profile.xml")
_BOOTSTRAP_DONE = "_ROS_WHEELS_BOOTSTRAP_COMPLETE"


def apply_safe_defaults(env: dict[str, str] | os._Environ = os.environ) -> None:
    """Set the safe defaults in ``env`` (the process environment by default) where not already set."""
    for key, value in {**SAFE_DEFAULTS, "FASTRTPS_DEFAULT_PROFILES_FILE": FASTDDS_PROFILE}.items():
        env.setdefault(key, value)


def init_rclpy(**kwargs) -> None:
    """``rclpy.init(**kwargs)`` after the safe defaults: every navloop process starts rclpy this way."""
    apply_safe_defaults()
    import rclpy

    rclpy.init(**kwargs)


def child_env(
    overrides: Mapping[str, str] | None = None, base: Mapping[str, str] | None = None
) -> dict[str, str]:
    """Environment for a navloop child process: ``base`` (this process's) + safe defaults + ``overrides``."""
    env = dict(os.environ if base is None else base)
    apply_safe_defaults(env)
    env.update(overrides or {})
    return env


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
