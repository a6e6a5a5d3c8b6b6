"""A sweep's summary: sweep.json, sweep.md, bar charts with error bars and per-case error bands.

Per case, over its seeds: statistics of every maximum (of the charted spacecraft) and of every verdict's
worst value, the pass fraction of each requirement, and each quantity against the baseline case as a
paired ratio with its bootstrap 95 % interval (``nodes.sweep.stats``).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nodes.sweep import stats
from nodes.sweep.run import Outcome
from nodes.sweep.spec import Sweep

SCHEMA = "navloop-sweep/2"
_AFTER = "max_after_last_maneuver"
# sweep.json key, where in report.json's spacecraft entry, chart title, unit, scale to the unit, file
MAXIMA = (
    (
        "max_clock_bias_s",
        ("max", "clock_bias_s"),
        "maximum clock bias error",
        "µs",
        1e6,
        "max_clock_bias.png",
    ),
    ("max_pos_rss_m", ("max", "pos_rss_m"), "maximum RSS position error", "m", 1.0, "max_position.png"),
    ("max_vel_rss_m_s", ("max", "vel_rss_m_s"), "maximum RSS velocity error", "m/s", 1.0, "max_velocity.png"),
    (
        "max_pos_rss_after_last_maneuver_m",
        (_AFTER, "pos_rss_m"),
        "maximum RSS position error after the last maneuver",
        "m",
        1.0,
        "max_position_after_last_maneuver.png",
    ),
    (
        "max_vel_rss_after_last_maneuver_m_s",
        (_AFTER, "vel_rss_m_s"),
        "maximum RSS velocity error after the last maneuver",
        "m/s",
        1.0,
        "max_velocity_after_last_maneuver.png",
    ),
)
VERDICTS = ("clock_bias", "mean_sma", "relative_position", "relative_prediction")
BAND_STEP_S = 60.0


def _dig(d: Any, path: Sequence[str]) -> Any:
    for key in path:
        d = d.get(key) if isinstance(d, dict) else None
    return d


def _spacecraft(sweep: Sweep, report: dict) -> str | None:
    names = list(report["spacecraft"])
    return sweep.spacecraft if sweep.spacecraft in names else (names[0] if names else None)


def quantities(sweep: Sweep, report: dict) -> dict[str, float | None]:
    """The summarised values of one task's report: the maxima of the charted spacecraft (value only) and
    every verdict's worst value (``verdict_<id>``, in the verdict's unit)."""
    sc = report["spacecraft"].get(_spacecraft(sweep, report))
    out = {key: _dig(sc, (*where, "value")) for key, where, *_ in MAXIMA}
    for v in report["verdicts"]:
        out[f"verdict_{v['id']}"] = v["worst"]
    return out


def case_summary(sweep: Sweep, name: str, slug: str, outcomes: list[Outcome], base: list[Outcome]) -> dict:
    """One case over its seeds; ``base``: the baseline case's outcomes on the same seeds."""
    done = [o for o in outcomes if o.result]
    per_seed = [quantities(sweep, o.result.report) if o.result else None for o in outcomes]
    base_q = [quantities(sweep, o.result.report) if o.result else None for o in base]
    keys = [k for k, *_ in MAXIMA] + [f"verdict_{v}" for v in VERDICTS]
    entry: dict[str, Any] = {
        "name": name,
        "dir": slug,
        "status": "done" if len(done) == len(outcomes) else ("failed" if not done else "partial"),
        "seeds": [o.task.seed for o in outcomes],
        "seeds_done": len(done),
        "cached": sum(1 for o in done if o.result.cached),
        "failures": [{"seed": o.task.seed, "error": o.error} for o in outcomes if o.error],
        "spacecraft": _spacecraft(sweep, done[0].result.report) if done else None,
        "after_maneuver": None,
        "stats": {k: stats.describe([q[k] if q else None for q in per_seed]) for k in keys},
        "pass_fraction": {},
        "vs_baseline": {},
        "cpu_s": round(sum(o.result.cpu_s for o in done), 2),
        "tasks": [
            {"seed": o.task.seed, "report": f"{slug}/{o.task.mode}/seed-{o.task.seed}/report.json"}
            for o in done
        ],
    }
    if done:
        entry["after_maneuver"] = _dig(
            done[0].result.report["spacecraft"].get(entry["spacecraft"]), (_AFTER, "after")
        )
    for vid in VERDICTS:
        passed = [_verdict(o.result.report, vid) for o in done]
        entry["pass_fraction"][vid] = stats.pass_fraction(passed)
    for k in keys:
        entry["vs_baseline"][k] = stats.paired_ratio(
            [q[k] if q else None for q in per_seed], [q[k] if q else None for q in base_q]
        )
    return entry


