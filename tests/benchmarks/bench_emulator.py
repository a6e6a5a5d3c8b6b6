"""Emulator speed: a scenario run end to end (``navloop run``), against its models run alone.

    python tests/benchmarks/bench_emulator.py [--baseline CHECKOUT] [--compose SCOPE] [SCENARIO ...]
    (default: the MMS1 and the formation baseline)

Prints wall time, simulated-time speed-up, messages per second, peak memory, and per node the split of
its process's CPU time as the node measured it (``nodes.sim.cpu``: start-up, models, codec, flow
control, recorder, middleware) with the launcher's own; then the emulator's overhead: the share of the
run's CPU time that is not the models' own compute, from the nodes' own timers and from the models run
alone (``nodes.launch.batch``, for every spacecraft). The machine's load average is printed with it.

``--baseline CHECKOUT`` first runs each scenario with the code of another checkout (e.g. a worktree of
main; same Python environment), and prints its wall time, CPU and memory (a checkout without the nodes'
CPU split shows the launcher's 2-s samples of each process), so that before and after are measured
back to back under the same load. ``--compose SCOPE`` runs this checkout's nodes composed
(``navloop run --compose SCOPE``; the baseline as it runs by default).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))

from nodes.launch.batch import run_models  # noqa: E402
from nodes.scenario import load_scenario  # noqa: E402
from nodes.sim.cpu import PARTS  # noqa: E402

DEFAULT = ["scenarios/phase2b_30km_mms1.yaml", "scenarios/phase2b_30km.yaml"]


def split_table(split: dict[str, dict[str, float]]) -> list[str]:
    """One line per process and a total line: CPU seconds per part (``nodes.sim.cpu``)."""
    head = f"  {'cpu s':<22} " + " ".join(f"{p:>10}" for p in (*PARTS, "total"))
    rows, sums = [head], dict.fromkeys((*PARTS, "total"), 0.0)
    for name, parts in sorted(split.items()):
        rows.append(f"  {name:<22} " + " ".join(f"{parts.get(p, 0.0):10.2f}" for p in sums))
        for p in sums:
            sums[p] += parts.get(p, 0.0)
    total = sums["total"] or 1.0
    rows.append(f"  {'all':<22} " + " ".join(f"{sums[p]:10.2f}" for p in sums))
    rows.append(f"  {'share':<22} " + " ".join(f"{100 * sums[p] / total:9.0f}%" for p in sums))
    return rows


def navloop_run(checkout: Path, path: str, *options: str) -> dict:
    """``navloop run`` of a scenario with the code of ``checkout``; its run.json."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        cmd = [
            sys.executable,
            "-m",
            "nodes.cli",
            "run",
            str(ROOT / path),
            "--out",
            str(out),
            "--quiet",
            *options,
        ]
        subprocess.run(cmd, check=True, cwd=checkout, stdout=subprocess.DEVNULL)
        return json.loads((out / "run.json").read_text())


def summary(run: dict) -> str:
    rss = run["peak_rss_mb"]
    return (
        f"wall {run['wall_s']:.1f} s, x{run['speed_up']:.0f} real time, {run['messages_recorded']} messages "
        f"({run['messages_recorded'] / run['wall_s']:.0f}/s), peak RSS {sum(rss.values()):.0f} MB "
        f"over {len(rss)} processes (largest {max(rss.values()):.0f} MB)"
    )


def baseline(checkout: Path, path: str) -> None:
    load = os.getloadavg()[0]
    run = navloop_run(checkout, path)
    split = run.get("cpu_split")
    cpu = sum(s["total"] for s in split.values()) if split else sum(run["cpu_s"].values())
    print(f"== before ({checkout}): {path}, load average {load:.1f} -> {os.getloadavg()[0]:.1f}")
    print(f"{summary(run)}; CPU {cpu:.1f} s")
    if split:
        print("\n".join(split_table(split)))


def bench(path: str, *options: str) -> None:
    scenario = load_scenario(ROOT / path)
    load = os.getloadavg()
    run = navloop_run(ROOT, path, *options)
    models = {sc: run_models(scenario, sc).seconds for sc in scenario.names}
    model_cpu = sum(sum(s.values()) for s in models.values())
    split = run["cpu_split"]
    run_cpu = sum(s["total"] for s in split.values())
    timed_models = sum(s.get("models", 0.0) for s in split.values())
    print(
        f"== {path}: {len(scenario.names)} spacecraft, {scenario.duration_s / 86400:.1f} days {' '.join(options)}"
    )
    print(f"load average before the run {load[0]:.1f}, after {os.getloadavg()[0]:.1f}")
    print(summary(run))
    print("\n".join(split_table(split)))
    print(
        f"models alone: {model_cpu:.2f} s CPU ({json.dumps({k: round(v, 2) for s in models.values() for k, v in s.items()})})"
    )
    print(
        f"CPU outside the models: {100 * (1 - timed_models / run_cpu):.0f} % of {run_cpu:.1f} s (the nodes' timers), "
        f"{100 * (1 - model_cpu / run_cpu):.0f} % (the models alone)"
    )


if __name__ == "__main__":
    args = sys.argv[1:]
    before = None
    if args[:1] == ["--baseline"]:
        before, args = Path(args[1]).resolve(), args[2:]
    options = []
    if args[:1] == ["--compose"]:
        options, args = args[:2], args[2:]
    for p in args or DEFAULT:
        if before is not None:
            baseline(before, p)
        bench(p, *options)
