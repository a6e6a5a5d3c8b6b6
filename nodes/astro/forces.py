"""Force models: the sum of the accelerations on a spacecraft, EME2000, and its Jacobian.

``ForceModelConfig`` says what is modelled; ``truth_default()`` and ``onboard_default()`` are the two
columns of seed 000, Table 1. ``ForceModel`` evaluates it for several spacecraft at once: positions and
velocities (N, 3), EME2000, m and m/s, at model time t (GPS seconds since the scenario epoch).

Time-dependent quantities (Earth orientation, Sun and Moon) are tabulated over chunks of the timeline
on first use and interpolated, so one evaluation costs a few array operations; their values at the
last time are kept (an RK4 step has three distinct stage times). The tables are shared by the force
models of a process and keep the values they gave (``_Kept``): the runs of a Monte Carlo worker, seeds
and cases of one scenario, ask for the same stage times again. One spacecraft (N = 1: the onboard
filter, a single truth spacecraft) takes ``accel_and_jacobian_one``, the same sums in Python floats
around the gravity field, because numpy's per-call overhead dominates at that size.
"""

from __future__ import annotations

import math
import threading
from collections import OrderedDict
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from nodes.astro import atmosphere, srp
from nodes.astro.constants import EARTH_SHADOW_RADIUS, GM_MOON, GM_SUN, MU_EARTH, OMEGA_EARTH
from nodes.astro.ephemeris import SOURCES, SunMoonTable, third_body_terms
from nodes.astro.gravity import FIELDS, SHIPPED_DEGREE, GravityField
from nodes.config import require

if TYPE_CHECKING:
    from nodes.astro.spacecraft import SpacecraftProperties
    from nodes.astro.time import Epoch

THIRD_BODIES = ("sun", "moon")
_GM = {"sun": GM_SUN, "moon": GM_MOON}
# Drag is evaluated only below 3000 km altitude: above it both density models give < 1e-18 kg/m^3,
# i.e. a drag acceleration < 1e-15 m/s^2 for MMS.
_DRAG_CEILING_RADIUS2 = (EARTH_SHADOW_RADIUS + 3.0e6) ** 2
_TERMINATOR_MARGIN = 0.01 * EARTH_SHADOW_RADIUS  # m sunward of the terminator plane
_ONES3 = np.ones(3)
_EYE3 = np.eye(3)


@dataclass(frozen=True)
class ForceModelConfig:
    """What a force model includes. ``gravity_degree = 0`` is a point-mass Earth; ``gravity_model``
    names a shipped field (``nodes.astro.gravity.FIELDS``: "jgm2", "jgm3")."""

    gravity_degree: int = 21
    gravity_order: int = 21
    third_bodies: tuple[str, ...] = ("sun", "moon")
    ephemeris: str = "de421"
    drag: str | None = "exponential"
    srp: bool = True
    shadow: bool = True
    gravity_model: str = "jgm2"

    def __post_init__(self) -> None:
        degree, order = self.gravity_degree, self.gravity_order
        ok = isinstance(degree, int) and 0 <= degree <= SHIPPED_DEGREE
        require(ok, "gravity_degree", degree, f"an integer 0..{SHIPPED_DEGREE} (the shipped fields)")
        require(self.gravity_model in FIELDS, "gravity_model", self.gravity_model, f"one of {tuple(FIELDS)}")
        require(
            isinstance(order, int) and 0 <= order <= degree,
            "gravity_order",
            order,
            "an integer 0..gravity_degree",
        )
        object.__setattr__(self, "third_bodies", tuple(self.third_bodies))
        for body in self.third_bodies:
            require(body in THIRD_BODIES, "third_bodies", body, f"in {THIRD_BODIES}")
        require(self.ephemeris in SOURCES, "ephemeris", self.ephemeris, f"one of {SOURCES}")
        ok = self.drag is None or self.drag in atmosphere.DRAG_MODELS
        require(ok, "drag", self.drag, f"null or one of {atmosphere.DRAG_MODELS}")

    def with_(self, **changes) -> ForceModelConfig:
        """A copy with some fields changed."""
        return replace(self, **changes)


