"""Faults a run must survive or report (#14): a paused node, a frozen one, a full disk.

Each run is paced (``--rate``) so that the fault lands while it is running; pacing never changes the
bag (simulated time does not depend on wall-clock time), so every bag is compared with the base run.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import signal
import sys
import time
from pathlib import Path

import pytest
from emulator_helpers import (
    SCENARIO,
    contiguous_truth,
    in_mount_namespace,
    messages_by_topic,
    run_processes,
    start_long_run,
    start_navloop,
    wait_for_sim,
    wait_until,
)

pytestmark = [pytest.mark.ros, pytest.mark.slow]
ROOT = os.geteuid() == 0
FREEZER = Path("/sys/fs/cgroup/freezer")
PAUSE_S = 25.0  # longer than Fast DDS's default participant lease (20 s)


def _node_pid(out: Path, run, role: str) -> int:
    pids = [
        p
        for p in run_processes(out, run)
        if f"nodes.roles.{role}\0".encode() in Path(f"/proc/{p}/cmdline").read_bytes()
    ]
    assert len(pids) == 1, pids
    return pids[0]


def _wait_for_line(run, text: str) -> None:
    wait_until(
        lambda: any(text in ln for ln in run.stdout) or run.proc.poll() is not None,
        lambda: len(run.stdout),
        what=f"a line with {text!r}",
    )
    assert any(text in ln for ln in run.stdout), run.output()


def test_a_node_paused_longer_than_the_dds_lease_resumes(base_run: Path, tmp_path: Path) -> None:
    """#14 item 1: SIGSTOP of a node for 20 s or more used to hang the run forever (Fast DDS dropped
    the silent participant after its 20-s lease; what was published before it was matched again never
    arrived). Now the run resumes and its bag is the base run's, and the watchdog says the node is
    stopped rather than failing the run."""
    out = tmp_path / "paused"
    run = start_navloop("run", str(SCENARIO), "--out", str(out), "--rate", "200", "--stall-timeout", "12")
    wait_for_sim(run, 0.1)
    pid = _node_pid(out, run, "truth_world")
    os.kill(pid, signal.SIGSTOP)
    stopped_at = time.monotonic()
    try:
        _wait_for_line(run, f"/mms1/truth_world (pid {pid}) is stopped (SIGSTOP or a debugger)")
        time.sleep(max(0.0, PAUSE_S - (time.monotonic() - stopped_at)))  # the fault: a 25-s pause
    finally:
        os.kill(pid, signal.SIGCONT)
    res = run.wait()
    assert res.returncode == 0, res.stdout + res.stderr
    assert messages_by_topic(out) == messages_by_topic(base_run)


@pytest.mark.skipif(
    not (ROOT and (FREEZER / "tasks").exists()), reason="needs root and the cgroup v1 freezer"
)
def test_the_watchdog_names_a_node_that_stops_making_progress(tmp_path: Path) -> None:
    """#14 item 1: a node that is not stopped by a signal but makes no progress (here: frozen by the
    cgroup freezer, as a deadlock or a lost message would leave it) stops the run with one line
    naming it, instead of a silent hang."""
    out = tmp_path / "frozen"
    run = start_long_run(out, "--rate", "100", "--stall-timeout", "10")
    wait_for_sim(run, 0.1)
    pid = _node_pid(out, run, "geons")
    cgroup = FREEZER / f"navloop_test_{os.getpid()}"
    cgroup.mkdir()
    try:
        (cgroup / "tasks").write_text(str(pid))
        (cgroup / "freezer.state").write_text("FROZEN")
        _wait_for_line(run, "navloop: STALLED: /mms1/geons made no progress for")
    finally:
        (cgroup / "freezer.state").write_text("THAWED")
        with contextlib.suppress(OSError):  # it may have exited already
            (FREEZER / "tasks").write_text(str(pid))
        cgroup.rmdir()
    res = run.wait()
    assert res.returncode == 1
    assert "with its inputs ready through" in res.stdout
    assert (
        res.stdout.strip()
        .splitlines()[-1]
        .startswith("navloop: FAILED: the run stalled (/mms1/geons made no progress")
    )
    assert run_processes(out) == []


@pytest.mark.skipif(
    not (ROOT and shutil.which("unshare")), reason="needs root and unshare to mount a small disk"
)
def test_a_full_disk_stops_the_run_with_one_line_and_a_valid_bag(tmp_path: Path) -> None:
    """#14 item 6: a full disk used to give an ENOSPC traceback, no summary, and a bag whose recovery
    failed in place. Now: one line, the run stops, and the bag is closed in place with every complete
    chunk (recover finds nothing left to do)."""
    disk = tmp_path / "disk"
    disk.mkdir()
    out = disk / "run"
    scenario = tmp_path / "day.yaml"
    scenario.write_text(SCENARIO.read_text().replace("duration_s: 3600", "duration_s: 86400"))
    script = (
        'mount -t tmpfs -o size=600k tmpfs "$1" && "$2" -m nodes.cli run "$3" --out "$4" --quiet; echo "rc=$?"; '
        '"$2" -m nodes.cli recover "$4"; echo "rc=$?"; cp -r "$4" "$5"'
    )
    env = {k: v for k, v in os.environ.items() if k != "ROS_DOMAIN_ID"}
    res = in_mount_namespace(
        script, str(disk), sys.executable, str(scenario), str(out), str(tmp_path / "copy"), env=env
    )
    lines = res.stdout.strip().splitlines()
    assert "Traceback" not in res.stdout + res.stderr, res.stdout + res.stderr
    assert "rc=1" in lines, res.stdout
    failed = [ln for ln in lines if ln.startswith("navloop: FAILED")]
    assert failed[0].startswith("navloop: FAILED node /navloop/recorder (exit 2): recorder: ") and (
        "cannot write: No space left on device; the run stops. The bag was closed with the" in failed[0]
    ), res.stdout
    assert failed[1] == f"navloop: FAILED: {out}: no space left on device; the run was stopped"
    assert "nothing to repair" in res.stdout and lines[-1] == "rc=0", res.stdout
    copy = tmp_path / "copy"
    kept = contiguous_truth(copy)
    assert kept > 361  # more than an hour was on disk before it filled up
    counts = json.loads((copy / "counts.json").read_text())
    assert counts["/mms1/truth/odom"]["recorded"] == kept
    assert not (copy / ".navloop-reserve").exists()
