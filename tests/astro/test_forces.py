"""Force-model pieces against hand-worked cases, independent evaluations and finite differences."""

from __future__ import annotations

import erfa
import numpy as np
import pytest

from nodes.astro import atmosphere, ephemeris, srp
from nodes.astro.constants import AU, GM_SUN, P_SRP_1AU, R_EARTH, SRP_REFERENCE_DISTANCE, SUN_RADIUS
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "TT")


# -- third body ----------------------------------------------------------------------------------
def test_third_body_collinear_matches_closed_form():
    # Spacecraft between the Earth and the Sun on the x axis: a = GM [1/(d-r)^2 - 1/d^2]
    #  = GM r (2d - r) / (d^2 (d - r)^2), a form free of cancellation.
    r, d = 7.0e6, AU
    exact = GM_SUN * r * (2 * d - r) / (d**2 * (d - r) ** 2)
    a = ephemeris.third_body_accel(np.array([r, 0.0, 0.0]), np.array([d, 0.0, 0.0]), GM_SUN)
    assert a[0] == pytest.approx(exact, rel=1e-13)
    assert a[1] == a[2] == 0.0


def test_third_body_general_direction_matches_direct_form():
    # Where |r| ~ |d| / 3 the direct difference loses nothing; the careful form must agree with it.
    rng = np.random.default_rng(1)
    r = rng.normal(size=(5, 3)) * 1.3e8
    d = np.array([3.0e8, -2.0e8, 1.0e8])
    rho = d - r
    direct = GM_SUN * (rho / np.linalg.norm(rho, axis=1, keepdims=True) ** 3 - d / np.linalg.norm(d) ** 3)
    np.testing.assert_allclose(ephemeris.third_body_accel(r, d, GM_SUN), direct, rtol=1e-12)


def test_third_body_gradient_vs_finite_differences():
    r = np.array([4.0e7, -6.0e7, 2.0e7])
    d = np.array([3.0e8, 2.0e8, -1.0e8])
    G = ephemeris.third_body_gradient(r, d, 4.9028e12)
    h = 10.0
    fd = np.column_stack(
        [
            (
                ephemeris.third_body_accel(r + h * e, d, 4.9028e12)
                - ephemeris.third_body_accel(r - h * e, d, 4.9028e12)
            )
            / (2 * h)
            for e in np.eye(3)
        ]
    )
    np.testing.assert_allclose(G, fd, rtol=1e-7, atol=1e-22)


# -- Sun and Moon --------------------------------------------------------------------------------
def test_de421_sun_matches_erfa_epv00():
    # ERFA's epv00 (VSOP2000-based, ~km accuracy) is an independent geocentric Sun, BCRS axes.
    jd = 2457888.5
    sun = ephemeris.de421_sun_moon(np.array([jd]), np.array([0.0]))[0][0]
    pvh, _ = erfa.epv00(jd, 0.0)
    independent = erfa.bp00(2451545.0, 0.0)[0] @ (-pvh["p"] * erfa.DAU)
    assert np.linalg.norm(sun - independent) < 10e3


