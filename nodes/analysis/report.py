"""``analyze``: one bag -> errors, requirement verdicts, report.json, report.md and plots.

The report.json schema is documented in ``nodes/analysis/README.md`` (``SCHEMA`` names its version).
"""

from __future__ import annotations

import contextlib
import json
import os
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any

import numpy as np

from nodes.analysis import requirements as req
from nodes.analysis.bagio import Bag, SpacecraftSeries
from nodes.analysis.errors import ErrorSeries, Maneuver, errors, maneuvers
from nodes.analysis.filter_stats import filter_summary

SCHEMA = "navloop-analysis/1"
HOUR = 3600.0


def _h(t: float | None) -> float | None:
    return None if t is None else round(t / HOUR, 6)


def _peak(t: np.ndarray, values: np.ndarray) -> dict[str, float | None]:
    """Largest |value| and when (hours)."""
    a = np.abs(values)
    if not len(a) or not np.isfinite(a).any():
        return {"value": None, "t_h": None}
    i = int(np.nanargmax(a))
    return {"value": float(a[i]), "t_h": _h(float(t[i]))}


def _rms(values: np.ndarray) -> float | None:
    v = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(v**2))) if len(v) else None


def spacecraft_summary(
    e: ErrorSeries, n_without_truth: int, n_settling: int, mans: list[Maneuver], series, sma, settle_s: float
) -> dict[str, Any]:
    rtn = ("radial", "along", "cross")
    peaks = {
        "pos_rss_m": _peak(e.t, e.pos_rss),
        "vel_rss_m_s": _peak(e.t, e.vel_rss),
        **{f"pos_{axis}_m": _peak(e.t, e.pos[:, k]) for k, axis in enumerate("xyz")},
        **{f"vel_{axis}_m_s": _peak(e.t, e.vel[:, k]) for k, axis in enumerate("xyz")},
        **{f"pos_{axis}_m": _peak(e.t, e.pos_rtn[:, k]) for k, axis in enumerate(rtn)},
        **{f"vel_{axis}_m_s": _peak(e.t, e.vel_rtn[:, k]) for k, axis in enumerate(rtn)},
        "clock_bias_s": _peak(e.t, e.clock[:, 0]),
        "clock_drift_s_s": _peak(e.t, e.clock[:, 1]),
        "clock_drift_rate_s_s2": _peak(e.t, e.clock[:, 2]),
    }
    if sma is not None:
        peaks["mean_sma_above_3re_m"] = _peak(*sma)
    return {
        "n_estimates": len(e.t),
        "n_estimates_without_truth": int(n_without_truth),
        "n_estimates_settling": int(n_settling),
        "span_h": [_h(float(e.t[0])), _h(float(e.t[-1]))] if len(e.t) else None,
        "maneuvers": [
            {"label": m.label, "start_h": _h(m.start), "end_h": _h(m.end), "delta_v_m_s": m.delta_v}
            for m in mans
        ],
        "max": peaks,
        "max_after_last_maneuver": _after_last_maneuver(e, mans),
        "rms": {
            "pos_rss_m": _rms(e.pos_rss),
            "vel_rss_m_s": _rms(e.vel_rss),
            "clock_bias_s": _rms(e.clock[:, 0]),
        },
        "consistency_3sigma_pct": req.consistency(e),
        "filter": filter_summary(e, series, settle_s),
        "radius_re": {"min": float(e.radius_re.min()), "max": float(e.radius_re.max())} if len(e.t) else None,
        "svs_tracked": {
            "max": int(series.n_sv.max()) if len(series.n_sv) else 0,
            "mean": float(series.n_sv.mean()) if len(series.n_sv) else 0.0,
            "sets": len(series.n_sv),
            "sets_with_none": int((series.n_sv == 0).sum()),
        },
    }


def scenario_settle_s(scenario: dict[str, Any]) -> tuple[float, str]:
    """The judged window's start from a bag's scenario mapping, and where it came from."""
    value = (scenario.get("analysis") or {}).get("settle_s")
    if isinstance(value, int | float) and not isinstance(value, bool) and value >= 0:
        return float(value), "scenario analysis.settle_s"
    return 0.0, "none"


