"""The clock driver: advances simulated time on ``/clock`` from 0 to the scenario's duration.

It publishes the next tick only while every node's watermark is within ``window_s`` of it (so no node
runs ahead by more than the window and every history stays bounded) and, with ``rate`` > 0, no faster
than ``rate`` x real time (``rate`` 1.0 = real time, for hardware in the loop). As fast as possible by
default. Simulated time never depends on wall-clock time; pacing only delays it.
"""

from __future__ import annotations

import math
import time
from typing import Any

from msgs_py.contract import CLOCK
from nodes.sim.flow import NEVER
from nodes.sim.node import SimNode, run_node

CLOCK_STEP_S = 30.0  # simulated seconds between two /clock ticks


def tick_times(duration_s: float, step_s: float = CLOCK_STEP_S) -> list[float]:
    """Every tick's model time: 0, step, 2 step, ... and the end of the run last."""
    return [min(k * step_s, duration_s) for k in range(math.ceil(duration_s / step_s - 1e-9) + 1)]


class SimClock(SimNode):
    role = "sim_clock"

    def extra_parameters(self) -> dict[str, Any]:
        return {"clock_step_s": CLOCK_STEP_S, "window_s": 1800.0, "rate": 0.0, "nodes": [""]}

    def setup(self) -> None:
        self.step = float(self.param["clock_step_s"])
        self.window = float(self.param["window_s"])
        self.rate = float(self.param["rate"])
        self.ticks = tick_times(self.scenario.duration_s, self.step)
        self.next_tick = 0
        self.t_start_wall: float | None = None

    def producers(self) -> dict[str, set[str]]:
        """Every node's watermark (no topics to count: the driver only bounds how far ahead it runs)."""
        return {n: set() for n in self.param["nodes"] if n}

    def _all_announced(self) -> bool:
        return all(v.watermark > NEVER for v in self.watermarks.views.values())

    def _pump(self) -> None:
        lowest = max(self.watermarks.advance(), 0.0)  # an announced node takes the first window of ticks
        if self.t_start_wall is None:
            if not self._all_announced():
                return
            self.t_start_wall = time.monotonic()
        while self.next_tick < len(self.ticks):
            t = self.ticks[self.next_tick]
            if lowest < t - self.window:
                return
            if self.rate > 0 and time.monotonic() - self.t_start_wall < t / self.rate:
                return
            self.publish(CLOCK.name, self.codec.clock(t), t)
            self.next_tick += 1
            self.set_watermark(t)
        if not self.done:
            self.done = True
            self._send_progress(done=True)


def main() -> int:
    return run_node(SimClock)


if __name__ == "__main__":
    raise SystemExit(main())
