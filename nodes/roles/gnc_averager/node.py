"""GN&C accelerometer-averager ROS node: the measured 10-s averages of each maneuver, in EME2000
(``nodes.roles.gnc_averager.averager``). Its watermark stays before a maneuver in progress, so the estimator
never propagates past an average that is still to come."""

from __future__ import annotations

import math
from typing import Any

from msgs_py.contract import GNC_ACCEL, TRUTH_ODOM, TRUTH_THRUST
from nodes.rng import component_rng
from nodes.roles.gnc_averager.accelerometer import AccelerometerErrorModel, AccelerometerParams
from nodes.roles.gnc_averager.averager import GncAverager
from nodes.sim.node import Input, SimNode, run_node


class GncAveragerNode(SimNode):
    role = "gnc_averager"
    outputs = {GNC_ACCEL.name: GNC_ACCEL.type}

    @property
    def inputs(self) -> tuple[Input, ...]:  # type: ignore[override]
        truth = f"/{self.namespace}/truth_world"
        return (
            Input(TRUTH_THRUST.name, TRUTH_THRUST.type, truth, "from_thrust"),
            Input(TRUTH_ODOM.name, TRUTH_ODOM.type, truth, "from_odometry"),
        )

    def setup(self) -> None:
        params: AccelerometerParams = self.scenario.model_params(self.namespace, "accelerometer")
        model = AccelerometerErrorModel(params, component_rng(self.seed, self.namespace, "accelerometer"))
        burns = self.scenario.spacecraft_named(self.namespace).burns
        self.averager = GncAverager(model, burns, self.scenario.truth_output_step_s)

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        for t, topic, record in events:
            if topic.endswith(TRUTH_THRUST.name):
                self.averager.add_thrust(t, record[1])
            else:
                self.averager.add_state(t, record[1], record[2])
        averages = self.averager.complete(through)
        for avg in averages:
            self.publish(GNC_ACCEL.name, self.codec.gnc_accel(avg))
        if averages:
            values = {"maneuvers": self.averager.n_maneuvers, "averages": len(averages)}
            self.diagnostics(averages[-1].t_mark, 0, "maneuver averaged", values)
        end = self.scenario.duration_s
        watermark = min(through, end) if math.isfinite(through) else end
        pending = self.averager.first_pending_mark()
        if pending is not None:  # the averages of a maneuver in progress are still to come
            watermark = min(watermark, pending - self.averager.interval)
        self.set_watermark(watermark)


def main() -> int:
    return run_node(GncAveragerNode)


if __name__ == "__main__":
    raise SystemExit(main())
