"""Batch lincov vs Monte Carlo batch least squares, and the consider algebra vs an independent
augmented-state sequential (Schmidt) computation."""

from __future__ import annotations

import numpy as np
import pytest

from nodes.astro.constants import OMEGA_EARTH
from nodes.ground.lincov import Parameter, batch_lincov
from nodes.ground.measurements import contact_measurements, leg, stack, weighted
from nodes.ground.variational import propagate_arc
from nodes.ground.visibility import build_trackers
from nodes.rng import component_rng
from tests.ground import twobody

DT = 30.0
T = np.arange(0.0, 4 * 3600.0 + DT, DT)
X0 = np.array([20_000e3, 3_000e3, 1_000e3, -500.0, 3_800.0, 2_200.0])
STATIONS = ["GDSA", "MAD8", "DS46"]
KM = np.arange(0, len(T), 2)  # measurement grid indices (60 s)
APRIORI = np.array([1e3, 1e3, 1e3, 1.0, 1.0, 1.0])
GM_SIGMA = 2e-7  # fractional GM consider 1-sigma


def _rot(t: np.ndarray) -> np.ndarray:
    c, s = np.cos(OMEGA_EARTH * t), np.sin(OMEGA_EARTH * t)
    r = np.zeros((len(t), 3, 3))
    r[:, 0, 0], r[:, 0, 1], r[:, 1, 0], r[:, 1, 1], r[:, 2, 2] = c, -s, s, c, 1.0
    return r


ROT = _rot(T)
GEOM = build_trackers(STATIONS, ROT)


def _lincov():
    dyn = twobody.TwoBody()
    arc = propagate_arc(dyn.step, dyn.accel_partials, T, X0, ["GM"])
    # instantaneous geometry, as the Monte Carlo below simulates it
    blocks = [
        contact_measurements(GEOM[s], KM, arc.x[KM, :3], arc.x[KM, 3:], ("range", "rate"), ROT[KM], 2 * DT,
                             light_time=False)
        for s in STATIONS
    ]  # fmt: skip
    meas = weighted(stack(blocks), {"range": 3.0, "rate": 0.001}, {"range": 20.0, "rate": 0.1})
    return arc, meas, batch_lincov(arc, meas, 0, [], APRIORI, [Parameter("GM", GM_SIGMA, True)])


def _predict(xs: np.ndarray, phis: np.ndarray):
    """Measurements (S, M) and their partials w.r.t. the epoch state (S, M, 6), ordered as _lincov's."""
    ys, hs = [], []
    for s in STATIONS:
        g = GEOM[s]
        r, v = xs[KM, :, :3], xs[KM, :, 3:]
        p = np.broadcast_to(g.site.pos[KM][:, None], r.shape)
        q = np.broadcast_to(g.site.vel[KM][:, None], r.shape)
        u, rho, rate, drr = (
            a.reshape(len(KM), -1, *a.shape[1:]) for a in leg(*(b.reshape(-1, 3) for b in (r, v, p, q)))
        )
        z = np.zeros_like(u)
        for y, h in ((rho, np.concatenate([u, z], -1)), (rate, np.concatenate([drr, u], -1))):
            ys.append(y.T)
            hs.append(np.einsum("ksi,ksij->skj", h, phis[KM]))
    return np.concatenate(ys, axis=1), np.concatenate(hs, axis=1)


def _monte_carlo(meas, n: int, with_consider: bool, seed: int):
    """Nonlinear batch least-squares solutions (Gauss-Newton, the lincov's weights and a priori) on
    simulated measurements; returns epoch errors, end-of-arc errors and the drawn GM errors."""
    rng = component_rng(seed, "test", "lincov_mc")
    c = rng.normal(0.0, GM_SIGMA, n) if with_consider else np.zeros(n)
    x_true, _ = twobody.trajectory(np.broadcast_to(X0, (n, 6)), T, twobody.MU * (1.0 + c))
    y_true, _ = _predict(x_true, np.broadcast_to(np.eye(6), (len(T), n, 6, 6)))
    y = y_true + rng.normal(size=y_true.shape) * meas.sigma_noise
    xbar = X0 + rng.normal(size=(n, 6)) * APRIORI
    w = 1.0 / meas.sigma_weight**2
    pbar_inv = np.diag(1.0 / APRIORI**2)
    xhat = xbar.copy()
    for _ in range(4):
        xs, phis = twobody.trajectory(xhat, T)
        yp, a = _predict(xs, phis)
        lhs = np.einsum("smi,m,smj->sij", a, w, a) + pbar_inv
        rhs = np.einsum("smi,m,sm->si", a, w, y - yp) + (xbar - xhat) @ pbar_inv
        xhat = xhat + np.linalg.solve(lhs, rhs[..., None])[..., 0]
    xs, _ = twobody.trajectory(xhat, T)
    return xhat - X0, xs[-1] - x_true[-1], c


def _nees(err: np.ndarray, p: np.ndarray) -> float:
    return float(np.mean(np.einsum("si,ij,sj->s", err, np.linalg.inv(p), err)))


@pytest.fixture(scope="module")
def case():
    return _lincov()


