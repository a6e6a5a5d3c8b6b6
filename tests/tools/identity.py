"""Behaviour fingerprint of the whole emulator: "bags, reports and results identical before and after".

Runs, one after the other (one heavy job at a time), inside a private network namespace:

- ``navloop run`` of every shipped scenario (``scenarios/*.yaml``): per topic, a SHA-256 of every
  message's log time and CDR bytes in recorded order (diagnostics, which several nodes publish, per
  node: the order between publishers is arrival order); ``metadata.yaml`` and ``counts.json`` whole
  (they hold simulated time only);
- ``navloop analyze`` of each bag (no plots): ``report.json`` without the ``bag`` path;
- the models without ROS (``nodes.launch.batch.run_models``) for every spacecraft: each topic's records
  encoded as the recorder holds them and digested like the bag's (``compare`` checks they equal it);
- ``navloop lincov`` of every ``scenarios/lincov/*.yaml``: ``lincov.json`` without the ``file`` path.

Usage::

    python tests/tools/identity.py record DIR [--only NAME ...]   # DIR/digests.json (+ the bags)
    python tests/tools/identity.py record DIR --batch-only         # the models without ROS only
    python tests/tools/identity.py record DIR --compose run        # the runs with their nodes composed
    python tests/tools/identity.py compare A/digests.json B/digests.json

Bags are read with rosbags directly. The tool runs the checkout it lives in (its ``nodes`` first on the
path, commands started in it), so a clone at another commit can be checked with any navloop
environment. ``compare`` prints one line per entry and exits 1 on a difference; ``--batch-only`` on either side
compares the batch streams with the other side's batch or bag streams (a full record checks its own
batch run against its bags, so two batch records that agree stand for their bags).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # the checkout this file is in, also when another one is installed
SCENARIOS = sorted((ROOT / "scenarios").glob("*.yaml"))
LINCOV = sorted((ROOT / "scenarios" / "lincov").glob("*.yaml"))


def _in_private_netns() -> None:
    """Re-run this script inside ``unshare -n`` with only ``lo`` up (as tests/run.py does)."""
    if os.environ.get("NAVLOOP_NETNS") or os.geteuid() != 0 or not shutil.which("unshare"):
        return
    env = {**os.environ, "NAVLOOP_NETNS": "private"}
    shell = ["sh", "-c", 'ip link set lo up && exec "$@"', "sh"]
    raise SystemExit(subprocess.call(["unshare", "-n", "--", *shell, sys.executable, *sys.argv], env=env))


def _navloop(*args: str) -> float:
    t0 = time.monotonic()
    subprocess.run(
        [sys.executable, "-m", "nodes.cli", *args], check=True, cwd=ROOT, stdout=subprocess.DEVNULL
    )
    return time.monotonic() - t0


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


class _Digests:
    """A SHA-256 per stream of (log time, CDR bytes) messages."""

    def __init__(self) -> None:
        self.hashes: dict[str, hashlib._Hash] = {}
        self.counts: dict[str, int] = {}

    def add(self, stream: str, t_ns: int, data: bytes) -> None:
        h = self.hashes.setdefault(stream, hashlib.sha256())
        h.update(t_ns.to_bytes(8, "little", signed=True) + len(data).to_bytes(4, "little") + bytes(data))
        self.counts[stream] = self.counts.get(stream, 0) + 1

    def result(self, prefix: str) -> dict[str, str]:
        return {f"{prefix} {s} ({self.counts[s]})": h.hexdigest() for s, h in sorted(self.hashes.items())}


def _stream(topic: str, data: bytes) -> str:
    """The topic, and for diagnostics (one topic, several publishers) the publishing node too."""
    if not topic.endswith("/diagnostics"):
        return topic
    from rosbags.typesys import Stores, get_typestore

    msg = get_typestore(Stores.ROS2_JAZZY).deserialize_cdr(data, "diagnostic_msgs/msg/DiagnosticArray")
    return f"{topic} {msg.status[0].name}"


def bag_digest(bag: Path) -> dict[str, str]:
    from rosbags.rosbag2 import Reader

    digests = _Digests()
    with Reader(bag) as reader:
        for con, t_ns, data in reader.messages():
            digests.add(_stream(con.topic, bytes(data)), t_ns, data)
    out = digests.result("topic")
    out["metadata.yaml"] = _sha((bag / "metadata.yaml").read_bytes())
    out["counts.json"] = _sha((bag / "counts.json").read_bytes())
    return out


def _json_without(path: Path, key: str) -> str:
    data = json.loads(path.read_text())
    data.pop(key, None)
    return _sha(json.dumps(data, sort_keys=True).encode())


def batch_digest(scenario_path: Path) -> dict[str, str]:
    """The batch run's records as the recorder would hold them: encoded by the contract, log time =
    stamp, the payload zero-padded to 4 bytes as the middleware delivers it."""
    from msgs_py import contract
    from msgs_py.codec import Codec
    from nodes.launch.batch import run_models
    from nodes.scenario import load_scenario

    scenario = load_scenario(scenario_path)
    digests = _Digests()
    for sc in scenario.names:
        run = run_models(scenario, sc)
        codec = Codec(scenario.epoch.ros_stamp(), child_frame_id=sc)
        for topic in contract.spacecraft_topics():
            for record in run.records.get(topic.name, []):
                data = topic.encode(codec, record)
                data += bytes(-len(data) % 4)
                sec, ns = codec.stamp_parts(record.t)
                digests.add(_stream(contract.topic_name(sc, topic), data), sec * 1_000_000_000 + ns, data)
    return digests.result("batch topic")


def record(out_dir: Path, only: list[str], batch_only: bool = False, compose: str | None = None) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("ROS_DOMAIN_ID", str(200 + os.getpid() % 32))  # clear of the suite's 1..100
    digests: dict[str, dict[str, str]] = {}
    seconds: dict[str, float] = {}
    for path in SCENARIOS:
        name = path.stem
        if only and name not in only:
            continue
        if batch_only:
            t0 = time.monotonic()
            digests[name] = batch_digest(path)
            seconds[f"batch {name}"] = time.monotonic() - t0
            print(f"{name}: {len(digests[name])} batch digests", flush=True)
            continue
        bag = out_dir / "bags" / name
        if bag.exists():
            shutil.rmtree(bag)
        options = ["--compose", compose] if compose else []
        seconds[f"run {name}"] = _navloop("run", str(path), "--out", str(bag), "--quiet", *options)
        d = bag_digest(bag)
        seconds[f"analyze {name}"] = _navloop(
            "analyze", str(bag), "--no-plots", "--out", str(bag / "analysis")
        )
        d["report.json"] = _json_without(bag / "analysis" / "report.json", "bag")
        t0 = time.monotonic()
        d.update(batch_digest(path))
        seconds[f"batch {name}"] = time.monotonic() - t0
        digests[name] = d
        print(f"{name}: {len(d)} digests", flush=True)
    for path in [] if batch_only else LINCOV:
        name = f"lincov/{path.stem}"
        if only and name not in only:
            continue
        target = out_dir / "lincov" / path.stem
        seconds[name] = _navloop("lincov", str(path), "--out", str(target), "--no-plots")
        digests[name] = {"lincov.json": _json_without(target / "lincov.json", "file")}
        print(f"{name}: 1 digest", flush=True)
    git = ["git", "-C", str(ROOT)]
    commit = subprocess.run([*git, "rev-parse", "HEAD"], capture_output=True, text=True).stdout.strip()
    dirty = bool(subprocess.run([*git, "status", "--porcelain"], capture_output=True, text=True).stdout)
    result = {
        "commit": commit,
        "dirty": dirty,
        "batch_only": batch_only,
        "compose": compose,
        "seconds": seconds,
        "digests": digests,
    }
    (out_dir / "digests.json").write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {out_dir / 'digests.json'}")


def compare(a_path: Path, b_path: Path) -> int:
    """Entry by entry; and in B (a full record), each batch stream against the bag's."""
    records = [json.loads(Path(p).read_text()) for p in (a_path, b_path)]
    a, b = (r["digests"] for r in records)
    partial = any(r.get("batch_only") for r in records)
    bad = 0
    for group in sorted(set(a) | set(b)):
        da, db = a.get(group, {}), b.get(group, {})
        batch = {k: v for k, v in db.items() if k.startswith("batch topic ")}
        own = not records[1].get("batch_only")  # B holds bags to check its batch run against
        unequal = [k for k, v in batch.items() if own and db.get(k.removeprefix("batch ")) != v]
        if partial:  # the batch streams on both sides, a bag's stream standing for its batch run's
            if group not in a or group not in b:
                print(f"{group}: not compared (not in the batch-only record)")
                continue
            da, db = (_as_batch(d) for d in (da, db))
        keys = sorted(set(da) | set(db))
        diff = [k for k in keys if da.get(k) != db.get(k)]
        verdict = "identical" if not diff else "DIFFERENT"
        print(f"{group}: {verdict} ({len(keys) - len(diff)}/{len(keys)} equal)")
        for k in diff:
            print(f"    {k}: {da.get(k, '-')[:12]} vs {db.get(k, '-')[:12]}")
        if batch and own:
            print(f"    batch run = ROS run: {len(batch) - len(unequal)}/{len(batch)} streams")
        for k in unequal:
            print(f"    batch differs from the bag: {k}")
        bad += bool(diff) + bool(unequal)
    return 1 if bad else 0


def _as_batch(d: dict[str, str]) -> dict[str, str]:
    """The batch streams of a record: its own, or else (a full record) the bag's streams they equal."""
    batch = {k: v for k, v in d.items() if k.startswith("batch topic ")}
    return batch or {f"batch {k}": v for k, v in d.items() if k.startswith("topic ")}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record")
    r.add_argument("dir", type=Path)
    r.add_argument("--only", nargs="*", default=[], help="scenario stems (or lincov/STEM) to record")
    r.add_argument("--batch-only", action="store_true", help="only the models without ROS (no bags)")
    r.add_argument(
        "--compose", choices=["spacecraft", "run"], help="run the nodes composed (navloop run --compose)"
    )
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = parser.parse_args()
    if args.command == "compare":
        return compare(args.a, args.b)
    _in_private_netns()
    record(args.dir.resolve(), args.only, args.batch_only, args.compose)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
