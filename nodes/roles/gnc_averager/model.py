"""The GN&C averager's part of a run (pure): the measured 10-s averages of each maneuver, in EME2000
(``averager``). Its watermark stays before a maneuver in progress, so the estimator never propagates
past an average that is still to come."""

from __future__ import annotations

import math
from itertools import groupby
from typing import Any

from msgs_py.contract import DIAGNOSTICS, GNC_ACCEL, TRUTH_THRUST, node_name
from msgs_py.records import Diagnostic
from nodes.rng import component_rng
from nodes.roles.gnc_averager.accelerometer import AccelerometerErrorModel, AccelerometerParams
from nodes.roles.gnc_averager.averager import GncAverager


class GncAveragerModel:
    role = "gnc_averager"

    def __init__(self, scenario, spacecraft: str, seed: int) -> None:
        params: AccelerometerParams = scenario.model_params(spacecraft, "accelerometer")
        model = AccelerometerErrorModel(params, component_rng(seed, spacecraft, "accelerometer"))
        burns = scenario.spacecraft_named(spacecraft).burns
        self.averager = GncAverager(model, burns, scenario.truth_output_step_s)
        self.name = node_name(self.role, spacecraft)
        self.end = scenario.duration_s
        self.watermark = -math.inf

    def step(self, events: list[tuple[float, str, Any]], through: float) -> list[tuple[str, Any]]:
        """Each maneuver's averages once the truth shows it over: checked after every truth step and at
        ``through``, so the result does not depend on how the inputs are batched."""
        out: list[tuple[str, Any]] = []
        for t, step_events in groupby(events, key=lambda e: e[0]):
            for _, topic, record in step_events:
                if topic == TRUTH_THRUST.name:
                    self.averager.add_thrust(t, record.accel)
                else:
                    self.averager.add_state(t, record.r, record.v)
            out += self._complete(t)
        out += self._complete(through)
        watermark = min(through, self.end)
        pending = self.averager.first_pending_mark()
        if pending is not None:  # the averages of a maneuver in progress are still to come
            watermark = min(watermark, pending - self.averager.interval)
        self.watermark = watermark
        return out

    def _complete(self, through: float) -> list[tuple[str, Any]]:
        averages = self.averager.complete(through)
        if not averages:
            return []
        values = {"maneuvers": self.averager.n_maneuvers, "averages": len(averages)}
        diagnostic = Diagnostic(averages[-1].t_mark, self.name, 0, "maneuver averaged", values)
        return [*((GNC_ACCEL.name, a) for a in averages), (DIAGNOSTICS.name, diagnostic)]
