"""``analyze`` on synthetic bags whose errors are known by construction: truth (two-body Phase 2b
orbits) plus a chosen offset history. Two bags put every requirement just under, then just over, its
threshold; the report must give exactly those worst values, times and verdicts."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from synthetic import SyntheticSpacecraft, kepler_states, write_bag

from nodes.analysis.bagio import read_bag
from nodes.analysis.report import analyze
from nodes.analysis.requirements import RELATIVE_FLOOR_M, RELATIVE_FRACTION
from nodes.astro.constants import MU_EARTH, RE
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "GPS")
RP, RA = 1.2 * RE, 25.0 * RE
A, E = (RP + RA) / 2, (RA - RP) / (RA + RP)
N_MOTION = np.sqrt(MU_EARTH / A**3)
ELEMENTS = {
    "mms1": (A, E, 0.5, 0.2, 0.3, 0.0),
    "mms2": (A, E, 0.5, 0.2, 0.3, -60.0 * N_MOTION),  # 60 s behind: ~29 km apart at apogee
}
T_END = 100_000.0
T_TRUTH = np.arange(0.0, T_END + 1.0, 10.0)
T_EST = np.arange(0.0, T_END - 60.0, 60.0) + 3.6343e-3  # receiver time tags: off the truth grid
I_CLOCK, I_REL = 500, 20  # estimates where the clock error (8.3 h) and relative error (20 min) peak
COV = np.diag([25.0**2] * 3 + [0.01**2] * 3 + [(1e-4) ** 2, 1e-18, 1e-28])
MANEUVERS = (np.arange(90_000.0, 90_060.0 + 1, 10.0), np.arange(95_000.0, 95_030.0 + 1, 10.0))


def mean_sma_function():
    """The analysis' default: Brouwer-Lyddane mean SMA (nodes.astro.elements, J2-J5)."""
    from nodes.analysis.requirements import default_mean_sma

    return default_mean_sma()


def two_body_predictor(t0: float, x0: np.ndarray, t_end: float):
    """Stand-in for the onboard model: two-body, matching the synthetic truth's dynamics."""

    def f(_t, y):
        s = y.reshape(-1, 6)
        acc = -MU_EARTH * s[:, :3] / np.linalg.norm(s[:, :3], axis=1, keepdims=True) ** 3
        return np.hstack([s[:, 3:], acc]).ravel()

    times = np.append(np.arange(t0, t_end, 60.0), t_end)
    sol = solve_ivp(f, (t0, t_end), x0.ravel(), method="DOP853", t_eval=times, rtol=1e-12, atol=1e-6)
    return times, sol.y.T.reshape(len(times), -1, 6)


def _window(t: np.ndarray, t1: float, t2: float, ramp: float) -> np.ndarray:
    """1 on [t1, t2], smooth (raised-cosine) ramps of ``ramp`` seconds, 0 outside."""
    up = np.clip((t - (t1 - ramp)) / ramp, 0, 1)
    down = np.clip(((t2 + ramp) - t) / ramp, 0, 1)
    return np.minimum(0.5 - 0.5 * np.cos(np.pi * up), 0.5 - 0.5 * np.cos(np.pi * down))


def _truth_clock(t: np.ndarray) -> np.ndarray:
    b0, d0, a0 = 3.6343e-3, 1.54e-10, 2.0e-15
    return np.column_stack([b0 + d0 * t + a0 * t**2 / 2, d0 + a0 * t, np.full_like(t, a0)])


