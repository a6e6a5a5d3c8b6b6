"""UD-factorised covariance algorithms (Bierman, *Factorization Methods for Discrete Sequential
Estimation*, 1977): P = U·D·Uᵀ with U unit upper triangular and D diagonal (stored as a vector).

- ``ud_factor``: the UD factors of a symmetric positive semi-definite matrix;
- ``bierman_update``: the scalar measurement update of U, D and the gain;
- ``thornton_update``: the time update Φ·P·Φᵀ + G·diag(q)·Gᵀ by the modified weighted Gram–Schmidt
  orthogonalisation (Thornton), never forming P.

The arrays are updated in place where the docstring says so: the filter's hot loop runs these tens of
thousands of times and allocation is a large share of their cost. The time update, once per filter
step, is compiled (numba; a fixed summation order, so it agrees with a numpy evaluation to rounding).
"""

from __future__ import annotations

import numpy as np
from numba import njit


def ud_factor(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """U (unit upper triangular) and d (diagonal of D) with P = U·diag(d)·Uᵀ, for symmetric P ⪰ 0.

    A zero pivot (a direction with no variance) gives a zero column above the diagonal.
    """
    P = np.array(P, dtype=float)
    n = P.shape[0]
    if P.shape != (n, n):
        raise ValueError(f"ud_factor: P must be square, got shape {P.shape}")
    U = np.eye(n)
    d = np.zeros(n)
    for j in range(n - 1, -1, -1):
        d[j] = P[j, j]
        if d[j] > 0.0:
            U[:j, j] = P[:j, j] / d[j]
        elif d[j] < 0.0:
            raise ValueError(f"ud_factor: matrix is not positive semi-definite (pivot {j} = {d[j]:.6g})")
        # Remove column j's contribution from the leading block (symmetric rank-one downdate).
        P[:j, :j] -= d[j] * np.outer(U[:j, j], U[:j, j])
    return U, d


def ud_to_cov(U: np.ndarray, d: np.ndarray) -> np.ndarray:
    """P = U·diag(d)·Uᵀ (for output and tests; the filter itself never needs P)."""
    return (U * d) @ U.T


def bierman_update(
    U: np.ndarray, d: np.ndarray, h: np.ndarray, r: float, f: np.ndarray | None = None
) -> tuple[np.ndarray, float]:
    """Bierman's scalar measurement update for z = h·x + v, var(v) = r > 0.

    Updates ``U`` and ``d`` in place to the a-posteriori factors and returns (gain K, innovation variance
    h·P·hᵀ + r); the caller applies x += K·(z - h·x). ``f`` = Uᵀ·h may be passed if already computed.

    Bierman's column recursion, j = 0..n-1, with f = Uᵀh, v = D·f:
        α_j = α_{j-1} + f_j·v_j (α_{-1} = r),  d_j ← d_j·α_{j-1}/α_j,
        U_ij ← U_ij - (f_j/α_{j-1})·b_i (i < j),  with b_i = Σ_{k<j} U_ik·v_k  (old U),
    and K = U_old·v / α_{n-1}. The recursion's running sums are evaluated as cumulative sums (the same
    recursion, up to the order of rounding), so the loop runs inside numpy.
    """
    if f is None:
        f = U.T @ h
    v = d * f
    alpha = r + np.cumsum(f * v)
    alpha_prev = np.empty_like(alpha)
    alpha_prev[0] = r
    alpha_prev[1:] = alpha[:-1]
    M = U * v
    gain = M.sum(axis=1) / alpha[-1]
    B = np.zeros_like(U)
    np.cumsum(M[:, :-1], axis=1, out=B[:, 1:])  # B_ij = Σ_{k<j} U_ik·v_k
    U -= np.triu(B * (f / alpha_prev), 1)
    d *= alpha_prev / alpha
    return gain, float(alpha[-1])


def thornton_update(
    U: np.ndarray, d: np.ndarray, phi: np.ndarray, G: np.ndarray, q: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Thornton's time update: the UD factors of Φ·U·D·Uᵀ·Φᵀ + G·diag(q)·Gᵀ.

    Modified weighted Gram–Schmidt on the rows of W = [Φ·U, G] with weights [d, q], last row first.
    G is (n, m) and q (m,) ≥ 0. Returns new (U, d); the inputs are not modified.
    """
    f = np.ascontiguousarray
    return _thornton(f(U, float), f(d, float), f(phi, float), f(G, float), f(q, float))


@njit(cache=True)
def _thornton(U, d, phi, G, q):
    """``thornton_update``, compiled: its hot loop runs at every filter step, where numpy's per-call
    overhead was most of its cost (sums in a fixed order; rounding differs from the BLAS products)."""
    n, m = d.size, G.shape[1]
    W = np.empty((n, n + m))  # rows [phi U, G], weights [d, q]
    for i in range(n):
        for k in range(n):
            s = 0.0
            for l in range(n):
                s += phi[i, l] * U[l, k]
            W[i, k] = s
        for k in range(m):
            W[i, n + k] = G[i, k]
    w = np.concatenate((d, q))
    U_new = np.eye(n)
    d_new = np.empty(n)
    c = np.empty(n + m)
    for j in range(n - 1, 0, -1):
        dj = 0.0
        for k in range(n + m):
            c[k] = W[j, k] * w[k]
            dj += W[j, k] * c[k]  # weighted |row j|^2
        d_new[j] = dj
        if dj > 0.0:
            for i in range(j):
                s = 0.0
                for k in range(n + m):
                    s += W[i, k] * c[k]  # weighted inner product of row i with row j
                col = s / dj
                U_new[i, j] = col
                for k in range(n + m):
                    W[i, k] -= col * W[j, k]
    s = 0.0
    for k in range(n + m):
        s += (W[0, k] * w[k]) * W[0, k]
    d_new[0] = s
    return U_new, d_new
