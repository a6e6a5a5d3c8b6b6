"""Adding a topic is one contract row plus its codec: a toy role and topic (tests/launch/toy_role.py)
reach the launcher's graph, the batch runner, the recorder and the analysis reader with no other edit."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import toy_role
from progress_wait import navloop_env

from msgs_py import contract
from nodes.analysis.bagio import read_bag
from nodes.launch.batch import run_models
from nodes.launch.graph import build_graph
from nodes.roles import SPACECRAFT_ROLES
from nodes.scenario import load_scenario

SCENARIO = Path(__file__).parents[1] / "emulator" / "short_mms1.yaml"  # one hour, MMS1


@pytest.fixture
def toy(monkeypatch):
    monkeypatch.setattr(contract, "TOPICS", contract.TOPICS)  # restored after the test
    monkeypatch.setitem(SPACECRAFT_ROLES, "toy", None)
    toy_role.register()


def _expected(name: str, p) -> int:
    return int(next(x.split("=")[1] for x in p.params["expect_subscribers"] if x.startswith(f"{name}=")))


def test_the_graph_and_the_batch_runner_pick_the_toy_up(toy) -> None:
    graph = {p.name: p for p in build_graph(["mms1"], str(SCENARIO), 1, "/tmp/bag")}
    toy_node = graph["/mms1/toy"]
    assert toy_node.module == "toy_role" and toy_node.subscribes == ["/mms1/truth/odom"]
    assert set(toy_node.publishes) == {"/mms1/toy/radius", "/mms1/diagnostics"}
    assert "/mms1/truth_world" in toy_node.watches and "/mms1/toy" in graph["/navloop/recorder"].watches
    assert "/mms1/toy/radius=sensor_msgs/msg/PointCloud2" in graph["/navloop/recorder"].params["topics"]
    # truth/odom: the navigator, the GN&C averager, the toy and the recorder wait for it
    assert _expected("/mms1/truth/odom", graph["/mms1/truth_world"]) == 4
    run = run_models(load_scenario(SCENARIO), "mms1")
    radii = run.records[toy_role.TOY_RADIUS.name]
    assert [r.t for r in radii] == [60.0 * k for k in range(61)]
    states = {s.t: s for s in run.records[contract.TRUTH_ODOM.name]}
    assert all(r.radius == np.linalg.norm(states[r.t].r) for r in radii)


@pytest.mark.ros
@pytest.mark.slow
def test_the_recorder_and_the_analysis_reader_pick_the_toy_up(toy, tmp_path: Path) -> None:
    out = tmp_path / "toy_run"
    cmd = [sys.executable, toy_role.__file__, "run", str(SCENARIO), "--out", str(out), "--quiet"]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=navloop_env())
    assert res.returncode == 0, res.stdout + res.stderr
    counts = json.loads((out / "counts.json").read_text())
    assert counts["/mms1/toy/radius"] == {"published": 61, "recorded": 61}
    bag = read_bag(out, jobs=2)
    assert bag.counts["/mms1/toy/radius"] == 61
    batch = run_models(load_scenario(SCENARIO), "mms1").records[toy_role.TOY_RADIUS.name]
    assert bag.records["mms1"]["toy/radius"] == batch