def _scenario(margin: float) -> dict:
    """Offset amplitudes putting every requirement at ``margin`` x its threshold."""
    truth = {n: kepler_states(T_EST, *el) for n, el in ELEMENTS.items()}
    sep = np.linalg.norm(truth["mms1"][:, :3] - truth["mms2"][:, :3], axis=1)
    threshold = np.maximum(RELATIVE_FRACTION * sep, RELATIVE_FLOOR_M)
    # mms1: a 50-m position bump at 22 h (RSS peak), a velocity offset along track over 4-10 h (mean SMA)
    dr1 = 50.0 * np.exp(-(((T_EST - 22 * 3600.0) / 1500.0) ** 2))[:, None] * np.array([1.0, 2.0, 2.0]) / 3.0
    # mms2: mms1's error plus a bump at 20 min, below 3 Re (relative error = the bump exactly)
    bump = np.exp(-(((T_EST - T_EST[I_REL]) / 150.0) ** 2))
    dr2 = dr1 + (margin * threshold * bump)[:, None] * np.array([0.0, 0.6, -0.8])
    dclock = margin * 325e-6 * np.exp(-(((T_EST - T_EST[I_CLOCK]) / 600.0) ** 2))
    v1 = truth["mms1"][:, 3:]
    radius = np.linalg.norm(truth["mms1"][:, :3], axis=1) / RE
    assert radius[T_EST[I_REL] + 1500 > T_EST].max() < 3.0
    along = v1 / np.linalg.norm(v1, axis=1)[:, None]
    window = _window(T_EST, 4 * 3600.0, 10 * 3600.0, 1800.0)[:, None] * along
    fn = mean_sma_function()
    above = radius > 3.0

    def sma_peak(k: float) -> float:
        x = truth["mms1"][above]
        est = x + np.hstack([dr1, k * window])[above]
        return float(np.max(np.abs(fn(est[:, :3], est[:, 3:]) - fn(x[:, :3], x[:, 3:]))))

    k = brentq(lambda k: sma_peak(k) - 100.0 * margin, 0.0, 1.0, xtol=1e-12)
    dv2 = np.zeros((len(T_EST), 3))
    dv2[0] = [0.0, 0.0, 1.0]  # only the prediction's initial state

    def growth(q: float) -> float:
        x0 = np.array([truth["mms1"][0], truth["mms2"][0] + np.r_[0, 0, 0, q * dv2[0]]])
        times, states = two_body_predictor(T_EST[0], x0, T_EST[0] + 86400.0)
        rel_true = (
            kepler_states(times, *ELEMENTS["mms1"])[:, :3] - kepler_states(times, *ELEMENTS["mms2"])[:, :3]
        )
        rel = np.linalg.norm(states[:, 0, :3] - states[:, 1, :3] - rel_true, axis=1)
        return float(np.max(rel - rel[0]))

    q = brentq(lambda q: growth(q) - 200.0 * margin, 0.0, 1.0, xtol=1e-12)
    return {
        "truth": truth,
        "offsets": {
            "mms1": (dr1, k * window, dclock),
            "mms2": (dr2, q * dv2, np.zeros(len(T_EST))),
        },
        "expect": {
            "clock": margin * 325e-6,
            "sma": sma_peak(k),
            "rel_threshold": threshold[I_REL],
            "growth": growth(q),
            "pos1": np.max(np.linalg.norm(dr1, axis=1)),
        },
    }


def _bag(tmp_path, margin: float):
    sc = _scenario(margin)
    craft = []
    for name, (dr, dv, dclock) in sc["offsets"].items():
        x = np.zeros((len(T_EST), 9))
        x[:, :6] = sc["truth"][name] + np.hstack([dr, dv])
        x[:, 6:] = _truth_clock(T_EST)
        x[:, 6] += dclock
        craft.append(
            SyntheticSpacecraft(
                name,
                T_TRUTH,
                kepler_states(T_TRUTH, *ELEMENTS[name]),
                _truth_clock(T_TRUTH),
                T_EST,
                x,
                COV,
                n_sv=(np.arange(len(T_EST)) % 9),
                accel_t=np.concatenate(MANEUVERS),
                accel=np.tile([0.0, 2e-3, 0.0], (sum(len(m) for m in MANEUVERS), 1)),
            )
        )
    path = write_bag(tmp_path / f"bag_{margin}", EPOCH, {"name": f"known_{margin}"}, craft, for_tools=False)
    return path, sc["expect"]


@pytest.fixture(scope="module", params=[0.995, 1.005], ids=["just_under", "just_over"])
def analysed(request, tmp_path_factory):
    margin = request.param
    tmp = tmp_path_factory.mktemp("known")
    path, expect = _bag(tmp, margin)
    bag = read_bag(path, jobs=2)
    report = analyze(
        bag,
        tmp / "out",
        predictor=two_body_predictor,
        make_plots=margin > 1,
    )
    return margin, expect, report, tmp / "out", bag


