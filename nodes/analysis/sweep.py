"""Sensitivity sweeps: one base scenario, several cases overriding its fields, each run and analysed.

Sweep file (YAML)::

    name: table5_clock                 # optional (default: the file's stem)
    base: ../phase2b_30km_mms1.yaml    # the base scenario, relative to the sweep file
    seed: 1                            # --seed of every case (default: each case scenario's own)
    spacecraft: mms1                   # whose maxima the summary and bar charts show (default: first)
    settle_h: 1.0                      # analyze --settle-h (default: the scenario's analysis.settle_s)
    cases:
      - name: baseline                 # unique; the case directory is this name made file-safe
        set: {}                        # dotted path -> value, merged into the base scenario
      - name: "h-2*100"
        set: {uso_clock.case: "h-2*100"}

A dotted path walks mappings by key and lists by index or, for lists of mappings with a ``name``, by
name (``spacecraft.mms1.burns.0.thrust_n``); missing mapping levels are created; a mapping value merges
into a mapping target. Each case gets ``OUT/<case>/case.yaml`` (the merged scenario), runs as
``<runner> case.yaml --seed N --out OUT/<case>/run`` (default runner: ``navloop run``, which locks a
free ROS domain per run; with a domain base each parallel slot gets ``ROS_DOMAIN_ID`` = base + slot), writes ``run.log`` and, on success, ``run.ok``; then ``navloop analyze`` writes
``OUT/<case>/analysis/report.json``. A case with ``run.ok`` and a report is not rerun (resume); a case
with ``run.ok`` but no report is only analysed; anything else is run afresh. A failing case is reported
and the others go on. The summary is ``OUT/sweep.json`` + ``OUT/sweep.md`` + bar charts (seed 000,
Figures 12-14 and 19).
"""

from __future__ import annotations

import copy
import json
import os
import queue
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

SCHEMA = "navloop-sweep/1"
DEFAULT_RUNNER = (sys.executable, "-m", "nodes.cli", "run")
_ANALYZE = (sys.executable, "-m", "nodes.analysis.analyze_command")


class SweepError(ValueError):
    """A bad sweep file: the message names the file, the field and the problem."""


@dataclass(frozen=True)
class Case:
    name: str
    overrides: dict[str, Any]

    @property
    def slug(self) -> str:
        return re.sub(r"[^A-Za-z0-9_-]", "_", self.name)


@dataclass
class Sweep:
    path: Path
    name: str
    base_path: Path
    base: dict[str, Any]
    cases: list[Case]
    seed: int | None = None
    spacecraft: str | None = None
    settle_h: float | None = None  # None: the case scenario's analysis.settle_s


@dataclass
class CaseResult:
    case: Case
    status: str = "pending"  # done | failed | analysis_failed
    resumed: bool = False
    wall_s: float = 0.0
    error: str | None = None
    report: dict[str, Any] | None = field(default=None, repr=False)


