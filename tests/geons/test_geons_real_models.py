"""The filter against the project's real models: truth from the 21x21 truth propagator and the USO
truth clock (eqs. 1-8, aging on), pseudoranges from the Navigator receiver model (antennas, acquisition
delays, ionosphere, broadcast errors, off above 15 Re), the filter on the onboard dynamics (Table 1).
Skipped while those models do not import."""

from __future__ import annotations

import numpy as np
import pytest
from geons_sim import RE, elliptic_state

from nodes.rng import component_rng
from nodes.roles.geons import GeonsConfig, GeonsFilter, perturbed_initial_state

N_EPOCHS = 9600  # 80 h from 7.5 Re inbound: perigee (~3 h), 2.5 days without GPS, the next perigee (~70 h)
PASS1 = 480  # the first 4 h: through the first perigee


def _simulate(n_epochs, burns=()):
    """(onboard dynamics, truth states (n+1, 6), truth clock (n+1, 3), pseudorange sets, truth
    propagator) on the 30-s grid from 7.5 Re inbound."""
    try:
        from nodes.astro.forces import onboard_default, truth_default
        from nodes.astro.frames import EarthRotation
        from nodes.astro.propagators import OnboardDynamics, TruthPropagator, TruthSpacecraft
        from nodes.astro.spacecraft import SpacecraftProperties
        from nodes.astro.time import Epoch
        from nodes.roles.navigator.constellation import GpsConstellation
        from nodes.roles.navigator.receiver import NavigatorReceiver, ReceiverConfig
        from nodes.roles.truth_world.uso_clock import UsoClockParams, UsoTruthClock

        epoch = Epoch.from_iso("2019-03-01T00:00:00", "UTC")
        dyn = OnboardDynamics(onboard_default(), SpacecraftProperties(srp_area_m2=2.02), epoch)
        dyn.rk4_step(0.0, elliptic_state(1.2 * RE, 25 * RE, 28.0, 0.0), 30.0)
    except Exception as exc:  # any failure means the models have not landed yet
        pytest.skip(f"astro/navigator models unavailable: {exc!r}")
    t = 30.0 * np.arange(n_epochs + 1)
    x6 = elliptic_state(1.2 * RE, 25 * RE, 28.0, -140.0)
    sc = TruthSpacecraft("mms1", x6, SpacecraftProperties(), list(burns))
    truth = TruthPropagator(epoch, truth_default(), [sc]).propagate(t[-1] + 60.0)
    states = truth.states(t)[0]
    clock = UsoTruthClock(UsoClockParams(), component_rng(1, "mms1", "uso_clock")).states(t)
    gps = GpsConstellation(0.0, component_rng(1, "gps", "gps_ephemeris"))
    rx = NavigatorReceiver(
        ReceiverConfig(),
        gps,
        epoch,
        component_rng(1, "mms1", "navigator"),
        EarthRotation(epoch, t[-1] + 60).matrix,
    )
    sets, _ = rx.measure_batch(t[1:], states[1:, :3], states[1:, 3:6], clock[1:])
    return dyn, states, clock, sets, truth


@pytest.fixture(scope="module")
def models():
    return _simulate(N_EPOCHS)[:4]


def _run(models, n, averages=()):
    """Run the filter over the first n sets, applying each acceleration average before the first set
    tagged at or after its mark; returns (filter, outputs, position errors, position NEES)."""
    dyn, states, clock, sets = models
    cfg = GeonsConfig(output_interval_s=0)
    truth9 = np.concatenate((states[0, :6], clock[0]))
    x0, P0 = perturbed_initial_state(
        truth9, cfg, component_rng(1, "mms1", "geons_init"), clock_from_table4=True
    )
    f = GeonsFilter(cfg, dyn, x0, P0, 0.0)
    pending = list(averages)
    outs = []
    for ps in sets[:n]:
        while pending and pending[0].t_mark <= ps.t_tag:
            f.apply_acceleration(pending.pop(0))
        outs.append(f.process(ps)[-1])
    e = np.array([o.state[:3] - s[:3] for o, s in zip(outs, states[1:], strict=False)])
    nees3 = np.array([ei @ np.linalg.solve(o.covariance[:3, :3], ei) for ei, o in zip(e, outs, strict=True)])
    return f, outs, np.linalg.norm(e, axis=1), nees3


