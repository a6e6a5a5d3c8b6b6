"""Filter consistency over every shipped sweep, on several seeds (issue #12's acceptance table).

    python tests/benchmarks/consistency.py [--seeds 1 2 3] [--jobs 2] [--sweeps table5_clock ...]
                                           [--cases baseline ...] [--json OUT.json]

Each case of each sweep in scenarios/sweeps/ runs on the batch runner (``nodes.launch.batch``: the
models without ROS, equal bit for bit to the emulator) for the sweep's spacecraft and every seed, and
is judged after its scenario's ``analysis.settle_s`` with the analysis's own statistics
(``nodes.analysis``: the figures report.json would give for the same run):

- ``in3s``: percent of time the RSS position error is within 3x the RSS formal sigma (criterion >= 95);
- ``NEES``: time mean of the position NEES (3 for a consistent filter) and percent of time below its
  chi-square(3) 95 % point;
- ``NIS``: mean normalised innovation squared of the residual-tested pseudoranges (1 if consistent);
- ``run``: the longest run of consecutive rejected sets (criterion: at most the re-acquisition rule's
  ``geons.reacquire_after_sets`` + 1);
- ``out3s``: updates that moved the position error from inside its a-priori 3 sigma (RSS) to outside
  it (criterion 0); ``worse``: updates that left the error outside its a-priori 3 sigma and larger;
- per case, ``ANEES``: the position NEES averaged over the seeds at the filter's common output times,
  percent of time inside the two-sided 95 % bounds of chi-square(3M)/M (M seeds) and below the upper one.

Prints one row per case and seed, one ANEES row per case, the criteria that fail, and the wall and CPU
time. The machine's load changes the wall time, not the figures.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy.stats import chi2

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

SWEEPS = ROOT / "scenarios" / "sweeps"


def case_scenario(sweep_path: Path, case_name: str):
    """The merged, validated scenario of one sweep case (as ``navloop sweep`` writes it)."""
    from nodes.analysis.sweep import case_scenario as merged
    from nodes.analysis.sweep import load_sweep
    from nodes.scenario import parse_scenario

    sweep = load_sweep(sweep_path)
    case = next(c for c in sweep.cases if c.name == case_name)
    return sweep, parse_scenario(merged(sweep.base, case), sweep.base_path)


def update_checks(outputs, truth_at) -> tuple[int, int]:
    """(updates moving the RSS position error from inside to outside its a-priori 3 sigma, updates
    leaving it outside and larger), over measurement outputs with a prior."""
    meas = [o for o in outputs if o.prior_state is not None]
    if not meas:
        return 0, 0
    t = np.array([o.t for o in meas])
    r = truth_at(t)
    prior = np.array([np.linalg.norm(o.prior_state[:3] - x) for o, x in zip(meas, r, strict=True)])
    post = np.array([np.linalg.norm(o.state[:3] - x) for o, x in zip(meas, r, strict=True)])
    bound = np.array([3.0 * np.sqrt(np.trace(o.prior_covariance[:3, :3])) for o in meas])
    out = int(np.sum((prior <= bound) & (post > bound)))
    worse = int(np.sum((prior > bound) & (post > prior)))
    return out, worse


def run_case(job: tuple[str, str, int]) -> dict:
    """One sweep case on one seed: the row's figures, and the periodic-output NEES for the ANEES."""
    from nodes.analysis import requirements as req
    from nodes.analysis.align import truth_at
    from nodes.analysis.errors import errors
    from nodes.analysis.filter_stats import filter_summary
    from nodes.launch.batch import run_models

    sweep_file, case_name, seed = job
    cpu0 = time.process_time()
    sweep, scn = case_scenario(Path(sweep_file), case_name)
    sc = sweep.spacecraft or scn.names[0]
    run = run_models(scn, sc, seed)
    series = run.series(sc)
    settle = scn.settle_s
    e = errors(series).since(settle)
    stats = filter_summary(e, series, settle)
    judged = [o for o in run.outputs if o.t >= settle]
    out3s, worse = update_checks(
        judged, lambda t: truth_at(series.truth_t, series.truth_r, series.truth_v, t)[0]
    )
    periodic = [o for o in judged if o.kind == "periodic"]
    p_t = np.array([o.t for o in periodic])
    p_err = (
        np.array([o.state[:3] for o in periodic])
        - truth_at(series.truth_t, series.truth_r, series.truth_v, p_t)[0]
    )
    p_nees = [
        float(x @ np.linalg.solve(o.covariance[:3, :3], x)) for x, o in zip(p_err, periodic, strict=True)
    ]
    cfg = scn.model_params(sc, "geons")
    return {
        "sweep": sweep.name,
        "case": case_name,
        "seed": seed,
        "spacecraft": sc,
        "max_pos_m": float(e.pos_rss.max()),
        "in3s_pct": req.consistency(e)["position"],
        "nees_mean": stats["nees"]["position"]["mean"],
        "nees_pct_below_95": stats["nees"]["position"]["pct_below_95"],
        "nis_mean": stats["nis"]["mean"],
        "longest_rejected_run": stats["rejected_sets"]["longest_run"],
        "run_limit": cfg.reacquire_after_sets + 1 if cfg.reacquire_after_sets else None,
        "updates_out_of_prior_3s": out3s,
        "updates_worse_outside": worse,
        "periodic_t": p_t.tolist(),
        "periodic_nees": p_nees,
        "cpu_s": time.process_time() - cpu0,
    }


