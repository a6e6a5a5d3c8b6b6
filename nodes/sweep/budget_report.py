"""An error budget's outputs: budget.json, budget.md and one stacked bar chart per requirement."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from nodes.sweep.budget import ALL, QUANTITIES, WORST, Plan, Quantity, budget, report_quantities
from nodes.sweep.run import Outcome

SCHEMA = "navloop-budget/1"
QUANTITY = {q.id: q for q in QUANTITIES}


def summarize(
    plan: Plan, outcomes: Sequence[Outcome], out: Path, settings: Mapping[str, Any], plots: bool = True
) -> dict[str, Any]:
    """Write budget.json, budget.md and (``plots``) the charts into ``out``; returns the summary."""
    sweep = plan.sweep
    names = [s.name for s in plan.sources]
    values = {c.name: [] for c in sweep.cases}
    for o in outcomes:
        values[o.task.case].append(report_quantities(o.result.report) if o.result else None)
    table = budget(values, names)
    done = [o for o in outcomes if o.result]
    summary: dict[str, Any] = {
        "schema": SCHEMA,
        "scenario": sweep.base.get("name"),
        "scenario_path": str(sweep.base_path),
        "seeds": list(sweep.seeds),
        "settle_h": sweep.settle_h,
        **dict(settings),
        "sources": [{"name": s.name, "label": s.label} for s in plan.sources],
        "absent": [{"name": s.name, "label": s.label} for s in plan.absent],
        "quantities": [vars(q) for q in QUANTITIES if q.id in table],
        "budget": table,
        "verdicts": _verdicts(outcomes, table, plan),
        "cases": [
            {
                "name": c.name,
                "dir": c.slug,
                "set": c.overrides,
                "seeds_done": sum(1 for o in done if o.task.case == c.name),
                "failures": [
                    {"seed": o.task.seed, "error": o.error}
                    for o in outcomes
                    if o.task.case == c.name and o.error
                ],
            }
            for c in sweep.cases
        ],
        "tasks": {
            "total": len(outcomes),
            "done": len(done),
            "cached": sum(1 for o in done if o.result.cached),
            "failed": len(outcomes) - len(done),
        },
        "cpu_s": round(sum(o.result.cpu_s for o in done), 2),
        "plots": [],
    }
    out.mkdir(parents=True, exist_ok=True)
    if plots:
        summary["plots"] = [_chart(QUANTITY[qid], rows, plan, out).name for qid, rows in table.items()]
    (out / "budget.json").write_text(json.dumps(summary, indent=1, allow_nan=False) + "\n")
    (out / "budget.md").write_text(markdown(summary))
    return summary


def _verdicts(outcomes: Sequence[Outcome], table: Mapping, plan: Plan) -> dict[str, Any]:
    """Per requirement, from the all-on runs: pass/fail per seed, where the worst was, and for a failing
    one the sources that drive it (largest contributions first)."""
    out = {}
    for o in outcomes:
        if o.task.case != ALL or o.result is None:
            continue
        for v in o.result.report["verdicts"]:
            entry = out.setdefault(v["id"], {"passed": [], "where": [], "driven_by": []})
            entry["passed"].append(v["passed"])
            entry["where"].append(v["where"])
    labels = {s.name: s.label for s in plan.sources}
    for vid, entry in out.items():
        entry["failing"] = any(p is False for p in entry["passed"])
        row = table.get(vid, {}).get(WORST) or next(iter(table.get(vid, {}).values()), None)
        if not entry["failing"] or row is None:
            continue
        threshold = QUANTITY[vid].threshold
        contrib = row["alone"] or row["without"]
        positive = sum(c * c for c in contrib.values() if c > 0) + row["floor"] ** 2
        for name, c in sorted(contrib.items(), key=lambda kv: -kv[1]):
            if c > 0:
                alone = (row["floor"] ** 2 + c * c) ** 0.5  # the source on alone, as run
                entry["driven_by"].append(
                    {
                        "source": name,
                        "label": labels[name],
                        "contribution": c,
                        "variance_share": c * c / positive,
                        "fails_alone": None if not row["alone"] else alone > threshold,
                    }
                )
        if row["without"]:
            name = max(row["without"], key=row["without"].get)
            d = row["without"][name]
            left = max(row["all_on"] ** 2 - d * abs(d), 0.0) ** 0.5  # the value with it switched off
            entry["largest_reduction"] = {
                "source": name, "label": labels[name], "contribution": d, "without": left,
                "passes_without": left <= threshold,
            }  # fmt: skip
    return out


# ---- markdown ---------------------------------------------------------------------------------------
def _n(x: float | None) -> str:
    return "–" if x is None else f"{x:.4g}"


def _where_order(rows: Mapping[str, Any]) -> list[str]:
    return sorted(rows, key=lambda w: (w != WORST, w))


def markdown(summary: Mapping[str, Any]) -> str:
    s = summary
    lines = [
        f"# Error budget: {s['scenario']}",
        "",
        f"Scenario `{s['scenario_path']}`, seeds {', '.join(map(str, s['seeds']))} (values over seeds as RMS), "
        f"verdicts and maxima from {s['settle_h']:g} h on, method `{s['method']}`, {s['tasks']['done']}/"
        f"{s['tasks']['total']} tasks ({s['tasks']['cached']} cached), {s['cpu_s']:.0f} s CPU in the tasks.",
        "",
        "How to read: each source's contribution is measured on the same random streams, switched on alone "
        "over the all-off floor, c = sqrt(only² − floor²), and, in brackets, switched off from the all-on "
        "run, d = sqrt(all² − without²) (negative: the source made the quantity smaller). Independent "
        "errors add in RSS: the rows *RSS* give sqrt(floor² + Σ c²) (and Σ d²) against the all-on value, "
        "with the difference. A maximum over time is not additive and sources can cancel, so the "
        "difference says how far this quantity is from that model.",
        "",
    ]
    if s["absent"]:
        lines += [
            "Not in this scenario (the switch changes nothing, so not run): "
            + ", ".join(a["label"] for a in s["absent"])
            + ".",
            "",
        ]
    lines += _failing_md(s)
    labels = {x["name"]: x["label"] for x in s["sources"]}
    charted = {Path(p).stem.removeprefix("budget_") for p in s["plots"]}
    for q in s["quantities"]:
        lines += _quantity_md(q, s["budget"][q["id"]], labels, q["id"] in charted)
    return "\n".join(lines) + "\n"


def _quantity_md(
    q: Mapping[str, Any], rows: Mapping[str, Any], labels: Mapping[str, str], chart: bool
) -> list[str]:
    """One requirement's table: a row per source, a column per spacecraft or pair."""
    wheres = _where_order(rows)
    thr = "" if q["threshold"] is None else f", threshold {q['threshold']:g} {q['unit']}"
    lines = [f"## {q['label']} ({q['unit']}{thr})", ""]
    lines += ["| source | " + " | ".join(wheres) + " |", "|---|" + "---|" * len(wheres)]

    def line(label: str, fn) -> str:
        return f"| {label} | " + " | ".join(fn(rows[w]) for w in wheres) + " |"

    lines.append(line("**all on**", lambda r: f"**{_n(r['all_on'])}**"))
    for name, label in labels.items():
        lines.append(line(label, lambda r, k=name: _pair(r["alone"].get(k), r["without"].get(k))))
    lines.append(line("floor (all off)", lambda r: _n(r["floor"])))
    lines.append(
        line("RSS (on alone; switched off)", lambda r: _pair(r.get("rss_alone"), r.get("rss_without")))
    )
    lines.append(
        line(
            "RSS − all on",
            lambda r: _pair(r.get("rss_alone_minus_all_on"), r.get("rss_without_minus_all_on")),
        )
    )
    lines.append(line("driver", lambda r: labels.get(r.get("driver_alone") or r.get("driver_without"), "–")))
    if chart:
        lines += ["", f"![{q['id']}](budget_{q['id']}.png)"]
    return [*lines, ""]


