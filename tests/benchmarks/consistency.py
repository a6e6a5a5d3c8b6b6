"""Filter consistency over every shipped sweep, on several seeds (issue #12's acceptance table).

    python tests/benchmarks/consistency.py [--seeds 1 2 3] [--jobs 2] [--sweeps table5_clock ...]
                                           [--cases baseline ...] [--out DIR] [--json OUT.json]

Every case of every sweep in scenarios/sweeps/ runs on every seed, for the sweep's spacecraft, as a
Monte Carlo task of ``nodes.sweep`` in batch mode (the models without ROS, equal bit for bit to the
emulator; a local process pool of ``--jobs`` workers; results cached under ``--out``, so a rerun after a
code change recomputes and one without reuses), judged from its scenario's ``analysis.settle_s`` with
the report.json figures of ``navloop analyze``:

- ``in3s``: percent of time the RSS position error is within 3x the RSS formal sigma (criterion >= 95);
- ``NEES``: time mean of the position NEES (3 for a consistent filter, chi-square with 3 degrees of
  freedom) and the percent of time below its 95 % point;
- ``NIS``: mean normalised innovation squared of the residual-tested pseudoranges (1 if consistent);
- ``run``: the longest run of consecutive rejected measurement sets (criterion: at most the
  re-acquisition rule's bound, ``geons.reacquire_after_sets``);
- per case, ``ANEES``: the position NEES averaged over the M seeds at the estimate times they share,
  percent of time inside the two-sided 95 % bounds of chi-square(3M)/M and below the upper one
  (criterion: below the upper bound >= 95 % of the time; a filter below the lower one is conservative).

Prints one row per case and seed, one ANEES row per case, the criteria not met, and wall and CPU time.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.stats import chi2

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SWEEPS = ROOT / "scenarios" / "sweeps"


def only_judged_spacecraft(task, name: str | None):
    """The task with its scenario cut to the sweep's spacecraft: a batch run of one spacecraft is the same
    as its share of a formation run (each spacecraft has its own truth propagation and random streams),
    and a four-spacecraft sweep costs four times as much."""
    if name is None:
        return task
    spacecraft = [sc for sc in task.scenario["spacecraft"] if sc["name"] == name]
    return dataclasses.replace(task, scenario={**task.scenario, "spacecraft": spacecraft})


def row(sweep, result) -> dict:
    """The figures of one task (one case on one seed) for the sweep's spacecraft."""
    from nodes.roles.geons.config import GeonsConfig

    report = result.report
    sc = sweep.spacecraft or next(iter(report["spacecraft"]))
    s = report["spacecraft"][sc]
    f = s["filter"]
    case = next(c for c in sweep.cases if c.name == result.case)
    geons = {**(sweep.scenario(case).get("geons") or {})}
    reacquire = GeonsConfig.from_dict(geons).reacquire_after_sets
    return {
        "sweep": sweep.name,
        "case": result.case,
        "seed": result.seed,
        "spacecraft": sc,
        "max_pos_m": s["max"]["pos_rss_m"]["value"],
        "in3s_pct": s["consistency_3sigma_pct"]["position"],
        "nees_mean": f["nees"]["position"]["mean"],
        "nees_pct_below_95": f["nees"]["position"]["pct_below_95"],
        "nis_mean": f["nis"]["mean"],
        "longest_rejected_run": f["rejected_sets"]["longest_run"],
        "run_limit": reacquire or None,
        "settle_h": report["settle_h"],
        "cpu_s": result.cpu_s,
    }


