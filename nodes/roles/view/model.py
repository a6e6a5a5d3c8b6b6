"""The live view's model: the 3D scene of the formation and the plot series, from the recorded topics.

Pure and deterministic: it reads the contract's records in stamp order (``step``, as every role model)
and its outputs depend only on them, never on how they were batched. So the recorder, which runs it on
what it records, and a replay of the bag, which runs it on what the bag holds, give the same bytes.

- every ``interval_s`` of simulated time, the scene as of that instant T (the latest record stamped
  <= T of each kind) and each spacecraft's status (orbit radius, SVs tracked);
- at each estimate, its errors against the truth, which is interpolated to the estimate's time by the
  cubic Hermite through the two bracketing truth steps (positions and velocities; clock bias and drift),
  so the errors come out once the truth step after the estimate has been read;
- for each pair, the relative position error at their simultaneous estimates against the requirement's
  threshold, max(1 % of the separation, 100 m) (seed 000, as ``nodes.analysis.requirements`` checks it).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from msgs_py.contract import GEONS_STATE, PSEUDORANGES, TRUTH_CLOCK, TRUTH_ODOM, topic_name
from msgs_py.records import Estimate, OrbitState, PseudorangeSet, TruthClock
from msgs_py.view import (
    ERROR_NAMES,
    LINE_LIST,
    LINE_STRIP,
    PAIR_NAMES,
    SCENE_TOPIC,
    SPHERE,
    SPHERE_LIST,
    STATUS_NAMES,
    TEXT_VIEW_FACING,
    Scene,
    Series,
    Shape,
    errors_topic,
    pair_topic,
    status_topic,
)
from nodes.astro.constants import C_LIGHT, R_EARTH
from nodes.roles.view.ellipsoid import ellipsoid

INPUTS = (TRUTH_ODOM, TRUTH_CLOCK, PSEUDORANGES, GEONS_STATE)  # the contract rows the view reads
KM = 1e-3
RE_KM = R_EARTH * KM
PAIR_TOLERANCE_S = 1.0  # estimates this close in time are simultaneous (as the analysis matches them)
RELATIVE_FRACTION, RELATIVE_FLOOR_M = 0.01, 100.0  # the relative requirement's threshold
MARKER_KM = 600.0  # size of a spacecraft's and an SV's dot: visible across a 25-Re scene
SPACECRAFT_COLORS = ((1.0, 0.35, 0.2, 1.0), (0.2, 0.8, 0.3, 1.0), (0.3, 0.55, 1.0, 1.0), (0.9, 0.8, 0.2, 1.0))
EARTH, GPS, TRACK = (0.15, 0.35, 0.8, 1.0), (0.75, 0.75, 0.75, 1.0), (0.3, 1.0, 0.4, 0.6)
SPHERES = ((3.0, (0.6, 0.6, 0.9, 0.08)), (15.0, (0.9, 0.6, 0.3, 0.04)))  # Re, colour: 3-Re, receiver-off


def hermite(t: float, a: tuple[float, Any, Any], b: tuple[float, Any, Any]) -> Any:
    """The cubic Hermite through (t, value, derivative) nodes ``a`` and ``b``, at t in [a[0], b[0]]."""
    h = b[0] - a[0]
    if h == 0.0:
        return a[1]
    s = (t - a[0]) / h
    return (
        (1 + 2 * s) * (1 - s) ** 2 * a[1]
        + s * s * (3 - 2 * s) * b[1]
        + s * (1 - s) ** 2 * h * a[2]
        + s * s * (s - 1) * h * b[2]
    )


@dataclass
class _Spacecraft:
    name: str
    color: tuple[float, float, float, float]
    truth: deque = field(default_factory=lambda: deque(maxlen=2))  # (t, r, v) of the latest steps
    clock: deque = field(default_factory=lambda: deque(maxlen=2))  # (t, bias, drift)
    trail: deque = field(default_factory=deque)  # true positions (km) at the scene times
    estimate: Estimate | None = None
    pset: PseudorangeSet | None = None
    pending: deque = field(default_factory=deque)  # estimates waiting for the truth after them
    error: tuple[float, np.ndarray, np.ndarray] | None = None  # t, position error (m), true r (m)

    def truth_at(self, t: float) -> tuple[np.ndarray, float] | None:
        """True position (m) and clock bias (s) at t, once the truth steps bracketing t are known."""
        if len(self.truth) < 2 or len(self.clock) < 2 or self.truth[-1][0] < t or self.clock[-1][0] < t:
            return None
        if self.truth[0][0] > t or self.clock[0][0] > t:
            return None  # before the truth began, or in a gap of it
        return hermite(t, *self.truth), hermite(t, *self.clock)


class ViewModel:
    """The view of the spacecraft ``names`` over [0, ``end_s``]; ``sv_positions(t)``: the GPS SVs' true
    EME2000 positions (m, shape (n, 3)) at model time t; the trails hold the last ``trail_s``."""

    def __init__(
        self,
        names: Sequence[str],
        interval_s: float,
        end_s: float,
        sv_positions: Callable[[float], np.ndarray],
        trail_s: float = 3 * 86400.0,
    ) -> None:
        if not interval_s > 0:
            raise ValueError(f"view interval {interval_s!r}: must be > 0 s")
        self.sc = {
            n: _Spacecraft(n, SPACECRAFT_COLORS[i % len(SPACECRAFT_COLORS)]) for i, n in enumerate(names)
        }
        self.interval, self.end, self.sv_positions = float(interval_s), float(end_s), sv_positions
        self.trail_points = max(2, int(trail_s / interval_s) + 1)
        self.n_scenes = 0
        self.watermark = -math.inf
        self.inputs = {topic_name(n, row): (n, row) for n in names for row in INPUTS}

    @property
    def topics(self) -> dict[str, int]:
        """The full names of the topics the view reads, and their rank at equal stamps."""
        names = list(self.sc)
        return {full: 10 * row.order + names.index(n) for full, (n, row) in self.inputs.items()}

    def step(self, events: list[tuple[float, str, Any]], through: float) -> list[tuple[str, Any]]:
        """Records (t, full topic name, record) in stamp order, all inputs stamped <= ``through`` given;
        the outputs as (full topic name, Scene or Series)."""
        out: list[tuple[str, Any]] = []
        for t, topic, record in events:
            self._marks_before(t, out)
            name, row = self.inputs[topic]
            self._read(self.sc[name], row.name, record, out)
        self._marks_through(through, out)
        self.watermark = through
        return out

    # ---- inputs --------------------------------------------------------------------------------------
    def _read(self, sc: _Spacecraft, topic: str, record: Any, out: list) -> None:
        if topic == TRUTH_ODOM.name:
            r: OrbitState = record
            sc.truth.append((r.t, np.asarray(r.r, float), np.asarray(r.v, float)))
        elif topic == TRUTH_CLOCK.name:
            c: TruthClock = record
            sc.clock.append((c.t, float(c.clock[0]), float(c.clock[1])))
        elif topic == PSEUDORANGES.name:
            sc.pset = record
        else:
            sc.estimate = record
            sc.pending.append(record)
        while sc.pending and (truth := sc.truth_at(sc.pending[0].t)) is not None:
            self._errors(sc, sc.pending.popleft(), *truth, out)
        while sc.pending and sc.truth and sc.pending[0].t < sc.truth[0][0]:
            sc.pending.popleft()  # its truth is gone (before the truth began, or a gap): no error

    def _errors(self, sc: _Spacecraft, est: Estimate, r_true: np.ndarray, bias: float, out: list) -> None:
        error = est.state[:3] - r_true
        p = est.covariance
        values = (
            np.linalg.norm(error),
            3.0 * math.sqrt(max(np.trace(p[:3, :3]), 0.0)),
            C_LIGHT * (est.state[6] - bias),
            3.0 * C_LIGHT * math.sqrt(max(p[6, 6], 0.0)),
            est.n_used,
            est.n_edited,
        )
        out.append((errors_topic(sc.name), Series(est.t, sc.name, ERROR_NAMES, np.array(values, float))))
        sc.error = (est.t, error, r_true)
        names = list(self.sc)
        for other in self.sc.values():
            if other is sc or other.error is None or abs(other.error[0] - est.t) > PAIR_TOLERANCE_S:
                continue
            a, b = sorted((sc, other), key=lambda s: names.index(s.name))
            dr = np.linalg.norm(a.error[1] - b.error[1])
            separation = np.linalg.norm(a.error[2] - b.error[2])
            values = (dr, max(RELATIVE_FRACTION * separation, RELATIVE_FLOOR_M), separation * 1e-3)
            pair = f"{a.name}-{b.name}"
            out.append((pair_topic(a.name, b.name), Series(a.error[0], pair, PAIR_NAMES, np.array(values))))

    # ---- the scene -----------------------------------------------------------------------------------
    @property
    def next_mark(self) -> float:
        return self.n_scenes * self.interval

    def _marks_before(self, t: float, out: list) -> None:
        """The scenes of the marks before t: every record stamped <= each of them has been read."""
        while self.next_mark < t and self.next_mark <= self.end:
            self._scene(out)

    def _marks_through(self, through: float, out: list) -> None:
        while self.next_mark <= min(through, self.end):
            self._scene(out)

    def _scene(self, out: list) -> None:
        t = self.next_mark
        self.n_scenes += 1
        shapes = [Shape("earth", 0, SPHERE, EARTH, (2 * RE_KM,) * 3)]
        shapes += [Shape(f"{re:g} Re", 0, SPHERE, c, (2 * re * RE_KM,) * 3) for re, c in SPHERES]
        svs = np.asarray(self.sv_positions(t), float) * KM
        shapes.append(Shape("gps", 0, SPHERE_LIST, GPS, (MARKER_KM,) * 3, points=svs))
        for sc in self.sc.values():
            shapes += self._spacecraft(sc, t)
            if sc.truth:
                radius = np.linalg.norm(sc.truth[-1][1]) / R_EARTH
                tracked = 0 if sc.pset is None else len(sc.pset.points)
                out.append(
                    (status_topic(sc.name), Series(t, sc.name, STATUS_NAMES, np.array([radius, tracked])))
                )
        out.append((SCENE_TOPIC, Scene(t, tuple(shapes))))

    def _spacecraft(self, sc: _Spacecraft, t: float) -> list[Shape]:
        """Trail, true position and name, 3-sigma ellipsoid of the estimate, lines to the tracked SVs."""
        if not sc.truth:
            return []
        r_km = sc.truth[-1][1] * KM
        sc.trail.append(r_km)
        while len(sc.trail) > self.trail_points:
            sc.trail.popleft()
        at = tuple(r_km)
        shapes = [
            Shape(
                f"{sc.name}/trail",
                0,
                LINE_STRIP,
                (*sc.color[:3], 0.7),
                (150.0, 0, 0),
                points=np.array(sc.trail),
            ),
            Shape(f"{sc.name}/truth", 0, SPHERE, sc.color, (MARKER_KM,) * 3, position=at),
            Shape(f"{sc.name}/label", 0, TEXT_VIEW_FACING, sc.color, (0, 0, 3 * MARKER_KM), at, text=sc.name),
        ]
        if sc.estimate is not None:
            axes, q = ellipsoid(sc.estimate.covariance[:3, :3] * KM**2)
            position = tuple(sc.estimate.state[:3] * KM)
            shapes.append(
                Shape(
                    f"{sc.name}/3sigma", 0, SPHERE, (*sc.color[:3], 0.5), tuple(2 * axes), position, tuple(q)
                )
            )
        if sc.pset is not None and len(sc.pset.points):
            p = sc.pset.points
            svs = np.stack([p["x"], p["y"], p["z"]], axis=1) * KM - r_km
            lines = np.zeros((2 * len(svs), 3))
            lines[1::2] = svs
            shapes.append(Shape(f"{sc.name}/tracked", 0, LINE_LIST, TRACK, (40.0, 0, 0), at, points=lines))
        return shapes
