"""The estimator's output records (mapped by msgs_py onto geons/state, geons/odom, geons/residuals).

State and covariance are in SI output units: m, m/s, and for the clock s, s/s, s/s² (the layout's
``output_names`` give the order).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GeonsOutput:
    """One filter output: at a measurement epoch (``kind="measurement"``) or a fixed output time
    (``kind="periodic"``, no residuals)."""

    t: float  # model seconds (GPS scale) of the state
    kind: str
    names: tuple[str, ...]  # state field names, e.g. ("x", ..., "clock_drift_rate")
    state: np.ndarray  # (n,) SI output units
    covariance: np.ndarray  # (n, n) SI output units
    residuals: np.ndarray  # msgs_py.records.RESIDUAL_DTYPE, one row per pseudorange of the set, in order
    n_used: int = 0
    n_edited: int = 0  # residual-ratio edits
    n_rejected: int = 0  # low ray path or invalid input
    # At a measurement epoch: the a-priori state and covariance the set was processed against (after any
    # re-acquisition inflation), SI output units; for consistency checks of single updates. Not published.
    prior_state: np.ndarray | None = None
    prior_covariance: np.ndarray | None = None
