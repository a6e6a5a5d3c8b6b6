"""Sweeps: sweep-file parsing and dotted overrides; a two-case sweep end to end through subprocesses
(fake runner writing synthetic bags, real ``analyze``), one case failing, then resumed."""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from nodes.analysis import sweep_command
from nodes.analysis.sweep import Case, Runner, SweepError, case_scenario, load_sweep, set_path, summarize

HERE = Path(__file__).parent
REPO = HERE.parents[1]
BASE = {
    "name": "tiny",
    "epoch": "2017-05-15T00:00:00",
    "duration_s": 3600.0,
    "uso_clock": {"case": "baseline"},
    "spacecraft": [{"name": "mms1", "burns": [{"start_s": 100.0, "thrust_n": 4.0}]}, {"name": "mms2"}],
}


def test_set_path_walks_mappings_and_lists() -> None:
    s = yaml.safe_load(yaml.safe_dump(BASE))
    set_path(s, "uso_clock.case", "h-2*100")
    set_path(s, "accelerometer.drift_mag_1sigma", 2.25e-6)  # a section the base leaves at its defaults
    set_path(s, "spacecraft.mms1.burns.0.thrust_n", 5.0)
    set_path(s, "spacecraft.1.properties", {"mass_kg": 1000.0})
    set_path(s, "spacecraft.1.properties", {"cd": 2.0})  # a mapping merges into a mapping
    assert s["uso_clock"] == {"case": "h-2*100"}
    assert s["accelerometer"] == {"drift_mag_1sigma": 2.25e-6}
    assert s["spacecraft"][0]["burns"][0] == {"start_s": 100.0, "thrust_n": 5.0}
    assert s["spacecraft"][1]["properties"] == {"mass_kg": 1000.0, "cd": 2.0}
    assert BASE["uso_clock"]["case"] == "baseline"  # case_scenario works on copies
    for bad, problem in [("spacecraft.mms9.burns", "no list entry named 'mms9'"), ("spacecraft.5", "beyond")]:
        with pytest.raises(KeyError, match=problem):
            set_path(s, bad, 1)
    out = case_scenario(BASE, Case("h-2*100", {"uso_clock.case": "h-2*100"}))
    assert out["name"] == "tiny-h-2_100" and out["uso_clock"]["case"] == "h-2*100"


def test_bad_sweep_files_name_the_field(tmp_path) -> None:
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(BASE))
    cases = [
        ({"cases": [{"name": "a"}]}, "base: required"),
        ({"base": "nope.yaml", "cases": [{"name": "a"}]}, "base: 'nope.yaml': cannot read"),
        ({"base": "base.yaml"}, "cases: required"),
        (
            {"base": "base.yaml", "cases": [{"name": "a", "set": {"spacecraft.mms7.x": 1}}]},
            r"cases\[0\] \(a\).set",
        ),
        ({"base": "base.yaml", "cases": [{"name": "a*1"}, {"name": "a/1"}]}, "clashes"),
        ({"base": "base.yaml", "seed": -1, "cases": [{"name": "a"}]}, "seed"),
        ({"base": "base.yaml", "case": [], "cases": [{"name": "a"}]}, "case: unknown field"),
    ]
    for spec, message in cases:
        path = tmp_path / "sweep.yaml"
        path.write_text(yaml.safe_dump(spec))
        with pytest.raises(SweepError, match=message):
            load_sweep(path)


def _sweep_file(tmp_path: Path) -> Path:
    (tmp_path / "scenarios").mkdir()
    (tmp_path / "scenarios" / "base.yaml").write_text(
        yaml.safe_dump({**BASE, "spacecraft": [{"name": "mms1"}]})
    )
    sweep = {
        "name": "two",
        "base": "../scenarios/base.yaml",
        "seed": 4,
        "cases": [{"name": "baseline", "set": {}}, {"name": "h-2*100", "set": {"uso_clock.case": "h-2*100"}}],
    }
    path = tmp_path / "sweeps" / "two.yaml"
    path.parent.mkdir()
    path.write_text(yaml.safe_dump(sweep, sort_keys=False))
    return path


def _run(sweep_path: Path, out: Path, monkeypatch, fail: str | None = None):
    if fail:
        monkeypatch.setenv("FAKE_RUNNER_FAIL", fail)
    else:
        monkeypatch.delenv("FAKE_RUNNER_FAIL", raising=False)
    sweep = load_sweep(sweep_path)
    lines: list[str] = []
    runner = [sys.executable, str(HERE / "fake_runner.py")]
    results = Runner(sweep, out, jobs=2, runner=runner, domain_base=40, log=lines.append).run()
    return summarize(sweep, results, out, 1.0, 2), lines


def _calls(out: Path) -> list[str]:
    return (out / "calls.txt").read_text().splitlines()