# ---- the sweep file ---------------------------------------------------------------------------------
def load_sweep(path: str | Path) -> Sweep:
    path = Path(path)

    def fail(where: str, problem: str) -> SweepError:
        return SweepError(f"{path}: {where}: {problem}")

    try:
        spec = yaml.safe_load(path.read_text())
    except OSError as exc:
        raise SweepError(f"{path}: cannot read: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise SweepError(f"{path}: malformed YAML: {exc}") from None
    if not isinstance(spec, dict):
        raise fail("(top level)", "expected a mapping with 'base' and 'cases'")
    known = ("name", "base", "seed", "spacecraft", "settle_h", "cases", "description")
    unknown = set(spec) - set(known)
    if unknown:
        raise fail(sorted(unknown)[0], f"unknown field (known: {', '.join(known)})")
    if not isinstance(spec.get("base"), str):
        raise fail("base", "required: the base scenario's path, relative to the sweep file")
    base_path = (path.parent / spec["base"]).resolve()
    try:
        base = yaml.safe_load(base_path.read_text())
    except OSError as exc:
        raise fail("base", f"{spec['base']!r}: cannot read {base_path}: {exc.strerror}") from None
    if not isinstance(base, dict):
        raise fail("base", f"{base_path} is not a scenario mapping")
    seed = spec.get("seed")
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or seed < 0):
        raise fail("seed", f"{seed!r}: must be an integer >= 0")
    settle = spec.get("settle_h")
    if settle is not None and (
        isinstance(settle, bool) or not isinstance(settle, int | float) or not settle >= 0
    ):
        raise fail("settle_h", f"{settle!r}: must be a number of hours >= 0")
    cases_spec = spec.get("cases")
    if not isinstance(cases_spec, list) or not cases_spec:
        raise fail("cases", "required: a non-empty list of {name, set}")
    cases, slugs = [], set()
    for i, entry in enumerate(cases_spec):
        if not isinstance(entry, dict) or not isinstance(entry.get("name"), str) or not entry["name"]:
            raise fail(f"cases[{i}]", "each case needs a non-empty 'name'")
        overrides = entry.get("set") or {}
        if not isinstance(overrides, dict) or set(entry) - {"name", "set", "description"}:
            raise fail(
                f"cases[{i}] ({entry['name']})", "a case holds 'name', 'set' (a mapping) and 'description'"
            )
        case = Case(entry["name"], overrides)
        if case.slug in slugs:
            raise fail(
                f"cases[{i}].name", f"{case.name!r} clashes with another case's directory {case.slug!r}"
            )
        slugs.add(case.slug)
        try:
            case_scenario(base, case)
        except KeyError as exc:
            raise fail(f"cases[{i}] ({case.name}).set", exc.args[0]) from None
        cases.append(case)
    name = spec.get("name") or path.stem
    settle = None if settle is None else float(settle)
    return Sweep(path, str(name), base_path, base, cases, seed, spec.get("spacecraft"), settle)


def set_path(mapping: dict[str, Any], dotted: str, value: Any) -> None:
    """Set ``dotted`` (see the module docstring) in ``mapping`` in place; KeyError naming the problem."""
    parts = dotted.split(".")
    node: Any = mapping
    for k, part in enumerate(parts):
        last = k == len(parts) - 1
        where = ".".join(parts[: k + 1])
        if isinstance(node, list):
            index = _list_index(node, part, where)
            if last:
                node[index] = _merged(node[index], value)
            node = node[index]
        elif isinstance(node, dict):
            if last:
                node[part] = _merged(node.get(part), value)
            else:
                node = node.setdefault(part, {})
        else:
            raise KeyError(
                f"{dotted}: {'.'.join(parts[:k])} is a {type(node).__name__}, not a mapping or list"
            )


def _list_index(items: list, part: str, where: str) -> int:
    if re.fullmatch(r"\d+", part):
        if int(part) >= len(items):
            raise KeyError(f"{where}: index {part} is beyond the list's {len(items)} entries")
        return int(part)
    for i, item in enumerate(items):
        if isinstance(item, dict) and item.get("name") == part:
            return i
    raise KeyError(f"{where}: no list entry named {part!r}")


def _merged(old: Any, new: Any) -> Any:
    if isinstance(old, Mapping) and isinstance(new, Mapping):
        out = dict(old)
        for key, value in new.items():
            out[key] = _merged(out.get(key), value)
        return out
    return copy.deepcopy(new)


def case_scenario(base: dict[str, Any], case: Case) -> dict[str, Any]:
    """The base scenario with the case's overrides applied (and a case-specific name)."""
    out = copy.deepcopy(base)
    for dotted, value in case.overrides.items():
        set_path(out, str(dotted), value)
    out["name"] = f"{base.get('name', 'case')}-{case.slug}"
    return out


# ---- running ----------------------------------------------------------------------------------------
def find_bag(run_dir: Path) -> Path | None:
    """The bag directory the runner wrote (run_dir itself or below it), newest first."""
    metas = sorted(run_dir.glob("metadata.yaml")) + sorted(run_dir.glob("*/metadata.yaml"))
    metas += sorted(run_dir.glob("*/*/metadata.yaml"))
    metas = [m for m in metas if any(m.parent.glob("*.mcap"))]
    return max(metas, key=lambda m: m.stat().st_mtime).parent if metas else None


