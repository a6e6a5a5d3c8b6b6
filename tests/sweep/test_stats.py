"""Sweep statistics against hand computations: percentiles, pass fractions, the paired bootstrap interval
(exact on cases where it can be enumerated), and a summary built from synthetic task reports."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from nodes.sweep import stats
from nodes.sweep.run import Outcome
from nodes.sweep.spec import load_sweep
from nodes.sweep.summary import summarize
from nodes.sweep.task import SERIES, Task, TaskResult

SHORT = Path(__file__).parents[1] / "emulator" / "short_mms1.yaml"


def test_describe_by_hand() -> None:
    d = stats.describe([4.0, 1.0, None, 10.0, 3.0, 2.0, float("nan")])
    # sorted 1 2 3 4 10 (n = 5): percentile p sits at rank p/100 * 4 between order statistics
    assert d == {
        "n": 5,
        "mean": 4.0,
        "median": 3.0,
        "p5": pytest.approx(1.0 + 0.2 * (2.0 - 1.0)),  # rank 0.2
        "p95": pytest.approx(4.0 + 0.8 * (10.0 - 4.0)),  # rank 3.8
        "min": 1.0,
        "max": 10.0,
    }
    assert stats.describe([None])["n"] == 0 and stats.describe([None])["median"] is None


def test_pass_fraction() -> None:
    assert stats.pass_fraction([True, False, None, True]) == {"passed": 2, "of": 3, "fraction": 2 / 3}
    assert stats.pass_fraction([None, None]) == {"passed": 0, "of": 0, "fraction": None}


def test_a_constant_paired_ratio_has_a_point_interval() -> None:
    b = [3.0, 5.0, 11.0, 2.0]
    r = stats.paired_ratio([1.5 * v for v in b], b)
    assert r["ratio"] == pytest.approx(1.5) and r["ci95"] == pytest.approx([1.5, 1.5]) and r["significant"]
    same = stats.paired_ratio(b, b)
    assert same["ci95"] == [1.0, 1.0] and same["significant"] is False  # an interval [1, 1] holds 1


def test_two_seeds_interval_spans_the_per_seed_ratios() -> None:
    """With two seeds the resamples are {0,0}, {0,1}, {1,1} with probabilities 1/4, 1/2, 1/4, so the
    2.5 % and 97.5 % points are exactly the two single-seed ratios."""
    r = stats.paired_ratio([2.0, 9.0], [1.0, 3.0])
    assert r["ratio"] == pytest.approx(11.0 / 4.0)
    assert r["ci95"] == pytest.approx([2.0, 3.0]) and r["significant"]  # both seeds say "larger"
    r = stats.paired_ratio([2.0, 1.0], [1.0, 2.0])
    assert r["ci95"] == pytest.approx([0.5, 2.0]) and not r["significant"]
    assert stats.paired_ratio([2.0], [1.0]) == {"n": 1, "ratio": 2.0, "ci95": None, "significant": None}
    assert stats.paired_ratio([2.0, None, 4.0], [1.0, 5.0, None])["n"] == 1  # pairs only where both exist


def test_bootstrap_interval_matches_the_exact_resampling_distribution() -> None:
    """Five seeds: all 5^5 equally likely ordered resamples, enumerated; the seeded bootstrap's
    interval is within a resampling error of the exact distribution's 2.5 and 97.5 % points."""
    x, b = np.array([1.2, 3.1, 0.7, 2.2, 5.0]), np.array([1.0, 2.0, 1.1, 1.6, 3.0])
    exact = np.array([x[list(i)].sum() / b[list(i)].sum() for i in itertools.product(range(5), repeat=5)])
    lo, hi = np.percentile(exact, [2.5, 97.5])
    r = stats.paired_ratio(x, b)
    assert r["ratio"] == pytest.approx(x.sum() / b.sum())
    spread = hi - lo
    assert abs(r["ci95"][0] - lo) < 0.02 * spread and abs(r["ci95"][1] - hi) < 0.02 * spread
    assert stats.paired_ratio(x, b) == r  # seeded: the same interval every time


def test_bands_interpolate_onto_a_common_grid() -> None:
    t1, t2 = np.array([0.0, 100.0, 200.0]), np.array([10.0, 110.0, 190.0])
    grid, pct = stats.bands([t1, t2], [t1 * 2.0, np.full(3, 5.0)], step=50.0)
    assert np.array_equal(grid, [10.0, 60.0, 110.0, 160.0])  # the span both seeds cover
    assert np.allclose(pct[1], (grid * 2.0 + 5.0) / 2.0)  # median of two = their mean
    assert np.allclose(pct[0], np.minimum(grid * 2, 5) + 0.05 * np.abs(grid * 2 - 5))


