"""msgs_py as the public API of external nodes (#14 item 3): msgs_py/README.md's table is the contract,
Codec.at_epoch agrees with the scenario epoch's own stamp, and the worked example's estimator solves."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from msgs_py import contract
from msgs_py.codec import Codec
from msgs_py.records import PSEUDORANGE_DTYPE, PseudorangeSet
from nodes.astro.time import Epoch

ROOT = Path(__file__).resolve().parents[2]


def test_the_readme_table_is_the_contract() -> None:
    rows = {}
    for line in (ROOT / "msgs_py" / "README.md").read_text().splitlines():
        cells = [c.strip().strip("`") for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[3].startswith("Codec."):
            rows[cells[0]] = (cells[1], cells[3].removeprefix("Codec."), cells[4].removeprefix("Codec."))
    expected = {t.name: (t.type, t.decode.__name__, t.encode.__name__) for t in contract.TOPICS}
    assert rows == expected


def test_a_codec_from_the_epoch_text_is_the_scenario_epochs() -> None:
    for iso in ("2017-05-15T00:00:00", "2019-09-08T12:34:56.789", "1999-12-31T23:59:59.5"):
        ours, reference = Codec.at_epoch(iso), Codec(Epoch.from_iso(iso, "GPS").ros_stamp())
        for t in (0.0, 0.25, 30.0, 518400.123456789, -10.5):
            assert ours.stamp_parts(t) == reference.stamp_parts(t)


def test_the_example_estimator_solves_exact_pseudoranges() -> None:
    """Noise-free pseudoranges from six SVs: the point solution returns the position and clock bias
    they were made from (to the solver's tolerance), from the Earth's centre as first guess."""
    sys.path.insert(0, str(ROOT / "examples"))
    from point_solution_estimator import C, PointSolutionEstimator

    rng = np.random.default_rng(14)
    r = np.array([7.6e6, 1.0e6, -0.4e6])  # MMS at perigee, m
    bias_s = 3.6343e-3
    directions = rng.normal(size=(6, 3))
    sv = 26.56e6 * directions / np.linalg.norm(directions, axis=1)[:, None]
    sv = sv[np.argsort(np.linalg.norm(sv - r, axis=1))]
    points = np.zeros(6, PSEUDORANGE_DTYPE)
    points["x"], points["y"], points["z"] = sv.T
    points["prn"], points["sigma"] = np.arange(1, 7), 5.0
    points["pseudorange"] = np.linalg.norm(sv - r, axis=1) + C * bias_s
    est = PointSolutionEstimator().estimate(PseudorangeSet(100.0, points))
    assert np.allclose(est.state[:3], r, atol=1e-3) and abs(est.state[6] - bias_s) < 1e-11
    assert abs(est.t - (100.0 - bias_s)) < 1e-12  # the true receive time, not the clock's reading
    assert np.all(np.diag(est.covariance) > 0)
    assert est.n_used == 6
    three = PseudorangeSet(130.0, points[:3])
    assert PointSolutionEstimator().estimate(three) is None
