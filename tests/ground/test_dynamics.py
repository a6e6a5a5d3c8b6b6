"""Parameter sensitivities along the real (nodes.astro) dynamics against finite differences of whole
trajectories, and the partials da/dp against independent evaluations of the forces."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from nodes.astro.constants import GM_MOON
from nodes.astro.ephemeris import sun_moon_positions, third_body_accel
from nodes.astro.forces import ForceModel
from nodes.astro.time import Epoch
from nodes.ground.dynamics import DynamicsConfig, GroundDynamics
from nodes.ground.variational import interpolate_arc, propagate_arc

EPOCH = Epoch.from_iso("2014-10-15T12:00:00", "UTC")
# 10-s steps: at 60 s the RK4 state and the trapezoid sensitivity both lose a few % of the SRP
# effect across Earth-shadow boundaries (neither integrator stops there); at 10 s they agree to 1e-3
H = 10.0
T = np.arange(0.0, 1.2 * 3600.0 + H, H)
# 300 km x 3000 km orbit: drag and SRP both matter
RP, RA = 6_678e3, 9_378e3
VP = np.sqrt(3.986004415e14 * 2 * RA / (RP * (RP + RA)))
X0 = np.array([RP, 0.0, 0.0, 0.0, VP * np.cos(0.5), VP * np.sin(0.5)])
CFG = DynamicsConfig(gravity_degree=8, gravity_order=8, error_degree=12)


def _dyn(**changes) -> GroundDynamics:
    return GroundDynamics(dataclasses.replace(CFG, **changes), EPOCH)


@pytest.fixture(scope="module")
def arc():
    d = _dyn()
    return propagate_arc(d.step, d.accel_partials, T, X0, d.names)


@pytest.mark.parametrize(("name", "field"), [("SOLRAD", "cr"), ("USERDRAG", "cd")])
def test_sensitivity_vs_finite_difference(arc, name: str, field: str) -> None:
    base = getattr(CFG, field)
    eps = 0.05
    ends = []
    for s in (1 + eps, 1 - eps):
        d = _dyn(**{field: base * s})
        x = X0.copy()
        for t in T[:-1]:
            x, _ = d.step(t, x, H)
        ends.append(x)
    fd = (ends[0] - ends[1]) / (2 * eps)
    psi = arc.psi[-1, :, arc.dyn_names.index(name)]
    assert np.linalg.norm(fd[:3]) > 0.01  # the effect is measurable (m per unit fraction)
    assert np.allclose(psi, fd, rtol=1e-2, atol=3e-3 * np.abs(fd).max())


def test_partials_vs_independent_force_evaluations(arc) -> None:
    d = _dyn()
    k = np.arange(0, len(T), 40)
    t, x = T[k], arc.x[k]
    b = d.accel_partials(t, x)
    col = {n: b[:, :, i] for i, n in enumerate(d.names)}
    bare = dict(third_bodies=(), drag=None, srp=False, gravity_degree=12, gravity_order=12)
    jgm2 = ForceModel(d.config.force_config().with_(**bare), EPOCH)
    jgm3 = ForceModel(d.config.force_config().with_(gravity_model="jgm3", **bare), EPOCH)
    _, moon = sun_moon_positions(EPOCH, t, "de421")
    for i, (ti, xi) in enumerate(zip(t, x, strict=True)):
        r, v = xi[None, :3], xi[None, 3:]
        pot = (jgm3.accel(ti, r, v, 0.0, 0.0) - jgm2.accel(ti, r, v, 0.0, 0.0))[0]
        assert np.linalg.norm(pot) > 1e-8  # JGM-3 - JGM-2 to degree 12, 300..3000 km
        assert np.allclose(col["POTERROR"][i], pot, rtol=0, atol=1e-6 * np.linalg.norm(pot))
        assert np.allclose(col["LUNAR-GM"][i], third_body_accel(xi[:3], moon[i], GM_MOON), rtol=1e-12)
        for j, axis in enumerate("XYZ"):  # a 1-km shift of the Moon, per metre
            e = 1e3 * np.eye(3)[j]
            fd = (
                third_body_accel(xi[:3], moon[i] + e, GM_MOON)
                - third_body_accel(xi[:3], moon[i] - e, GM_MOON)
            ) / 2e3
            assert np.allclose(col[f"LUNAR-{axis}"][i], fd, rtol=1e-5, atol=1e-9 * np.abs(fd).max())


def test_parameters_follow_the_configuration() -> None:
    assert DynamicsConfig().parameter_names() == [
        "EARTH-GM", "SOLAR-GM", "SOLAR-X", "SOLAR-Y", "SOLAR-Z", "LUNAR-GM", "LUNAR-X", "LUNAR-Y", "LUNAR-Z",
        "POTERROR", "SOLRAD", "USERDRAG",
    ]  # fmt: skip
    bare = DynamicsConfig(third_bodies=(), drag=None, srp=False, error_model=None)
    assert bare.parameter_names() == ["EARTH-GM"]
    d = GroundDynamics(dataclasses.replace(bare, gravity_degree=4, gravity_order=4), EPOCH)
    b = d.accel_partials(T[:3], np.tile(X0, (3, 1)))
    assert b.shape == (3, 3, 1)


def test_stm_vs_finite_difference(arc) -> None:
    d = _dyn()
    for i, h in ((0, 10.0), (4, 0.01)):
        ends = []
        for s in (1.0, -1.0):
            x = X0.copy()
            x[i] += s * h
            for t in T[:-1]:
                x, _ = d.step(t, x, H)
            ends.append(x)
        fd = (ends[0] - ends[1]) / (2 * h)
        assert np.allclose(arc.phi[-1][:, i], fd, rtol=1e-4, atol=1e-6 * np.abs(fd).max())


def test_interpolation_to_the_data_grid(arc) -> None:
    coarse = dataclasses.replace(arc, t=arc.t[::6], x=arc.x[::6], phi=arc.phi[::6], psi=arc.psi[::6])
    fine = interpolate_arc(coarse, arc.t[:-40])
    # 60-s nodes interpolated to the 10-s grid reproduce the 10-s propagation
    assert np.abs(fine.x[:, :3] - arc.x[:-40, :3]).max() < 0.2  # m, worst in the one-sided first interval
    assert np.abs(fine.phi - arc.phi[:-40]).max() < 1e-5 * np.abs(arc.phi).max()
    assert np.abs(fine.psi - arc.psi[:-40]).max() < 1e-5 * np.abs(arc.psi).max()
