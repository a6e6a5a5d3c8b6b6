"""The estimator's output records (mapped by msgs_py onto geons/state, geons/odom, geons/residuals).

State and covariance are in SI output units: m, m/s, and for the clock s, s/s, s/s² (the layout's
``output_names`` give the order).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# Per-PRN residual of one measurement set: in order and by name the fields of the geons/residuals
# contract (msgs_py.convert.RESIDUAL_DTYPE); ``edited`` is 0 for a measurement that was used, else the
# reason it was not (EDIT_* codes).
RESIDUAL_DTYPE = np.dtype(
    [
        ("prn", "<u2"),
        ("prefit", "<f8"),  # m, z - h(x) before this measurement's update (sequential innovation)
        ("postfit", "<f8"),  # m, z - h(x) with the state after the whole set
        ("edited", "u1"),
        ("innovation_sigma", "<f8"),  # m, sqrt(h P hᵀ + r) used by the edit test
    ]
)
EDIT_NONE = 0  # used
EDIT_RESIDUAL = 1  # failed the residual ratio test
EDIT_LOW_RAY = 2  # ray passes below the minimum height
EDIT_INVALID = 3  # non-finite pseudorange or SV position, or sigma <= 0
EDIT_NAMES = {EDIT_NONE: "used", EDIT_RESIDUAL: "residual", EDIT_LOW_RAY: "low_ray", EDIT_INVALID: "invalid"}


@dataclass(frozen=True)
class GeonsOutput:
    """One filter output: at a measurement epoch (``kind="measurement"``) or a fixed output time
    (``kind="periodic"``, no residuals)."""

    t: float  # model seconds (GPS scale) of the state
    kind: str
    names: tuple[str, ...]  # state field names, e.g. ("x", ..., "clock_drift_rate")
    state: np.ndarray  # (n,) SI output units
    covariance: np.ndarray  # (n, n) SI output units
    residuals: np.ndarray  # RESIDUAL_DTYPE, one row per pseudorange of the set, in the set's order
    n_used: int = 0
    n_edited: int = 0  # residual-ratio edits
    n_rejected: int = 0  # low ray path or invalid input
    # At a measurement epoch: the a-priori state and covariance the set was processed against (after any
    # re-acquisition inflation), SI output units; for consistency checks of single updates. Not published.
    prior_state: np.ndarray | None = None
    prior_covariance: np.ndarray | None = None

    def fields(self) -> dict[str, float]:
        """Flat fields for geons/state: the state by name, then cov_i_j (i <= j, state indices)."""
        out = {"t": self.t, **{name: float(v) for name, v in zip(self.names, self.state, strict=True)}}
        n = len(self.names)
        for i in range(n):
            for j in range(i, n):
                out[f"cov_{i}_{j}"] = float(self.covariance[i, j])
        return out