def _verdict(report: dict, vid: str) -> bool | None:
    return next((v["passed"] for v in report["verdicts"] if v["id"] == vid), None)


def summarize(
    sweep: Sweep,
    outcomes: list[Outcome],
    out: Path,
    wall_s: float,
    settings: dict[str, Any],
    verification: list[dict] | None = None,
    plots: bool = True,
) -> dict[str, Any]:
    """Write sweep.json, sweep.md and the plots (bar charts; per case, the error bands); the summary."""
    by_case = {c.name: [o for o in outcomes if o.task.case == c.name] for c in sweep.cases}
    base = by_case[sweep.baseline]
    cases = [
        case_summary(sweep, c.name, c.slug, by_case[c.name], _aligned(by_case[c.name], base))
        for c in sweep.cases
    ]
    for c, case in zip(cases, sweep.cases, strict=True):
        c["overrides"] = case.overrides
    summary: dict[str, Any] = {
        "schema": SCHEMA,
        "name": sweep.name,
        "sweep_file": str(sweep.path),
        "base": str(sweep.base_path),
        "baseline": sweep.baseline,
        "settle_h": sweep.settle_h,
        **settings,
        "wall_s": round(wall_s, 3),
        "tasks": {
            "total": len(outcomes),
            "done": sum(1 for o in outcomes if o.result),
            "cached": sum(1 for o in outcomes if o.result and o.result.cached),
            "failed": sum(1 for o in outcomes if o.error),
            "cpu_s": round(sum(o.result.cpu_s for o in outcomes if o.result), 2),
        },
        "cases": cases,
        "verify_ros": verification,
        "plots": [],
    }
    if plots:
        summary["plots"] = _bar_charts(sweep, cases, out) + _band_plots(sweep, by_case, out)
    (out / "sweep.json").write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n")
    (out / "sweep.md").write_text(markdown(summary))
    return summary


def _aligned(outcomes: list[Outcome], base: list[Outcome]) -> list[Outcome]:
    """The baseline's outcomes on the seeds of ``outcomes``, in their order."""
    by_seed = {o.task.seed: o for o in base}
    return [by_seed.get(o.task.seed, Outcome(o.task)) for o in outcomes]


def _bar_charts(sweep: Sweep, cases: list[dict], out: Path) -> list[str]:
    """Figures 12-14 and 19: the median over the seeds, error bars from the 5th to the 95th percentile."""
    from nodes.analysis import plots

    files = []
    labels = [c["name"] for c in cases]
    n_seeds = max(len(c["seeds"]) for c in cases)
    for key, _, title, unit, scale, fname in MAXIMA:
        st = [c["stats"][key] for c in cases]
        if not any(s["n"] for s in st):
            continue
        med, lo, hi = ([None if s[f] is None else s[f] * scale for s in st] for f in ("median", "p5", "p95"))
        ylabel = f"{title.split(' after')[0].removeprefix('maximum ')} ({unit})"
        what = f"median and 5-95 % over {n_seeds} seeds" if n_seeds > 1 else "one seed"
        plots.bars(labels, med, ylabel, f"{sweep.name}: {title}\n({what})", out / fname, lo, hi)
        files.append(fname)
    return files


def _band_plots(sweep: Sweep, by_case: dict[str, list[Outcome]], out: Path) -> list[str]:
    """Per case: median and 5-95 % band over the seeds of the RSS position and clock-bias errors."""
    from nodes.analysis import plots

    files = []
    for case in sweep.cases:
        done = [o.result for o in by_case[case.name] if o.result]
        if not done:
            continue
        sc = _spacecraft(sweep, done[0].report)
        panels = []
        for key, label, scale in (
            ("pos_rss_m", "RSS position error (m)", 1.0),
            ("clock_bias_s", "|clock bias error| (µs)", 1e6),
        ):
            times = [r.series[f"{sc}/t"] for r in done]
            values = [np.abs(r.series[f"{sc}/{key}"]) * scale for r in done]
            grid, pct = stats.bands(times, values, BAND_STEP_S)
            panels.append((label, grid, pct))
        path = out / case.slug / "bands.png"
        path.parent.mkdir(parents=True, exist_ok=True)
        title = f"{sweep.name} / {case.name} ({sc})\nmedian and 5-95 % over {len(done)} seed(s)"
        plots.bands(panels, title, path)
        files.append(str(path.relative_to(out)))
    return files


# ---- sweep.md ---------------------------------------------------------------------------------------
def _num(v: float | None, scale: float = 1.0) -> str:
    return "–" if v is None else f"{v * scale:.4g}"