def _convergence_hint(v: req.Verdict, first_t: float) -> req.Verdict:
    """A failure within the first hour of estimates is often the filter's initial convergence: say so."""
    if v.passed is not False or v.t is None or v.t - first_t > HOUR or v.id == "relative_prediction":
        return v
    hint = "worst within the first hour of estimates (initial convergence? see --settle-h)"
    return replace(v, note=f"{v.note}; {hint}" if v.note else hint)


def _after_last_maneuver(e: ErrorSeries, mans: list[Maneuver]) -> dict[str, Any] | None:
    """Maxima after the end of the last maneuver: the seed's sweeps compare the errors of the propagation
    that follows M2 (Figures 13, 14, 19)."""
    if not mans:
        return None
    after = e.t > mans[-1].end
    t = e.t[after]
    return {
        "after": mans[-1].label,
        "from_h": _h(mans[-1].end),
        "pos_rss_m": _peak(t, e.pos_rss[after]),
        "vel_rss_m_s": _peak(t, e.vel_rss[after]),
        "clock_bias_s": _peak(t, e.clock[after, 0]),
    }


def _verdict_json(v: req.Verdict, epoch) -> dict[str, Any]:
    d = asdict(v)
    d["t_h"] = _h(d.pop("t"))
    d["epoch_gps"] = None if v.t is None else (epoch + v.t).to_iso("GPS", digits=3)
    return d


def analyze(
    bag: Bag,
    out_dir: str | Path | None,
    predictor: req.Predictor | None = None,
    mean_sma_fn: req.MeanSma | None = None,
    predict_every: float = req.DAY,
    make_plots: bool = True,
    jobs: int | None = None,
    settle_s: float | None = None,
) -> dict[str, Any]:
    """Analyse a decoded bag; writes report.json, report.md and the plots into out_dir (nothing at all when
    it is None); returns the report.

    Verdicts, maxima and consistency use the estimates from ``settle_s`` on (the filter's initial
    convergence excluded; default: the scenario's ``analysis.settle_s``, else 0); the plots show
    everything. With ``jobs`` > 1 (default: the machine's cores)
    the plots and the predictions from the start epochs share a pool of ``jobs`` processes (a given
    ``predictor`` must then pickle)."""
    out = None if out_dir is None else Path(out_dir)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    settle_from = "--settle-h"
    if settle_s is None:
        settle_s, settle_from = scenario_settle_s(bag.scenario)
    series = list(bag.spacecraft.values())
    all_errs = [errors(s) for s in series]
    errs = [e.since(settle_s) for e in all_errs]
    mans = {s.name: maneuvers(s.accel_t, s.accel) for s in series}
    all_mans = [m for lst in mans.values() for m in lst]
    if predictor is None and len(errs) > 1:
        from nodes.analysis.predict import OnboardPredictor

        where = f"{bag.path}: custom_data scenario"
        predictor = OnboardPredictor(bag.epoch, bag.scenario, list(bag.spacecraft), where=where)
    jobs = jobs or os.cpu_count() or 1
    with ProcessPoolExecutor(jobs) if jobs > 1 else contextlib.nullcontext() as pool:
        run = pool.submit if pool else _now  # plot tasks go to the pool, or are done here and now
        plotting = []
        if make_plots and out is not None:
            for s, e in zip(series, all_errs, strict=True):
                plotting.append(run(_plot_spacecraft, out, s, e, mans[s.name]))
            plotting.append(run(_plot_pairs, out, req.pairs(all_errs), all_mans))
        smas = {e.name: req.mean_sma_error(e, mean_sma_fn or req.default_mean_sma()) for e in errs}
        pair_list = req.pairs(errs)
        preds = []
        if len(errs) > 1:
            map_fn = pool.map if pool else map
            preds = req.predict_growth(errs, series, all_mans, predictor, every=predict_every, map_fn=map_fn)
        plot_files = [name for task in plotting for name in task.result()]
    verdicts = [
        req.clock_bias(errs),
        req.mean_sma(smas),
        req.relative_position(pair_list),
        req.relative_prediction(preds, len(errs)),
    ]
    first = min((e.t[0] for e in errs if len(e.t)), default=0.0)
    verdicts = [_convergence_hint(v, first) if settle_s == 0.0 else v for v in verdicts]
    report: dict[str, Any] = {
        "schema": SCHEMA,
        "bag": str(bag.path),
        "scenario": bag.scenario.get("name"),
        "epoch_gps": bag.epoch.to_iso("GPS", digits=3),
        "settle_h": _h(settle_s),
        "settle_from": settle_from,
        "verdicts": [_verdict_json(v, bag.epoch) for v in verdicts],
        "spacecraft": {
            e.name: spacecraft_summary(
                e, len(s.est_t) - len(a.t), len(a.t) - len(e.t), mans[e.name], s, smas[e.name], settle_s
            )
            for e, a, s in zip(errs, all_errs, series, strict=True)
        },
        "pairs": {p.name: _pair_summary(p) for p in pair_list},
        "predictions": [_prediction_json(p) for p in preds],
        "plots": plot_files,
    }
    if out is not None:
        (out / "report.json").write_text(report_json(report) + "\n")
        (out / "report.md").write_text(markdown(report))
    return report


