"""Tracking schedules by the rules of seed 001: 20-minute contacts, 10-minute hand-overs between
spacecraft on a tracker, round robin MMS1 -> MMS4, DSN contacts per revolution, SN filling the gaps, and
the thermal/power limit of 2.5 h of tracking in any 6 h per spacecraft. All times are s since the
scenario epoch on the visibility grid ``t`` (uniform step).

How the rules are turned into a schedule (the seed does not spell this out):
- DSN first. The arc is cut into revolutions at the reference orbit's apogees (the maneuvers are at
  apogee, so "the first post-burn orbit" runs apogee to apogee). A revolution asking for n contacts is
  cut into n equal slots; in each slot the spacecraft, in round-robin order, get the earliest feasible
  contact on any DSN station (falling back to later in the revolution if the slot has none). A
  revolution only partly inside the arc asks for ceil(n x covered fraction) contacts.
- Then SN: repeatedly the spacecraft whose earliest feasible contact on any relay starts first (ties
  broken round robin) gets it, until nothing feasible is left in the arc.
- Feasible: the tracker sees the spacecraft for the whole contact, the tracker is free (with the
  hand-over gap after and before its other contacts), the spacecraft is not tracked by anyone else,
  and the spacecraft's tracked time in every 6-h window stays <= 2.5 h.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import maximum_filter1d


@dataclass(frozen=True)
class Contact:
    spacecraft: str
    tracker: str
    kind: str  # "dsn" | "sn"
    start: float  # s
    end: float  # s

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass(frozen=True)
class ScheduleRules:
    contact_s: float = 1200.0
    handover_s: float = 600.0
    dsn_per_rev: tuple[int, ...] = (3,)  # per revolution from the arc start; the last value repeats
    use_sn: bool = True
    budget_s: float = 2.5 * 3600.0
    budget_window_s: float = 6.0 * 3600.0


def _starts_fully_visible(mask: np.ndarray, n_pts: int) -> np.ndarray:
    """ok[k]: mask true on grid points k .. k+n_pts-1."""
    c = np.concatenate([[0], np.cumsum(mask, dtype=np.int64)])
    ok = np.zeros(mask.size, bool)
    if mask.size >= n_pts:
        ok[: mask.size - n_pts + 1] = (c[n_pts:] - c[:-n_pts]) == n_pts
    return ok


def _window_max(x: np.ndarray, a: int, b: int) -> np.ndarray:
    """y[s] = max(x[s + a], ..., x[s + b]), values outside x counting as 0."""
    size = b - a + 1
    pad = abs(a) + abs(b) + size
    z = maximum_filter1d(np.concatenate([np.zeros(pad), x, np.zeros(pad)]), size, mode="constant")
    start = pad + a + size // 2
    return z[start : start + x.size]


def _window_max_at(x: np.ndarray, a: int, b: int, idx: np.ndarray) -> np.ndarray:
    """``_window_max(x, a, b)[idx]`` computed over the span of ``idx`` only."""
    lo, hi = int(idx[0]), int(idx[-1])  # idx ascending
    start, stop = lo + a, hi + b + 1
    seg = np.zeros(stop - start)
    s0, s1 = max(start, 0), min(stop, x.size)
    if s1 > s0:
        seg[s0 - start : s1 - start] = x[s0:s1]
    return _window_max(seg, 0, b - a)[idx - lo]


SCREEN_CHUNK = 256  # candidate starts screened at a time, earliest first


class _Book:
    """The contacts so far, with the start times still allowed per tracker and per spacecraft, and
    each spacecraft's tracked time per budget window (on the grid, for a fast budget screen)."""

    def __init__(self, t: np.ndarray, rules: ScheduleRules) -> None:
        self.t, self.rules = t, rules
        self.dt = float(t[1] - t[0])
        self.contacts: list[Contact] = []
        self._free: dict[str, np.ndarray] = {}
        self._window: dict[str, np.ndarray] = {}  # sc -> tracked grid steps in [t_j, t_j + window)
        self._occupied: dict[str, np.ndarray] = {}  # sc -> 1 on the grid steps it is tracked

    def free(self, name: str) -> np.ndarray:
        return self._free.setdefault(name, np.ones(self.t.size, bool))

    def add(self, c: Contact) -> None:
        r, t = self.rules, self.t
        self.contacts.append(c)
        # tracker: keep the hand-over gap on both sides; spacecraft: just no overlap
        self.free(c.tracker)[(t > c.start - r.contact_s - r.handover_s) & (t < c.end + r.handover_s)] = False
        self.free("sc:" + c.spacecraft)[(t > c.start - r.contact_s) & (t < c.end)] = False
        occ = self._occupied.setdefault(c.spacecraft, np.zeros(t.size))
        occ[(t >= c.start - 1e-9) & (t < c.end - 1e-9)] = 1.0
        w = round(r.budget_window_s / self.dt)
        total = np.concatenate([[0.0], np.cumsum(occ)])  # whole numbers: the differences are exact
        self._window[c.spacecraft] = total[np.minimum(np.arange(t.size) + w, t.size)] - total[:-1]

    def earliest(
        self, can_start: np.ndarray, sc: str, tracker: str, t_from: float, t_to: float
    ) -> float | None:
        """Earliest feasible start in [t_from, t_to - contact] for ``sc`` on ``tracker``, or None."""
        t, r = self.t, self.rules
        ok = can_start & self.free(tracker) & self.free("sc:" + sc)
        ok &= (t >= t_from - 1e-9) & (t + r.contact_s <= t_to + 1e-9)
        cand = np.flatnonzero(ok)
        if sc not in self._window or cand.size == 0:
            return float(t[cand[0]]) if cand.size else None
        # screen with the grid window sums: a window that holds the whole new contact must stay within
        # budget (else infeasible); if even the worst window overlapping it does, it is feasible
        cw, n_c = self._window[sc], round(r.contact_s / self.dt)
        n_w, n_b = round(r.budget_window_s / self.dt), r.budget_s / self.dt + 1e-6
        mine = [c for c in self.contacts if c.spacecraft == sc]
        for chunk in np.split(cand, np.arange(SCREEN_CHUNK, cand.size, SCREEN_CHUNK)):
            sure = _window_max_at(cw, -n_w + 1, n_c - 1, chunk) + n_c <= n_b
            never = _window_max_at(cw, n_c - n_w, 0, chunk) + n_c > n_b
            for k, is_sure, is_never in zip(chunk, sure, never, strict=True):
                if is_sure or (not is_never and _within_budget(mine, t[k], t[k] + r.contact_s, r)):
                    return float(t[k])
        return None


