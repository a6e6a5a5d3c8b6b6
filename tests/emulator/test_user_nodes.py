"""A user's own node with a run and with a replay, joined through ``navloop env`` alone (#14 items 2,
3, 10); no process of the run holds an IPv4/IPv6 socket.

The user's node (``user_node.py``) imports nothing of navloop and gets only the variables ``navloop env``
prints, over a bare environment: what it needs to join must be in them.
"""

from __future__ import annotations

import json
import os
import re
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from emulator_helpers import SCENARIO, navloop, start_navloop, tree, wait_for_sim, wait_until
from progress_wait import Watched

from nodes.doctor.procnet import inet_sockets

pytestmark = [pytest.mark.ros, pytest.mark.slow]
USER_NODE = Path(__file__).with_name("user_node.py")


def _user_env(domain: int) -> dict[str, str]:
    """A bare environment plus what ``navloop env --domain D`` exports."""
    out = navloop("env", "--domain", str(domain))
    assert out.returncode == 0, out.stderr
    env = {k: os.environ[k] for k in ("PATH", "HOME", "LANG") if k in os.environ}
    for line in out.stdout.splitlines():
        if line.startswith("export "):
            key, _, value = line[len("export ") :].partition("=")
            env[key] = value
    return env


def _user_node(domain: int, *args: str) -> Watched:
    node = Watched([sys.executable, str(USER_NODE), *args], env=_user_env(domain), cpu_progress=False)
    wait_until(
        lambda: "subscribed\n" in node.stdout or node.proc.poll() is not None, lambda: len(node.stdout)
    )
    assert "subscribed\n" in node.stdout, node.output()
    return node


def _domain(run) -> int:
    wait_until(
        lambda: any(ln.startswith("ROS domain") for ln in run.stdout) or run.proc.poll() is not None,
        lambda: 0,
    )
    line = next(ln for ln in run.stdout if ln.startswith("ROS domain"))
    return int(line.split()[2].rstrip(","))


def _sample_sockets(run, user, sockets: dict[str, list[str]]) -> None:
    """Until the run ends: the inet sockets of the launcher, its nodes and the user's node, by process."""
    while run.proc.poll() is None:
        for pid in [*tree(run.proc.pid), user.proc.pid]:
            try:
                args = Path(f"/proc/{pid}/cmdline").read_bytes().decode().split("\0")
            except OSError:
                continue
            name = (
                args[args.index("-m") + 1]
                if "-m" in args
                else next((a for a in args if a.endswith(".py")), str(pid))
            )
            sockets.setdefault(name, [])
            sockets[name] += [s for s in inet_sockets(pid) if s not in sockets[name]]
        time.sleep(0.2)


@pytest.fixture(scope="module")
def external_run(tmp_path_factory) -> dict:
    """``--external geons`` with a slow user estimator (50 ms a message) started after the run: the
    run waits for its subscription, then runs as fast as it can, so the estimator ends well after the
    navloop nodes. Inet sockets are sampled while it runs, in every process of the run and the user's."""
    out = tmp_path_factory.mktemp("external") / "run"
    run = start_navloop(
        "run", str(SCENARIO), "--out", str(out), "--external", "geons", "--external-quiet-s", "10"
    )
    user = None
    try:
        user = _user_node(_domain(run), "estimator", "121", "0.05")
        sockets: dict[str, list[str]] = {}  # process -> every inet socket it was seen holding
        sampler = threading.Thread(target=_sample_sockets, args=(run, user, sockets), daemon=True)
        sampler.start()
        wait_for_sim(run, 0.2)
        res, user_res = run.wait(), user.wait(stall_s=120.0)
        sampler.join()
    finally:  # after a failure: no process left behind
        for proc in (run, user):
            if proc is not None and proc.proc.poll() is None:
                proc.kill()
    return {"out": out, "run": res, "user": user_res, "sockets": sockets}


def test_no_process_of_a_run_holds_an_inet_socket(external_run) -> None:
    """#14 item 10: every navloop process used to bind UDP sockets on 0.0.0.0 (28 during an MMS1 run)."""
    roles = ("recorder", "truth_world", "navigator", "gnc_averager", "sim_clock")
    assert set(external_run["sockets"]) >= {"nodes.cli", *(f"nodes.roles.{r}" for r in roles), str(USER_NODE)}
    assert {name: s for name, s in external_run["sockets"].items() if s} == {}


