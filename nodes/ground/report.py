"""Outputs of a lincov study: lincov.json, lincov.md (tables like seed 001 Tables 2, 4 and 5, with the
seed's figures alongside where the scenario lists them, and the requirement verdicts) and plots."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from nodes.ground.relative import rss
from nodes.ground.study import HOUR, Study

TOP = 6  # contributors listed per case
# seed figure -> (our averaged figure, factor to the seed's unit, description)
SEED_FIGURES = {
    "maneuver_planning_mmps": ("avg_maneuver_planning_vel_mps", 1e3, "maneuver planning, vel @ execution (mm/s)"),
    "thruster_calibration_mmps": ("avg_thruster_calibration_vel_mps", 1e3, "thruster calibration, vel @ apogee (mm/s)"),
    "relative_pos_m": ("relative_pos_at_planning_m", 1.0, "relative position @ planning (m)"),
    "relative_vel_mmps": ("relative_vel_at_planning_mps", 1e3, "relative velocity @ planning (mm/s)"),
    "acquisition_bound_m": ("avg_max_pos_prediction_24h_m", 1.0, "max position over the 24-h prediction (m, seed: bound)"),
}  # fmt: skip
GAP = 2.0  # a figure off by more than this factor is flagged


def seed_rows(study: Study) -> list[dict]:
    """Every seed figure of the scenario next to ours: case, figure, ours, seed, ratio, flag."""
    rows = []
    for res in study.cases:
        seed = study.scenario.seed_comparison.get(res.case.name, {})
        for key, (ours_key, scale, label) in SEED_FIGURES.items():
            if key not in seed or ours_key not in res.figures:
                continue
            ours, theirs = res.figures[ours_key] * scale, seed[key]
            ratio = ours / theirs
            bound = key == "acquisition_bound_m"
            gap = (ratio > GAP) if bound else (ratio > GAP or ratio < 1.0 / GAP)
            rows.append({"case": res.case.name, "figure": key, "label": label, "ours": ours, "seed": theirs,
                         "ratio": ratio, "beyond_factor_2": bool(gap)})  # fmt: skip
    return rows


def _settings(study: Study) -> list[str]:
    """The modelling settings in force, scenario-wide and per case where they differ from the defaults."""
    scen, d = study.scenario, study.scenario.dynamics
    grav = f"{d.gravity_model.upper()} {d.gravity_degree}x{d.gravity_order}"
    err = (
        "none"
        if d.error_model is None
        else f"{d.error_model.upper()} - {d.gravity_model.upper()} to degree {d.error_degree}, 3-sigma 300 %"
    )
    drag = "off" if d.drag is None else f"{d.drag}, C_D {d.cd:g}, {d.drag_area_m2:g} m^2"
    srp_txt = (
        "off" if not d.srp else f"C_R {d.cr:g}, {d.srp_area_m2:g} m^2, shadow {'on' if d.shadow else 'off'}"
    )
    L = [
        f"- Dynamics: {grav}; third bodies {', '.join(d.third_bodies) or 'none'} ({d.ephemeris}); drag {drag}; "
        f"SRP {srp_txt}; mass {d.mass_kg:g} kg; gravity-field error (POTERROR) {err}.",
        f"- Measurements every {scen.data_interval_s:g} s, light time {'on' if scen.light_time else 'off'}; "
        f"a priori 1-sigma {scen.apriori_pos_m:g} m, {scen.apriori_vel_mps:g} m/s; "
        f"noise {_sigmas_text(scen.noise) or 'Table A-3'}; weights "
        f"{'= noise' if scen.weights == 'noise' else _sigmas_text(scen.weights) or 'Table A-3'}.",
    ]
    for res in study.cases:
        c, bits = res.case, []
        if c.weights is not None:
            bits.append("weights " + ("= noise" if c.weights == "noise" else _sigmas_text(c.weights)))
        if c.noise:
            bits.append("noise " + _sigmas_text(c.noise))
        if c.consider:
            bits.append(
                "consider "
                + ", ".join(
                    f"{k} {'off' if v == 0 else f'x{v:g}'}" for k, v in c.consider.items() if v != 1.0
                )
            )
        if c.tracking is not None:
            t = c.tracking
            bits.append(f"tracking: DSN {list(t.dsn_contacts_per_rev)} per rev, {t.contact_min:g}-min contacts, "
                        f"{t.budget_h_per_6h:g} h per 6 h, relays {', '.join(t.relays) or 'none'}")  # fmt: skip
        if bits:
            L.append(f"- Case {c.name}: " + "; ".join(bits) + ".")
    return L


def _sigmas_text(spec) -> str:
    units = {"range": "m", "rate": "m/s"}
    return "; ".join(
        f"{who} " + ", ".join(f"{t} {v:g} {units[t]}" for t, v in vals.items()) for who, vals in spec.items()
    )


def _contributors(sol, k: int, block: slice) -> list[tuple[str, float]]:
    d = sol.contributions(k)[0][block]
    mag = 3 * np.linalg.norm(d, axis=0)
    order = np.argsort(-mag)
    noise = 3 * np.sqrt(np.trace(sol.p_noise(k)[0][block, block]))
    return [("NOISE", float(noise))] + [(sol.consider[j].name, float(mag[j])) for j in order[:TOP]]


def _fmt(x, scale=1.0, digits=1) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return f"{x * scale:.{digits}f}"


def _verdict(ok) -> str:
    return "-" if ok is None else ("PASS" if ok else "FAIL")


def to_json(study: Study) -> dict:
    ref, scen = study.ref, study.scenario
    out = {
        "scenario": scen.name,
        "file": scen.path,
        "epoch_utc": scen.epoch_utc,
        "units": "3-sigma; m, m/s, deg; times in h from the epoch",
        "reference": {
            "period_h": ref.period_s / HOUR,
            "planning_h": ref.t_plan / HOUR,
            "execution_h": ref.t_exec / HOUR,
            "apogees_h": [a / HOUR for a in ref.apogees],
            "perigees_h": [p / HOUR for p in ref.perigees],
            "burn": {"start_h": ref.burn.start_s / HOUR, "duration_s": ref.burn.duration_s},
        },
        "visibility_windows_h": {n: [[a / HOUR, b / HOUR] for a, b in w] for n, w in study.windows.items()},
        "consider_parameters": [
            {"name": p.name, "sigma_3": 3 * p.sigma, "correlated": p.correlated} for p in study.params
        ],
        "cases": [],
        "seed_comparison": seed_rows(study),
        "variants": [
            {
                "name": v.name,
                "label": v.label,
                "cases": [{"name": r.case.name, "figures": r.figures} for r in vs.cases],
            }
            for v, vs in study.variants
        ],
    }
    for res in study.cases:
        c = res.case
        entry = {
            "name": c.name,
            "label": c.label,
            "arc_h": c.arc_h,
            "solve_for": list(c.solve_for),
            "figures": res.figures,
            "seed": scen.seed_comparison.get(c.name, {}),
            "spacecraft": [],
        }
        for s in res.spacecraft:
            t = ref.arc.t[s.k_out] / HOUR
            step = max(1, len(t) // 400)
            k_plan = ref.index(ref.t_plan)
            entry["spacecraft"].append(
                {
                    "name": s.name,
                    "figures": s.figures,
                    "contacts": [
                        {
                            "tracker": x.tracker,
                            "kind": x.kind,
                            "start_h": x.start / HOUR,
                            "end_h": x.end / HOUR,
                        }
                        for x in s.contacts
                    ],
                    "contributors_at_planning": {
                        "position_m": _contributors(s.solution, k_plan, slice(0, 3)),
                        "velocity_mps": _contributors(s.solution, k_plan, slice(3, 6)),
                    },
                    "history": {
                        "t_h": t[::step].tolist(),
                        "pos_total_m": (3 * rss(s.p_total, "pos"))[::step].tolist(),
                        "vel_total_mps": (3 * rss(s.p_total, "vel"))[::step].tolist(),
                        "pos_noise_m": (3 * rss(s.p_noise, "pos"))[::step].tolist(),
                        "vel_noise_mps": (3 * rss(s.p_noise, "vel"))[::step].tolist(),
                    },
                }
            )
        entry["relative_pos_m"] = {
            n: (3 * rss(p, "pos"))[:: max(1, len(p) // 400)].tolist() for n, p in res.relative.items()
        }
        out["cases"].append(entry)
    return out


def to_markdown(study: Study) -> str:
    ref, scen = study.ref, study.scenario
    seed = scen.seed_comparison
    L = [f"# Ground OD lincov: {scen.name}", ""] + (
        [scen.description.strip(), ""] if scen.description.strip() else []
    )
    L += [
        f"Epoch {scen.epoch_utc} UTC; period {ref.period_s / HOUR:.2f} h; planning at {ref.t_plan / HOUR:.2f} h, "
        f"maneuver execution (apogee {scen.maneuver.apogee}, {scen.maneuver.delta_v_mps} m/s, "
        f"{ref.burn.duration_s:.0f}-s burn) at {ref.t_exec / HOUR:.2f} h after the epoch. "
        "All uncertainties 3-sigma (Table A-2 inputs are 3-sigma; Table A-3 noise/weights taken as 1-sigma).",
        "",
        *_settings(study),
        "",
        "## Performance vs requirements (averaged over the spacecraft; seed values in brackets)",
        "",
        "| case | tracking | planning: vel @ execution apogee (mm/s) | thruster cal.: vel @ definitive apogee (mm/s) "
        "| acquisition 24 h: max angle (deg) / A-C @ perigee, apogee (m) | verdicts MP / TC / ACQ / REL |",
        "|---|---|---|---|---|---|",
    ]
    for res in study.cases:
        f, c, sd = res.figures, res.case, seed.get(res.case.name, {})
        mp = _fmt(f.get("avg_maneuver_planning_vel_mps"), 1e3, 2)
        tc = _fmt(f.get("avg_thruster_calibration_vel_mps"), 1e3, 2)
        if "maneuver_planning_mmps" in sd:
            mp += f" [{sd['maneuver_planning_mmps']}]"
        if "thruster_calibration_mmps" in sd:
            tc += f" [{sd['thruster_calibration_mmps']}]"
        acq = "-"
        if "avg_acquisition_max_deg" in f:
            acq = (
                f"{f['avg_acquisition_max_deg']:.4f} / {f['avg_acquisition_at_perigee_m']:.0f}, "
                f"{f['avg_acquisition_at_apogee_m']:.0f}"
            )
            if "acquisition_bound_m" in sd:
                acq += f" [<{sd['acquisition_bound_m']} m]"
        v = " / ".join(
            _verdict(f.get(k))
            for k in ("maneuver_planning_ok", "thruster_calibration_ok", "acquisition_ok", "relative_ok")
        )
        L.append(f"| {c.name} | {c.label} | {mp} | {tc} | {acq} | {v} |")
    L += [
        "",
        "Verdicts: MP = planning velocity error at the execution apogee <= 5 mm/s (every spacecraft); TC = each "
        "VNB component at the definitive-arc apogee <= max(1 % of the delta-v component, 5 mm/s); ACQ = 24-h "
        "prediction along+cross-track error <= 0.125 deg seen from the ground (altitude as the range); REL = "
        "relative position w.r.t. MMS1 <= 1 km over the prediction computed (5 days asked; the horizon "
        "actually covered is in the relative table).",
        "",
        "## Relative errors w.r.t. MMS1 at the planning time (Appendix B; average over the others)",
        "",
        "| case | position (m) | velocity (mm/s) | max position over prediction (m) | horizon (h) |",
        "|---|---|---|---|---|",
    ]
    for res in study.cases:
        f, sd = res.figures, seed.get(res.case.name, {})
        pos = _fmt(f.get("relative_pos_at_planning_m"), 1, 1)
        vel = _fmt(f.get("relative_vel_at_planning_mps"), 1e3, 3)
        if "relative_pos_m" in sd:
            pos += f" [{sd['relative_pos_m']}]"
            vel += f" [{sd['relative_vel_mmps']}]"
        horizon = _fmt(f.get("relative_horizon_h"), 1, 0)
        L.append(
            f"| {res.case.name} | {pos} | {vel} | {_fmt(f.get('relative_max_pos_prediction_m'), 1, 1)} | {horizon} |"
        )
    L += _seed_section(study)
    L += _variant_section(study)
    L += ["", "## Maximum position error (RSS + noise) per spacecraft (m)", ""]
    preds = [f"{h:g}h" for h in scen.predictions_h]
    L.append(
        "| case | sc | definitive | "
        + " | ".join(f"prediction {p}" for p in preds)
        + " | tracked (h) | measurements |"
    )
    L.append("|---|---|---|" + "---|" * len(preds) + "---|---|")
    for res in study.cases:
        for s in res.spacecraft:
            f = s.figures
            cols = " | ".join(_fmt(f.get(f"max_pos_prediction_{p}_m"), 1, 0) for p in preds)
            L.append(
                f"| {res.case.name} | {s.name} | {f['max_pos_definitive_m']:.0f} | {cols} | {f['tracked_h']:.2f} | "
                f"{f['measurements']} |"
            )
    L += ["", "## Major error sources for MMS1 at the planning time (3-sigma)", ""]
    k_plan = ref.index(ref.t_plan)
    for res in study.cases:
        sol = res.spacecraft[0].solution
        pos = ", ".join(f"{n} {v:.1f} m" for n, v in _contributors(sol, k_plan, slice(0, 3)))
        vel = ", ".join(f"{n} {v * 1e3:.2f} mm/s" for n, v in _contributors(sol, k_plan, slice(3, 6)))
        L += [f"- **{res.case.name}** position: {pos}", f"  velocity: {vel}"]
    longest = max(study.cases, key=lambda r: (r.case.arc_h, r.case.use_sn))
    L += ["", f"## Tracking schedule of case {longest.case.name} (h from the epoch)", ""]
    L += ["| spacecraft | contacts (tracker start-end) | tracked (h) |", "|---|---|---|"]
    for s in longest.spacecraft:
        cs = ", ".join(f"{c.tracker} {c.start / HOUR:.2f}-{c.end / HOUR:.2f}" for c in s.contacts)
        L.append(f"| {s.name} | {cs} | {s.figures['tracked_h']:.2f} |")
    L += ["", "## Plots", ""]
    L += [
        "- `schedule.png`: visibility (thin bars) and the contacts of the longest arc's schedule per spacecraft"
    ]
    L += ["- `history_<case>.png`: MMS1 position and velocity error with the major contributors"]
    L += ["- `relative_<case>.png`: relative position error of each spacecraft w.r.t. MMS1", ""]
    return "\n".join(L)


def _seed_section(study: Study) -> list[str]:
    rows = seed_rows(study)
    if not rows:
        return []
    L = [
        "",
        "## Against the seed",
        "",
        "| case | figure | ours | seed | ours / seed | |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        flag = f"beyond x{GAP:g}" if r["beyond_factor_2"] else ""
        L.append(
            f"| {r['case']} | {r['label']} | {r['ours']:.2f} | {r['seed']:g} | {r['ratio']:.2f} | {flag} |"
        )
    notes = [(n, e["note"]) for n, e in study.scenario.seed_comparison.items() if "note" in e]
    if notes:
        L += [
            "",
            "Why the figures differ (the cases they cite are in the tables above, the variants below):",
            "",
        ]
        L += [f"- **{n}**: {text}" for n, text in notes]
    return L


VARIANT_FIGURES = (
    ("avg_maneuver_planning_vel_mps", 1e3, "planning (mm/s)"),
    ("avg_thruster_calibration_vel_mps", 1e3, "thruster cal. (mm/s)"),
    ("relative_pos_at_planning_m", 1.0, "relative pos. (m)"),
    ("relative_vel_at_planning_mps", 1e3, "relative vel. (mm/s)"),
)


def _variant_section(study: Study) -> list[str]:
    """Cases whose settings differ from another case's (``label`` mentions the base case) and the
    scenario's variants, each figure as variant [baseline]."""
    if not study.variants:
        return []
    base = {r.case.name: r.figures for r in study.cases}
    head = " | ".join(lbl for _, _, lbl in VARIANT_FIGURES)
    L = ["", "## Variants: sensitivity to the assumptions (variant [baseline])", ""]
    L += [f"| variant | case | {head} |", "|---|---|" + "---|" * len(VARIANT_FIGURES)]
    for v, vs in study.variants:
        for res in vs.cases:
            cols = []
            for key, scale, _ in VARIANT_FIGURES:
                got, ref = res.figures.get(key), base.get(res.case.name, {}).get(key)
                cols.append(f"{_fmt(got, scale, 2)} [{_fmt(ref, scale, 2)}]")
            name = f"{v.name}: {v.label}" if v.label else v.name
            L.append(f"| {name} | {res.case.name} | " + " | ".join(cols) + " |")
    return L


