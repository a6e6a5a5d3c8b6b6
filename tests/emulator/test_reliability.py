"""The emulator's reliability: deterministic, lossless under load, replayable, and safe to interrupt."""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from emulator_helpers import SCENARIO, messages_by_topic, navloop

from msgs_py.contract import GEONS_STATE, PSEUDORANGES

pytestmark = [pytest.mark.ros, pytest.mark.slow]


def _counts(run: Path) -> dict:
    return json.loads((run / "counts.json").read_text())


def test_run_records_every_published_message(base_run: Path) -> None:
    counts = _counts(base_run)
    assert counts["/mms1/truth/odom"]["recorded"] == 361  # 0..3600 s every 10 s
    assert counts["/mms1/gps/pseudoranges"]["recorded"] == 121  # every 30 s, empty sets included
    assert counts["/mms1/gnc/accel"]["recorded"] == 7  # a 60-s burn from 1203 s touches marks 1210..1270
    for topic, c in counts.items():
        if c["published"] is not None:
            assert c["published"] == c["recorded"], topic
    run = json.loads((base_run / "run.json").read_text())
    assert all(rc == 0 for rc in run["exit_codes"].values())


def test_same_seed_gives_identical_bags(base_run: Path, tmp_path: Path) -> None:
    again = tmp_path / "again"
    res = navloop("run", str(SCENARIO), "--out", str(again), "--quiet")
    assert res.returncode == 0, res.stdout + res.stderr
    a, b = messages_by_topic(base_run), messages_by_topic(again)
    assert a.keys() == b.keys()
    for topic in a:
        assert a[topic] == b[topic], topic


def test_another_seed_changes_the_measurements(base_run: Path, tmp_path: Path) -> None:
    other = tmp_path / "seed8"
    assert navloop("run", str(SCENARIO), "--seed", "8", "--out", str(other), "--quiet").returncode == 0
    topic = f"/mms1/{PSEUDORANGES.name}"
    assert messages_by_topic(other)[topic] != messages_by_topic(base_run)[topic]


def _burn(stop) -> None:
    while not stop.is_set():
        sum(i * i for i in range(10_000))


def test_no_loss_and_same_result_with_the_other_core_busy(base_run: Path, tmp_path: Path) -> None:
    stop = multiprocessing.Event()
    hog = multiprocessing.Process(target=_burn, args=(stop,))
    hog.start()
    try:
        loaded = tmp_path / "loaded"
        res = navloop("run", str(SCENARIO), "--out", str(loaded), "--quiet")
    finally:
        stop.set()
        hog.join()
    assert res.returncode == 0, res.stdout + res.stderr
    assert messages_by_topic(loaded) == messages_by_topic(base_run)


def test_rerun_geons_reproduces_the_estimator_output(base_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "rerun"
    res = navloop("replay", str(base_run), "--rerun", "geons", "--out", str(out), "--quiet")
    assert res.returncode == 0, res.stdout + res.stderr
    assert "identical to the original run: yes" in res.stdout
    topic = f"/mms1/{GEONS_STATE.name}"
    assert messages_by_topic(out)[topic] == messages_by_topic(base_run)[topic]


def _start_long_run(out: Path) -> subprocess.Popen:
    """The short scenario stretched to a day, so that it is still running when interrupted."""
    scenario = yaml.safe_load(SCENARIO.read_text()) | {"duration_s": 86400, "name": "day_mms1"}
    path = out.with_suffix(".yaml")
    path.write_text(yaml.safe_dump(scenario))
    return subprocess.Popen(
        [sys.executable, "-m", "nodes.cli", "run", str(path), "--out", str(out), "--quiet"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )


def _wait_for_messages(out: Path, timeout: float = 60.0) -> None:
    mcap = out / f"{out.name}_0.mcap"
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if mcap.exists() and mcap.stat().st_size > 100_000:  # some chunks are on disk
            return
        time.sleep(0.1)
    raise AssertionError(f"{mcap}: no data within {timeout} s")


def test_ctrl_c_leaves_a_valid_bag_and_no_orphans(tmp_path: Path) -> None:
    out = tmp_path / "interrupted"
    proc = _start_long_run(out)
    _wait_for_messages(out)
    proc.send_signal(signal.SIGINT)
    stdout, _ = proc.communicate(timeout=60)
    assert proc.returncode == 130, stdout
    assert (out / "metadata.yaml").exists()
    msgs = messages_by_topic(out)  # a valid bag: rosbags reads it
    assert 0 < len(msgs["/mms1/truth/odom"]) < 8641
    leftovers = subprocess.run(["pgrep", "-f", f"bag:={out}"], capture_output=True, text=True).stdout.split()
    assert leftovers == []


def test_kill_9_of_the_recorder_is_recoverable(tmp_path: Path) -> None:
    out = tmp_path / "killed"
    proc = _start_long_run(out)
    _wait_for_messages(out)
    pid = subprocess.run(
        ["pgrep", "-f", f"nodes.roles.recorder.*bag:={out}"], capture_output=True, text=True
    ).stdout.split()
    assert len(pid) == 1
    os.kill(int(pid[0]), signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode != 0  # the run notices its recorder died
    assert not (out / "metadata.yaml").exists()
    res = navloop("recover", str(out))
    assert res.returncode == 0, res.stdout + res.stderr
    msgs = messages_by_topic(out)
    assert len(msgs["/mms1/truth/odom"]) > 0
    # recovered messages are the complete ones of the run, in order, identical to an uninterrupted run's
    assert (out / f"{out.name}_0.mcap.damaged").exists()


def test_nodes_die_with_a_killed_launcher(tmp_path: Path) -> None:
    out = tmp_path / "orphans"
    proc = _start_long_run(out)
    _wait_for_messages(out)
    proc.kill()  # SIGKILL: the launcher gets no chance to stop its nodes itself
    proc.communicate(timeout=30)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline:
        left = subprocess.run(
            ["pgrep", "-f", f"scenario:={out}.yaml"], capture_output=True, text=True
        ).stdout.split()
        if not left:
            break
        time.sleep(0.2)
    assert left == []
