"""``navloop run SCENARIO``: validate, start every node, record, supervise, summarise."""

from __future__ import annotations

import argparse
import datetime as dt
import json
import sys
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", type=Path, help="scenario YAML file (see scenarios/README.md)")
    parser.add_argument("--seed", type=int, help="override the scenario's seed")
    parser.add_argument("--out", type=Path, help="run directory (default bags/<scenario>-<seed>-<UTC time>)")
    parser.add_argument(
        "--rate", type=float, default=0.0, help="pace at RATE x real time (default: as fast as possible)"
    )
    parser.add_argument(
        "--external",
        nargs="+",
        default=[],
        choices=["geons"],
        help="roles NOT started: you run your own estimator on the same topics (see README)",
    )
    parser.add_argument(
        "--foxglove",
        nargs="?",
        const="127.0.0.1:8765",
        metavar="[HOST:]PORT",
        help="serve the run live to Foxglove on a WebSocket (default 127.0.0.1:8765; see README)",
    )
    parser.add_argument(
        "--view-interval",
        type=float,
        metavar="S",
        help="simulated seconds between two scenes of the view, recorded in the bag "
        f"(default {VIEW_INTERVAL_S:g} with --foxglove, else no view)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


VIEW_INTERVAL_S = 600.0


def view_parameters(foxglove: str | None, interval: float | None) -> dict:
    """The recorder's live-view parameters from ``--foxglove`` and ``--view-interval`` (checked)."""
    from nodes.errors import UserError
    from nodes.roles.view.server import is_loopback, parse_address

    if interval is None:
        interval = VIEW_INTERVAL_S if foxglove else 0.0
    if interval < 0 or (interval == 0 and foxglove):
        raise UserError(f"--view-interval {interval:g}: must be > 0 s")
    params: dict = {"view_interval_s": float(interval)} if interval else {}
    if foxglove:
        try:
            host, port = parse_address(foxglove)
        except ValueError as exc:
            raise UserError(f"--foxglove {exc}") from None
        if not is_loopback(host):
            print(
                f"navloop: WARNING: --foxglove {host}:{port} serves the run beyond this machine",
                file=sys.stderr,
            )
        params["foxglove"] = f"{host}:{port}"
    return params


def run(args: argparse.Namespace) -> int:
    from nodes.errors import UserError
    from nodes.launch.graph import build_graph
    from nodes.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    seed = scenario.seed if args.seed is None else args.seed
    if args.rate < 0:
        raise UserError(f"--rate {args.rate}: must be >= 0")
    view = view_parameters(args.foxglove, args.view_interval)
    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    out = args.out or Path("bags") / f"{scenario.name}-{seed}-{stamp}"
    if out.exists() and any(out.iterdir()):
        raise UserError(f"--out {out}: exists and is not empty")
    out.mkdir(parents=True, exist_ok=True)
    graph = build_graph(
        scenario.names,
        str(args.scenario.resolve()),
        seed,
        str(out.resolve()),
        args.rate,
        tuple(args.external),
        view,
    )
    print(
        f"navloop run: {scenario.name} ({', '.join(scenario.names)}), seed {seed}, {len(graph)} processes -> {out}"
    )
    outcome = supervise(graph, out, scenario, args.quiet)
    return report_run(out, outcome, str(args.scenario), seed)


def supervise(graph, out: Path, scenario, quiet: bool):
    """Run a graph of processes on a ROS domain of its own; the Outcome."""
    from msgs_py.codec import Codec
    from nodes.launch.domain import acquire_domain
    from nodes.launch.supervisor import Supervisor

    lock = acquire_domain()
    print(f"ROS domain {lock.domain} (ROS_DOMAIN_ID={lock.domain} to watch this run)")
    address = next((p.params.get("foxglove") for p in graph if p.params.get("foxglove")), None)
    if address:
        print(f"Foxglove: open ws://{address} (File > Open connection > Foxglove WebSocket)")
    try:
        return Supervisor(
            graph, out / "logs", Codec(scenario.epoch.ros_stamp()), scenario.duration_s, quiet, lock.domain
        ).run()
    finally:
        lock.release()


def report_run(out: Path, outcome, label: str, seed: int) -> int:
    """Print the run summary, write ``run.json``; 0 if every node succeeded and nothing was lost."""
    counts_path = out / "counts.json"
    counts = json.loads(counts_path.read_text()) if counts_path.exists() else {}
    lost = {t: c for t, c in counts.items() if c["published"] is not None and c["published"] != c["recorded"]}
    summary = {
        "scenario": label,
        "seed": seed,
        "bag": str(out),
        "wall_s": round(outcome.wall_s, 3),
        "sim_s": outcome.sim_s,
        "speed_up": round(outcome.sim_s / outcome.wall_s, 1) if outcome.wall_s else None,
        "messages_recorded": sum(c["recorded"] for c in counts.values()),
        "peak_rss_mb": {k: round(v, 1) for k, v in outcome.peak_rss_mb.items()},
        "cpu_s": outcome.cpu_s,  # per process, sampled every 0.2 s (the last fraction of a second is missed)
        "exit_codes": outcome.exit_codes,
        "interrupted": outcome.interrupted,
        "counts": counts,
    }
    (out / "run.json").write_text(json.dumps(summary, indent=1))
    _print_summary(summary, lost)
    if outcome.interrupted:
        print("navloop: interrupted; the bag holds everything recorded up to the interrupt")
        return 130
    if outcome.failed:
        logs = ", ".join(
            str(out / "logs" / (n.strip("/").replace("/", "_") + ".log")) for n in outcome.failed
        )
        print(f"navloop: FAILED node(s) {', '.join(outcome.failed)}; see {logs}")
        return 1
    if lost or not counts:
        print(
            "navloop: FAILED: recorded counts differ from published counts"
            if lost
            else "navloop: FAILED: no counts.json"
        )
        return 1
    return 0


def _print_summary(s: dict, lost: dict) -> None:
    rate = s["messages_recorded"] / s["wall_s"] if s["wall_s"] else 0.0
    print(
        f"simulated {s['sim_s'] / 3600:.2f} h in {s['wall_s']:.1f} s wall (x{s['speed_up']}), {s['messages_recorded']} messages ({rate:.0f}/s)"
    )
    print(f"peak memory: {sum(s['peak_rss_mb'].values()):.0f} MB over {len(s['peak_rss_mb'])} processes")
    width = max((len(t) for t in s["counts"]), default=10)
    print(f"{'topic':<{width}}  published  recorded")
    for topic, c in s["counts"].items():
        mark = "  <- LOST" if topic in lost else ""
        print(
            f"{topic:<{width}}  {c['published'] if c['published'] is not None else '-':>9}  {c['recorded']:>8}{mark}"
        )
