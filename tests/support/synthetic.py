"""Synthetic navloop bags with errors known by construction: truth plus a chosen offset history.

Used by the analysis tests, the analysis benchmark and the fake sweep runner. The bag is written the way
the recorder writes it: ``nodes.bag.writer.BagWriter`` (rosbag2 version 9, MCAP storage), the run's
topic list (``nodes.launch.graph.recorded_topics``), messages encoded from their records by the
contract's codec, log time = stamp, scenario epoch and scenario text in ``custom_data``; so the analysis
reads it through the same path as a recorded run.

Truth orbits are two-body (Kepler) motion (``nodes.astro.elements``), exact and cheap; the offset
history is whatever the caller adds to the truth to make the estimates.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from msgs_py import contract
from msgs_py.codec import Codec
from msgs_py.records import (
    PSEUDORANGE_DTYPE,
    RESIDUAL_DTYPE,
    AveragedAcceleration,
    Estimate,
    OrbitState,
    PseudorangeSet,
    Residuals,
    Thrust,
    TruthClock,
)
from nodes.analysis.bagio import SpacecraftSeries
from nodes.astro.constants import MU_EARTH
from nodes.astro.elements import keplerian_to_cartesian, mean_to_true_anomaly
from nodes.astro.time import Epoch
from nodes.bag import EPOCH_KEY, SCENARIO_KEY


@dataclass
class SyntheticSpacecraft:
    """What to write for one spacecraft (model seconds, EME2000, SI)."""

    name: str
    truth_t: np.ndarray  # (n,)
    truth_rv: np.ndarray  # (n, 6)
    clock: np.ndarray  # (n, 3) true bias, drift, drift rate at truth_t
    est_t: np.ndarray  # (p,)
    est_state: np.ndarray  # (p, 9)
    est_cov: np.ndarray  # (p, 9, 9) or (9, 9) for all
    meas_t: np.ndarray | None = None  # pseudorange set tags (defaults to est_t)
    n_sv: np.ndarray | None = None  # SVs per set (defaults to 6)
    accel_t: np.ndarray | None = None  # gnc/accel 10-s marks (maneuvers)
    accel: np.ndarray | None = None  # (q, 3)


def kepler_states(
    t: np.ndarray, a: float, e: float, i: float, raan: float, argp: float, m0: float, mu: float = MU_EARTH
) -> np.ndarray:
    """(n, 6) two-body position/velocity at times t (s), from elements (m, rad; m0 = mean anomaly at t=0)."""
    nu = mean_to_true_anomaly(m0 + np.sqrt(mu / a**3) * np.asarray(t, float), e)
    r, v = keplerian_to_cartesian(a, e, i, raan, argp, nu, mu)
    return np.hstack([r, v])


def _pseudoranges(t: float, n: int) -> PseudorangeSet:
    pts = np.zeros(n, PSEUDORANGE_DTYPE)
    pts["prn"] = np.arange(1, n + 1)
    pts["x"], pts["pseudorange"], pts["sigma"], pts["cn0"] = 2.6e7, 2.2e7, 10.0, 30.0
    return PseudorangeSet(t, pts)


def _records(sc: SyntheticSpacecraft, for_tools: bool):
    """(contract topic, record) of one spacecraft, in no particular order."""
    for t, rv, clk in zip(sc.truth_t, sc.truth_rv, sc.clock, strict=True):
        yield contract.TRUTH_ODOM, OrbitState(t, rv[:3], rv[3:])
        yield contract.TRUTH_CLOCK, TruthClock(t, np.asarray(clk, float))
    meas_t = sc.est_t if sc.meas_t is None else sc.meas_t
    n_sv = np.full(len(meas_t), 6) if sc.n_sv is None else sc.n_sv
    for t, n in zip(meas_t, n_sv, strict=True):
        yield contract.PSEUDORANGES, _pseudoranges(t, int(n))
        if for_tools:
            rows = np.zeros(int(n), RESIDUAL_DTYPE)
            rows["prn"] = np.arange(1, int(n) + 1)
            yield contract.GEONS_RESIDUALS, Residuals(t, rows)
    cov = np.broadcast_to(sc.est_cov, (len(sc.est_t), 9, 9))
    for t, x, p in zip(sc.est_t, sc.est_state, cov, strict=True):
        est = Estimate(float(t), x, p, 6, 0)
        yield contract.GEONS_STATE, est
        if for_tools:
            yield contract.GEONS_ODOM, est
    if sc.accel_t is not None:
        for t, a in zip(sc.accel_t, sc.accel, strict=True):
            yield contract.GNC_ACCEL, AveragedAcceleration(t, a, np.eye(3) * 1e-14)
            yield contract.TRUTH_THRUST, Thrust(t, a)


def write_bag(
    path: str | Path,
    epoch: Epoch,
    scenario: dict,
    spacecraft: list[SyntheticSpacecraft],
    for_tools: bool = True,
) -> Path:
    """Write a navloop-layout bag directory at ``path`` (must not exist); returns the path.

    ``for_tools=False`` leaves out what the analysis does not read (/clock, geons/odom, geons/residuals):
    a faster write."""
    from nodes.bag.writer import BagWriter
    from nodes.launch.graph import recorded_topics
    from nodes.sim.qos import RECORDED_QOS

    path = Path(path)
    items = []  # (t, full topic, bytes)
    for sc in spacecraft:
        codec = Codec(epoch.ros_stamp(), child_frame_id=sc.name)
        for topic, record in _records(sc, for_tools):
            items.append((record.t, contract.topic_name(sc.name, topic), topic.encode(codec, record)))
    codec = Codec(epoch.ros_stamp())
    if for_tools:
        items += [(t, contract.CLOCK.name, codec.clock(t)) for t in spacecraft[0].truth_t]
    items.sort(key=lambda item: item[0])
    custom = {EPOCH_KEY: epoch.to_iso("GPS"), SCENARIO_KEY: yaml.safe_dump(scenario, sort_keys=False)}
    writer = BagWriter(path, custom)
    for item in recorded_topics([sc.name for sc in spacecraft]):
        name, _, type_name = item.partition("=")
        writer.add_topic(name, type_name, RECORDED_QOS)
    for t, topic, data in items:
        sec, ns = codec.stamp_parts(t)
        writer.write(topic, sec * 1_000_000_000 + ns, data)
    writer.close()
    return path


def series_of(sc: SyntheticSpacecraft) -> SpacecraftSeries:
    """The in-memory series ``read_bag`` would return for a bag written from ``sc`` (for fast tests)."""
    meas_t = sc.est_t if sc.meas_t is None else sc.meas_t
    n_sv = np.full(len(meas_t), 6) if sc.n_sv is None else np.asarray(sc.n_sv)
    accel_t = np.zeros(0) if sc.accel_t is None else np.asarray(sc.accel_t, float)
    accel = np.zeros((0, 3)) if sc.accel is None else np.asarray(sc.accel, float)
    p = len(sc.est_t)
    return SpacecraftSeries(
        sc.name,
        *(np.asarray(sc.truth_t, float), sc.truth_rv[:, :3], sc.truth_rv[:, 3:]),
        *(np.asarray(sc.truth_t, float), np.asarray(sc.clock, float)),
        *(accel_t, accel),
        *(np.asarray(meas_t, float), n_sv),
        *(accel_t, accel),
        *(np.asarray(sc.est_t, float), np.asarray(sc.est_state, float)),
        np.array(np.broadcast_to(sc.est_cov, (p, 9, 9))),
        np.full(p, 6),
        np.zeros(p, int),
    )