def anees(results, spacecraft: str, settle_h: float) -> dict:
    """Seed-averaged position NEES at the estimate times every seed has (after the settling time)."""
    per_seed = []
    for r in results:
        t = r.series[f"{spacecraft}/t"]
        nees = r.series[f"{spacecraft}/pos_nees"]
        t, first = np.unique(t, return_index=True)  # a periodic and a measurement output may share t
        keep = t >= settle_h * 3600.0
        per_seed.append(dict(zip(t[keep], nees[first][keep], strict=True)))
    common = sorted(set.intersection(*(set(d) for d in per_seed)))
    m = len(per_seed)
    if not common:
        return {"m": m, "n": 0}
    avg = np.mean([[d[t] for t in common] for d in per_seed], axis=0)
    lo, hi = chi2.ppf(0.025, 3 * m) / m, chi2.ppf(0.975, 3 * m) / m
    return {
        "m": m,
        "n": len(common),
        "bounds": [round(float(lo), 3), round(float(hi), 3)],
        "mean": round(float(avg.mean()), 3),
        "pct_inside": round(100.0 * float(np.mean((avg >= lo) & (avg <= hi))), 2),
        "pct_below_upper": round(100.0 * float(np.mean(avg <= hi)), 2),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--sweeps", nargs="+", default=None, help="sweep names (default: all shipped)")
    parser.add_argument("--cases", nargs="+", default=None, help="only these case names")
    parser.add_argument("--out", type=Path, default=ROOT / "bags" / "consistency", help="task cache")
    parser.add_argument("--json", type=Path, default=None, help="also write every figure here")
    args = parser.parse_args()
    from nodes.cli import heed_sigint
    from nodes.sweep.cache import Store
    from nodes.sweep.command import sigterm_as_ctrl_c
    from nodes.sweep.engine import make_engine
    from nodes.sweep.run import make_tasks, run_tasks
    from nodes.sweep.spec import load_sweep

    files = sorted(SWEEPS.glob("*.yaml"))
    if args.sweeps:
        files = [f for f in files if f.stem in args.sweeps]
    plan = []
    for f in files:
        sweep = load_sweep(f)
        tasks = [
            t for t in make_tasks(sweep, "batch", args.seeds) if args.cases is None or t.case in args.cases
        ]
        plan.append((sweep, [only_judged_spacecraft(t, sweep.spacecraft) for t in tasks]))
    n_tasks = sum(len(t) for _, t in plan)
    heed_sigint()  # also when started in a script's background: the workers stop on the engine's SIGINT
    wall0 = time.perf_counter()
    engine = make_engine("local", max(1, min(args.jobs, n_tasks)))
    outcomes = {}
    try:
        with sigterm_as_ctrl_c():  # SIGTERM, like Ctrl-C, stops the running tasks; finished ones stay cached
            for sweep, tasks in plan:
                outcomes[sweep.name] = run_tasks(tasks, engine, Store(args.out / sweep.name), sweep.name)
    except KeyboardInterrupt:
        print(f"consistency: interrupted; finished tasks are kept in {args.out} (a rerun reuses them)")
        return 130
    finally:
        engine.close()
    wall = time.perf_counter() - wall0

    failures, rows, summary = [], [], []
    print(
        f"\n{'sweep':<22} {'case':<20} {'seed':>4} {'max pos m':>10} {'in3s %':>7} {'NEES':>6} "
        f"{'<95 %':>6} {'NIS':>6} {'run':>4}"
    )
    for sweep, _ in plan:
        by_case: dict[str, list] = {}
        for o in outcomes[sweep.name]:
            if o.result is None:
                failures.append(f"{sweep.name}/{o.task.case} seed {o.task.seed}: no result: {o.error}")
                continue
            r = row(sweep, o.result)
            rows.append(r)
            by_case.setdefault(r["case"], []).append(o.result)
            print(
                f"{r['sweep']:<22} {r['case']:<20} {r['seed']:>4} {r['max_pos_m']:>10.0f} "
                f"{r['in3s_pct']:>7.2f} {r['nees_mean']:>6.2f} {r['nees_pct_below_95']:>6.1f} "
                f"{r['nis_mean'] or 0:>6.3f} {r['longest_rejected_run']:>4}"
            )
            where = f"{r['sweep']}/{r['case']} seed {r['seed']}"
            if r["in3s_pct"] < 95.0:
                failures.append(f"{where}: position inside 3 sigma {r['in3s_pct']:.2f} % < 95 %")
            if r["run_limit"] is not None and r["longest_rejected_run"] > r["run_limit"]:
                failures.append(
                    f"{where}: {r['longest_rejected_run']} rejected sets in a row > {r['run_limit']}"
                )
        for case, results in by_case.items():
            sc = rows[-1]["spacecraft"]
            a = anees(results, sc, rows[-1]["settle_h"])
            summary.append({"sweep": sweep.name, "case": case, **a})
            if a["n"] and a["pct_below_upper"] < 95.0:
                failures.append(
                    f"{sweep.name}/{case}: ANEES above its 95 % upper bound {100 - a['pct_below_upper']:.1f} % "
                    "of the time"
                )
    m = len(args.seeds)
    print(f"\n{'sweep':<22} {'case':<20} ANEES over {m} seeds: mean, % inside the 95 % bounds, % below upper")
    for a in summary:
        if a["n"]:
            print(
                f"{a['sweep']:<22} {a['case']:<20} {a['mean']:>6.2f} {a['pct_inside']:>7.1f} "
                f"{a['pct_below_upper']:>7.1f}   bounds {a['bounds']}, {a['n']} epochs"
            )
    cpu = sum(r["cpu_s"] for r in rows)
    print(
        f"\n{len(rows)} tasks ({n_tasks} planned); wall {wall:.0f} s, CPU of the tasks {cpu:.0f} s "
        f"({args.jobs} workers, load average now {os.getloadavg()[0]:.1f}; cached tasks count their first CPU)"
    )
    print("criteria: all met" if not failures else "criteria not met:\n  " + "\n  ".join(failures))
    if args.json:
        args.json.write_text(json.dumps({"runs": rows, "anees": summary, "wall_s": wall}, indent=1) + "\n")
    return 0 if not failures else 1


if __name__ == "__main__":
    raise SystemExit(main())
