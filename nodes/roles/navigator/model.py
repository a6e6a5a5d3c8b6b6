"""The Navigator receiver's part of a run (pure): one pseudorange set per 30-s mark from the true state
and clock at that mark."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from msgs_py.contract import DIAGNOSTICS, PSEUDORANGES, TRUTH_ODOM, node_name
from msgs_py.records import Diagnostic
from nodes.astro.frames import EarthRotation
from nodes.rng import component_rng
from nodes.roles.navigator.constellation import GpsConstellation
from nodes.roles.navigator.receiver import NavigatorReceiver, ReceiverConfig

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


class NavigatorModel:
    role = "navigator"

    def __init__(self, scenario, spacecraft: str, seed: int) -> None:
        self.receiver = build_receiver(scenario, spacecraft, seed)
        self.name = node_name(self.role, spacecraft)
        self.end = scenario.duration_s
        self.orbit: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self.clock: dict[float, np.ndarray] = {}
        self.next_mark = 0.0
        self.n_sets = self.n_points = 0
        self.watermark = -math.inf

    def step(self, events: list[tuple[float, str, Any]], through: float) -> list[tuple[str, Any]]:
        for t, topic, record in events:
            if t % MEASUREMENT_INTERVAL_S:
                continue  # truth between the marks is not needed
            if topic == TRUTH_ODOM.name:
                self.orbit[t] = record.r, record.v
            else:
                self.clock[t] = record.clock
        through = min(through, self.end)
        marks = []
        while (
            self.next_mark <= through + 1e-9 and self.next_mark in self.orbit and self.next_mark in self.clock
        ):
            marks.append(self.next_mark)
            self.next_mark += MEASUREMENT_INTERVAL_S
        self.watermark = through
        return self._measure(marks) if marks else []

    def _measure(self, marks: list[float]) -> list[tuple[str, Any]]:
        """All the marks the truth has reached, in one vectorised call (the same sets as one by one)."""
        r = np.array([self.orbit[t][0] for t in marks])
        v = np.array([self.orbit.pop(t)[1] for t in marks])
        clock = np.array([self.clock.pop(t) for t in marks])
        sets, statuses = self.receiver.measure_batch(np.array(marks), r, v, clock)
        out: list[tuple[str, Any]] = []
        for pset, st in zip(sets, statuses, strict=True):
            out.append((PSEUDORANGES.name, pset))
            self.n_sets += 1
            self.n_points += len(pset.points)
            if pset.t_tag % DIAGNOSTICS_INTERVAL_S == 0:
                values = {
                    "sets": self.n_sets,
                    "pseudoranges": self.n_points,
                    "visible": st.n_visible,
                    "tracked": st.n_tracked,
                }
                message = "receiver on" if st.receiver_on else "receiver off (power limit)"
                out.append((DIAGNOSTICS.name, Diagnostic(pset.t_tag, self.name, 0, message, values)))
        return out
