"""Geocentric Sun and Moon positions (EME2000, m) and the third-body acceleration.

Three sources (``SOURCES``); seed 000, Table 1 gives the truth "JPL DE 405" and GEONS "Sun, Moon using
analytical fit to DE 406 ephemeris":

- ``de421`` (truth): the JPL DE421 ephemeris (``jplephem`` reading the ``de421`` package; DE405, DE406
  and DE421 differ by metres for the Moon and well under a kilometre for the Sun at these dates: both far
  below what the spacecraft orbit can feel, see ``tests/astro/test_oracle.py``). DE421 is evaluated at
  TDB. Its axes are the ICRF's; EME2000 differs from them by the IAU 2000 frame bias (about 23 mas,
  i.e. 42 m at the Moon's distance and 17 km at the Sun's), which is applied.
- ``de421_fit`` (onboard default): the seed's GEONS column, an analytical fit to the JPL ephemeris as
  the ground computes and uploads it: per ``FIT_SEGMENT_DAYS``-day segment of TDB (aligned to 0h TDB,
  whatever the scenario), a least-squares Chebyshev series per EME2000 axis fitted to DE421's geocentric
  Sun and Moon (frame bias applied, as for the truth). Segments of 4 days, JPL's own Moon granule, and
  degrees (``FIT_DEGREE``) 8 for the Moon and 5 for the Sun: 3 x (9 + 6) = 45 coefficients per 4 days,
  the smallest upload that keeps the error at the metre level (measured against DE421 in
  ``tests/astro/test_forces.py``: Moon <= 0.64 m, Sun <= 11 m over May-June 2017; one degree less is
  7 m and 140 m). At 25 Re a 1-m Moon error is a third-body acceleration error of ~2e-13 m/s^2, five
  orders below the low-precision series'. The segments are not joined: the series jumps by up to twice
  its error at a segment boundary, as an uploaded one does (the table below bridges the jump).
- ``analytic``: the low-precision analytical series of Montenbruck & Gill, *Satellite Orbits* (2000),
  Sec. 3.3.2 (Sun: eqs. 3.43-3.45, Moon: eqs. 3.47-3.49), referred to the mean equinox and ecliptic of
  J2000 and rotated to EME2000 by the J2000 obliquity: about 0.1-1 % of the distance and 1' (Sun) / a
  few arcminutes (Moon); here up to ~220 km for the Moon, a third-body acceleration error of
  1e-8..1.3e-7 m/s^2 at 15-25 Re. Kept as the what-if "an onboard ephemeris of low precision"
  (``onboard.force_model.ephemeris: analytic``).

``SunMoonTable`` tabulates any source once over an arc and interpolates it (piecewise cubic Hermite
on a 30-min grid: 1 mm for the Moon, far less for the Sun), so the force model pays a few microseconds per
evaluation instead of a Chebyshev or series evaluation.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.polynomial import chebyshev

from nodes.astro.frames import frame_bias

if TYPE_CHECKING:
    from nodes.astro.time import Epoch

_J2000_JD = 2451545.0
_ARCSEC = math.pi / (180.0 * 3600.0)
_OBLIQUITY_J2000 = math.radians(23.43929111)  # Montenbruck & Gill (2000), eq. 3.42
_KM = 1000.0
_DAY = 86400.0
SOURCES = ("de421", "de421_fit", "analytic")
FIT_SEGMENT_DAYS = 4.0  # TDB days per uploaded segment
FIT_DEGREE = {"sun": 5, "moon": 8}  # Chebyshev degree per EME2000 axis
_FIT_ORIGIN_JD = 2451544.5  # segments start at 0h TDB on 2000-01-01 + k * FIT_SEGMENT_DAYS
_ONES3 = np.ones(3)
_EYE3 = np.eye(3)


@functools.cache
def _de421():
    # The de421 package ships the kernel in jplephem's (older) per-body numpy format.
    import de421
    from jplephem.ephem import Ephemeris

    return Ephemeris(de421)


def de421_sun_moon(jd1: np.ndarray, jd2: np.ndarray) -> tuple[np.ndarray, ...]:
    """DE421 geocentric Sun and Moon at the two-part TDB Julian dates ``jd1 + jd2``.

    Returns ``(sun_pos, sun_vel, moon_pos, moon_vel)``, each (N, 3), EME2000, m and m/s.
    """
    eph = _de421()
    jd1 = np.atleast_1d(np.asarray(jd1, dtype=float))
    jd2 = np.broadcast_to(np.asarray(jd2, dtype=float), jd1.shape)
    # In this kernel format "moon" is geocentric and "earthmoon" the barycentric Earth-Moon barycentre.
    p_emb, v_emb = eph.position_and_velocity("earthmoon", jd1, jd2)
    p_moon, v_moon = eph.position_and_velocity("moon", jd1, jd2)
    p_sun, v_sun = eph.position_and_velocity("sun", jd1, jd2)
    p_earth = p_emb - eph.earth_share * p_moon
    v_earth = v_emb - eph.earth_share * v_moon
    bias = frame_bias()
    km, kmd = _KM, _KM / _DAY
    return (
        (bias @ (p_sun - p_earth)).T * km,
        (bias @ (v_sun - v_earth)).T * kmd,
        (bias @ p_moon).T * km,
        (bias @ v_moon).T * kmd,
    )


@functools.cache
def _fit_segment(k: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev coefficients (degree + 1, 3) of the Sun and the Moon over fit segment k: the ground's
    least-squares fit to DE421 at twice as many Chebyshev points (first kind) as coefficients."""
    out = []
    for i, body in ((0, "sun"), (2, "moon")):
        n = 2 * (FIT_DEGREE[body] + 1)
        x = np.cos(math.pi * (np.arange(n) + 0.5) / n)  # in [-1, 1]
        start = _FIT_ORIGIN_JD + k * FIT_SEGMENT_DAYS
        p = de421_sun_moon(np.full(n, start), (x + 1.0) * (0.5 * FIT_SEGMENT_DAYS))[i]
        out.append(chebyshev.chebfit(x, p, FIT_DEGREE[body]))
    return out[0], out[1]


