"""Behaviour fingerprint of the whole emulator: "bags, reports and results identical before and after".

Runs, one after the other (one heavy job at a time), inside a private network namespace:

- ``navloop run`` of every shipped scenario (``scenarios/*.yaml``): per topic, a SHA-256 of every
  message's log time and CDR bytes in recorded order; ``metadata.yaml`` and ``counts.json`` whole
  (they hold simulated time only);
- ``navloop analyze`` of each bag (no plots): ``report.json`` without the ``bag`` path;
- the models without ROS (``nodes.launch.batch.run_models``) for every spacecraft: pseudorange sets,
  GN&C averages and estimator outputs as raw numbers;
- ``navloop lincov`` of every ``scenarios/lincov/*.yaml``: ``lincov.json`` without the ``file`` path.

Usage::

    python tests/tools/identity.py record DIR [--only NAME ...]   # DIR/digests.json (+ the bags)
    python tests/tools/identity.py compare A/digests.json B/digests.json

The bags are read with rosbags directly and the batch records by attribute, so the fingerprint does not
depend on the navloop code it checks. It runs the checkout it lives in (its ``nodes`` first on the path,
commands started in it), so a clone at another commit can be checked with any navloop environment. ``compare`` prints one line per entry and exits 1 on a difference.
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
    cmd = [
        "unshare",
        "-n",
        "--",
        "sh",
        "-c",
        'ip link set lo up && exec "$@"',
        "sh",
        sys.executable,
        *sys.argv,
    ]
    raise SystemExit(subprocess.call(cmd, env=env))


def _navloop(*args: str) -> float:
    t0 = time.monotonic()
    subprocess.run(
        [sys.executable, "-m", "nodes.cli", *args], check=True, cwd=ROOT, stdout=subprocess.DEVNULL
    )
    return time.monotonic() - t0


def _sha(*parts: bytes) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(p)
    return h.hexdigest()


def bag_digest(bag: Path) -> dict[str, str]:
    from rosbags.rosbag2 import Reader

    hashes: dict[str, hashlib._Hash] = {}
    counts: dict[str, int] = {}
    with Reader(bag) as reader:
        for con, t_ns, data in reader.messages():
            h = hashes.setdefault(con.topic, hashlib.sha256())
            h.update(t_ns.to_bytes(8, "little", signed=True) + len(data).to_bytes(4, "little") + bytes(data))
            counts[con.topic] = counts.get(con.topic, 0) + 1
    out = {f"topic {t} ({counts[t]})": h.hexdigest() for t, h in sorted(hashes.items())}
    out["metadata.yaml"] = _sha((bag / "metadata.yaml").read_bytes())
    out["counts.json"] = _sha((bag / "counts.json").read_bytes())
    return out


def _json_without(path: Path, key: str) -> str:
    data = json.loads(path.read_text())
    data.pop(key, None)
    return _sha(json.dumps(data, sort_keys=True).encode())


def _array_bytes(value) -> bytes:
    import numpy as np

    if value is None:
        return b"none"
    a = np.ascontiguousarray(value)
    return str(a.dtype.descr).encode() + str(a.shape).encode() + a.tobytes()


def batch_digest(scenario_path: Path) -> dict[str, str]:
    from nodes.launch.batch import run_models
    from nodes.scenario import load_scenario

    scenario = load_scenario(scenario_path)
    out = {}
    for sc in scenario.names:
        run = run_models(scenario, sc)
        p = [_array_bytes([s.t_tag]) + _array_bytes(s.points) for s in run.pseudoranges]
        a = [
            _array_bytes([g.t_mark]) + _array_bytes(g.accel) + _array_bytes(g.covariance)
            for g in run.averages
        ]
        e = [
            _array_bytes([o.t, o.n_used, o.n_edited])
            + _array_bytes(o.state)
            + _array_bytes(o.covariance)
            + _array_bytes(o.residuals)
            for o in run.outputs
        ]
        out[f"batch {sc} pseudoranges ({len(p)})"] = _sha(*p)
        out[f"batch {sc} averages ({len(a)})"] = _sha(*a)
        out[f"batch {sc} estimates ({len(e)})"] = _sha(*e)
    return out


def record(out_dir: Path, only: list[str]) -> None:
    out_dir.mkdir(parents=True, exist_ok=True)
    os.environ.setdefault("ROS_DOMAIN_ID", str(200 + os.getpid() % 32))  # clear of the suite's 1..100
    digests: dict[str, dict[str, str]] = {}
    seconds: dict[str, float] = {}
    for path in SCENARIOS:
        name = path.stem
        if only and name not in only:
            continue
        bag = out_dir / "bags" / name
        if bag.exists():
            shutil.rmtree(bag)
        seconds[f"run {name}"] = _navloop("run", str(path), "--out", str(bag), "--quiet")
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
    for path in LINCOV:
        name = f"lincov/{path.stem}"
        if only and name not in only:
            continue
        target = out_dir / "lincov" / path.stem
        seconds[name] = _navloop("lincov", str(path), "--out", str(target), "--no-plots")
        digests[name] = {"lincov.json": _json_without(target / "lincov.json", "file")}
        print(f"{name}: 1 digest", flush=True)
    commit = subprocess.run(
        ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True
    ).stdout.strip()
    dirty = bool(
        subprocess.run(["git", "status", "--porcelain"], cwd=ROOT, capture_output=True, text=True).stdout
    )
    result = {"commit": commit, "dirty": dirty, "seconds": seconds, "digests": digests}
    (out_dir / "digests.json").write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {out_dir / 'digests.json'}")


def compare(a_path: Path, b_path: Path) -> int:
    a, b = (json.loads(Path(p).read_text())["digests"] for p in (a_path, b_path))
    bad = 0
    for group in sorted(set(a) | set(b)):
        da, db = a.get(group, {}), b.get(group, {})
        keys = sorted(set(da) | set(db))
        diff = [k for k in keys if da.get(k) != db.get(k)]
        print(
            f"{group}: {'identical' if not diff else 'DIFFERENT'} ({len(keys) - len(diff)}/{len(keys)} equal)"
        )
        for k in diff:
            print(f"    {k}: {da.get(k, '-')[:12]} vs {db.get(k, '-')[:12]}")
        bad += bool(diff)
    return 1 if bad else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record")
    r.add_argument("dir", type=Path)
    r.add_argument("--only", nargs="*", default=[], help="scenario stems (or lincov/STEM) to record")
    c = sub.add_parser("compare")
    c.add_argument("a", type=Path)
    c.add_argument("b", type=Path)
    args = parser.parse_args()
    if args.command == "compare":
        return compare(args.a, args.b)
    _in_private_netns()
    record(args.dir.resolve(), args.only)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
