"""Start the node processes of a run, show progress, watch for stalls, stop them cleanly, report.

Every child dies with the launcher (``nodes.launch.children``) and holds the run's domain lock, so a
domain is free again only when the last process of its run is gone. A stall watchdog
(``nodes.launch.watchdog``) names the node that could advance and has not for ``stall_s``: a stopped
process (SIGSTOP, a debugger) is reported and waited for, a running one stops the run. After the run,
the Fast DDS shared-memory files its nodes left behind (a node killed with SIGKILL cannot remove its
own) are removed.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from msgs_py.contract import SIM_CLOCK
from nodes.launch import shm
from nodes.launch.children import spawn
from nodes.launch.graph import Process, external_outputs
from nodes.launch.watchdog import STALL_S, Watchdog
from nodes.rosenv import child_env, create_node, init_rclpy
from nodes.sim.cpu import CPU_FILE_VAR, read_split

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
    stalled: list[str] = field(default_factory=list)  # one line per stalled node
    cpu_split: dict[str, dict[str, float]] = field(default_factory=dict)  # per node (nodes.sim.cpu)

    @property
    def failed(self) -> list[str]:
        return [n for n, rc in self.exit_codes.items() if rc != 0]


def _proc_stat(pid: int) -> list[str]:
    """/proc/<pid>/stat fields after the command name (field 3, the state, first)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return []


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a live process (/proc/<pid>/stat fields 14 and 15)."""
    fields = _proc_stat(pid)
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK") if fields else 0.0


def _stopped(pid: int) -> bool:
    """Stopped by a signal (T) or by a debugger (t)."""
    fields = _proc_stat(pid)
    return bool(fields) and fields[0] in ("T", "t")


def _rss_kb(pid: int) -> int:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
    except OSError:
        pass
    return 0


def log_name(node: str, suffix: str = ".log") -> str:
    return node.strip("/").replace("/", "_") + suffix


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
        stall_s: float = STALL_S,
        lock_fd: int | None = None,
    ) -> None:
        self.specs = [p for p in processes if not p.external and not p.remote]
        self.external = [p for p in processes if p.external]
        self.remote = [p for p in processes if p.remote]  # started by another host: followed, not started
        self.readers = {
            t: sum(t in n.subscribes for p in processes for n in p.nodes())
            for p in self.external
            for t in p.subscribes
        }
        self.codec = codec  # msgs_py.codec.Codec of the scenario epoch: progress records, model time
        self.log_dir = log_dir
        self.duration = duration_s
        self.quiet = quiet
        self.running: list[Running] = []
        self.env = child_env({"ROS_DOMAIN_ID": str(domain)} if domain is not None else None)
        self.pass_fds = (lock_fd,) if lock_fd is not None else ()
        self.watermarks: dict[str, float] = {}
        self.stall_s = stall_s
        self.watchdog = Watchdog(stall_s)
        self.speaker: dict[str, str] = {}  # node name -> the process that publishes its progress
        self.segments: set[str] = set()  # Fast DDS shared-memory files the children had mapped
        self._reported_stopped: set[str] = set()

    def _start(self) -> None:
        self.log_dir.mkdir(parents=True, exist_ok=True)
        for spec in self.specs:
            log = self.log_dir / log_name(spec.name)
            env = {**self.env, CPU_FILE_VAR: str(self.log_dir / log_name(spec.name, ".cpu.json"))}
            with open(log, "wb") as out:
                popen = spawn(
                    spec.argv(sys.executable),
                    env=env,
                    stdout=out,
                    stderr=subprocess.STDOUT,
                    start_new_session=True,
                    pass_fds=self.pass_fds,
                )
            self.running.append(Running(spec, popen, log))

    def _watch(self, now: float) -> None:
        """What the watchdog follows: each process, and the nodes a replay speaks for, with the nodes
        each one waits for. The recorder's end is open while an external node still publishes."""
        for spec in [*self.specs, *self.remote]:
            for node in spec.nodes():  # a composed process's each
                lead = float(node.params.get("window_s", 0.0))
                rate = float(node.params.get("rate", 0.0))
                pace = float(node.params.get("clock_step_s", 30.0)) / rate if rate > 0 else 0.0
                for name in [node.name, *node.speaks_for]:
                    self.speaker[name] = spec.name
                    self.watchdog.watch(name, node.watches, now, lead, pace, open_end=node.open_end)

    def _listen(self):
        """An rclpy node of the launcher's own that follows every node's progress."""
        import rclpy
        from rclpy.signals import SignalHandlerOptions

        from msgs_py.contract import progress_topic
        from nodes.sim.qos import reliable_keep_all

        os.environ["ROS_DOMAIN_ID"] = self.env["ROS_DOMAIN_ID"]  # this process listens on the run's domain
        init_rclpy(args=[], signal_handler_options=SignalHandlerOptions.NO)  # our own handlers stop the run
        node = self.node = create_node("navloop_launcher", namespace="/navloop")
        msg_type = __import__("diagnostic_msgs.msg", fromlist=["DiagnosticArray"]).DiagnosticArray

        def on_progress(data: bytes) -> None:
            rec = self.codec.from_progress(data)
            self.watermarks[rec.node] = rec.t
            self.watchdog.on_progress(rec.node, rec.t, rec.done, time.monotonic())

        for spec in [*self.specs, *self.remote]:
            for name in [n for node in spec.nodes() for n in [node.name, *node.speaks_for]]:
                topic = progress_topic(name)
                node.create_subscription(msg_type, topic, on_progress, reliable_keep_all(), raw=True)
        return rclpy, node

    def run(self) -> Outcome:
        interrupted = False
        stalled: list[str] = []

        def stop(signum, frame):
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGTERM, stop)
        rclpy, node = self._listen()
        t0 = time.monotonic()
        self._start()
        self._watch(t0)
        last_status = 0.0
        try:
            while any(r.popen.poll() is None for r in self.running):
                rclpy.spin_once(node, timeout_sec=0.2)
                now = time.monotonic()
                if any(r.popen.poll() not in (None, 0) for r in self.running):
                    break  # a node failed: stop the run
                if now - last_status > STATUS_PERIOD_S:
                    last_status = now
                    self._sample()
                    self._status(now - t0)
                    stalled = self._stalls(now)
                    if stalled:
                        for line in stalled:
                            print(f"navloop: STALLED: {line}; stopping the run", flush=True)
                        break
        except KeyboardInterrupt:
            interrupted = True
        finally:
            self._stop_all()
            signal.signal(signal.SIGTERM, previous)
            node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()
            shm.remove(sorted(self.segments))
        wall = time.monotonic() - t0
        codes = {r.spec.name: r.popen.returncode for r in self.running}
        rss = {r.spec.name: r.peak_rss_kb / 1024 for r in self.running}
        cpu = {r.spec.name: round(r.cpu_s, 2) for r in self.running}
        sim = max(0.0, self.watermarks.get(SIM_CLOCK, 0.0))
        split = {
            r.spec.name: read_split(self.log_dir / log_name(r.spec.name, ".cpu.json")) for r in self.running
        }
        split = {name: s for name, s in split.items() if s is not None}
        split["launcher"] = {"total": round(time.process_time(), 3)}  # this process: the status, the watchdog
        return Outcome(codes, wall, sim, rss, interrupted, cpu, stalled, split)

    def _sample(self) -> None:
        for r in self.running:
            if r.popen.poll() is None:
                r.peak_rss_kb = max(r.peak_rss_kb, _rss_kb(r.popen.pid))
                r.cpu_s = max(r.cpu_s, _cpu_s(r.popen.pid))
                self.segments |= shm.mapped_segments(r.popen.pid)

    def _pid(self, node: str) -> int | None:
        process = self.speaker.get(node, node)
        return next((r.popen.pid for r in self.running if r.spec.name == process), None)

    def _stalls(self, now: float) -> list[str]:
        """Stalled nodes as one line each; a stopped process is only reported (the run waits for it)."""
        out = []
        stopped_now = set()
        late = [] if self.external else self.watchdog.start_stalled(now)  # an external node may take its time
        # another host's nodes may join when they like
        local = {n.name for p in self.specs for n in p.nodes()}
        running_late = [n for n in late if n in local and not _stopped(self._pid(n) or 0)]
        if running_late:
            out.append(f"{', '.join(running_late)}: not ready after {self.watchdog.startup_s:.0f} s of start-up")
        for s in self.watchdog.stalls(now):
            pid = self._pid(s.node)
            who = (
                s.node if self.speaker.get(s.node, s.node) == s.node else f"{self.speaker[s.node]} ({s.node})"
            ) + (" (on another host)" if pid is None else "")
            where = (
                f"at {s.watermark / 3600:.2f} h with its inputs ready through "
                f"{'the end' if s.inputs_through == float('inf') else f'{s.inputs_through / 3600:.2f} h'}"
            )
            if pid is not None and _stopped(pid):
                stopped_now.add(s.node)
                if s.node not in self._reported_stopped:
                    print(
                        f"navloop: {who} (pid {pid}) is stopped (SIGSTOP or a debugger) {where}; "
                        "the run waits for it",
                        flush=True,
                    )
                continue
            if s.node in self._reported_stopped:  # resumed since: its stall clock starts again now
                self.watchdog.nodes[s.node].since = now
                continue
            out.append(f"{who} made no progress for {s.quiet_s:.0f} s {where}")
        self._reported_stopped = stopped_now
        return out

    def _status(self, wall: float) -> None:
        if self.quiet:
            return
        if not self.watchdog.started():
            waiting = self.watchdog.waiting_to_start()
            missing = self._external_missing()
            extra = f"; the external {'; '.join(missing)}" if missing else ""
            print(
                f"starting: {len(self.watchdog.nodes) - len(waiting)} of {len(self.watchdog.nodes)} nodes ready"
                f" ({wall:.0f} s; waiting for {', '.join(waiting)}){extra}",
                flush=True,
            )
            return
        sim = self.watermarks.get(SIM_CLOCK, -1.0)
        if sim < 0:
            return
        lags = {n: sim - w for n, w in self.watermarks.items() if n != SIM_CLOCK}
        worst = max(lags, key=lags.get) if lags else "-"
        print(
            f"sim {sim / 3600:7.2f} h of {self.duration / 3600:.2f} h | x{sim / max(wall, 1e-9):8.0f} real time"
            f" | most lagging {worst} ({lags.get(worst, 0.0):.0f} s)",
            flush=True,
        )

    def _external_missing(self) -> list[str]:
        """For each external node, its input topics it has not subscribed to yet (from the ROS graph:
        fewer subscribers than the run expects)."""
        out = []
        for p in self.external:
            topics = [t for t in p.subscribes if self.node.count_subscribers(t) < self.readers.get(t, 0)]
            unpublished = [t for t in external_outputs([p.name]) if not self.node.count_publishers(t)]
            if topics:
                out.append(f"{p.name} has not subscribed to {', '.join(topics)} yet")
            if unpublished:
                out.append(f"{p.name} has no publisher of {', '.join(unpublished)} yet")
        return out

    def _stop_all(self) -> None:
        for r in self.running:
            if r.popen.poll() is None:
                os.killpg(r.popen.pid, signal.SIGCONT)  # a stopped node could not act on SIGINT
                os.killpg(r.popen.pid, signal.SIGINT)
        deadline = time.monotonic() + 15.0
        for r in self.running:
            try:
                r.popen.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(r.popen.pid, signal.SIGKILL)
                r.popen.wait()
