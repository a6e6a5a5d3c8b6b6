"""Read a navloop bag into numpy time series, one set per spacecraft, through ``msgs_py``.

Only the topics the analysis needs are decoded (truth/odom, truth/clock, truth/thrust, gps/pseudoranges,
gnc/accel, geons/state, geons/residuals). Times are model seconds since the scenario epoch (GPS scale), vectors EME2000, SI.
The scenario epoch and the resolved scenario come from ``metadata.yaml``'s ``custom_data``
(``navloop.epoch``: ISO text on the GPS scale; ``navloop.scenario``: the scenario as YAML text).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from msgs_py import contract
from msgs_py.convert import N_STATE, CdrCodec, Estimate
from msgs_py.records import AveragedAcceleration, PseudorangeSet
from nodes.astro.time import Epoch

EPOCH_KEY = "navloop.epoch"
SCENARIO_KEY = "navloop.scenario"
# the topics decoded, and the SpacecraftSeries field holding their times
_WANTED = {
    contract.TRUTH_ODOM.name: "truth_t",
    contract.TRUTH_CLOCK.name: "clock_t",
    contract.TRUTH_THRUST.name: "thrust_t",
    contract.PSEUDORANGES.name: "meas_t",
    contract.GNC_ACCEL.name: "accel_t",
    contract.GEONS_STATE.name: "est_t",
    contract.GEONS_RESIDUALS.name: "res_t",
}


class BagError(Exception):
    """The path is not a readable navloop bag (message names the path and the problem)."""


@dataclass
class SpacecraftSeries:
    """Everything the analysis uses for one spacecraft, each series sorted by time (model seconds)."""

    name: str
    truth_t: np.ndarray  # (n,)
    truth_r: np.ndarray  # (n, 3) m
    truth_v: np.ndarray  # (n, 3) m/s
    clock_t: np.ndarray  # (m,)
    clock: np.ndarray  # (m, 3) bias s, drift s/s, drift rate s/s^2
    thrust_t: np.ndarray  # (k,)
    thrust: np.ndarray  # (k, 3) m/s^2
    meas_t: np.ndarray  # (j,) receiver time tags of the pseudorange sets
    n_sv: np.ndarray  # (j,) SVs in each set
    accel_t: np.ndarray  # (q,) 10-s marks of gnc/accel
    accel: np.ndarray  # (q, 3) m/s^2
    est_t: np.ndarray  # (p,)
    est_state: np.ndarray  # (p, 9) in msgs_py.convert.STATE_NAMES order
    est_cov: np.ndarray  # (p, 9, 9)
    n_used: np.ndarray  # (p,)
    n_edited: np.ndarray  # (p,)
    # geons/residuals, one row per processed pseudorange (a set's rows share its time, in its order)
    res_t: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (w,) the set's time
    res_prefit: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (w,) m, sequential innovation
    res_sigma: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (w,) m, its predicted 1-sigma
    res_edited: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # (w,) edit code


@dataclass
class Bag:
    path: Path
    epoch: Epoch
    scenario: dict[str, Any]
    spacecraft: dict[str, SpacecraftSeries]
    counts: dict[str, int] = field(default_factory=dict)  # messages decoded per topic


def bag_metadata(path: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` mapping of a bag directory."""
    meta = Path(path) / "metadata.yaml"
    if not meta.is_file():
        raise BagError(f"{path}: not a bag directory (no metadata.yaml)")
    try:
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    except (yaml.YAMLError, KeyError, TypeError) as exc:
        raise BagError(f"{meta}: not rosbag2 metadata ({exc})") from exc
    return info


def scenario_of(info: dict[str, Any], path: Path) -> tuple[Epoch, dict[str, Any]]:
    """Scenario epoch and mapping from the bag's custom_data."""
    custom = info.get("custom_data") or {}
    if EPOCH_KEY not in custom:
        raise BagError(f"{path}: metadata.yaml custom_data lacks {EPOCH_KEY!r} (not a navloop bag?)")
    try:
        epoch = Epoch.from_iso(str(custom[EPOCH_KEY]), "GPS")
    except ValueError as exc:
        raise BagError(f"{path}: custom_data {EPOCH_KEY} = {custom[EPOCH_KEY]!r}: {exc}") from exc
    scenario = yaml.safe_load(custom.get(SCENARIO_KEY) or "{}") or {}
    if not isinstance(scenario, dict):
        raise BagError(f"{path}: custom_data {SCENARIO_KEY} is not a YAML mapping")
    return epoch, scenario


