"""Requirement pieces on hand-made error series: a hand-worked relative pair, time matching, the
3-sigma consistency percentage, maneuver labelling; and the shipped Table 5 / Table 7 sweep files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from synthetic import SyntheticSpacecraft, series_of

from nodes.analysis import requirements as req
from nodes.analysis.errors import errors, maneuvers

SWEEPS = Path(__file__).parents[2] / "scenarios" / "sweeps"


def _series(name: str, r0: np.ndarray, est_offset: np.ndarray, sigma: float = 10.0):
    """Truth in straight-line motion from r0 at 7 km/s along y, every 10 s; estimates at t = 0 and 60 s
    offset from it by ``est_offset`` (2, 3) m; formal sigma ``sigma`` m per position axis."""
    v = np.array([0.0, 7000.0, 0.0])
    t_truth = np.arange(-30.0, 100.0, 10.0)
    rv = np.hstack([r0 + np.outer(t_truth, v), np.tile(v, (len(t_truth), 1))])
    t_est = np.array([0.0, 60.0])
    x = np.zeros((2, 9))
    x[:, :3] = r0 + np.outer(t_est, v) + est_offset
    x[:, 3:6] = v
    cov = np.diag([sigma**2] * 3 + [1.0] * 3 + [1e-12, 1e-20, 1e-30])
    sc = SyntheticSpacecraft(name, t_truth, rv, np.zeros((len(t_truth), 3)), t_est, x, cov)
    return errors(series_of(sc))


def test_relative_error_hand_worked_pair() -> None:
    # mms1 at (7000 km, 0, 0), mms2 30 km away along y: separation 30 000 m, threshold max(300, 100) = 300 m.
    # Errors e1 = (120, -50, 0) m and e2 = (-60, 30, 40) m: relative error |e1 - e2| = |(180, -80, -40)|
    # = sqrt(32400 + 6400 + 1600) = sqrt(40400) = 200.998 m -> ratio 0.670, pass.
    # At t = 60 s (both moved at the same velocity: still 30 km apart) errors (10, 0, 0) and (-50, 0, 0) m:
    # relative error 60 m, ratio 0.2.
    r1, r2 = np.array([7.0e6, 0.0, 0.0]), np.array([7.0e6, 3.0e4, 0.0])
    a = _series("mms1", r1, np.array([[120.0, -50.0, 0.0], [10.0, 0.0, 0.0]]))
    b = _series("mms2", r2, np.array([[-60.0, 30.0, 40.0], [-50.0, 0.0, 0.0]]))
    p = req.pair_series(a, b)
    assert p.name == "mms1-mms2"
    assert np.allclose(p.error, [np.sqrt(40400.0), 60.0], rtol=0, atol=1e-6)
    assert np.allclose(p.separation, [3.0e4, 3.0e4], rtol=0, atol=1e-6)
    assert np.allclose(p.threshold, [300.0, 300.0])
    v = req.relative_position([p])
    assert v.passed and v.worst == pytest.approx(np.sqrt(40400.0)) and v.threshold == pytest.approx(300.0)
    assert v.t == 0.0 and v.where == "mms1-mms2"
    # the same errors at a 5-km separation: the 100-m floor applies, and 201 m fails it
    b_close = _series(
        "mms2", r1 + np.array([0.0, 0.0, 5.0e3]), np.array([[-60.0, 30.0, 40.0], [-50.0, 0.0, 0.0]])
    )
    p2 = req.pair_series(a, b_close)
    assert np.allclose(p2.threshold, [100.0, 100.0])
    v2 = req.relative_position([p2])
    assert v2.passed is False and v2.worst == pytest.approx(np.sqrt(40400.0)) and v2.threshold == 100.0
    assert req.relative_position([]).passed is None


def test_match_times_pairs_nearest_within_tolerance() -> None:
    ta = np.array([0.0036, 30.0036, 60.0, 95.0])
    tb = np.array([0.0021, 29.9, 61.5, 90.0, 120.0])
    ia, ib = req.match_times(ta, tb)
    assert ia.tolist() == [0, 1] and ib.tolist() == [0, 1]
    assert req.match_times(ta, np.zeros(0))[0].size == 0


def test_consistency_is_time_weighted() -> None:
    r = np.array([7.0e6, 0.0, 0.0])
    # sigma 10 m per axis: RSS 3-sigma = 3 * 10 * sqrt(3) = 51.96 m; first error 40 m (inside), second 60 m
    e = _series("mms1", r, np.array([[40.0, 0.0, 0.0], [0.0, 60.0, 0.0]]))
    c = req.consistency(e)
    assert c["position"] == pytest.approx(50.0)  # two samples, equal halves of the 60-s span
    assert req.time_weights(np.array([0.0, 10.0, 40.0])).tolist() == [5.0, 20.0, 15.0]


def test_maneuvers_from_gnc_accel_marks() -> None:
    t = np.concatenate([np.arange(1000.0, 1060.0 + 1, 10.0), np.arange(5000.0, 5020.0 + 1, 10.0)])
    a = np.tile([3e-3, 4e-3, 0.0], (len(t), 1))  # |a| = 5 mm/s^2
    m = maneuvers(t, a)
    assert [x.label for x in m] == ["M1", "M2"]
    assert (m[0].start, m[0].end) == (990.0, 1060.0) and (m[1].start, m[1].end) == (4990.0, 5020.0)
    assert m[0].delta_v == pytest.approx(7 * 10 * 5e-3) and m[1].delta_v == pytest.approx(3 * 10 * 5e-3)
    assert maneuvers(np.zeros(0), np.zeros((0, 3))) == []


def _load(name: str) -> dict:
    return yaml.safe_load((SWEEPS / name).read_text())


def test_table5_sweep_file() -> None:
    from nodes.roles.truth_world.uso_clock import TABLE5_CASES

    spec = _load("table5_clock.yaml")
    assert spec["base"] == "../phase2b_30km_mms1.yaml"
    cases = [c["set"]["uso_clock.case"] for c in spec["cases"]]
    assert cases == list(TABLE5_CASES)  # the seven Table 5 rows, in the table's order


@pytest.mark.parametrize(
    ("name", "base"),
    [
        ("table7_accel.yaml", "../phase2b_30km_mms1.yaml"),
        ("table7_accel_400km.yaml", "../phase2b_400km.yaml"),
        ("table7_accel_phase2a.yaml", "../phase2a_apogee_raising.yaml"),
    ],
)
def test_table7_sweep_files(name: str, base: str) -> None:
    from nodes.roles.gnc_averager.accelerometer import _TABLE7_FIELDS, TABLE7_CASES, AccelerometerParams

    spec = _load(name)
    assert spec["base"] == base and len(spec["cases"]) == 8
    rows = [tuple(c["set"]["accelerometer"][f] for f in _TABLE7_FIELDS) for c in spec["cases"]]
    assert rows == list(TABLE7_CASES.values())  # same eight rows as the sensors' Table 7
    baseline = np.array(rows[0])
    assert np.allclose(np.array(rows[-1]), 10 * baseline)  # baseline = 10 % of Table 6's 1-sigma
    for c in spec["cases"]:
        AccelerometerParams.from_mapping(c["set"]["accelerometer"])  # valid parameter names and values


def test_shipped_sweeps_load_against_their_base_scenarios() -> None:
    """Where the base scenario exists, every case merges and validates as a scenario."""
    from nodes.sweep.spec import case_scenario, load_sweep

    scenario = pytest.importorskip("nodes.scenario")
    checked = 0
    for path in sorted(SWEEPS.glob("*.yaml")):
        if not (path.parent / _load(path.name)["base"]).exists():
            continue
        sweep = load_sweep(path)
        for case in sweep.cases:
            scenario.parse_scenario(case_scenario(sweep.base, case), path)
            checked += 1
    if not checked:
        pytest.skip("no base scenario shipped yet")


def test_mean_sma_of_a_diverged_estimate_is_nan_not_a_crash() -> None:
    r = np.array([[7.0e6, 0.0, 0.0], [7.0e6, 0.0, 0.0]])
    v = np.array([[0.0, 7.6e3, 100.0], [0.0, 2.0e4, 0.0]])  # the second is hyperbolic
    sma = req.default_mean_sma()(r, v)
    assert np.isfinite(sma[0]) and abs(sma[0] - 7.1e6) < 2e4 and np.isnan(sma[1])
    verdict = req.mean_sma({"mms1": (np.array([0.0, 30.0]), np.array([np.nan, 50.0]))})
    assert verdict.passed and verdict.worst == 50.0 and verdict.t == 30.0
