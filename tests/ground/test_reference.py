"""The whole lincov pipeline against an independent batch least-squares computation written here.

Case: the first perigee raise (185 km x 12 Re) with seed scenario 8's tracking (DSN + SN two-way range
and Doppler) over the 24-h arc, one spacecraft, JGM-2 30x30 + Sun + Moon, no drag or SRP, no
consider parameters, weights equal to the noise. The reference takes the schedule and the arc-start
state from the study and nothing else: it integrates the state and twelve displaced states together
with scipy's DOP853 on the accelerations of ``nodes.astro.forces`` (no variational equations), models
two-way range and Doppler with its own light-time iteration on the dense output, forms the design
matrix and the transition to the planning time by central differences, and solves the normal
equations. The covariances at the planning time must agree within 1 % in position and velocity.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from nodes.astro.constants import C_LIGHT
from nodes.astro.forces import ForceModel
from nodes.astro.frames import EarthRotation
from nodes.ground import scenario, study
from nodes.ground.stations import STATIONS
from nodes.ground.tdrs import RELAYS

SCENARIO = """
name: reference
epoch_utc: "2014-10-15T12:00:00"
orbit: {perigee_altitude_km: 185, period_h: 24.0, inclination_deg: 28.5, raan_deg: 21.0}
spacecraft: [mms1]
maneuver: {apogee: 4, delta_v_mps: 2.5}
planning_lead_h: 5
predictions_h: [5]
dynamics: {drag: off, srp: off, gravity_error: off}
consider: none
weights: noise
cases:
  - {name: S8-24h, arc_h: 24}
"""
NOISE = {("dsn", "range"): 3.0, ("dsn", "rate"): 0.001, ("sn", "range"): 1.5, ("sn", "rate"): 0.00282}
DX = np.array([100.0, 100.0, 100.0, 0.1, 0.1, 0.1])  # central-difference steps, m and m/s


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    path = tmp_path_factory.mktemp("reference") / "reference.yaml"
    path.write_text(SCENARIO)
    return study.run_study(scenario.load(path))


def _propagate(fm: ForceModel, t0: float, x0: np.ndarray, t_end: float):
    """The state and its 12 displacements (+-DX per component) integrated as one system (same steps)."""
    states = np.vstack([x0, x0 + np.diag(DX), x0 - np.diag(DX)])  # (13, 6)
    n = len(states)

    def rhs(t, y):
        s = y.reshape(n, 6)
        return np.hstack([s[:, 3:], fm.accel(t, s[:, :3], s[:, 3:], 0.0, 0.0)]).ravel()

    sol = solve_ivp(
        rhs, (t0, t_end), states.ravel(), method="DOP853", rtol=1e-12, atol=1e-6, dense_output=True
    )
    assert sol.success, sol.message
    return lambda t: sol.sol(t).reshape(n, 6, -1).transpose(0, 2, 1)  # (13, len(t), 6)


def _earth_fixed(ecef: np.ndarray, rotation: EarthRotation, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inertial position and velocity of an Earth-fixed point, by differencing the rotation."""
    h = 0.5
    p = np.einsum("nji,j->ni", rotation.matrix(t), ecef)
    v = (
        np.einsum("nji,j->ni", rotation.matrix(t + h), ecef)
        - np.einsum("nji,j->ni", rotation.matrix(t - h), ecef)
    ) / (2 * h)
    return p, v


def _two_way(traj, rotation, t_rx: np.ndarray, chain: list) -> tuple[np.ndarray, np.ndarray]:
    """Two-way range and range-rate (13, M) received at t_rx along ``chain`` (receiver first; entries
    are ITRF positions or "sc"), by fixed-point light-time iteration on each leg."""
    n = 13
    t = np.broadcast_to(t_rx, (n, len(t_rx))).copy()

    def at(node, t):
        if isinstance(node, str):
            x = np.stack([traj(ti)[i] for i, ti in enumerate(t)])  # per trajectory its own times
            return x[..., :3], x[..., 3:]
        p, v = _earth_fixed(node, rotation, t.ravel())
        return p.reshape(*t.shape, 3), v.reshape(*t.shape, 3)

    p, v = at(chain[0], t)
    rng = np.zeros(t.shape)
    rate = np.zeros(t.shape)
    for node in chain[1:]:
        t_prev, t_new = t, t.copy()
        for _ in range(4):
            q, w = at(node, t_new)
            t_new = t_prev - np.linalg.norm(p - q, axis=-1) / C_LIGHT
        q, w = at(node, t_new)
        d = p - q
        dist = np.linalg.norm(d, axis=-1)
        rng += 0.5 * dist
        rate += 0.5 * np.sum(d * (v - w), axis=-1) / dist
        p, v, t = q, w, t_new
    return rng, rate


def test_noise_only_covariance_matches_independent_batch_least_squares(project) -> None:
    ref, res = project.ref, project.cases[0]
    s = res.spacecraft[0]
    contacts = s.contacts
    assert {c.kind for c in contacts} == {"dsn", "sn"} and len(contacts) >= 10
    t0 = ref.t_plan - res.case.arc_h * 3600.0
    x0 = ref.arc.x[ref.index(t0)]
    fm = ForceModel(project.scenario.dynamics.force_config(), ref.epoch)
    traj = _propagate(fm, t0 - 10.0, x0, ref.t_plan)  # from 10 s before: room for the light times
    rows, weights = [], []
    rotation = EarthRotation(ref.epoch, (t0 - 100.0, ref.t_plan + 100.0))
    for c in contacts:
        t_rx = np.arange(c.start, c.end + 1e-6, ref.dt)
        site = STATIONS[ref.trackers[c.tracker].site.name].position
        chain = [site, "sc", site] if c.kind == "dsn" else [
            site, RELAYS[c.tracker].ecef, "sc", RELAYS[c.tracker].ecef, site]  # fmt: skip
        for typ, y in zip(("range", "rate"), _two_way(traj, rotation, t_rx, chain), strict=True):
            rows.append((y[1:7] - y[7:]).T / (2 * DX))  # (M, 6): d y / d x(t0)
            weights.append(np.full(len(t_rx), 1.0 / NOISE[c.kind, typ] ** 2))
    a, w = np.vstack(rows), np.concatenate(weights)
    assert len(w) == s.solution.m
    scen = project.scenario
    pbar = np.diag(1.0 / np.array([scen.apriori_pos_m] * 3 + [scen.apriori_vel_mps] * 3) ** 2)
    p0 = np.linalg.inv(a.T @ (w[:, None] * a) + pbar)
    end = traj(np.array([ref.t_plan]))[:, 0]
    phi = ((end[1:7] - end[7:]) / (2 * DX)[:, None]).T  # columns d x(t_plan) / d x_j(t0)
    p_ref = phi @ p0 @ phi.T
    p_ours = s.solution.p_total(ref.index(ref.t_plan))[0]
    for block in (slice(0, 3), slice(3, 6)):
        ours, theirs = np.sqrt(np.trace(p_ours[block, block])), np.sqrt(np.trace(p_ref[block, block]))
        assert abs(ours / theirs - 1.0) < 0.01, (block, ours, theirs)
    # and the figure is one the data determine: far below the a priori
    assert np.sqrt(np.trace(p_ref[:3, :3])) < 1e-3 * scen.apriori_pos_m * np.sqrt(3)