def test_verdicts_at_the_thresholds(analysed) -> None:
    margin, expect, report, _, _ = analysed
    v = {x["id"]: x for x in report["verdicts"]}
    assert [x["id"] for x in report["verdicts"]] == [
        "clock_bias",
        "mean_sma",
        "relative_position",
        "relative_prediction",
    ]
    for x in v.values():
        assert x["passed"] is (margin < 1), x
    assert v["clock_bias"]["worst"] == pytest.approx(expect["clock"], rel=1e-9)
    assert v["clock_bias"]["where"] == "mms1"
    assert v["clock_bias"]["t_h"] == pytest.approx(T_EST[I_CLOCK] / 3600, abs=1e-6)
    assert v["mean_sma"]["worst"] == pytest.approx(expect["sma"], abs=0.01)
    assert abs(expect["sma"] - 100.0 * margin) < 0.05  # the construction hit its target
    assert v["relative_position"]["threshold"] == pytest.approx(expect["rel_threshold"], rel=1e-9)
    assert v["relative_position"]["worst"] == pytest.approx(margin * expect["rel_threshold"], rel=1e-9)
    assert v["relative_position"]["t_h"] == pytest.approx(T_EST[I_REL] / 3600, abs=1e-6)
    assert v["relative_prediction"]["worst"] == pytest.approx(expect["growth"], abs=0.01)
    assert abs(expect["growth"] - 200.0 * margin) < 0.05
    assert v["relative_prediction"]["where"] == "mms1-mms2"
    # the relative bump peaks 20 min after the first estimate: flagged as possibly the initial convergence
    assert ("initial convergence?" in v["relative_position"]["note"]) is (margin > 1)
    assert "initial convergence?" not in v["clock_bias"]["note"]


def test_error_series_and_summary(analysed) -> None:
    margin, expect, report, out, _ = analysed
    s1 = report["spacecraft"]["mms1"]
    assert s1["max"]["pos_rss_m"]["value"] == pytest.approx(expect["pos1"], abs=1e-6)
    assert s1["max"]["pos_rss_m"]["t_h"] == pytest.approx(22.0, abs=30 / 3600)
    assert s1["max"]["clock_bias_s"]["value"] == pytest.approx(expect["clock"], rel=1e-9)
    assert s1["n_estimates"] == len(T_EST) and s1["n_estimates_without_truth"] == 0
    assert [m["label"] for m in s1["maneuvers"]] == ["M1", "M2"]
    assert s1["maneuvers"][0]["start_h"] == pytest.approx(89_990 / 3600, abs=1e-6)
    assert s1["maneuvers"][1]["delta_v_m_s"] == pytest.approx(4 * 10 * 2e-3)
    after = s1["max_after_last_maneuver"]
    assert after["after"] == "M2" and after["from_h"] == pytest.approx(95_030 / 3600, abs=1e-6)
    assert after["pos_rss_m"]["t_h"] > 95_030 / 3600 and after["pos_rss_m"]["value"] < 1e-3  # bumps are over
    assert s1["svs_tracked"] == {
        "max": 8,
        "mean": pytest.approx(np.mean(np.arange(len(T_EST)) % 9)),
        "sets": len(T_EST),
        "sets_with_none": len(range(0, len(T_EST), 9)),
    }
    # formal 3-sigma RSS position = 3 * 25 * sqrt(3) = 130 m > every position error: all consistent
    assert s1["consistency_3sigma_pct"]["position"] == 100.0
    assert 0 < s1["consistency_3sigma_pct"]["clock_bias"] < 100.0  # the 325-us bump exceeds 3 x 100 us
    saved = json.loads((out / "report.json").read_text())
    assert saved["schema"] == "navloop-analysis/1" and saved["verdicts"] == report["verdicts"]
    md = (out / "report.md").read_text()
    assert md.index("| requirement |") < md.index("| spacecraft |")
    assert ("**FAIL**" in md) is (margin > 1)
    if margin > 1:
        assert sorted(report["plots"]) == sorted(
            [
                f"{n}_{k}.png"
                for n in ("mms1", "mms2")
                for k in ("radius_svs", "clock", "position", "velocity")
            ]
            + ["relative_position.png"]
        )
        assert all((out / p).stat().st_size > 10_000 for p in report["plots"])


def test_settling_period_is_left_out_of_the_verdicts(analysed, tmp_path) -> None:
    margin, _, _, _, bag = analysed
    if margin < 1:
        pytest.skip("one margin suffices")
    settle = T_EST[I_CLOCK] + 3 * 3600.0  # after the clock bump (and the relative bump, at 20 min)
    report = analyze(bag, tmp_path, predictor=two_body_predictor, make_plots=False, settle_s=settle)
    v = {x["id"]: x for x in report["verdicts"]}
    assert report["settle_h"] == pytest.approx(settle / 3600, abs=1e-6)
    assert v["clock_bias"]["passed"] and v["clock_bias"]["worst"] < 1e-12
    assert v["relative_position"]["passed"] and v["relative_position"]["t_h"] >= settle / 3600
    s1 = report["spacecraft"]["mms1"]
    assert s1["n_estimates_settling"] == int(np.sum(settle > T_EST))
    assert s1["n_estimates"] == int(np.sum(settle <= T_EST))
    assert v["relative_prediction"]["passed"] is None  # no day of truth after the settling period
