"""Helpers of the sweep tests: a small two-case sweep on the short MMS1 scenario, running
``navloop sweep`` as a user would, and reading a sweep directory's task results."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import yaml

HERE = Path(__file__).parent
REPO = HERE.parents[1]
SHORT = REPO / "tests" / "emulator" / "short_mms1.yaml"


def small_sweep(directory: Path, seeds: int = 3, duration_s: float = 1800.0, **extra) -> Path:
    """Two cases (baseline, a 100x worse clock random walk) x ``seeds`` seeds on the short MMS1 scenario
    cut to ``duration_s`` (its 60-s burn at 20 min kept)."""
    directory.mkdir(parents=True, exist_ok=True)
    spec = {
        "name": "small",
        "base": str(SHORT),
        "seeds": seeds,
        "spacecraft": "mms1",
        "cases": [
            {"name": "baseline", "set": {"duration_s": duration_s}},
            {"name": "h-2*100", "set": {"duration_s": duration_s, "uso_clock.case": "h-2*100"}},
        ],
        **extra,
    }
    path = directory / "small.yaml"
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def sweep_command(*args: str) -> list[str]:
    return [sys.executable, "-m", "nodes.cli", "sweep", *args]


def env(**extra: str) -> dict[str, str]:
    return {**os.environ, "PYTHONPATH": str(REPO), **extra}


def navloop_sweep(*args: str, timeout: float = 600.0, **extra_env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        sweep_command(*args), capture_output=True, text=True, timeout=timeout, env=env(**extra_env), cwd=REPO
    )


def task_results(out: Path, mode: str = "batch") -> dict[tuple[str, int], dict]:
    """(case dir, seed) -> report.json text, the series arrays, task.json of every stored task."""
    results = {}
    for meta_path in sorted(out.glob(f"*/{mode}/seed-*/task.json")):
        d = meta_path.parent
        with np.load(d / "series.npz") as z:
            series = {k: z[k] for k in z.files}
        meta = json.loads(meta_path.read_text())
        results[(d.parents[1].name, meta["seed"])] = {
            "report": (d / "report.json").read_text(),
            "series": series,
            "meta": meta,
        }
    return results


def assert_same_results(a: dict, b: dict) -> None:
    """The same tasks with the same reports, time series and estimator digests (timings may differ)."""
    assert sorted(a) == sorted(b)
    for k in a:
        assert a[k]["report"] == b[k]["report"], k
        assert a[k]["meta"]["digest"] == b[k]["meta"]["digest"], k
        assert a[k]["meta"]["key"] == b[k]["meta"]["key"], k
        assert a[k]["series"].keys() == b[k]["series"].keys()
        for name, values in a[k]["series"].items():
            assert np.array_equal(values, b[k]["series"][name]), (k, name)