def anees(rows: list[dict]) -> dict:
    """Seed-averaged position NEES at the times every seed has a periodic output."""
    common = set(rows[0]["periodic_t"])
    for r in rows[1:]:
        common &= set(r["periodic_t"])
    times = np.array(sorted(common))
    m = len(rows)
    if not len(times):
        return {"m": m, "n": 0}
    stack = []
    for r in rows:
        lookup = dict(zip(r["periodic_t"], r["periodic_nees"], strict=True))
        stack.append([lookup[t] for t in times])
    avg = np.mean(stack, axis=0)
    lo, hi = chi2.ppf(0.025, 3 * m) / m, chi2.ppf(0.975, 3 * m) / m
    return {
        "m": m,
        "n": len(times),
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
    parser.add_argument("--json", type=Path, default=None, help="also write every figure here")
    args = parser.parse_args()
    from nodes.analysis.sweep import load_sweep

    files = sorted(SWEEPS.glob("*.yaml"))
    if args.sweeps:
        files = [f for f in files if f.stem in args.sweeps]
    jobs = []
    for f in files:
        for case in load_sweep(f).cases:
            if args.cases is None or case.name in args.cases:
                jobs += [(str(f), case.name, seed) for seed in args.seeds]
    wall0, cpu0 = time.perf_counter(), time.process_time()
    with ProcessPoolExecutor(max(1, args.jobs)) as pool:
        rows = list(pool.map(run_case, jobs))
    wall = time.perf_counter() - wall0
    cpu = time.process_time() - cpu0 + sum(r["cpu_s"] for r in rows)

    print(
        f"{'sweep':<22} {'case':<20} {'seed':>4} {'max pos m':>10} {'in3s %':>7} {'NEES':>6} "
        f"{'<95 %':>6} {'NIS':>5} {'run':>4} {'out3s':>5} {'worse':>5}"
    )
    failures, by_case = [], {}
    for r in rows:
        by_case.setdefault((r["sweep"], r["case"]), []).append(r)
        print(
            f"{r['sweep']:<22} {r['case']:<20} {r['seed']:>4} {r['max_pos_m']:>10.0f} {r['in3s_pct']:>7.2f} "
            f"{r['nees_mean']:>6.2f} {r['nees_pct_below_95']:>6.1f} {r['nis_mean'] or 0:>5.2f} "
            f"{r['longest_rejected_run']:>4} {r['updates_out_of_prior_3s']:>5} {r['updates_worse_outside']:>5}"
        )
        where = f"{r['sweep']}/{r['case']} seed {r['seed']}"
        if r["in3s_pct"] < 95.0:
            failures.append(f"{where}: position inside 3 sigma {r['in3s_pct']:.2f} % < 95 %")
        if r["run_limit"] is not None and r["longest_rejected_run"] > r["run_limit"]:
            failures.append(f"{where}: {r['longest_rejected_run']} rejected sets in a row > {r['run_limit']}")
        if r["updates_out_of_prior_3s"]:
            failures.append(f"{where}: {r['updates_out_of_prior_3s']} updates left the prior 3 sigma")
    print(
        f"\n{'sweep':<22} {'case':<20} ANEES over {len(args.seeds)} seeds: mean, % inside 95 % bounds, % below upper"
    )
    summary = []
    for (sweep, case), group in by_case.items():
        a = anees(group)
        summary.append({"sweep": sweep, "case": case, **a})
        if a["n"]:
            print(
                f"{sweep:<22} {case:<20} {a['mean']:>6.2f} {a['pct_inside']:>7.1f} {a['pct_below_upper']:>7.1f}"
                f"   bounds {a['bounds']}"
            )
            if a["pct_below_upper"] < 95.0:
                failures.append(
                    f"{sweep}/{case}: ANEES above its 95 % upper bound {100 - a['pct_below_upper']:.1f} % of the time"
                )
    print(
        f"\n{len(rows)} runs, {len(by_case)} cases x {len(args.seeds)} seeds; wall {wall:.0f} s, CPU {cpu:.0f} s "
        f"({args.jobs} processes, load average {os.getloadavg()[0]:.1f})"
    )
    print("criteria: all met" if not failures else "criteria not met:\n  " + "\n  ".join(failures))
    if args.json:
        for r in rows:
            r.pop("periodic_t"), r.pop("periodic_nees")
        args.json.write_text(
            json.dumps({"runs": rows, "anees": summary, "wall_s": wall, "cpu_s": cpu}, indent=1)
        )
    return 0 if not failures else 1


if __name__ == "__main__":
    raise SystemExit(main())