def report_json(report: dict[str, Any]) -> str:
    """report.json's text (numpy scalars as numbers; NaN is an error)."""
    return json.dumps(report, indent=2, allow_nan=False, default=_json_default)


def _prediction_json(p: req.Prediction) -> dict[str, Any]:
    return {
        "pair": p.pair,
        "t0_h": _h(p.t0),
        "initial_m": p.initial,
        "growth_m_per_day": p.growth,
        "t_worst_h": _h(p.t_worst),
    }


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {obj!r}")


def _pair_summary(p: req.PairSeries) -> dict[str, Any]:
    if not len(p.t):
        return {"n": 0}
    ratio = p.error / p.threshold
    i, j = int(np.argmax(p.error)), int(np.argmax(ratio))
    return {
        "n": len(p.t),
        "max_error_m": float(p.error[i]),
        "max_error_t_h": _h(float(p.t[i])),
        "worst_ratio": float(ratio[j]),
        "worst_ratio_t_h": _h(float(p.t[j])),
        "separation_m": {"min": float(p.separation.min()), "max": float(p.separation.max())},
    }


def _now(fn, *args) -> Future:
    """``fn(*args)`` run at once, as a finished Future (the no-pool stand-in for ``submit``)."""
    done: Future = Future()
    done.set_result(fn(*args))
    return done


def _plot_spacecraft(out: Path, s: SpacecraftSeries, e: ErrorSeries, m: list[Maneuver]) -> list[str]:
    """Figures 4-8 of one spacecraft; returns the file names."""
    from nodes.analysis import plots

    files = [
        plots.radius_and_svs(s, m, out / f"{s.name}_radius_svs.png"),
        plots.clock(e, m, out / f"{s.name}_clock.png"),
        plots.rss(e, "position", m, out / f"{s.name}_position.png"),
        plots.rss(e, "velocity", m, out / f"{s.name}_velocity.png"),
    ]
    return [f.name for f in files]


def _plot_pairs(out: Path, pair_list: list[req.PairSeries], all_mans: list[Maneuver]) -> list[str]:
    from nodes.analysis import plots

    return [plots.relative(pair_list, all_mans, out / "relative_position.png").name] if pair_list else []


def _fmt(value: float | None, unit: str) -> str:
    if value is None:
        return "–"
    if unit == "s":
        return f"{value * 1e6:.3f} µs"
    return f"{value:.4g} {unit}"


def _mean_pct(d: dict) -> str:
    return "–" if d["mean"] is None else f"{d['mean']:.3g} / {d['pct_below_95']:.1f}"