def de421_fit_sun_moon(jd1: np.ndarray, jd2: np.ndarray) -> tuple[np.ndarray, ...]:
    """The uploaded Chebyshev fit (``de421_fit``) at TDB ``jd1 + jd2``: like ``de421_sun_moon``,
    ``(sun_pos, sun_vel, moon_pos, moon_vel)``, each (N, 3), EME2000, m and m/s."""
    jd1 = np.atleast_1d(np.asarray(jd1, dtype=float))
    days = (jd1 - _FIT_ORIGIN_JD) + np.broadcast_to(np.asarray(jd2, dtype=float), jd1.shape)
    seg = np.floor(days / FIT_SEGMENT_DAYS).astype(int)
    x = 2.0 * (days - seg * FIT_SEGMENT_DAYS) / FIT_SEGMENT_DAYS - 1.0
    dxdt = 2.0 / (FIT_SEGMENT_DAYS * _DAY)  # d x / d t, 1/s
    out = np.empty((4, len(days), 3))
    for k in np.unique(seg).tolist():
        at = seg == k
        for j, c in enumerate(_fit_segment(k)):
            out[2 * j, at] = chebyshev.chebval(x[at], c).T
            out[2 * j + 1, at] = chebyshev.chebval(x[at], chebyshev.chebder(c)).T * dxdt
    return tuple(out)


def _ecliptic_to_eme2000(lon: np.ndarray, lat: np.ndarray, dist: np.ndarray) -> np.ndarray:
    ce, se = math.cos(_OBLIQUITY_J2000), math.sin(_OBLIQUITY_J2000)
    x = dist * np.cos(lat) * np.cos(lon)
    y = dist * np.cos(lat) * np.sin(lon)
    z = dist * np.sin(lat)
    return np.stack([x, ce * y - se * z, se * y + ce * z], axis=-1)


def analytic_sun(jd1: np.ndarray, jd2: np.ndarray) -> np.ndarray:
    """Low-precision geocentric Sun (M&G 2000, eqs. 3.43-3.45) at TT ``jd1 + jd2``; (N, 3) EME2000, m."""
    T = ((np.atleast_1d(np.asarray(jd1, float)) - _J2000_JD) + jd2) / 36525.0
    M = np.radians(357.5256 + 35999.049 * T)
    lon = math.radians(282.9400) + M + (6892.0 * np.sin(M) + 72.0 * np.sin(2.0 * M)) * _ARCSEC
    dist = (149.619 - 2.499 * np.cos(M) - 0.021 * np.cos(2.0 * M)) * 1e9
    return _ecliptic_to_eme2000(lon, np.zeros_like(lon), dist)


