"""GEONS onboard-estimator ROS node: the UD EKF fed with pseudorange sets and GN&C 10-s averages.

Inputs are processed in stamp order once both producers' watermarks have passed them; the filter
coasts to 10 s before the trusted watermark at most, so an acceleration average (which covers the 10 s
before its mark) is always applied before the filter propagates into its interval.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from msgs_py.contract import GEONS_ODOM, GEONS_RESIDUALS, GEONS_STATE, GNC_ACCEL, PSEUDORANGES
from msgs_py.convert import Estimate
from nodes.astro.propagators import OnboardDynamics
from nodes.rng import component_rng
from nodes.roles.geons.config import GeonsConfig
from nodes.roles.geons.filter import ACCEL_AVERAGE_S, GeonsFilter
from nodes.roles.geons.init import RNG_COMPONENT, perturbed_initial_state
from nodes.roles.geons.outputs import GeonsOutput
from nodes.sim.node import Input, SimNode, run_node


def build_filter(scenario, spacecraft: str, seed: int) -> GeonsFilter:
    """The onboard filter of one spacecraft, initialised by perturbing the scenario's truth at t = 0
    by Table 3's 1-sigma (position/velocity) and Table 4's GEONS clock values."""
    sc = scenario.spacecraft_named(spacecraft)
    config: GeonsConfig = scenario.model_params(spacecraft, "geons")
    clock = scenario.model_params(spacecraft, "uso_clock")
    truth = np.concatenate([sc.initial_state, [clock.bias0_s, clock.drift0, clock.drift_rate0]])
    x0, P0 = perturbed_initial_state(
        truth, config, component_rng(seed, spacecraft, RNG_COMPONENT), clock_from_table4=True
    )
    dynamics = OnboardDynamics(scenario.onboard_force_model, sc.onboard_properties, scenario.epoch)
    return GeonsFilter(config, dynamics, x0, P0, 0.0)


class GeonsNode(SimNode):
    role = "geons"
    outputs = {
        GEONS_STATE.name: GEONS_STATE.type,
        GEONS_ODOM.name: GEONS_ODOM.type,
        GEONS_RESIDUALS.name: GEONS_RESIDUALS.type,
    }

    @property
    def inputs(self) -> tuple[Input, ...]:  # type: ignore[override]
        ns = f"/{self.namespace}"
        return (
            Input(GNC_ACCEL.name, GNC_ACCEL.type, f"{ns}/gnc_averager", "from_gnc_accel"),
            Input(PSEUDORANGES.name, PSEUDORANGES.type, f"{ns}/navigator", "from_pseudoranges"),
        )

    def setup(self) -> None:
        self.filter = build_filter(self.scenario, self.namespace, self.seed)
        self.end = self.scenario.duration_s
        self.last_event_t = -math.inf

    def process(self, events: list[tuple[float, str, Any]], through: float) -> None:
        outputs: list[GeonsOutput] = []
        for t, topic, record in events:
            self.last_event_t = t
            if topic.endswith(GNC_ACCEL.name):
                outputs += self.filter.apply_acceleration(record)
            elif len(record.points):
                outputs += self.filter.process(record)
            # an empty set (receiver off, or nothing tracked) is no measurement epoch: the filter coasts
        horizon = min(through - ACCEL_AVERAGE_S, self.end) if math.isfinite(through) else self.end
        if horizon > self.filter.t:
            outputs += self.filter.propagate_to(horizon)
        for out in outputs:
            self._publish(out)
        self.set_watermark(max(horizon, self.last_event_t))  # every output up to here is published

    def _publish(self, out: GeonsOutput) -> None:
        est = Estimate(out.t, out.state, out.covariance, out.n_used, out.n_edited)
        self.publish(GEONS_STATE.name, self.codec.geons_state(est))
        self.publish(GEONS_ODOM.name, self.codec.geons_odom(est, self.namespace))
        if out.kind == "measurement":
            self.publish(GEONS_RESIDUALS.name, self.codec.residuals(out.t, out.residuals))
            if out.n_edited or out.n_rejected:
                f = self.filter
                values = {
                    "sets": f.n_sets,
                    "used": f.n_used,
                    "edited": f.n_edited,
                    "rejected": f.n_rejected,
                    "rejected_sets_in_a_row": f.rejections.length,
                    "reacquisitions": f.n_reacquisitions,
                }
                self.diagnostics(out.t, 1 if out.n_edited else 0, "measurements edited", values)


def main() -> int:
    return run_node(GeonsNode)


if __name__ == "__main__":
    raise SystemExit(main())
