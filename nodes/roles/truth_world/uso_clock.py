"""The true USO clock, seed 000 eqs. 1-8 (three-state clock: bias s, drift s/s, drift rate s/s^2): its
parameters (Table 4, the Table 5 cases), the aging and umbra-event terms and the random realisation.

The clock's algebra (transition, process noise) is ``nodes.astro.clock``, which the onboard estimator
uses too.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from nodes.astro.clock import clock_noise_factor, q_from_allan
from nodes.config import require, with_case

UMBRA_EVENT_MODES = ("per_orbit", "shadow", "none")

TABLE5_CASES = {  # seed 000, Table 5: case -> (h0, h-2, q3, b1, b3)
    "baseline": (2.4e-22, 8e-28, 1e-38, 5e-9, 2e-15),
    "h0*100": (2.4e-20, 8e-28, 1e-38, 5e-9, 2e-15),
    "h-2*100": (2.4e-22, 8e-26, 1e-38, 5e-9, 2e-15),
    "q3*100": (2.4e-22, 8e-28, 1e-36, 5e-9, 2e-15),
    "b1*2": (2.4e-22, 8e-28, 1e-38, 10e-9, 2e-15),
    "b3*2": (2.4e-22, 8e-28, 1e-38, 5e-9, 4e-15),
    "all": (2.4e-20, 8e-26, 1e-36, 5e-9, 4e-15),
}


BIAS_MAX_S = 1.0  # |bias0_s| limit


@dataclass(frozen=True)
class UsoClockParams:
    """Truth-clock parameters; defaults are seed 000 Table 4's truth values.

    ``aging_turn_on_s`` is the USO turn-on time t0 of eq. 1 in model seconds (0 = the scenario epoch;
    negative if the USO was switched on before the scenario starts). ``drift_rate0`` is the total drift
    rate at t = 0: eqs. 4-5 add only the *changes* of the aging and umbra terms after it.
    """

    bias0_s: float = 3.6343e-3
    drift0: float = 1.54e-10  # s/s
    drift_rate0: float = 2.0e-15  # s/s^2
    h0: float = 2.4e-22  # s^2/s, white frequency noise (q1 = h0/2)
    h_minus2: float = 8e-28  # s^2/s^3, random-walk frequency noise (q2 = 2 pi^2 h-2)
    q3: float = 1e-38  # s^2/s^5, random-run frequency noise
    b1: float = 5e-9  # s/s, aging amplitude (eq. 1)
    b2_s: float = 10 * 86400.0  # s, aging time constant (eq. 1)
    aging_turn_on_s: float = 0.0
    b3: float = 2.0e-15  # s/s^2, umbra-event amplitude (eq. 2)
    # Where the eq. 2 events fall (see ``per_orbit_events``): "per_orbit" (the seed's worst case, one
    # event every orbit), "shadow" (only the true Earth umbras of the orbit), "none".
    umbra_events: str = "per_orbit"
    # Length of a per-orbit event (s); None = one orbital period (eq. 3: "P ... equal to the duration of
    # the event, modeled as one orbital period"). A number gives an event of that length centred on each
    # apogee (e.g. 13320 s for Table 4's "3.7 h umbra").
    umbra_event_duration_s: float | None = None

    def __post_init__(self) -> None:
        # a receiver clock more than 1 s off GPS time is not tracking at all, and c * bias must keep the
        # pseudorange's float64 resolution far below its noise (6e-8 m at 1 s, 64 m at 1e9 s)
        require(
            abs(self.bias0_s) <= BIAS_MAX_S, "uso_clock.bias0_s", self.bias0_s, f"within +-{BIAS_MAX_S} s"
        )
        for name in ("h0", "h_minus2", "q3", "b2_s"):
            value = getattr(self, name)
            require(value >= 0.0, f"uso_clock.{name}", value, ">= 0")
        require(self.b2_s > -self.aging_turn_on_s, "uso_clock.b2_s", self.b2_s, "> -aging_turn_on_s")
        modes = UMBRA_EVENT_MODES
        require(self.umbra_events in modes, "uso_clock.umbra_events", self.umbra_events, f"one of {modes}")
        d = self.umbra_event_duration_s
        ok = d is None or (
            isinstance(d, int | float) and not isinstance(d, bool) and math.isfinite(d) and d > 0
        )
        require(ok, "uso_clock.umbra_event_duration_s", d, "null (one orbital period) or a number of s > 0")

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, Any] | None) -> UsoClockParams:
        """From a scenario section; ``case: <Table 5 case>`` selects the row, other fields override it."""
        return with_case(cls, mapping, "uso_clock", TABLE5_CASES, ("h0", "h_minus2", "q3", "b1", "b3"))

    @property
    def q(self) -> tuple[float, float, float]:
        """(q1, q2, q3) process-noise variance rates of eqs. 6-8."""
        return (*q_from_allan(self.h0, self.h_minus2), self.q3)

    def aging_acceleration(self, t: np.ndarray) -> np.ndarray:
        """Eq. 1: aging drift rate b1 / ((t - t0) + b2), s/s^2, at model times ``t``."""
        return self.b1 / ((np.asarray(t, dtype=float) - self.aging_turn_on_s) + self.b2_s)


def event_acceleration(t: np.ndarray, b3: float, intervals: Sequence[tuple[float, float]]) -> np.ndarray:
    """Eq. 2: the sum over umbra events of b3 cos(2 pi (t - start)/(end - start)) on start < t <= end."""
    t = np.asarray(t, dtype=float)
    out = np.zeros_like(t)
    for start, end in intervals:
        inside = (t > start) & (t <= end)
        out[inside] += b3 * np.cos(2.0 * math.pi * (t[inside] - start) / (end - start))
    return out


def per_orbit_events(
    perigees: Sequence[float], period_s: float, t_end: float, duration_s: float | None = None
) -> list[tuple[float, float]]:
    """Eq. 2 event intervals once per orbit over [0, t_end] (model s), the seed's worst case "applied for
    every orbit ... as if for every orbit the spacecraft enters the umbra".

    ``perigees``: the perigee times of the true orbit (ascending, at least one; before the first and after
    the last they are continued every ``period_s``). With ``duration_s`` None each event runs from one
    perigee to the next (one orbital period, eq. 3, centred on the apogee where a long umbra of this orbit
    falls); back to back they make one continuous cosine, +b3 at perigee and -b3 at apogee. Otherwise each
    event lasts ``duration_s`` centred midway between consecutive perigees (the apogee).
    """
    require(
        len(perigees) > 0 and period_s > 0,
        "per_orbit_events",
        (len(perigees), period_s),
        "perigees, period > 0",
    )
    p = [float(t) for t in perigees]
    while p[0] > 0.0:
        p.insert(0, p[0] - period_s)
    while p[-1] < t_end:
        p.append(p[-1] + period_s)
    if duration_s is None:
        return list(itertools.pairwise(p))
    mids = [(a + b) / 2 for a, b in itertools.pairwise(p)]
    return [(m - duration_s / 2, m + duration_s / 2) for m in mids]


def umbra_intervals(t: np.ndarray, shadow: np.ndarray, threshold: float = 0.0) -> list[tuple[float, float]]:
    """The (start, end) model-time intervals where a sampled shadow function (1 = full Sun, 0 = umbra)
    is <= ``threshold``; boundaries are the first and last samples inside (sampling resolution). An umbra
    already in progress at the first sample starts there (its eq. 2 cosine then starts at that time)."""
    inside = np.concatenate(([False], np.asarray(shadow) <= threshold, [False]))
    edges = np.flatnonzero(np.diff(inside.astype(np.int8)))
    t = np.asarray(t, dtype=float)
    return [(float(t[a]), float(t[b - 1])) for a, b in zip(edges[::2], edges[1::2], strict=True) if b - 1 > a]


class UsoTruthClock:
    """The true USO clock of one spacecraft, propagated sequentially per eq. 4 on a fixed grid.

    Grid points are ``t_k = k * step_s`` (model seconds, k >= 0; the initial state is at t = 0). The state
    is [bias s, drift s/s, drift rate s/s^2], with bias = receiver clock reading minus true GPS time.
    The grid is generated in blocks on demand; the random draws are consumed in grid order, so a run
    is the same whatever times are queried. Between grid points ``state`` continues the last grid
    state deterministically (Taylor series, no partial-step noise: at most ~1 cm of bias at Table 4).
    """

    BLOCK = 8640  # grid steps generated at a time (one day at 10 s)

    def __init__(
        self,
        params: UsoClockParams,
        rng: np.random.Generator,
        event_intervals: Sequence[tuple[float, float]] = (),
        step_s: float = 10.0,
    ) -> None:
        require(step_s > 0.0, "uso_clock.step_s", step_s, "> 0")
        for start, end in event_intervals:
            require(end > start, "uso_clock.event_intervals", (start, end), "(start, end) with end > start")
        self.params = params
        self.step_s = float(step_s)
        self.event_intervals = tuple((float(a), float(b)) for a, b in event_intervals)
        self._rng = rng
        self._q_factor = clock_noise_factor(*params.q, self.step_s)
        self._x = np.array([[params.bias0_s, params.drift0, params.drift_rate0]])  # (n, 3) grid states

    def _deterministic_acceleration(self, t: np.ndarray) -> np.ndarray:
        p = self.params
        return p.aging_acceleration(t) + event_acceleration(t, p.b3, self.event_intervals)

    def _extend(self, n_steps: int) -> None:
        """Append ``n_steps`` grid states: eq. 4 unrolled into cumulative sums (same recursion)."""
        dt = self.step_s
        k0 = len(self._x) - 1
        t = (k0 + np.arange(n_steps + 1)) * dt
        det = np.diff(self._deterministic_acceleration(t))  # eq. 5 increments at t_{i+1}
        w = self._rng.standard_normal((n_steps, 3)) @ self._q_factor.T
        b, d, a = self._x[-1]
        acc = a + np.cumsum(det + w[:, 2])
        acc_prev = np.concatenate(([a], acc[:-1]))
        drift = d + np.cumsum(dt * acc_prev + w[:, 1])
        drift_prev = np.concatenate(([d], drift[:-1]))
        bias = b + np.cumsum(dt * drift_prev + 0.5 * dt * dt * acc_prev + w[:, 0])
        self._x = np.concatenate((self._x, np.column_stack((bias, drift, acc))))

    def grid(self, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        """Grid times (s) and states (n, 3) from t = 0 through the first grid point >= ``t_end``."""
        n = math.ceil(t_end / self.step_s - 1e-9) + 1
        while len(self._x) < n:
            self._extend(self.BLOCK)
        return np.arange(n) * self.step_s, self._x[:n]

    def states(self, t: np.ndarray) -> np.ndarray:
        """True clock states (..., 3) at model times ``t`` >= 0 (s)."""
        t = np.asarray(t, dtype=float)
        require(bool(np.all(t >= 0.0)), "uso_clock.t", float(np.min(t)), ">= 0 (clock starts at t = 0)")
        k = np.floor(t / self.step_s + 1e-12).astype(np.int64)
        _, x = self.grid(float(np.max(k, initial=0)) * self.step_s)
        b, d, a = x[k, 0], x[k, 1], x[k, 2]
        h = t - k * self.step_s
        return np.stack((b + h * d + 0.5 * h * h * a, d + h * a, a), axis=-1)

    def state(self, t: float) -> tuple[float, float, float]:
        """(bias s, drift s/s, drift rate s/s^2) at model time ``t`` (s)."""
        b, d, a = self.states(np.array(t))
        return float(b), float(d), float(a)
