"""Benchmark: what an engine costs per Monte Carlo task (Dask overhead per task; the local pool's).

The same N batch tasks (the short MMS1 scenario of the emulator tests, 2 cases x N/2 seeds, about a
second of models each) go through an engine twice: cold (the engine and its workers just started: worker
start-up and the first imports count) and warm (the same workers, results not cached). Per task:

    overhead = (slots x elapsed - sum of the tasks' own wall time) / N

i.e. the worker time not spent inside ``run_task``: scheduling, (de)serialising the task and its result
(the result of a 6-day task is ~0.3 MB: report + compact series), idle slots at the end. Also the round
trip of a trivial function (submit, run, result), one at a time. Target (issue 13): Dask <= 0.3 s per task.

    python tests/benchmarks/bench_sweep_engines.py [--tasks N] [--engines local dask]
"""

from __future__ import annotations

import argparse
import os
import pickle
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from nodes.sweep.cache import Store  # noqa: E402
from nodes.sweep.engine import make_engine  # noqa: E402
from nodes.sweep.run import make_tasks, run_tasks  # noqa: E402
from nodes.sweep.spec import load_sweep  # noqa: E402


def _sweep(directory: Path, seeds: int):
    spec = {
        "name": "bench",
        "base": str(ROOT / "tests" / "emulator" / "short_mms1.yaml"),
        "seeds": seeds,
        "cases": [{"name": "baseline"}, {"name": "h-2*100", "set": {"uso_clock.case": "h-2*100"}}],
    }
    (directory / "bench.yaml").write_text(yaml.safe_dump(spec))
    return load_sweep(directory / "bench.yaml")


def _round(engine, tasks, directory: Path) -> tuple[float, float, list]:
    t0 = time.monotonic()
    outcomes = run_tasks(tasks, engine, Store(directory), "bench", log=lambda _text: None)
    elapsed = time.monotonic() - t0
    assert all(o.result for o in outcomes), [o.error for o in outcomes if o.error]
    inside = sum(o.result.wall_s for o in outcomes)
    return elapsed, (engine.slots * elapsed - inside) / len(tasks), outcomes


def _round_trip(engine, n: int = 20) -> float:
    """Mean seconds for a trivial call through the engine, one at a time."""
    submit = engine.client.submit if hasattr(engine, "client") else engine._pool.submit
    t0 = time.monotonic()
    for _ in range(n):
        future = submit(os.getpid)
        future.result()
    return (time.monotonic() - t0) / n


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--tasks", type=int, default=16)
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--engines", nargs="+", default=["local", "dask"])
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sweep = _sweep(Path(tmp), max(1, args.tasks // 2))
        tasks = make_tasks(sweep, "batch")
        print(f"{len(tasks)} batch tasks (short MMS1, 1 h), {args.jobs} workers; "
              f"load average {os.getloadavg()[0]:.1f}")  # fmt: skip
        for name in args.engines:
            t0 = time.monotonic()
            engine = make_engine(name, args.jobs)
            started = time.monotonic() - t0
            try:
                cold, cold_over, outcomes = _round(engine, tasks, Path(tmp) / f"{name}-cold")
                warm, warm_over, outcomes = _round(engine, tasks, Path(tmp) / f"{name}-warm")
                trip = _round_trip(engine)
            finally:
                engine.close()
            inside = sum(o.result.wall_s for o in outcomes) / len(outcomes)
            size = max(len(pickle.dumps(o.result)) for o in outcomes) / 1e6
            print(
                f"{name:5s}: engine start {started:.1f} s; cold round {cold:.1f} s "
                f"({cold_over:.3f} s overhead per task); warm round {warm:.1f} s ({warm_over:.3f} s per "
                f"task; the tasks' own wall {inside:.2f} s each); trivial round trip {trip * 1e3:.1f} ms; "
                f"result {size:.2f} MB"
            )


if __name__ == "__main__":
    main()