def analytic_moon(jd1: np.ndarray, jd2: np.ndarray) -> np.ndarray:
    """Low-precision geocentric Moon (M&G 2000, eqs. 3.47-3.49) at TT ``jd1 + jd2``; (N, 3) EME2000, m."""
    T = ((np.atleast_1d(np.asarray(jd1, float)) - _J2000_JD) + jd2) / 36525.0
    rev = 2.0 * math.pi
    L0 = rev * (0.606433 + 1336.851344 * T)  # mean longitude, J2000 equinox
    l = rev * (0.374897 + 1325.552410 * T)  # Moon's mean anomaly
    lp = rev * (0.993133 + 99.997361 * T)  # Sun's mean anomaly
    D = rev * (0.827361 + 1236.853086 * T)  # mean elongation Moon - Sun
    F = rev * (0.259086 + 1342.227825 * T)  # mean argument of latitude
    s = np.sin
    dlon = (
        22640 * s(l) - 4586 * s(l - 2 * D) + 2370 * s(2 * D) + 769 * s(2 * l) - 668 * s(lp)
        - 412 * s(2 * F) - 212 * s(2 * l - 2 * D) - 206 * s(l + lp - 2 * D) + 192 * s(l + 2 * D)
        - 165 * s(lp - 2 * D) - 125 * s(D) - 110 * s(l + lp) + 148 * s(l - lp) - 55 * s(2 * F - 2 * D)
    )  # fmt: skip
    lon = L0 + dlon * _ARCSEC
    h = F - 2 * D
    S = F + (dlon + 412 * s(2 * F) + 541 * s(lp)) * _ARCSEC
    lat = (
        18520 * s(S) - 526 * s(h) + 44 * s(l + h) - 31 * s(-l + h) - 23 * s(lp + h) + 11 * s(-lp + h)
        - 25 * s(-2 * l + F) + 21 * s(-l + F)
    ) * _ARCSEC  # fmt: skip
    c = np.cos
    dist = (
        385000 - 20905 * c(l) - 3699 * c(2 * D - l) - 2956 * c(2 * D) - 570 * c(2 * l)
        + 246 * c(2 * l - 2 * D) - 205 * c(lp - 2 * D) - 171 * c(l + 2 * D) - 152 * c(l + lp - 2 * D)
    ) * _KM  # fmt: skip
    return _ecliptic_to_eme2000(lon, lat, dist)


def sun_moon_positions(epoch: Epoch, t: np.ndarray, source: str) -> tuple[np.ndarray, np.ndarray]:
    """Direct (untabulated) geocentric Sun and Moon at model times ``t`` (s after ``epoch``); (N, 3) m."""
    return _sun_moon_states(epoch, np.atleast_1d(np.asarray(t, float)), source)[::2]


def _sun_moon_states(epoch: Epoch, t: np.ndarray, source: str) -> tuple[np.ndarray, ...]:
    """(sun_pos, sun_vel, moon_pos, moon_vel) at model times t, each (N, 3) EME2000 SI."""
    if source in ("de421", "de421_fit"):
        jd = np.array([(epoch + float(ti)).jd_tdb() for ti in t])
        return (de421_sun_moon if source == "de421" else de421_fit_sun_moon)(jd[:, 0], jd[:, 1])
    if source == "analytic":
        jd = np.array([(epoch + float(ti)).jd_tt() for ti in t])
        # Velocities of the series by a centred difference (only the interpolant uses them).
        dt = 60.0 / _DAY
        out = []
        for fn in (analytic_sun, analytic_moon):
            out.append(fn(jd[:, 0], jd[:, 1]))
            out.append((fn(jd[:, 0], jd[:, 1] + dt) - fn(jd[:, 0], jd[:, 1] - dt)) / 120.0)
        return tuple(out)
    raise ValueError(f"ephemeris source must be one of {SOURCES}, got {source!r}")


