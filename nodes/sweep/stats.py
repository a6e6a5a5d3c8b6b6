"""Statistics over the seeds of a sweep: per case, and each case against the baseline.

- ``describe``: n, mean, median, 5th and 95th percentile (numpy's default linear interpolation between
  order statistics), min and max of one quantity over the seeds.
- ``pass_fraction``: how many seeds pass a requirement, of those where it applies.
- ``paired_ratio``: case / baseline as the ratio of the sums over the seeds both have (the ratio of the
  means), with a paired percentile-bootstrap 95 % confidence interval: the seeds are resampled with
  replacement, the same resample for the case and the baseline (each seed's draws are shared by the two,
  common random numbers, so their difference is the case's effect); ``N_BOOT`` resamples from a fixed
  generator seed, so a summary is reproducible. Significant when the interval excludes 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

N_BOOT = 10_000
BOOT_SEED = 20170515  # any fixed value: the intervals must not change from one summary to the next


def _finite(values: Sequence[float | None]) -> np.ndarray:
    v = np.array([np.nan if x is None else x for x in values], float)
    return v[np.isfinite(v)]


def describe(values: Sequence[float | None]) -> dict[str, Any]:
    """Summary statistics of the values present (None and non-finite values are left out)."""
    v = _finite(values)
    if not len(v):
        return {"n": 0, "mean": None, "median": None, "p5": None, "p95": None, "min": None, "max": None}
    p5, median, p95 = np.percentile(v, [5.0, 50.0, 95.0])
    return {
        "n": len(v),
        "mean": float(v.mean()),
        "median": float(median),
        "p5": float(p5),
        "p95": float(p95),
        "min": float(v.min()),
        "max": float(v.max()),
    }


def pass_fraction(passed: Sequence[bool | None]) -> dict[str, Any]:
    """Seeds passing, of the seeds where the requirement applies (``None`` = not applicable)."""
    judged = [p for p in passed if p is not None]
    n_pass = sum(1 for p in judged if p)
    return {"passed": n_pass, "of": len(judged), "fraction": n_pass / len(judged) if judged else None}


def paired_ratio(
    case: Sequence[float | None], baseline: Sequence[float | None], n_boot: int = N_BOOT
) -> dict[str, Any]:
    """Ratio of the sums of ``case`` and ``baseline`` (aligned by seed) over the seeds where both have a
    finite value, and its paired bootstrap 95 % interval (None with fewer than two such seeds)."""
    x = np.array([np.nan if v is None else v for v in case], float)
    b = np.array([np.nan if v is None else v for v in baseline], float)
    both = np.isfinite(x) & np.isfinite(b)
    x, b = x[both], b[both]
    out: dict[str, Any] = {"n": len(x), "ratio": None, "ci95": None, "significant": None}
    if not len(x) or b.sum() == 0.0:
        return out
    out["ratio"] = float(x.sum() / b.sum())
    if len(x) < 2:
        return out
    idx = np.random.default_rng(BOOT_SEED).integers(0, len(x), size=(n_boot, len(x)))
    with np.errstate(divide="ignore", invalid="ignore"):
        boot = x[idx].sum(axis=1) / b[idx].sum(axis=1)
    lo, hi = np.percentile(boot[np.isfinite(boot)], [2.5, 97.5])
    out["ci95"] = [float(lo), float(hi)]
    out["significant"] = bool(lo > 1.0 or hi < 1.0)
    return out


def bands(
    times: Sequence[np.ndarray], values: Sequence[np.ndarray], step: float
) -> tuple[np.ndarray, np.ndarray]:
    """Per-time 5th, 50th and 95th percentiles over the seeds: each seed's series (its own estimate
    times) linearly interpolated onto a common grid of ``step`` seconds over the span all seeds cover.
    Returns (grid, (3, len(grid)) percentiles); empty when the seeds share no span."""
    start = max(float(t[0]) for t in times if len(t)) if any(len(t) for t in times) else 0.0
    stop = min(float(t[-1]) for t in times if len(t)) if any(len(t) for t in times) else 0.0
    if stop <= start:
        return np.zeros(0), np.zeros((3, 0))
    grid = np.arange(start, stop + step / 2, step)
    grid = grid[grid <= stop]
    stack = np.array([np.interp(grid, t, v) for t, v in zip(times, values, strict=True) if len(t)])
    return grid, np.percentile(stack, [5.0, 50.0, 95.0], axis=0)
