"""Two-way range and two-way Doppler (range-rate) for DSN stations and for TDRSS relays, with light
time, and the partials a batch least-squares lincov needs; the troposphere/ionosphere delays whose scale
errors are consider parameters (seed 001, Tables A-2 and A-3).

Conventions: EME2000, SI, times tagged at reception. A two-way "range" is half the round-trip light
path, a "range-rate" its derivative with respect to the receive time. The path is solved backwards from
the receiver for every leg's light time: DSN station (receive) <- spacecraft <- station (transmit), and
for SN terminal <- relay <- user <- relay <- terminal. Earth-fixed points (stations, terminals and the
geostationary relays) are rotated back about the Earth's axis; the spacecraft is carried back from the
receive time by its state and point-mass acceleration (error < 1 mm for the <= 0.5-s light times here).
The range-rate is the exact derivative of that light path (each node's time derivative follows from
the one after it). One-way Doppler (the seed's Table 1 scenarios 1-5) is the downlink path alone plus
the spacecraft clock's drift terms.

Partials are those of the path with respect to the spacecraft state at the bounce time (the v/c terms
of the light-time equations, ~1e-5 relative, are left out), mapped to the state at the receive time by
the transition over the light time, Phi(t_b, t_r) = I - tau A (A: velocity and point-mass gravity
gradient; the O(tau^2) rest is < 1e-9 relative), so that the lincov maps them with Phi(t_r, t_epoch).

Media models (illustrative magnitudes; seed 001 gives only their 3-sigma scale uncertainties, 45 % and
100 %): troposphere 2.3 m zenith delay with the Black & Eisner (1984) mapping 1.001/sqrt(0.002001 +
sin^2 E); ionosphere a Chapman layer (NmF2 1e12 m^-3 at 350 km, scale height 60 km: ~25 TECU vertical)
plus an exponential plasmasphere (1e10 m^-3 at 1000 km, 1500 km scale height), integrated along the
straight ray, with a group delay 40.3 TEC/f^2 on range and the opposite-signed phase advance rate on
Doppler; both evaluated on the receive-time geometry. S-band: DSN 2.1/2.3 GHz up/down, TDRSS SSA
2.1064/2.2875 GHz forward/return.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nodes.astro.constants import C_LIGHT, MU_EARTH, OMEGA_EARTH, RE
from nodes.ground.stations import STATIONS
from nodes.ground.visibility import TrackerGeometry, elevation_deg

FREQ_HZ = {"dsn": (2.1e9, 2.3e9), "sn": (2.1064e9, 2.2875e9)}
TROPO_ZENITH_M = 2.3
IONO_K = 40.3  # m^3/s^2 per electron/m^2: group delay = IONO_K * TEC / f^2


def tropo_delay(elev_deg: np.ndarray) -> np.ndarray:
    """Tropospheric path delay (m) at elevation ``elev_deg`` (Black & Eisner mapping)."""
    s = np.sin(np.radians(elev_deg))
    return TROPO_ZENITH_M * 1.001 / np.sqrt(0.002001 + s * s)


def electron_density(h: np.ndarray) -> np.ndarray:
    """Electron density (m^-3) at height h (m): Chapman F2 layer + plasmasphere."""
    z = (h - 350e3) / 60e3
    chapman = 1e12 * np.exp(0.5 * (1.0 - z - np.exp(-np.clip(z, -50.0, None))))
    return chapman + 1e10 * np.exp(-(h - 1000e3) / 1500e3)


def slant_tec(r_a: np.ndarray, r_b: np.ndarray, n: int = 120) -> np.ndarray:
    """Total electron content (el/m^2) along straight segments r_a -> r_b (N, 3), above the surface.

    Each side of the point of closest approach to the Earth is integrated on nodes spaced
    geometrically in distance (1 m ... full length), which resolves a 60-km layer on a 1e8-m path."""
    d = r_b - r_a
    length = np.linalg.norm(d, axis=-1)
    u = d / length[:, None]
    s_min = np.clip(-np.sum(r_a * u, axis=-1), 0.0, length)
    total = np.zeros(len(r_a))
    for side_len, sign in ((s_min, -1.0), (length - s_min, 1.0)):
        dist = np.concatenate(
            [np.zeros((len(r_a), 1)), np.geomspace(1.0, np.maximum(side_len, 2.0), n - 1, axis=-1)], axis=-1
        )
        pts = (r_a + s_min[:, None] * u)[:, None, :] + sign * dist[..., None] * u[:, None, :]
        h = np.linalg.norm(pts, axis=-1) - RE
        dens = np.where(h > 0.0, electron_density(np.maximum(h, 0.0)), 0.0)
        total += np.trapezoid(dens, dist, axis=-1)
    return total


def iono_delay(r_a: np.ndarray, r_b: np.ndarray, kind: str) -> np.ndarray:
    """Two-way ionospheric group delay (m) on the segment, averaged over up- and downlink."""
    fu, fd = FREQ_HZ[kind]
    return 0.5 * IONO_K * slant_tec(r_a, r_b) * (1.0 / fu**2 + 1.0 / fd**2)


@dataclass
class Measurements:
    """Stacked measurements: grid index of the receive time, measured value (range m, range-rate m/s,
    for checks and simulation), partials w.r.t. the spacecraft state at the receive time (m, 6),
    partials w.r.t. named measurement consider parameters, noise and weight 1-sigma (NaN until
    ``weighted`` sets them)."""

    k: np.ndarray
    kind: np.ndarray  # "range" | "rate" | "rate1"
    value: np.ndarray
    hx: np.ndarray
    hc: dict[str, np.ndarray]  # name -> (m,) column
    sigma_noise: np.ndarray
    sigma_weight: np.ndarray

    @property
    def m(self) -> int:
        return len(self.k)


def stack(blocks: list[Measurements]) -> Measurements:
    """One Measurements from several (missing consider columns are zero)."""
    if not blocks:
        z = np.zeros(0)
        return Measurements(np.zeros(0, int), np.zeros(0, "<U5"), z, np.zeros((0, 6)), {}, z, z)
    names = sorted({n for b in blocks for n in b.hc})
    hc = {n: np.concatenate([b.hc.get(n, np.zeros(b.m)) for b in blocks]) for n in names}
    cat = np.concatenate
    return Measurements(
        cat([b.k for b in blocks]),
        cat([b.kind for b in blocks]),
        cat([b.value for b in blocks]),
        cat([b.hx for b in blocks]),
        hc,
        cat([b.sigma_noise for b in blocks]),
        cat([b.sigma_weight for b in blocks]),
    )


def weighted(meas: Measurements, noise: dict[str, float], weight: dict[str, float]) -> Measurements:
    """A copy with the noise and weight 1-sigma of each measurement type (dicts keyed by kind)."""
    sn = np.array([noise[k] for k in meas.kind], float)
    sw = np.array([weight[k] for k in meas.kind], float)
    return Measurements(meas.k, meas.kind, meas.value, meas.hx, meas.hc, sn, sw)


def leg(r: np.ndarray, v: np.ndarray, p: np.ndarray, q: np.ndarray):
    """One straight leg from a point at p (velocity q) to r (velocity v), all (N, 3):
    unit line of sight u, range, range-rate and d(range-rate)/dr."""
    d = r - p
    rho = np.linalg.norm(d, axis=-1)
    u = d / rho[:, None]
    dv = v - q
    rate = np.sum(u * dv, axis=-1)
    return u, rho, rate, (dv - rate[:, None] * u) / rho[:, None]


@dataclass
class Node:
    """A participant of a light path: position and velocity (m, 3) at the receive times, and either
    ``omega`` (m, 3), the Earth's rotation vector, for an Earth-fixed point, or ``accel`` (m, 3), the
    acceleration of a moving one (the spacecraft)."""

    p: np.ndarray
    q: np.ndarray
    omega: np.ndarray | None = None
    accel: np.ndarray | None = None

    def earlier(self, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity ``tau`` (m,) s before the receive times."""
        if self.omega is not None:  # rotate back about the Earth's axis by |omega| tau (Rodrigues)
            w = np.linalg.norm(self.omega, axis=-1)
            axis = self.omega / w[:, None]
            c, s = np.cos(w * tau)[:, None], -np.sin(w * tau)[:, None]
            p = (
                self.p * c
                + np.cross(axis, self.p) * s
                + axis * (np.sum(axis * self.p, -1)[:, None] * (1 - c))
            )
            return p, np.cross(self.omega, p)
        t = tau[:, None]
        return self.p - t * self.q + 0.5 * t * t * self.accel, self.q - t * self.accel


