"""Propagators: conservation laws, burns against the rocket equation, the STM against finite differences,
the onboard RK4 against the truth integrator on the same force model."""

from __future__ import annotations

import math

import numpy as np
import pytest

from nodes.astro.constants import G0
from nodes.astro.forces import ForceModel, ForceModelConfig, onboard_default
from nodes.astro.maneuvers import FiniteBurn
from nodes.astro.propagators import OnboardDynamics, TruthPropagator, TruthSpacecraft
from nodes.astro.spacecraft import SpacecraftProperties
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "TT")
# The reference orbit (1.2 x 25 Re HEO) at perigee, EME2000: the Orekit oracle's initial state.
X0 = np.array(
    [
        -7114164.2652464975,
        2176528.7112309425,
        1796552.5939121342,
        -3585.2598367540186,
        -8373.005212886756,
        -4053.341489584419,
    ]
)
PROPS = SpacecraftProperties(mass_kg=1140.0)
GRAVITY_ONLY = dict(third_bodies=(), drag=None, srp=False, shadow=False)


class UniformSpin:
    """EME2000 -> Earth-fixed as a uniform rotation about z: makes the field's potential stationary in
    the rotating frame, so the Jacobi integral is exact."""

    OMEGA = 7.292115e-5

    def matrix(self, t: float) -> np.ndarray:
        c, s = math.cos(self.OMEGA * t), math.sin(self.OMEGA * t)
        return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def _spin_model(degree: int, order: int) -> ForceModel:
    return ForceModel(ForceModelConfig(degree, order, **GRAVITY_ONLY), EPOCH, earth_rotation=UniformSpin())


def _potential(model: ForceModel, t: np.ndarray, r: np.ndarray) -> np.ndarray:
    return np.array(
        [model.gravity.field.potential(model.rotation(float(ti)) @ ri) for ti, ri in zip(t, r, strict=True)]
    )


def test_point_mass_matches_kepler():
    kepler_propagate = pytest.importorskip("nodes.astro.elements").kepler_propagate

    tp = TruthPropagator(EPOCH, ForceModelConfig(0, 0, **GRAVITY_ONLY), [TruthSpacecraft("a", X0, PROPS)])
    t = np.linspace(0.0, 3 * 86400.0, 37)
    got = tp.propagate(t[-1]).states(t)[0]
    r_ref, v_ref = kepler_propagate(X0[:3], X0[3:], t)
    assert np.abs(got[:, :3] - r_ref).max() < 3e-3  # m over 3 days (measured 1.8 mm, at a perigee)
    assert np.abs(got[:, 3:] - v_ref).max() < 2e-6  # m/s


def test_energy_conserved_for_zonal_field():
    model = _spin_model(5, 0)
    tp = TruthPropagator(EPOCH, model, [TruthSpacecraft("a", X0, PROPS)])
    t = np.linspace(0.0, 3 * 86400.0, 73)
    x = tp.propagate(t[-1]).states(t)[0]
    energy = 0.5 * (x[:, 3:] ** 2).sum(1) - _potential(model, t, x[:, :3])
    assert np.abs(energy - energy[0]).max() < 2e-5  # J/kg of 2.4e6 (measured 2.8e-6)


def test_jacobi_integral_conserved_for_full_field():
    model = _spin_model(21, 21)
    tp = TruthPropagator(EPOCH, model, [TruthSpacecraft("a", X0, PROPS)])
    t = np.linspace(0.0, 3 * 86400.0, 73)
    x = tp.propagate(t[-1]).states(t)[0]
    r, v = x[:, :3], x[:, 3:]
    omega = np.array([0.0, 0.0, UniformSpin.OMEGA])
    jacobi = 0.5 * (v**2).sum(1) - _potential(model, t, r) - np.cross(r, v) @ omega
    assert np.abs(jacobi - jacobi[0]).max() < 2e-5  # J/kg of 2.4e6 (measured 3.0e-6; energy alone: 32)