def markdown(summary: dict[str, Any]) -> str:
    n_seeds = max(len(c["seeds"]) for c in summary["cases"])
    t = summary["tasks"]
    lines = [
        f"# Sweep {summary['name']}",
        "",
        f"Base scenario `{summary['base']}`; {len(summary['cases'])} cases × {n_seeds} seeds "
        f"({summary.get('mode', '?')} mode, {summary.get('engine', '?')} engine), {t['done']}/{t['total']} tasks "
        f"done ({t['cached']} from earlier runs), {t['failed']} failed; {summary['wall_s']:.0f} s wall, "
        f"{t['cpu_s']:.0f} s CPU in tasks. Baseline case: {summary['baseline']}.",
        "",
        "Each cell: median [5th – 95th percentile] over the seeds, then max.",
        "",
        "| case | seeds | " + " | ".join(_header(title, u) for _, _, title, u, _, _ in MAXIMA) + " |",
        "|---|---|" + "---|" * len(MAXIMA),
    ]
    for c in summary["cases"]:
        cells = [_cell(c["stats"][k], scale) for k, _, _, _, scale, _ in MAXIMA]
        lines.append(f"| {c['name']} | {c['seeds_done']}/{len(c['seeds'])} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "Requirements: seeds passing / seeds where the requirement applies; worst value, median [5th – 95th].",
        "",
        "| case | " + " | ".join(VERDICTS) + " |",
        "|---|" + "---|" * len(VERDICTS),
    ]
    for c in summary["cases"]:
        cells = []
        for vid in VERDICTS:
            pf, st = c["pass_fraction"][vid], c["stats"][f"verdict_{vid}"]
            frac = (
                "n/a"
                if pf["of"] == 0
                else f"{pf['passed']}/{pf['of']}" + ("" if pf["passed"] == pf["of"] else " **FAIL**")
            )
            scale = 1e6 if vid == "clock_bias" else 1.0
            cells.append(
                frac
                + (
                    ""
                    if st["n"] == 0
                    else f"; {_num(st['median'], scale)} [{_num(st['p5'], scale)} – {_num(st['p95'], scale)}]"
                )
            )
        lines.append(f"| {c['name']} | " + " | ".join(cells) + " |")
    lines += [
        "",
        f"Against the baseline ({summary['baseline']}), paired over the common seeds: ratio of the means "
        "[bootstrap 95 % interval]; **bold** when the interval excludes 1.",
        "",
        "| case | " + " | ".join(_header(title, None) for _, _, title, *_ in MAXIMA) + " |",
        "|---|" + "---|" * len(MAXIMA),
    ]
    for c in summary["cases"]:
        if c["name"] != summary["baseline"]:
            lines.append(
                f"| {c['name']} | " + " | ".join(_ratio(c["vs_baseline"][k]) for k, *_ in MAXIMA) + " |"
            )
    lines += _verification_md(summary.get("verify_ros"))
    errors = [
        f"- {c['name']} seed {f['seed']}: {f['error'].splitlines()[0]}"
        for c in summary["cases"]
        for f in c["failures"]
    ]
    if errors:
        lines += ["", "Failures:", "", *errors]
    if summary["plots"]:
        lines += ["", *[f"![{p}]({p})" for p in summary["plots"]]]
    return "\n".join(lines) + "\n"


def _header(title: str, unit: str | None) -> str:
    return title.replace("maximum ", "max ") + (f" ({unit})" if unit else "")


def _cell(st: dict, scale: float) -> str:
    if not st["n"]:
        return "–"
    return f"{_num(st['median'], scale)} [{_num(st['p5'], scale)} – {_num(st['p95'], scale)}], {_num(st['max'], scale)}"


def _ratio(r: dict) -> str:
    if r["ratio"] is None:
        return "–"
    if r["ci95"] is None:
        return f"{r['ratio']:.3g} (n = {r['n']})"
    lo, hi = r["ci95"]
    digits = 3  # more where a significant interval would otherwise print as "1 – 1"
    while digits < 7 and r["significant"] and f"{lo:.{digits}g}" == f"{hi:.{digits}g}" == f"{1.0:.{digits}g}":
        digits += 1
    text = f"{r['ratio']:.{digits}g} [{lo:.{digits}g} – {hi:.{digits}g}]"
    return f"**{text}**" if r["significant"] else text


def _verification_md(checks: list[dict] | None) -> list[str]:
    if checks is None:
        return []
    bad = [c for c in checks if not c["equal"]]
    lines = ["", f"ROS verification (`--verify-ros {len(checks)}`): {len(checks) - len(bad)}/{len(checks)} tasks "
             "rerun in the full emulation gave the batch runner's estimator output byte for byte."]  # fmt: skip
    lines += [f"- {c['case']} seed {c['seed']}: **DIFFERS**: {c['error']}" for c in bad]
    return lines
