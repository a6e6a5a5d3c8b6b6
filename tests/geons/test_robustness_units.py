"""Unit tests of the filter's robustness mechanisms against analytic expectations and independent
implementations: burn process noise (nodes/roles/geons/burn_noise.py), the re-acquisition rule
(nodes/roles/geons/editing.py) and its use by the filter, and the per-orbit umbra events of the truth clock."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from geons_oracle import PointMass
from geons_sim import RE, elliptic_state, simulate_set
from scipy.stats import chi2

from msgs_py.records import EDIT_NONE, EDIT_RESIDUAL, AveragedAcceleration
from nodes.astro.constants import C_LIGHT
from nodes.rng import component_rng
from nodes.roles.geons import GeonsConfig, GeonsFilter
from nodes.roles.geons.burn_noise import BurnKnowledge, burn_accel_covariance
from nodes.roles.geons.editing import (
    RejectionRun,
    reacquisition_scales,
    scale_ud,
    set_gate,
    underweighted_variance,
)
from nodes.roles.geons.measurement import pseudorange_model
from nodes.roles.geons.ud import ud_factor, ud_to_cov
from nodes.roles.gnc_averager.accelerometer import AccelerometerErrorModel, AccelerometerParams
from nodes.roles.truth_world.uso_clock import event_acceleration, per_orbit_events

DYN = PointMass()


# ---- burn process noise ------------------------------------------------------------------------------
A_BURN = np.array([0.0, 0.0154, 0.0])  # m/s^2: 17.6 N on 1140 kg, along +y
N_AVG = 60


def _summed_error_covariance(params: AccelerometerParams, n_runs: int, seed: int) -> np.ndarray:
    """Empirical covariance of the velocity error summed over a burn of N_AVG averages, from the truth's
    knowledge-error model (eqs. 9-18) drawn n_runs times: an implementation independent of the filter's."""
    model = AccelerometerErrorModel(params, component_rng(seed, "mms1", "test_burn_noise"))
    marks = 10.0 * np.arange(1, N_AVG + 1)
    true = np.tile(A_BURN, (N_AVG, 1))
    dv = np.empty((n_runs, 3))
    for k in range(n_runs):
        avgs = model.measure_maneuver(marks, true, np.array([0.0, 0.0, 1.0]), "formation_maintenance", 0.0)
        dv[k] = 10.0 * sum(a.accel - A_BURN for a in avgs)
    return np.cov(dv.T)


def _filter_summed_covariance(knowledge: BurnKnowledge) -> np.ndarray:
    """The filter's velocity variance added over the same burn: sum of its per-average covariances x dt²."""
    return sum(100.0 * burn_accel_covariance(knowledge, A_BURN, k, 10.0) for k in range(1, N_AVG + 1))


def test_burn_noise_increments_sum_to_the_constant_and_random_walk_variances() -> None:
    """Analytic: the k-th increment (2k-1)·b² of a constant error sums to k²·b², the drift's q·dt·k² to
    q·dt·k(k+1)(2k+1)/6; across the thrust, (k·|a|·dt)²·sigma²/2 per axis."""
    kb = BurnKnowledge(0.5, 2.0, 0.0, 0.0, 10.0)
    total = _filter_summed_covariance(kb)
    b = 2.0e-6 * 9.81 * 10.0  # magnitude bias, m/s per average
    q = (10.0e-6) ** 2
    k = N_AVG
    along = k * k * b * b + q * 10.0 * k * (k + 1) * (2 * k + 1) / 6
    across = (k * 0.0154 * 10.0) ** 2 * math.radians(0.5) ** 2 / 2
    assert total[1, 1] == pytest.approx(along, rel=1e-12)
    assert total[0, 0] == pytest.approx(across, rel=1e-12) and total[2, 2] == pytest.approx(across, rel=1e-12)
    assert abs(total[0, 1]) < 1e-12 * along


