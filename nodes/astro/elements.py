"""Orbital elements: Keplerian <-> Cartesian, Kepler's equation, two-body propagation, and the
Brouwer-Lyddane mean semi-major axis.

Angles in radians, lengths in m, inertial vectors EME2000. Every function is vectorised: scalars or
arrays of states broadcast together (vectors are (..., 3)).

Brouwer-Lyddane. Brouwer (1959, AJ 64, 378) gives the zonal (J2..J5) long-period and first-order J2
short-period corrections from mean to osculating elements; Lyddane (1963, AJ 68, 555) the form without the
small-e and small-i singularities (corrections applied to the pairs (e, e l) and (sin(i/2), sin(i/2) h));
Phipps (1992, NPS thesis, eqs. 2.47-2.48) the smooth stand-in T2 for 1/(1 - 5 cos^2 i) near the critical
inclination. The expressions follow the NAVSPASUR arrangement (Solomon 1991) that Orekit 13 uses, so mean
elements compare with the reference case (Orekit 13.1.9 BrouwerLyddaneTheory, J2..J5, M2 = 0): over the
whole reference orbit, perigee included, the mean SMA agrees to ~5e-6 m (tests/astro/test_elements.py).
The mean -> osculating map is evaluated at the state's own epoch, so no secular rates are needed.
Osculating -> mean is the fixed point of that map, iterated on equinoctial elements (as Orekit's
FixedPointConverter does; same iteration counts). The frame's z axis is taken as the Earth's pole (EME2000,
as in the oracle); the EME2000 pole differs from the true pole by ~0.1 deg, a modelling choice both sides
of every comparison share.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from nodes.astro.constants import MU_EARTH, R_EARTH

# Unnormalized JGM-2 zonals J2..J5 as the reference case lists them (how_produced.mean_elements), i.e.
# J_n = -sqrt(2n + 1) * Cbar_n0 of nodes/astro/data/jgm2_30.txt.
JGM2_ZONALS = (1.082626724392697e-03, -2.5323078181917747e-06, -1.62042999e-06, -2.270711043920343e-07)

TWO_PI = 2.0 * math.pi


class Keplerian(NamedTuple):
    """Classical elements: a (m), e, i, raan, argp, nu (true anomaly) in rad; arrays or floats."""

    a: np.ndarray
    e: np.ndarray
    i: np.ndarray
    raan: np.ndarray
    argp: np.ndarray
    nu: np.ndarray


class MeanElements(NamedTuple):
    """Brouwer-Lyddane mean elements (mean anomaly ``m``) and the fixed-point iterations each took."""

    a: np.ndarray
    e: np.ndarray
    i: np.ndarray
    raan: np.ndarray
    argp: np.ndarray
    m: np.ndarray
    iterations: np.ndarray


def _wrap(angle: np.ndarray) -> np.ndarray:
    """Angle to [-pi, pi)."""
    return (angle + math.pi) % TWO_PI - math.pi


def keplerian_to_cartesian(
    a: np.ndarray,
    e: np.ndarray,
    i: np.ndarray,
    raan: np.ndarray,
    argp: np.ndarray,
    nu: np.ndarray,
    mu: float = MU_EARTH,
) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and velocity (m/s), (..., 3), from elliptic or hyperbolic elements (a < 0 if e > 1)."""
    a, e, i, raan, argp, nu = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (a, e, i, raan, argp, nu))
    )
    p = a * (1.0 - e * e)
    bad = (p <= 0.0) | (e < 0.0) | ~np.isfinite(p)
    if np.any(bad):
        raise ValueError(
            f"elements a={a[bad].flat[0]!r} m, e={e[bad].flat[0]!r}: need e >= 0, a(1 - e^2) > 0"
        )
    r = p / (1.0 + e * np.cos(nu))
    u = argp + nu  # argument of latitude
    cu, su, co, so, ci, si = np.cos(u), np.sin(u), np.cos(raan), np.sin(raan), np.cos(i), np.sin(i)
    radial = np.stack([co * cu - so * su * ci, so * cu + co * su * ci, su * si], axis=-1)
    along = np.stack([-co * su - so * cu * ci, -so * su + co * cu * ci, cu * si], axis=-1)
    k = np.sqrt(mu / p)
    vr, vt = k * e * np.sin(nu), k * (1.0 + e * np.cos(nu))
    return r[..., None] * radial, vr[..., None] * radial + vt[..., None] * along


