"""PNG plots in the style of seed 000's Figures 4-8 (and 12-14, 19 for sweeps), matplotlib Agg.

Time axes are hours from the scenario start; every axis is labelled with its unit; magnitudes that span
more than two decades are drawn on a log scale (signed clock errors on a symmetric-log scale).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from nodes.analysis.bagio import SpacecraftSeries
from nodes.analysis.errors import ErrorSeries, Maneuver
from nodes.analysis.requirements import PairSeries

HOUR = 3600.0
DPI = 110


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _spans_decades(*arrays: np.ndarray, decades: float = 2.0) -> bool:
    v = np.concatenate([np.abs(a[np.isfinite(a)]) for a in arrays])
    v = v[v > 0]
    return len(v) > 1 and np.log10(v.max() / v.min()) > decades


def _mark_maneuvers(ax, mans: Sequence[Maneuver]) -> None:
    for m in mans:
        ax.axvspan(m.start / HOUR, m.end / HOUR, color="tab:red", alpha=0.25, lw=0)
        ax.axvline(m.end / HOUR, color="tab:red", lw=0.8, ls="--")
        ax.annotate(
            m.label,
            (m.end / HOUR, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(3, -12),
            textcoords="offset points",
            color="tab:red",
            fontsize=9,
            fontweight="bold",
        )


def _save(fig, path: Path, **margins: float) -> Path:
    """Fixed margins (figure fractions) rather than tight_layout, which draws the figure twice."""
    fig.subplots_adjust(**{"left": 0.1, "right": 0.97, "top": 0.93, "bottom": 0.1, "hspace": 0.15} | margins)
    fig.savefig(path, dpi=DPI)
    _pyplot().close(fig)
    return path


def radius_and_svs(series: SpacecraftSeries, mans: Sequence[Maneuver], path: Path) -> Path:
    """Figures 4 and 5: orbit radius in Earth radii and the number of GPS SVs tracked."""
    from nodes.astro.constants import RE

    plt = _pyplot()
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    every = max(1, len(series.truth_t) // 5000)  # the radius is smooth: ~5000 points draw it exactly
    t, r = series.truth_t[::every], series.truth_r[::every]
    ax1.plot(t / HOUR, np.linalg.norm(r, axis=1) / RE, lw=1.0)
    for level, what in (
        (3.0, "3 Re: mean-SMA requirement applies above"),
        (15.0, "15 Re: no GPS tracking above (Phase 2b power constraint)"),
    ):
        ax1.axhline(level, color="0.5", lw=0.7, ls=":")
        ax1.annotate(
            what,
            (0.0, level),
            xycoords=("axes fraction", "data"),
            xytext=(4, 2),
            textcoords="offset points",
            fontsize=7,
            color="0.4",
        )
    ax1.set_ylabel("orbit radius (Re)")
    ax1.set_title(f"{series.name}: orbit radius and GPS SVs tracked")
    ax2.plot(series.meas_t / HOUR, series.n_sv, ".", ms=2)
    ax2.set_ylabel("GPS SVs tracked")
    ax2.yaxis.get_major_locator().set_params(integer=True)
    ax2.set_xlabel("time from scenario start (h)")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
        _mark_maneuvers(ax, mans)
    return _save(fig, path, bottom=0.08)


def clock(e: ErrorSeries, mans: Sequence[Maneuver], path: Path) -> Path:
    """Figure 6: clock bias, drift and drift-rate error with the formal 3 sigma. Signed error within +-3
    sigma on a linear scale; where the values span decades, |error| and 3 sigma on a log scale."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    quantities = [
        (1e6, "clock bias error", "µs"),
        (1.0, "clock drift error", "s/s"),
        (1.0, "drift-rate error", "s/s²"),
    ]
    h = e.t / HOUR
    for k, (ax, (scale, name, unit)) in enumerate(zip(axes, quantities, strict=True)):
        err, sig3 = e.clock[:, k] * scale, 3 * e.clock_sigma[:, k] * scale
        if _spans_decades(err, sig3):
            ax.plot(h, np.abs(err), lw=0.9, label="|error|")
            ax.plot(h, sig3, "k--", lw=0.7, label="3σ formal")
            ax.set_yscale("log")
            ax.set_ylabel(f"|{name}| ({unit})")
        else:
            ax.plot(h, err, lw=0.9, label="error")
            ax.plot(h, sig3, "k--", lw=0.7, label="±3σ formal")
            ax.plot(h, -sig3, "k--", lw=0.7)
            ax.set_ylabel(f"{name} ({unit})")
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="upper right", fontsize=8)
        _mark_maneuvers(ax, mans)
    axes[0].set_title(f"{e.name}: clock errors and formal 3σ")
    axes[-1].set_xlabel("time from scenario start (h)")
    return _save(fig, path, top=0.95, bottom=0.06, left=0.11)


def rss(e: ErrorSeries, kind: str, mans: Sequence[Maneuver], path: Path) -> Path:
    """Figures 7 and 8: RSS position (kind "position") or velocity error with the formal RSS 3 sigma."""
    err, sig, unit = (
        (e.pos_rss, e.pos_rss_sigma, "m") if kind == "position" else (e.vel_rss, e.vel_rss_sigma, "m/s")
    )
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(e.t / HOUR, err, lw=0.9, label=f"RSS {kind} error")
    ax.plot(e.t / HOUR, 3 * sig, "k--", lw=0.7, label="formal RSS 3σ")
    if _spans_decades(err, 3 * sig):
        ax.set_yscale("log")
    ax.set_xlabel("time from scenario start (h)")
    ax.set_ylabel(f"RSS {kind} error ({unit})")
    ax.set_title(f"{e.name}: {kind} error and formal 3σ")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper left", fontsize=8)
    _mark_maneuvers(ax, mans)
    return _save(fig, path, bottom=0.11)


