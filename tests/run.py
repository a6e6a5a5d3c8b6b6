"""Run navloop's test suite isolated from every network and from other runs.

- as root with ``unshare`` and ``ip`` available: inside a private network namespace with only ``lo`` up,
  so no DDS packet can leave this machine whatever a test does;
- ``tests/conftest.py`` locks a ROS domain of 1..100 for the session (machine-wide, like the launcher's),
  and every ``navloop run`` of a test locks its own;
- ``--load N`` keeps N CPU-bound processes busy for the whole session, to check that the suite holds on a
  loaded machine (its waits follow progress, not the clock): ``--load 2`` keeps both cores of a 2-core
  machine busy;
- pytest's "no tests collected" (exit 5) counts as a failure.

Usage: ``python tests/run.py [--load N] [pytest arguments]``.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys

HOG = "while True: pass"


def _isolated_command(cmd: list[str], env: dict[str, str]) -> list[str]:
    if os.geteuid() != 0 or not (shutil.which("unshare") and shutil.which("ip")) or env.get("NAVLOOP_NETNS"):
        print("tests/run.py: not root or no unshare/ip: running without a private network namespace")
        return cmd
    env["NAVLOOP_NETNS"] = "private"
    return ["unshare", "-n", "--", "sh", "-c", 'ip link set lo up && exec "$@"', "sh", *cmd]


def _load(argv: list[str]) -> tuple[int, list[str]]:
    """(N of ``--load N``, the other arguments)."""
    if "--load" not in argv:
        return 0, argv
    i = argv.index("--load")
    try:
        n = int(argv[i + 1])
    except (IndexError, ValueError):
        sys.exit("tests/run.py: --load needs a number of CPU-bound processes, e.g. --load 2")
    return n, argv[:i] + argv[i + 2 :]


def main(argv: list[str]) -> int:
    n_hogs, argv = _load(argv)
    env = dict(os.environ)
    env.setdefault("MPLBACKEND", "Agg")
    cmd = _isolated_command([sys.executable, "-m", "pytest", *argv], env)
    hogs = [subprocess.Popen([sys.executable, "-c", HOG]) for _ in range(n_hogs)]
    if hogs:
        print(
            f"tests/run.py: {n_hogs} CPU-bound processes keep the cores busy (pids {[h.pid for h in hogs]})"
        )
    try:
        rc = subprocess.call(cmd, env=env, cwd=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    if rc == 5:
        print("tests/run.py: pytest collected no tests: that is a failure")
        return 1
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