def test_two_case_sweep_with_failure_and_resume(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("PYTHONPATH", str(REPO))
    out = tmp_path / "out"
    sweep_path = _sweep_file(tmp_path)
    # 1. the second case's run fails part-way: it is reported, the first case completes
    summary, lines = _run(sweep_path, out, monkeypatch, fail="tiny-h-2_100")
    status = {c["name"]: c["status"] for c in summary["cases"]}
    assert status == {"baseline": "done", "h-2*100": "failed"}
    assert "runner exit 3" in summary["cases"][1]["error"]
    assert sorted(c.split()[1] for c in _calls(out)) == ["40", "41"]  # one ROS domain per parallel slot
    assert any("failed" in line for line in lines)
    assert (out / "baseline" / "case.yaml").exists() and (out / "baseline" / "run.ok").exists()
    assert not (out / "h-2_100" / "run.ok").exists()
    # 2. resume: the finished case is not rerun, the failed one is, and both are summarised
    summary, lines = _run(sweep_path, out, monkeypatch)
    assert _calls(out)[2:] == [f"tiny-h-2_100 {_calls(out)[2].split()[1]}"]
    cases = {c["name"]: c for c in summary["cases"]}
    assert cases["baseline"]["resumed"] and cases["baseline"]["status"] == "done"
    assert cases["h-2*100"]["status"] == "done" and not cases["h-2*100"]["resumed"]
    bias = {n: c["max_clock_bias_s"]["value"] for n, c in cases.items()}
    assert bias["baseline"] == pytest.approx(5e-6) and bias["h-2*100"] == pytest.approx(5e-4)  # (1 + seed 4)
    assert cases["h-2*100"]["verdicts"]["clock_bias"] is False and cases["baseline"]["verdicts"]["clock_bias"]
    # 3. a run whose analysis is missing (interrupted after the run) is analysed again, not rerun; this
    # time through the command line
    (out / "baseline" / "analysis" / "report.json").unlink()
    parser = argparse.ArgumentParser()
    sweep_command.add_arguments(parser)
    runner = f"{sys.executable} {HERE / 'fake_runner.py'}"
    args = parser.parse_args([str(sweep_path), "--out", str(out), "--runner", runner, "--domain-base", "40"])
    assert sweep_command.run(args) == 0
    summary = json.loads((out / "sweep.json").read_text())
    assert len(_calls(out)) == 3 and summary["cases"][0]["status"] == "done"
    saved = json.loads((out / "sweep.json").read_text())
    assert saved["schema"] == "navloop-sweep/1" and [c["name"] for c in saved["cases"]] == [
        "baseline",
        "h-2*100",
    ]
    assert set(saved["plots"]) == {"max_clock_bias.png", "max_position.png", "max_velocity.png"}
    md = (out / "sweep.md").read_text()
    assert "| baseline | done (resumed)" in md and "**FAIL**" in md
    table = [line for line in md.splitlines() if line.startswith("| ")]
    assert len({line.count(" | ") for line in table}) == 1  # every row has the header's columns


def test_interrupted_sweep_stops_its_runs_and_resumes(tmp_path) -> None:
    """Ctrl-C (SIGINT) of ``navloop sweep``: the running case is stopped, the command exits 130, and the
    next invocation reruns only that case."""
    sweep_path, out = _sweep_file(tmp_path), tmp_path / "out"
    runner = f"{sys.executable} {HERE / 'fake_runner.py'}"
    cmd = [sys.executable, "-m", "nodes.cli", "sweep", str(sweep_path), "--out", str(out), "--runner", runner]
    env = {**os.environ, "PYTHONPATH": str(REPO), "FAKE_RUNNER_SLEEP": "tiny-h-2_100"}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 60.0
    while not ((out / "h-2_100" / "sleeping").exists() and (out / "baseline" / "run.ok").exists()):
        assert time.monotonic() < deadline and proc.poll() is None, proc.communicate()[0]
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    text = proc.communicate(timeout=60.0)[0]
    assert proc.returncode == 130, text
    assert not (out / "h-2_100" / "run.ok").exists()
    env.pop("FAKE_RUNNER_SLEEP")
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120.0)
    assert done.returncode == 0, done.stdout + done.stderr
    # the baseline run had finished (run.ok): it is not rerun, at most analysed again; h-2*100 is rerun
    assert sorted(c.split()[0] for c in _calls(out)) == ["tiny-baseline", "tiny-h-2_100", "tiny-h-2_100"]
    cases = {c["name"]: c for c in json.loads((out / "sweep.json").read_text())["cases"]}
    assert cases["baseline"]["resumed"] and not cases["h-2*100"]["resumed"]
    assert all(c["status"] == "done" for c in cases.values())


@pytest.mark.ros
def test_two_case_sweep_with_the_real_launcher(tmp_path) -> None:
    """``navloop run`` for real on 20 minutes of the Phase 2a scenario from perigee (burns removed, the
    whole run judged), two cases in parallel."""
    base = yaml.safe_load((REPO / "scenarios" / "phase2a_apogee_raising.yaml").read_text())
    base.update(name="short", duration_s=1200.0, analysis={"settle_s": 0.0})
    for sc in base["spacecraft"]:
        sc.pop("burns", None)
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base, sort_keys=False))
    spec = {
        "base": "base.yaml",
        "seed": 2,
        "cases": [{"name": "baseline", "set": {}}, {"name": "b3*2", "set": {"uso_clock.case": "b3*2"}}],
    }
    (tmp_path / "real.yaml").write_text(yaml.safe_dump(spec))
    sweep = load_sweep(tmp_path / "real.yaml")
    out = tmp_path / "out"
    results = Runner(sweep, out, jobs=2, log=lambda _line: None).run()
    assert [r.status for r in results] == ["done", "done"], [r.error for r in results]
    for r in results:
        truth = r.report["spacecraft"]["mms1"]
        assert truth["n_estimates"] > 15 and truth["svs_tracked"]["max"] >= 4
        assert yaml.safe_load((out / r.case.slug / "case.yaml").read_text())["duration_s"] == 1200.0
    again = Runner(sweep, out, jobs=2, log=lambda _line: None).run()
    assert all(r.resumed and r.status == "done" for r in again)
    summary = summarize(sweep, again, out, 1.0, 2)
    assert [c["name"] for c in summary["cases"]] == ["baseline", "b3*2"]