class Runner:
    """Runs the cases of a sweep: ``jobs`` at a time, each on its own ROS domain."""

    def __init__(
        self,
        sweep: Sweep,
        out: Path,
        jobs: int,
        runner: Sequence[str] = DEFAULT_RUNNER,
        domain_base: int | None = None,
        log=None,
    ) -> None:
        self.sweep, self.out, self.jobs = sweep, Path(out), max(1, jobs)
        self.runner = list(runner)
        if domain_base is not None and not 0 <= domain_base <= 232 - (self.jobs - 1):
            raise SweepError(
                f"--domain-base {domain_base}: domains {domain_base}..{domain_base + self.jobs - 1} "
                "must lie in 0..232"
            )
        self.domain_base = domain_base
        self._slots: queue.Queue[int] = queue.Queue()  # one per parallel case
        for slot in range(self.jobs):
            self._slots.put(slot)
        self._children: dict[int, subprocess.Popen] = {}
        self._lock = threading.Lock()
        self._done = 0
        self.log = log or (lambda text: print(text, flush=True))

    def _spawn(self, cmd: list[str], log_path: Path, env: dict[str, str]) -> int:
        with log_path.open("a") as logf:
            proc = subprocess.Popen(
                cmd, stdout=logf, stderr=subprocess.STDOUT, env=env, start_new_session=True
            )
            with self._lock:
                self._children[proc.pid] = proc
            try:
                return proc.wait()
            finally:
                with self._lock:
                    self._children.pop(proc.pid, None)

    def stop_children(self) -> None:
        """Ask every running child to stop (SIGINT: the launcher closes its bag), then kill stragglers."""
        with self._lock:
            procs = list(self._children.values())
        for p in procs:
            p.send_signal(signal.SIGINT)
        deadline = time.monotonic() + 20.0
        for p in procs:
            try:
                p.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)

    def _env(self, slot: int) -> dict[str, str]:
        """The child environment: safe discovery defaults and the slot's ROS domain. Without a domain
        base, no ROS_DOMAIN_ID at all, so that ``navloop run`` locks a free domain of its own for each case
        (nodes/launch/domain.py); an inherited one would put every case on the same domain."""
        from nodes.rosenv import child_env

        env = child_env()
        env.pop("ROS_DOMAIN_ID", None)
        if self.domain_base is not None:
            env["ROS_DOMAIN_ID"] = str(self.domain_base + slot)
        return env

    def run_case(self, case: Case) -> CaseResult:
        """Run (unless already done) and analyse one case."""
        res = CaseResult(case)
        cdir = self.out / case.slug
        cdir.mkdir(parents=True, exist_ok=True)
        report_path = cdir / "analysis" / "report.json"
        start = time.monotonic()
        if (cdir / "run.ok").exists() and report_path.exists():
            res.status, res.resumed = "done", True
            res.report = json.loads(report_path.read_text())
            self._progress(case, "done earlier: skipped (resume)")
            return res
        slot = self._slots.get()
        try:
            env = self._env(slot)
            bag = find_bag(cdir / "run") if (cdir / "run.ok").exists() else None
            res.resumed = bag is not None
            if bag is None:
                bag, res.error = self._run(case, cdir, env)
                if bag is None:
                    res.status = "failed"
                    return res
            res.error = self._analyse(bag, cdir, env)
            if res.error:
                res.status = "analysis_failed"
                return res
            res.status, res.report = "done", json.loads(report_path.read_text())
            return res
        finally:
            self._slots.put(slot)
            res.wall_s = time.monotonic() - start
            if res.status != "pending":
                failure = f": {res.error}" if res.error else ""
                self._progress(case, f"{res.status} in {res.wall_s:.1f} s{failure}")

    def _run(self, case: Case, cdir: Path, env: dict[str, str]) -> tuple[Path | None, str | None]:
        """A fresh run of the case: (bag, None) or (None, what went wrong)."""
        run_dir = cdir / "run"
        shutil.rmtree(run_dir, ignore_errors=True)
        (cdir / "run.ok").unlink(missing_ok=True)
        case_yaml = cdir / "case.yaml"
        case_yaml.write_text(yaml.safe_dump(case_scenario(self.sweep.base, case), sort_keys=False))
        cmd = [*self.runner, str(case_yaml)]
        cmd += ["--seed", str(self.sweep.seed)] if self.sweep.seed is not None else []
        cmd += ["--out", str(run_dir)]
        domain = env.get("ROS_DOMAIN_ID")
        self._progress(case, f"running on ROS domain {domain}" if domain else "running (own free ROS domain)")
        code = self._spawn(cmd, cdir / "run.log", env)
        bag = find_bag(run_dir)
        if code != 0 or bag is None:
            return None, f"runner exit {code}{'' if bag else ', no bag written'}; see {cdir / 'run.log'}"
        (cdir / "run.ok").write_text(json.dumps({"bag": str(bag.relative_to(cdir)), "cmd": cmd}) + "\n")
        return bag, None

    def _analyse(self, bag: Path, cdir: Path, env: dict[str, str]) -> str | None:
        """``navloop analyze`` of the case's bag; None, or what went wrong."""
        out = cdir / "analysis"
        cmd = [*_ANALYZE, str(bag), "--out", str(out), "--jobs", "1"]
        if self.sweep.settle_h is not None:
            cmd += ["--settle-h", str(self.sweep.settle_h)]
        code = self._spawn(cmd, cdir / "analyze.log", env)
        if code != 0 or not (out / "report.json").exists():
            return f"analyze exit {code}; see {cdir / 'analyze.log'}"
        return None

    def _progress(self, case: Case, text: str) -> None:
        with self._lock:
            final = not text.startswith("running")
            self._done += final
            self.log(f"[{self._done}/{len(self.sweep.cases)}] {case.name}: {text}")

    def run(self) -> list[CaseResult]:
        with ThreadPoolExecutor(self.jobs) as pool:
            futures = [pool.submit(self.run_case, c) for c in self.sweep.cases]
            try:
                return [f.result() for f in futures]
            except KeyboardInterrupt:
                for f in futures:
                    f.cancel()
                self.stop_children()
                raise


