"""``navloop sweep SWEEP.yaml``: run every case of a sensitivity sweep, analyse each bag, summarise."""

from __future__ import annotations

import argparse
import os
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sweep", type=Path, help="sweep file (see nodes/analysis/README.md)")
    parser.add_argument("--out", type=Path, help="sweep directory (default: bags/sweeps/<sweep name>)")
    parser.add_argument(
        "--jobs", type=int, default=os.cpu_count() or 1, help="cases run in parallel (default: cores)"
    )
    parser.add_argument(
        "--runner",
        default=None,
        help="command that runs one case, called as RUNNER CASE.yaml [--seed N] --out DIR (default: navloop run)",
    )
    parser.add_argument(
        "--domain-base",
        type=int,
        default=None,
        help="ROS_DOMAIN_ID of the first parallel slot (then +1, ...); default: each navloop run locks a free one",
    )


def run(args: argparse.Namespace) -> int:
    import shlex
    import time

    from nodes.analysis.sweep import DEFAULT_RUNNER, Runner, SweepError, load_sweep, summarize
    from nodes.errors import UserError

    if args.jobs < 1:
        raise UserError(f"--jobs {args.jobs}: must be >= 1")
    try:
        sweep = load_sweep(args.sweep)
        out = args.out or Path("bags") / "sweeps" / sweep.name
        out.mkdir(parents=True, exist_ok=True)
        runner = shlex.split(args.runner) if args.runner else DEFAULT_RUNNER
        jobs = min(args.jobs, len(sweep.cases))
        start = time.monotonic()
        results = Runner(sweep, out, jobs, runner, args.domain_base).run()
    except SweepError as exc:
        raise UserError(str(exc)) from exc
    summary = summarize(sweep, results, out, time.monotonic() - start, jobs)
    failed = [c["name"] for c in summary["cases"] if c["status"] != "done"]
    print(
        f"navloop sweep: {len(results) - len(failed)}/{len(results)} cases done in {summary['wall_s']:.0f} s; "
        f"summary {out / 'sweep.md'}" + (f"; failed: {', '.join(failed)}" if failed else "")
    )
    return 1 if failed else 0