def test_noise_only_covariance_matches_monte_carlo(case) -> None:
    _arc, meas, sol = case
    n = 400
    e0, e_end, _ = _monte_carlo(meas, n, False, 11)
    p0 = sol.p_noise_epoch
    p_end = sol.p_noise()[-1]
    bound = 4.0 * np.sqrt(12.0 / n)  # 4-sigma of the mean of a chi-square(6) over n samples
    assert abs(_nees(e0, p0) - 6.0) < bound
    assert abs(_nees(e_end, p_end) - 6.0) < bound
    ratio = np.var(e0, axis=0) / np.diag(p0)
    assert np.all(np.abs(ratio - 1.0) < 4.0 * np.sqrt(2.0 / n)), ratio
    # the lincov must differ from the naive (weights-as-noise) covariance for this to mean anything
    assert np.trace(np.linalg.inv(sol.info)[:3, :3]) > 10 * np.trace(p0[:3, :3])


def test_consider_parameter_matches_monte_carlo(case) -> None:
    _arc, meas, sol = case
    n = 400
    e0, e_end, c = _monte_carlo(meas, n, True, 12)
    # signed sensitivity: regression of the end-of-arc error on the drawn GM error
    beta = (e_end.T @ c) / (c @ c)
    d_end = sol.contributions()[-1, :, 0] / GM_SIGMA
    resid_sd = np.sqrt(np.diag(sol.p_noise()[-1])) / (GM_SIGMA * np.sqrt(n))
    assert np.all(np.abs(beta - d_end) < 5 * resid_sd + 1e-3 * np.abs(d_end)), (beta, d_end)
    # the consider part must matter here, and the total must match the sample statistics
    p_end = sol.p_total()[-1]
    assert np.trace(sol.p_consider()[-1][:3, :3]) > np.trace(sol.p_noise()[-1][:3, :3])
    assert abs(_nees(e_end, p_end) - 6.0) < 4.0 * np.sqrt(12.0 / n)
    assert abs(_nees(e0, sol.p_noise_epoch + _epoch_consider(sol)) - 6.0) < 4.0 * np.sqrt(12.0 / n)


def _epoch_consider(sol) -> np.ndarray:
    s = sol.sens * sol.sigmas
    return s @ s.T


def _sequential(a_rows, c_rows, meas, apriori, sigmas):
    """Independent computation: process the measurements one at a time with the batch's weights (a
    sequential weighted least squares, which equals the batch), carrying the *true* error covariance of
    the augmented vector (estimate error, consider parameters) through every update (Joseph form)."""
    n, q = a_rows.shape[1], c_rows.shape[1]
    p_filter = np.diag(apriori**2)
    p_true = np.zeros((n + q, n + q))
    p_true[:n, :n] = np.diag(apriori**2)
    p_true[n:, n:] = np.diag(sigmas**2)
    for a, cr, sw, sn in zip(a_rows, c_rows, meas.sigma_weight, meas.sigma_noise, strict=True):
        k = p_filter @ a / (a @ p_filter @ a + sw**2)
        p_filter = p_filter - np.outer(k, a @ p_filter)
        # e+ = (I - K a) e + K (c_row c + eps) for the estimate part; c unchanged
        t = np.eye(n + q)
        t[:n, :n] -= np.outer(k, a)
        t[:n, n:] += np.outer(k, cr)
        p_true = t @ p_true @ t.T
        p_true[:n, :n] += sn**2 * np.outer(k, k)
    return p_true


def test_consider_algebra_vs_sequential_augmented_state(case) -> None:
    arc, meas, sol = case
    a_rows = np.einsum("mi,mij->mj", meas.hx, arc.phi[meas.k])
    c_rows = np.einsum("mi,mij->mj", meas.hx, arc.psi[meas.k])
    p_true = _sequential(a_rows, c_rows, meas, APRIORI, sol.sigmas)
    p_batch = sol.p_noise_epoch + _epoch_consider(sol)
    assert np.allclose(p_true[:6, :6], p_batch, rtol=1e-6, atol=1e-10 * np.abs(p_batch).max())
    # the cross-covariance with c is S sigma^2 (epoch error = ... + S c)
    assert np.allclose(p_true[:6, 6:], (sol.sens * sol.sigmas**2), rtol=1e-6, atol=1e-14)


def test_measurement_bias_solve_for_vs_sequential(case) -> None:
    """Solving for a station range bias (a measurement parameter) next to the state, GM considered."""
    arc, meas, _ = case
    sigma_b = 5.0
    apriori = np.append(APRIORI, sigma_b)
    sol = batch_lincov(arc, meas, 0, ["MEASBI-GDSA"], apriori, [Parameter("GM", GM_SIGMA, True)])
    a_rows = np.column_stack([np.einsum("mi,mij->mj", meas.hx, arc.phi[meas.k]), meas.hc["MEASBI-GDSA"]])
    c_rows = np.einsum("mi,mij->mj", meas.hx, arc.psi[meas.k])
    p_true = _sequential(a_rows, c_rows, meas, apriori, sol.sigmas)
    p_batch = sol.p_noise_epoch + _epoch_consider(sol)
    assert np.allclose(p_true[:7, :7], p_batch, rtol=1e-6, atol=1e-10 * np.abs(p_batch).max())
    # the bias is well determined, and solving for it leaves the mapped state covariance 6x6
    assert 3 * np.sqrt(sol.p_noise_epoch[6, 6]) < sigma_b
    assert sol.p_total(np.array([10])).shape == (1, 6, 6)
