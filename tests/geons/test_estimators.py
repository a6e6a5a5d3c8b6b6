"""A second onboard estimator through the protocol: the plain EKF (nodes/roles/geons/ekf.py) over GEONS's
models agrees with the UD filter to round-off, checkpoints exactly, and a scenario or ``navloop run
--estimator`` selects it for the emulator, whose bag analyses like any other."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from geons_oracle import PointMass
from geons_sim import RE, elliptic_state, measurement_sets, truth_arc
from progress_wait import navloop_env

from msgs_py.records import AveragedAcceleration
from nodes.astro.constants import C_LIGHT
from nodes.errors import ConfigError
from nodes.rng import component_rng
from nodes.roles.geons import GeonsConfig, GeonsFilter, perturbed_initial_state
from nodes.roles.geons.ekf import PlainEkf
from nodes.roles.geons.model import build_estimator
from nodes.scenario import load_scenario

DYN = PointMass()
TO_INTERNAL = np.array([1.0] * 6 + [C_LIGHT] * 3)
SHORT = Path(__file__).parents[1] / "emulator" / "short_mms1.yaml"


def _both(cfg: GeonsConfig):
    truth9 = np.concatenate((elliptic_state(1.2 * RE, 25 * RE, 28.0, -60.0), [3.6343e-3, 1.54e-10, 2e-15]))
    tr = truth_arc(truth9 * TO_INTERNAL, 0.0, 60, 30.0, DYN)
    sets = measurement_sets(tr, 0.0, 30.0, DYN, component_rng(2, "mms1", "test_gps"), 10.0)
    x0, P0 = perturbed_initial_state(truth9, cfg, component_rng(3, "mms1", "geons_init"))
    return GeonsFilter(cfg, DYN, x0, P0, 0.0), PlainEkf(cfg, DYN, x0, P0, 0.0), sets


def _drive(f, sets, marks) -> list:
    acc, acc_cov = np.array([1e-3, -2e-3, 5e-4]), np.diag([1e-10, 2e-10, 3e-10])
    outs = []
    for ps in sets:
        for mark in marks[(marks > f.t) & (marks <= ps.t_tag)]:
            outs += f.apply_acceleration(AveragedAcceleration(float(mark), acc, acc_cov))
        outs += f.process(ps)
    return outs


def test_plain_ekf_agrees_with_geons_to_round_off() -> None:
    """Same inputs, through updates, a maneuver inside a grid cell, periodic outputs: same outputs, the
    states within 1e-6 sigma and the covariances within 1e-9 of each other."""
    geons, ekf, sets = _both(GeonsConfig(output_interval_s=300.0))
    marks = np.arange(620.0, 700.0, 10.0)
    a, b = _drive(geons, sets, marks), _drive(ekf, sets, marks)
    assert [(o.t, o.kind) for o in a] == [(o.t, o.kind) for o in b] and len(a) > len(sets)
    for x, y in zip(a, b, strict=True):
        sigma = np.sqrt(np.diag(x.covariance))
        assert np.max(np.abs(x.state - y.state) / sigma) < 1e-6, x.t
        assert np.max(np.abs(x.covariance - y.covariance) / np.outer(sigma, sigma)) < 1e-9, x.t
        assert np.array_equal(x.residuals["edited"], y.residuals["edited"])
    assert ekf.counters() == geons.counters() and geons.counters()["used"] > 100


def test_plain_ekf_restarts_bit_identically_from_its_checkpoint() -> None:
    _, ekf, sets = _both(GeonsConfig())
    _drive(ekf, sets[:20], np.zeros(0))
    saved = json.loads(json.dumps(ekf.to_dict()))
    restored = PlainEkf.from_dict(saved, DYN)
    a, b = _drive(ekf, sets[20:], np.zeros(0)), _drive(restored, sets[20:], np.zeros(0))
    assert all(
        np.array_equal(x.state, y.state) and np.array_equal(x.covariance, y.covariance)
        for x, y in zip(a, b, strict=True)
    )
    with pytest.raises(ValueError, match=r"expected 'navloop\.ekf\.v1', got 'navloop\.geons\.v2'"):
        PlainEkf.from_dict({**saved, "format": "navloop.geons.v2"}, DYN)


def test_a_scenario_selects_the_estimator(tmp_path: Path) -> None:
    assert type(build_estimator(load_scenario(SHORT), "mms1", 1)) is GeonsFilter
    ekf = load_scenario(SHORT, {"onboard": {"estimator": "ekf"}})
    assert ekf.estimator == "ekf" and type(build_estimator(ekf, "mms1", 1)) is PlainEkf
    (tmp_path / "s.yaml").write_text(
        yaml.safe_dump(yaml.safe_load(SHORT.read_text()) | {"onboard": {"estimator": "ukf"}})
    )
    with pytest.raises(
        ConfigError, match=r"s.yaml: onboard.estimator: 'ukf': must be one of \['ekf', 'geons'\]"
    ):
        load_scenario(tmp_path / "s.yaml")


@pytest.mark.ros
@pytest.mark.slow
def test_the_emulator_runs_the_plain_ekf_and_its_bag_analyses(tmp_path: Path) -> None:
    from msgs_py.codec import Codec
    from nodes.analysis.bagio import read_bag
    from nodes.bag.reader import raw_messages
    from nodes.launch.batch import run_models

    out = tmp_path / "ekf"
    cmd = [
        sys.executable,
        "-m",
        "nodes.cli",
        "run",
        str(SHORT),
        "--estimator",
        "ekf",
        "--out",
        str(out),
        "--quiet",
    ]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=navloop_env())
    assert res.returncode == 0, res.stdout + res.stderr
    bag = read_bag(out, jobs=1)
    assert yaml.safe_load(yaml.safe_dump(bag.scenario))["onboard"]["estimator"] == "ekf"
    scenario = load_scenario(out / "scenario.yaml")
    batch = run_models(scenario, "mms1")  # the plain EKF's own outputs, without ROS
    codec = Codec(scenario.epoch.ros_stamp())
    recorded = [codec.from_geons_state(d) for *_, d in raw_messages(out, {"/mms1/geons/state"})]
    assert [e.t for e in recorded] == [e.t for e in batch.outputs]
    assert all(np.array_equal(e.state, o.state) for e, o in zip(recorded, batch.outputs, strict=True))
    geons = run_models(load_scenario(SHORT), "mms1").outputs
    worst = max(
        np.max(np.abs(e.state - g.state) / np.sqrt(np.diag(g.covariance)))
        for e, g in zip(recorded, geons, strict=True)
    )
    assert worst < 1e-3  # the same models as GEONS: the same estimates to a small fraction of sigma
    report = subprocess.run(
        [sys.executable, "-m", "nodes.cli", "analyze", str(out), "--no-plots"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert report.returncode == 0, report.stdout + report.stderr
    verdicts = json.loads((out / "analysis" / "report.json").read_text())["verdicts"]
    assert verdicts and all("passed" in v for v in verdicts)