def truth_default() -> ForceModelConfig:
    """Seed 000 Table 1, truth: JGM-2 21x21, Sun + Moon (JPL ephemeris), exponential drag, SRP + shadow."""
    return ForceModelConfig(21, 21, ("sun", "moon"), "de421", "exponential", True, True)


def onboard_default() -> ForceModelConfig:
    """Seed 000 Table 1, GEONS: JGM-2 8x8, Sun + Moon from an analytical (Chebyshev) fit to the JPL
    ephemeris (``de421_fit``), Harris-Priester drag, SRP + shadow."""
    return ForceModelConfig(8, 8, ("sun", "moon"), "de421_fit", "harris_priester", True, True)


class _Chunks:
    """Time-dependent tables rebuilt per chunk of the timeline (model seconds) when t leaves the current one."""

    def __init__(self, build, chunk_s: float):
        self._build, self._chunk = build, chunk_s
        self._lo, self._hi, self._obj = math.inf, -math.inf, None

    def get(self, t: float):
        if not self._lo <= t <= self._hi:
            # chunks overlap by a day, so integrator stages that straddle a chunk edge never thrash
            lo = math.floor(t / self._chunk) * self._chunk - 86400.0
            self._lo, self._hi = lo, lo + self._chunk + 2 * 86400.0
            self._obj = self._build(self._lo, self._hi)
        return self._obj


TABLES_KEPT = 8  # shared time tables per kind (a chunk of one epoch's timeline each)
VALUES_KEPT = 100_000  # values a shared table keeps (a 6-day onboard run asks for ~35 000 stage times)
_tables: OrderedDict[tuple, _Kept] = OrderedDict()
_tables_lock = threading.Lock()


class _Kept:
    """A table's value at model time t (``value(t)``, an array), kept per t as a read-only array."""

    def __init__(self, value) -> None:
        self._value, self._values = value, {}

    def __call__(self, t: float) -> np.ndarray:
        out = self._values.get(t)
        if out is None:
            out = self._value(t)
            out.flags.writeable = False
            if len(self._values) < VALUES_KEPT:
                self._values[t] = out
        return out


def _shared_table(key: tuple, build) -> _Kept:
    """The table ``key`` of this process (``build()`` gives its value function on first use)."""
    with _tables_lock:
        kept = _tables.get(key)
        if kept is not None:
            _tables.move_to_end(key)
            return kept
    kept = _Kept(build())
    with _tables_lock:
        kept = _tables.setdefault(key, kept)
        while len(_tables) > TABLES_KEPT * 2:  # rotation and ephemeris tables
            _tables.popitem(last=False)
    return kept


class _Time:
    """What every term needs at one model time, updated in place when t changes (kept for the last t:
    RK4's two midpoint stages share it, and a step's first stage the previous step's last): the
    EME2000 -> Earth-fixed rotation ``R``, the Sun then Moon positions ``sun_moon`` (6,) m, and as
    floats the Sun's position ``sun``, its unit vector ``sun_unit`` and the third bodies ``bodies``
    [(gm, dx, dy, dz, |d|^2), ...]."""

    __slots__ = ("R", "bodies", "sun", "sun_moon", "sun_unit", "t")

    def __init__(self) -> None:
        self.t = None


class _Sum:
    """The running sum of one spacecraft's acceleration (floats) and partials, which each term adds to
    in the force model's order (so the total is the same floats whatever the grouping of terms)."""

    __slots__ = ("Dv", "G", "ax", "ay", "az")

    def __init__(self, ax: float, ay: float, az: float, G: np.ndarray | None) -> None:
        self.ax, self.ay, self.az, self.G, self.Dv = ax, ay, az, G, None


