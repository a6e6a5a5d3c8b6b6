"""One Monte Carlo task: a case scenario on one seed, in one mode -> its report and compact time series.

``run_task`` is the one function every engine runs (a local process pool, Dask workers on this machine or
on a cluster), so a result never depends on where it ran. Modes:

- ``batch``: the models alone in this process (``nodes.launch.batch``), no ROS;
- ``ros``: the full emulation, ``navloop run`` on a ROS domain of its own (the launcher locks a free one
  per network namespace, ``nodes/launch/domain.py``), its bag read back, then deleted unless kept.

Either way the estimates are analysed by ``nodes.analysis.report.analyze`` (no plots) and the task returns
the report, the compact time series of every spacecraft (``SERIES``) and a SHA-256 digest of each
spacecraft's estimator output (times, states and the covariance's upper triangle as float64 bytes, the
content of ``geons/state``): the emulator equals the batch runner bit for bit, so the two modes' digests
are equal, and ``--verify-ros`` checks exactly that.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

MODES = ("batch", "ros")
DEFAULT_RUNNER = (sys.executable, "-m", "nodes.cli", "run")
# compact series per spacecraft: name -> unit (ErrorSeries at every estimate, the settling time included)
SERIES = {
    "t": "s",
    "pos_rss_m": "m",
    "pos_rss_sigma_m": "m",
    "vel_rss_m_s": "m/s",
    "vel_rss_sigma_m_s": "m/s",
    "clock_bias_s": "s",
    "clock_bias_sigma_s": "s",
    "clock_drift_s_s": "s/s",
    "clock_drift_rate_s_s2": "s/s^2",
    "pos_nees": "1",
}


class TaskError(RuntimeError):
    """A task that could not produce a result (the message says why and where to look)."""


@dataclass(frozen=True)
class Task:
    case: str  # the case's name
    slug: str  # its file-safe name
    seed: int
    mode: str  # "batch" | "ros"
    scenario: dict[str, Any]  # the merged case scenario
    settle_h: float | None  # analysis: hours of initial convergence left out (None: the scenario's)
    code_version: str  # of the client; a worker with other code refuses the task
    runner: tuple[str, ...] = DEFAULT_RUNNER  # ros mode: RUNNER CASE.yaml --seed N --out DIR
    keep_bags: str | None = None  # ros mode: directory (on the worker) where the run directory is kept

    @property
    def key(self) -> str:
        """The cache key: what determines the result (and nothing about where or how fast it ran)."""
        what = {
            "scenario": self.scenario,
            "seed": self.seed,
            "mode": self.mode,
            "code": self.code_version,
            "settle_h": self.settle_h,
            "runner": list(self.runner) if self.mode == "ros" and self.runner != DEFAULT_RUNNER else None,
        }
        return hashlib.sha256(json.dumps(what, sort_keys=True, default=str).encode()).hexdigest()

    @property
    def label(self) -> str:
        return f"{self.case} seed {self.seed} ({self.mode})"


@dataclass
class TaskResult:
    key: str
    case: str
    seed: int
    mode: str
    report: dict[str, Any]  # report.json of the task
    series: dict[str, np.ndarray] = field(repr=False)  # "<spacecraft>/<SERIES name>" -> array
    digest: dict[str, str] = field(default_factory=dict)  # spacecraft -> estimator-output SHA-256
    wall_s: float = 0.0
    cpu_s: float = 0.0  # of the task's process and its children
    worker: str = ""  # host:pid that ran it
    cached: bool = False  # loaded from the sweep directory, not computed in this invocation


def run_task(task: Task) -> TaskResult:
    """Run one task (in whichever process the engine chose)."""
    from nodes.sweep.cache import code_version

    if task.code_version != code_version():
        raise TaskError(
            f"{task.label}: this worker ({_worker()}) runs navloop code {code_version()[:12]}, the sweep's "
            f"client {task.code_version[:12]}: install the same navloop on every worker"
        )
    wall0, cpu0 = time.perf_counter(), _cpu_s()
    if task.mode == "batch":
        bag = batch_bag(task)
        result = _result(task, bag)
    elif task.mode == "ros":
        with tempfile.TemporaryDirectory(prefix="navloop-task-") as tmp:
            bag = _ros_bag(task, Path(tmp))
            result = _result(task, bag)
            if task.keep_bags:
                kept = Path(task.keep_bags) / task.slug / f"seed-{task.seed}"
                shutil.rmtree(kept, ignore_errors=True)
                kept.parent.mkdir(parents=True, exist_ok=True)
                shutil.move(Path(tmp) / "run", kept)
    else:
        raise TaskError(f"{task.label}: unknown mode {task.mode!r} (known: {', '.join(MODES)})")
    result.wall_s, result.cpu_s = time.perf_counter() - wall0, _cpu_s() - cpu0
    return result


def _worker() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _cpu_s() -> float:
    """CPU seconds of this process and of its finished children (a ROS task's launcher and nodes)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _result(task: Task, bag) -> TaskResult:
    from nodes.analysis.errors import errors
    from nodes.analysis.report import analyze, report_json

    settle_s = None if task.settle_h is None else task.settle_h * 3600.0
    report = analyze(bag, None, make_plots=False, jobs=1, settle_s=settle_s)
    series: dict[str, np.ndarray] = {}
    for name, s in bag.spacecraft.items():
        e = errors(s)
        columns = (
            e.t,
            e.pos_rss,
            e.pos_rss_sigma,
            e.vel_rss,
            e.vel_rss_sigma,
            e.clock[:, 0],
            e.clock_sigma[:, 0],
            e.clock[:, 1],
            e.clock[:, 2],
            e.pos_nees,
        )
        series.update({f"{name}/{k}": np.asarray(v, float) for k, v in zip(SERIES, columns, strict=True)})
    digest = {name: estimator_digest(s) for name, s in bag.spacecraft.items()}
    report = json.loads(report_json(report))  # plain JSON types: equal to what a cached copy reads back
    return TaskResult(task.key, task.case, task.seed, task.mode, report, series, digest, worker=_worker())


def estimator_digest(series) -> str:
    """SHA-256 of one spacecraft's estimator output: times, states, covariance upper triangle (float64)."""
    iu = np.triu_indices(series.est_state.shape[1])
    h = hashlib.sha256()
    for a in (series.est_t, series.est_state, series.est_cov[:, iu[0], iu[1]]):
        h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
    return h.hexdigest()


# ---- batch mode -------------------------------------------------------------------------------------
def batch_bag(task: Task):
    """The models of every spacecraft of the task, as the analysis' ``Bag`` (the records the ROS run
    records, as the analysis reads them)."""
    from nodes.analysis.bagio import Bag
    from nodes.launch.batch import run_models
    from nodes.scenario import parse_scenario

    scenario = parse_scenario(task.scenario, Path(f"{task.slug}.yaml"))
    spacecraft = {}
    for name in scenario.names:
        spacecraft[name] = run_models(scenario, name, task.seed).series(name)
    return Bag(Path(f"batch:{task.slug}/seed-{task.seed}"), scenario.epoch, task.scenario, spacecraft)


# ---- ROS mode ---------------------------------------------------------------------------------------
def _ros_bag(task: Task, tmp: Path):
    """``navloop run`` of the task in ``tmp``, its bag decoded."""
    import yaml

    from nodes.analysis.bagio import read_bag
    from nodes.rosenv import child_env

    case_yaml, run_dir, log = tmp / "case.yaml", tmp / "run", tmp / "run.log"
    case_yaml.write_text(yaml.safe_dump(task.scenario, sort_keys=False))
    env = child_env()
    env.pop("ROS_DOMAIN_ID", None)  # the launcher locks a free domain of its own for each run
    cmd = [*task.runner, str(case_yaml), "--seed", str(task.seed), "--out", str(run_dir)]
    code = run_child(cmd, log, env)
    bag = find_bag(run_dir)
    if code != 0 or bag is None:
        tail = "\n".join(log.read_text(errors="replace").splitlines()[-15:]) if log.exists() else ""
        raise TaskError(
            f"{task.label}: runner exit {code}{'' if bag else ', no bag written'} on {_worker()}; "
            + (f"the log ends:\n{tail}" if tail.strip() else "it printed nothing")
        )
    return read_bag(bag, jobs=1)


def run_child(cmd: list[str], log: Path, env: dict[str, str]) -> int:
    """Run ``cmd`` to its end, output to ``log``. If this process is interrupted (Ctrl-C, a stopping
    worker), the child gets SIGINT (the launcher then closes its bag and stops its nodes) before we go;
    it also gets SIGTERM should this process die (so a killed worker leaves no run behind), also when
    this is a worker thread that ends (``nodes.launch.children``)."""
    from nodes.launch.children import spawn

    with log.open("ab") as out:
        proc = spawn(cmd, stdout=out, stderr=subprocess.STDOUT, env=env, start_new_session=True)
    try:
        return proc.wait()
    except BaseException:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(30.0)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        raise


def find_bag(run_dir: Path) -> Path | None:
    """The bag directory a runner wrote (run_dir itself or up to two levels below), newest first."""
    metas = [m for depth in ("", "*/", "*/*/") for m in sorted(run_dir.glob(f"{depth}metadata.yaml"))]
    metas = [m for m in metas if any(m.parent.glob("*.mcap"))]
    return max(metas, key=lambda m: m.stat().st_mtime).parent if metas else None