# ---- summary ----------------------------------------------------------------------------------------
_AFTER = "max_after_last_maneuver"
_MAXIMA = (  # sweep.json key, where in report.json's spacecraft entry, chart title, y label, scale, file
    (
        "max_clock_bias_s",
        ("max", "clock_bias_s"),
        "maximum clock bias error",
        "µs",
        1e6,
        "max_clock_bias.png",
    ),
    ("max_pos_rss_m", ("max", "pos_rss_m"), "maximum RSS position error", "m", 1.0, "max_position.png"),
    ("max_vel_rss_m_s", ("max", "vel_rss_m_s"), "maximum RSS velocity error", "m/s", 1.0, "max_velocity.png"),
    (
        "max_pos_rss_after_last_maneuver_m",
        (_AFTER, "pos_rss_m"),
        "maximum RSS position error after the last maneuver",
        "m",
        1.0,
        "max_position_after_last_maneuver.png",
    ),
    (
        "max_vel_rss_after_last_maneuver_m_s",
        (_AFTER, "vel_rss_m_s"),
        "maximum RSS velocity error after the last maneuver",
        "m/s",
        1.0,
        "max_velocity_after_last_maneuver.png",
    ),
)


def _dig(d: Any, path: Sequence[str]) -> Any:
    for key in path:
        d = d.get(key) if isinstance(d, dict) else None
    return d


