"""Read a navloop bag into numpy time series, one set per spacecraft, through ``msgs_py``.

The topics decoded are those the contract (``msgs_py.contract``) lists with the ``analysis`` among their
consumers; each is decoded by its contract codec into its record. The analysis keeps the records of the
topics it knows as :class:`SpacecraftSeries` columns (``COLUMNS``) and any other topic's records as they
are (``Bag.records``). Times are model seconds since the scenario epoch (GPS scale), vectors EME2000, SI.
The scenario epoch and the resolved scenario come from ``metadata.yaml``'s ``custom_data``
(``navloop.epoch``: ISO text on the GPS scale; ``navloop.scenario``: the scenario as YAML text).
``metadata.yaml`` is checked against the MCAP file's own summary first (message counts per topic, the
epoch the recorder wrote into the file, the time its messages start): a metadata file that does not
describe its MCAP file is an error, not a silent misreading.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import yaml

from msgs_py import contract
from msgs_py.codec import Codec
from msgs_py.records import N_STATE, RESIDUAL_DTYPE
from nodes.astro.time import Epoch
from nodes.bag import EPOCH_KEY, SCENARIO_KEY
from nodes.bag.reader import metadata
from nodes.errors import BagError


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
    est_state: np.ndarray  # (p, 9) in msgs_py.records.STATE_NAMES order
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
    # spacecraft -> contract topic -> records, for the analysed topics that are not series columns
    records: dict[str, dict[str, list]] = field(default_factory=dict)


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


def _epoch_differs(text: str, epoch: Epoch) -> bool:
    try:
        return abs(Epoch.from_iso(text, "GPS") - epoch) > 1e-6
    except ValueError:
        return True


def check_against_mcap(info: dict[str, Any], path: Path, epoch: Epoch, scenario: dict[str, Any]) -> None:
    """BagError when metadata.yaml contradicts the MCAP file it describes."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    files = info.get("relative_file_paths") or []
    mcap_path = Path(path) / str(files[0]) if files else None
    if mcap_path is None or not mcap_path.is_file():
        raise BagError(f"{path}: metadata.yaml relative_file_paths = {files!r}: no such MCAP file")
    try:
        with open(mcap_path, "rb") as f:
            reader = make_reader(f)
            summary = reader.get_summary()
            recorded = {m.name: m.metadata for m in reader.iter_metadata()}
    except (McapError, OSError, ValueError, EOFError) as exc:
        raise BagError(
            f"{mcap_path}: cannot read the MCAP file ({exc}): try 'navloop recover {path}'"
        ) from exc
    if summary is None or summary.statistics is None:
        raise BagError(
            f"{mcap_path}: no summary (its recorder did not close it): run 'navloop recover {path}'"
        )
    in_file = {
        ch.topic: summary.statistics.channel_message_counts.get(cid, 0)
        for cid, ch in summary.channels.items()
    }
    claimed = {
        e["topic_metadata"]["name"]: int(e.get("message_count", 0))
        for e in info.get("topics_with_message_count") or []
    }
    wrong = [
        f"{t}: {claimed.get(t, 'absent')} vs {n}" for t, n in sorted(in_file.items()) if claimed.get(t) != n
    ]
    wrong += [f"{t}: {n} vs absent" for t, n in sorted(claimed.items()) if t not in in_file]
    if wrong:
        raise BagError(
            f"{path}/metadata.yaml: message counts disagree with {mcap_path.name} (metadata.yaml vs MCAP): "
            f"{'; '.join(wrong[:4])}{' ...' if len(wrong) > 4 else ''}: metadata.yaml does not describe this "
            f"file; remove it and run 'navloop recover {path}' to rebuild it from the MCAP file"
        )
    own = recorded.get("navloop", {}).get(EPOCH_KEY)
    if own is not None and _epoch_differs(own, epoch):
        raise BagError(
            f"{path}/metadata.yaml: custom_data {EPOCH_KEY} = {info['custom_data'][EPOCH_KEY]!r}, but the "
            f"recorder wrote {own!r} into {mcap_path.name}"
        )
    if summary.statistics.message_count:
        t0 = Codec(epoch.ros_stamp()).time_from_ns(summary.statistics.message_start_time)
        duration = float(scenario.get("duration_s") or np.inf)
        if not -1.0 <= t0 <= duration:
            raise BagError(
                f"{path}/metadata.yaml: custom_data {EPOCH_KEY} = {info['custom_data'][EPOCH_KEY]!r}, but the "
                f"messages start at {(epoch + t0).to_iso('GPS')} (GPS), {t0:.0f} s from it: not this bag's epoch"
            )