@pytest.mark.parametrize(
    "params",
    [
        AccelerometerParams(0.681, 0.447, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),  # direction bias alone
        AccelerometerParams(0.0, 0.0, 1.5, 22.5, 0.01625, 0.0, 0.0, 0.0),  # magnitude terms
    ],
    ids=["direction", "magnitude"],
)
def test_burn_noise_matches_the_truth_models_summed_error(params: AccelerometerParams) -> None:
    """With the truth's own 1-sigma values as the filter's knowledge, the velocity variance the filter adds
    over a burn equals the empirical variance of the truth model's summed error (800 draws: 10 % on the
    variance), while the averages' self-reported covariance, taken as independent, is far smaller."""
    emp = _summed_error_covariance(params, 800, seed=5)
    knowledge = BurnKnowledge(
        params.direction_bias_fm_deg,
        params.magnitude_bias_ug,
        params.scale_factor_percent,
        0.0,
        params.magnitude_drift_um_s_sqrt_s,
    )
    mine = _filter_summed_covariance(knowledge)
    # (a direction error also shortens the thrust by 1 - cos(theta): second order, 1e-4 of the rest)
    np.testing.assert_allclose(np.diag(mine), np.diag(emp), rtol=0.12, atol=1e-3 * np.trace(emp))
    model = AccelerometerErrorModel(params, component_rng(1, "mms1", "test_burn_reported"))
    marks = 10.0 * np.arange(1, N_AVG + 1)
    avgs = model.measure_maneuver(
        marks, np.tile(A_BURN, (N_AVG, 1)), np.array([0, 0, 1.0]), "formation_maintenance", 0
    )
    reported = sum(100.0 * a.covariance for a in avgs)
    assert np.trace(reported) < 0.1 * np.trace(emp)


def test_filter_velocity_variance_over_a_burn_is_the_knowledge_sum() -> None:
    """Through the filter: after N averages the velocity covariance grew by the summed knowledge
    covariance (no other process noise, a 1-minute burn: STM mixing below 1 %)."""
    cfg = GeonsConfig(output_interval_s=0, accel_noise_psd_m2_per_s3=0.0)
    x9 = np.concatenate((elliptic_state(1.2 * RE, 25 * RE, 28.0, -60.0), [3.6e-3, 0.0, 0.0]))
    P0 = np.diag([1e-4] * 3 + [1e-10] * 3 + [1e-16, 1e-24, 1e-34])
    burn, coast = GeonsFilter(cfg, DYN, x9, P0, 0.0), GeonsFilter(cfg, DYN, x9, P0, 0.0)
    for mark in range(1010, 1070, 10):
        burn.apply_acceleration(AveragedAcceleration(float(mark), A_BURN, np.zeros((3, 3))))
    coast.propagate_to(1060.0)
    kn = BurnKnowledge(
        cfg.burn_direction_sigma_deg,
        cfg.burn_magnitude_bias_ug,
        cfg.burn_scale_factor_percent,
        cfg.burn_temperature_ug,
        cfg.burn_magnitude_drift_um_s_sqrt_s,
    )
    expected = sum(100.0 * burn_accel_covariance(kn, A_BURN, k, 10.0) for k in range(1, 7))
    grown = (burn.covariance - coast.covariance)[3:6, 3:6]
    np.testing.assert_allclose(np.diag(grown), np.diag(expected), rtol=1e-2)
    assert burn.to_dict()["burn"] == [1060.0, 6]  # a restart continues the burn's count


# ---- re-acquisition ---------------------------------------------------------------------------------
def test_set_gate_is_the_edit_ratios_tail_probability() -> None:
    assert set_gate(9.0, 1) == pytest.approx(9.0, rel=1e-9)
    tail = chi2.sf(9.0, 1)
    assert chi2.sf(set_gate(9.0, 4), 4) == pytest.approx(tail, rel=1e-9)


def _blocks():
    clock, orbit = np.zeros(9, bool), np.zeros(9, bool)
    clock[6:] = True
    orbit[:6] = True
    return [clock, orbit, np.ones(9, bool)]


