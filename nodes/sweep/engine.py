"""Where tasks run: a local process pool (default) or Dask; the same ``run_task`` on both.

- ``local``: ``concurrent.futures.ProcessPoolExecutor`` (forkserver): the client and its workers talk
  over pipes and a Unix socket, so the default sweep opens no inet socket at all. A worker that dies
  (killed, out of memory) breaks the pool: the engine makes a new one and the lost tasks run again.
- ``dask``: with a scheduler address (``--scheduler`` or ``DASK_SCHEDULER_ADDRESS``), the tasks go to
  that cluster (``dask scheduler`` + ``dask worker``, dask-jobqueue on a batch system). Without one, a
  ``LocalCluster`` of worker processes bound to 127.0.0.1, dashboard off unless asked (Dask's default
  dashboard would listen on every interface). The scheduler reruns the task of a lost worker elsewhere.

Both engines call ``done(future)`` as each task ends (from another thread) and know how many tasks can
run at once (``slots``), which the progress line shows.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from nodes.errors import UserError
from nodes.sweep.task import Task, run_task

ENGINES = ("local", "dask")
SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
MAX_LOST = 3  # times a task may lose its worker before it counts as failed (Dask's allowed-failures)


class LocalEngine:
    name = "local"

    def __init__(self, jobs: int) -> None:
        self.slots = max(1, jobs)
        self._pool = self._new_pool()
        self._lost: dict[str, int] = {}
        self._stopping = False  # interrupted: a task whose worker died is not run again
        self._lock = threading.Lock()  # callbacks (pool thread) and the client may both replace the pool

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(self.slots, mp_context=multiprocessing.get_context("forkserver"))

    def submit(self, task: Task, done: Callable[[Task, Future], None]) -> None:
        def finished(future: Future) -> None:
            lost = not future.cancelled() and isinstance(future.exception(), BrokenProcessPool)
            if lost and not self._stopping and self._lost.get(task.key, 0) < MAX_LOST:
                self._lost[task.key] = self._lost.get(task.key, 0) + 1
                self.submit(task, done)  # on a new pool
            else:
                done(task, future)

        self._pool_submit(task).add_done_callback(finished)

    def _pool_submit(self, task: Task) -> Future:
        with self._lock:
            try:
                return self._pool.submit(run_task, task)
            except BrokenProcessPool:  # a worker died: the pool takes no more tasks
                self._pool.shutdown(wait=False, cancel_futures=True)
                self._pool = self._new_pool()
                return self._pool.submit(run_task, task)

    def interrupt(self) -> None:
        """Ctrl-C: running tasks get SIGINT (a ROS task stops its launcher cleanly), queued ones go.
        A worker still starting dies of the SIGINT and breaks the pool; its task is not run again."""
        self._stopping = True
        for proc in list((self._pool._processes or {}).values()):  # the pool's own workers (no API)
            if proc.is_alive():
                os.kill(proc.pid, signal.SIGINT)
        self.close()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskEngine:
    name = "dask"

    def __init__(self, address: str | None, jobs: int, dashboard: str | None = None) -> None:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise UserError(
                "--engine dask: Dask is not installed (pip install -e '.[dask]', or pip install distributed)"
            ) from None
        self.cluster = None
        if address:
            self.client = Client(address, set_as_default=False)
        else:
            self.cluster = LocalCluster(
                n_workers=max(1, jobs),
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address=loopback_address(dashboard, "--dashboard") if dashboard else None,
                worker_dashboard_address=None,
                # without a dashboard the scheduler still serves /health and /metrics over HTTP: on a free
                # loopback port rather than on its default 8787
                scheduler_kwargs=None if dashboard else {"dashboard_address": "127.0.0.1:0"},
            )
            self.client = Client(self.cluster, set_as_default=False)
        self.address = self.client.scheduler.address
        self.dashboard = self.client.dashboard_link if (dashboard or address) else None
        self._futures: set = set()

    @property
    def slots(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def submit(self, task: Task, done: Callable[[Task, Future], None]) -> None:
        future = self.client.submit(run_task, task, key=f"navloop-{task.slug}-{task.seed}-{task.key[:16]}")
        self._futures.add(future)

        def finished(f) -> None:
            self._futures.discard(f)  # once collected, the cluster may forget the result
            done(task, f)

        future.add_done_callback(finished)

    def interrupt(self) -> None:
        self.client.cancel(list(self._futures))
        self.close()

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def loopback_address(address: str, what: str) -> str:
    """``HOST:PORT`` with a loopback HOST (127.0.0.0/8, ::1, localhost), else a UserError."""
    import ipaddress

    host, sep, port = address.rpartition(":")
    host = host.strip("[]")
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        loopback = False
    if not (sep and port.isdigit() and loopback):
        raise UserError(f"{what} {address!r}: must be HOST:PORT on a loopback address, e.g. 127.0.0.1:8787")
    return address


def make_engine(name: str, jobs: int, scheduler: str | None = None, dashboard: str | None = None):
    if name not in ENGINES:
        raise UserError(f"--engine {name!r}: one of {', '.join(ENGINES)}")
    scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
    if name == "local":
        if scheduler and os.environ.get(SCHEDULER_ENV) != scheduler:
            raise UserError(f"--scheduler {scheduler}: needs --engine dask")
        return LocalEngine(jobs)
    return DaskEngine(scheduler, jobs, dashboard)