def _within_budget(existing: list[Contact], start: float, end: float, rules: ScheduleRules) -> bool:
    """Tracked time in every window of ``budget_window_s`` stays <= budget with [start, end] added."""
    spans = sorted([(c.start, c.end) for c in existing] + [(start, end)])
    w = rules.budget_window_s
    # the worst window starts at some contact start or ends at some contact end
    for a in [s for s, _ in spans] + [e - w for _, e in spans]:
        covered = sum(max(0.0, min(e, a + w) - max(s, a)) for s, e in spans)
        if covered > rules.budget_s + 1e-6:
            return False
    return True


def _best(book: _Book, starts, sc: str, trackers: list[str], t_from: float, t_to: float):
    """(start, tracker) of the earliest feasible contact over ``trackers``, or None."""
    found = [
        (s, name)
        for name in trackers
        if (s := book.earliest(starts[sc][name], sc, name, t_from, t_to)) is not None
    ]
    return min(found) if found else None


def build_schedule(
    t: np.ndarray,
    visible: dict[str, dict[str, np.ndarray]],
    kinds: dict[str, str],
    spacecraft: list[str],
    arc: tuple[float, float],
    apogees: list[float],
    period_s: float,
    rules: ScheduleRules,
    extra: tuple[tuple[str, float], ...] = (),
) -> list[Contact]:
    """Schedule over ``arc`` = (start, end) s. ``visible[sc][tracker]`` is a boolean mask on ``t``;
    ``kinds[tracker]`` is "dsn" or "sn"; ``apogees`` the reference apogee times and ``period_s`` the orbital period (s); ``extra`` adds, after
    the routine DSN contacts, one contact per spacecraft on each (tracker, earliest start s)."""
    dt = float(t[1] - t[0])
    n_pts = round(rules.contact_s / dt) + 1
    starts = {sc: {tr: _starts_fully_visible(m, n_pts) for tr, m in visible[sc].items()} for sc in spacecraft}
    dsn = [tr for tr, k in kinds.items() if k == "dsn"]
    sn = [tr for tr, k in kinds.items() if k == "sn"]
    book = _Book(t, rules)

    def add(sc: str, hit: tuple[float, str]) -> None:
        s, tr = hit
        book.add(Contact(sc, tr, kinds[tr], s, s + rules.contact_s))

    t0, t1 = arc
    bounds = [t0, *[a for a in apogees if t0 < a < t1], t1]
    for i, (a, b) in enumerate(itertools.pairwise(bounds)):
        n_req = rules.dsn_per_rev[min(i, len(rules.dsn_per_rev) - 1)]
        n = min(n_req, math.ceil(n_req * (b - a) / period_s - 1e-9))
        for j in range(n):
            slot = a + j * (b - a) / n
            for sc in spacecraft:
                hit = _best(book, starts, sc, dsn, slot, a + (j + 1) * (b - a) / n)
                hit = hit or _best(book, starts, sc, dsn, slot, b)
                if hit:
                    add(sc, hit)
    for tracker, after in extra:
        for sc in spacecraft:
            hit = _best(book, starts, sc, [tracker], after, t1)
            if hit:
                add(sc, hit)
    if rules.use_sn and sn:
        rr = 0
        while True:
            hits = []
            for k in range(len(spacecraft)):
                sc = spacecraft[(rr + k) % len(spacecraft)]
                hit = _best(book, starts, sc, sn, t0, t1)
                if hit:
                    hits.append((hit[0], k, sc, hit))
            if not hits:
                break
            _, k, sc, hit = min(hits)
            add(sc, hit)
            rr = (spacecraft.index(sc) + 1) % len(spacecraft)
    return sorted(book.contacts, key=lambda c: (c.start, c.spacecraft))


def select(contacts: list[Contact], t0: float, t1: float, kinds: set[str]) -> list[Contact]:
    """The contacts of the given tracker kinds lying inside [t0, t1] (s): a shorter or DSN-only arc
    extracted from a longer schedule, as in the seed."""
    return [c for c in contacts if c.kind in kinds and c.start >= t0 - 1e-9 and c.end <= t1 + 1e-9]
