"""Navigator GPS receiver ROS node: one pseudorange set per 30-s mark from the true state and clock."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from msgs_py.contract import PSEUDORANGES, TRUTH_CLOCK, TRUTH_ODOM
from nodes.astro.frames import EarthRotation
from nodes.rng import component_rng
from nodes.roles.navigator.constellation import GpsConstellation
from nodes.roles.navigator.receiver import NavigatorReceiver, ReceiverConfig
from nodes.sim.node import Input, SimNode, run_node

MEASUREMENT_INTERVAL_S = 30.0  # seed 000 Table 2: one measurement set every 30 s
DIAGNOSTICS_INTERVAL_S = 600.0


def build_receiver(scenario, spacecraft: str, seed: int) -> NavigatorReceiver:
    """The receiver of one spacecraft, with the truth GPS constellation, from a scenario."""
    gps = scenario.model_params(spacecraft, "gps")
    constellation = GpsConstellation.from_epoch(
        scenario.epoch, rng=component_rng(seed, "gps", "ephemeris"), **gps
    )
    config: ReceiverConfig = scenario.model_params(spacecraft, "receiver")
    rotation = EarthRotation(scenario.epoch, scenario.duration_s + 3600.0).matrix
    return NavigatorReceiver(
        config, constellation, scenario.epoch, component_rng(seed, spacecraft, "navigator"), rotation
    )


class NavigatorNode(SimNode):
    role = "navigator"
    outputs = {PSEUDORANGES.name: PSEUDORANGES.type}

    @property
    def inputs(self) -> tuple[Input, ...]:  # type: ignore[override]
        truth = f"/{self.namespace}/truth_world"
        return (
            Input(TRUTH_ODOM.name, TRUTH_ODOM.type, truth, "from_odometry"),
            Input(TRUTH_CLOCK.name, TRUTH_CLOCK.type, truth, "from_truth_clock"),
        )

    def setup(self) -> None:
        self.receiver = build_receiver(self.scenario, self.namespace, self.seed)
        self.orbit: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.clock: dict[float, np.ndarray] = {}
        self.next_mark = 0.0
        self.n_sets = self.n_points = 0

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        for t, topic, record in events:
            if t % MEASUREMENT_INTERVAL_S:
                continue  # truth between the marks is not needed
            if topic.endswith(TRUTH_ODOM.name):
                self.orbit[t] = record[1], record[2]
            else:
                self.clock[t] = record[1]
        through = min(through, self.scenario.duration_s)
        marks = []
        while (
            self.next_mark <= through + 1e-9 and self.next_mark in self.orbit and self.next_mark in self.clock
        ):
            marks.append(self.next_mark)
            self.next_mark += MEASUREMENT_INTERVAL_S
        if marks:
            self._measure(marks)
        self.set_watermark(through if math.isfinite(through) else self.scenario.duration_s)

    def _measure(self, marks: list[float]) -> None:
        """All the marks the truth has reached, in one vectorised call (the same sets as one by one)."""
        r = np.array([self.orbit[t][0] for t in marks])
        v = np.array([self.orbit.pop(t)[1] for t in marks])
        clock = np.array([self.clock.pop(t) for t in marks])
        sets, statuses = self.receiver.measure_batch(np.array(marks), r, v, clock)
        for pset, st in zip(sets, statuses, strict=True):
            self.publish(PSEUDORANGES.name, self.codec.pseudoranges(pset))
            self.n_sets += 1
            self.n_points += len(pset.points)
            if pset.t_tag % DIAGNOSTICS_INTERVAL_S == 0:
                values = {
                    "sets": self.n_sets,
                    "pseudoranges": self.n_points,
                    "visible": st.n_visible,
                    "tracked": st.n_tracked,
                }
                self.diagnostics(
                    pset.t_tag, 0, "receiver on" if st.receiver_on else "receiver off (power limit)", values
                )


def main() -> int:
    return run_node(NavigatorNode)


if __name__ == "__main__":
    raise SystemExit(main())