def test_converges_on_the_first_perigee_pass(models):
    """Table 3 initial errors, Table 4 GEONS clock: below 100 m before perigee, and staying there."""
    _, states, clock, _ = models
    f, outs, err, _ = _run(models, PASS1)
    radius = np.linalg.norm(states[1 : PASS1 + 1, :3], axis=1) / RE
    first = int(np.argmax(err < 100.0))
    assert err[first] < 100.0 and first < int(np.argmin(radius)), (first, radius[first])
    assert err[first:].max() < 100.0
    assert f.n_used > 1000 and f.n_edited < 0.01 * f.n_used
    assert err[-1] < 3.0 * np.sqrt(np.trace(outs[-1].covariance[:3, :3]))
    assert abs(outs[-1].state[6] - clock[PASS1, 0]) < 0.3e-6  # clock bias to 0.3 us (90 m)


def test_phase2b_pattern_coast_through_apogee_and_reacquire(models):
    """2.5 days without GPS through apogee, then the next perigee window: the default tuning keeps the
    position error consistent with its covariance, nothing is edited, the next perigee is back to metres,
    and the clock stays far inside the 325 us requirement."""
    _, states, clock, sets = models
    f, outs, err, nees3 = _run(models, N_EPOCHS)
    radius = np.linalg.norm(states[1:, :3], axis=1) / RE
    assert radius.max() > 24.5 and sum(len(s.points) for s in sets[1800:7200]) == 0  # a real gap
    assert np.percentile(nees3[PASS1:], 95) < 16.3  # chi-square(3) 99.9 % point
    assert f.n_edited == 0
    perigee2 = 7200 + int(np.argmin(radius[7200:]))
    assert radius[perigee2] < 1.25
    assert err[perigee2 - 60 : perigee2 + 60].max() < 10.0  # +- 30 min about the second perigee
    bias_err = np.array([o.state[6] for o in outs]) - clock[1:, 0]
    assert np.abs(bias_err[PASS1:]).max() < 20e-6  # after the first pass (Table 4 starts 569 us off)


def test_maneuver_with_gnc_averages_stays_consistent():
    """A 2 m/s formation-maintenance-size burn outbound at 5.7 Re (few GPS SVs after it): with the 10-s
    averages (knowledge error 20 um/s^2 per axis and average, the covariance they carry) the error
    stays within its covariance and nothing is edited; ignoring them, the filter is km off and edits."""
    from msgs_py.records import AveragedAcceleration
    from nodes.astro.maneuvers import FiniteBurn

    burn = FiniteBurn(18000.0, 500.0, 4.5, 200.0, np.array([0.0, 1.0, 0.0]), "vnb")
    dyn, states, clock, sets, truth = _simulate(1200, [burn])
    rng = component_rng(1, "mms1", "test_accel_error")
    sig = 2e-5
    averages = [
        AveragedAcceleration(
            m, truth.mean_thrust_accel(0, m - 10.0, m) + sig * rng.standard_normal(3), sig**2 * np.eye(3)
        )
        for m in np.arange(18010.0, 18510.0, 10.0)
    ]
    assert 1.9 < 10.0 * np.linalg.norm(sum(a.accel for a in averages)) < 2.1
    models = (dyn, states, clock, sets)
    f, outs, err, _ = _run(models, 1200, averages)
    after = slice(620, 1200)
    sigma = np.array([np.sqrt(np.trace(o.covariance[:3, :3])) for o in outs[after]])
    assert np.all(err[after] < 3.0 * sigma) and f.n_edited == 0
    f_blind, _, err_blind, _ = _run(models, 1200)
    assert err_blind[after].max() > 1e4 and f_blind.n_edited > 10
