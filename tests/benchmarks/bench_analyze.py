"""Benchmark: ``navloop analyze`` on a four-spacecraft, 6-day synthetic bag of realistic size.

Truth at 10 s (odom + clock), estimates at 30 s (geons/state + geons/odom), pseudoranges and residuals
every 30 s (0-12 SVs), /clock, two maneuvers per spacecraft on gnc/accel and truth/thrust. The bag is
built once and kept in the cache directory (first argument, default /tmp/navloop_bench_analyze). The
target is <= 20 s for decoding + analysis + plots (issue 7). Run: python tests/benchmarks/bench_analyze.py
"""

from __future__ import annotations

import os
import resource
import shutil
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "support"))  # the synthetic bag writer

from synthetic import SyntheticSpacecraft, kepler_states, write_bag

from nodes.analysis.bagio import read_bag
from nodes.analysis.report import analyze
from nodes.astro.constants import MU_EARTH, RE
from nodes.astro.time import Epoch

DAYS = 6.0
EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "GPS")


def build(path: Path) -> None:
    rp, ra = 1.2 * RE, 25.0 * RE
    a, e = (rp + ra) / 2, (ra - rp) / (ra + rp)
    n = np.sqrt(MU_EARTH / a**3)
    t_truth = np.arange(0.0, DAYS * 86400.0 + 1.0, 10.0)
    t_est = np.arange(0.0, DAYS * 86400.0 - 30.0, 30.0) + 3.6343e-3
    rng = np.random.default_rng(7)
    craft = []
    for k in range(4):
        el = (a, e, 0.5 + 2e-5 * k, 0.2, 0.3 + 1e-5 * k, -15.0 * k * n)
        x = np.zeros((len(t_est), 9))
        x[:, :6] = kepler_states(t_est, *el)
        x[:, :3] += 30.0 * np.sin(t_est[:, None] / 7000.0 + rng.uniform(0, 6, 3))
        x[:, 3:6] += 1e-3 * np.sin(t_est[:, None] / 5000.0 + rng.uniform(0, 6, 3))
        x[:, 6] = 3.6343e-3 + 50e-6 * np.sin(t_est / 9000.0)  # the truth bias is 3.6343 ms
        radius = np.linalg.norm(x[:, :3], axis=1) / RE
        n_sv = np.where(radius > 15, 0, np.clip((12 - radius).astype(int), 0, 12))
        burns = np.concatenate([np.arange(d * 86400.0, d * 86400.0 + 600.0, 10.0) for d in (1.6, 3.9)])
        cov = np.diag([30.0**2] * 3 + [1e-3**2] * 3 + [1e-12, 1e-22, 1e-32])
        craft.append(
            SyntheticSpacecraft(
                f"mms{k + 1}",
                t_truth,
                kepler_states(t_truth, *el),
                np.tile([3.6343e-3, 0.0, 0.0], (len(t_truth), 1)),
                t_est,
                x,
                cov,
                n_sv=n_sv,
                accel_t=burns,
                accel=np.tile([2e-3, 0.0, 0.0], (len(burns), 1)),
            )
        )
    write_bag(path, EPOCH, {"name": "bench_4sc_6d"}, craft)


def _cpu() -> float:
    """User + system CPU seconds of this process and its finished children."""
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def main() -> int:
    cache = Path(sys.argv[1] if len(sys.argv) > 1 else "/tmp/navloop_bench_analyze")
    bag = cache / "bag"
    if not (bag / "metadata.yaml").exists():
        shutil.rmtree(cache, ignore_errors=True)
        cache.mkdir(parents=True)
        t0 = time.perf_counter()
        build(bag)
        print(f"built the bag in {time.perf_counter() - t0:.1f} s (cached in {cache})")
    size = sum(f.stat().st_size for f in bag.iterdir()) / 1e6
    cpu0 = _cpu()
    t0 = time.perf_counter()
    data = read_bag(bag)
    t1 = time.perf_counter()
    report = analyze(data, cache / "out")
    t2 = time.perf_counter()
    n_msgs = sum(data.counts.values())
    print(f"bag: {size:.0f} MB, {n_msgs} messages decoded, {os.cpu_count()} cores")
    print(f"decode {t1 - t0:.1f} s, analysis + predictions + {len(report['plots'])} plots {t2 - t1:.1f} s")
    print(f"analyze total {t2 - t0:.1f} s (target <= 20 s); {len(report['predictions'])} pair predictions")
    load = os.getloadavg()[0]
    print(f"CPU {_cpu() - cpu0:.1f} s (this process and its workers); load average {load:.1f} on the machine")
    return 0


if __name__ == "__main__":
    sys.exit(main())