class SunMoonTable:
    """Sun and Moon over the model-time arc [t_start, t_end], interpolated (cubic Hermite).

    ``at(t)`` returns a (6,) array: geocentric Sun position then Moon position, EME2000, m. The table
    holds one spare interval past t_end; t must lie in [t_start, t_end + step] (not checked: hot path).
    """

    def __init__(
        self, epoch: Epoch, t_start: float, t_end: float, source: str = "de421", step: float = 1800.0
    ):
        if not t_end > t_start:
            raise ValueError(f"SunMoonTable: t_end ({t_end!r}) must exceed t_start ({t_start!r})")
        n = max(1, math.ceil((t_end - t_start) / step))
        self.t0, self.step, self.n = float(t_start), float(step), n
        nodes = self.t0 + self.step * np.arange(n + 2)  # one spare interval past t_end
        sp, sv, mp, mv = _sun_moon_states(epoch, nodes, source)
        p = np.hstack([sp, mp])  # (n + 2, 6)
        v = np.hstack([sv, mv]) * self.step  # derivative per unit of the normalised interval variable
        p0, p1, v0, v1 = p[:-1], p[1:], v[:-1], v[1:]
        # Hermite cubic in s in [0, 1]: p(s) = c0 + s (c1 + s (c2 + s c3))
        self._c = np.stack([p0, v0, 3 * (p1 - p0) - 2 * v0 - v1, 2 * (p0 - p1) + v0 + v1], axis=1)
        self.source = source

    def at(self, t: float) -> np.ndarray:
        """Sun (first 3) and Moon (last 3) geocentric EME2000 positions at model time t, m."""
        x = (t - self.t0) / self.step
        i = min(max(int(x), 0), self.n)
        s = x - i
        s2 = s * s
        return np.dot((1.0, s, s2, s2 * s), self._c[i])  # one call: cheaper than Horner's four

    def many(self, t: np.ndarray) -> np.ndarray:
        """``at`` for an array of times: (N, 6), the same numbers as ``at``."""
        return np.array([self.at(ti) for ti in np.asarray(t, float).tolist()]).reshape(-1, 6)


def third_body_terms(r: np.ndarray, d: np.ndarray, gm: np.ndarray, gradient: bool = False):
    """Third-body acceleration (N, 3) on positions ``r`` (N, 3), summed over point masses ``gm`` (K,) at
    geocentric ``d`` (K, 3), all relative to the Earth (direct minus indirect term); with
    ``gradient`` also its Jacobian d a / d r (N, 3, 3), else None.

    The acceleration is written as -gm/|d-r|^3 (r + F(q) d) with q = r.(r - 2d)/d.d and
    F(q) = (1+q)^1.5 - 1 evaluated without cancellation (Battin 1987, Sec. 8.4), since |r| << |d| makes
    the direct and indirect terms nearly cancel. Jacobian: sum of gm/|rho|^3 (3 rho rho^T/|rho|^2 - I).
    """
    dd = (d * d) @ _ONES3  # (K,)
    q = (((r * r) @ _ONES3)[:, None] - 2.0 * (r @ d.T)) / dd  # (N, K)
    rho2 = dd * (1.0 + q)  # |d - r|^2
    F = q * (3.0 + q * (3.0 + q)) / (1.0 + (1.0 + q) * np.sqrt(1.0 + q))
    w = gm / (rho2 * np.sqrt(rho2))  # gm / |rho|^3
    a = -w.sum(axis=1)[:, None] * r - (w * F) @ d
    if not gradient:
        return a, None
    rho = d[None, :, :] - r[:, None, :]  # (N, K, 3)
    G = rho.transpose(0, 2, 1) @ ((3.0 * w / rho2)[:, :, None] * rho) - w.sum(axis=1)[:, None, None] * _EYE3
    return a, G


def third_body_accel(r: np.ndarray, d: np.ndarray, gm) -> np.ndarray:
    """``third_body_terms`` acceleration for r (3,) or (N, 3) and one body (d (3,), gm) or several."""
    a, _ = third_body_terms(np.atleast_2d(r), np.atleast_2d(d), np.atleast_1d(np.asarray(gm, float)))
    return a if np.ndim(r) == 2 else a[0]


def third_body_gradient(r: np.ndarray, d: np.ndarray, gm) -> np.ndarray:
    """``third_body_terms`` Jacobian, (3, 3) or (N, 3, 3) like ``r``."""
    _, G = third_body_terms(np.atleast_2d(r), np.atleast_2d(d), np.atleast_1d(np.asarray(gm, float)), True)
    return G if np.ndim(r) == 2 else G[0]
