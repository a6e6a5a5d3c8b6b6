"""Measurement editing and the re-acquisition rule of the onboard filter.

Editing (the GSFC residual edit; NASA/TP-2018-219822, *Navigation Filter Best Practices*, measurement
editing): a measurement is rejected when its residual squared exceeds ``edit_ratio`` times its full
innovation variance h·P·hᵀ + r (9: a "3-sigma" edit). That test trusts the a-priori covariance. When the
filter has become overconfident (unmodelled clock aging or umbra terms, an accelerometer error larger
than assumed, mistuned process noise), good measurements fail it, nothing corrects the state, the error
grows further against its covariance and every later measurement fails too: the filter edits itself out
while data arrive (#12 measured 791 consecutive rejected sets after one 50-h coast).

Re-acquisition (the Best Practices' remedy: detect a run of rejections and inflate the covariance rather
than coast on). After ``reacquire_after_sets`` consecutive measurement sets in which every measurement
that reached the residual test failed it, the a-priori covariance of the next such set is taken as too
small. It is scaled, P -> S·P·S with S = diag(sqrt(lambda)) on one block of states and 1 elsewhere (the
correlation coefficients are kept), by the smallest lambda >= 1 with which

- the set, taken jointly, passes the chi-square gate of the edit ratio's tail probability
  (residuals nu, S_nu = H·P·Hᵀ + R, nuᵀ·S_nu⁻¹·nu <= chi2_m quantile), and
- at least one of its measurements passes its own edit test,

so the run of rejected sets ends there. The block is the one among the clock, the orbit (position and
velocity) and all states that reconciles the set at the least loss of information, the smallest
(block size) x log(lambda): inflating all states uniformly when only the clock is off (the usual case
after a long coast) would throw away the orbit knowledge, and single-SV updates would then move the
orbit along the clock-position combination a pseudorange cannot see (measured: 8 km -> 91 km in one
update with a 1000x mistuned clock). With one measurement the data cannot tell the blocks apart and the
smaller block wins; with several, a common residual (clock) and differing ones (orbit) choose.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.stats import chi2

_BISECT_STEPS = 200  # on log(lambda); stops at 1e-12
_MARGIN = 1.0 + 1e-9  # the measurement brought exactly to its gate must still pass after rounding
MAX_SCALE = 1e12


def set_gate(edit_ratio: float, m: int) -> float:
    """The chi-square(m) gate with the tail probability of the scalar edit ``r² > edit_ratio·s``."""
    tail = math.erfc(math.sqrt(edit_ratio / 2.0))  # P(chi2_1 > edit_ratio): 2.7e-3 for 9
    return float(chi2.isf(tail, m))


def joint_nis(nu: np.ndarray, hph: np.ndarray, r: np.ndarray) -> float:
    """nuᵀ·(HPHᵀ + diag(r))⁻¹·nu for a set's residuals nu (m,), HPHᵀ (m, m), variances r (m,)."""
    return float(nu @ np.linalg.solve(hph + np.diag(r), nu))


def _scale_to_pass(hph_of, nu: np.ndarray, r: np.ndarray, edit_ratio: float) -> float:
    """Smallest lambda in [1, MAX_SCALE] with which ``hph_of(lambda)`` (HPHᵀ of the scaled prior, which
    grows with lambda) lets the set pass (module docstring); inf if even MAX_SCALE does not."""
    gate = set_gate(edit_ratio, nu.size)

    def passes(lam: float) -> bool:
        a = hph_of(lam)
        single = np.any(nu**2 <= edit_ratio * (np.diag(a) + r))
        return bool(single) and joint_nis(nu, a, r) <= gate

    if passes(1.0):
        return 1.0
    if not passes(MAX_SCALE):
        return math.inf
    lo, hi = 0.0, math.log(MAX_SCALE)
    for _ in range(_BISECT_STEPS):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if passes(math.exp(mid)) else (mid, hi)
        if hi - lo < 1e-12:
            break
    return math.exp(hi) * _MARGIN


def reacquisition_scales(
    U: np.ndarray,
    d: np.ndarray,
    H: np.ndarray,
    nu: np.ndarray,
    r: np.ndarray,
    edit_ratio: float,
    blocks: Sequence[np.ndarray],
) -> np.ndarray:
    """Per-state variance scale factors s (n,) for the re-acquisition of a set (module docstring): P' =
    diag(sqrt(s))·P·diag(sqrt(s)) with s = lambda on the chosen block of ``blocks`` (boolean masks over
    the n states), 1 elsewhere. ``U``, ``d``: the a-priori UD factors; ``H`` (m, n), ``nu`` (m,), ``r``
    (m,): the set's partials, a-priori residuals and measurement variances. All ones if the set passes."""
    n = d.size
    best, best_cost = np.ones(n), math.inf
    for block in blocks:
        block = np.asarray(block, dtype=bool)

        def hph_of(lam: float, block=block) -> np.ndarray:
            s = np.where(block, math.sqrt(lam), 1.0)
            F = U.T @ (s[:, None] * H.T)
            return F.T @ (d[:, None] * F)

        lam = _scale_to_pass(hph_of, nu, r, edit_ratio)
        if lam == 1.0:
            return np.ones(n)
        cost = int(block.sum()) * math.log(lam)
        if cost < best_cost:
            best, best_cost = np.where(block, lam, 1.0), cost
    return best


def scale_ud(U: np.ndarray, d: np.ndarray, s: np.ndarray) -> None:
    """In place: the UD factors of diag(sqrt(s))·U·D·Uᵀ·diag(sqrt(s)) (U_ij *= sqrt(s_i/s_j), d *= s)."""
    root = np.sqrt(s)
    U *= root[:, None] / root[None, :]
    d *= s


class RejectionRun:
    """Counts consecutive measurement sets whose every tested measurement was residual-edited."""

    def __init__(self, reacquire_after_sets: int) -> None:
        self.limit = int(reacquire_after_sets)
        self.length = 0  # the current run
        self.longest = 0

    @property
    def reacquire(self) -> bool:
        """True when the next set with residual-tested measurements must re-acquire (limit 0: never)."""
        return self.limit > 0 and self.length >= self.limit

    def record(self, n_used: int, n_edited: int) -> None:
        """One processed set: ``n_used`` accepted, ``n_edited`` residual edits (others do not count)."""
        if n_used:
            self.length = 0
        elif n_edited:
            self.length += 1
            self.longest = max(self.longest, self.length)
