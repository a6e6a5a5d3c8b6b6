"""Gravity field: vs an independent textbook evaluation, closed forms, finite differences, Laplace."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import nodes.astro.gravity as gravity
from nodes.astro.constants import MU_EARTH, R_EARTH
from nodes.astro.frames import EarthRotation
from nodes.astro.gravity import GravityField, load_coefficients, normalization
from nodes.astro.time import Epoch

RNG = np.random.default_rng(7)
# positions from 1.05 Re to 25 Re, all latitudes but the poles (the textbook form is singular there)
_dirs = RNG.normal(size=(12, 3))
_dirs /= np.linalg.norm(_dirs, axis=1, keepdims=True)
POSITIONS = _dirs * (R_EARTH * np.array([1.05, 1.2, 1.5, 2, 3, 4, 6, 8, 10, 15, 20, 25]))[:, None]


def textbook_accel(field: GravityField, r: np.ndarray) -> np.ndarray:
    """Acceleration from the spherical-coordinate gradient of the potential, unnormalized Legendre
    functions by the plain recursion in latitude (Vallado, *Fundamentals of Astrodynamics*, sec. 8.6)."""
    x, y, z = r
    rn = math.sqrt(x * x + y * y + z * z)
    rxy = math.hypot(x, y)
    phi, lam = math.asin(z / rn), math.atan2(y, x)
    nmax = field.degree
    p = np.zeros((nmax + 2, nmax + 2))
    p[0, 0] = 1.0
    for m in range(1, nmax + 2):
        p[m, m] = (2 * m - 1) * math.cos(phi) * p[m - 1, m - 1]
    for m in range(nmax + 1):
        p[m + 1, m] = (2 * m + 1) * math.sin(phi) * p[m, m]
        for n in range(m + 2, nmax + 2):
            p[n, m] = ((2 * n - 1) * math.sin(phi) * p[n - 1, m] - (n + m - 1) * p[n - 2, m]) / (n - m)
    du_dr = du_dphi = du_dlam = 0.0
    cf = field.coefficients
    for n in range(nmax + 1):
        for m in range(min(n, field.order) + 1):
            c, s = normalization(n, m) * cf.c[n, m], normalization(n, m) * cf.s[n, m]
            k = (R_EARTH / rn) ** n * field.mu / rn
            trig = c * math.cos(m * lam) + s * math.sin(m * lam)
            du_dr -= (n + 1) / rn * k * p[n, m] * trig
            du_dphi += k * (p[n, m + 1] - m * math.tan(phi) * p[n, m]) * trig
            du_dlam += k * m * p[n, m] * (s * math.cos(m * lam) - c * math.sin(m * lam))
    radial = du_dr / rn - z / (rn * rn * rxy) * du_dphi
    return np.array(
        [
            radial * x - du_dlam / rxy**2 * y,
            radial * y + du_dlam / rxy**2 * x,
            du_dr * z / rn + rxy / rn**2 * du_dphi,
        ]
    )


@pytest.mark.parametrize(
    ("degree", "order", "model"), [(21, 21, "jgm2"), (8, 8, "jgm2"), (10, 4, "jgm2"), (30, 30, "jgm3")]
)
def test_accel_matches_textbook_evaluation(degree, order, model):
    field = GravityField(degree, order, model=model)
    point_mass = GravityField(0, 0)
    for r in POSITIONS:
        a, ref = field.accel(r), textbook_accel(field, r)
        assert np.linalg.norm(a - ref) < 1e-12 * np.linalg.norm(ref)
        # and the harmonics proper (central term removed) to 1e-9
        assert np.linalg.norm(a - ref) < 1e-9 * np.linalg.norm(ref - point_mass.accel(r))
    many, one = field.accel(POSITIONS), np.array([field.accel(r) for r in POSITIONS])  # two code paths
    assert np.all(np.linalg.norm(many - one, axis=1) < 1e-14 * np.linalg.norm(one, axis=1))


def test_gradient_finite_differences_symmetry_and_laplace():
    field = GravityField(21, 21)
    a, grad = field.accel_and_gradient(POSITIONS)
    assert np.allclose(a, field.accel(POSITIONS), rtol=1e-14, atol=0)
    step = 10.0  # m
    for r, g in zip(POSITIONS, grad, strict=True):
        fd = np.array(
            [(field.accel(r + step * e) - field.accel(r - step * e)) / (2 * step) for e in np.eye(3)]
        ).T
        scale = np.abs(g).max()
        assert np.abs(g - fd).max() < 1e-7 * scale
        assert np.abs(g - g.T).max() < 1e-15 * scale
        assert abs(np.trace(g)) < 1e-13 * scale  # the potential is harmonic outside the Earth
        one_g = field.accel_and_gradient(r)[1]
        assert np.allclose(one_g, g, rtol=1e-14, atol=1e-14 * scale)


def test_accel_is_gradient_of_potential():
    field = GravityField(21, 21)
    step = 10.0
    for r in POSITIONS[:6]:
        fd = [(field.potential(r + step * e) - field.potential(r - step * e)) / (2 * step) for e in np.eye(3)]
        assert np.linalg.norm(field.accel(r) - fd) < 1e-9 * np.linalg.norm(fd)


def test_j2_only_field_matches_closed_form():
    j2 = 1.0826e-3
    c = np.zeros((3, 3))
    c[0, 0], c[2, 0] = 1.0, -j2 / math.sqrt(5.0)
    field = GravityField.from_coefficients(MU_EARTH, R_EARTH, c, np.zeros((3, 3)))
    polar = np.array([[0.0, 0.0, 7.0e6], [0.0, 0.0, -9.0e6]])  # on the axis too
    for r in np.vstack([POSITIONS, polar]):
        rn = np.linalg.norm(r)
        k = 1.5 * j2 * (R_EARTH / rn) ** 2
        u2 = (r[2] / rn) ** 2
        ref = (
            -MU_EARTH
            / rn**3
            * r
            * np.array([1 + k * (1 - 5 * u2), 1 + k * (1 - 5 * u2), 1 + k * (3 - 5 * u2)])
        )
        assert np.linalg.norm(field.accel(r) - ref) < 1e-14 * np.linalg.norm(ref)


def test_degree_zero_is_the_point_mass():
    field = GravityField(0, 0)
    a, grad = field.accel_and_gradient(POSITIONS)
    rn = np.linalg.norm(POSITIONS, axis=1)
    assert np.allclose(a, -MU_EARTH * POSITIONS / rn[:, None] ** 3, rtol=1e-15, atol=0)
    unit = POSITIONS / rn[:, None]
    ref = MU_EARTH / rn[:, None, None] ** 3 * (3 * unit[:, :, None] * unit[:, None, :] - np.eye(3))
    assert np.allclose(grad, ref, rtol=1e-14, atol=1e-14 * np.abs(ref).max())
    assert np.allclose(field.potential(POSITIONS), MU_EARTH / rn, rtol=1e-15)


@pytest.mark.parametrize("degree", [21, 30])
def test_polynomial_and_recursion_evaluators_agree(monkeypatch, degree):
    fast_a, fast_g = GravityField(degree, degree).accel_and_gradient(POSITIONS)
    fast_one = np.array([GravityField(degree, degree).accel_and_gradient_rows(r) for r in POSITIONS])
    monkeypatch.setattr(gravity, "POLYNOMIAL_MAX_DEGREE", 0)
    slow = GravityField(degree, degree)
    slow_a, slow_g = slow.accel_and_gradient(POSITIONS)
    assert slow._plan(2).chebyshev is None  # the recursion was used
    assert np.abs(fast_a - slow_a).max() < 1e-13 * np.abs(slow_a).max()
    assert np.abs(fast_g - slow_g).max() < 1e-13 * np.abs(slow_g).max()
    assert np.abs(fast_one[:, 0] - slow_a).max() < 1e-13 * np.abs(slow_a).max()
    # relative to the harmonics alone (central term removed)
    harmonics = np.linalg.norm(slow_a - GravityField(0, 0).accel(POSITIONS), axis=1)
    assert np.all(np.linalg.norm(fast_a - slow_a, axis=1) < 1e-9 * harmonics)


def test_shipped_jgm2_file_and_gmat_reader(tmp_path):
    coef = load_coefficients()
    assert (coef.mu, coef.radius, coef.degree) == (3.986004415e14, 6378136.3, 21)
    assert coef.c[2, 0] == -4.8416539e-04 and coef.s[2, 2] == -1.4001093e-06
    assert coef.c[21, 21] == 8.3153187e-09 and coef.c[0, 0] == 1.0
    # degree 30 of both shipped fields, values of the source files (GMAT JGM2.cof / JGM3.cof)
    jgm2, jgm3 = load_coefficients(degree=30), load_coefficients(degree=30, model="jgm3")
    assert jgm2.c[30, 30] == 3.0764428e-09 and jgm2.s[30, 30] == 7.6031746e-09
    assert jgm3.c[30, 30] == 2.9336615844733e-09 and jgm3.s[30, 30] == 7.2467104802195e-09
    assert jgm3.c[2, 0] == -4.8416537488647e-04 and jgm3.mu == jgm2.mu and jgm3.radius == jgm2.radius
    assert np.array_equal(jgm2.c[:22, :22], coef.c) and np.array_equal(jgm2.s[:22, :22], coef.s)
    with pytest.raises(ValueError, match="degree 31 requested, file stops at 30"):
        load_coefficients(degree=31)
    with pytest.raises(ValueError, match="gravity model 'egm96'"):
        load_coefficients(model="egm96")
    cof = tmp_path / "mini.cof"
    cof.write_text(
        "COMMENT   5\n"
        "POTFIELD  2  2  1 3.98600441500000e+14 6.37813630000000e+06 1.00000000000000e+00\n"
        "RECOEF    2  0   -4.84165390000000e-04\n"
        "RECOEF    2  1   -1.86987640000000e-10 1.19528010000000e-09\n"
        "RECOEF    2  2    2.43908370000000e-06-1.40010930000000e-06\n"
        "END\n"
    )
    mini = load_coefficients(cof, 2)
    assert np.array_equal(mini.c, coef.c[:3, :3]) and np.array_equal(mini.s, coef.s[:3, :3])
    assert mini.mu == coef.mu and mini.radius == coef.radius


def test_shapes_and_bad_input():
    field = GravityField(8, 8)
    block = POSITIONS[:10].reshape(2, 5, 3)
    a, g = field.accel_and_gradient(block)
    assert a.shape == (2, 5, 3) and g.shape == (2, 5, 3, 3)
    assert field.potential(block).shape == (2, 5)
    small, big = field.accel_and_gradient(POSITIONS[:3]), field.accel_and_gradient(POSITIONS)  # two paths
    assert np.allclose(small[0], big[0][:3], rtol=1e-14, atol=0)
    assert np.allclose(small[1], big[1][:3], rtol=1e-13, atol=1e-13 * np.abs(big[1][:3]).max())
    with pytest.raises(ValueError, match="31"):
        GravityField(31, 31)
    with pytest.raises(ValueError, match="order 9"):
        GravityField(8, 9)
    with pytest.raises(ValueError, match="centre"):
        field.accel(np.zeros(3))
    with pytest.raises(ValueError, match="centre"):
        field.accel(np.array([[1e7, 0, 0], [np.nan, 0, 0]]))
    with pytest.raises(ValueError, match=r"\(4,\)"):
        field.accel(np.zeros(4))


def test_field_and_earth_rotation_reproduce_orekit_orbit():
    """End to end with scipy's DOP853 (not the project's propagator): JGM-2 21x21 in the IAU 2006/2000A
    Earth-fixed frame against Orekit's L1 orbit (tests/astro/oracle_bl.json), 3 days."""
    states = json.loads((Path(__file__).parent / "oracle_bl.json").read_text())["cases"]["L1"]["states"]
    t = np.array([s["t_s"] for s in states])
    pos = np.array([s["pos_m"] for s in states])
    field = GravityField(21, 21)
    rotation = EarthRotation(Epoch.from_iso("2017-05-15T00:00:00", "TT"), t[-1])

    def rhs(time: float, y: np.ndarray) -> np.ndarray:
        m = rotation.matrix(time)
        return np.concatenate([y[3:], field.accel(m @ y[:3]) @ m])

    y0 = np.concatenate([pos[0], states[0]["vel_mps"]])
    sol = solve_ivp(rhs, (0.0, t[-1]), y0, method="DOP853", rtol=1e-13, atol=1e-7, dense_output=True)
    assert np.linalg.norm(sol.sol(t)[:3].T - pos, axis=1).max() < 0.01  # m (measured: 1.4 mm)