def _case_summary(sweep: Sweep, res: CaseResult) -> dict[str, Any]:
    entry: dict[str, Any] = {
        "name": res.case.name,
        "dir": res.case.slug,
        "overrides": res.case.overrides,
        "status": res.status,
        "resumed": res.resumed,
        "wall_s": round(res.wall_s, 3),
        "error": res.error,
    }
    rep = res.report
    if rep is None:
        return entry
    sc = sweep.spacecraft if sweep.spacecraft in rep["spacecraft"] else next(iter(rep["spacecraft"]), None)
    entry["spacecraft"] = sc
    for key, where, *_ in _MAXIMA:
        entry[key] = _dig(rep["spacecraft"].get(sc), where)
    entry["after_maneuver"] = _dig(rep["spacecraft"].get(sc), (_AFTER, "after"))
    entry["verdicts"] = {v["id"]: v["passed"] for v in rep["verdicts"]}
    entry["report"] = f"{res.case.slug}/analysis/report.json"
    return entry


def summarize(sweep: Sweep, results: list[CaseResult], out: Path, wall_s: float, jobs: int) -> dict[str, Any]:
    """Write sweep.json, sweep.md and the bar charts; returns the summary."""
    from nodes.analysis import plots

    cases = [_case_summary(sweep, r) for r in results]
    summary = {
        "schema": SCHEMA,
        "name": sweep.name,
        "sweep_file": str(sweep.path),
        "base": str(sweep.base_path),
        "seed": sweep.seed,
        "settle_h": sweep.settle_h,
        "jobs": jobs,
        "wall_s": round(wall_s, 3),
        "cases": cases,
        "plots": [],
    }
    labels = [c["name"] for c in cases]
    for key, _, title, unit, scale, fname in _MAXIMA:
        values = [None if _dig(c, (key, "value")) is None else c[key]["value"] * scale for c in cases]
        if any(v is not None for v in values):
            ylabel = f"{title.split(' after')[0].removeprefix('maximum ')} ({unit})"
            plots.bars(labels, values, ylabel, f"{sweep.name}: {title}", out / fname)
            summary["plots"].append(fname)
    (out / "sweep.json").write_text(json.dumps(summary, indent=2) + "\n")
    (out / "sweep.md").write_text(sweep_markdown(summary))
    return summary


def sweep_markdown(summary: dict[str, Any]) -> str:
    ids = ("clock_bias", "mean_sma", "relative_position", "relative_prediction")
    mark = {True: "pass", False: "**FAIL**", None: "n/a"}
    lines = [
        f"# Sweep {summary['name']}",
        "",
        f"Base scenario `{summary['base']}`; {len(summary['cases'])} cases, {summary['jobs']} in parallel, "
        f"{summary['wall_s']:.0f} s wall.",
        "",
        "| case | status | max clock bias (µs) @ h | max RSS pos (m) @ h | max RSS vel (m/s) @ h "
        "| after the last maneuver: max RSS pos (m) @ h, vel (m/s) @ h | clock | mean SMA | rel. pos | rel. pred |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]

    def at(q: dict | None, scale: float = 1.0) -> str:
        return "–" if not q or q["value"] is None else f"{q['value'] * scale:.4g} @ {q['t_h']:.2f}"

    for c in summary["cases"]:
        status = c["status"] + (" (resumed)" if c["resumed"] else "")
        verdicts = c.get("verdicts") or {}
        cells = " | ".join(mark[verdicts.get(i)] if verdicts else "–" for i in ids)
        lines.append(
            f"| {c['name']} | {status} | {at(c.get('max_clock_bias_s'), 1e6)} | {at(c.get('max_pos_rss_m'))} "
            f"| {at(c.get('max_vel_rss_m_s'))} "
            f"| {at(c.get('max_pos_rss_after_last_maneuver_m'))}, {at(c.get('max_vel_rss_after_last_maneuver_m_s'))} "
            f"| {cells} |"
        )
    errors = [f"- {c['name']}: {c['error']}" for c in summary["cases"] if c["error"]]
    if errors:
        lines += ["", "Failures:", "", *errors]
    if summary["plots"]:
        lines += ["", *[f"![{p}]({p})" for p in summary["plots"]]]
    return "\n".join(lines) + "\n"
