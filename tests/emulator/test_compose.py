"""``navloop run --compose``: the nodes composed in processes (``nodes.sim.compose``) record the bag
that one process per node records, message for message."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from emulator_helpers import SCENARIO, messages_by_topic, navloop

from nodes.sim.cpu import PARTS

pytestmark = pytest.mark.ros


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
    # "run": the recorder shares the process, and gets its messages unpadded from DDS
    assert messages_by_topic(out) == messages_by_topic(base_run)
    assert (out / "counts.json").read_text() == (base_run / "counts.json").read_text()
    run = json.loads((out / "run.json").read_text())
    assert set(run["exit_codes"]) == processes and not any(run["exit_codes"].values())
    for name in processes:  # one split per process: its nodes' timers together, adding up to its CPU
        parts = run["cpu_split"][name]
        assert abs(sum(parts[p] for p in PARTS) - parts["total"]) < 0.01, (name, parts)
    spacecraft = run["cpu_split"]["/mms1" if scope == "spacecraft" else "/navloop/run"]
    assert spacecraft["models"] > 0 and spacecraft["codec"] > 0