# -- finite burns --------------------------------------------------------------------------------
def _burn_case(frame: str, direction) -> tuple[TruthPropagator, FiniteBurn]:
    burn = FiniteBurn(
        start_s=1234.5, duration_s=600.0, thrust_n=20.0, isp_s=220.0, direction=direction, frame=frame
    )
    sc = TruthSpacecraft("a", X0, PROPS, [burn])
    tp = TruthPropagator(EPOCH, ForceModelConfig(2, 0, **GRAVITY_ONLY), [sc])
    return tp.propagate(4000.0), burn


def test_constant_inertial_burn_obeys_rocket_equation():
    tp, burn = _burn_case("inertial", [0.0, 0.6, 0.8])
    m0, m1 = tp.masses(np.array([burn.start_s, burn.end_s]))[0]
    assert m1 == pytest.approx(m0 - burn.mass_flow_kg_s * burn.duration_s, rel=1e-12)
    dv = tp.mean_thrust_accel(0, burn.start_s, burn.end_s) * burn.duration_s
    rocket = burn.isp_s * G0 * math.log(m0 / m1)
    assert np.linalg.norm(dv) == pytest.approx(rocket, rel=1e-10)
    np.testing.assert_allclose(dv / np.linalg.norm(dv), burn.direction, atol=1e-14)
    # any 10-s window inside the burn: Isp g0 ln(m(t1) / m(t2)) / 10 s
    t1 = burn.start_s + 200.0
    m_a, m_b = tp.masses(np.array([t1, t1 + 10.0]))[0]
    a10 = tp.mean_thrust_accel(0, t1, t1 + 10.0)
    assert np.linalg.norm(a10) == pytest.approx(burn.isp_s * G0 * math.log(m_a / m_b) / 10.0, rel=1e-9)
    # no thrust outside the burn; the integration stops exactly at its ends
    assert np.all(tp.mean_thrust_accel(0, 0.0, burn.start_s) == 0.0)
    assert np.all(tp.mean_thrust_accel(0, burn.end_s, 4000.0) == 0.0)
    assert [s.t0 for s in tp._segments] == [0.0, burn.start_s, burn.end_s]


def test_vnb_burn_is_along_velocity():
    tp, burn = _burn_case("vnb", [1.0, 0.0, 0.0])
    t = burn.start_s + 300.0
    a = tp.mean_thrust_accel(0, t - 0.5, t + 0.5)
    v = tp.states(np.array([t]))[0, 0, 3:]
    assert (
        np.linalg.norm(np.cross(a, v)) / (np.linalg.norm(a) * np.linalg.norm(v)) < 1e-6
    )  # sine of the angle
    m = tp.masses(np.array([t]))[0, 0]
    assert np.linalg.norm(a) == pytest.approx(burn.thrust_n / m, rel=1e-6)


def test_formation_propagated_together_matches_one_by_one():
    cfg = ForceModelConfig(8, 8, ("sun", "moon"), "de421", "exponential", True, True)
    offsets = [np.zeros(6), np.array([1e4, -5e3, 2e3, 0.1, 0.0, -0.05])]
    scs = [TruthSpacecraft(f"s{i}", X0 + d, PROPS) for i, d in enumerate(offsets)]
    t = np.linspace(0.0, 86400.0, 25)
    together = TruthPropagator(EPOCH, cfg, scs).propagate(t[-1]).states(t)
    for i, sc in enumerate(scs):
        alone = TruthPropagator(EPOCH, cfg, [sc]).propagate(t[-1]).states(t)[0]
        assert np.abs(together[i, :, :3] - alone[:, :3]).max() < 0.02  # m: integration-error level


# -- onboard -------------------------------------------------------------------------------------
def test_rk4_stm_matches_finite_differences():
    dyn = OnboardDynamics(onboard_default(), SpacecraftProperties(srp_area_m2=2.02), EPOCH)
    x1, phi = dyn.rk4_step(100.0, X0, 30.0)
    steps = np.array([10.0, 10.0, 10.0, 0.05, 0.05, 0.05])  # m, m/s: rounding (~1e-9 m) / step << 1e-8
    fd = np.column_stack(
        [
            (dyn.rk4_step(100.0, X0 + h * e, 30.0)[0] - dyn.rk4_step(100.0, X0 - h * e, 30.0)[0]) / (2 * h)
            for h, e in zip(steps, np.eye(6), strict=True)
        ]
    )
    np.testing.assert_allclose(phi, fd, rtol=1e-6, atol=1e-8)
    # a constant extra acceleration over the step adds a dt^2/2 and a dt
    a = np.array([1e-5, -2e-5, 3e-5])
    x2, _ = dyn.rk4_step(100.0, X0, 30.0, a_extra=a)
    np.testing.assert_allclose(
        x2 - x1, np.concatenate([a * 450.0, a * 30.0]), rtol=2e-3
    )  # + gravity gradient


