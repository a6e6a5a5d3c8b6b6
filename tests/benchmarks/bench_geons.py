"""Benchmark: the GEONS filter over 6 days of a Phase 2b orbit (1.2 x 25 Re) for one spacecraft.

About 17 300 RK4 steps of 30 s with the STM, and the updates of the perigee GPS windows (a simulated
set every 30 s while below 8 Re, at most 8 SVs; geometric 24-slot constellation from tests/geons).
The dynamics are the onboard models (nodes.astro.propagators.OnboardDynamics, Table 1) when they import,
else the test point-mass model (said in the output). Truth and measurements are simulated first, with
the same dynamics, and are not timed. Target: <= 5 s in total.

    python tests/benchmarks/bench_geons.py
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path[:0] = [str(ROOT), str(ROOT / "tests" / "geons")]

from geons_oracle import PointMass  # noqa: E402
from geons_sim import RE, elliptic_state, simulate_set, truth_arc  # noqa: E402

from nodes.astro.constants import C_LIGHT  # noqa: E402
from nodes.rng import component_rng  # noqa: E402
from nodes.roles.geons import GeonsConfig, GeonsFilter, perturbed_initial_state  # noqa: E402

DAYS, STEP, WINDOW_RE, MAX_SV = 6.0, 30.0, 8.0, 8


def onboard_dynamics():
    try:
        from nodes.astro.forces import onboard_default
        from nodes.astro.propagators import OnboardDynamics
        from nodes.astro.spacecraft import SpacecraftProperties
        from nodes.astro.time import Epoch

        epoch = Epoch.from_iso("2019-03-01T00:00:00", "UTC")
        dyn = OnboardDynamics(onboard_default(), SpacecraftProperties(srp_area_m2=2.02), epoch)
        dyn.rk4_step(0.0, elliptic_state(1.2 * RE, 25 * RE, 28.0, 0.0), STEP)
        return dyn, "OnboardDynamics (Table 1 onboard models: 8x8 JGM-2, Sun/Moon, Harris-Priester, SRP)"
    except Exception as exc:  # the astro models are still being written: fall back, and say so
        return PointMass(), f"point-mass test dynamics (OnboardDynamics unavailable: {exc!r})"


class TimedDynamics:
    """Wraps the dynamics to split the filter's time into dynamics (RK4 + STM) and the filter's own."""

    def __init__(self, dyn) -> None:
        self.dyn, self.seconds = dyn, 0.0

    def rk4_step(self, t, x6, dt, a_extra=None):
        t0 = time.perf_counter()
        out = self.dyn.rk4_step(t, x6, dt, a_extra)
        self.seconds += time.perf_counter() - t0
        return out


def main() -> int:
    dyn, dyn_name = onboard_dynamics()
    cfg = GeonsConfig()
    n = int(DAYS * 86400 / STEP)
    truth9 = np.concatenate((elliptic_state(1.2 * RE, 25 * RE, 28.0, -150.0), [3.6343e-3, 1.54e-10, 2e-15]))
    t_sim = time.perf_counter()
    tr = truth_arc(truth9 * np.array([1.0] * 6 + [C_LIGHT] * 3), 0.0, n, STEP, dyn)
    rng = component_rng(1, "mms1", "bench_gps")
    sets = {}
    for k, x in enumerate(tr):
        if np.linalg.norm(x[:3]) < WINDOW_RE * RE:
            ps = simulate_set(k * STEP, x[:6], x[6] / C_LIGHT, dyn, rng, 10.0, max_sv=MAX_SV)
            if ps.points.size:
                sets[k] = ps
    t_sim = time.perf_counter() - t_sim
    x0, P0 = perturbed_initial_state(
        truth9, cfg, component_rng(1, "mms1", "geons_init"), clock_from_table4=True
    )

    timed = TimedDynamics(dyn)
    f = GeonsFilter(cfg, timed, x0, P0, 0.0)
    t_prop = t_upd = 0.0
    t_all = time.perf_counter()
    for k in range(1, n + 1):
        t = time.perf_counter()
        f.propagate_to(k * STEP)
        t_upd_start = time.perf_counter()
        t_prop += t_upd_start - t
        if k in sets:
            f.update(sets[k])
            t_upd += time.perf_counter() - t_upd_start
    t_all = time.perf_counter() - t_all

    err = np.linalg.norm(f.state[:3] - tr[-1, :3])
    print(f"dynamics: {dyn_name}")
    print(f"simulation (not timed): {t_sim:.1f} s")
    print(
        f"{DAYS:g} days: {f.n_steps} RK4 steps, {f.n_sets} measurement sets, {f.n_used} pseudoranges used, "
        f"{f.n_edited} edited, {f.n_rejected} rejected ({f.n_used / max(f.n_sets, 1):.1f} per set)"
    )
    print(f"total filter time: {t_all:.2f} s (target <= 5 s)")
    print(
        f"  per step (propagation incl. Thornton): {1e6 * t_prop / f.n_steps:.0f} us, of which the "
        f"dynamics' rk4_step {1e6 * timed.seconds / f.n_steps:.0f} us"
    )
    print(f"  filter's own share (all but rk4_step): {t_all - timed.seconds:.2f} s")
    print(
        f"  per measurement set: {1e6 * t_upd / max(f.n_sets, 1):.0f} us, "
        f"per pseudorange: {1e6 * t_upd / max(f.n_used + f.n_edited + f.n_rejected, 1):.0f} us"
    )
    print(f"final position error: {err:.1f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
