"""The filter on the hard cases of the shipped scenarios (batch runner: the emulator's models, bit for bit):

- a long coast: Phase 2b MMS1 with Table 5's "all" clock and Table 7's "all increased" accelerometer
  errors, the filter's clock random-walk rate 10x below the truth's (mistuned), through M2, the 49-h
  coast and the return of GPS with one SV per set;
- a Phase 2a burn: both apogee-raising burns with Table 7's "all increased" errors, and the coast between.

Each asserts that no update moves the position error outside its a-priori 3-sigma ellipsoid (judged
in the prior covariance's own metric, not by RSS: a mean of the three sigmas hides an error along the
thin axis of an elongated ellipsoid, and the RSS check flagged nothing even with the settings that
diverged), that
the position NEES stays below its chi-square(3) 95 % point at least 95 % of the time (the error inside
its 95 % ellipsoid), that no run of rejected sets exceeds the re-acquisition rule's bound, and that the
case really is what it claims (the coast, the single-SV sets, the burns).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2

from msgs_py import contract
from nodes.analysis.align import truth_at
from nodes.analysis.errors import errors
from nodes.analysis.filter_stats import filter_summary
from nodes.launch.batch import run_models
from nodes.roles.geons.model import build_estimator
from nodes.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


def _run(name: str, overrides: dict):
    scenario = load_scenario(SCENARIOS / f"{name}.yaml", overrides)
    run = run_models(scenario, "mms1", 1)
    series = run.series("mms1")
    return scenario, run, series, errors(series).since(scenario.settle_s)


def _measurement_outputs(scenario, run, seed: int = 1) -> list:
    """The filter's outputs at its measurement epochs (with the a-priori state and covariance each set was
    processed against, which the published records do not carry): the run's GN&C averages and
    pseudorange sets fed again, in the geons model's order, to the same filter."""
    f = build_estimator(scenario, "mms1", seed)
    topics = (contract.GNC_ACCEL, contract.PSEUDORANGES)
    events = sorted(
        ((r.t, t.order, t.name, r) for t in topics for r in run.records[t.name]), key=lambda e: e[:2]
    )
    outs = []
    for _, _, name, record in events:
        if name == contract.GNC_ACCEL.name:
            f.apply_acceleration(record)
        elif len(record.points):
            outs += [o for o in f.process(record) if o.kind == "measurement"]
    return outs


CHI2_3_AT_3_SIGMA = float(chi2.ppf(0.9973, 3))  # 14.16: the 3-sigma (99.73 %) ellipsoid of a 3-vector


def _updates_leaving_prior_3_sigma(scenario, run, series) -> list[tuple[float, float, float]]:
    """(t h, prior, posterior) squared Mahalanobis distances, in the a-priori position covariance's metric,
    of every update whose posterior position error lies outside the prior's own 3-sigma ellipsoid and
    farther out than the prior error was: an update that made the error worse than its a-priori 3 sigma
    allows. (A consistent filter's posterior error has E[e'P^-1 e] = tr(P^-1 P+) <= 3 in that metric.)"""
    meas = [o for o in _measurement_outputs(scenario, run) if o.t >= scenario.settle_s]
    r = truth_at(series.truth_t, series.truth_r, series.truth_v, np.array([o.t for o in meas]))[0]
    bad = []
    for o, x in zip(meas, r, strict=True):
        P = o.prior_covariance[:3, :3]
        prior, post = o.prior_state[:3] - x, o.state[:3] - x
        d_prior, d_post = prior @ np.linalg.solve(P, prior), post @ np.linalg.solve(P, post)
        if d_post > max(d_prior, CHI2_3_AT_3_SIGMA):
            bad.append((o.t / 3600.0, float(d_prior), float(d_post)))
    return bad


def _assert_consistent(scenario, run, series, e) -> dict:
    stats = filter_summary(e, series, scenario.settle_s)
    assert _updates_leaving_prior_3_sigma(scenario, run, series) == []
    assert stats["nees"]["position"]["pct_below_95"] >= 95.0, stats["nees"]
    limit = scenario.model_params("mms1", "geons").reacquire_after_sets
    assert stats["rejected_sets"]["longest_run"] <= limit, stats["rejected_sets"]
    return stats


@pytest.fixture(scope="module")
def long_coast():
    overrides = {
        "duration_s": 518400.0,  # through the first perigee pass after the coast that follows M2
        "uso_clock": {"case": "all"},
        "accelerometer": {"case": "all_increased"},
        "geons": {
            "clock_q1_s2_per_s": 1.2e-20,
            "clock_q2_s2_per_s3": 1.58e-25,
            "clock_q3_s2_per_s5": 1.01e-34,
        },
    }
    return _run("phase2b_30km_mms1", overrides)


def test_long_coast_few_svs_worst_errors_mistuned_clock(long_coast) -> None:
    scenario, run, series, e = long_coast
    m2 = scenario.spacecraft_named("mms1").burns[1]
    with_data = np.array([p.t for p in run.pseudoranges if len(p.points)])
    after = with_data[with_data > m2.end_s]
    assert after[0] - m2.end_s > 45 * 3600  # the ~50-h coast without GPS after M2
    first_sets = [p for p in run.pseudoranges if after[0] <= p.t < after[0] + 3 * 3600 and len(p.points)]
    assert max(len(p.points) for p in first_sets) <= 2  # it comes back one or two SVs at a time
    stats = _assert_consistent(scenario, run, series, e)
    assert stats["sets"]["rejected"] > 0  # the coast left the filter wrong enough for the rule to act


@pytest.fixture(scope="module")
def phase2a():
    return _run(
        "phase2a_apogee_raising", {"duration_s": 403200.0, "accelerometer": {"case": "all_increased"}}
    )


def test_phase2a_apogee_raising_burns_with_table6_errors(phase2a) -> None:
    scenario, run, series, e = phase2a
    burns = scenario.spacecraft_named("mms1").burns
    assert len(run.averages) > 250 and all(b.end_s < scenario.duration_s for b in burns)  # AR1 and AR2
    _assert_consistent(scenario, run, series, e)
    for b in burns:  # during each burn (GPS in view near perigee) and the hour after it
        near = (e.t >= b.start_s) & (e.t <= b.end_s + 3600.0)
        assert np.all(e.pos_rss[near] <= 3.0 * e.pos_rss_sigma[near])
        assert np.min(e.radius_re[near]) < 1.25  # around perigee


def test_prior_3_sigma_check_flags_the_settings_that_diverged() -> None:
    # The check above can fail: the Phase 2a burn case with the filter #12 found divergent (burn process
    # noise from the averages' own reported sigma, no measurement underweighting; nodes/roles/geons/
    # config.py) has updates that push the error beyond its prior 3-sigma ellipsoid after the coast.
    overrides = {
        "duration_s": 403200.0,
        "accelerometer": {"case": "all_increased"},
        "geons": {"burn_noise": "reported", "underweight_beta": 0.0},
    }
    scenario, run, series, _ = _run("phase2a_apogee_raising", overrides)
    bad = _updates_leaving_prior_3_sigma(scenario, run, series)
    assert len(bad) >= 10, bad
    assert max(post for _, _, post in bad) > 100 * CHI2_3_AT_3_SIGMA  # far outside, not at the edge
