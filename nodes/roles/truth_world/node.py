"""Truth-world ROS node: on each ``/clock`` tick, publishes the truth of every truth step up to it."""

from __future__ import annotations

import math
from typing import Any

from msgs_py.contract import CLOCK, SIM_CLOCK, TRUTH_CLOCK, TRUTH_ODOM, TRUTH_THRUST
from nodes.roles.truth_world.world import TruthWorld
from nodes.sim.node import Input, SimNode, run_node


class TruthWorldNode(SimNode):
    role = "truth_world"
    inputs = (Input(CLOCK.name, CLOCK.type, SIM_CLOCK, "from_clock"),)
    outputs = {
        TRUTH_ODOM.name: TRUTH_ODOM.type,
        TRUTH_CLOCK.name: TRUTH_CLOCK.type,
        TRUTH_THRUST.name: TRUTH_THRUST.type,
    }

    def setup(self) -> None:
        self.world = TruthWorld(self.scenario, self.namespace, self.seed)
        self.step = self.scenario.truth_output_step_s
        self.next_k = 0  # index of the next truth step to publish

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        t_clock = max((t for t, _, _ in events), default=self.watermark)
        t_clock = (
            min(t_clock, self.scenario.duration_s) if math.isfinite(t_clock) else self.scenario.duration_s
        )
        k_last = math.floor(t_clock / self.step + 1e-9)
        if k_last < self.next_k:
            return
        times = [k * self.step for k in range(self.next_k, k_last + 1)]
        states, clocks = self.world.orbit(times), self.world.clock(times)
        for t, x, c in zip(times, states, clocks, strict=True):
            self.publish(TRUTH_ODOM.name, self.codec.odometry(t, x[:3], x[3:], self.namespace))
            self.publish(TRUTH_CLOCK.name, self.codec.truth_clock(t, *c))
            thrust = self.world.thrust(t - self.step, t) if t > 0 else None
            if thrust is not None:
                self.publish(TRUTH_THRUST.name, self.codec.thrust(t, thrust))
        self.next_k = k_last + 1
        self.set_watermark(times[-1])


def main() -> int:
    return run_node(TruthWorldNode)


if __name__ == "__main__":
    raise SystemExit(main())
