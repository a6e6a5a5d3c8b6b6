"""Benchmark: the final perigee-raise lincov case -- four spacecraft, 42-h DSN+SN arc (seed Table 3
scenario 4), 48-h prediction, all consider parameters, the seed's Table A-1 dynamics (JGM-2 30x30,
JGM-3 - JGM-2 gravity error) and light time -- target <= 15 s (issue 17).

Run: python tests/benchmarks/bench_lincov.py  (prints the time per stage and the headline figures)
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from nodes.ground import report, scenario, study  # noqa: E402


def main() -> None:
    scen = scenario.load(ROOT / "scenarios/lincov/final_perigee_raise.yaml")
    scen = dataclasses.replace(
        scen,
        cases=tuple(c for c in scen.cases if c.name == "S4-42h"),
        predictions_h=(5.0, 24.0, 48.0),
        relative_horizon_h=0.0,
        variants=(),
    )
    t0 = time.perf_counter()
    stamps = []
    result = study.run_study(scen, progress=lambda m: stamps.append((time.perf_counter() - t0, m)))
    t_study = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        t1 = time.perf_counter()
        report.write_all(result, Path(tmp), make_plots=False)
        t_report = time.perf_counter() - t1
        t1 = time.perf_counter()
        report.plots(result, Path(tmp))
        t_plots = time.perf_counter() - t1
    for t, m in stamps:
        print(f"  [{t:6.2f} s] {m}")
    res = result.cases[0]
    n_params = len(res.spacecraft[0].solution.consider)
    print(f"final perigee raise, S4-42h, 4 spacecraft, 48-h prediction, {n_params} consider parameters")
    print(f"  study (propagation + STM/sensitivities, visibility, schedule, lincov): {t_study:.2f} s")
    print(f"  lincov.json + lincov.md: {t_report:.2f} s; plots: {t_plots:.2f} s")
    print(f"  total: {t_study + t_report + t_plots:.2f} s (target <= 15 s)")
    print(f"  CPU {time.process_time():.2f} s; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    f = res.figures
    print(
        f"  planning vel {f['avg_maneuver_planning_vel_mps'] * 1e3:.2f} mm/s, thruster cal. "
        f"{f['avg_thruster_calibration_vel_mps'] * 1e3:.2f} mm/s, relative pos {f['relative_pos_at_planning_m']:.0f} m"
    )


if __name__ == "__main__":
    main()