def test_an_external_estimator_is_recorded_until_it_is_done(external_run) -> None:
    """#14 item 3: the recorder used to close when the navloop nodes were done, cutting a slower external
    estimator off (95 published, 36-47 recorded, exit 0). Now it records until the node is quiet, and
    the summary says what it recorded from it."""
    res, user = external_run["run"], external_run["user"]
    assert res.returncode == 0, res.stdout + res.stderr
    assert "published 121 acked True" in user.stdout, user.stdout + user.stderr
    counts = json.loads((external_run["out"] / "counts.json").read_text())
    state = counts["/mms1/geons/state"]
    assert state["recorded"] == 121
    assert state["external"]["node"] == "/mms1/geons" and state["external"]["ended_by"].startswith(
        "no message for"
    )
    assert counts["/mms1/gps/pseudoranges"]["recorded"] == 121  # the user's node got every input from t = 0
    assert "external /mms1/geons: 121 messages recorded; recording ended by no message for" in res.stdout


def test_replay_waits_for_a_users_subscriber(base_run: Path) -> None:
    """#14 item 2: ``replay --topics`` into a user's subscriber used to publish before it had matched
    (0 of 121 messages, about half the time, exit 0). The subscriber here starts after the replay."""
    domain = int(os.environ["ROS_DOMAIN_ID"])  # the test session's own (tests/conftest.py)
    topic = "/mms1/gps/pseudoranges"
    replay = start_navloop("replay", str(base_run), "--topics", topic, "--domain", str(domain))
    user = None
    try:
        wait_until(
            lambda: any("waiting up to" in ln for ln in replay.stdout) or replay.proc.poll() is not None,
            lambda: 0,
        )
        user = _user_node(domain, "count", topic, "121")
        user_res, res = user.wait(stall_s=120.0), replay.wait()
    finally:
        for proc in (replay, user):
            if proc is not None and proc.proc.poll() is None:
                proc.kill()
    assert res.returncode == 0, res.stdout + res.stderr
    assert "received 121" in user_res.stdout
    assert (
        f"navloop replay: 121 messages published ({topic} 121 to 1 subscriber(s)); every subscriber acknowledged"
        " every message" in res.stdout
    )


def test_replay_without_a_subscriber_says_so(base_run: Path) -> None:
    domain = os.environ["ROS_DOMAIN_ID"]
    res = navloop("replay", str(base_run), "--topics", "/mms1/gnc/accel", "--wait-s", "2", "--domain", domain)
    assert res.returncode == 2
    assert res.stderr.strip().splitlines()[-1] == (
        "replay: no subscriber on /mms1/gnc/accel within 2 s: nothing published (start your node first, "
        "or give --wait-s)"
    )


EXAMPLE = Path(__file__).parents[2] / "examples" / "point_solution_estimator.py"


def test_the_worked_example_estimator_joins_a_run(tmp_path: Path) -> None:
    """#14 item 3: examples/point_solution_estimator.py, a user's estimator on msgs_py's public codec,
    joined with ``--external geons`` and ``navloop env``: every estimate it publishes is recorded, and
    the bag's estimates are its point solutions (position errors against the recorded truth within
    a few sigma of their own covariance, as a noise-dominated snapshot fix must be)."""
    from nodes.analysis.bagio import read_bag

    out = tmp_path / "run"
    run = start_navloop(
        "run", str(SCENARIO), "--out", str(out), "--external", "geons", "--external-quiet-s", "10"
    )
    user = None
    try:
        domain = _domain(run)
        user = Watched(
            [sys.executable, str(EXAMPLE), "--epoch", "2017-05-15T00:00:00", "--idle-s", "15"],
            env=_user_env(domain),
            cpu_progress=False,
        )
        res, user_res = run.wait(), user.wait(stall_s=120.0)
    finally:
        for proc in (run, user):
            if proc is not None and proc.proc.poll() is None:
                proc.kill()
    assert res.returncode == 0, res.stdout + res.stderr
    assert user_res.returncode == 0, user_res.stdout + user_res.stderr
    summary = user_res.stdout.strip().splitlines()[-1]
    sets, estimates = (int(w) for w in re.match(r"(\d+) pseudorange sets, (\d+) estimates", summary).groups())
    assert sets == 121 and estimates > 0 and "all acknowledged" in summary, summary
    counts = json.loads((out / "counts.json").read_text())
    assert counts["/mms1/geons/state"]["recorded"] == estimates
    s = read_bag(out, jobs=1).spacecraft["mms1"]
    truth = np.column_stack([np.interp(s.est_t, s.truth_t, s.truth_r[:, k]) for k in range(3)])
    error = np.linalg.norm(s.est_state[:, :3] - truth, axis=1)
    sigma = np.sqrt(np.trace(s.est_cov[:, :3, :3], axis1=1, axis2=2))
    print(
        f"point solutions: median error {np.median(error):.1f} m, median formal sigma {np.median(sigma):.1f} m"
    )
    assert len(error) == estimates and np.all(np.isfinite(error))
    assert np.median(error / sigma) < 3.0