def cartesian_to_keplerian(r: np.ndarray, v: np.ndarray, mu: float = MU_EARTH) -> Keplerian:
    """Classical elements of (..., 3) states. Equatorial orbits get raan = 0 (argp from the x axis),
    circular ones argp = 0 (nu from the node)."""
    r, v = np.broadcast_arrays(np.asarray(r, dtype=float), np.asarray(v, dtype=float))
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=-1)
    rn = np.linalg.norm(r, axis=-1)
    if np.any(hn == 0.0):
        raise ValueError("cartesian_to_keplerian: rectilinear state (r parallel to v) has no elements")
    rv = np.einsum("...k,...k->...", r, v)
    energy = 0.5 * np.einsum("...k,...k->...", v, v) - mu / rn
    a = -mu / (2.0 * energy)
    ecos, esin = hn * hn / (mu * rn) - 1.0, hn * rv / (mu * rn)
    e = np.hypot(ecos, esin)
    nu = np.arctan2(esin, ecos)
    i = np.arctan2(np.hypot(h[..., 0], h[..., 1]), h[..., 2])
    equatorial = np.hypot(h[..., 0], h[..., 1]) < 1e-15 * hn
    raan = np.where(equatorial, 0.0, np.arctan2(h[..., 0], -h[..., 1]))
    node = np.stack([np.cos(raan), np.sin(raan), np.zeros_like(raan)], axis=-1)
    w = np.cross(h, node) / hn[..., None]  # in-plane, 90 deg ahead of the node
    u = np.arctan2(np.einsum("...k,...k->...", r, w), np.einsum("...k,...k->...", r, node))
    nu = np.where(e < 1e-15, u, nu)
    return Keplerian(a, e, i, raan % TWO_PI, (u - nu) % TWO_PI, nu % TWO_PI)