class EarthGravity:
    """The Earth's gravity, central term included: a shipped field (``model``) to (degree, order),
    evaluated Earth-fixed and rotated back (a = R^T a_ef, G = R^T G_ef R), or a point mass below degree 2."""

    def __init__(self, degree: int, order: int, model: str = "jgm2") -> None:
        self.field = GravityField(degree, order, model=model) if degree >= 2 else None

    def terms(self, tt: _Time, r: np.ndarray, gradient: bool) -> tuple[np.ndarray, np.ndarray | None]:
        """Acceleration (N, 3) at EME2000 positions r (N, 3) and, with ``gradient``, da/dr (N, 3, 3)."""
        R = tt.R
        if self.field is not None:
            r_ef = r @ R.T
            if gradient:
                a_ef, G_ef = self.field.accel_and_gradient(r_ef)
                return a_ef @ R, R.T @ G_ef @ R
            return self.field.accel(r_ef) @ R, None
        rn2 = (r * r) @ _ONES3
        mu_r3 = MU_EARTH / (rn2 * np.sqrt(rn2))
        G = None
        if gradient:
            outer = r[..., :, None] * r[..., None, :]
            G = (3.0 * mu_r3 / rn2)[..., None, None] * outer - mu_r3[..., None, None] * _EYE3
        return -mu_r3[..., None] * r, G

    def one(self, tt: _Time, r: np.ndarray, x: float, y: float, z: float, rn2: float, jac: bool) -> _Sum:
        """One spacecraft at r (3,) = (x, y, z): the sum the other terms add to."""
        R = tt.R
        if self.field is not None:
            if jac:
                rows = self.field.accel_and_gradient_rows(R @ r) @ R  # [a_ef^T R; G_ef R]
                return _Sum(*rows[0].tolist(), R.T @ rows[1:])
            return _Sum(*(self.field.accel(R @ r) @ R).tolist(), None)
        mu_r3 = MU_EARTH / (rn2 * math.sqrt(rn2))
        G = (3.0 * mu_r3 / rn2) * np.outer(r, r) - mu_r3 * _EYE3 if jac else None
        return _Sum(-mu_r3 * x, -mu_r3 * y, -mu_r3 * z, G)


class ThirdBodies:
    """The Sun's and the Moon's point-mass perturbations (direct minus indirect term, ``third_body_terms``)."""

    def __init__(self, bodies: tuple[str, ...]) -> None:
        self.index = [THIRD_BODIES.index(b) for b in bodies]
        self.gm = np.array([_GM[b] for b in bodies])

    def add(self, tt: _Time, r, v, cd_am, cr_am, a, G, jac: bool):
        d = tt.sun_moon.reshape(2, 3)[self.index]
        a3, G3 = third_body_terms(r, d, self.gm, jac)
        return a + a3, G + G3 if jac else G, None

    def add_one(self, tt: _Time, r, v, x, y, z, rn2, cd_am, cr_am, s: _Sum, jac: bool) -> None:
        """``third_body_terms`` in floats, the gradient accumulated as its 6 distinct elements."""
        gxx = gxy = gxz = gyy = gyz = gzz = 0.0
        ax, ay, az = s.ax, s.ay, s.az
        for gm, dx, dy, dz, dd in tt.bodies:
            q = (rn2 - 2.0 * (x * dx + y * dy + z * dz)) / dd
            rho2 = dd * (1.0 + q)
            f = q * (3.0 + q * (3.0 + q)) / (1.0 + (1.0 + q) * math.sqrt(1.0 + q))
            w = gm / (rho2 * math.sqrt(rho2))
            ax -= w * (x + f * dx)
            ay -= w * (y + f * dy)
            az -= w * (z + f * dz)
            if jac:
                px, py, pz, k = dx - x, dy - y, dz - z, 3.0 * w / rho2
                gxx += k * px * px - w
                gxy += k * px * py
                gxz += k * px * pz
                gyy += k * py * py - w
                gyz += k * py * pz
                gzz += k * pz * pz - w
        s.ax, s.ay, s.az = ax, ay, az
        if jac and tt.bodies:
            s.G = s.G + np.array((gxx, gxy, gxz, gxy, gyy, gyz, gxz, gyz, gzz)).reshape(3, 3)


