"""Benchmark: all sensor data of one spacecraft over a 6-day Phase 2b orbit (1.2 x 25 Re).

Generates the USO truth clock (10-s grid, umbra events from the orbit's shadow function), every 30-s
Navigator measurement set (receiver off above 15 Re) and the 10-s accelerometer averages of two
formation-maintenance maneuvers. Target: <= 3 s. The truth orbit is two-body (analytic Kepler), built
before the timer starts. Run: ``python tests/benchmarks/bench_sensors.py``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from nodes.astro.constants import MU_EARTH, RE
from nodes.astro.ephemeris import sun_moon_positions
from nodes.astro.frames import EarthRotation
from nodes.astro.srp import shadow_fraction
from nodes.astro.time import Epoch
from nodes.rng import component_rng
from nodes.roles.gnc_averager.accelerometer import (
    AccelerometerErrorModel,
    AccelerometerParams,
    averaging_marks,
)
from nodes.roles.navigator.constellation import GpsConstellation
from nodes.roles.navigator.receiver import ECLIPTIC_NORTH_EME2000, NavigatorReceiver, ReceiverConfig
from nodes.roles.truth_world.uso_clock import UsoClockParams, UsoTruthClock, umbra_intervals

SEED, SC = 2015, "mms1"
DAYS = 6.0
EPOCH = Epoch.from_iso("2017-05-01T00:00:00", "UTC")


def kepler_orbit(t: np.ndarray, anti_sun: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """1.2 x 25 Re two-body orbit in the ecliptic plane, apogee towards ``anti_sun`` at t = 0."""
    rp, ra = 1.2 * RE, 25.0 * RE
    a, e = (rp + ra) / 2, (ra - rp) / (ra + rp)
    n = math.sqrt(MU_EARTH / a**3)
    mean = math.pi + n * t
    ecc = mean + 0.85 * e * np.sign(np.sin(mean))
    for _ in range(30):
        ecc -= (ecc - e * np.sin(ecc) - mean) / (1 - e * np.cos(ecc))
    north = np.array(ECLIPTIC_NORTH_EME2000)
    p_hat = -anti_sun  # perigee direction (apogee at E = pi points along anti_sun)
    q_hat = np.cross(north, p_hat)
    b = a * math.sqrt(1 - e * e)
    ce, se = np.cos(ecc), np.sin(ecc)
    r = (a * (ce - e))[:, None] * p_hat + (b * se)[:, None] * q_hat
    edot = n / (1 - e * ce)
    v = (-a * se * edot)[:, None] * p_hat + (b * ce * edot)[:, None] * q_hat
    return r, v


def main() -> None:
    t10 = np.arange(0.0, DAYS * 86400.0 + 1.0, 10.0)
    sun = sun_moon_positions(EPOCH, t10[::360], "analytic")[0]  # hourly Sun
    anti_sun = -sun[0] - (-sun[0] @ np.array(ECLIPTIC_NORTH_EME2000)) * np.array(ECLIPTIC_NORTH_EME2000)
    anti_sun /= np.linalg.norm(anti_sun)
    r10, v10 = kepler_orbit(t10, anti_sun)
    t30 = np.arange(30.0, DAYS * 86400.0 + 1.0, 30.0)
    r30, v30 = r10[3::3], v10[3::3]
    gps = GpsConstellation.from_epoch(EPOCH, rng=component_rng(SEED, "gps", "ephemeris"))
    rotation = EarthRotation(EPOCH, DAYS * 86400.0)

    timings = {}
    t0 = time.perf_counter()
    shadow = np.concatenate(
        [shadow_fraction(r10[i : i + 360], sun[k]) for k, i in enumerate(range(0, len(t10), 360))]
    )
    intervals = umbra_intervals(t10, shadow)
    clock = UsoTruthClock(UsoClockParams(), component_rng(SEED, SC, "uso_clock"), intervals)
    clock.grid(t10[-1])
    timings["clock truth (10 s, umbra from the shadow function)"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    rx = NavigatorReceiver(
        ReceiverConfig(), gps, EPOCH, component_rng(SEED, SC, "navigator"), rotation.matrix
    )
    sets, status = rx.measure_batch(t30, r30, v30, clock.states(t30))
    timings["pseudoranges (batch, 30 s)"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    acc = AccelerometerErrorModel(AccelerometerParams(), component_rng(SEED, SC, "accelerometer"))
    averages = []
    radius = np.linalg.norm(r10, axis=1)
    for start in (float(t10[np.argmax(radius < 15 * RE)]), 4.0 * 86400.0):  # exit-ROI-like and later
        marks = averaging_marks(start, start + 600.0)
        k = np.searchsorted(t10, marks)
        thrust = 2e-3 * v10[k] / np.linalg.norm(v10[k], axis=1, keepdims=True)  # 1.2 m/s along-track
        normal = np.cross(r10[k], v10[k])
        averages += acc.measure_maneuver(marks, thrust, normal / np.linalg.norm(normal, axis=1)[:, None],
                                         "formation_maintenance", start)  # fmt: skip
    timings["accelerometer (2 maneuvers)"] = time.perf_counter() - t0
    total = sum(timings.values())

    t0 = time.perf_counter()
    rx2 = NavigatorReceiver(
        ReceiverConfig(), gps, EPOCH, component_rng(SEED, SC, "navigator"), rotation.matrix
    )
    states = clock.states(t30)
    one_by_one = [rx2.measure(t, r, v, tuple(c)) for t, r, v, c in zip(t30, r30, v30, states, strict=True)]
    per_epoch = time.perf_counter() - t0
    assert all(np.array_equal(a.points, b.points) for a, b in zip(sets, one_by_one, strict=True))

    on = np.array([s.receiver_on for s in status])
    tracked = np.array([s.n_tracked for s in status])
    visible = np.array([s.n_visible for s in status])
    n_pr = sum(len(s.points) for s in sets)
    print(f"6-day Phase 2b (1.2 x 25 Re, two-body), one spacecraft, epoch {EPOCH.utc_iso(0)} UTC")
    print(
        f"  umbra intervals: {[(round(a / 3600, 2), round((b - a) / 3600, 2)) for a, b in intervals]} (start h, hours)"
    )
    print(f"  clock grid points: {len(t10)}; bias at end {clock.state(t10[-1])[0] * 1e3:.4f} ms")
    print(
        f"  measurement epochs: {len(t30)}, receiver on in {on.sum()} ({on.mean():.0%}); pseudoranges {n_pr}"
    )
    print(f"  when on: mean visible {visible[on].mean():.2f}, mean tracked {tracked[on].mean():.2f}, "
          f"max tracked {tracked.max()}; epochs on with >= 4 tracked: {np.mean(tracked[on] >= 4):.0%}")  # fmt: skip
    print(f"  accelerometer averages: {len(averages)}")
    for name, s in timings.items():
        print(f"  {name:52s} {s:6.3f} s")
    print(f"  {'TOTAL (target <= 3 s)':52s} {total:6.3f} s")
    print(f"  (node path: measure() once per epoch, same sets: {per_epoch:.3f} s)")


if __name__ == "__main__":
    main()