@dataclass
class LightPath:
    """A light path solved backwards from its receiver: node positions/velocities at their own times
    (lists of (m, 3)), the light time from each node to the reception (m,), and the path's range and
    range-rate with respect to the receive time (m,)."""

    p: list[np.ndarray]
    q: list[np.ndarray]
    tau: list[np.ndarray]
    length: np.ndarray
    rate: np.ndarray


def light_path(nodes: list[Node], light_time: bool = True) -> LightPath:
    """Solve the light times of ``nodes`` (receiver first, transmitter last). Range = sum of the leg
    lengths, range-rate = its derivative w.r.t. the receive time: with t_j the time at node j,
    dt_(j+1)/dt_j = (1 - u_j.v_j/c)/(1 - u_j.v_(j+1)/c) (u_j from node j+1 to j), rate = c (1 - dt_K/dt_0).
    Without ``light_time`` every node is taken at the receive time (instantaneous geometry)."""
    m = len(nodes[0].p)
    p, q, tau = [nodes[0].p], [nodes[0].q], [np.zeros(m)]
    for node in nodes[1:]:
        t = tau[-1].copy()
        pj, qj = node.p, node.q
        if light_time:
            for _ in range(3):  # each iteration gains a factor v/c ~ 1e-5
                t = tau[-1] + np.linalg.norm(p[-1] - pj, axis=-1) / C_LIGHT
                pj, qj = node.earlier(t)
        p.append(pj)
        q.append(qj)
        tau.append(t)
    length = np.zeros(m)
    log_rate = np.zeros(m)
    geometric = np.zeros(m)
    for j in range(len(nodes) - 1):
        d = p[j] - p[j + 1]
        dist = np.linalg.norm(d, axis=-1)
        u = d / dist[:, None]
        length += dist
        log_rate += np.log1p(-np.sum(u * q[j], -1) / C_LIGHT) - np.log1p(-np.sum(u * q[j + 1], -1) / C_LIGHT)
        geometric += np.sum(u * (q[j] - q[j + 1]), -1)
    rate = -C_LIGHT * np.expm1(log_rate) if light_time else geometric
    return LightPath(p, q, tau, length, rate)