def _vectors(times: list[float], vectors: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    return np.array(times, float), np.array(vectors, float).reshape(-1, 3)


def _truth(recs: list) -> dict[str, np.ndarray]:
    t, r = _vectors([x.t for x in recs], [x.r for x in recs])
    return {"truth_t": t, "truth_r": r, "truth_v": _vectors([], [x.v for x in recs])[1]}


def _estimates(recs: list) -> dict[str, np.ndarray]:
    """The estimates, the covariance symmetric from its upper triangle (what geons/state carries, so a
    batch run's records give the same columns as its bag)."""
    upper = np.triu(np.array([e.covariance for e in recs]).reshape(-1, N_STATE, N_STATE))
    return {
        "est_t": np.array([e.t for e in recs], float),
        "est_state": np.array([e.state for e in recs]).reshape(-1, N_STATE),
        "est_cov": upper + np.triu(upper, 1).transpose(0, 2, 1),
        "n_used": np.array([e.n_used for e in recs], int),
        "n_edited": np.array([e.n_edited for e in recs], int),
    }


def _residuals(recs: list) -> dict[str, np.ndarray]:
    """One row per processed pseudorange; a set's rows share its time."""
    rows = [r.rows for r in recs]
    cat = np.concatenate(rows) if rows else np.zeros(0, RESIDUAL_DTYPE)
    return {
        "res_t": np.repeat([r.t for r in recs], [len(r) for r in rows]).astype(float),
        "res_prefit": cat["prefit"].astype(float),
        "res_sigma": cat["innovation_sigma"].astype(float),
        "res_edited": cat["edited"].astype(int),
    }


# How the analysis keeps the records of the topics it knows: SpacecraftSeries columns. Each group's
# first column holds the times its columns are sorted by.
COLUMNS: dict[str, Callable[[list], dict[str, np.ndarray]]] = {
    contract.TRUTH_ODOM.name: _truth,
    contract.TRUTH_CLOCK.name: lambda recs: dict(
        zip(("clock_t", "clock"), _vectors([c.t for c in recs], [c.clock for c in recs]), strict=True)
    ),
    contract.TRUTH_THRUST.name: lambda recs: dict(
        zip(("thrust_t", "thrust"), _vectors([a.t for a in recs], [a.accel for a in recs]), strict=True)
    ),
    contract.PSEUDORANGES.name: lambda recs: {
        "meas_t": np.array([p.t for p in recs], float),
        "n_sv": np.array([len(p.points) for p in recs], int),
    },
    contract.GNC_ACCEL.name: lambda recs: dict(
        zip(("accel_t", "accel"), _vectors([a.t for a in recs], [a.accel for a in recs]), strict=True)
    ),
    contract.GEONS_STATE.name: _estimates,
    contract.GEONS_RESIDUALS.name: _residuals,
}


def analysed_topics() -> tuple[contract.Topic, ...]:
    """The per-spacecraft topics the analysis reads from a bag."""
    return tuple(t for t in contract.spacecraft_topics() if contract.ANALYSIS in t.consumers)


def series_of_records(name: str, records: dict[str, list]) -> SpacecraftSeries:
    """One spacecraft's series from its records per contract topic (decoded from a bag, or the records a
    batch run produced); a topic without records gives empty columns."""
    return _merged(name, [_columns(records)])


def _columns(records: dict[str, list]) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    for topic, columns in COLUMNS.items():
        out.update(columns(records.get(topic, [])))
    return out


_GROUPS = tuple(tuple(columns([])) for columns in COLUMNS.values())


def _merged(name: str, parts: list[dict[str, np.ndarray]]) -> SpacecraftSeries:
    """One series from parts decoded separately (any order), each group sorted by its times."""
    fields = {}
    for group in _GROUPS:
        arrays = [np.concatenate([p[f] for p in parts]) for f in group]
        order = np.argsort(arrays[0], kind="stable")
        fields.update({f: a[order] for f, a in zip(group, arrays, strict=True)})
    return SpacecraftSeries(name, **fields)


def bag_spacecraft(info: dict[str, Any]) -> list[str]:
    """Spacecraft namespaces with contract topics, from the metadata's topic list."""
    names = set()
    for entry in info.get("topics_with_message_count") or []:
        sc, _ = contract.split_topic(entry["topic_metadata"]["name"])
        if sc:
            names.add(sc)
    return sorted(names)


class _Part(NamedTuple):
    """What one decoding window holds of one spacecraft."""

    columns: dict[str, np.ndarray]  # of the topics in COLUMNS
    records: dict[str, list]  # of the other analysed topics
    counts: dict[str, int]  # full topic name -> messages decoded


def _counts(records: dict[str, list], sc: str) -> dict[str, int]:
    return {contract.topic_name(sc, contract.topic(k)): len(v) for k, v in records.items()}


def _read_part(
    path: Path, epoch: Epoch, spacecraft: list[str], start_ns: int | None, stop_ns: int | None
) -> dict[str, _Part]:
    """Decode the analysed topics of the spacecraft for messages logged in [start_ns, stop_ns): per
    spacecraft, the columns of the known topics and the records of the others."""
    import gc

    from nodes.bag.reader import raw_messages

    codec = Codec(epoch.ros_stamp())
    decoders = {t.name: t.decode for t in analysed_topics()}
    records = {sc: {name: [] for name in decoders} for sc in spacecraft}
    wanted = {contract.topic_name(sc, t): (sc, t.name) for sc in spacecraft for t in analysed_topics()}
    gc_was_enabled = gc.isenabled()
    gc.disable()  # hundreds of thousands of short-lived records, no cycles among them
    try:
        for topic, _, _, raw in raw_messages(path, set(wanted), start_ns, stop_ns):
            sc, name = wanted[topic]
            records[sc][name].append(decoders[name](codec, raw))
    finally:
        if gc_was_enabled:
            gc.enable()
    return {sc: _Part(_columns(recs), {k: v for k, v in recs.items() if k not in COLUMNS}, _counts(recs, sc))
            for sc, recs in records.items()}  # fmt: skip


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
    info = metadata(path)
    epoch, scenario = scenario_of(info, path)
    check_against_mcap(info, path, epoch, scenario)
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
    series, records, counts = {}, {}, {}
    for sc in names:
        s = series[sc] = _merged(sc, [p[sc].columns for p in parts])
        if len(s.truth_t) < 2:
            raise BagError(f"{path}: /{sc}/truth/odom has {len(s.truth_t)} message(s); need >= 2 to align")
        if not len(s.est_t):
            raise BagError(
                f"{path}: /{sc}/{contract.GEONS_STATE.name} has no messages: no estimate to compare with the "
                "truth (an external estimator that published nothing, or a bag of inputs only?)"
            )
        records[sc] = {k: [r for p in parts for r in p[sc].records[k]] for k in parts[0][sc].records}
        for topic in parts[0][sc].counts:
            counts[topic] = sum(p[sc].counts[topic] for p in parts)
    return Bag(path, epoch, scenario, series, counts, records)
