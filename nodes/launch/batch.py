"""The models of one spacecraft's run, in one process and without ROS: the emulator's reference.

Same scenario, same seed, same random streams, the same order of inputs (stamp order; at equal stamps
accelerations before pseudoranges) as the nodes: so the estimator's outputs equal the ROS run's bit for
bit (a test holds the emulator to it), and timing this tells how much of a run is the models' own work.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from msgs_py.records import AveragedAcceleration, PseudorangeSet
from nodes.rng import component_rng
from nodes.roles.geons.node import build_filter
from nodes.roles.geons.outputs import GeonsOutput
from nodes.roles.gnc_averager.accelerometer import AccelerometerErrorModel
from nodes.roles.gnc_averager.averager import GncAverager
from nodes.roles.navigator.node import MEASUREMENT_INTERVAL_S, build_receiver
from nodes.roles.truth_world.world import TruthWorld


@dataclass
class BatchRun:
    pseudoranges: list[PseudorangeSet]
    averages: list[AveragedAcceleration]
    outputs: list[GeonsOutput]
    seconds: dict[str, float] = field(default_factory=dict)  # model -> compute time
    truth_t: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (n,) the truth steps, model s
    truth_states: np.ndarray = field(default_factory=lambda: np.zeros((0, 6)))  # (n, 6) EME2000 m, m/s
    truth_clock: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # (n, 3) s, s/s, s/s^2
    thrust: list[np.ndarray | None] = field(default_factory=list)  # mean over the step ending at t, m/s^2

    def series(self, name: str):
        """The run as the analysis reads it from the bag the emulator would record
        (``nodes.analysis.bagio.SpacecraftSeries``): truth at every step, thrust only while a burn is on,
        the estimates with their covariance symmetric from its upper triangle (as geons/state carries
        it), and the residuals of every measurement set (geons/residuals)."""
        from nodes.analysis.bagio import SpacecraftSeries, residual_arrays

        burning = [k for k, a in enumerate(self.thrust) if a is not None]
        upper = np.triu(np.array([o.covariance for o in self.outputs]).reshape(-1, 9, 9))
        return SpacecraftSeries(
            name=name,
            truth_t=self.truth_t,
            truth_r=self.truth_states[:, :3],
            truth_v=self.truth_states[:, 3:],
            clock_t=self.truth_t,
            clock=self.truth_clock,
            thrust_t=self.truth_t[burning],
            thrust=np.array([self.thrust[k] for k in burning]).reshape(-1, 3),
            meas_t=np.array([p.t_tag for p in self.pseudoranges], float),
            n_sv=np.array([len(p.points) for p in self.pseudoranges], int),
            accel_t=np.array([a.t_mark for a in self.averages], float),
            accel=np.array([a.accel for a in self.averages]).reshape(-1, 3),
            est_t=np.array([o.t for o in self.outputs], float),
            est_state=np.array([o.state for o in self.outputs]).reshape(-1, 9),
            est_cov=upper + np.triu(upper, 1).transpose(0, 2, 1),
            n_used=np.array([o.n_used for o in self.outputs], int),
            n_edited=np.array([o.n_edited for o in self.outputs], int),
            **residual_arrays([(o.t, o.residuals) for o in self.outputs if o.kind == "measurement"]),
        )


def run_models(scenario, spacecraft: str, seed: int | None = None) -> BatchRun:
    seed = scenario.seed if seed is None else seed
    clock = {}
    t0 = time.perf_counter()
    world = TruthWorld(scenario, spacecraft, seed)
    step = scenario.truth_output_step_s
    steps = np.arange(0.0, scenario.duration_s + step / 2, step)
    states, clocks = world.orbit(steps), world.clock(steps)
    thrust = [world.thrust(t - step, t) if t > 0 else None for t in steps]
    clock["truth_world"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    receiver = build_receiver(scenario, spacecraft, seed)
    marks = np.flatnonzero(np.isclose(np.mod(steps, MEASUREMENT_INTERVAL_S), 0.0))
    psets, _ = receiver.measure_batch(steps[marks], states[marks, :3], states[marks, 3:], clocks[marks])
    clock["navigator"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    params = scenario.model_params(spacecraft, "accelerometer")
    model = AccelerometerErrorModel(params, component_rng(seed, spacecraft, "accelerometer"))
    averager = GncAverager(model, scenario.spacecraft_named(spacecraft).burns, step)
    averages: list[AveragedAcceleration] = []
    for t, x, a in zip(steps, states, thrust, strict=True):
        if a is not None:
            averager.add_thrust(t, a)
        averager.add_state(t, x[:3], x[3:])
        averages += averager.complete(t)
    clock["gnc_averager"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    flt = build_filter(scenario, spacecraft, seed)
    events = sorted(
        [(a.t_mark, 0, k) for k, a in enumerate(averages)] + [(p.t_tag, 1, k) for k, p in enumerate(psets)]
    )
    outputs: list[GeonsOutput] = []
    for _, kind, k in events:
        if kind == 0:
            outputs += flt.apply_acceleration(averages[k])
        elif len(psets[k].points):
            outputs += flt.process(psets[k])
    outputs += flt.propagate_to(scenario.duration_s)
    clock["geons"] = time.perf_counter() - t0
    return BatchRun(psets, averages, outputs, clock, steps, states, clocks, thrust)
