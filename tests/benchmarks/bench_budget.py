"""Benchmark: the error budget of the four-spacecraft Phase 2b baseline, batch mode, wall and CPU.

Runs ``navloop budget scenarios/phase2b_30km.yaml`` from scratch (a fresh ``--out`` unless one is given:
a rerun there would come from the cache) and prints the wall time, the CPU time inside the tasks (total
and per task, as the tasks measure it: an rusage of the client would miss the pool's workers) and the load average around it.

    python tests/benchmarks/bench_budget.py [--scenario FILE] [--seeds N] [--out DIR] [-- extra args]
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
    p.add_argument("--scenario", default=str(ROOT / "scenarios" / "phase2b_30km.yaml"))
    p.add_argument("--seeds", type=int, default=1)
    p.add_argument("--out", type=Path)
    p.add_argument("extra", nargs="*", help="more navloop budget arguments (after --)")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out or Path(tmp) / "out"
        if out.exists() and any(out.glob("*/batch/seed-*/task.json")):
            sys.exit(f"{out}: holds cached tasks; give a fresh --out")
        cmd = [sys.executable, "-m", "nodes.cli", "budget", args.scenario, "--seeds", str(args.seeds)]
        cmd += ["--out", str(out), *args.extra]
        load0 = os.getloadavg()
        t0 = time.monotonic()
        code = subprocess.call(cmd, cwd=ROOT, env={**os.environ, "PYTHONPATH": str(ROOT)})
        wall = time.monotonic() - t0
        summary = json.loads((out / "budget.json").read_text())
        n = summary["tasks"]["done"]
        print(
            f"\nbudget of {Path(args.scenario).stem} x {args.seeds} seed(s): {n}/{summary['tasks']['total']} "
            f"tasks ({len(summary['cases'])} cases), exit {code}; wall {wall:.0f} s ({wall / 60:.1f} min); "
            f"CPU inside the tasks {summary['cpu_s']:.0f} s, {summary['cpu_s'] / max(n, 1):.1f} s per task; "
            f"load average {load0[0]:.1f} before, {os.getloadavg()[0]:.1f} after"
        )


if __name__ == "__main__":
    main()
