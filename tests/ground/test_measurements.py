"""Two-way range and Doppler with light time: values against an independent light-time solution and
a closed form, partials against central differences of the values, media delays."""

from __future__ import annotations

import numpy as np
import pytest

from nodes.astro.constants import C_LIGHT, OMEGA_EARTH
from nodes.ground.measurements import Node, contact_measurements, light_path, slant_tec, tropo_delay
from nodes.ground.stations import STATIONS
from nodes.ground.tdrs import RELAYS
from nodes.ground.visibility import Site, TrackerGeometry, build_trackers, carry

DT = 10.0
T = np.arange(0.0, 600.0 + DT, DT)
K = np.arange(len(T))


def _rot(t) -> np.ndarray:
    t = np.atleast_1d(t)
    c, s = np.cos(OMEGA_EARTH * t), np.sin(OMEGA_EARTH * t)
    r = np.zeros((len(t), 3, 3))
    r[:, 0, 0], r[:, 0, 1], r[:, 1, 0], r[:, 1, 1], r[:, 2, 2] = c, -s, s, c, 1.0
    return r


ROT = _rot(T)
# straight-line spacecraft (no acceleration), so the reference light-time solution below is exact
DSN_R0, DSN_V = np.array([30_000e3, 0.0, 20_000e3]), np.array([100.0, 2_000.0, -300.0])
SN_R0, SN_V = np.array([-30_000e3, 20_000e3, 5_000e3]), np.array([100.0, 2_000.0, -300.0])


def _meas(geom, r0, v, light_time=True, types=("range", "rate"), dx=None):
    """Measurements along the straight line r0 + v t, the receive-time states displaced by dx."""
    dx = np.zeros(6) if dx is None else dx
    r = r0 + T[:, None] * v + dx[:3]
    return contact_measurements(geom, K, r, np.tile(v + dx[3:], (len(T), 1)), types, ROT, DT, None,
                                light_time, np.zeros((len(T), 3)))  # fmt: skip


def _reference_range(t_rx: float, chain) -> float:
    """Half the round-trip light path received at t_rx, by plain fixed-point iteration on functions of
    time (receiver first): written independently of nodes.ground.measurements."""
    t, p, total = t_rx, chain[0](t_rx), 0.0
    for f in chain[1:]:
        t_prev = t
        for _ in range(10):
            t = t_prev - np.linalg.norm(p - f(t)) / C_LIGHT
        total += np.linalg.norm(p - f(t))
        p = f(t)
    return 0.5 * total


def _earth_fixed(ecef):
    return lambda t: _rot(t)[0] @ ecef


@pytest.mark.parametrize("tracker", ["GDSA", "TDRS6"])
def test_values_match_an_independent_light_time_solution(tracker) -> None:
    geom = build_trackers([tracker], ROT)[tracker]
    r0, v = (DSN_R0, DSN_V) if geom.relay is None else (SN_R0, SN_V)
    m = _meas(geom, r0, v)
    site = STATIONS[geom.site.name]

    def sc(t):
        return r0 + t * v

    ground = _earth_fixed(site.position)
    chain = [ground, sc, ground] if geom.relay is None else [
        ground, _earth_fixed(RELAYS[tracker].ecef), sc, _earth_fixed(RELAYS[tracker].ecef), ground]  # fmt: skip
    rng = m.value[m.kind == "range"]
    rate = m.value[m.kind == "rate"]
    for i in (0, 30, 60):
        ref = _reference_range(T[i], chain)
        assert abs(rng[i] - ref) < 1e-6, (i, rng[i] - ref)
        h = 0.05  # s: the range-rate is the derivative of the range with respect to the receive time
        ref_rate = (_reference_range(T[i] + h, chain) - _reference_range(T[i] - h, chain)) / (2 * h)
        assert abs(rate[i] - ref_rate) < 2e-6, (i, rate[i] - ref_rate)
    # the light time matters: the instantaneous geometry is metres and tenths of mm/s off
    flat = _meas(geom, r0, v, light_time=False)
    assert np.abs(flat.value[flat.kind == "range"] - rng).max() > 1.0
    assert np.abs(flat.value[flat.kind == "rate"] - rate).max() > 1e-4


def test_receding_spacecraft_closed_form() -> None:
    """Station fixed at the origin, spacecraft receding radially at v: tau_down = tau_up =
    r(t_rx) / (c + v), so range = c r / (c + v) and range-rate = c v / (c + v)."""
    r_rx, v = np.array([70_000e3, 71_000e3]), 3_000.0
    u = np.array([0.6, 0.8, 0.0])
    zero, still = np.zeros((2, 3)), np.tile([0.0, 0.0, 1e-30], (2, 1))
    sc = Node(r_rx[:, None] * u, np.tile(v * u, (2, 1)), accel=zero)
    ground = Node(zero, zero, omega=still)
    path = light_path([ground, sc, ground])
    assert np.allclose(0.5 * path.length, C_LIGHT * r_rx / (C_LIGHT + v), rtol=0, atol=1e-6)
    assert np.allclose(0.5 * path.rate, C_LIGHT * v / (C_LIGHT + v), rtol=0, atol=1e-9)
    assert np.allclose(path.tau[1], r_rx / (C_LIGHT + v), rtol=1e-14)


