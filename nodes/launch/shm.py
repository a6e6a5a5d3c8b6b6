"""Fast DDS's shared-memory files in ``/dev/shm``: which are in use, which are left over.

Fast DDS keeps, per participant, a segment ``fastrtps_<16 hex>`` with a lock file ``<segment>_el``
that its owner holds locked while alive; per listening port, ``fastrtps_port<N>`` with
``fastrtps_port<N>_el`` (unicast, one listener) or ``_sl`` (multicast, shared listeners) locked by the
listeners, and a semaphore ``sem.fastrtps_port<N>_mutex``. A process killed with SIGKILL leaves its
files behind (and a port's file can outlive its lock file). A file set is *stale* when no live process
has it mapped and nobody holds its lock file: no process can use it any more, so removing it is safe for
everyone.
"""

from __future__ import annotations

import fcntl
import re
from pathlib import Path

SHM_DIR = Path("/dev/shm")
_SEGMENT = re.compile(r"^fastrtps_(?:[0-9a-f]{16}|port\d{1,5})$")
_LOCK_SUFFIXES = ("_el", "_sl")


def in_use() -> set[str]:
    """Every segment or port some live process has mapped."""
    names: set[str] = set()
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit():
            names |= mapped_segments(int(proc.name))
    return names


def mapped_segments(pid: int) -> set[str]:
    """Names of the Fast DDS segments and ports process ``pid`` has mapped (empty if it is gone)."""
    try:
        maps = Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return set()
    names = set()
    for line in maps.splitlines():
        path = line.rpartition(" ")[2]
        if path.startswith(f"{SHM_DIR}/"):
            name = path[len(str(SHM_DIR)) + 1 :]
            if _SEGMENT.match(name):
                names.add(name)
    return names


def _locked(path: Path) -> bool:
    """Whether some process holds a lock on ``path`` (our own exclusive attempt fails)."""
    try:
        with open(path, "rb") as f:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    except OSError:
        return False  # gone meanwhile, or unreadable: nobody's lock we could see
    return False


def _files(name: str) -> list[Path]:
    """Every file of a segment or port."""
    files = [SHM_DIR / name, *(SHM_DIR / f"{name}{s}" for s in _LOCK_SUFFIXES)]
    if name.startswith("fastrtps_port"):
        files.append(SHM_DIR / f"sem.{name}_mutex")
    return [f for f in files if f.exists()]


def _is_stale(name: str, mapped: set[str]) -> bool:
    locks = [SHM_DIR / f"{name}{s}" for s in _LOCK_SUFFIXES]
    return (SHM_DIR / name).exists() and name not in mapped and not any(_locked(lk) for lk in locks)


def stale(names: set[str] | None = None) -> list[str]:
    """The stale ones among ``names`` (default: every Fast DDS segment and port in /dev/shm)."""
    if names is None:
        try:
            names = {p.name for p in SHM_DIR.iterdir() if _SEGMENT.match(p.name)}
        except OSError:
            return []
    mapped = in_use()
    return sorted(n for n in names if _is_stale(n, mapped))


def size_bytes(names: list[str]) -> int:
    return sum(f.stat().st_size for n in names for f in _files(n))


def remove(names: list[str]) -> int:
    """Remove the files of stale segments and ports (checked again just before); how many were removed."""
    removed = 0
    for name in stale(set(names)):
        for f in _files(name):
            try:
                f.unlink()
            except FileNotFoundError:
                continue
            removed += 1
    return removed
