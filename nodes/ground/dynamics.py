"""The ground orbit-determination dynamics (seed 001 Table A-1, configurable) and its partials with
respect to the dynamic consider/solve-for parameters, all built on ``nodes.astro``.

The state transition matrix is the astro RK4 variational step. The parameter partials da/dp are exact
for the parameters that enter linearly -- the GMs, C_R, C_D and the gravity-field error POTERROR, a
scale on the difference of two published fields (``error_model`` - ``gravity_model``), whose partial is
that difference's acceleration -- and analytic for the Sun/Moon position errors
(d a_3body / d r_body = G(0, d) - G(r, d), G the third-body gradient). They are evaluated for a whole
trajectory at once (``accel_partials``). A planned burn enters the reference trajectory as a
constant-thrust acceleration (EME2000 direction fixed from the VNB frame at each step), spread over
each step in proportion to its overlap, so its total delta-v is exact.

Which parameters exist follows the configuration: no drag, no USERDRAG; no SRP, no SOLRAD; no Moon, no
LUNAR-*; no error field, no POTERROR.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields

import numpy as np
from scipy.integrate import solve_ivp

from nodes.astro import srp
from nodes.astro.constants import GM_MOON, GM_SUN, MU_EARTH, RE
from nodes.astro.ephemeris import sun_moon_positions
from nodes.astro.forces import ForceModel, ForceModelConfig
from nodes.astro.frames import EarthRotation
from nodes.astro.gravity import GravityField, load_coefficients
from nodes.astro.maneuvers import FiniteBurn
from nodes.astro.propagators import OnboardDynamics
from nodes.astro.spacecraft import SpacecraftProperties
from nodes.astro.time import Epoch

_GM = {"sun": GM_SUN, "moon": GM_MOON}
_BODY_TAG = {"sun": "SOLAR", "moon": "LUNAR"}


@dataclass(frozen=True)
class DynamicsConfig:
    """Reference dynamics of the covariance analysis; the defaults are seed 001 Table A-1: JGM-2 30x30,
    Sun and Moon point masses (DE421), Harris-Priester drag with C_D 2.2, spherical SRP with C_R 1.4,
    3.3 m^2, 1140 kg. The gravity-field error is JGM-3 - JGM-2 to degree 30 (``nodes.ground.errors``).

    The seed's Harris-Priester uses a solar flux of 125; navloop's table (``nodes.astro.atmosphere``)
    is the mean-activity one of Montenbruck & Gill. C_D is solved for or considered at 30 %, which
    covers a density-level difference of that order."""

    gravity_model: str = "jgm2"
    gravity_degree: int = 30
    gravity_order: int = 30
    third_bodies: tuple[str, ...] = ("sun", "moon")
    ephemeris: str = "de421"
    drag: str | None = "harris_priester"
    cd: float = 2.2
    drag_area_m2: float = 3.3
    srp: bool = True
    cr: float = 1.4
    srp_area_m2: float = 3.3
    shadow: bool = True
    mass_kg: float = 1140.0
    error_model: str | None = "jgm3"  # POTERROR direction: error_model - gravity_model; None: no POTERROR
    error_degree: int = 30

    def force_config(self) -> ForceModelConfig:
        return ForceModelConfig(
            self.gravity_degree, self.gravity_order, self.third_bodies, self.ephemeris,
            self.drag, self.srp, self.shadow, self.gravity_model,
        )  # fmt: skip

    def properties(self) -> SpacecraftProperties:
        return SpacecraftProperties(self.mass_kg, self.cd, self.drag_area_m2, self.cr, self.srp_area_m2)

    def parameter_names(self) -> list[str]:
        """The dynamic parameters this configuration has, in the order of ``accel_partials``' columns."""
        names = ["EARTH-GM"]
        for body in self.third_bodies:
            tag = _BODY_TAG[body]
            names += [f"{tag}-GM", f"{tag}-X", f"{tag}-Y", f"{tag}-Z"]
        if self.error_model is not None:
            names.append("POTERROR")
        if self.srp:
            names.append("SOLRAD")
        if self.drag is not None:
            names.append("USERDRAG")
        return names


