"""Force models: the sum of the accelerations on a spacecraft, EME2000, and its Jacobian.

``ForceModelConfig`` says what is modelled; ``truth_default()`` and ``onboard_default()`` are the two
columns of seed 000, Table 1. ``ForceModel`` evaluates it for several spacecraft at once: positions and
velocities (N, 3), EME2000, m and m/s, at model time t (GPS seconds since the scenario epoch).

Time-dependent quantities (Earth orientation, Sun and Moon) are tabulated over chunks of the timeline
on first use and interpolated, so one evaluation costs a few array operations; their values at the
last time are kept (an RK4 step has three distinct stage times). One spacecraft (N = 1: the onboard
filter, a single truth spacecraft) takes ``accel_and_jacobian_one``, the same sums in Python floats
around the gravity field, because numpy's per-call overhead dominates at that size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from nodes.astro import atmosphere, srp
from nodes.astro.constants import EARTH_SHADOW_RADIUS, GM_MOON, GM_SUN, MU_EARTH, OMEGA_EARTH
from nodes.astro.ephemeris import SOURCES, SunMoonTable, third_body_terms
from nodes.astro.gravity import FIELDS, SHIPPED_DEGREE, GravityField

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
        if not (isinstance(self.gravity_degree, int) and 0 <= self.gravity_degree <= SHIPPED_DEGREE):
            raise ValueError(
                f"ForceModelConfig: gravity_degree must be an integer 0..{SHIPPED_DEGREE} (the shipped "
                f"fields), got {self.gravity_degree!r}"
            )
        if self.gravity_model not in FIELDS:
            raise ValueError(
                f"ForceModelConfig: gravity_model must be one of {tuple(FIELDS)}, got {self.gravity_model!r}"
            )
        if not (isinstance(self.gravity_order, int) and 0 <= self.gravity_order <= self.gravity_degree):
            raise ValueError(
                f"ForceModelConfig: gravity_order must be an integer 0..gravity_degree, got {self.gravity_order!r}"
            )
        object.__setattr__(self, "third_bodies", tuple(self.third_bodies))
        for body in self.third_bodies:
            if body not in THIRD_BODIES:
                raise ValueError(
                    f"ForceModelConfig: third_bodies entries must be in {THIRD_BODIES}, got {body!r}"
                )
        if self.ephemeris not in SOURCES:
            raise ValueError(f"ForceModelConfig: ephemeris must be one of {SOURCES}, got {self.ephemeris!r}")
        if self.drag is not None and self.drag not in atmosphere.DRAG_MODELS:
            raise ValueError(
                f"ForceModelConfig: drag must be None or one of {atmosphere.DRAG_MODELS}, got {self.drag!r}"
            )

    def with_(self, **changes) -> ForceModelConfig:
        """A copy with some fields changed."""
        return replace(self, **changes)


def truth_default() -> ForceModelConfig:
    """Seed 000 Table 1, truth: JGM-2 21x21, Sun + Moon (JPL ephemeris), exponential drag, SRP + shadow."""
    return ForceModelConfig(21, 21, ("sun", "moon"), "de421", "exponential", True, True)


def onboard_default() -> ForceModelConfig:
    """Seed 000 Table 1, GEONS: JGM-2 8x8, analytical Sun + Moon, Harris-Priester drag, SRP + shadow."""
    return ForceModelConfig(8, 8, ("sun", "moon"), "analytic", "harris_priester", True, True)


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


class ForceModel:
    """Total acceleration on spacecraft at (t, r, v) for one configuration and scenario epoch."""

    def __init__(
        self, config: ForceModelConfig, epoch: Epoch, chunk_s: float = 4 * 86400.0, earth_rotation=None
    ):
        """``earth_rotation``: optional object whose ``matrix(t)`` replaces the IAU 2006/2000A
        EME2000 -> ITRF rotation (e.g. a uniform spin, for conservation tests)."""
        from nodes.astro.frames import EarthRotation

        self.config, self.epoch = config, epoch
        self._field = None
        if config.gravity_degree >= 2:
            self._field = GravityField(
                config.gravity_degree, config.gravity_order, model=config.gravity_model
            )
        build = (
            (lambda lo, hi: earth_rotation)
            if earth_rotation
            else (lambda lo, hi: EarthRotation(epoch, (lo, hi)))
        )
        self._rotation = _Chunks(build, chunk_s)
        needs_sun = config.srp or config.drag == "harris_priester" or "sun" in config.third_bodies
        needs_ephem = needs_sun or "moon" in config.third_bodies
        self._ephem = (
            _Chunks(lambda lo, hi: SunMoonTable(epoch, lo, hi, config.ephemeris), chunk_s)
            if needs_ephem
            else None
        )
        self._last_t, self._last = None, None
        self._bodies = config.third_bodies
        self._body_index = [THIRD_BODIES.index(b) for b in self._bodies]
        self._body_gm = np.array([_GM[b] for b in self._bodies])
        self._body_slots = [(_GM[b], 3 * i) for b, i in zip(self._bodies, self._body_index, strict=True)]

    # -- pieces ---------------------------------------------------------------------------------
    def sun_moon(self, t: float) -> np.ndarray:
        """(6,) geocentric Sun then Moon position at model time t, EME2000, m (from this model's ephemeris)."""
        return self._ephem.get(t).at(t)

    def rotation(self, t: float) -> np.ndarray:
        """EME2000 -> Earth-fixed rotation matrix at model time t."""
        return self._rotation.get(t).matrix(t)

    def _gravity(self, R: np.ndarray, r: np.ndarray, gradient: bool):
        """Earth gravity (central term included) and optionally its gradient, EME2000."""
        if self._field is not None:  # evaluated Earth-fixed, rotated back: a = R^T a_ef, G = R^T G_ef R
            r_ef = r @ R.T
            if gradient:
                a_ef, G_ef = self._field.accel_and_gradient(r_ef)
                return a_ef @ R, R.T @ G_ef @ R
            return self._field.accel(r_ef) @ R, None
        rn2 = (r * r) @ _ONES3
        mu_r3 = MU_EARTH / (rn2 * np.sqrt(rn2))
        G = None
        if gradient:
            outer = r[..., :, None] * r[..., None, :]
            G = (3.0 * mu_r3 / rn2)[..., None, None] * outer - mu_r3[..., None, None] * _EYE3
        return -mu_r3[..., None] * r, G

    def _density(self, R, r, sm):
        """Atmospheric density (N,), kg/m^3, at EME2000 positions r (N, 3)."""
        h = atmosphere.altitude_m(r @ R.T)
        if self.config.drag == "exponential":
            return atmosphere.exponential_density(h)
        sun = sm[:3] / math.sqrt(sm[:3] @ sm[:3])
        r_unit = r / np.sqrt((r * r).sum(axis=-1))[..., None]
        return atmosphere.harris_priester_density(h, r_unit, sun)

    # -- public ---------------------------------------------------------------------------------
    def accel(self, t: float, r: np.ndarray, v: np.ndarray, cd_am, cr_am) -> np.ndarray:
        """Acceleration (N, 3), EME2000 m/s^2, excluding thrust.

        ``cd_am`` = C_D A_drag / m and ``cr_am`` = C_R A_srp / m, m^2/kg, scalars or (N,) arrays.
        """
        return self._accel(t, r, v, cd_am, cr_am, False)[0]

    def accel_and_jacobian(self, t: float, r: np.ndarray, v: np.ndarray, cd_am, cr_am):
        """Acceleration (N, 3) and its partials da/dr, da/dv (N, 3, 3).

        da/dr: gravity gradient (central + harmonics) + third-body gradients + the drag position partial
        (density gradient along the local vertical by a 10-m difference of the model, plus the
        co-rotation term). da/dv: the drag velocity partial (exact). SRP partials are left out: they
        are ~|a_srp| / |r - r_sun| ~ 1e-19 s^-2, ten orders below the gravity gradient at 25 Re.
        """
        return self._accel(t, r, v, cd_am, cr_am, True)

    def _time_terms(self, t: float):
        """At t: (R (3, 3), Sun+Moon (6,), then as floats the Sun position (sx, sy, sz), its unit
        vector (ux, uy, uz) and the third bodies [(gm, dx, dy, dz, |d|^2), ...]); kept for the last t
        (RK4's two midpoint stages share it, and a step's first stage the previous step's last)."""
        if t != self._last_t:
            R = self.rotation(t)
            if self._ephem is None:
                self._last = (R, None, None, None, [])
            else:
                sm = self.sun_moon(t)
                xyz = sm.tolist()
                sx, sy, sz = sun = xyz[:3]
                inv = 1.0 / math.sqrt(sx * sx + sy * sy + sz * sz)
                bodies = []
                for gm, j in self._body_slots:
                    dx, dy, dz = xyz[j : j + 3]
                    bodies.append((gm, dx, dy, dz, dx * dx + dy * dy + dz * dz))
                self._last = (R, sm, sun, (sx * inv, sy * inv, sz * inv), bodies)
            self._last_t = t
        return self._last

    def _accel(self, t, r, v, cd_am, cr_am, jac):
        if r.shape == (1, 3) and np.size(cd_am) == 1 and np.size(cr_am) == 1:
            a, G, Dv = self.accel_and_jacobian_one(t, r[0], v[0], _as_float(cd_am), _as_float(cr_am), jac)
            if not jac:
                return a[None], None, None
            return a[None], G[None], np.zeros((1, 3, 3)) if Dv is None else Dv[None]
        cfg = self.config
        R, sm, _, s_hat, _ = self._time_terms(t)
        d = None if sm is None else sm.reshape(2, 3)[self._body_index]
        a, G = self._gravity(R, r, jac)
        if self._bodies:
            a3, G3 = third_body_terms(r, d, self._body_gm, jac)
            a = a + a3
            if jac:
                G = G + G3
        Dv = None
        rn2 = (r * r) @ _ONES3
        if cfg.drag is not None and rn2.min() < _DRAG_CEILING_RADIUS2:
            a_drag, Dr, Dv = self._drag(R, r, v, sm, cd_am, jac)
            a = a + a_drag
            if jac:
                G = G + Dr
        if cfg.srp:
            sun = sm[:3]
            nu = 1.0
            if cfg.shadow and _maybe_shadowed(r, rn2, np.array(s_hat)):
                nu = srp.shadow_fraction(r, sun)
            a = a + srp.srp_accel(r, sun, cr_am, nu)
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
        cfg = self.config
        R, sm, sun, s_hat, bodies = self._time_terms(t)
        x, y, z = r.tolist()
        rn2 = x * x + y * y + z * z
        G = Dv = None
        if self._field is not None:  # evaluated Earth-fixed, rotated back: a = R^T a_ef, G = R^T G_ef R
            if jac:
                rows = self._field.accel_and_gradient_rows(R @ r) @ R  # [a_ef^T R; G_ef R]
                G = R.T @ rows[1:]
                ax, ay, az = rows[0].tolist()
            else:
                ax, ay, az = (self._field.accel(R @ r) @ R).tolist()
        else:
            mu_r3 = MU_EARTH / (rn2 * math.sqrt(rn2))
            ax, ay, az = -mu_r3 * x, -mu_r3 * y, -mu_r3 * z
            if jac:
                G = (3.0 * mu_r3 / rn2) * np.outer(r, r) - mu_r3 * _EYE3
        # third bodies (``third_body_terms`` in floats), gradient accumulated as its 6 distinct elements
        gxx = gxy = gxz = gyy = gyz = gzz = 0.0
        for gm, dx, dy, dz, dd in bodies:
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
        if jac and bodies:
            G = G + np.array((gxx, gxy, gxz, gxy, gyy, gyz, gxz, gyz, gzz)).reshape(3, 3)
        if cfg.drag is not None and rn2 < _DRAG_CEILING_RADIUS2:
            a_drag, Dr, Dv = self._drag(R, r[None], v[None], sm, cd_am, jac)
            dax, day, daz = a_drag[0].tolist()
            ax, ay, az = ax + dax, ay + day, az + daz
            if jac:
                G, Dv = G + Dr[0], Dv[0]
        if cfg.srp:  # ``srp.srp_accel`` in floats
            sx, sy, sz = sun
            nu = 1.0
            if cfg.shadow and _near_shadow(x * s_hat[0] + y * s_hat[1] + z * s_hat[2], rn2):
                nu = float(srp.shadow_fraction(r, sm[:3]))
            fx, fy, fz = x - sx, y - sy, z - sz
            d2 = fx * fx + fy * fy + fz * fz
            scale = srp.P_D2 * cr_am * nu / (d2 * math.sqrt(d2))
            ax, ay, az = ax + scale * fx, ay + scale * fy, az + scale * fz
        return np.array((ax, ay, az)), G, Dv

    def _drag(self, R, r, v, sm, cd_am, jac):
        """Drag acceleration (N, 3) and, with jac, its partials da/dr, da/dv (N, 3, 3), else None.

        da/dv is exact; da/dr is the co-rotation term plus the density gradient along the local
        vertical, by a 10-m difference of the model (both heights in one density evaluation).
        """
        wx, wy, wz = OMEGA_EARTH * R[2]  # spin axis in EME2000 = third row of EME2000 -> ITRF
        W = np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])
        v_rel = v - r @ W.T  # v_rel = v - omega x r
        if not jac:
            return atmosphere.drag_accel(v_rel, self._density(R, r, sm), cd_am), None, None
        step, n = 10.0, len(r)
        r_unit = r / np.sqrt((r * r).sum(axis=-1))[..., None]
        rho_both = self._density(R, np.concatenate([r, r + step * r_unit]), sm)
        rho, drho = rho_both[:n], (rho_both[n:] - rho_both[:n]) / step
        a_drag = atmosphere.drag_accel(v_rel, rho, cd_am)
        speed = np.sqrt((v_rel * v_rel).sum(axis=-1))[..., None, None]
        outer = v_rel[..., :, None] * v_rel[..., None, :]
        k = (-0.5 * rho * np.asarray(cd_am))[..., None, None]
        Dv = k * (speed * _EYE3 + outer / np.where(speed > 0, speed, 1.0))
        ratio = np.divide(drho, rho, out=np.zeros_like(drho), where=rho > 0)  # (d rho / dr) / rho along r
        Dr = -Dv @ W + a_drag[..., :, None] * (ratio[..., None, None] * r_unit[..., None, :])
        return a_drag, Dr, Dv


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