def test_scale_ud_is_the_congruence_with_the_scale_roots() -> None:
    rng = np.random.default_rng(3)
    a = rng.standard_normal((9, 9))
    P = a @ a.T + 9 * np.eye(9)
    U, d = ud_factor(P)
    s = np.array([1, 1, 1, 1, 1, 1, 4.0, 4.0, 4.0])
    scale_ud(U, d, s)
    np.testing.assert_allclose(ud_to_cov(U, d), np.sqrt(np.outer(s, s)) * P, rtol=1e-12)
    assert np.allclose(np.diag(U), 1.0) and np.allclose(np.tril(U, -1), 0.0)


def test_one_measurement_reacquires_the_smaller_block_at_exactly_its_gate() -> None:
    """One pseudorange: any block brings nu²/(h·P'·hᵀ + r) down to the gate; the clock (3 states) is
    scaled by the analytic lambda = (nu²/9 - r - h_o·P_o·h_oᵀ) / (h_c·P_c·h_cᵀ)."""
    P = np.diag([100.0**2] * 3 + [0.01**2] * 3 + [300.0**2, 0.1**2, 1e-6**2])
    U, d = ud_factor(P)
    h = np.zeros(9)
    h[:3] = [-0.6, -0.8, 0.0]
    h[6] = 1.0
    nu, r = np.array([5000.0]), np.array([40.0**2])
    s = reacquisition_scales(U, d, h[None], nu, r, 9.0, _blocks())
    lam = (nu[0] ** 2 / 9.0 - r[0] - 100.0**2) / 300.0**2
    np.testing.assert_allclose(s, [1] * 6 + [lam] * 3, rtol=1e-8)
    scale_ud(U, d, s)
    s_nu = h @ ud_to_cov(U, d) @ h + r[0]
    assert nu[0] ** 2 / s_nu == pytest.approx(9.0, rel=1e-6) and nu[0] ** 2 <= 9.0 * s_nu


def test_several_measurements_tell_a_clock_error_from_an_orbit_error() -> None:
    """Four SVs in different directions: a common residual is a clock error (the clock block is
    inflated), residuals following the lines of sight are an orbit error (the orbit block)."""
    P = np.diag([100.0**2] * 3 + [0.01**2] * 3 + [100.0**2, 0.1**2, 1e-6**2])
    los = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [-0.6, -0.6, -0.53]], float)
    los /= np.linalg.norm(los, axis=1)[:, None]
    H = np.zeros((4, 9))
    H[:, :3], H[:, 6] = -los, 1.0
    r = np.full(4, 40.0**2)
    U, d = ud_factor(P)
    common = reacquisition_scales(U, d, H, np.full(4, 3000.0), r, 9.0, _blocks())
    assert np.all(common[6:] > 1.0) and np.all(common[:6] == 1.0)
    orbit = reacquisition_scales(U, d, H, -los @ np.array([3000.0, -2000.0, 1500.0]), r, 9.0, _blocks())
    assert np.all(orbit[:6] > 1.0) and np.all(orbit[6:] == 1.0)
    assert np.all(reacquisition_scales(U, d, H, np.full(4, 50.0), r, 9.0, _blocks()) == 1.0)  # passes


def test_rejection_run_counts_consecutive_rejected_sets() -> None:
    run = RejectionRun(3)
    for rejected in [True, True, None, True]:  # a set without tested data neither extends nor ends it
        run.record(rejected)
    assert run.length == 3 and run.reacquire
    run.record(False)
    assert run.length == 0 and run.longest == 3 and not run.reacquire
    assert not RejectionRun(0).reacquire


