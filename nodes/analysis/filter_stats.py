"""Filter consistency and measurement-editing statistics of one spacecraft (report.json ``filter``).

- NEES (normalised estimation error squared) of position and velocity from the errors against truth and
  the filter's 3x3 covariance blocks: chi-square with 3 degrees of freedom for a consistent filter, so
  its time mean is 3 and it stays below the 95 % point (7.81) 95 % of the time; a mean well below 3 is a
  conservative filter, one above is overconfident.
- NIS (normalised innovation squared) of each residual-tested pseudorange from ``geons/residuals``:
  prefit² / innovation_sigma², the sequential innovation against its predicted variance
  h·P·hᵀ + r: chi-square with 1 degree of freedom (mean 1, 95 % below 3.84) for a consistent filter.
- Edits: measurements used, residual-edited, below the ray-height mask, invalid (geons/residuals codes).
- Rejected sets: a set is rejected when none of its measurements was used and at least one failed the
  residual test; the filter's re-acquisition rule bounds the longest run of consecutive rejected sets by
  ``geons.reacquire_after_sets`` (the filter also counts sets failing its joint test, which the
  recorded residuals cannot show, so its runs are the longer ones).

Estimates and residuals before ``settle_s`` are left out, like the verdicts.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
from scipy.stats import chi2

from msgs_py.records import EDIT_INVALID, EDIT_LOW_RAY, EDIT_NONE, EDIT_RESIDUAL
from nodes.analysis.bagio import SpacecraftSeries
from nodes.analysis.errors import ErrorSeries
from nodes.analysis.requirements import time_weights

NEES95_3DOF = float(chi2.ppf(0.95, 3))  # 7.81
NIS95_1DOF = float(chi2.ppf(0.95, 1))  # 3.84


def _round(x: float | None, digits: int = 4) -> float | None:
    return None if x is None or not np.isfinite(x) else round(float(x), digits)


def nees_summary(t: np.ndarray, nees: np.ndarray) -> dict[str, Any]:
    """Time-weighted mean NEES, its median and the percent of time below the chi-square(3) 95 % point."""
    ok = np.isfinite(nees)
    if not ok.any():
        return {"mean": None, "median": None, "pct_below_95": None, "bound_95": NEES95_3DOF}
    w = time_weights(t)[ok]
    v = nees[ok]
    return {
        "mean": _round(float(np.sum(w * v) / np.sum(w))),
        "median": _round(float(np.median(v))),
        "pct_below_95": _round(100.0 * float(np.sum(w[v <= NEES95_3DOF]) / np.sum(w)), 2),
        "bound_95": _round(NEES95_3DOF),
    }


def rejected_runs(set_t: np.ndarray, rejected: np.ndarray) -> dict[str, Any]:
    """Longest run of consecutive rejected sets (``rejected`` per set, in time order) and when it ended."""
    longest, length, end_t = 0, 0, None
    for t, r in zip(set_t, rejected, strict=True):
        length = length + 1 if r else 0
        if length > longest:
            longest, end_t = length, float(t)
    return {"sets": int(np.sum(rejected)), "longest_run": longest, "longest_run_end_h": end_t}


def residual_summary(series: SpacecraftSeries, settle_s: float) -> dict[str, Any]:
    """NIS, edit counts and rejected-set runs from geons/residuals after ``settle_s``."""
    keep = series.res_t >= settle_s
    t, code = series.res_t[keep], series.res_edited[keep]
    pre, sig = series.res_prefit[keep], series.res_sigma[keep]
    tested = (code == EDIT_NONE) | (code == EDIT_RESIDUAL)
    nis = pre[tested] ** 2 / sig[tested] ** 2
    used_nis = pre[code == EDIT_NONE] ** 2 / sig[code == EDIT_NONE] ** 2
    set_t, first = np.unique(t, return_index=True)
    bounds = np.append(first, len(t))
    rejected = np.array(
        [
            not np.any(code[a:b] == EDIT_NONE) and np.any(code[a:b] == EDIT_RESIDUAL)
            for a, b in itertools.pairwise(bounds)
        ],
        dtype=bool,
    )
    runs = rejected_runs(set_t, rejected)
    if runs["longest_run_end_h"] is not None:
        runs["longest_run_end_h"] = _round(runs["longest_run_end_h"] / 3600.0, 4)
    n_tested = int(tested.sum())
    return {
        "nis": {
            "tested": n_tested,
            "mean": _round(float(nis.mean())) if n_tested else None,
            "mean_used": _round(float(used_nis.mean())) if len(used_nis) else None,
            "pct_below_95": _round(100.0 * float(np.mean(nis <= NIS95_1DOF)), 2) if n_tested else None,
            "bound_95": _round(NIS95_1DOF),
        },
        "measurements": {
            "used": int(np.sum(code == EDIT_NONE)),
            "residual_edited": int(np.sum(code == EDIT_RESIDUAL)),
            "low_ray": int(np.sum(code == EDIT_LOW_RAY)),
            "invalid": int(np.sum(code == EDIT_INVALID)),
        },
        "sets": {"processed": len(set_t), "rejected": runs["sets"]},
        "rejected_sets": {"longest_run": runs["longest_run"], "longest_run_end_h": runs["longest_run_end_h"]},
    }


def filter_summary(e: ErrorSeries, series: SpacecraftSeries, settle_s: float) -> dict[str, Any]:
    """The report.json ``filter`` block of one spacecraft (``e``: its errors after ``settle_s``)."""
    return {
        "nees": {"position": nees_summary(e.t, e.pos_nees), "velocity": nees_summary(e.t, e.vel_nees)},
        **residual_summary(series, settle_s),
    }