def test_analytic_series_close_to_de421():
    t = np.arange(0.0, 30 * 86400.0, 6 * 3600.0)
    sun, moon = ephemeris.sun_moon_positions(EPOCH, t, "de421")
    sun_a, moon_a = ephemeris.sun_moon_positions(EPOCH, t, "analytic")

    def angle_deg(a, b):
        cos = (a * b).sum(1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
        return np.degrees(np.arccos(np.clip(cos, -1, 1)))

    # Montenbruck & Gill's series: Sun ~1-3', Moon a few arcminutes and a few hundred km.
    assert angle_deg(sun, sun_a).max() < 0.1
    assert np.abs(np.linalg.norm(sun, axis=1) / np.linalg.norm(sun_a, axis=1) - 1).max() < 1e-3
    assert angle_deg(moon, moon_a).max() < 0.15
    assert np.abs(np.linalg.norm(moon, axis=1) - np.linalg.norm(moon_a, axis=1)).max() < 500e3


def test_de421_fit_error_against_de421():
    # The uploaded Chebyshev fit, judged where it was not fitted (every 7 min over 8 segments of 4 days):
    # a real, metre-level error, not the ephemeris itself; and its table (what the filter reads) keeps it.
    t = np.arange(0.0, 32 * 86400.0, 420.0)
    sun, moon = ephemeris.sun_moon_positions(EPOCH, t, "de421")
    sun_f, moon_f = ephemeris.sun_moon_positions(EPOCH, t, "de421_fit")
    moon_err = np.linalg.norm(moon_f - moon, axis=1)
    sun_err = np.linalg.norm(sun_f - sun, axis=1)
    assert 0.1 < moon_err.max() < 1.0  # m (measured 0.64 m; the docstring's figure)
    assert 2.0 < sun_err.max() < 15.0  # m (measured 10.9 m)
    table = ephemeris.SunMoonTable(EPOCH, 0.0, 32 * 86400.0, "de421_fit").many(t)
    assert np.linalg.norm(table[:, 3:] - moon, axis=1).max() < 1.0
    assert np.linalg.norm(table[:, :3] - sun, axis=1).max() < 15.0
    # A segment boundary (0h TDB on a day divisible by 4 since 2000-01-01) shows the fit's jump.
    days = ephemeris.FIT_SEGMENT_DAYS
    edge_jd = ephemeris._FIT_ORIGIN_JD + days * np.ceil((2457888.5 - ephemeris._FIT_ORIGIN_JD) / days)
    eps = 1e-9
    jd1 = np.array([edge_jd, edge_jd])
    before, after = ephemeris.de421_fit_sun_moon(jd1, np.array([-eps, eps]))[2]
    assert 1e-4 < np.linalg.norm(after - before) < 2.0


def test_de421_fit_velocity_is_its_position_derivative():
    jd1, jd2 = np.full(3, 2457890.0), np.array([-1e-6, 0.0, 1e-6])  # 0.0864 s apart
    sp, sv, mp, mv = ephemeris.de421_fit_sun_moon(jd1, jd2)
    dt = 2e-6 * 86400.0
    np.testing.assert_allclose(sv[1], (sp[2] - sp[0]) / dt, rtol=1e-6)
    np.testing.assert_allclose(mv[1], (mp[2] - mp[0]) / dt, rtol=1e-6)


@pytest.mark.parametrize("source", ["de421", "analytic"])
def test_sun_moon_table_interpolation_error(source):
    table = ephemeris.SunMoonTable(EPOCH, 0.0, 3 * 86400.0, source)
    t = np.linspace(0.0, 3 * 86400.0, 541) + 17.0
    sun, moon = ephemeris.sun_moon_positions(EPOCH, t, source)
    got = table.many(t)
    assert np.abs(got[:, :3] - sun).max() < 0.05  # m, at 1.5e11 m
    assert np.abs(got[:, 3:] - moon).max() < 0.01  # m
    np.testing.assert_array_equal(table.at(float(t[7])), got[7])


# -- SRP and shadow ------------------------------------------------------------------------------
def test_srp_hand_worked():
    sun = np.array([AU, 0.0, 0.0])
    r = np.array([0.0, 7.0e6, 0.0])
    cr_am = 1.8 * 2.026712 / 1140.0
    a = srp.srp_accel(r, sun, cr_am, 1.0)
    dist = np.hypot(AU, 7.0e6)
    expected_mag = P_SRP_1AU * (SRP_REFERENCE_DISTANCE / dist) ** 2 * cr_am
    assert np.linalg.norm(a) == pytest.approx(expected_mag, rel=1e-14)
    np.testing.assert_allclose(a / np.linalg.norm(a), (r - sun) / dist, rtol=0, atol=1e-15)
    assert expected_mag == pytest.approx(1.4593e-8, rel=1e-4)  # the MMS figure: ~1.5e-8 m/s^2


def test_shadow_fraction_regions():
    sun = np.array([AU, 0.0, 0.0])
    assert srp.shadow_fraction(np.array([7.0e6, 0.0, 0.0]), sun) == 1.0  # sunward side
    assert srp.shadow_fraction(np.array([-7.0e6, 0.0, 0.0]), sun) == 0.0  # behind the Earth
    assert srp.shadow_fraction(np.array([0.0, 7.0e6, 0.0]), sun) == 1.0  # beside it
    # Sun disc centre on the Earth's limb (separation c = b): half the disc hidden, up to the limb's
    # curvature over the small solar disc (a / b ~ 0.03 here).
    from scipy.optimize import brentq

    x = -4.0e7

    def c_minus_b(y):
        g = srp.shadow_gates(np.array([x, y, 0.0]), sun)
        a = np.arcsin(SUN_RADIUS / np.linalg.norm(sun - np.array([x, y, 0.0])))
        return g[0] + a

    y = brentq(c_minus_b, 0.5 * R_EARTH, 1.5 * R_EARTH, xtol=1e-3)
    assert srp.shadow_fraction(np.array([x, y, 0.0]), sun) == pytest.approx(0.5, abs=0.01)


def test_shadow_fraction_continuous_and_monotone_across_penumbra():
    sun = np.array([AU, 0.0, 0.0])
    r = 3.0e7
    y = np.linspace(R_EARTH - 3e5, R_EARTH + 3e5, 20001)
    pos = np.column_stack([np.full_like(y, -np.sqrt(r**2 - (R_EARTH) ** 2)), y, np.zeros_like(y)])
    nu = srp.shadow_fraction(pos, sun)
    assert nu[0] == 0.0 and nu[-1] == 1.0
    assert np.all(np.diff(nu) >= -1e-12)
    assert np.abs(np.diff(nu)).max() < 2e-3  # no jumps on a 30-m grid
    gates = srp.shadow_gates(pos, sun)
    inside = (gates[:, 0] < 0) & (gates[:, 1] > 0)
    assert np.all((nu[inside] > 0) & (nu[inside] < 1))
    assert np.all(nu[gates[:, 0] >= 0] == 1.0) and np.all(nu[gates[:, 1] <= 0] == 0.0)


# -- atmosphere ----------------------------------------------------------------------------------
def test_exponential_density_table_values():
    assert atmosphere.exponential_density(400e3) == pytest.approx(3.725e-12)
    assert atmosphere.exponential_density(1000e3) == pytest.approx(3.019e-15)
    # 1270 km (an MMS perigee): the top layer continues with its 268-km scale height
    assert atmosphere.exponential_density(1270e3) == pytest.approx(3.019e-15 * np.exp(-270 / 268.0))
    assert atmosphere.exponential_density(-5.0) == 0.0


def test_harris_priester_bulge_limits():
    sun = np.array([1.0, 0.0, 0.0])
    lag = np.radians(30.0)
    apex = np.array([np.cos(lag), np.sin(lag), 0.0])
    rho_max = atmosphere.harris_priester_density(400e3, apex, sun)
    rho_min = atmosphere.harris_priester_density(400e3, -apex, sun)
    assert rho_max == pytest.approx(7.492e-12, rel=1e-12)
    assert rho_min == pytest.approx(2.249e-12, rel=1e-12)
    # between nodes: exponential interpolation of each column
    mid = atmosphere.harris_priester_density(410e3, -apex, sun)
    assert mid == pytest.approx(np.sqrt(2.249e-12 * 1.558e-12), rel=1e-12)
    assert atmosphere.harris_priester_density(90e3, apex, sun) == 0.0


def test_drag_opposes_relative_velocity():
    v_rel = np.array([[7000.0, 1000.0, -500.0]])
    a = atmosphere.drag_accel(v_rel, np.array([1e-12]), 2.2 * 7.1 / 1140.0)
    expected = -0.5 * 1e-12 * 2.2 * 7.1 / 1140.0 * np.linalg.norm(v_rel) * v_rel
    np.testing.assert_allclose(a, expected, rtol=1e-14)


def test_altitude_first_order_vs_geodetic():
    from nodes.astro.frames import ecef_to_geodetic

    rng = np.random.default_rng(3)
    u = rng.normal(size=(200, 3))
    r = u / np.linalg.norm(u, axis=1, keepdims=True) * rng.uniform(6.6e6, 8.0e6, size=(200, 1))
    h_exact = ecef_to_geodetic(r)[2]
    assert np.abs(atmosphere.altitude_m(r) - h_exact).max() < 30.0


def test_shadow_prefilter_never_misses_a_shadow():
    from nodes.astro.forces import _maybe_shadowed

    rng = np.random.default_rng(5)
    sun = np.array([0.98, 0.1, 0.05]) * AU
    u = rng.normal(size=(20000, 3))
    r = (
        u
        / np.linalg.norm(u, axis=1, keepdims=True)
        * np.exp(rng.uniform(np.log(6.5e6), np.log(1.7e8), (20000, 1)))
    )
    nu = srp.shadow_fraction(r, sun)
    shadowed = r[nu < 1.0]
    assert len(shadowed) > 10
    s_hat = sun / np.linalg.norm(sun)
    assert all(_maybe_shadowed(p[None], np.array([p @ p]), s_hat) for p in shadowed)


@pytest.mark.parametrize("altitude_km", [400.0, 20000.0])
def test_force_model_jacobian_vs_finite_differences(altitude_km):
    from nodes.astro.forces import ForceModel, onboard_default, truth_default

    for config in (onboard_default(), truth_default()):
        model = ForceModel(config, EPOCH)
        u = np.array([0.3, -0.8, 0.52])
        r = (R_EARTH + altitude_km * 1e3) * u / np.linalg.norm(u)
        v = np.cross([0.0, 0.0, 1.0], r)
        v *= np.sqrt(3.986e14 / np.linalg.norm(r)) / np.linalg.norm(v)
        args = (0.0137, 0.0032)  # C_D A / m, C_R A / m
        a, G, Dv = model.accel_and_jacobian(5000.0, r[None], v[None], *args)
        np.testing.assert_allclose(a, model.accel(5000.0, r[None], v[None], *args), rtol=1e-14)
        for which, step, J in ((0, 1.0, G[0]), (1, 10.0, Dv[0])):  # m, m/s (drag is ~quadratic in v)
            cols = []
            for e in np.eye(3):
                x = [r[None], v[None]]
                xp, xm = list(x), list(x)
                xp[which], xm[which] = x[which] + step * e, x[which] - step * e
                cols.append(
                    (model.accel(5000.0, *xp, *args) - model.accel(5000.0, *xm, *args))[0] / (2 * step)
                )
            fd = np.column_stack(cols)
            np.testing.assert_allclose(J, fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max() + 1e-20)


def test_force_model_tables_rebuilt_per_chunk_give_the_same_forces():
    from nodes.astro.forces import ForceModel, truth_default

    small = ForceModel(truth_default(), EPOCH, chunk_s=6 * 3600.0)  # rebuilt on nearly every call below
    big = ForceModel(truth_default(), EPOCH, chunk_s=30 * 86400.0)
    r = np.array([[-7.1e6, 2.2e6, 1.8e6], [4.0e7, -6.0e7, 2.0e7]])
    v = np.array([[-3585.0, -8373.0, -4053.0], [500.0, 300.0, -100.0]])
    for t in (0.0, 30000.0, 250000.0, 10.0, 86400.0 * 9.5, 21601.0):
        np.testing.assert_allclose(
            small.accel(t, r, v, 0.0137, 0.0032), big.accel(t, r, v, 0.0137, 0.0032), rtol=1e-13
        )


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("gravity_degree", 31, r"gravity_degree: 31: must be an integer 0..30"),
        ("gravity_model", "egm96", r"gravity_model: 'egm96': must be one of"),
        ("gravity_order", 9, r"gravity_order: 9: must be an integer 0..gravity_degree"),
        ("third_bodies", ("venus",), r"third_bodies: 'venus': must be in \('sun', 'moon'\)"),
        ("ephemeris", "de430", r"ephemeris: 'de430': must be one of"),
        ("drag", "jacchia", r"drag: 'jacchia': must be null or one of"),
    ],
)
def test_force_model_config_names_the_bad_field(field, value, message):
    from nodes.astro.forces import onboard_default

    with pytest.raises(ValueError, match=message):
        onboard_default().with_(**{field: value})