def solve_kepler(mean_anomaly: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Eccentric anomaly E with E - e sin E = M (elliptic, 0 <= e < 1), to ~1 ulp; same branch as M."""
    m, e = np.broadcast_arrays(np.asarray(mean_anomaly, dtype=float), np.asarray(e, dtype=float))
    if np.any((e < 0.0) | (e >= 1.0)):
        raise ValueError(f"solve_kepler: eccentricity {e[(e < 0) | (e >= 1)].flat[0]!r} outside [0, 1)")
    base = m - _wrap(m)
    mr = _wrap(m)
    big = np.where(mr >= 0.0, 1.0, -1.0)
    ecc = mr + e * np.where(np.abs(mr) < 0.5, np.sin(mr), 0.85 * big)  # Danby-style start
    for _ in range(50):
        s, c = np.sin(ecc), np.cos(ecc)
        f, fp, fpp = ecc - e * s - mr, 1.0 - e * c, e * s
        step = f / fp
        step = f / (fp - 0.5 * step * fpp)  # Halley
        ecc = ecc - step
        if np.all(np.abs(step) <= 4e-16 * np.maximum(1.0, np.abs(ecc))):
            break
    return base + ecc


def true_to_mean_anomaly(nu: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Mean anomaly of an ellipse from the true anomaly (same 2-pi branch)."""
    nu, e = np.asarray(nu, dtype=float), np.asarray(e, dtype=float)
    ecc = 2.0 * np.arctan(np.sqrt((1.0 - e) / (1.0 + e)) * np.tan(0.5 * _wrap(nu)))
    return nu - _wrap(nu) + ecc - e * np.sin(ecc)


def mean_to_true_anomaly(m: np.ndarray, e: np.ndarray) -> np.ndarray:
    """True anomaly of an ellipse from the mean anomaly (same 2-pi branch)."""
    ecc = solve_kepler(m, e)
    return ecc - _wrap(ecc) + 2.0 * np.arctan(np.sqrt((1.0 + e) / (1.0 - e)) * np.tan(0.5 * _wrap(ecc)))


# ---- two-body propagation (universal variables) -------------------------------------------------------
def _stumpff(psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Stumpff functions C(psi) = (1 - cos sqrt psi)/psi, S(psi) = (sqrt psi - sin sqrt psi)/sqrt psi^3."""
    small = np.abs(psi) < 1e-2
    p = np.where(small, 1.0, psi)
    sq = np.sqrt(np.abs(p))
    c_ell = 2.0 * np.sin(0.5 * sq) ** 2 / p
    s_ell = (sq - np.sin(sq)) / (sq * p)
    c_hyp = (np.cosh(sq) - 1.0) / -p
    s_hyp = (np.sinh(sq) - sq) / (sq * -p)
    # series to psi^5 for small |psi| (truncation < 1e-17)
    c_ser = 1 / 2 - psi / 24 + psi**2 / 720 - psi**3 / 40320 + psi**4 / 3628800 - psi**5 / 479001600
    s_ser = 1 / 6 - psi / 120 + psi**2 / 5040 - psi**3 / 362880 + psi**4 / 39916800 - psi**5 / 6227020800
    c = np.where(small, c_ser, np.where(psi > 0, c_ell, c_hyp))
    s = np.where(small, s_ser, np.where(psi > 0, s_ell, s_hyp))
    return c, s


def kepler_propagate(
    r: np.ndarray, v: np.ndarray, dt: np.ndarray, mu: float = MU_EARTH
) -> tuple[np.ndarray, np.ndarray]:
    """Two-body state after ``dt`` seconds (any conic), by universal variables with Laguerre iteration.

    Elliptic arcs are first reduced modulo the period, so multi-revolution spans keep full accuracy.
    ``r``, ``v`` (..., 3) and ``dt`` (...) broadcast together.
    """
    r = np.asarray(r, dtype=float)
    v = np.asarray(v, dtype=float)
    dt = np.asarray(dt, dtype=float)
    shape = np.broadcast_shapes(r.shape[:-1], v.shape[:-1], dt.shape)
    r = np.broadcast_to(r, (*shape, 3))
    v = np.broadcast_to(v, (*shape, 3))
    dt = np.broadcast_to(dt, shape)
    sqmu = math.sqrt(mu)
    r0 = np.linalg.norm(r, axis=-1)
    sigma0 = np.einsum("...k,...k->...", r, v) / sqmu
    alpha = 2.0 / r0 - np.einsum("...k,...k->...", v, v) / mu  # 1/a
    ell = alpha > 0
    period = np.where(ell, TWO_PI / (sqmu * np.abs(alpha) ** 1.5), np.inf)
    dt_red = np.where(ell, dt - period * np.round(dt / np.where(ell, period, 1.0)), dt)
    chi = np.where(ell, sqmu * alpha * dt_red, np.sign(dt_red) * np.sqrt(np.abs(dt_red) * sqmu / r0))
    for _ in range(60):
        psi = chi * chi * alpha
        c, s = _stumpff(psi)
        f = chi**3 * s + sigma0 * chi**2 * c + r0 * chi * (1.0 - psi * s) - sqmu * dt_red
        fp = chi**2 * c + sigma0 * chi * (1.0 - psi * s) + r0 * (1.0 - psi * c)  # = r
        fpp = sigma0 * (1.0 - psi * c) + (1.0 - alpha * r0) * chi * (1.0 - psi * s)
        root = np.sqrt(np.abs(16.0 * fp * fp - 20.0 * f * fpp))
        step = 5.0 * f / (fp + np.sign(fp) * root)  # Laguerre-Conway
        chi = chi - step
        if np.all(np.abs(step) <= 1e-15 * np.maximum(np.abs(chi), 1.0)):
            break
    psi = chi * chi * alpha
    c, s = _stumpff(psi)
    rn = chi**2 * c + sigma0 * chi * (1.0 - psi * s) + r0 * (1.0 - psi * c)
    f = 1.0 - chi**2 * c / r0
    g = dt_red - chi**3 * s / sqmu
    fdot = sqmu / (rn * r0) * chi * (psi * s - 1.0)
    gdot = 1.0 - chi**2 * c / rn
    r1 = f[..., None] * r + g[..., None] * v
    v1 = fdot[..., None] * r + gdot[..., None] * v
    return r1, v1


# ---- Brouwer-Lyddane -------------------------------------------------------------------------------------
def _t2(cos_i: np.ndarray) -> np.ndarray:
    """Phipps (1992) eqs. 2.47-2.48: a smooth stand-in for 1/(1 - 5 cos^2 i), equal to it away from 63.4 deg."""
    beta = 100.0 / 2048.0
    x = 1.0 - 5.0 * cos_i * cos_i
    y = beta * x * x
    series = sum((-1) ** k * y**k / math.factorial(k + 1) for k in range(13))
    product = np.prod([1.0 + np.exp(-(2.0**k) * y) for k in range(11)], axis=0)
    return beta * x * series * product


def _bl_mean_to_osculating(
    a: np.ndarray, e: np.ndarray, i: np.ndarray, argp: np.ndarray, raan: np.ndarray, m: np.ndarray,
    radius: float, zonals: tuple[float, float, float, float],
) -> tuple[np.ndarray, ...]:  # fmt: skip
    """Osculating (a, e, i, argp, raan, M) of mean Brouwer-Lyddane elements, at the same epoch.

    Long-period terms to J5, short-period terms to first order in J2; Lyddane's non-singular pairs
    (e + de, e dl) and (sin(i/2) + di, sin(i/2) dh); notation gamma'_n of Brouwer (1959).
    """
    j2, j3, j4, j5 = zonals
    e2 = e * e
    eta2 = 1.0 - e2
    eta = np.sqrt(eta2)
    eta3 = eta2 * eta
    t8 = eta + 1.0 / (1.0 + eta)
    q = radius / a
    g2 = 0.5 * j2 * q**2 / eta2**2  # gamma'_2
    g3 = -j3 * q**3 / eta2**3  # gamma'_3 (sign of C30 = -J3)
    g4 = -0.375 * j4 * q**4 / eta2**4  # 3/8 gamma'_4
    g5 = -j5 * q**5 / eta2**5  # gamma'_5
    si, ci = np.sin(i), np.cos(i)
    ci2 = ci * ci
    s2 = 1.0 - ci2
    k3 = 3.0 * ci2 - 1.0
    ct = ci2 * _t2(ci)  # cos^2 i / (1 - 5 cos^2 i), regularized

    # long-period coefficients (J2^2, J3, J4, J5)
    r3, r4, r5 = g3 / g2, 10.0 * g4 / (3.0 * g2), g5 / g2
    ca, cb = 1.0 - ci2 * (11.0 + 40.0 * ct), 1.0 - ci2 * (3.0 + 8.0 * ct)
    cc, cd = 1.0 - ci2 * (9.0 + 24.0 * ct), 1.0 - ci2 * (5.0 + 16.0 * ct)
    ce, cf_ = 1.0 - ci2 * (33.0 + 200.0 * ct), 1.0 - ci2 * (9.0 + 40.0 * ct)
    p5 = 1.0 + ct * (8.0 + 20.0 * ct)
    e34 = 4.0 + 3.0 * e2
    cr = ci / (1.0 + ci)
    q1 = 0.125 * (g2 * ca - r4 * cb)
    q2 = 0.125 * e2 * ci * (g2 * (1.0 + 10.0 * p5) - r4 * (1.0 + 2.0 * p5))
    q5 = 0.25 * (r3 + 0.3125 * e34 * r5 * cc)
    w2 = 0.46875 * (1.0 + 2.0 * p5) * e * ci * si * e34 * r5
    w3 = 0.15625 * e * si * r5 * cc
    w4 = 35.0 / 1152.0 * e * r5 * cd
    w5 = 35.0 / 576.0 * e * e2 * ci * si * r5 * (1.0 + 4.0 * p5)
    le1, le2, le3 = e * eta2 * q1, eta2 * si * q5, -3.0 * e * eta2 * si * w4
    li1, li2, li3 = -e * q1 / si, -e * ci * q5, -3.0 * e2 * ci * w4
    ll2 = le2 + 3.0 * e * eta2 * w3
    lh1, lh2, lh3 = -si * q2, e * ci * q5 + si * w2, -e2 * ci * w4 - si * w5
    lz1 = (
        (eta3 - 1.0) * q1
        - q2
        + 25.0 * e2 * ci2 * ct * ct * (g2 - 0.2 * r4)
        - 0.0625 * e2 * (g2 * ce - r4 * cf_)
    )
    lz2 = e * si * (t8 + cr) * q5 + (11.0 + 3.0 * (e2 - eta3)) * w3 + (1.0 - ci) * w2
    lz3 = si * w4 * (3.0 * (eta3 - 1.0) - e2 * (2.0 + cr)) - (1.0 - ci) * w5

    g, h, l = _wrap(argp), _wrap(raan), _wrap(m)
    sg, cg, s2g, c2g, s3g, c3g = (
        np.sin(g),
        np.cos(g),
        np.sin(2 * g),
        np.cos(2 * g),
        np.sin(3 * g),
        np.cos(3 * g),
    )
    d1e = le1 * c2g + le2 * sg + le3 * s3g
    d1i = li2 * sg + li3 * s3g + np.where(np.isfinite(li1), li1, 0.0) * c2g
    e_d1l = eta * (le1 * s2g - ll2 * cg - le3 * c3g)
    si_d1h = lh1 * s2g + lh2 * cg + lh3 * c3g
    d1z = lz1 * s2g + lz2 * cg + lz3 * c3g

    # short-period terms, at the mean true anomaly f
    f = mean_to_true_anomaly(l, e)
    sf, cf = np.sin(f), np.cos(f)
    ecf = e * cf
    p1 = 1.0 + ecf  # = eta^2 a / r
    p1_3 = p1**3
    s2gf, c2gf = np.sin(2 * g + f), np.cos(2 * g + f)
    s2g2f, c2g2f = np.sin(2 * g + 2 * f), np.cos(2 * g + 2 * f)
    s2g3f, c2g3f = np.sin(2 * g + 3 * f), np.cos(2 * g + 3 * f)
    w17 = f + e * sf - l  # equation of the centre plus e sin f
    w20 = cf * ((3.0 + ecf) * ecf + 3.0)
    w21 = 3.0 * (s2g2f + e * s2gf) + e * s2g3f
    w22 = p1 * (2.0 + ecf) / eta2  # a^2 eta^2 / r^2 + a / r
    d2a = a * g2 / eta2 * ((p1_3 - eta3) * k3 + 3.0 * s2 * p1_3 * c2g2f)
    d2e = (
        0.5 * g2 * ((w20 + e * t8) * k3 + 3.0 * s2 * (w20 + e * c2g2f) - eta2 * s2 * e * (3.0 * c2gf + c2g3f))
    )
    d2i = 0.5 * g2 * ci * si * (3.0 * (c2g2f + e * c2gf) + e * c2g3f)
    # the sin f term carries 1 - cos^2 i as in Orekit 13; with 3 cos^2 i - 1 there (as some statements of
    # Brouwer's theory have it) the reference orbit's mean SMA moves by up to 12 m
    e_d2l = (
        -0.25
        * g2
        * eta3
        * (2.0 * s2 * (w22 + 1.0) * sf + 3.0 * s2 * ((1.0 - w22) * s2gf + (w22 + 1.0 / 3.0) * s2g3f))
    )
    si_d2h = 0.5 * g2 * ci * si * (w21 - 6.0 * w17)
    k5 = ci * (2.0 - 5.0 * ci)
    d2z = -(e * e_d2l * (t8 - 1.0) / eta3 + 0.25 * g2 * (6.0 * w17 * (1.0 + k5) - w21 * (3.0 + k5)))

    # Lyddane's pairs back to elements
    de, e_dl = e + d1e + d2e, e_d1l + e_d2l
    sh, ch = np.sin(0.5 * i), np.cos(0.5 * i)
    di = sh + 0.5 * ch * (d1i + d2i)
    dh = (si_d1h + si_d2h) / (2.0 * ch)
    sl, cl = np.sin(l), np.cos(l)
    m_osc = np.arctan2(de * sl + e_dl * cl, de * cl - e_dl * sl)
    raan_osc = np.arctan2(di * np.sin(h) + dh * np.cos(h), di * np.cos(h) - dh * np.sin(h))
    i_osc = np.arccos(1.0 - 2.0 * (di * di + dh * dh))
    z = l + g + h + d1z + d2z  # l + g + h
    return a + d2a, np.hypot(de, e_dl), i_osc, z - m_osc - raan_osc, raan_osc, m_osc


def _equinoctial(a, e, i, argp, raan, m) -> np.ndarray:
    """(a, ex, ey, hx, hy, true longitude) from Keplerian elements with mean anomaly, stacked (6, ...)."""
    nu = mean_to_true_anomaly(m, e)
    pomega = argp + raan
    t = np.tan(0.5 * i)
    return np.stack(
        [a, e * np.cos(pomega), e * np.sin(pomega), t * np.cos(raan), t * np.sin(raan), pomega + nu]
    )


def _from_equinoctial(q: np.ndarray) -> tuple[np.ndarray, ...]:
    """Inverse of ``_equinoctial``: (a, e, i, argp, raan, M)."""
    a, ex, ey, hx, hy, lv = q
    e = np.hypot(ex, ey)
    pomega = np.arctan2(ey, ex)
    raan = np.arctan2(hy, hx)
    i = 2.0 * np.arctan(np.hypot(hx, hy))
    return a, e, i, pomega - raan, raan, true_to_mean_anomaly(_wrap(lv - pomega), e)


def brouwer_lyddane_mean_elements(
    r: np.ndarray,
    v: np.ndarray,
    mu: float = MU_EARTH,
    radius: float = R_EARTH,
    zonals: tuple[float, float, float, float] = JGM2_ZONALS,
    tolerance: float = 1e-12,
    max_iterations: int = 200,
) -> MeanElements:
    """Brouwer-Lyddane mean elements of osculating states (r, v), (..., 3) EME2000, by fixed-point iteration.

    ``zonals``: unnormalized J2..J5. Iterates until every equinoctial residual is below ``tolerance``
    (relative: a, |e| + 1, |tan(i/2)| + 1, pi), like Orekit's FixedPointConverter; ValueError if a state
    does not converge or its orbit is not elliptic above ``radius``.
    """
    osc = cartesian_to_keplerian(r, v, mu)
    if np.any((osc.e >= 1.0) | (osc.a < radius)):
        raise ValueError(
            "brouwer_lyddane_mean_elements: need elliptic states with a above the reference radius"
        )
    shape = np.shape(osc.a)
    m_osc = true_to_mean_anomaly(osc.nu, osc.e)
    target = _equinoctial(osc.a, osc.e, osc.i, osc.argp, osc.raan, m_osc).reshape(6, -1)
    e_size, h_size = 1.0 + np.hypot(target[1], target[2]), 1.0 + np.hypot(target[3], target[4])
    thresholds = tolerance * np.stack(
        [np.abs(target[0]), e_size, e_size, h_size, h_size, np.full_like(e_size, np.pi)]
    )
    mean = target.copy()  # first guess: mean = osculating
    iterations = np.zeros(target.shape[1], dtype=int)
    todo = np.arange(target.shape[1])
    for count in range(1, max_iterations + 1):
        updated = _equinoctial(*_bl_mean_to_osculating(*_from_equinoctial(mean[:, todo]), radius, zonals))
        delta = target[:, todo] - updated
        delta[5] = _wrap(delta[5])
        done = np.all(np.abs(delta) < thresholds[:, todo], axis=0)
        iterations[todo[done]] = count
        mean[:, todo[~done]] += delta[:, ~done]
        todo = todo[~done]
        if todo.size == 0:
            break
    else:
        raise ValueError(f"brouwer_lyddane_mean_elements: {todo.size} state(s) did not converge")
    a, e, i, argp, raan, m = (x.reshape(shape) for x in _from_equinoctial(mean))
    return MeanElements(a, e, i, raan % TWO_PI, argp % TWO_PI, m % TWO_PI, iterations.reshape(shape))


def brouwer_lyddane_to_cartesian(
    mean: MeanElements | tuple,
    mu: float = MU_EARTH,
    radius: float = R_EARTH,
    zonals: tuple[float, float, float, float] = JGM2_ZONALS,
) -> tuple[np.ndarray, np.ndarray]:
    """Osculating EME2000 position and velocity (m, m/s) of Brouwer-Lyddane mean elements
    (a, e, i, raan, argp, M; the inverse of ``brouwer_lyddane_mean_elements``)."""
    a, e, i, raan, argp, m = mean[:6]
    a, e, i, argp, raan, m = _bl_mean_to_osculating(
        *(np.asarray(x, float) for x in (a, e, i, argp, raan, m)), radius, zonals
    )
    return keplerian_to_cartesian(a, e, i, raan, argp, mean_to_true_anomaly(m, e), mu)


def brouwer_lyddane_mean_sma(
    r: np.ndarray,
    v: np.ndarray,
    mu: float = MU_EARTH,
    radius: float = R_EARTH,
    zonals: tuple[float, float, float, float] = JGM2_ZONALS,
) -> np.ndarray:
    """Brouwer-Lyddane mean semi-major axis (m) of osculating EME2000 states (..., 3)."""
    return brouwer_lyddane_mean_elements(r, v, mu, radius, zonals).a
