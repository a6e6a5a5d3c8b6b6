"""GeonsFilter end to end on simulated pseudoranges (point-mass dynamics: fast, and the filter's own
model where a test needs matched models)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from geons_oracle import JosephEKF, PointMass, process_noise
from geons_sim import RE, elliptic_state, measurement_sets, simulate_set, truth_arc
from scipy import stats

from msgs_py.codec import geons_row
from msgs_py.records import (
    EDIT_INVALID,
    EDIT_LOW_RAY,
    EDIT_NONE,
    EDIT_RESIDUAL,
    PSEUDORANGE_DTYPE,
    AveragedAcceleration,
    Estimate,
    PseudorangeSet,
)
from nodes.astro.clock import clock_noise_covariance, clock_transition_matrix
from nodes.astro.constants import C_LIGHT
from nodes.rng import component_rng
from nodes.roles.geons import (
    GeonsConfig,
    GeonsFilter,
    LateAccelerationError,
    initial_covariance,
    perturbed_initial_state,
)
from nodes.roles.geons.ud import ud_to_cov

DYN = PointMass()
TRUTH_CLOCK = np.array([3.6343e-3, 1.54e-10, 2.0e-15])  # s, s/s, s/s^2 (seed 000 Table 4, truth)
TO_INTERNAL = np.array([1.0] * 6 + [C_LIGHT] * 3)


def _truth9(nu_deg):
    return np.concatenate((elliptic_state(1.2 * RE, 25 * RE, 28.0, nu_deg), TRUTH_CLOCK))


def _run(f, sets):
    outs = []
    for ps in sets:
        outs += f.propagate_to(ps.t_tag)
        outs.append(f.update(ps))
    return outs


def test_converges_from_table3_errors_on_a_perigee_pass():
    """Table 3 initial errors and Table 4 initial clock, starting inbound at 7.5 Re: the position
    error is below 100 m before perigee and stays there; the formal sigma covers the error."""
    cfg = GeonsConfig(output_interval_s=0)
    truth9 = _truth9(-140.0)
    tr = truth_arc(truth9 * TO_INTERNAL, 0.0, 400, 30.0, DYN)
    sets = measurement_sets(tr, 0.0, 30.0, DYN, component_rng(1, "mms1", "test_gps"), 10.0)
    x0, P0 = perturbed_initial_state(
        truth9, cfg, component_rng(1, "mms1", "geons_init"), clock_from_table4=True
    )
    assert np.linalg.norm(x0[:3] - truth9[:3]) > 100.0
    outs = _run(GeonsFilter(cfg, DYN, x0, P0, 0.0), sets)
    err = np.array([np.linalg.norm(o.state[:3] - tr[k, :3]) for k, o in enumerate(outs)])
    first_below = int(np.argmax(err < 100.0))
    r_first = np.linalg.norm(tr[first_below, :3]) / RE
    assert err[first_below] < 100.0 and r_first > 4.0, (first_below, r_first)  # well before perigee
    assert err[first_below:].max() < 100.0
    last = outs[-1]
    assert abs(last.state[6] - tr[-1, 6] / C_LIGHT) < 1e-7  # clock bias to < 0.1 us (30 m)
    assert err[-1] < 3.0 * np.sqrt(np.trace(last.covariance[:3, :3]))


def test_nees_and_nis_consistent_over_monte_carlo():
    """Matched models (truth from the filter's own dynamics, clock model and process noise): the
    average NEES over 20 runs lies in its 95 % chi-square band at >= 90 % of the epochs, and the
    innovations' NIS averages within the 95 % band of its chi-square (the innovation sequence is white).
    Without underweighting, which trades this optimality for robustness (conservative by design)."""
    cfg = GeonsConfig(output_interval_s=0, accel_noise_psd_m2_per_s3=1e-9, underweight_beta=0.0)
    Q = process_noise(cfg, 30.0)
    runs, n_ep = 20, 60
    nees = np.zeros((runs, n_ep + 1))
    nis = []
    for i in range(runs):
        truth9 = _truth9(-70.0)
        x0, P0 = perturbed_initial_state(truth9, cfg, component_rng(i, "mms1", "geons_init"))
        rng = component_rng(i, "mms1", "test_truth")
        tr = truth_arc(truth9 * TO_INTERNAL, 0.0, n_ep, 30.0, DYN, Q, rng)
        f = GeonsFilter(cfg, DYN, x0, P0, 0.0)
        for k, x_true in enumerate(tr):
            ps = simulate_set(30.0 * k, x_true[:6], x_true[6] / C_LIGHT, DYN, rng, cfg.sigma_pseudorange_m)
            f.propagate_to(ps.t_tag)
            res = f.update(ps).residuals
            tested = (res["edited"] == EDIT_NONE) | (res["edited"] == EDIT_RESIDUAL)
            nis += list((res["prefit"] / res["innovation_sigma"])[tested] ** 2)
            e = f.x - x_true
            nees[i, k] = e @ np.linalg.solve(ud_to_cov(f.U, f.d), e)
    lo, hi = stats.chi2.ppf([0.025, 0.975], 9 * runs) / runs
    anees = nees.mean(axis=0)
    inside = np.mean((anees > lo) & (anees < hi))
    assert inside >= 0.9, (inside, anees.min(), anees.max())
    m = len(nis)
    lo, hi = stats.chi2.ppf([0.025, 0.975], m) / m
    assert lo < np.mean(nis) < hi, (np.mean(nis), lo, hi, m)


def _phase2b_sets(n_ep, t0=0.0, nu=-60.0, seed=2):
    tr = truth_arc(_truth9(nu) * TO_INTERNAL, t0, n_ep, 30.0, DYN)
    return tr, measurement_sets(tr, t0, 30.0, DYN, component_rng(seed, "mms1", "test_gps"), 10.0)


def test_matches_full_covariance_joseph_oracle_through_coast_and_maneuver():
    """Same data through GeonsFilter (UD) and a Joseph-form full-P EKF: state and covariance agree,
    through updates, a 10-s-average maneuver and a coast (the averages' own covariance as process noise:
    the oracle's model)."""
    cfg = GeonsConfig(output_interval_s=0, burn_noise="reported", underweight_beta=0.0)
    _, sets = _phase2b_sets(40)
    x0, P0 = perturbed_initial_state(_truth9(-60.0), cfg, component_rng(3, "mms1", "geons_init"))
    f = GeonsFilter(cfg, DYN, x0, P0, 0.0)
    o = JosephEKF(cfg, DYN, x0 * TO_INTERNAL, P0 * np.outer(TO_INTERNAL, TO_INTERNAL), 0.0)
    acc, acc_cov = np.array([1e-3, -2e-3, 5e-4]), np.diag([1e-10, 2e-10, 3e-10])
    marks = np.arange(620.0, 700.0, 10.0)  # maneuver over [610, 690]: starts inside a 30-s cell
    for ps in sets:
        for mark in marks[(marks > f.t) & (marks <= ps.t_tag)]:
            f.apply_acceleration(AveragedAcceleration(float(mark), acc, acc_cov))
            o.propagate_to(mark - 10.0)
            o.step(10.0, acc, acc_cov)
        f.propagate_to(ps.t_tag)
        f.update(ps)
        o.propagate_to(ps.t_tag)
        o.update(ps)
        P = ud_to_cov(f.U, f.d)
        assert np.max(np.abs(f.x - o.x) / np.sqrt(np.diag(o.P))) < 1e-6, ps.t_tag  # 1e-6 sigma
        assert np.max(np.abs(P - o.P) / np.sqrt(np.outer(np.diag(o.P), np.diag(o.P)))) < 1e-9, ps.t_tag


def test_clock_propagation_matches_eq4_and_eq6_in_closed_form():
    """2.5 days of 30-s steps: the clock estimate follows eq. 4 and its covariance equals the one-step
    closed form Φ(T)·P0·Φ(T)ᵀ + Q(T) (eq. 6 over the whole span: exact for this continuous model)."""
    cfg = GeonsConfig(output_interval_s=0)
    x0, P0 = perturbed_initial_state(_truth9(-60.0), cfg, component_rng(4, "mms1", "geons_init"))
    f = GeonsFilter(cfg, DYN, x0, P0, 0.0)
    T = 2.5 * 86400.0
    f.propagate_to(T)
    assert f.n_steps == 7200
    phi = clock_transition_matrix(T)
    q = (cfg.clock_q1_s2_per_s, cfg.clock_q2_s2_per_s3, cfg.clock_q3_s2_per_s5)
    P_ref = phi @ P0[6:, 6:] @ phi.T + clock_noise_covariance(*q, T)
    P = f.covariance[6:, 6:]
    assert np.max(np.abs(P - P_ref) / np.sqrt(np.outer(np.diag(P_ref), np.diag(P_ref)))) < 1e-9
    assert np.allclose(f.state[6:], phi @ x0[6:], rtol=1e-12, atol=0)


def test_stays_positive_definite_through_coast_then_dense_updates():
    """The Phase 2b pattern: 2.5 days without measurements, then dense updates; D stays > 0 and P
    agrees with the full-covariance oracle (the optimal update: no underweighting)."""
    cfg = GeonsConfig(output_interval_s=0, underweight_beta=0.0)
    t0 = 2.5 * 86400.0
    tr = truth_arc(_truth9(-60.0) * TO_INTERNAL, t0, 30, 30.0, DYN)
    sets = measurement_sets(tr, t0, 30.0, DYN, component_rng(5, "mms1", "test_gps"), 10.0)
    # Start from the truth propagated *backwards* so the estimate meets the data at t0.
    x_back = tr[0, :6].copy()
    for _ in range(7200):
        x_back, _ = DYN.rk4_step(0.0, x_back, -30.0)
    x0 = np.concatenate((x_back, TRUTH_CLOCK))
    P0 = initial_covariance(cfg)
    f = GeonsFilter(cfg, DYN, x0, P0, 0.0)
    o = JosephEKF(cfg, DYN, x0 * TO_INTERNAL, P0 * np.outer(TO_INTERNAL, TO_INTERNAL), 0.0)
    f.propagate_to(t0)
    o.propagate_to(t0)
    sig_pos_coast = np.sqrt(np.trace(f.covariance[:3, :3]))
    assert sig_pos_coast > 1e4  # the coast really inflated the covariance
    for ps in sets:
        f.propagate_to(ps.t_tag)
        f.update(ps)
        o.propagate_to(ps.t_tag)
        o.update(ps)
        assert (f.d > 0).all()
        P = ud_to_cov(f.U, f.d)
        assert np.max(np.abs(P - o.P) / np.sqrt(np.outer(np.diag(o.P), np.diag(o.P)))) < 1e-7
    assert np.all(np.linalg.eigvalsh(f.covariance) > 0)
    assert np.sqrt(np.trace(f.covariance[:3, :3])) < 0.01 * sig_pos_coast


def test_every_edit_and_rejection_is_counted_and_reported():
    cfg = GeonsConfig(output_interval_s=0)
    tr, sets = _phase2b_sets(20)
    x0, P0 = perturbed_initial_state(_truth9(-60.0), cfg, component_rng(6, "mms1", "geons_init"))
    f = GeonsFilter(cfg, DYN, x0, P0, 0.0)
    _run(f, sets[:-1])
    assert f.n_edited == 0 and f.n_rejected == 0
    ps = sets[-1]
    pts = ps.points.copy()
    pts["pseudorange"][2] += 2000.0  # outlier: ~40 sigma
    pts["pseudorange"][4] = np.nan
    # An SV straight behind the Earth from the receiver: its ray passes below 1000 km.
    r_rx = tr[-1, :3]
    pts["x"][5], pts["y"][5], pts["z"][5] = -4.0 * r_rx
    out = _run(f, [type(ps)(ps.t_tag, pts)])[-1]
    edited = out.residuals["edited"]
    assert edited[2] == EDIT_RESIDUAL and edited[4] == EDIT_INVALID and edited[5] == EDIT_LOW_RAY
    assert (np.delete(edited, [2, 4, 5]) == EDIT_NONE).all()
    assert (out.n_used, out.n_edited, out.n_rejected) == (len(pts) - 3, 1, 2)
    assert (f.n_edited, f.n_rejected) == (1, 2)
    assert out.residuals["prefit"][2] > 1900.0
    assert np.abs(out.residuals["postfit"][edited == EDIT_NONE]).max() < 50.0


def test_checkpoint_restart_is_bit_identical():
    cfg = GeonsConfig(output_interval_s=300.0)
    _, sets = _phase2b_sets(40)
    x0, P0 = perturbed_initial_state(_truth9(-60.0), cfg, component_rng(7, "mms1", "geons_init"))
    acc = AveragedAcceleration(420.0, np.array([1e-3, 0.0, 0.0]), 1e-12 * np.eye(3))

    def run(f, sets, maneuver):
        outs = []
        for ps in sets:
            if maneuver and ps.t_tag == 420.0:
                outs += f.apply_acceleration(acc)
            outs += f.process(ps)
        return outs

    straight = GeonsFilter(cfg, DYN, x0, P0, 0.0)
    ref = run(straight, sets, True)
    first = GeonsFilter(cfg, DYN, x0, P0, 0.0)
    outs = run(first, sets[:17], True)  # checkpoint after the maneuver, between two periodic outputs
    outs += first.propagate_to(505.0)  # an off-grid request: must not change the trajectory
    assert first.t == 480.0
    saved = json.loads(json.dumps(first.to_dict(), allow_nan=False))
    resumed = GeonsFilter.from_dict(saved, DYN)
    outs += run(resumed, sets[17:], False)
    assert len(outs) == len(ref)
    for a, b in zip(outs, ref, strict=True):
        assert a.t == b.t and a.kind == b.kind
        assert np.array_equal(a.state, b.state) and np.array_equal(a.covariance, b.covariance)
        assert np.array_equal(a.residuals, b.residuals)
    assert resumed.to_dict() == straight.to_dict()


def test_maneuver_averages_integrate_as_known_accelerations():
    """Six 10-s averages of a constant 1 mm/s^2 burn: the filter's velocity change matches a fine-step
    reference integration, the velocity variance grows by Σ·(60 s)² with each average's own covariance
    as its noise (``burn_noise: reported``), and a late average is refused."""
    cfg = GeonsConfig(output_interval_s=0, accel_noise_psd_m2_per_s3=0.0, burn_noise="reported")
    x9 = _truth9(-60.0)
    P0 = 1e-8 * initial_covariance(cfg)  # small, so that the burn's own noise dominates the change
    a = np.array([0.0, 1e-3, 0.0])
    sig_a = 1e-6
    f = GeonsFilter(cfg, DYN, x9, P0, 0.0)
    for mark in range(1010, 1070, 10):
        f.apply_acceleration(AveragedAcceleration(float(mark), a, sig_a**2 * np.eye(3)))
    assert f.t == 1060.0
    f.propagate_to(1080.0)
    coast = GeonsFilter(cfg, DYN, x9, P0, 0.0)
    coast.propagate_to(1080.0)
    x_ref = x9[:6].copy()
    for k in range(1080):
        x_ref, _ = DYN.rk4_step(float(k), x_ref, 1.0, a if 1000 <= k < 1060 else None)
    assert np.allclose(f.state[:3], x_ref[:3], atol=1e-3) and np.allclose(f.state[3:6], x_ref[3:], atol=1e-6)
    assert np.linalg.norm(f.state[3:6] - coast.state[3:6]) == pytest.approx(
        0.06, rel=3e-3
    )  # + gravity gradient
    dvar = np.diag(f.covariance - coast.covariance)[3:6]
    # Independent 10-s errors: variances add, 6 · σ² · (10 s)² (small STM mixing over one minute).
    assert dvar == pytest.approx(np.full(3, 6 * sig_a**2 * 100.0), rel=1e-2)
    with pytest.raises(LateAccelerationError, match="t_mark=1060"):
        f.apply_acceleration(AveragedAcceleration(1060.0, a, np.eye(3)))


def test_outputs_periodic_and_per_set_in_si_units():
    cfg = GeonsConfig(output_interval_s=120.0)
    _, sets = _phase2b_sets(8)
    x0, P0 = perturbed_initial_state(_truth9(-60.0), cfg, component_rng(8, "mms1", "geons_init"))
    outs = _run(GeonsFilter(cfg, DYN, x0, P0, 0.0), sets)
    periodic = [o.t for o in outs if o.kind == "periodic"]
    assert periodic == [120.0, 240.0]
    meas = [o for o in outs if o.kind == "measurement"]
    assert [o.t for o in meas] == [30.0 * k for k in range(9)]
    last = meas[-1]
    row = geons_row(Estimate(last.t, last.state, last.covariance, last.n_used, last.n_edited))[0]  # geons/state
    assert abs(row["clock_bias"] - TRUTH_CLOCK[0]) < 1e-6  # seconds, not metres
    assert row["cov_6_6"] == last.covariance[6, 6] and "cov_8_0" not in row.dtype.names
    assert len(row.dtype.names) == 9 + 45 + 2


@pytest.mark.parametrize(
    ("d", "message"),
    [
        ({"sigma_pseudorange_m": -4.0}, "sigma_pseudorange_m: -4.0: must be > 0"),
        ({"edit_ratio": "nine"}, "edit_ratio: 'nine': expected a finite number"),
        ({"step": 30}, r"step: 30: unknown field \(known: accel_noise_psd_m2_per_s3,"),
        ({"use_receiver_sigma": 1}, "use_receiver_sigma: 1: expected true or false"),
        ({"clock_q2_s2_per_s3": -1e-26}, "clock_q2_s2_per_s3: -1e-26: must be >= 0"),
        ({"burn_noise": "exact"}, "burn_noise: 'exact': must be one of"),
        ({"reacquire_after_sets": -1}, "reacquire_after_sets: -1: must be >= 0"),
        ({"reacquire_after_sets": 2.5}, "reacquire_after_sets: 2.5: expected a whole number"),
    ],
)
def test_config_errors_name_field_and_value(d, message):
    with pytest.raises(ValueError, match=message):
        GeonsConfig.from_dict(d)


def test_config_from_dict_accepts_scenario_values():
    from nodes.config import parse_yaml

    section = parse_yaml(
        "{step_s: 30, edit_ratio: 16, maneuver_accel_sigma_m_per_s2: null, clock_q3_s2_per_s5: 1e-38}", "s"
    )
    cfg = GeonsConfig.from_dict(section)
    assert cfg.step_s == 30.0 and cfg.edit_ratio == 16.0 and cfg.clock_q3_s2_per_s5 == 1e-38
    assert GeonsConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError, match="clock_q3_s2_per_s5: '1e-38': expected a finite number"):
        GeonsConfig.from_dict({"clock_q3_s2_per_s5": "1e-38"})  # text is never a number (nodes.config)


def test_layout_extends_with_a_further_state():
    """A 10th state (a constant, uncorrelated) leaves the 9 navigation states' results unchanged."""
    from nodes.roles.geons.state import NAV9, StateLayout

    layout = StateLayout(
        [(b.name, b.output_names, b.to_output) for b in NAV9.blocks.values()] + [("cr", ("cr",), 1.0)]
    )
    cfg = GeonsConfig(output_interval_s=0)
    _, sets = _phase2b_sets(10)
    x0, P0 = perturbed_initial_state(_truth9(-60.0), cfg, component_rng(9, "mms1", "geons_init"))
    f9 = GeonsFilter(cfg, DYN, x0, P0, 0.0)
    P10 = np.zeros((10, 10))
    P10[:9, :9], P10[9, 9] = P0, 0.04
    f10 = GeonsFilter(cfg, DYN, np.append(x0, 1.8), P10, 0.0, layout)
    a, b = _run(f9, sets)[-1], _run(f10, sets)[-1]
    assert b.names[-1] == "cr" and b.state[9] == 1.8 and b.covariance[9, 9] == pytest.approx(0.04)
    assert np.allclose(b.state[:9], a.state, rtol=1e-13, atol=0)
    assert np.allclose(b.covariance[:9, :9], a.covariance, rtol=1e-10, atol=0)


def test_empty_set_is_an_epoch_without_measurements():
    cfg = GeonsConfig(output_interval_s=0)
    x0, P0 = perturbed_initial_state(_truth9(-60.0), cfg, component_rng(10, "mms1", "geons_init"))
    f = GeonsFilter(cfg, DYN, x0, P0, 0.0)
    f.propagate_to(30.0)
    before = f.to_dict()
    json.dumps(before, allow_nan=False)  # strict JSON even without a fixed output interval
    out = f.update(PseudorangeSet(30.0, np.zeros(0, PSEUDORANGE_DTYPE)))
    assert (out.kind, out.n_used, out.n_edited, out.n_rejected, out.residuals.size) == (
        "measurement",
        0,
        0,
        0,
        0,
    )
    assert f.to_dict()["x"] == before["x"] and f.to_dict()["d"] == before["d"]
    with pytest.raises(ValueError, match=r"t_tag=60\.0"):
        f.update(PseudorangeSet(60.0, np.zeros(0, PSEUDORANGE_DTYPE)))
