"""Child processes that die with the process that started them, however it dies (also SIGKILL).

Each child asks the kernel, between fork and exec, for SIGTERM when its parent goes
(``prctl(PR_SET_PDEATHSIG)``), then checks that the parent is still the one that forked it (it may have
died in between). The kernel sends that signal when the *thread* that forked the child ends, not the
process: children are therefore forked by the main thread, or, when :func:`spawn` is called from
another thread (a worker pool, a sweep), by one spawner thread that lives as long as the process.
SIGTERM lets a node close its files (the recorder its bag) before it goes.
"""

from __future__ import annotations

import ctypes
import os
import queue
import signal
import subprocess
import threading
from collections.abc import Callable
from typing import Any

PR_SET_PDEATHSIG = 1
_prctl = ctypes.CDLL(None, use_errno=True).prctl  # resolved before any fork: no dlopen in the child
_requests: queue.Queue = queue.Queue()
_spawner: threading.Thread | None = None
_spawner_lock = threading.Lock()


def _die_with(parent: int) -> Callable[[], None]:
    def preexec() -> None:  # runs in the child, before exec: async-signal-safe calls only
        if _prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0 or os.getppid() != parent:
            os._exit(125)

    return preexec


def _serve() -> None:
    while True:
        args, kwargs, reply = _requests.get()
        try:
            reply.put((subprocess.Popen(*args, **kwargs), None))
        except BaseException as exc:  # handed to the caller's thread
            reply.put((None, exc))


def spawn(args: Any, **kwargs: Any) -> subprocess.Popen:
    """``subprocess.Popen(args, **kwargs)`` for a child that gets SIGTERM when this process ends."""
    kwargs["preexec_fn"] = _die_with(os.getpid())
    if threading.current_thread() is threading.main_thread():
        return subprocess.Popen(args, **kwargs)
    global _spawner
    with _spawner_lock:
        if _spawner is None:
            _spawner = threading.Thread(target=_serve, name="navloop-spawner", daemon=True)
            _spawner.start()
    reply: queue.Queue = queue.Queue(maxsize=1)
    _requests.put(((args,), kwargs, reply))
    popen, exc = reply.get()
    if exc is not None:
        raise exc
    return popen
