"""The stall watchdog names the node that could advance and does not, and no other (pure logic).

A run's graph, as the launcher builds it: the clock driver (runs up to 1800 s ahead of the slowest
node) -> truth_world -> navigator -> geons, and the recorder following everyone. Watermarks are fed as
the nodes would publish them; wall time is given explicitly.
"""

from __future__ import annotations

import math

from nodes.launch.watchdog import STALL_S, Watchdog

CLOCK, TRUTH, NAV, GEONS, REC = (
    "/navloop/sim_clock",
    "/mms1/truth_world",
    "/mms1/navigator",
    "/mms1/geons",
    "/navloop/recorder",
)
STALL = 100.0
START = max(STALL, STALL_S)  # start-up is judged over at least the default threshold


def _graph(open_end: bool = False, pace_s: float = 0.0) -> Watchdog:
    w = Watchdog(STALL)
    w.watch(CLOCK, [TRUTH, NAV, GEONS, REC], 0.0, lead_s=1800.0, pace_s=pace_s)
    w.watch(TRUTH, [CLOCK], 0.0)
    w.watch(NAV, [TRUTH], 0.0)
    w.watch(GEONS, [NAV], 0.0)
    w.watch(REC, [CLOCK, TRUTH, NAV, GEONS], 0.0, open_end=open_end)
    return w


def _marks(w: Watchdog, now: float, **marks: float) -> None:
    names = {"clock": CLOCK, "truth": TRUTH, "nav": NAV, "geons": GEONS, "rec": REC}
    for key, t in marks.items():
        w.on_progress(names[key], t, False, now)


def _stalled(w: Watchdog, now: float) -> list[str]:
    return [s.node for s in w.stalls(now)]


def test_the_first_node_of_a_stuck_chain_is_named() -> None:
    for stuck, marks in [
        (TRUTH, {"clock": 3600.0, "truth": 1800.0, "nav": 1800.0, "geons": 1800.0, "rec": 1800.0}),
        (NAV, {"clock": 3600.0, "truth": 3600.0, "nav": 1800.0, "geons": 1800.0, "rec": 1800.0}),
        (GEONS, {"clock": 3600.0, "truth": 3600.0, "nav": 3600.0, "geons": 1800.0, "rec": 1800.0}),
        (REC, {"clock": 3600.0, "truth": 3600.0, "nav": 3600.0, "geons": 3600.0, "rec": 1800.0}),
        (CLOCK, {"clock": 3600.0, "truth": 3600.0, "nav": 3600.0, "geons": 3600.0, "rec": 3600.0}),
    ]:
        w = _graph()
        _marks(w, 10.0, **marks)
        assert _stalled(w, 10.0 + STALL - 1) == []  # not before the threshold
        assert _stalled(w, 10.0 + STALL + 1) == [stuck]
        s = w.stalls(10.0 + STALL + 1)[0]
        assert s.quiet_s > STALL and s.inputs_through > s.watermark - (1800.0 if stuck == CLOCK else 0.0)


def test_a_slow_run_is_not_a_stalled_one() -> None:
    """Every watermark moves, however slowly in wall time: nothing to report, ever."""
    w = _graph()
    for k in range(1, 50):
        now = k * 0.9 * STALL  # one 30-s step per 90 % of the threshold
        t = 30.0 * k
        _marks(w, now, clock=t + 1800.0, truth=t, nav=t, geons=t, rec=t)
        assert _stalled(w, now + 0.8 * STALL) == []


def test_done_and_open_ended_nodes_are_not_stalled() -> None:
    w = _graph(open_end=True)
    for name in (CLOCK, TRUTH, NAV, GEONS):
        w.on_progress(name, 3600.0, True, 10.0)
    w.on_progress(REC, 3600.0, False, 10.0)  # waiting for an external node to be quiet
    assert _stalled(w, 10.0 + 10 * STALL) == []
    closed = _graph()
    for name in (CLOCK, TRUTH, NAV, GEONS):
        closed.on_progress(name, 3600.0, True, 10.0)
    closed.on_progress(REC, 1800.0, False, 10.0)
    assert _stalled(closed, 10.0 + STALL + 1) == [REC]


def test_a_paced_clock_has_its_pace_added() -> None:
    w = _graph(pace_s=300.0)  # --rate 0.1: a 30-s tick every 300 s of wall time
    _marks(w, 10.0, clock=3600.0, truth=3600.0, nav=3600.0, geons=3600.0, rec=3600.0)
    assert _stalled(w, 10.0 + STALL + 299) == []
    assert _stalled(w, 10.0 + STALL + 301) == [CLOCK]


def test_start_up_names_who_has_not_announced_itself() -> None:
    w = _graph()
    ready = -1.0e9  # SimNode's announcement watermark
    for name, at in ((CLOCK, 5.0), (TRUTH, 6.0), (NAV, 40.0)):
        w.on_progress(name, ready, False, at)
    assert not w.started() and w.stalls(200.0) == []  # no verdict on running nodes before the start
    assert w.start_stalled(40.0 + START - 1) == []
    assert w.start_stalled(40.0 + START + 1) == [GEONS, REC]
    w.on_progress(GEONS, ready, False, 150.0)
    w.on_progress(REC, ready, False, 151.0)
    assert w.started() and w.start_stalled(1e6) == []
    assert not math.isinf(w.nodes[GEONS].watermark)


def test_a_short_stall_timeout_does_not_shorten_start_up() -> None:
    """``--stall-timeout 10`` judges a running node over 10 s, but start-up (imports, DDS discovery: what a
    loaded machine stretches) still gets the default threshold; a longer timeout lengthens both."""
    short = Watchdog(10.0)
    short.watch(CLOCK, [], 0.0)
    short.watch(TRUTH, [CLOCK], 0.0)
    short.on_progress(CLOCK, -1.0e9, False, 1.0)
    assert short.start_stalled(1.0 + 11.0) == []
    assert short.start_stalled(1.0 + STALL_S + 1) == [TRUTH]
    assert Watchdog(2 * STALL_S).startup_s == 2 * STALL_S
    assert math.isinf(Watchdog(math.inf).startup_s)


def test_a_node_the_launcher_has_not_heard_is_not_judged() -> None:
    """Discovery can be late for the launcher alone: once simulated time runs, the run has started
    (the clock driver heard every node), and a node the launcher never heard is not called stalled."""
    w = _graph()
    _marks(w, 10.0, clock=3600.0, nav=1800.0, geons=1800.0, rec=1800.0)  # truth_world not heard yet
    assert w.started()
    assert _stalled(w, 10.0 + 10 * STALL) == []  # truth unseen; nav waits on it