DYNAMICS_FIELDS = tuple(f.name for f in fields(DynamicsConfig))


def error_field(cfg: DynamicsConfig) -> GravityField:
    """The gravity-field error direction: (error_model - gravity_model) coefficients to
    ``error_degree``, without central term."""
    n = cfg.error_degree
    hi, lo = (
        load_coefficients(degree=n, model=cfg.error_model),
        load_coefficients(degree=n, model=cfg.gravity_model),
    )
    dc, ds = hi.c - lo.c, hi.s - lo.s
    dc[0, 0] = 0.0
    return GravityField.from_coefficients(lo.mu, lo.radius, dc, ds)


@dataclass
class GroundDynamics:
    config: DynamicsConfig
    epoch: Epoch
    burn: FiniteBurn | None = None
    names: list[str] = field(init=False)

    def __post_init__(self) -> None:
        cfg = self.config
        self.names = cfg.parameter_names()
        self.props = cfg.properties()
        self.force = ForceModel(cfg.force_config(), self.epoch)
        self.onboard = OnboardDynamics(self.force, self.props, self.epoch)
        fc = cfg.force_config()
        self._field = (
            GravityField(fc.gravity_degree, fc.gravity_order, model=fc.gravity_model)
            if fc.gravity_degree >= 2
            else None
        )
        self._error = error_field(cfg) if cfg.error_model is not None else None
        # drag alone over a point mass: the drag acceleration is the difference with C_D A/m = 0
        self._drag = ForceModel(
            fc.with_(gravity_degree=0, gravity_order=0, third_bodies=(), srp=False), self.epoch
        )
        self._cd_am = self.props.cd * self.props.drag_area_m2 / self.props.mass_kg
        self._cr_am = self.props.cr * self.props.srp_area_m2 / self.props.mass_kg

    def _thrust(self, t: float, x: np.ndarray, h: float) -> np.ndarray | None:
        b = self.burn
        if b is None:
            return None
        overlap = min(t + h, b.end_s) - max(t, b.start_s)
        if overlap <= 0.0:
            return None
        u = b.unit_vector_eme2000(x[:3], x[3:])
        return (overlap / h) * b.thrust_n / self.props.mass_kg * u

    def step(self, t: float, x: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
        """One RK4 step of state and STM (the burn, if any, as a step-averaged acceleration)."""
        return self.onboard.rk4_step(t, x, h, self._thrust(t, x, h))

    def apogee_times(self, x0: np.ndarray, count: int, period_guess_s: float) -> list[float]:
        """Times (s from the epoch) of the first ``count`` apogees of the orbit from x0 at t = 0 under
        these dynamics, without the burn: DOP853 (scipy), apogee where r.v turns negative. With a
        185-km perigee the osculating period at perigee is ~1 % off the actual one, so the maneuver
        timing is taken from here, not from Kepler."""

        def rhs(t, x):
            a = self.force.accel(t, x[None, :3], x[None, 3:], self._cd_am, self._cr_am)[0]
            return np.concatenate([x[3:], a])

        def radial_rate(t, x):
            return x[:3] @ x[3:]

        radial_rate.direction = -1.0
        t_end = (count + 0.5) * period_guess_s * 1.1
        sol = solve_ivp(rhs, (0.0, t_end), x0, method="DOP853", rtol=1e-10, atol=1e-3, events=radial_rate)
        found = [float(t) for t in sol.t_events[0] if t > 0.0]
        if len(found) < count:
            raise ValueError(f"apogee {count} not reached within {t_end / 3600:.1f} h (orbit decays?)")
        return found[:count]

    def accel_partials(self, t: np.ndarray, x: np.ndarray) -> np.ndarray:
        """da/dp (N, 3, len(names)) at times t (N,) and states x (N, 6), EME2000; parameters in the
        units of ``nodes.ground.errors`` (fractions; metres for body positions)."""
        t, x = np.asarray(t, float), np.asarray(x, float)
        r, v = x[:, :3], x[:, 3:]
        rot = EarthRotation(self.epoch, (float(t.min()), float(t.max()) + 1.0)).matrix(t)  # EME2000 -> ITRF
        r_ef = np.einsum("nij,nj->ni", rot, r)

        def inertial(a_ef: np.ndarray) -> np.ndarray:
            return np.einsum("nji,nj->ni", rot, a_ef)

        if self._field is None:
            a_earth = -MU_EARTH * r / np.linalg.norm(r, axis=1, keepdims=True) ** 3
        else:
            a_earth = inertial(self._field.accel(r_ef))
        cols = {"EARTH-GM": a_earth}
        if self._error is not None:
            cols["POTERROR"] = inertial(self._error.accel(r_ef))
        sun = moon = None
        if self.config.third_bodies or self.config.srp:
            sun, moon = sun_moon_positions(self.epoch, t, self.config.ephemeris)
        for body, d in (("sun", sun), ("moon", moon)):
            if body in self.config.third_bodies:
                tag, gm = _BODY_TAG[body], _GM[body]
                cols[f"{tag}-GM"] = tidal_accel(r, d, gm)
                d_body = tidal_gradient(np.zeros_like(r), d, gm) - tidal_gradient(r, d, gm)
                for i, axis in enumerate("XYZ"):
                    cols[f"{tag}-{axis}"] = d_body[:, :, i]
        if self.config.srp:
            cols["SOLRAD"] = self._srp(r, sun)
        if self.config.drag is not None:
            cols["USERDRAG"] = self._drag_accel(t, r, v)
        return np.stack([cols[n] for n in self.names], axis=2)

    def _srp(self, r: np.ndarray, sun: np.ndarray) -> np.ndarray:
        from_sun = r - sun
        d = np.linalg.norm(from_sun, axis=1)
        nu = np.ones(len(r))
        if self.config.shadow:
            behind = np.flatnonzero(np.sum(r * sun, axis=1) < 0.0)  # night side of the terminator plane
            for i in behind:
                nu[i] = float(srp.shadow_fraction(r[i], sun[i]))
        return (srp.P_D2 * self._cr_am * nu / d**3)[:, None] * from_sun

    def _drag_accel(self, t: np.ndarray, r: np.ndarray, v: np.ndarray) -> np.ndarray:
        out = np.zeros_like(r)
        for i in np.flatnonzero(np.linalg.norm(r, axis=1) < DRAG_CEILING_RADIUS):
            ri, vi = r[i : i + 1], v[i : i + 1]
            out[i] = (
                self._drag.accel(t[i], ri, vi, self._cd_am, 0.0) - self._drag.accel(t[i], ri, vi, 0.0, 0.0)
            )[0]
        return out


DRAG_CEILING_RADIUS = RE + 3.0e6  # m; above, both density models give < 1e-18 kg/m^3 (as nodes.astro.forces)


def tidal_accel(r: np.ndarray, d: np.ndarray, gm: float) -> np.ndarray:
    """Third-body (tidal) acceleration (N, 3) on positions r (N, 3) from a body at d (N, 3), one body
    position per row (Battin's F(q) form, no cancellation for |r| << |d|)."""
    dd = np.sum(d * d, axis=1)
    q = (np.sum(r * r, axis=1) - 2.0 * np.sum(r * d, axis=1)) / dd
    rho2 = dd * (1.0 + q)
    f = q * (3.0 + q * (3.0 + q)) / (1.0 + (1.0 + q) * np.sqrt(1.0 + q))
    w = gm / (rho2 * np.sqrt(rho2))
    return -w[:, None] * (r + f[:, None] * d)


def tidal_gradient(r: np.ndarray, d: np.ndarray, gm: float) -> np.ndarray:
    """d(tidal_accel)/dr (N, 3, 3) = gm/|rho|^3 (3 rho rho^T/|rho|^2 - I), rho = d - r."""
    rho = d - r
    rho2 = np.sum(rho * rho, axis=1)
    w = gm / (rho2 * np.sqrt(rho2))
    return (3.0 * w / rho2)[:, None, None] * rho[:, :, None] * rho[:, None, :] - w[:, None, None] * np.eye(3)
