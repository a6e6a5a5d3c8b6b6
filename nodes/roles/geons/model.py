"""The onboard estimator's part of a run (pure): the UD EKF fed with pseudorange sets and GN&C 10-s
averages in stamp order.

Inputs are processed once both producers' watermarks have passed them; the filter coasts to 10 s before
the trusted watermark at most, so an acceleration average (which covers the 10 s before its mark) is
always applied before the filter propagates into its interval.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from msgs_py.contract import DIAGNOSTICS, GEONS_ODOM, GEONS_RESIDUALS, GEONS_STATE, GNC_ACCEL, node_name
from msgs_py.records import Diagnostic, Estimate, Residuals
from nodes.astro.propagators import OnboardDynamics
from nodes.rng import component_rng
from nodes.roles.geons.config import GeonsConfig
from nodes.roles.geons.filter import ACCEL_AVERAGE_S, GeonsFilter
from nodes.roles.geons.init import RNG_COMPONENT, perturbed_initial_state
from nodes.roles.geons.outputs import GeonsOutput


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


class GeonsModel:
    role = "geons"

    def __init__(self, scenario, spacecraft: str, seed: int) -> None:
        self.filter = build_filter(scenario, spacecraft, seed)
        self.name = node_name(self.role, spacecraft)
        self.end = scenario.duration_s
        self.last_event_t = -math.inf
        self.watermark = -math.inf

    def step(self, events: list[tuple[float, str, Any]], through: float) -> list[tuple[str, Any]]:
        out: list[tuple[str, Any]] = []
        for t, topic, record in events:
            self.last_event_t = t
            if topic == GNC_ACCEL.name:
                out += self._records(self.filter.apply_acceleration(record))
            elif len(record.points):
                out += self._records(self.filter.process(record))
            # an empty set (receiver off, or nothing tracked) is no measurement epoch: the filter coasts
        horizon = min(through - ACCEL_AVERAGE_S, self.end)
        if horizon > self.filter.t:
            out += self._records(self.filter.propagate_to(horizon))
        self.watermark = max(horizon, self.last_event_t)  # every output up to here is out
        return out

    def _records(self, outputs: list[GeonsOutput]) -> list[tuple[str, Any]]:
        """The records of the filter's outputs; its counters are read as they stand after the call that
        made them, so they do not depend on how the inputs were batched."""
        f, records = self.filter, []
        for out in outputs:
            est = Estimate(out.t, out.state, out.covariance, out.n_used, out.n_edited)
            records += [(GEONS_STATE.name, est), (GEONS_ODOM.name, est)]
            if out.kind == "measurement":
                records.append((GEONS_RESIDUALS.name, Residuals(out.t, out.residuals)))
                if out.n_edited or out.n_rejected:
                    values = {
                        "sets": f.n_sets,
                        "used": f.n_used,
                        "edited": f.n_edited,
                        "rejected": f.n_rejected,
                    }
                    diagnostic = Diagnostic(
                        out.t, self.name, 1 if out.n_edited else 0, "measurements edited", values
                    )
                    records.append((DIAGNOSTICS.name, diagnostic))
        return records