def plots(study: Study, out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ref = study.ref
    files = []
    # schedule (seed Figures 4, 5, 14): the longest arc's schedule
    longest = max(study.cases, key=lambda r: (r.case.arc_h, r.case.use_sn))
    trackers = list(ref.trackers)
    fig, ax = plt.subplots(figsize=(11, 4.5))
    colors = dict(
        zip(
            study.scenario.spacecraft,
            ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"],
            strict=False,
        )
    )
    t_lo = ref.t_plan - longest.case.arc_h * HOUR
    for i, name in enumerate(trackers):
        for a, b in study.windows[name]:
            a, b = max(a, t_lo), min(b, ref.t_plan)
            if b > a:
                ax.barh(i, (b - a) / HOUR, left=a / HOUR, height=0.8, color="0.85")
        for c in longest.schedule:
            if c.tracker == name:
                ax.barh(
                    i, c.duration / HOUR, left=c.start / HOUR, height=0.5, color=colors.get(c.spacecraft, "k")
                )
    for sc, col in colors.items():
        ax.barh(0, 0, color=col, label=sc)
    ax.set_yticks(range(len(trackers)), trackers)
    ax.set_xlim(t_lo / HOUR - 0.5, ref.t_plan / HOUR + 0.5)
    ax.set_xlabel("time since epoch (h)")
    ax.set_ylabel("tracker")
    ax.set_title(f"{study.scenario.name}: visibility (grey) and schedule, case {longest.case.name}")
    ax.legend(loc="upper right", fontsize=8, ncol=4)
    fig.subplots_adjust(left=0.08, right=0.98, top=0.92, bottom=0.12)  # fixed: tight_layout draws twice
    files.append(out / "schedule.png")
    fig.savefig(files[-1], dpi=110)
    plt.close(fig)
    for res in study.cases:
        s = res.spacecraft[0]
        t = ref.arc.t[s.k_out] / HOUR
        fig, axes = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
        colour = {}  # one colour per contributor in both panels
        for ax, block, unit, scale in ((axes[0], slice(0, 3), "m", 1.0), (axes[1], slice(3, 6), "mm/s", 1e3)):
            tot = 3 * np.sqrt(np.trace(s.p_total[:, block, block], axis1=1, axis2=2)) * scale
            noise = 3 * np.sqrt(np.trace(s.p_noise[:, block, block], axis1=1, axis2=2)) * scale
            mags = 3 * np.linalg.norm(s.contrib[:, block, :], axis=1) * scale
            ax.semilogy(t, tot, "k", lw=2, label="RSS + noise")
            ax.semilogy(t, noise, "k--", lw=1, label="noise")
            for j in np.argsort(-mags.max(axis=0))[:5]:
                name = s.solution.consider[j].name
                c = colour.setdefault(name, f"C{len(colour) % 10}")
                ax.semilogy(t, mags[:, j], lw=1, color=c, label=name)
            ax.axvline(ref.t_plan / HOUR, color="0.5", ls=":")
            ax.axvline(ref.t_exec / HOUR, color="0.5", ls="-.")
            ax.set_ylabel(f"{'position' if unit == 'm' else 'velocity'} error 3-sigma ({unit})")
            ax.legend(fontsize=7, ncol=2)
            ax.grid(True, which="both", alpha=0.3)
        axes[1].set_xlabel("time since epoch (h); dotted: planning, dash-dot: execution")
        axes[0].set_title(f"{study.scenario.name} {res.case.name} ({res.case.label}): {s.name}")
        fig.subplots_adjust(left=0.09, right=0.98, top=0.95, bottom=0.08, hspace=0.08)
        files.append(out / f"history_{res.case.name}.png")
        fig.savefig(files[-1], dpi=100)
        plt.close(fig)
        if res.relative:
            fig, ax = plt.subplots(figsize=(10, 4))
            for n, p in res.relative.items():
                ax.semilogy(t, 3 * rss(p, "pos"), label=f"{n} w.r.t. {s.name}")
            ax.axvline(ref.t_plan / HOUR, color="0.5", ls=":")
            ax.set_xlabel("time since epoch (h)")
            ax.set_ylabel("relative position error 3-sigma (m)")
            ax.set_title(f"{study.scenario.name} {res.case.name}: relative position (Appendix B)")
            ax.legend(fontsize=8)
            ax.grid(True, which="both", alpha=0.3)
            fig.subplots_adjust(left=0.09, right=0.98, top=0.9, bottom=0.13)
            files.append(out / f"relative_{res.case.name}.png")
            fig.savefig(files[-1], dpi=100)
            plt.close(fig)
    return files


def _finite(x):
    """JSON has no NaN: missing figures become null."""
    if isinstance(x, float):
        return x if np.isfinite(x) else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    return x


def write_all(study: Study, out: Path, make_plots: bool = True) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    (out / "lincov.json").write_text(json.dumps(_finite(to_json(study)), indent=1, allow_nan=False))
    (out / "lincov.md").write_text(to_markdown(study))
    files = [out / "lincov.json", out / "lincov.md"]
    return files + (plots(study, out) if make_plots else [])