class Drag:
    """Atmospheric drag on the cannonball (below 3000 km altitude), density from ``atmosphere``.

    da/dv is exact; da/dr is the co-rotation term plus the density gradient along the local vertical,
    by a 10-m difference of the model (both heights in one density evaluation)."""

    def __init__(self, model: str) -> None:
        self.model = model

    def add(self, tt: _Time, r, v, cd_am, cr_am, a, G, jac: bool):
        if ((r * r) @ _ONES3).min() >= _DRAG_CEILING_RADIUS2:
            return a, G, None
        a_drag, Dr, Dv = self.terms(tt, r, v, cd_am, jac)
        return a + a_drag, G + Dr if jac else G, Dv

    def add_one(self, tt: _Time, r, v, x, y, z, rn2, cd_am, cr_am, s: _Sum, jac: bool) -> None:
        if rn2 < _DRAG_CEILING_RADIUS2:
            a_drag, Dr, Dv = self.terms(tt, r[None], v[None], cd_am, jac)
            dax, day, daz = a_drag[0].tolist()
            s.ax, s.ay, s.az = s.ax + dax, s.ay + day, s.az + daz
            if jac:
                s.G, s.Dv = s.G + Dr[0], Dv[0]

    def density(self, tt: _Time, r: np.ndarray) -> np.ndarray:
        """Atmospheric density (N,), kg/m^3, at EME2000 positions r (N, 3)."""
        h = atmosphere.altitude_m(r @ tt.R.T)
        if self.model == "exponential":
            return atmosphere.exponential_density(h)
        sm = tt.sun_moon
        sun = sm[:3] / math.sqrt(sm[:3] @ sm[:3])
        r_unit = r / np.sqrt((r * r).sum(axis=-1))[..., None]
        return atmosphere.harris_priester_density(h, r_unit, sun)

    def terms(self, tt: _Time, r, v, cd_am, jac):
        """Drag acceleration (N, 3) and, with jac, its partials da/dr, da/dv (N, 3, 3), else None."""
        wx, wy, wz = OMEGA_EARTH * tt.R[2]  # spin axis in EME2000 = third row of EME2000 -> ITRF
        W = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
        v_rel = v - r @ W.T  # v_rel = v - omega x r
        if not jac:
            return atmosphere.drag_accel(v_rel, self.density(tt, r), cd_am), None, None
        step, n = 10.0, len(r)
        r_unit = r / np.sqrt((r * r).sum(axis=-1))[..., None]
        rho_both = self.density(tt, np.concatenate([r, r + step * r_unit]))
        rho, drho = rho_both[:n], (rho_both[n:] - rho_both[:n]) / step
        a_drag = atmosphere.drag_accel(v_rel, rho, cd_am)
        speed = np.sqrt((v_rel * v_rel).sum(axis=-1))[..., None, None]
        outer = v_rel[..., :, None] * v_rel[..., None, :]
        k = (-0.5 * rho * np.asarray(cd_am))[..., None, None]
        Dv = k * (speed * _EYE3 + outer / np.where(speed > 0, speed, 1.0))
        ratio = np.divide(drho, rho, out=np.zeros_like(drho), where=rho > 0)  # (d rho / dr) / rho along r
        Dr = -Dv @ W + a_drag[..., :, None] * (ratio[..., None, None] * r_unit[..., None, :])
        return a_drag, Dr, Dv


class SolarRadiationPressure:
    """Solar radiation pressure on the cannonball, with the conical Earth shadow if ``shadow``.

    Its partials are left out: ~|a_srp| / |r - r_sun| ~ 1e-19 s^-2, ten orders below the gravity
    gradient at 25 Re."""

    def __init__(self, shadow: bool) -> None:
        self.shadow = shadow

    def add(self, tt: _Time, r, v, cd_am, cr_am, a, G, jac: bool):
        sun = tt.sun_moon[:3]
        nu = 1.0
        if self.shadow and _maybe_shadowed(r, (r * r) @ _ONES3, np.array(tt.sun_unit)):
            nu = srp.shadow_fraction(r, sun)
        return a + srp.srp_accel(r, sun, cr_am, nu), G, None

    def add_one(self, tt: _Time, r, v, x, y, z, rn2, cd_am, cr_am, s: _Sum, jac: bool) -> None:
        """``srp.srp_accel`` in floats."""
        sx, sy, sz = tt.sun
        s_hat = tt.sun_unit
        nu = 1.0
        if self.shadow and _near_shadow(x * s_hat[0] + y * s_hat[1] + z * s_hat[2], rn2):
            nu = float(srp.shadow_fraction(r, tt.sun_moon[:3]))
        fx, fy, fz = x - sx, y - sy, z - sz
        d2 = fx * fx + fy * fy + fz * fz
        scale = srp.P_D2 * cr_am * nu / (d2 * math.sqrt(d2))
        s.ax, s.ay, s.az = s.ax + scale * fx, s.ay + scale * fy, s.az + scale * fz