def _node_partials(path: LightPath, j: int, rigid_omega: np.ndarray | None):
    """Partials of the path's (range, range-rate) w.r.t. node j's position (and, for the spacecraft,
    velocity): sums over the node's legs. With ``rigid_omega`` the node moves with the Earth (its
    velocity perturbation is omega x its position perturbation), so the rate partial is w.r.t. position
    only. Returns (d range/dr, d rate/dr, d rate/dv) (m, 3) each."""
    d_range = d_rate_r = d_rate_v = 0.0
    for o in (j - 1, j + 1):
        if 0 <= o < len(path.p):
            u, _, _, drr = leg(path.p[j], path.q[j], path.p[o], path.q[o])
            d_range = d_range + u
            d_rate_r = d_rate_r + (drr if rigid_omega is None else drr + np.cross(u, rigid_omega))
            d_rate_v = d_rate_v + u
    return d_range, d_rate_r, d_rate_v


def contact_measurements(
    geom: TrackerGeometry,
    k: np.ndarray,
    r: np.ndarray,
    v: np.ndarray,
    types: tuple[str, ...],
    rot: np.ndarray,
    dt_s: float,
    t_clock_s: np.ndarray | None = None,
    light_time: bool = True,
    accel: np.ndarray | None = None,
) -> Measurements:
    """Measurements of one contact received at grid indices ``k`` (consecutive, ``dt_s`` apart):
    spacecraft position/velocity ``r``, ``v`` (m, 3) EME2000 at the receive times, and its acceleration
    ``accel`` there for the light-time back-propagation (default: point-mass gravity); ``rot``
    (m, 3, 3) ITRF->EME2000 there.

    Types: "range" and "rate" (two-way), "rate1" (one-way Doppler on the spacecraft oscillator: the
    downlink path's range-rate plus the clock drift CLKDRIFT (m/s) and drift rate CLKACCEL (m/s^2)
    times ``t_clock_s``, the times since the clock parameters' reference epoch)."""
    n = len(k)
    omega = OMEGA_EARTH * rot[:, :, 2]
    site = STATIONS[geom.site.name]
    enu = np.einsum("nij,aj->nai", rot, site.enu_axes())  # (m, 3 axes, 3) in EME2000
    ground = Node(geom.site.pos[k], geom.site.vel[k], omega)
    g = _gravity_gradient(r)
    if accel is None:
        accel = -MU_EARTH * r / np.linalg.norm(r, axis=-1)[:, None] ** 3
    sc = Node(r, v, accel=accel)
    relay = None if geom.relay is None else Node(geom.relay.pos[k], geom.relay.vel[k], omega)
    down = [ground, sc] if relay is None else [ground, relay, sc]
    paths = {}
    if {"range", "rate"} & set(types):
        paths["two"] = light_path(down + down[-2::-1], light_time)
    if "rate1" in types:
        paths["one"] = light_path(down, light_time)
    tag = site.name
    if relay is None:
        tropo = tropo_delay(elevation_deg(r, ground.p, geom.up[k]))
        iono = iono_delay(ground.p, r, geom.kind)
    else:
        tropo = tropo_delay(elevation_deg(relay.p, ground.p, geom.up[k]))
        iono = iono_delay(relay.p, r, geom.kind)
    b = len(down) - 1  # the spacecraft's node
    blocks = []
    for typ in types:
        path = paths["one" if typ == "rate1" else "two"]
        last = len(path.p) - 1
        half = 1.0 if typ == "rate1" else 0.5  # a two-way measurement is half its round trip
        which = 0 if typ == "range" else 1  # range or rate partial of a rigidly moving node
        u, drr, dv = (half * x for x in _node_partials(path, b, None))
        d_site = sum(half * _node_partials(path, e, omega)[which] for e in {0, last} - {b})
        if typ == "range":
            h_b = np.concatenate([u, np.zeros_like(u)], axis=1)
            value = half * path.length
            hc = {f"TRP-{tag}": tropo, f"ION-{tag}": iono, f"MEASBI-{tag}": np.ones(n)}
        else:
            h_b = np.concatenate([drr, dv], axis=1)
            value = half * path.rate
            hc = {f"TRP-{tag}": _rate(tropo, dt_s), f"ION-{tag}": -_rate(iono, dt_s)}
            if typ == "rate1":
                hc["CLKDRIFT"] = np.ones(n)
                hc["CLKACCEL"] = np.asarray(t_clock_s, float)
        # to the receive-time state: H_r = H_b (I - tau A), A = [[0, I], [G, 0]]
        tau = path.tau[b][:, None]
        h_r = h_b[:, :3] - tau * np.einsum("ni,nij->nj", h_b[:, 3:], g)
        h_v = h_b[:, 3:] - tau * h_b[:, :3]
        if relay is not None:
            grad = sum(half * _node_partials(path, j, omega)[which] for j in {1, last - 1} - {b})
            _relay_columns(hc, geom.relay.name, relay.p, relay.q, grad)
        for a, axis in enumerate("XYZ"):
            hc[f"{axis}LT-{tag}"] = np.sum(d_site * enu[:, a], axis=-1)
        nan = np.full(n, np.nan)
        blocks.append(
            Measurements(np.asarray(k), np.full(n, typ), value, np.hstack([h_r, h_v]), hc, nan, nan)
        )
    return stack(blocks)


def _gravity_gradient(r: np.ndarray) -> np.ndarray:
    """Point-mass gravity gradient (m, 3, 3), 1/s^2."""
    rn = np.linalg.norm(r, axis=-1)[:, None, None]
    unit = r[:, :, None] / rn
    return MU_EARTH / rn**3 * (3.0 * unit * np.swapaxes(unit, 1, 2) - np.eye(3))


def _rate(x: np.ndarray, dt_s: float) -> np.ndarray:
    """Time derivative of a delay sampled along one contact every ``dt_s``."""
    return np.gradient(x, dt_s) if len(x) > 1 else np.zeros_like(x)


def _relay_columns(hc: dict, name: str, p: np.ndarray, q: np.ndarray, grad: np.ndarray) -> None:
    """EPHERTDR columns: a relay position error fixed in its radial/cross/along frame."""
    radial = p / np.linalg.norm(p, axis=-1)[:, None]
    cross = np.cross(p, q)
    cross /= np.linalg.norm(cross, axis=-1)[:, None]
    along = np.cross(cross, radial)
    for axis, e in (("H", radial), ("C", cross), ("A", along)):
        hc[f"EPHERTDR-{name}-{axis}"] = np.sum(grad * e, axis=-1)
