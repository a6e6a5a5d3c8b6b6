"""Running a sweep's tasks: cached ones reused, the others on an engine, one progress line, and
``--verify-ros``.

Tasks go out seed by seed (every case on seed 1, then on seed 2, ...), so an interrupted sweep has
comparable cases. Each result is stored as it arrives (``nodes.sweep.cache``): Ctrl-C loses only the
tasks running at that moment, and the next invocation resumes. A failing task is reported with its
error and the others go on.
"""

from __future__ import annotations

import queue
import random
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

from nodes.sweep.cache import Store, code_version
from nodes.sweep.spec import Sweep
from nodes.sweep.task import DEFAULT_RUNNER, Task, TaskResult


@dataclass
class Outcome:
    task: Task
    result: TaskResult | None = None
    error: str | None = None  # why there is no result


def make_tasks(
    sweep: Sweep,
    mode: str,
    seeds: Sequence[int] | None = None,
    runner: Sequence[str] = DEFAULT_RUNNER,
    keep_bags: str | None = None,
) -> list[Task]:
    """Every (seed, case) task of the sweep, seed-major."""
    code = code_version()
    scenarios = {c.name: sweep.scenario(c) for c in sweep.cases}
    return [
        Task(c.name, c.slug, seed, mode, scenarios[c.name], sweep.settle_h, code, tuple(runner), keep_bags)
        for seed in (seeds or sweep.seeds)
        for c in sweep.cases
    ]


def write_case_scenarios(sweep: Sweep, out: Path) -> None:
    """``OUT/<case>/case.yaml``: the merged scenario of each case (``navloop run`` it with ``--seed N``
    to look at one task in the full emulation)."""
    import yaml

    for case in sweep.cases:
        (out / case.slug).mkdir(parents=True, exist_ok=True)
        (out / case.slug / "case.yaml").write_text(yaml.safe_dump(sweep.scenario(case), sort_keys=False))


class Progress:
    """``done/total (cached) | running | failed | queued | ETA``: one line, rewritten in place on a
    terminal, one line per finished task otherwise."""

    def __init__(self, label: str, total: int, cached: int, slots: int, log: Callable[[str], None] | None):
        self.label, self.total, self.cached, self.slots = label, total, cached, slots
        self.done, self.failed = cached, 0
        self.start = time.monotonic()
        self.tty = log is None and sys.stdout.isatty()
        self.log = log or (lambda text: print(text, flush=True))
        self._last = ""

    def line(self) -> str:
        left = self.total - self.done - self.failed
        running = min(left, self.slots)
        computed = self.done + self.failed - self.cached
        elapsed = time.monotonic() - self.start
        eta = "–" if not computed else _duration(elapsed / computed * left)
        return (
            f"{self.label}: {self.done}/{self.total} done ({self.cached} cached), {running} running, "
            f"{self.failed} failed, {left - running} queued | {_duration(elapsed)} elapsed, ETA {eta}"
        )

    def show(self, note: str = "", final: bool = False) -> None:
        text = self.line() + (f" | {note}" if note else "")
        if self.tty:
            sys.stdout.write("\r" + text + "\033[K" + ("\n" if final else ""))
            sys.stdout.flush()
        elif text != self._last and (note or final):
            self.log(text)
        self._last = text


def _duration(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600} h {s % 3600 // 60:02d} min" if s >= 3600 else f"{s // 60} min {s % 60:02d} s"


def run_tasks(
    tasks: Sequence[Task], engine, store: Store, label: str, log: Callable[[str], None] | None = None
) -> list[Outcome]:
    """Results of every task, in the order given: stored ones reused, the others run on ``engine``."""
    outcomes = [Outcome(t, store.load(t)) for t in tasks]
    todo = [k for k, o in enumerate(outcomes) if o.result is None]
    progress = Progress(label, len(tasks), len(tasks) - len(todo), engine.slots, log)
    finished: queue.Queue = queue.Queue()
    try:
        for k in todo:
            engine.submit(tasks[k], lambda task, future, k=k: finished.put((k, future)))
        progress.show()
        for _ in todo:
            while True:
                try:
                    k, future = finished.get(timeout=1.0)
                    break
                except queue.Empty:
                    progress.show()
            _collect(outcomes[k], future, store, progress)
    except KeyboardInterrupt:
        progress.show("interrupted: stopping the running tasks", final=True)
        engine.interrupt()
        raise
    progress.show(final=True)
    return outcomes


def _collect(outcome: Outcome, future, store: Store, progress: Progress) -> None:
    task = outcome.task
    try:
        outcome.result = future.result()
    except Exception as exc:  # the task's own error, or the engine's (a worker lost too often)
        outcome.error = f"{type(exc).__name__}: {exc}".strip()
        progress.failed += 1
        progress.show(f"{task.label} FAILED: {outcome.error.splitlines()[0]}")
        return
    store.save(outcome.result, task)
    progress.done += 1
    progress.show(f"{task.label} in {outcome.result.wall_s:.1f} s on {outcome.result.worker}")


# ---- --verify-ros -----------------------------------------------------------------------------------
def verification_sample(tasks: Sequence[Task], k: int) -> list[Task]:
    """``k`` of the batch tasks, drawn at random but reproducibly (the same ones on every rerun)."""
    return sorted(random.Random(0).sample(list(tasks), min(k, len(tasks))), key=tasks.index)


def verify(batch: Sequence[Outcome], ros: Sequence[Outcome]) -> list[dict]:
    """Per sampled task: does the ROS run's estimator output equal the batch run's, byte for byte?"""
    checks = []
    for b, r in zip(batch, ros, strict=True):
        entry = {"case": b.task.case, "seed": b.task.seed, "equal": False, "error": None, "spacecraft": {}}
        if b.result is None or r.result is None:
            entry["error"] = f"no {'batch' if b.result is None else 'ROS'} result: {b.error or r.error}"
        else:
            for name, digest in b.result.digest.items():
                other = r.result.digest.get(name)
                entry["spacecraft"][name] = {"batch": digest, "ros": other, "equal": digest == other}
            entry["equal"] = bool(entry["spacecraft"]) and all(
                s["equal"] for s in entry["spacecraft"].values()
            ) and set(r.result.digest) == set(b.result.digest)  # fmt: skip
            if not entry["equal"]:
                entry["error"] = "estimator output differs" + _first_difference(b.result, r.result)
        checks.append(entry)
    return checks


def _first_difference(a: TaskResult, b: TaskResult) -> str:
    """Where the compact series first differ (a hint for the reader; the digests decide)."""
    import numpy as np

    for key, x in a.series.items():
        y = b.series.get(key)
        if y is None or len(y) != len(x):
            return f": {key} has {len(x)} vs {None if y is None else len(y)} values"
        diff = np.flatnonzero(x != y)
        if len(diff):
            t = a.series[key.split("/")[0] + "/t"][diff[0]]
            return f": {key} first differs at t = {t / 3600:.3f} h ({x[diff[0]]!r} vs {y[diff[0]]!r})"
    return ""