def _vectors(pairs: list[tuple[float, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    if not pairs:
        return np.zeros(0), np.zeros((0, 3))
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


# SpacecraftSeries fields that go together, the first being the times they are sorted by
_GROUPS = (
    ("truth_t", "truth_r", "truth_v"),
    ("clock_t", "clock"),
    ("thrust_t", "thrust"),
    ("meas_t", "n_sv"),
    ("accel_t", "accel"),
    ("est_t", "est_state", "est_cov", "n_used", "n_edited"),
    ("res_t", "res_prefit", "res_sigma", "res_edited"),
)


def _merged(name: str, parts: list[dict[str, np.ndarray]]) -> SpacecraftSeries:
    """One series from parts decoded separately (any order), each group sorted by its times."""
    fields = {}
    for group in _GROUPS:
        arrays = [np.concatenate([p[f] for p in parts]) for f in group]
        order = np.argsort(arrays[0], kind="stable")
        fields.update({f: a[order] for f, a in zip(group, arrays, strict=True)})
    return SpacecraftSeries(name, **fields)


class _Collector:
    """Turns the messages of one spacecraft into SpacecraftSeries field arrays as they are read, keeping
    records rather than message objects (a 6-day bag holds over half a million messages). Messages are
    decoded from their CDR bytes by ``msgs_py.convert.CdrCodec``."""

    def __init__(self, codec: CdrCodec) -> None:
        self.odom: list[tuple[float, np.ndarray, np.ndarray]] = []
        self.clock: list[tuple[float, np.ndarray]] = []
        self.thrust: list[tuple[float, np.ndarray]] = []
        self.accel: list[tuple[float, np.ndarray]] = []
        self.meas: list[tuple[float, int]] = []
        self.est: list[Estimate] = []
        self.res: list[tuple[float, np.ndarray]] = []
        self.sinks = {
            contract.TRUTH_ODOM.name: lambda d: self.odom.append(codec.from_odometry(d)),
            contract.TRUTH_CLOCK.name: lambda d: self.clock.append(codec.from_truth_clock(d)),
            contract.TRUTH_THRUST.name: lambda d: self.thrust.append(codec.from_thrust(d)),
            contract.PSEUDORANGES.name: lambda d: self.meas.append(_n_points(codec.from_pseudoranges(d))),
            contract.GNC_ACCEL.name: lambda d: self.accel.append(_accel(codec.from_gnc_accel(d))),
            contract.GEONS_STATE.name: lambda d: self.est.append(codec.from_geons_state(d)),
            contract.GEONS_RESIDUALS.name: lambda d: self.res.append(codec.from_residuals(d)),
        }

    def arrays(self) -> dict[str, np.ndarray]:
        clock_t, clock = _vectors(self.clock)
        thrust_t, thrust = _vectors(self.thrust)
        accel_t, accel = _vectors(self.accel)
        est = self.est
        return {
            "truth_t": np.array([o[0] for o in self.odom]),
            "truth_r": np.array([o[1] for o in self.odom]).reshape(-1, 3),
            "truth_v": np.array([o[2] for o in self.odom]).reshape(-1, 3),
            "clock_t": clock_t,
            "clock": clock,
            "thrust_t": thrust_t,
            "thrust": thrust,
            "meas_t": np.array([m[0] for m in self.meas], float),
            "n_sv": np.array([m[1] for m in self.meas], int),
            "accel_t": accel_t,
            "accel": accel,
            "est_t": np.array([e.t for e in est], float),
            "est_state": np.array([e.state for e in est]).reshape(-1, N_STATE),
            "est_cov": np.array([e.covariance for e in est]).reshape(-1, N_STATE, N_STATE),
            "n_used": np.array([e.n_used for e in est], int),
            "n_edited": np.array([e.n_edited for e in est], int),
            **residual_arrays(self.res),
        }


def residual_arrays(sets: list[tuple[float, np.ndarray]]) -> dict[str, np.ndarray]:
    """The SpacecraftSeries residual fields from (time, RESIDUAL_DTYPE rows) per measurement set."""
    rows = [r for _, r in sets]
    cat = np.concatenate(rows) if rows else None
    return {
        "res_t": np.repeat([t for t, _ in sets], [len(r) for r in rows]).astype(float),
        "res_prefit": np.zeros(0) if cat is None else cat["prefit"].astype(float),
        "res_sigma": np.zeros(0) if cat is None else cat["innovation_sigma"].astype(float),
        "res_edited": np.zeros(0, int) if cat is None else cat["edited"].astype(int),
    }


def _n_points(pset: PseudorangeSet) -> tuple[float, int]:
    return pset.t_tag, len(pset.points)


def _accel(avg: AveragedAcceleration) -> tuple[float, np.ndarray]:
    return avg.t_mark, avg.accel


def bag_spacecraft(info: dict[str, Any]) -> list[str]:
    """Spacecraft namespaces with contract topics, from the metadata's topic list."""
    names = set()
    for entry in info.get("topics_with_message_count") or []:
        sc, _ = contract.split_topic(entry["topic_metadata"]["name"])
        if sc:
            names.add(sc)
    return sorted(names)


def _read_part(
    path: Path, epoch: Epoch, spacecraft: list[str], start_ns: int | None, stop_ns: int | None
) -> dict[str, dict[str, np.ndarray]]:
    """Decode the wanted topics of the spacecraft for messages logged in [start_ns, stop_ns)."""
    import gc

    from rosbags.rosbag2 import Reader

    codec = CdrCodec(epoch.ros_stamp())
    collectors = {sc: _Collector(codec) for sc in spacecraft}
    gc_was_enabled = gc.isenabled()
    gc.disable()  # hundreds of thousands of short-lived message objects, no cycles among them
    try:
        with Reader(path) as reader:
            sinks = {}  # connection id -> what takes its messages
            for c in reader.connections:
                sc, rel = contract.split_topic(c.topic)
                if sc in collectors and rel in _WANTED:
                    sinks[c.id] = collectors[sc].sinks[rel]
            conns = [c for c in reader.connections if c.id in sinks]
            for conn, _, raw in reader.messages(connections=conns, start=start_ns, stop=stop_ns):
                sinks[conn.id](raw)
    except Exception as exc:  # rosbags raises several unrelated types for unreadable bags
        raise BagError(f"{path}: cannot read bag: {exc}") from exc
    finally:
        if gc_was_enabled:
            gc.enable()
    return {sc: c.arrays() for sc, c in collectors.items()}


def _windows(info: dict[str, Any], n: int) -> list[tuple[int | None, int | None]]:
    """n consecutive log-time windows [start, stop) covering the bag (ns)."""
    if n == 1:
        return [(None, None)]
    t0 = int(info["starting_time"]["nanoseconds_since_epoch"])
    edges = [t0 + int(info["duration"]["nanoseconds"]) * k // n for k in range(n)]
    return [(edges[k] if k else None, edges[k + 1] if k + 1 < n else None) for k in range(n)]


def read_bag(path: str | Path, spacecraft: list[str] | None = None, jobs: int | None = None) -> Bag:
    """Decode a navloop bag: all spacecraft found in it, or the ones named. The decoding is split by
    recording time over up to ``jobs`` processes (default: the machine's cores)."""
    import os
    from concurrent.futures import ProcessPoolExecutor

    path = Path(path)
    info = bag_metadata(path)
    epoch, scenario = scenario_of(info, path)
    names = bag_spacecraft(info) if spacecraft is None else list(spacecraft)
    if not names:
        raise BagError(f"{path}: no spacecraft topics (expected e.g. /mms1/truth/odom)")
    jobs = max(1, jobs or os.cpu_count() or 1)
    windows = _windows(info, jobs)
    if jobs == 1:
        parts = [_read_part(path, epoch, names, *windows[0])]
    else:
        with ProcessPoolExecutor(jobs) as pool:
            futures = [pool.submit(_read_part, path, epoch, names, *w) for w in windows]
            parts = [f.result() for f in futures]
    series = {}
    for sc in names:
        s = series[sc] = _merged(sc, [p[sc] for p in parts])
        if len(s.truth_t) < 2:
            raise BagError(f"{path}: /{sc}/truth/odom has {len(s.truth_t)} message(s); need >= 2 to align")
    counts = {f"/{sc}/{topic}": len(getattr(series[sc], f)) for sc in names for topic, f in _WANTED.items()}
    return Bag(path, epoch, scenario, series, counts)