def relative(pair_list: Sequence[PairSeries], mans: Sequence[Maneuver], path: Path) -> Path:
    """Relative definitive position error per pair with its threshold max(1 % separation, 100 m)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(10, 4.5))
    for k, p in enumerate(pair_list):
        color = f"C{k % 10}"
        ax.plot(p.t / HOUR, p.error, lw=0.8, color=color, label=p.name)
        ax.plot(p.t / HOUR, p.threshold, ls=":", lw=0.8, color=color)
    ax.set_yscale("log")
    ax.set_xlabel("time from scenario start (h)")
    ax.set_ylabel("relative position error (m)")
    ax.set_title("relative definitive position error (dotted: max(1 % separation, 100 m))")
    ax.grid(alpha=0.3, which="both")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    _mark_maneuvers(ax, mans)
    return _save(fig, path, right=0.86, bottom=0.11)


def bars(
    labels: Sequence[str],
    values: Sequence[float | None],
    ylabel: str,
    title: str,
    path: Path,
    low: Sequence[float | None] | None = None,
    high: Sequence[float | None] | None = None,
) -> Path:
    """Figures 12-14 and 19: one bar per case (missing values shown as 'failed'), with error bars from
    ``low`` to ``high`` when given (a sweep over seeds: the 5th and 95th percentiles)."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(max(6, 1.1 * len(labels)), 4.5))
    v = np.array([np.nan if x is None else x for x in values], float)
    x = np.arange(len(labels))
    ax.bar(x, np.nan_to_num(v), color="tab:blue")
    top = v
    if low is not None and high is not None:
        lo = np.array([np.nan if a is None else a for a in low], float)
        hi = np.array([np.nan if a is None else a for a in high], float)
        ok = np.isfinite(v) & np.isfinite(lo) & np.isfinite(hi)
        ax.errorbar(x[ok], v[ok], yerr=[v[ok] - lo[ok], hi[ok] - v[ok]], fmt="none", ecolor="k", capsize=4)
        top = np.where(ok, hi, v)
    for xi, vi, ti in zip(x, v, top, strict=True):
        ax.annotate(
            "failed" if np.isnan(vi) else f"{vi:.3g}",
            (xi, 0 if np.isnan(vi) else ti),
            ha="center",
            va="bottom",
            fontsize=8,
            xytext=(0, 2),
            textcoords="offset points",
        )
    shown = np.concatenate([v, top])
    if np.isfinite(shown).sum() > 1 and _spans_decades(shown[np.isfinite(shown)]):
        ax.set_yscale("log")
    ax.set_xticks(x, labels, rotation=30, ha="right")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, axis="y")
    return _save(fig, path, bottom=0.2, top=0.88)


def bands(panels: Sequence[tuple[str, np.ndarray, np.ndarray]], title: str, path: Path) -> Path:
    """Monte Carlo bands over seeds, one panel per (y label, times s, (3, n) 5th/50th/95th percentiles):
    the median as a line, the 5-95 % band shaded; log scale for a positive quantity spanning decades."""
    plt = _pyplot()
    fig, axes = plt.subplots(len(panels), 1, figsize=(9, 3.2 * len(panels)), sharex=True, squeeze=False)
    for ax, (ylabel, t, pct) in zip(axes[:, 0], panels, strict=True):
        h = np.asarray(t) / HOUR
        ax.fill_between(h, pct[0], pct[2], color="tab:blue", alpha=0.3, lw=0, label="5-95 %")
        ax.plot(h, pct[1], color="tab:blue", lw=1.0, label="median")
        if len(h) and (pct[0] > 0).all() and _spans_decades(pct[0], pct[2]):
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time from scenario start (h)")
    axes[0, 0].set_title(title, fontsize=10)
    return _save(fig, path, top=0.9)


def stacked_bars(
    labels: Sequence[str],
    layers: Sequence[tuple[str, Sequence[float], object]],
    ticks: Sequence[float],
    threshold: float | None,
    ylabel: str,
    title: str,
    path: Path,
) -> Path:
    """One stacked bar per label: ``layers`` (name, heights per label, colour) from the bottom up, a black
    tick at ``ticks`` (e.g. the all-on value of an error budget), ``threshold`` as a dashed red line."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(max(9.0, 1.2 * len(labels) + 6.0), 4.8))
    x = np.arange(len(labels))
    bottom = np.zeros(len(labels))
    for name, heights, colour in layers:
        ax.bar(x, heights, bottom=bottom, color=colour, label=name, width=0.6)
        bottom += np.asarray(heights, float)
    ax.scatter(x, ticks, marker="_", s=900, color="k", zorder=3, label="all on")
    if threshold is not None:
        ax.axhline(threshold, color="tab:red", ls="--", lw=1, label="threshold")
    ax.set_xticks(x, labels, rotation=20, ha="right")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    return _save(fig, path, left=0.08, right=0.62, bottom=0.16, top=0.86)
