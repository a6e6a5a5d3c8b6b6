"""One ROS domain per run: two navloop runs on one machine must never hear each other.

A run takes its domain from ``--domain`` or ``ROS_DOMAIN_ID`` when the user names one, else a free one
of DOMAINS; "free" means no other navloop run holds its lock file (``flock``, released by the kernel
when the last process holding it ends, also on a crash). The search starts at an offset taken from the
process id, so that runs started together rarely try the same domain, and so that a domain just
released (whose DDS traffic may still be draining) is not the next one taken. The launcher passes the lock to every
node it starts, so a domain stays taken while any process of its run is alive.

The locks live in ``/dev/shm``: Fast DDS's shared-memory transport meets every process that shares
that directory, across network namespaces, so the domain must be unique among them, not only within
one network namespace.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

from nodes.errors import UserError
from nodes.rosenv import locks_dir

DOMAINS = range(101, 200)  # clear of 0 (everyone's default) and of the test suite's 1..100


def lock_dir() -> Path:
    """Where the domain locks live: beside the shared-memory segments they keep apart."""
    return locks_dir()


class DomainLock:
    def __init__(self, domain: int, handle) -> None:
        self.domain = domain
        self._handle = handle

    def fileno(self) -> int:
        """The locked file's descriptor: a child that inherits it keeps the domain taken."""
        return self._handle.fileno()

    def release(self) -> None:
        self._handle.close()


def _try_lock(domain: int) -> DomainLock | None:
    path = lock_dir() / f"{domain}.lock"
    handle = open(path, "a+")  # noqa: SIM115  (held for the run's lifetime)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return None
    if path.stat().st_mode & 0o666 != 0o666:
        os.chmod(path, 0o666)
    handle.seek(0)
    handle.truncate()
    handle.write(str(os.getpid()))
    handle.flush()
    return DomainLock(domain, handle)


def holder(domain: int) -> str:
    """The pid written by the run that holds ``domain`` (for messages), or ''."""
    try:
        return (lock_dir() / f"{domain}.lock").read_text().strip()
    except OSError:
        return ""


def acquire_domain(
    env: dict[str, str] = os.environ, domain: int | None = None, domains: range = DOMAINS
) -> DomainLock:
    """Lock the run's ROS domain: ``domain``, else the user's ``ROS_DOMAIN_ID`` if set, else a free
    one of ``domains``."""
    from nodes.rosenv import domain_id

    if domain is None and env.get("ROS_DOMAIN_ID", "").strip():
        try:
            domain = domain_id(env)
        except ValueError as exc:
            raise UserError(str(exc)) from None
    if domain is not None:
        if not 0 <= domain <= 232:
            raise UserError(f"ROS domain {domain}: outside 0..232")
        lock = _try_lock(domain)
        if lock is None:
            pid = holder(domain)
            raise UserError(
                f"ROS domain {domain} is in use by another navloop run on this machine"
                f"{f' (pid {pid})' if pid else ''}; choose another"
            )
        return lock
    start = os.getpid() % len(domains)
    for k in range(len(domains)):
        lock = _try_lock(domains[(start + k) % len(domains)])
        if lock is not None:
            return lock
    raise UserError(
        f"no free ROS domain in {domains.start}..{domains.stop - 1}: too many navloop runs at once"
    )
