"""``navloop run --compose``: the nodes composed in processes (``nodes.sim.compose``) record the bag
that one process per node records, message for message, and stop, fail and die as single nodes do."""

from __future__ import annotations

import contextlib
import json
import os
import signal
from pathlib import Path

import pytest
from emulator_helpers import (
    SCENARIO,
    contiguous_truth,
    messages_by_topic,
    navloop,
    run_processes,
    start_long_run,
    wait_for_sim,
    wait_until,
)

from nodes.sim.cpu import PARTS

pytestmark = pytest.mark.ros
FREEZER = Path("/sys/fs/cgroup/freezer")


@pytest.mark.parametrize(
    ("scope", "processes"),
    [("spacecraft", {"/mms1", "/navloop"}), ("run", {"/navloop/run"})],
)
def test_a_composed_run_records_the_bag_of_one_process_per_node(
    base_run: Path, tmp_path: Path, scope: str, processes: set[str]
) -> None:
    out = tmp_path / scope
    res = navloop("run", str(SCENARIO), "--out", str(out), "--quiet", "--compose", scope)
    assert res.returncode == 0, res.stdout + res.stderr
    # "run": the recorder takes its messages from the process's bus (the record and unpadded bytes)
    assert messages_by_topic(out) == messages_by_topic(base_run)
    assert (out / "counts.json").read_text() == (base_run / "counts.json").read_text()
    run = json.loads((out / "run.json").read_text())
    assert set(run["exit_codes"]) == processes and not any(run["exit_codes"].values())
    assert run["sim_s"] == 3600.0  # the launcher heard the clock driver to its end
    for name in processes:  # one split per process: its nodes' timers together, adding up to its CPU
        parts = run["cpu_split"][name]
        assert abs(sum(parts[p] for p in PARTS) - parts["total"]) < 0.01, (name, parts)
    spacecraft = run["cpu_split"]["/mms1" if scope == "spacecraft" else "/navloop/run"]
    assert spacecraft["models"] > 0 and spacecraft["codec"] > 0


@pytest.mark.parametrize("stop", ["ctrl-c", "launcher killed"])
def test_a_composed_run_stops_with_a_valid_bag_and_no_orphans(tmp_path: Path, stop: str) -> None:
    """SIGINT from the launcher (Ctrl-C), or SIGTERM from the kernel when the launcher dies: every node
    of the composed process stops between two callbacks and the recorder among them closes its bag.
    Paced (--rate) so that the run cannot end before the signal."""
    out = tmp_path / "stopped"
    run = start_long_run(out, "--compose", "run", "--rate", "2000")
    wait_for_sim(run, 0.5)
    if stop == "ctrl-c":
        run.proc.send_signal(signal.SIGINT)
        assert run.wait().returncode == 130
    else:
        run.proc.kill()
        run.proc.wait()
        wait_until(lambda: not run_processes(out), lambda: len(run_processes(out)), 60.0, "nodes to exit")
    assert (out / "metadata.yaml").exists()
    assert 0 < contiguous_truth(out) < 8641  # a valid bag, cut short, that rosbags reads
    assert run_processes(out) == []


@pytest.mark.skipif(
    not (os.geteuid() == 0 and (FREEZER / "tasks").exists()), reason="needs root and the cgroup v1 freezer"
)
def test_the_watchdog_names_the_stalled_node_of_a_composed_process(tmp_path: Path) -> None:
    """The spacecraft's process frozen (as a deadlock would leave it): the run stops with a line naming
    the process and the node in it that had inputs and made no progress."""
    out = tmp_path / "frozen"
    run = start_long_run(out, "--compose", "--rate", "100", "--stall-timeout", "10")
    wait_for_sim(run, 0.1)
    pids = [p for p in run_processes(out, run) if b"__ns:=/mms1\0" in Path(f"/proc/{p}/cmdline").read_bytes()]
    assert len(pids) == 1, pids
    cgroup = FREEZER / f"navloop_test_{os.getpid()}"
    cgroup.mkdir()
    try:
        (cgroup / "tasks").write_text(str(pids[0]))  # its main thread: the executor's and the nodes'
        (cgroup / "freezer.state").write_text("FROZEN")
        wait_until(
            lambda: any("STALLED" in ln for ln in run.stdout) or run.proc.poll() is not None,
            lambda: len(run.stdout),
            what="the watchdog's line",
        )
    finally:
        (cgroup / "freezer.state").write_text("THAWED")
        with contextlib.suppress(OSError):  # it may have exited already
            (FREEZER / "tasks").write_text(str(pids[0]))
        cgroup.rmdir()
    res = run.wait()
    assert res.returncode == 1
    last = res.stdout.strip().splitlines()[-1]
    assert last.startswith("navloop: FAILED: the run stalled (/mms1 (/mms1/"), res.stdout
    assert "made no progress for" in last
    assert run_processes(out) == []
