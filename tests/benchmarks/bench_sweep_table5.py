"""Benchmark: the Table 5 sweep on 20 seeds (7 cases x 20 = 140 six-day MMS1 tasks), batch mode, wall time.

Runs ``navloop sweep scenarios/sweeps/table5_clock.yaml --seeds 20`` from scratch (a fresh ``--out``
unless one is given: a rerun there would come from the cache) and prints the wall time, the CPU time
inside the tasks (total and per task, as the tasks measure it), and the load average around it. Target (issue 13): <= 6 min
wall on this 2-core machine.

    python tests/benchmarks/bench_sweep_table5.py [--seeds N] [--out DIR] [-- extra navloop sweep args]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seeds", type=int, default=20)
    p.add_argument("--sweep", default=str(ROOT / "scenarios" / "sweeps" / "table5_clock.yaml"))
    p.add_argument("--out", type=Path)
    p.add_argument("extra", nargs="*", help="more navloop sweep arguments (after --)")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp) / "out"
        if out.exists() and any(out.glob("*/batch/seed-*/task.json")):
            sys.exit(f"{out}: holds cached tasks; give a fresh --out")
        cmd = [sys.executable, "-m", "nodes.cli", "sweep", args.sweep, "--seeds", str(args.seeds)]
        cmd += ["--out", str(out), *args.extra]
        load0 = os.getloadavg()
        t0 = time.monotonic()
        code = subprocess.call(cmd, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
        wall = time.monotonic() - t0
        summary = json.loads((out / "sweep.json").read_text())
        n = summary["tasks"]["done"]
        print(
            f"\n{Path(args.sweep).stem} x {args.seeds} seeds: {n}/{summary['tasks']['total']} tasks, exit {code}; "
            f"wall {wall:.0f} s ({wall / 60:.1f} min); CPU inside the tasks {summary['tasks']['cpu_s']:.0f} s, "
            f"{summary['tasks']['cpu_s'] / max(n, 1):.2f} s per task; "
            f"load average {load0[0]:.1f} before, {os.getloadavg()[0]:.1f} after"
        )


if __name__ == "__main__":
    main()