@pytest.fixture(scope="module")
def onboard_vs_truth():
    """Onboard RK4 (30 s) and the truth integrator, both on the onboard force model, over one orbit day."""
    props = SpacecraftProperties(srp_area_m2=2.02)
    dyn = OnboardDynamics(onboard_default(), props, EPOCH)
    t, x, _ = dyn.propagate(0.0, X0, 86400.0)
    truth = TruthPropagator(EPOCH, onboard_default(), [TruthSpacecraft("a", X0, props)]).propagate(86400.0)
    return t, x, truth.states(t)[0]


def test_rk4_30s_integration_error(onboard_vs_truth):
    _, x, ref = onboard_vs_truth
    err = np.linalg.norm(x[:, :3] - ref[:, :3], axis=1)
    print(f"\nonboard RK4 30 s vs DOP853, onboard model, 1 day: max {err.max():.3f} m, final {err[-1]:.3f} m")
    assert err.max() < 30.0  # m: RK4 truncation at the 1.2-Re perigee, then along-track drift


def test_drag_decay_of_a_circular_equatorial_orbit():
    # Point mass + exponential drag, circular prograde equatorial orbit 400 km above the WGS-84 equator:
    # constant density, air-relative speed v - omega a, so da/dt = -(a^2/mu) rho (C_D A/m) (v - omega a)^2 v.
    from nodes.astro import atmosphere
    from nodes.astro.constants import MU_EARTH, OMEGA_EARTH, WGS84_A
    from nodes.astro.elements import cartesian_to_keplerian

    a = WGS84_A + 400e3
    v = math.sqrt(MU_EARTH / a)
    x0 = np.array([a, 0.0, 0.0, 0.0, v, 0.0])
    cfg = ForceModelConfig(0, 0, (), "de421", "exponential", False, False)
    tp = TruthPropagator(EPOCH, cfg, [TruthSpacecraft("low", x0, PROPS)]).propagate(5600.0)
    x1 = tp.states(np.array([5600.0]))[0, 0]
    da = cartesian_to_keplerian(x1[:3], x1[3:]).a - a
    k = PROPS.cd * PROPS.drag_area_m2 / PROPS.mass_kg
    # the spin axis is the CIP, 1e-3 rad from EME2000 z: a negligible change of the air speed here
    expected = (
        -(a**2 / MU_EARTH)
        * atmosphere.exponential_density(400e3)
        * k
        * (v - OMEGA_EARTH * a) ** 2
        * v
        * 5600.0
    )
    assert expected == pytest.approx(-13.0, abs=1.0)
    assert da == pytest.approx(expected, rel=1e-3)  # measured 1.2e-4


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"direction": [1.0, 1.0, 0.0]}, r"direction: \[1.0, 1.0, 0.0\]: must be a unit 3-vector"),
        ({"frame": "rtn"}, "frame: 'rtn': must be one of"),
        ({"kind": "deorbit"}, "kind: 'deorbit': must be one of"),
        ({"isp_s": 0.0}, "isp_s: 0.0: must be > 0"),
    ],
)
def test_bad_burns_and_properties_name_the_field(kwargs, message):
    base = dict(start_s=0.0, duration_s=10.0, thrust_n=1.0, isp_s=200.0)
    with pytest.raises(ValueError, match=message):
        FiniteBurn(**{**base, **kwargs})
    with pytest.raises(ValueError, match=r"mass_kg: -1.0: must be > 0"):
        SpacecraftProperties(mass_kg=-1.0)