def markdown(report: dict[str, Any]) -> str:
    """A person's summary: the verdict table first, then per-spacecraft figures and the plots."""
    lines = [f"# Navigation analysis: {report.get('scenario') or report['bag']}", ""]
    lines += ["| requirement | worst | threshold | when (h) | where | verdict |", "|---|---|---|---|---|---|"]
    for v in report["verdicts"]:
        verdict = {True: "**PASS**", False: "**FAIL**", None: "n/a"}[v["passed"]]
        when = "–" if v["t_h"] is None else f"{v['t_h']:.2f}"
        lines.append(
            f"| {v['requirement']} | {_fmt(v['worst'], v['unit'])} | {_fmt(v['threshold'], v['unit'])} "
            f"| {when} | {v['where'] or '–'} | {verdict} |"
        )
    notes = [f"- {v['id']}: {v['note']}" for v in report["verdicts"] if v["note"]]
    settle = (
        f" Verdicts and maxima from {report['settle_h']:g} h on ({report['settle_from']})."
        if report["settle_h"]
        else ""
    )
    lines += ["", *notes, "", f"Bag `{report['bag']}`, epoch {report['epoch_gps']} GPS.{settle}", ""]
    lines += [
        "| spacecraft | max RSS pos (m) @ h | max RSS vel (m/s) @ h | max clock bias (µs) @ h "
        "| max mean-SMA err >3 Re (m) | within 3σ pos / vel / bias (%) | maneuvers |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, s in report["spacecraft"].items():
        mx, c = s["max"], s["consistency_3sigma_pct"]

        def at(q: dict, scale: float = 1.0) -> str:
            return "–" if q["value"] is None else f"{q['value'] * scale:.4g} @ {q['t_h']:.2f}"

        pct = " / ".join(
            "–" if c[k] is None else f"{c[k]:.1f}" for k in ("position", "velocity", "clock_bias")
        )
        mans = ", ".join(
            f"{m['label']} {m['start_h']:.2f} h ({m['delta_v_m_s']:.3g} m/s)" for m in s["maneuvers"]
        )
        sma = at(mx["mean_sma_above_3re_m"]) if "mean_sma_above_3re_m" in mx else "–"
        lines.append(
            f"| {name} | {at(mx['pos_rss_m'])} | {at(mx['vel_rss_m_s'])} | {at(mx['clock_bias_s'], 1e6)} "
            f"| {sma} | {pct} | {mans or '–'} |"
        )
    lines += [
        "",
        "| spacecraft | NEES pos mean / % below 95 % bound | NEES vel mean / % | NIS mean / % below 95 % bound "
        "| used / residual-edited / low ray | longest run of rejected sets (ends @ h) |",
        "|---|---|---|---|---|---|",
    ]
    for name, s in report["spacecraft"].items():
        f = s["filter"]
        npos, nvel, nis, m = f["nees"]["position"], f["nees"]["velocity"], f["nis"], f["measurements"]
        run = f["rejected_sets"]
        end = "" if run["longest_run_end_h"] is None else f" ({run['longest_run_end_h']:.2f})"
        lines.append(
            f"| {name} | {_mean_pct(npos)} | {_mean_pct(nvel)} | {_mean_pct(nis)} "
            f"| {m['used']} / {m['residual_edited']} / {m['low_ray']} | {run['longest_run']}{end} |"
        )
    if report["pairs"]:
        lines += ["", "| pair | max relative error (m) @ h | worst error/threshold @ h |", "|---|---|---|"]
        for name, p in report["pairs"].items():
            if p["n"]:
                lines.append(
                    f"| {name} | {p['max_error_m']:.4g} @ {p['max_error_t_h']:.2f} "
                    f"| {p['worst_ratio']:.3f} @ {p['worst_ratio_t_h']:.2f} |"
                )
    if report["plots"]:
        lines += ["", "## Plots", ""] + [f"![{p}]({p})" for p in report["plots"]]
    return "\n".join(lines) + "\n"