def test_force_terms_are_objects_that_add_up():
    """The model is the Earth's gravity plus its configured terms; the total is their sum, for several
    spacecraft at once and for one (the float path of the onboard filter)."""
    from nodes.astro.forces import Drag, ForceModel, SolarRadiationPressure, ThirdBodies, onboard_default

    model = ForceModel(onboard_default(), EPOCH)
    assert [type(t) for t in model.terms] == [ThirdBodies, Drag, SolarRadiationPressure]
    assert [type(t) for t in ForceModel(onboard_default().with_(drag=None, srp=False), EPOCH).terms] == [ThirdBodies]
    r = np.array([[6.9e6, 1.0e5, -2.0e5], [-3.0e7, 1.2e8, 4.0e7]])  # in the drag layer, and near apogee
    v = np.array([[100.0, 7.5e3, 300.0], [-900.0, -100.0, 50.0]])
    cd_am, cr_am, t = np.array([0.0137, 0.0137]), np.array([0.0032, 0.0032]), 7200.0
    tt = model._time_terms(t)
    zero = np.zeros_like(r)
    total, parts = model.accel_and_jacobian(t, r, v, cd_am, cr_am), []
    a, G = model.gravity.terms(tt, r, True)
    for term in model.terms:
        da, dG, _ = term.add(tt, r, v, cd_am, cr_am, zero, np.zeros((2, 3, 3)), True)
        parts.append(da)
        a, G = a + da, G + dG
    np.testing.assert_array_equal(total[0], a)
    np.testing.assert_array_equal(total[1], G)
    assert np.linalg.norm(parts[1][0]) > 1e-7 and not parts[1][1].any()  # drag at 530 km only
    for k in range(2):
        one = model.accel_and_jacobian_one(t, r[k], v[k], 0.0137, 0.0032)
        np.testing.assert_allclose(one[0], total[0][k], rtol=1e-13)
        np.testing.assert_allclose(one[1], total[1][k], rtol=1e-12, atol=1e-22)