def _clock_jump_run(reacquire_after_sets: int, n_sets: int = 40):
    """A converged-looking filter whose clock estimate is 20 km (67 us) off while believing 30 m: sets of
    1-2 SVs at 9 Re; returns the measurement outputs and the true states."""
    cfg = GeonsConfig(output_interval_s=0, reacquire_after_sets=reacquire_after_sets)
    x6 = elliptic_state(1.2 * RE, 25 * RE, 28.0, -150.0)
    bias = 3.6e-3
    sig = np.array([30.0] * 3 + [0.01] * 3 + [30.0 / C_LIGHT, 1e-12, 1e-17])
    x0 = np.concatenate((x6, [bias + 20e3 / C_LIGHT, 0.0, 0.0]))
    f = GeonsFilter(cfg, DYN, x0, np.diag(sig**2), 0.0)
    rng = component_rng(4, "mms1", "test_reacquire")
    outs, truth = [], []
    x = x6.copy()
    for k in range(1, n_sets + 1):
        x, _ = DYN.rk4_step(30.0 * (k - 1), x, 30.0)
        ps = simulate_set(30.0 * k, x, bias, DYN, rng, 10.0, max_sv=2)
        if len(ps.points):
            outs.append(f.process(ps)[-1])
            truth.append(x.copy())
    return f, outs, truth


def test_reacquisition_ends_a_run_of_rejected_sets_without_leaving_the_prior_3_sigma() -> None:
    """Without the rule every set is rejected (the filter edits itself out); with it the run ends after
    reacquire_after_sets + 1 sets, the clock is corrected, and no update takes the position error from
    inside its a-priori 3 sigma to outside it."""
    stuck, outs, _ = _clock_jump_run(0)
    assert stuck.n_used == 0 and stuck.rejections.longest == len(outs)
    f, outs, truth = _clock_jump_run(5)
    assert f.rejections.longest == 5 and f.n_reacquisitions >= 1 and f.n_used > 20
    codes = [o.residuals["edited"] for o in outs]
    first_used = next(i for i, c in enumerate(codes) if np.any(c == EDIT_NONE))
    assert first_used == 5 and all(np.all(c == EDIT_RESIDUAL) for c in codes[:5])
    for o, x in zip(outs, truth, strict=True):
        bound = 3.0 * math.sqrt(np.trace(o.prior_covariance[:3, :3]))
        prior, post = np.linalg.norm(o.prior_state[:3] - x[:3]), np.linalg.norm(o.state[:3] - x[:3])
        assert not (prior <= bound < post), (o.t, prior, post, bound)
    assert abs(outs[-1].state[6] - 3.6e-3) * C_LIGHT < 200.0  # clock back to within 200 m of 20 km


# ---- per-orbit umbra events -------------------------------------------------------------------------
def test_per_orbit_events_cover_the_run_back_to_back_and_the_drift_rate_is_one_continuous_cosine() -> None:
    perigees, period = [5000.0, 245000.0], 240000.0
    events = per_orbit_events(perigees, period, 600000.0)
    assert events[0] == (-235000.0, 5000.0) and events[1] == (5000.0, 245000.0)
    assert events[-1][1] >= 600000.0 and all(a[1] == b[0] for a, b in itertools.pairwise(events))
    t = np.arange(0.0, 600000.0, 500.0)
    rate = event_acceleration(t, 2e-15, events)
    # each event's own phase, continuous across the boundaries: +b3 at perigee, -b3 at apogee
    starts = np.array([a for a, _ in events])
    k = np.searchsorted(starts, t, side="left") - 1
    lengths = np.array([b - a for a, b in events])
    np.testing.assert_allclose(rate, 2e-15 * np.cos(2 * np.pi * (t - starts[k]) / lengths[k]), atol=1e-30)
    assert np.max(np.abs(np.diff(rate))) < 2e-15 * 2 * np.pi * 500.0 / 240000.0 * 1.01
    short = per_orbit_events(perigees, period, 600000.0, duration_s=13320.0)
    assert short[1] == pytest.approx((125000.0 - 6660.0, 125000.0 + 6660.0))  # centred on the apogee


