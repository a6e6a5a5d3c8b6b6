"""UD algorithms against full-covariance textbook forms."""

from __future__ import annotations

import numpy as np
import pytest

from nodes.roles.geons.ud import bierman_update, thornton_update, ud_factor, ud_to_cov


def _random_spd(rng, n, spread=6.0):
    """SPD matrix with eigenvalues spread over ``spread`` decades and a random basis."""
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return (q * 10.0 ** rng.uniform(-spread / 2, spread / 2, n)) @ q.T


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


def test_ud_factor_round_trip_and_structure():
    rng = np.random.default_rng(1)
    P = _random_spd(rng, 9)
    U, d = ud_factor(P)
    assert np.allclose(np.tril(U, -1), 0) and np.allclose(np.diag(U), 1) and (d > 0).all()
    assert _rel(ud_to_cov(U, d), P) < 1e-12


def test_ud_factor_semidefinite_and_rejects_indefinite():
    g = np.array([[1.0, 2.0, 0.0]]).T
    U, d = ud_factor(g @ g.T)  # rank one
    assert np.allclose(ud_to_cov(U, d), g @ g.T)
    with pytest.raises(ValueError, match="positive semi-definite"):
        ud_factor(np.diag([1.0, -1.0]))


@pytest.mark.parametrize("seed", range(20))
def test_bierman_matches_joseph(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 12))
    P = _random_spd(rng, n)
    h, r = rng.standard_normal(n), 10.0 ** rng.uniform(-3, 3)
    U, d = ud_factor(P)
    s_expected = h @ P @ h + r
    f = U.T @ h  # h P h^T + r from the UD factors
    assert r + f @ (d * f) == pytest.approx(s_expected, rel=1e-12)
    K, s = bierman_update(U, d, h, r)
    K_ref = P @ h / s_expected
    A = np.eye(n) - np.outer(K_ref, h)
    P_ref = A @ P @ A.T + r * np.outer(K_ref, K_ref)
    assert s == pytest.approx(s_expected, rel=1e-12)
    assert _rel(K, K_ref) < 1e-10
    assert _rel(ud_to_cov(U, d), P_ref) < 1e-10
    assert np.allclose(np.tril(U, -1), 0) and np.allclose(np.diag(U), 1) and (d > 0).all()


@pytest.mark.parametrize("seed", range(20))
def test_thornton_matches_full_propagation(seed):
    rng = np.random.default_rng(100 + seed)
    n, m = int(rng.integers(2, 12)), int(rng.integers(1, 8))
    P = _random_spd(rng, n)
    phi = np.eye(n) + 0.3 * rng.standard_normal((n, n))
    G, q = rng.standard_normal((n, m)), 10.0 ** rng.uniform(-4, 2, m)
    q[0] = 0.0  # a zero-variance noise input must be harmless
    U, d = ud_factor(P)
    U2, d2 = thornton_update(U, d, phi, G, q)
    ref = phi @ P @ phi.T + (G * q) @ G.T
    assert _rel(ud_to_cov(U2, d2), ref) < 1e-10
    assert np.allclose(np.tril(U2, -1), 0) and np.allclose(np.diag(U2), 1)
    assert _rel(ud_to_cov(U, d), P) < 1e-12  # inputs untouched


def test_linear_gaussian_ud_filter_equals_textbook_kalman():
    """Hundreds of cycles of a linear-Gaussian system: UD (Thornton + Bierman) vs the textbook filter."""
    rng = np.random.default_rng(7)
    n, dt = 6, 10.0
    phi = np.eye(n)
    phi[:3, 3:] = dt * np.eye(3)
    G = np.vstack((dt**2 / 2 * np.eye(3), dt * np.eye(3)))
    q = np.full(3, 1e-4)
    Q = (G * q) @ G.T
    x_true = rng.standard_normal(n)
    x, P = np.zeros(n), np.diag([100.0] * 3 + [1.0] * 3)
    xu, (U, d) = x.copy(), ud_factor(P)
    for _ in range(300):
        x_true = phi @ x_true + G @ (np.sqrt(q) * rng.standard_normal(3))
        x, P = phi @ x, phi @ P @ phi.T + Q
        xu = phi @ xu
        U, d = thornton_update(U, d, phi, G, q)
        for _ in range(3):
            h, r = rng.standard_normal(n), 0.5
            z = h @ x_true + np.sqrt(r) * rng.standard_normal()
            K_ref = P @ h / (h @ P @ h + r)
            x, P = x + K_ref * (z - h @ x), (np.eye(n) - np.outer(K_ref, h)) @ P
            P = (P + P.T) / 2
            K, _ = bierman_update(U, d, h, r)
            xu = xu + K * (z - h @ xu)
    assert _rel(xu, x) < 1e-9
    assert _rel(ud_to_cov(U, d), P) < 1e-9
