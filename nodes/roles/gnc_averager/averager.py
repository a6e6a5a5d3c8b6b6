"""The GN&C averager's bookkeeping (pure): true thrust summed into whole 10-s marks, maneuver by maneuver.

The truth world gives the mean true thrust acceleration over each truth step; the averager adds them
(times the step) into the 10-s marks whose intervals hold them. A maneuver is complete once a truth step
has passed without thrust; then the knowledge-error model turns its true averages into the measured
ones, all at once (its bias, scale-factor and direction errors are drawn per maneuver).
"""

from __future__ import annotations

import math

import numpy as np

from msgs_py.records import AveragedAcceleration
from nodes.roles.gnc_averager.accelerometer import AccelerometerErrorModel


class GncAverager:
    def __init__(self, model: AccelerometerErrorModel, burns, truth_step_s: float) -> None:
        self.model = model
        self.interval = model.params.interval_s
        self.step = truth_step_s
        self.burns = burns  # the planned burns (their kind selects Table 6's direction bias)
        self.dv: dict[float, np.ndarray] = {}  # 10-s mark -> summed true thrust delta-v (m/s)
        self.normal: dict[float, np.ndarray] = {}  # 10-s mark -> orbit normal at the mark
        self.last_thrust_t = -math.inf
        self.n_maneuvers = 0

    def add_thrust(self, t: float, mean_accel: np.ndarray) -> None:
        """The true mean thrust acceleration (EME2000) over the truth step ending at t."""
        mark = math.ceil(t / self.interval - 1e-9) * self.interval
        self.dv[mark] = self.dv.get(mark, np.zeros(3)) + mean_accel * self.step
        self.last_thrust_t = t

    def add_state(self, t: float, r: np.ndarray, v: np.ndarray) -> None:
        """The true state at t (only the orbit normal at the marks of a maneuver is kept)."""
        if self.dv and t % self.interval == 0:
            h = np.cross(r, v)
            self.normal[t] = h / np.linalg.norm(h)

    def first_pending_mark(self) -> float | None:
        return min(self.dv) if self.dv else None

    def complete(self, through: float) -> list[AveragedAcceleration]:
        """The measured averages of the maneuver in progress, if the truth through ``through`` shows it over."""
        if not (self.dv and through >= self.last_thrust_t + self.step and through >= max(self.dv)):
            return []
        marks = np.array(sorted(self.dv))
        burn = next(b for b in self.burns if b.start_s < marks[-1] and b.end_s > marks[0] - self.interval)
        normals = np.array([self.normal.get(m, next(iter(self.normal.values()))) for m in marks])
        accel = np.array([self.dv[m] for m in marks]) / self.interval
        self.dv.clear()
        self.normal.clear()
        self.n_maneuvers += 1
        return self.model.measure_maneuver(marks, accel, normals, burn.kind, burn.start_s)