# ---- underweighting ---------------------------------------------------------------------------------
def test_underweighted_update_is_the_kalman_update_with_r_plus_beta_hph() -> None:
    """One pseudorange against a prior much wider than its noise: the correction is P·h·nu / ((1 +
    beta)·h·P·h + r), the covariance P - P·h·hᵀ·P / that (no smaller than the Joseph covariance of that
    gain with the true r: conservative), and below the ratio nothing changes."""
    assert underweighted_variance(1600.0, 1e6, 0.5, 1.0) == 1600.0 + 0.5e6
    assert underweighted_variance(1600.0, 1000.0, 0.5, 1.0) == 1600.0  # prior narrower than the noise
    assert underweighted_variance(1600.0, 1e6, 0.0, 1.0) == 1600.0
    x6 = elliptic_state(1.2 * RE, 25 * RE, 28.0, -150.0)
    bias = 3.6e-3
    sig = np.array([2000.0] * 3 + [0.1] * 3 + [3000.0 / C_LIGHT, 1e-11, 1e-16])
    x0 = np.concatenate((x6 + np.array([500.0, -300.0, 200.0, 0, 0, 0]), [bias + 1000.0 / C_LIGHT, 0, 0]))
    ps = simulate_set(0.0, x6, bias, DYN, component_rng(9, "mms1", "test_uw"), 0.0, max_sv=1)
    for beta in (0.0, 0.5):
        f = GeonsFilter(
            GeonsConfig(output_interval_s=0, underweight_beta=beta), DYN, x0, np.diag(sig**2), 0.0
        )
        P, x = f.covariance, f.state
        out = f.update(ps)
        assert out.n_used == 1
        sv = np.column_stack((ps.points["x"], ps.points["y"], ps.points["z"]))
        _, H, _ = pseudorange_model(x * np.array([1.0] * 6 + [C_LIGHT] * 3), sv)
        h = H[0] * np.array([1.0] * 6 + [C_LIGHT] * 3)  # partials w.r.t. the SI output state
        a, r = h @ P @ h, 40.0**2
        s_eff = (1 + beta) * a + r
        nu = out.residuals["prefit"][0]
        np.testing.assert_allclose(out.state[:3] - x[:3], (P @ h)[:3] * nu / s_eff, rtol=1e-6)
        p_post = P - np.outer(P @ h, P @ h) / s_eff
        np.testing.assert_allclose(out.covariance[:3, :3], p_post[:3, :3], rtol=1e-6)
        k = P @ h / s_eff
        joseph = P - np.outer(k, h @ P) - np.outer(P @ h, k) + np.outer(k, k) * (a + r)
        assert np.all(np.linalg.eigvalsh(out.covariance - joseph) > -1e-6 * np.max(np.abs(joseph)))


def test_joint_nis_is_the_quadratic_form_and_stays_finite_for_a_huge_rank_deficient_prior() -> None:
    from nodes.roles.geons.editing import joint_nis

    rng = np.random.default_rng(11)
    h = rng.standard_normal((3, 9))
    a = rng.standard_normal((9, 9))
    hph = h @ (a @ a.T) @ h.T
    nu, r = rng.standard_normal(3) * 100.0, np.array([1600.0, 1600.0, 100.0])
    assert joint_nis(nu, hph, r) == pytest.approx(nu @ np.linalg.solve(hph + np.diag(r), nu), rel=1e-10)
    # a rank-one prior 1e12 times the noise (what a clock-block re-acquisition tries at its largest scale):
    # Sherman-Morrison, nuᵀ(R + c·v·vᵀ)⁻¹nu = nuᵀR⁻¹nu - c·(vᵀR⁻¹nu)² / (1 + c·vᵀR⁻¹v)
    v, c = h[0, :3], 1e12
    exact = nu @ (nu / r) - c * (v @ (nu / r)) ** 2 / (1.0 + c * (v @ (v / r)))
    assert joint_nis(nu, c * np.outer(v, v), r) == pytest.approx(exact, rel=1e-6)