def _report(pos: float, bias: float, bias_passed: bool) -> dict:
    """A task report with the fields the summary reads (synthetic: values chosen by the test)."""
    mx = {"clock_bias_s": {"value": bias, "t_h": 1.0}, "pos_rss_m": {"value": pos, "t_h": 2.0}}
    mx["vel_rss_m_s"] = {"value": pos / 1000.0, "t_h": 2.0}
    verdicts = [{"id": "clock_bias", "worst": bias, "passed": bias_passed}]
    verdicts += [{"id": v, "worst": None, "passed": None} for v in ("mean_sma", "relative_position")]
    verdicts += [{"id": "relative_prediction", "worst": None, "passed": None}]
    return {"spacecraft": {"mms1": {"max": mx, "max_after_last_maneuver": None}}, "verdicts": verdicts}


def test_summary_of_synthetic_reports(tmp_path) -> None:
    spec = {"base": str(SHORT), "seeds": 4, "cases": [{"name": "baseline"}, {"name": "worse"}]}
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(spec))
    sweep = load_sweep(tmp_path / "s.yaml")
    pos = {"baseline": [10.0, 20.0, 30.0, 40.0], "worse": [12.0, 25.0, 33.0, 50.0]}
    series = {f"mms1/{k}": np.linspace(0.0, 3600.0, 7) + 1.0 for k in SERIES}
    outcomes = []
    for seed in sweep.seeds:
        for case in sweep.cases:
            task = Task(case.name, case.slug, seed, "batch", {}, 0.0, "code")
            if case.name == "worse" and seed == 3:
                outcomes.append(Outcome(task, error="TaskError: it broke"))
                continue
            bias = 1e-4 * seed * (1 if case.name == "baseline" else 4)
            report = _report(pos[case.name][seed - 1], bias, bias < 3.25e-4)
            outcomes.append(Outcome(task, TaskResult(task.key, case.name, seed, "batch", report, series)))
    summary = summarize(sweep, outcomes, tmp_path, 1.0, {"mode": "batch"}, plots=True)
    assert json.loads((tmp_path / "sweep.json").read_text()) == summary
    base, worse = summary["cases"]
    assert base["status"] == "done" and worse["status"] == "partial" and worse["seeds_done"] == 3
    assert worse["failures"] == [{"seed": 3, "error": "TaskError: it broke"}]
    assert base["stats"]["max_pos_rss_m"] == stats.describe([10.0, 20.0, 30.0, 40.0])
    assert worse["stats"]["max_pos_rss_m"]["median"] == 25.0 and worse["stats"]["max_pos_rss_m"]["n"] == 3
    # clock bias 1e-4 * seed * 4 for "worse": seed 1 passes (4e-4 > 3.25e-4 fails): 0 of 3
    assert base["pass_fraction"]["clock_bias"] == {"passed": 3, "of": 4, "fraction": 0.75}
    assert worse["pass_fraction"]["clock_bias"] == {"passed": 0, "of": 3, "fraction": 0.0}
    assert worse["pass_fraction"]["mean_sma"]["of"] == 0
    # paired over the seeds both have (1, 2, 4): (12 + 25 + 50) / (10 + 20 + 40)
    ratio = worse["vs_baseline"]["max_pos_rss_m"]
    assert ratio["n"] == 3 and ratio["ratio"] == pytest.approx(87.0 / 70.0)
    assert ratio == stats.paired_ratio([12.0, 25.0, 50.0], [10.0, 20.0, 40.0])
    assert worse["vs_baseline"]["max_clock_bias_s"]["ci95"] == pytest.approx([4.0, 4.0])
    assert worse["vs_baseline"]["max_clock_bias_s"]["significant"]
    assert base["vs_baseline"]["max_pos_rss_m"]["ratio"] == 1.0
    md = (tmp_path / "sweep.md").read_text()
    assert "| worse | 3/4 |" in md and "**4 [4 – 4]**" in md and "worse seed 3: TaskError: it broke" in md
    assert "0/3 **FAIL**" in md and "3/4 **FAIL**" in md
    assert {"max_position.png", "baseline/bands.png", "worse/bands.png"} <= set(summary["plots"])
    assert all((tmp_path / p).stat().st_size > 10_000 for p in summary["plots"])
