"""Propagation speed (issue 3): prints wall times, accuracy and where the time goes.

1. Reference case: the Orekit oracle's L3 setup (3 days of the 1.2 x 25 Re orbit, JGM-2 21x21 + Sun +
   Moon (DE421) + SRP with conical shadow), truth DOP853 at its default tolerances. Target <= 0.6 s.
2. Onboard: 8x8 + Sun/Moon (the DE421 fit) + Harris-Priester + SRP, RK4 30 s with the 6x6 STM, 6 days.
   Target <= 1.5 s.
3. For information: the four-spacecraft formation propagated together over the same 3 days.

Run: ``python tests/benchmarks/bench_propagation.py`` (add ``--no-profile`` to skip the profiles).
"""

from __future__ import annotations

import cProfile
import json
import pstats
import sys
import time
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from nodes.astro.forces import ForceModelConfig, onboard_default  # noqa: E402
from nodes.astro.propagators import OnboardDynamics, TruthPropagator, TruthSpacecraft  # noqa: E402
from nodes.astro.spacecraft import SpacecraftProperties  # noqa: E402
from nodes.astro.time import Epoch  # noqa: E402

ORACLE = json.loads((ROOT / "tests" / "astro" / "oracle_states.json").read_text())["cases"]["L3"]
EPOCH = Epoch.from_iso(ORACLE["epoch"]["TT"], "TT")
X0 = np.array(ORACLE["initial_state_eme2000"]["pos_m"] + ORACLE["initial_state_eme2000"]["vel_mps"])
L3 = ForceModelConfig(21, 21, ("sun", "moon"), "de421", None, True, True)
THREE_DAYS, SIX_DAYS = 3 * 86400.0, 6 * 86400.0

# cProfile rows are grouped by where the time is spent
GROUPS = (
    ("gravity field (nodes/astro/gravity.py)", "gravity.py"),
    ("Earth rotation (frames.py)", "frames.py"),
    ("Sun/Moon tables and third-body terms (ephemeris.py)", "ephemeris.py"),
    ("SRP and shadow (srp.py)", "srp.py"),
    ("drag (atmosphere.py)", "atmosphere.py"),
    ("force-model assembly (forces.py)", "forces.py"),
    ("propagator glue (propagators.py)", "propagators.py"),
    ("scipy DOP853 stepping / root finding", "scipy"),
)


def best_of(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def profile(fn, title: str) -> None:
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    stats = pstats.Stats(prof)
    total = sum(v[2] for v in stats.stats.values())  # tottime over all functions
    groups: dict[str, float] = defaultdict(float)
    for (filename, _, _), (_, _, tottime, _, _) in stats.stats.items():
        label = next((g for g, key in GROUPS if key in filename), "numpy / builtins / other")
        groups[label] += tottime
    print(f"  profile of {title} (cProfile self time; profiling inflates per-call overhead):")
    for label, t in sorted(groups.items(), key=lambda kv: -kv[1]):
        print(f"    {100 * t / total:5.1f} %  {label}")


def main() -> None:
    do_profile = "--no-profile" not in sys.argv
    props = SpacecraftProperties(mass_kg=ORACLE["mass_kg"])
    t_out = np.array([s["t_s"] for s in ORACLE["states"]])
    ref = np.array([s["pos_m"] for s in ORACLE["states"]])

    def reference_case():
        return TruthPropagator(EPOCH, L3, [TruthSpacecraft("ref", X0, props)]).propagate(THREE_DAYS)

    reference_case()  # warm-up: loads DE421, builds the gravity plans
    wall = best_of(reference_case)
    tp = reference_case()
    err = np.linalg.norm(tp.states(t_out)[0, :, :3] - ref, axis=1)
    t0 = time.perf_counter()
    tp.states(np.arange(0.0, THREE_DAYS, 10.0))
    dense_cost = time.perf_counter() - t0
    print("1. reference case (oracle L3: 3 days, 21x21 + Sun + Moon + SRP/shadow), truth DOP853")
    print(
        f"   wall {wall:.3f} s (best of 3; target <= 0.6 s), {tp.evaluations} force evaluations, "
        f"{1e6 * wall / tp.evaluations:.0f} us per evaluation incl. integrator"
    )
    print(
        f"   vs Orekit: max {err.max():.3f} m, after 3 days {err[-1]:.3f} m; "
        f"Orekit warm: {ORACLE['timing_propagation_wall_s_warm_median']:.3f} s, "
        f"{ORACLE['integrator']['evaluations']} evaluations"
    )
    print(
        f"   10-s output cadence from the dense output: {dense_cost:.3f} s for {int(THREE_DAYS / 10)} states"
    )
    if do_profile:
        profile(reference_case, "the reference case")

    onboard = OnboardDynamics(onboard_default(), SpacecraftProperties(srp_area_m2=2.02), EPOCH)
    onboard.propagate(0.0, X0, 600.0)  # warm-up
    wall = best_of(lambda: onboard.propagate(0.0, X0, SIX_DAYS), repeats=1)
    steps = int(SIX_DAYS / 30.0)
    print("2. onboard RK4 30 s + 6x6 STM, 8x8 + Sun/Moon (DE421 fit) + Harris-Priester + SRP/shadow, 6 days")
    print(
        f"   wall {wall:.3f} s (target <= 1.5 s): {steps} steps, {1e6 * wall / steps:.0f} us per step, "
        f"{1e6 * wall / (4 * steps):.0f} us per force + Jacobian evaluation"
    )
    if do_profile:
        profile(lambda: onboard.propagate(0.0, X0, 86400.0), "one day of it")

    offsets = [np.array([0, 0, 0, 0, 0, 0]), np.array([1e4, 0, 0, 0, 0.05, 0]),
               np.array([0, 1e4, 0, 0.05, 0, 0]), np.array([0, 0, 1e4, 0, 0, 0.05])]  # fmt: skip
    formation = [TruthSpacecraft(f"mms{i + 1}", X0 + dx, props) for i, dx in enumerate(offsets)]
    wall4 = best_of(lambda: TruthPropagator(EPOCH, L3, formation).propagate(THREE_DAYS), repeats=1)
    print(f"3. four spacecraft together, L3 model, 3 days: wall {wall4:.3f} s")


if __name__ == "__main__":
    main()