class ForceModel:
    """Total acceleration on spacecraft at (t, r, v) for one configuration and scenario epoch: the Earth's
    gravity plus, in this order, the configured terms (``ThirdBodies``, ``Drag``, ``SolarRadiationPressure``),
    each an object giving its acceleration and partials."""

    def __init__(
        self, config: ForceModelConfig, epoch: Epoch, chunk_s: float = 4 * 86400.0, earth_rotation=None
    ):
        """``earth_rotation``: optional object whose ``matrix(t)`` replaces the IAU 2006/2000A
        EME2000 -> ITRF rotation (e.g. a uniform spin, for conservation tests)."""
        from nodes.astro.frames import EarthRotation

        self.config, self.epoch = config, epoch
        self.gravity = EarthGravity(config.gravity_degree, config.gravity_order, config.gravity_model)
        self.terms: list = []
        if config.third_bodies:
            self.terms.append(ThirdBodies(config.third_bodies))
        if config.drag is not None:
            self.terms.append(Drag(config.drag))
        if config.srp:
            self.terms.append(SolarRadiationPressure(config.shadow))
        self._add_one = tuple(t.add_one for t in self.terms)

        def rotation_table(lo: float, hi: float) -> _Kept:
            return _shared_table(("rotation", epoch, lo, hi), lambda: EarthRotation(epoch, (lo, hi)).matrix)

        def ephemeris_table(lo: float, hi: float) -> _Kept:
            key = ("ephemeris", epoch, lo, hi, config.ephemeris)
            return _shared_table(key, lambda: SunMoonTable(epoch, lo, hi, config.ephemeris).at)

        build = (lambda lo, hi: earth_rotation.matrix) if earth_rotation else rotation_table
        self._rotation = _Chunks(build, chunk_s)
        needs_sun = config.srp or config.drag == "harris_priester" or "sun" in config.third_bodies
        needs_ephem = needs_sun or "moon" in config.third_bodies
        self._ephem = _Chunks(ephemeris_table, chunk_s) if needs_ephem else None
        self._tt = _Time()
        index = [THIRD_BODIES.index(b) for b in config.third_bodies]
        self._body_slots = [(_GM[b], 3 * i) for b, i in zip(config.third_bodies, index, strict=True)]

    # -- pieces ---------------------------------------------------------------------------------
    def sun_moon(self, t: float) -> np.ndarray:
        """(6,) geocentric Sun then Moon position at model time t, EME2000, m (from this model's ephemeris;
        a read-only array)."""
        return self._ephem.get(t)(t)

    def rotation(self, t: float) -> np.ndarray:
        """EME2000 -> Earth-fixed rotation matrix at model time t (read-only unless ``earth_rotation``)."""
        return self._rotation.get(t)(t)

    def _time_terms(self, t: float) -> _Time:
        tt = self._tt
        if t != tt.t:
            tt.R = self.rotation(t)
            tt.sun_moon = tt.sun = tt.sun_unit = None
            tt.bodies = []
            if self._ephem is not None:
                tt.sun_moon = sm = self.sun_moon(t)
                xyz = sm.tolist()
                sx, sy, sz = tt.sun = xyz[:3]
                inv = 1.0 / math.sqrt(sx * sx + sy * sy + sz * sz)
                tt.sun_unit = (sx * inv, sy * inv, sz * inv)
                for gm, j in self._body_slots:
                    dx, dy, dz = xyz[j : j + 3]
                    tt.bodies.append((gm, dx, dy, dz, dx * dx + dy * dy + dz * dz))
            tt.t = t
        return tt

    # -- public ---------------------------------------------------------------------------------
    def accel(self, t: float, r: np.ndarray, v: np.ndarray, cd_am, cr_am) -> np.ndarray:
        """Acceleration (N, 3), EME2000 m/s^2, excluding thrust.

        ``cd_am`` = C_D A_drag / m and ``cr_am`` = C_R A_srp / m, m^2/kg, scalars or (N,) arrays.
        """
        return self._accel(t, r, v, cd_am, cr_am, False)[0]

    def accel_and_jacobian(self, t: float, r: np.ndarray, v: np.ndarray, cd_am, cr_am):
        """Acceleration (N, 3) and its partials da/dr, da/dv (N, 3, 3): each term's (the gravity
        gradient, the third-body gradients, the drag partials; SRP's are left out)."""
        return self._accel(t, r, v, cd_am, cr_am, True)

    def _accel(self, t, r, v, cd_am, cr_am, jac):
        if r.shape == (1, 3) and np.size(cd_am) == 1 and np.size(cr_am) == 1:
            a, G, Dv = self.accel_and_jacobian_one(t, r[0], v[0], _as_float(cd_am), _as_float(cr_am), jac)
            if not jac:
                return a[None], None, None
            return a[None], G[None], np.zeros((1, 3, 3)) if Dv is None else Dv[None]
        tt = self._time_terms(t)
        a, G = self.gravity.terms(tt, r, jac)
        Dv = None
        for term in self.terms:
            a, G, term_Dv = term.add(tt, r, v, cd_am, cr_am, a, G, jac)
            Dv = term_Dv if term_Dv is not None else Dv
        if jac and Dv is None:
            Dv = np.zeros_like(G)
        return a, G, Dv

    def accel_and_jacobian_one(
        self, t: float, r: np.ndarray, v: np.ndarray, cd_am: float, cr_am: float, jac: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """One spacecraft: acceleration (3,), and with ``jac`` da/dr (3, 3) and da/dv (3, 3) or None
        where there is no drag (zero); without ``jac`` both None.

        The same terms as ``accel_and_jacobian`` (r, v (3,) EME2000 m, m/s; cd_am, cr_am m^2/kg) in
        Python-float arithmetic where numpy's per-call overhead would dominate at N = 1 (the onboard
        filter's RK4 stages); the gravity field and the rare drag and shadow terms stay numpy.
        """
        tt = self._time_terms(t)
        x, y, z = r.tolist()
        rn2 = x * x + y * y + z * z
        s = self.gravity.one(tt, r, x, y, z, rn2, jac)
        for add_one in self._add_one:
            add_one(tt, r, v, x, y, z, rn2, cd_am, cr_am, s, jac)
        return np.array((s.ax, s.ay, s.az)), s.G, s.Dv


def _maybe_shadowed(r: np.ndarray, rn2: np.ndarray, s_hat: np.ndarray) -> bool:
    """False when every spacecraft (positions r, squared radii rn2; Sun direction s_hat) is certainly in
    full sun (``_near_shadow`` false for all)."""
    x = r @ s_hat  # along the Sun direction
    if x.min() > _TERMINATOR_MARGIN:
        return False
    return bool(np.any(_near_shadow(x, rn2)))


def _near_shadow(x, rn2):
    """False where certainly in full sun: sunward of the terminator plane (64-km margin) or farther from
    the Earth-Sun axis than the penumbra cone (half-angle < 0.0048 rad, 10 % margin). x = r . s_hat
    (along the Sun direction) and rn2 = |r|^2: floats or (N,) arrays."""
    cone = EARTH_SHADOW_RADIUS * 1.01 - 0.0053 * x  # x < 0 behind the Earth: the cone widens
    return (x < _TERMINATOR_MARGIN) & (rn2 - x * x < cone * cone)


def _as_float(x) -> float:
    """A scalar or one-element array as a float."""
    return x if isinstance(x, float) else float(np.ravel(x)[0])


def area_to_mass(props: SpacecraftProperties, mass_kg: float | None = None) -> tuple[float, float]:
    """(C_D A_drag / m, C_R A_srp / m) in m^2/kg, at the given mass (default: the properties' mass)."""
    m = props.mass_kg if mass_kg is None else mass_kg
    return props.cd * props.drag_area_m2 / m, props.cr * props.srp_area_m2 / m
