"""Start the node processes of a run, show progress, stop them cleanly, and report what happened."""

from __future__ import annotations

import ctypes
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from msgs_py.contract import SIM_CLOCK
from nodes.launch.graph import Process
from nodes.rosenv import child_env, init_rclpy

STATUS_PERIOD_S = 2.0


@dataclass
class Running:
    spec: Process
    popen: subprocess.Popen
    log_path: Path
    peak_rss_kb: int = 0
    cpu_s: float = 0.0  # user + system CPU time, last seen


@dataclass
class Outcome:
    exit_codes: dict[str, int]
    wall_s: float
    sim_s: float
    peak_rss_mb: dict[str, float] = field(default_factory=dict)
    interrupted: bool = False
    cpu_s: dict[str, float] = field(default_factory=dict)

    @property
    def failed(self) -> list[str]:
        return [n for n, rc in self.exit_codes.items() if rc != 0]


_PR_SET_PDEATHSIG = 1
_PRCTL = ctypes.CDLL(None, use_errno=True).prctl  # resolved here: the forked child only calls it


def die_with_parent() -> None:
    """In the child before exec (``preexec_fn``): SIGTERM when the parent dies, however it dies (no
    orphans). No import and no library loading between fork and exec, which could deadlock in a parent
    with threads (a Dask worker)."""
    _PRCTL(_PR_SET_PDEATHSIG, signal.SIGTERM)


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a live process (/proc/<pid>/stat fields 14 and 15)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return 0.0
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _rss_kb(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


class Supervisor:
    """Runs processes until they all exit; Ctrl-C / SIGTERM stops them (SIGINT, then SIGKILL)."""

    def __init__(
        self,
        processes: list[Process],
        log_dir: Path,
        codec,
        duration_s: float,
        quiet: bool = False,
        domain: int | None = None,
    ) -> None:
        self.specs = processes
        self.codec = codec  # msgs_py.codec.Codec of the scenario epoch: progress records, model time
        self.log_dir = log_dir
        self.duration = duration_s
        self.quiet = quiet
        self.running: list[Running] = []
        self.env = child_env({"ROS_DOMAIN_ID": str(domain)} if domain is not None else None)
        self.watermarks: dict[str, float] = {}

    def _start(self) -> None:
        env = self.env
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for spec in self.specs:
            log = self.log_dir / (spec.name.strip("/").replace("/", "_") + ".log")
            with open(log, "wb") as out:
                popen = subprocess.Popen(
                    spec.argv(sys.executable),
                    env=env,
                    stdout=out,
                    stderr=subprocess.STDOUT,
                    start_new_session=True,
                )
            self.running.append(Running(spec, popen, log))

    def _listen(self):
        """An rclpy node of the launcher's own that follows /navloop/progress for the status line."""
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        from msgs_py.contract import progress_topic
        from nodes.sim.qos import reliable_keep_all

        os.environ["ROS_DOMAIN_ID"] = self.env["ROS_DOMAIN_ID"]  # this process listens on the run's domain
        init_rclpy(args=[], signal_handler_options=SignalHandlerOptions.NO)  # our own handlers stop the run
        node = rclpy.create_node("navloop_launcher", namespace="/navloop")
        msg_type = __import__("diagnostic_msgs.msg", fromlist=["DiagnosticArray"]).DiagnosticArray

        def on_progress(data: bytes) -> None:
            rec = self.codec.from_progress(data)
            self.watermarks[rec.node] = rec.t

        for spec in self.specs:
            for name in [spec.name, *spec.speaks_for]:
                topic = progress_topic(name)
                node.create_subscription(msg_type, topic, on_progress, reliable_keep_all(), raw=True)
        return rclpy, node

    def run(self) -> Outcome:
        interrupted = False

        def stop(signum, frame):
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGTERM, stop)
        rclpy, node = self._listen()
        t0 = time.monotonic()
        self._start()
        last_status = 0.0
        try:
            while any(r.popen.poll() is None for r in self.running):
                rclpy.spin_once(node, timeout_sec=0.2)
                for r in self.running:
                    if r.popen.poll() is None:
                        r.peak_rss_kb = max(r.peak_rss_kb, _rss_kb(r.popen.pid))
                        r.cpu_s = max(r.cpu_s, _cpu_s(r.popen.pid))
                if any(r.popen.poll() not in (None, 0) for r in self.running):
                    break  # a node failed: stop the run
                if time.monotonic() - last_status > STATUS_PERIOD_S:
                    last_status = time.monotonic()
                    self._status(last_status - t0)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            self._stop_all()
            signal.signal(signal.SIGTERM, previous)
            node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()
        wall = time.monotonic() - t0
        codes = {r.spec.name: r.popen.returncode for r in self.running}
        rss = {r.spec.name: r.peak_rss_kb / 1024 for r in self.running}
        cpu = {r.spec.name: round(r.cpu_s, 2) for r in self.running}
        return Outcome(codes, wall, max(0.0, self.watermarks.get(SIM_CLOCK, 0.0)), rss, interrupted, cpu)

    def _status(self, wall: float) -> None:
        sim = self.watermarks.get(SIM_CLOCK, -1.0)
        if self.quiet or sim < 0:
            return
        lags = {n: self.watermarks[SIM_CLOCK] - w for n, w in self.watermarks.items() if n != SIM_CLOCK}
        worst = max(lags, key=lags.get) if lags else "-"
        print(
            f"sim {sim / 3600:7.2f} h of {self.duration / 3600:.2f} h | x{sim / max(wall, 1e-9):8.0f} real time"
            f" | most lagging {worst} ({lags.get(worst, 0.0):.0f} s)",
            flush=True,
        )

    def _stop_all(self) -> None:
        for r in self.running:
            if r.popen.poll() is None:
                os.killpg(r.popen.pid, signal.SIGINT)
        deadline = time.monotonic() + 15.0
        for r in self.running:
            try:
                r.popen.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(r.popen.pid, signal.SIGKILL)
                r.popen.wait()
