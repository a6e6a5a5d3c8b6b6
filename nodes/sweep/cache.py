"""Task results kept in the sweep directory, keyed by what determines them.

A task's key (``Task.key``) hashes the merged case scenario, the seed, the mode, the analysis settling
time and the code version; a stored result is reused only when its key matches, so rerunning a sweep
resumes it, changing one case reruns only that case's tasks, and changing navloop's code reruns
everything. The code version hashes the source and data files of the ``nodes`` and ``msgs_py`` packages
and the numpy and scipy versions: a stale result can never pass for a fresh one.

Layout: ``OUT/<case>/<mode>/seed-<N>/`` holds ``report.json``, ``series.npz`` (the compact time series)
and ``task.json`` (key, digests, timings; written last, so a directory without it is no result).
"""

from __future__ import annotations

import functools
import hashlib
import json
import shutil
from pathlib import Path

import numpy as np

from nodes.sweep.task import Task, TaskResult

_PACKAGES = ("nodes", "msgs_py")
_SUFFIXES = {".py", ".txt", ".dat", ".json", ".csv", ".cof", ".yaml", ".xml"}


@functools.cache
def code_version() -> str:
    """SHA-256 of navloop's code as installed in this process (and of numpy's and scipy's versions)."""
    import importlib

    import scipy

    h = hashlib.sha256(f"numpy {np.__version__} scipy {scipy.__version__}\n".encode())
    for package in _PACKAGES:
        root = Path(importlib.import_module(package).__file__).parent
        for path in sorted(root.rglob("*")):
            if path.suffix in _SUFFIXES and "__pycache__" not in path.parts and path.is_file():
                h.update(f"{package}/{path.relative_to(root).as_posix()}\n".encode())
                h.update(path.read_bytes())
    return h.hexdigest()


class Store:
    def __init__(self, out: Path) -> None:
        self.out = Path(out)

    def directory(self, task: Task) -> Path:
        return self.out / task.slug / task.mode / f"seed-{task.seed}"

    def load(self, task: Task) -> TaskResult | None:
        """The stored result of ``task``, or None (none stored, another key, or unreadable)."""
        d = self.directory(task)
        try:
            meta = json.loads((d / "task.json").read_text())
            if meta.get("key") != task.key:
                return None
            report = json.loads((d / "report.json").read_text())
            with np.load(d / "series.npz") as z:
                series = {k: z[k] for k in z.files}
        except (OSError, ValueError, KeyError):
            return None
        return TaskResult(
            task.key, task.case, task.seed, task.mode, report, series, meta["digest"],
            meta["wall_s"], meta["cpu_s"], meta["worker"], cached=True,
        )  # fmt: skip

    def save(self, result: TaskResult, task: Task) -> Path:
        """Write a result (into a fresh directory, task.json last)."""
        d = self.directory(task)
        tmp = d.with_name(d.name + ".partial")
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir(parents=True)
        (tmp / "report.json").write_text(json.dumps(result.report, indent=1) + "\n")
        np.savez_compressed(tmp / "series.npz", **result.series)
        meta = {
            "key": result.key,
            "case": result.case,
            "seed": result.seed,
            "mode": result.mode,
            "digest": result.digest,
            "wall_s": round(result.wall_s, 3),
            "cpu_s": round(result.cpu_s, 3),
            "worker": result.worker,
        }
        (tmp / "task.json").write_text(json.dumps(meta, indent=1) + "\n")
        shutil.rmtree(d, ignore_errors=True)
        tmp.rename(d)
        return d