def _fd(geom, r0, v, typ, i_state, h):
    dx = h * np.eye(6)[i_state]
    return (
        _meas(geom, r0, v, types=(typ,), dx=dx).value - _meas(geom, r0, v, types=(typ,), dx=-dx).value
    ) / (2 * h)


def _moved(geom: TrackerGeometry, offset_ecef=None, relay_shift=None) -> TrackerGeometry:
    """The tracker with its station moved by an Earth-fixed offset, or its relay by an inertial
    displacement per grid point that co-rotates with the Earth."""
    site, relay = geom.site, geom.relay
    if offset_ecef is not None:
        site = carry(site.name, STATIONS[site.name].position + offset_ecef, ROT)
    if relay_shift is not None:
        omega = OMEGA_EARTH * ROT[:, :, 2]
        relay = Site(relay.name, relay.pos + relay_shift, relay.vel + np.cross(omega, relay_shift))
    return TrackerGeometry(geom.name, geom.kind, site, geom.up, geom.pole, relay, geom.min_elevation_deg)


@pytest.mark.parametrize("tracker", ["GDSA", "TDRS6"])
def test_partials_match_central_differences_of_the_values(tracker) -> None:
    geom = build_trackers([tracker], ROT)[tracker]
    r0, v = (DSN_R0, DSN_V) if geom.relay is None else (SN_R0, SN_V)
    m = _meas(geom, r0, v)
    for typ in ("range", "rate"):
        sel = m.kind == typ
        for i in range(6):
            fd = _fd(geom, r0, v, typ, i, 10.0 if i < 3 else 0.1)
            assert np.allclose(m.hx[sel][:, i], fd, rtol=1e-4, atol=1e-9), (tracker, typ, i)
        name = geom.site.name
        axes = STATIONS[name].enu_axes()
        for a, axis in enumerate("XYZ"):
            vals = [
                _meas(_moved(geom, offset_ecef=s * axes[a]), r0, v, types=(typ,)).value for s in (1.0, -1.0)
            ]
            fd = (vals[0] - vals[1]) / 2.0
            assert np.allclose(m.hc[f"{axis}LT-{name}"][sel], fd, rtol=1e-4, atol=1e-9), (tracker, typ, axis)
        if geom.relay is not None:
            p, q = geom.relay.pos, geom.relay.vel
            radial = p / np.linalg.norm(p, axis=-1)[:, None]
            cross = np.cross(p, q)
            cross /= np.linalg.norm(cross, axis=-1)[:, None]
            for axis, e in (("H", radial), ("C", cross), ("A", np.cross(cross, radial))):
                vals = [
                    _meas(_moved(geom, relay_shift=s * e), r0, v, types=(typ,)).value for s in (1.0, -1.0)
                ]
                fd = (vals[0] - vals[1]) / 2.0
                got = m.hc[f"EPHERTDR-{tracker}-{axis}"][sel]
                assert np.allclose(got, fd, rtol=1e-4, atol=1e-9), (typ, axis)
    assert np.all(m.hc[f"MEASBI-{geom.site.name}"][m.kind == "range"] == 1.0)
    assert m.m == 2 * len(T)


def test_media_delays_have_sensible_size() -> None:
    assert np.isclose(tropo_delay(np.array([90.0]))[0], 2.3, rtol=1e-3)
    assert 9.0 < tropo_delay(np.array([5.0]))[0] / 2.3 < 12.0
    ground = np.array([[6_378e3, 0.0, 0.0]])
    tec_zenith = slant_tec(ground, np.array([[80_000e3, 0.0, 0.0]]))[0]
    assert 2e17 < tec_zenith < 4e17  # ~25 TECU Chapman layer + plasmasphere
    low = slant_tec(ground, np.array([[6_378e3, 30_000e3, 0.0]]))[0]
    assert low > 2 * tec_zenith  # slant path at low elevation


def test_one_way_doppler_is_the_downlink_with_clock_terms() -> None:
    geom = build_trackers(["GDSA"], ROT)["GDSA"]
    r = DSN_R0 + T[:, None] * DSN_V
    v = np.tile(DSN_V, (len(T), 1))
    two = contact_measurements(geom, K, r, v, ("rate",), ROT, DT)
    one = contact_measurements(geom, K, r, v, ("rate1",), ROT, DT, T - 100.0)
    # the two-way Doppler is about the mean of the up- and downlink rates, each close to the one-way one
    assert np.allclose(one.hx, two.hx, rtol=1e-3, atol=1e-9)
    assert np.abs(one.value - two.value).max() < 0.01 * np.abs(two.value).max()
    assert np.all(one.hc["CLKDRIFT"] == 1.0) and np.allclose(one.hc["CLKACCEL"], T - 100.0)
    assert "CLKDRIFT" not in two.hc