def _pair(a: float | None, b: float | None) -> str:
    if a is None and b is None:
        return "–"
    if b is None:
        return _n(a)
    return f"{_n(a)} ({_n(b)})"


def _failing_md(s: Mapping[str, Any]) -> list[str]:
    lines = ["## Verdicts of the all-on run and what drives the failing ones", ""]
    for vid, v in s["verdicts"].items():
        q = QUANTITY[vid]
        state = {True: "PASS", False: "FAIL", None: "n/a"}
        seeds = ", ".join(state[p] for p in v["passed"])
        where = ", ".join(sorted({w for w in v["where"] if w}))
        text = f"- **{vid}**: {seeds} ({where or '–'})"
        if v["failing"] and v["driven_by"]:
            parts = [
                f"{d['label']} {d['contribution']:.4g} {q.unit} ({100 * d['variance_share']:.0f} %)"
                for d in v["driven_by"][:3]
            ]
            text += f"; driven by {parts[0]}" + (f", then {', '.join(parts[1:])}" if parts[1:] else "")
            text += " of the worst value's one-at-a-time variance"
            alone = [d["label"] for d in v["driven_by"] if d["fails_alone"]]
            if alone:
                text += f"; on alone, {', '.join(alone)} already fail{'s' if len(alone) == 1 else ''} it"
        r = v.get("largest_reduction")
        if v["failing"] and r:
            verdict = "would pass" if r["passes_without"] else "still fails"
            text += f"; switching off {r['label']} lowers it most, to {r['without']:.4g} {q.unit} ({verdict})"
        lines.append(text)
    return [*lines, ""]


# ---- chart ------------------------------------------------------------------------------------------
def _chart(q: Quantity, rows: Mapping[str, Any], plan: Plan, out: Path) -> Path:
    """Per spacecraft/pair, a bar of the RSS of the one-at-a-time contributions split into each source's
    share of that variance (the floor at the bottom), the all-on value as a black tick."""
    import matplotlib

    from nodes.analysis import plots

    wheres = _where_order(rows)
    key = "alone" if any(rows[w]["alone"] for w in wheres) else "without"
    colours = matplotlib.colormaps["tab20"].colors
    variances = [("floor (all off)", [rows[w]["floor"] ** 2 for w in wheres], "0.6")]
    variances += [
        (s.label, [max(rows[w][key].get(s.name, 0.0), 0.0) ** 2 for w in wheres], colours[i % 20])
        for i, s in enumerate(plan.sources)
    ]
    total = np.sum([v for _, v, _ in variances], axis=0)
    scale = np.divide(np.sqrt(total), total, out=np.zeros_like(total), where=total > 0)
    layers = [(label, np.asarray(v) * scale, colour) for label, v, colour in variances]
    on = "on alone" if key == "alone" else "switched off"
    return plots.stacked_bars(
        wheres,
        layers,
        [rows[w]["all_on"] for w in wheres],
        q.threshold,
        q.unit,
        f"{q.label}\nbar: RSS of the contributions ({on}), split by share of variance",
        out / f"budget_{q.id}.png",
    )
