"""Pseudoranges and visibility of the Navigator receiver model (seed 000, Table 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from nodes.astro.constants import C_LIGHT, MU_EARTH, RE
from nodes.astro.frames import EarthRotation
from nodes.astro.time import Epoch
from nodes.roles.navigator.constellation import GpsConstellation
from nodes.roles.navigator.receiver import ECLIPTIC_NORTH_EME2000, NavigatorReceiver, ReceiverConfig

CLOCK = (3.6343e-3, 1.54e-10, 2.0e-15)  # Table 4 initial bias, drift, drift rate
EPOCH = Epoch.from_iso("2015-09-01T00:00:00", "UTC")
T_TAGS = 30.0 * np.arange(1, 81)  # 40 minutes from perigee


def _clock(t: np.ndarray) -> np.ndarray:
    b, d, a = CLOCK
    t = np.asarray(t, dtype=float)
    return np.stack((b + d * t + 0.5 * a * t * t, d + a * t, np.full_like(t, a)), axis=-1)


@pytest.fixture(scope="module")
def orbit():
    """Two-body 1.2 x 25 Re orbit from perigee, ecliptic plane, dense output (independent truth)."""
    rp, ra = 1.2 * RE, 25 * RE
    a, e = (rp + ra) / 2, (ra - rp) / (ra + rp)
    vp = math.sqrt(MU_EARTH * (1 + e) / (a * (1 - e)))
    north = np.array(ECLIPTIC_NORTH_EME2000)
    x = np.array([1.0, 0.0, 0.0])
    y = np.cross(north, x)
    sol = solve_ivp(
        lambda t, s: np.concatenate((s[3:], -MU_EARTH * s[:3] / np.linalg.norm(s[:3]) ** 3)),
        (0.0, T_TAGS[-1] + 1.0), np.concatenate((rp * x, vp * y)), method="DOP853", rtol=1e-13, atol=1e-6,
        dense_output=True,
    )  # fmt: skip
    return sol.sol


def _receiver(gps: GpsConstellation, seed: int = 5, **cfg: object) -> NavigatorReceiver:
    config = ReceiverConfig(power_limit_re=None, **cfg)
    return NavigatorReceiver(
        config, gps, EPOCH, np.random.default_rng(seed), EarthRotation(EPOCH, 7200.0).matrix
    )


def _run(rx: NavigatorReceiver, orbit, batch: bool = False):
    s = orbit(T_TAGS).T
    if batch:
        return rx.measure_batch(T_TAGS, s[:, :3], s[:, 3:], _clock(T_TAGS))[0]
    return [rx.measure(t, si[:3], si[3:], tuple(_clock(t))) for t, si in zip(T_TAGS, s, strict=True)]


def _reference(gps: GpsConstellation, orbit, t_tag: float, prn: int) -> tuple[float, np.ndarray]:
    """Light-time range + c * bias(t_r), and the true SV position at transmit, solved independently."""
    t_r = brentq(lambda t: t + _clock(t)[0] - t_tag, t_tag - 1.0, t_tag)
    r_rx = orbit(t_r)[:3]
    i = int(np.flatnonzero(gps.prns == prn)[0])
    t_tx = brentq(lambda t: C_LIGHT * (t_r - t) - np.linalg.norm(gps.positions(t)[i] - r_rx), t_r - 1.0, t_r)
    return C_LIGHT * (t_r - t_tx) + C_LIGHT * _clock(t_r)[0], gps.positions(t_tx)[i]


def test_error_free_pseudorange_is_light_time_range_plus_c_bias(orbit) -> None:
    gps = GpsConstellation(0.0)  # no broadcast errors
    sets = _run(_receiver(gps, noise=False, ionosphere=False), orbit)
    n = 0
    for s in sets:
        for p in s.points:
            expected, r_sv = _reference(gps, orbit, s.t_tag, int(p["prn"]))
            assert p["pseudorange"] == pytest.approx(expected, abs=1e-3)
            np.testing.assert_allclose([p["x"], p["y"], p["z"]], r_sv, rtol=0, atol=1e-3)
            n += 1
        assert np.all(np.diff(s.points["prn"].astype(int)) > 0)
    first = next(s.t_tag for s in sets if len(s.points))
    assert first >= T_TAGS[0] + 600.0  # minimum acquisition delay
    assert n > 200


def test_pseudorange_errors_have_the_configured_statistics(orbit) -> None:
    gps = GpsConstellation(0.0, rng=np.random.default_rng(11))  # 2 m sinusoidal broadcast errors
    noisy = _run(_receiver(gps), orbit)
    assert all(np.array_equal(a.points, b.points) for a, b in zip(noisy, _run(_receiver(gps), orbit, batch=True),
                                                                     strict=True))  # fmt: skip
    clean = _run(_receiver(gps, noise=False), orbit)
    no_iono = _run(_receiver(gps, noise=False, ionosphere=False), orbit)
    z, clock, iono, ephem, n_strong = [], [], [], [], 0
    for sn, sc, si in zip(noisy, clean, no_iono, strict=True):
        assert np.array_equal(sn.points["prn"], sc.points["prn"])  # noise never changes acquisition
        z.extend((sn.points["pseudorange"] - sc.points["pseudorange"]) / sn.points["sigma"])
        n_strong += int(np.sum(sn.points["sigma"] == 4.0))
        assert np.all(np.where(sn.points["cn0"] >= 40.0, 4.0, 10.0) == sn.points["sigma"])
        iono.extend(sc.points["pseudorange"] - si.points["pseudorange"])
        for p in si.points:
            expected, r_sv = _reference(gps, orbit, si.t_tag, int(p["prn"]))
            clock.append(p["pseudorange"] - expected)
            ephem.append(np.array([p["x"], p["y"], p["z"]]) - r_sv)
    z, iono, clock, ephem = map(np.asarray, (z, iono, clock, ephem))
    print(f"\n{len(z)} pseudoranges ({n_strong} strong): noise/sigma mean {z.mean():+.3f} std {z.std():.3f}; "
          f"SV clock |max| {abs(clock).max():.2f} m; ephemeris |max| {np.linalg.norm(ephem, axis=1).max():.2f} m; "
          f"ionosphere {iono.min():.2f}..{iono.max():.2f} m")  # fmt: skip
    assert z.std() == pytest.approx(1.0, abs=4 / math.sqrt(2 * len(z)))
    assert abs(z.mean()) < 4 / math.sqrt(len(z))
    assert 0 < n_strong < len(z)
    assert abs(clock).max() <= 2.0 + 1e-3 and abs(clock).max() > 1.0  # 2 m sinusoid, random phases
    assert np.linalg.norm(ephem, axis=1).max() <= 2.0 * math.sqrt(3) + 1e-3
    assert np.sqrt(np.mean(ephem**2)) == pytest.approx(2.0 / math.sqrt(2), rel=0.3)
    assert iono.min() >= 5e-9 * C_LIGHT - 1e-6  # Klobuchar's night floor, slant factor >= 1
    assert iono.max() < 3.4 * (5e-9 + 1.95e-7) * C_LIGHT


def test_visibility_falls_with_altitude_with_side_lobes_above_the_constellation() -> None:
    gps = GpsConstellation(0.0)
    rx = _receiver(gps, noise=False, ionosphere=False)
    t = np.arange(0.0, 86400.0, 300.0)
    ang = 2.399963 * np.arange(len(t))  # golden-angle spread of directions in the ecliptic plane
    north = np.array(ECLIPTIC_NORTH_EME2000)
    x, y = np.array([1.0, 0.0, 0.0]), np.cross(north, [1.0, 0.0, 0.0])
    rows = []
    for radius_re in (1.2, 5.0, 12.0, 25.0):
        r = radius_re * RE * (np.cos(ang)[:, None] * x + np.sin(ang)[:, None] * y)
        g = rx.geometry(t, r, np.zeros_like(r), np.zeros((len(t), 3)))
        visible = g.clear & (g.cn0_dbhz >= 28.0)
        side = visible & (g.off_boresight_rad > math.radians(26.0))
        rows.append((radius_re, visible.sum(1).mean(), visible.sum(1).max(), side.sum(1).mean()))
    print("\nradius Re | mean SVs C/N0>=28 | max | mean via side lobes")
    for row in rows:
        print("{:9.1f} | {:17.2f} | {:3d} | {:.2f}".format(*row))
    means = [row[1] for row in rows]
    assert means[0] > means[1] > means[2] >= means[3]  # falls with altitude
    assert means[0] > 8  # below the constellation most SVs are in view
    assert rows[1][3] > 0.1  # 5 Re is above the GPS shell (4.2 Re): side-lobe signals received
    assert means[2] > 0  # main-lobe signals across the Earth's limb at 12 Re
