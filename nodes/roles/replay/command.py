"""``navloop replay BAG``: republish a bag; ``--rerun geons``: a fresh estimator on its recorded inputs.

A bag is an input: nothing is written into it (the scenario it carries goes to a temporary file, or
into the rerun's own run directory).
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
from pathlib import Path

from msgs_py.contract import DIAGNOSTICS, RECORDER, outputs_of, producer_of, split_topic
from nodes.bag import SCENARIO_KEY
from nodes.launch.command import add_run_options

RERUNNABLE = ("geons",)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, help="bag directory written by navloop run")
    parser.add_argument("--topics", nargs="+", help="republish only these topics (default: all)")
    parser.add_argument(
        "--rate", type=float, default=0.0, help="pace at RATE x real time (default: as fast as possible)"
    )
    parser.add_argument(
        "--rerun", choices=RERUNNABLE, help="run this node afresh on the bag's inputs, record a new bag"
    )
    parser.add_argument(
        "--out", type=Path, help="with --rerun: run directory (default bags/<bag>-rerun-<UTC time>)"
    )
    parser.add_argument(
        "--foxglove",
        nargs="?",
        const="127.0.0.1:8765",
        metavar="[HOST:]PORT",
        help="serve the bag to Foxglove (no ROS graph) at --rate, once a client subscribes (default 127.0.0.1:8765)",
    )
    parser.add_argument(
        "--view-interval",
        type=float,
        default=600.0,
        metavar="S",
        help="with --foxglove, for a bag recorded without the view: seconds between two scenes (default 600)",
    )
    parser.add_argument(
        "--wait-s",
        type=float,
        default=60.0,
        metavar="S",
        help="without --rerun: wait up to S seconds for a subscriber on each topic of --topics (on any "
        "topic without --topics) before publishing (default 60; 0: publish at once)",
    )
    add_run_options(parser)


def run(args: argparse.Namespace) -> int:
    from nodes.bag.reader import custom_data

    meta = custom_data(args.bag)  # also checks that BAG is a readable bag
    if args.foxglove:
        return _serve(args)
    if args.rerun:
        return _rerun(args, meta)
    return _replay(args)


def _replay(args: argparse.Namespace) -> int:
    import sys
    import tempfile

    from nodes.bag.reader import topic_types
    from nodes.errors import UserError
    from nodes.launch.children import spawn
    from nodes.launch.command import apply_network
    from nodes.launch.graph import Process
    from nodes.rosenv import child_env, domain_id
    from nodes.scenario import load_scenario

    if args.wait_s < 0:
        raise UserError(f"--wait-s {args.wait_s}: must be >= 0")
    unknown = sorted(set(args.topics or ()) - set(topic_types(args.bag)))
    if unknown:
        raise UserError(f"--topics: {', '.join(unknown)} not in {args.bag}")
    mode = apply_network(args)
    env = child_env({"ROS_DOMAIN_ID": str(args.domain)} if args.domain is not None else None)
    try:
        domain = domain_id(env)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    with tempfile.TemporaryDirectory(prefix="navloop-replay-") as tmp:
        scenario_file = _scenario_file(args.bag, Path(tmp) / "scenario.yaml")
        load_scenario(scenario_file)
        params = {
            "scenario": str(scenario_file),
            "bag": str(Path(args.bag).resolve()),
            "rate": float(args.rate),
            "wait_s": float(args.wait_s),
        }
        if args.topics:
            params["topics"] = list(args.topics)
        if args.wait_s > 0:
            params["wait_for"] = list(args.topics) if args.topics else ["*"]
        proc = Process("nodes.roles.replay", "/navloop/replay", "/navloop", params)
        what = "all topics" if not args.topics else ", ".join(args.topics)
        wait = f"; waiting up to {args.wait_s:.0f} s for subscribers" if args.wait_s > 0 else ""
        print(f"navloop replay: {args.bag} ({what}) on ROS domain {domain}, network {mode}{wait}", flush=True)
        child = spawn(proc.argv(sys.executable), env=env)
        try:
            return child.wait()
        except KeyboardInterrupt:  # the child got the terminal's SIGINT too
            return child.wait() or 130


def _serve(args: argparse.Namespace) -> int:
    from nodes.errors import UserError
    from nodes.launch.command import view_parameters
    from nodes.roles.view.command import serve_bag
    from nodes.roles.view.server import parse_address

    if args.rerun or args.topics:
        raise UserError("--foxglove serves the whole bag: not with --rerun or --topics")
    host, port = parse_address(view_parameters(args.foxglove, args.view_interval)["foxglove"])
    return serve_bag(Path(args.bag), host, port, args.rate, args.view_interval)


def _scenario_file(bag: Path, path: Path) -> Path:
    from nodes.bag.reader import custom_data
    from nodes.errors import UserError

    text = custom_data(bag).get(SCENARIO_KEY)
    if not text:
        raise UserError(f"{bag}: metadata.yaml custom_data has no navloop.scenario (not a navloop bag?)")
    path.write_text(text)
    return path.resolve()


def _rerun(args: argparse.Namespace, meta: dict[str, str]) -> int:
    from nodes.bag.reader import topic_types
    from nodes.errors import UserError
    from nodes.launch.command import report_run, supervise
    from nodes.launch.graph import WINDOW_S, Process, recorder, spacecraft_nodes, wire
    from nodes.scenario import load_scenario

    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    out = args.out or Path("bags") / f"{Path(args.bag).name}-rerun-{stamp}"
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise UserError(f"--out {out}: exists and is not an empty directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UserError(f"--out {out}: cannot create it: {exc.strerror}") from None
    scenario_file = _scenario_file(args.bag, out / "scenario.yaml")
    scenario = load_scenario(scenario_file)
    if "navloop.seed" not in meta:
        print(
            f"navloop replay: {args.bag} does not record its seed (an older bag): using the scenario's, {scenario.seed}"
        )
    seed = int(meta.get("navloop.seed", scenario.seed))
    rerun = spacecraft_nodes(scenario.names, (args.rerun,))
    replaced = {t.name for t in outputs_of(args.rerun) if t is not DIAGNOSTICS}
    inputs = [t for t in topic_types(args.bag) if split_topic(t)[1] not in {*replaced, DIAGNOSTICS.name}]
    names = [p.name for p in rerun]
    replay = Process(
        "nodes.roles.replay",
        "/navloop/replay",
        "/navloop",
        {
            "bag": str(Path(args.bag).resolve()),
            "topics": inputs,
            "nodes": [*names, RECORDER],
            "window_s": WINDOW_S,
        },
        publishes=inputs,
        watches=[*names, RECORDER],
        speaks_for=sorted({producer_of(t) for t in inputs}),
    )
    speakers = replay.speaks_for
    graph = wire(
        [recorder(scenario.names, str(out.resolve()), [*names, *speakers]), *rerun, replay],
        str(scenario_file),
        seed,
    )
    outcome = supervise(graph, out, scenario, args, f"replay --rerun {args.rerun} of {args.bag}, seed {seed}")
    rc = report_run(out, outcome, str(args.bag), seed)
    if rc == 0:
        same, detail = compare_topics(
            Path(args.bag), out, [f"/{sc}/{t}" for sc in scenario.names for t in sorted(replaced)]
        )
        print(f"{args.rerun} output identical to the original run: {'yes' if same else 'NO'} ({detail})")
        (out / "rerun.json").write_text(
            json.dumps({"original": str(args.bag), "identical": same, "detail": detail})
        )
        rc = 0 if same else 3
    return rc


def compare_topics(bag_a: Path, bag_b: Path, topics: list[str]) -> tuple[bool, str]:
    """Whether two bags hold byte-identical messages, in order, on ``topics``."""
    from nodes.bag.reader import raw_messages

    def per_topic(bag: Path) -> dict[str, list[bytes]]:
        out: dict[str, list[bytes]] = {t: [] for t in topics}
        for topic, _, _, data in raw_messages(bag, set(topics)):
            out[topic].append(bytes(data))
        return out

    a, b = per_topic(bag_a), per_topic(bag_b)
    for t in topics:
        if len(a[t]) != len(b[t]):
            return False, f"{t}: {len(a[t])} vs {len(b[t])} messages"
        for k, (x, y) in enumerate(zip(a[t], b[t], strict=True)):
            if x != y:
                return False, f"{t}: message {k} differs"
    return True, f"{sum(len(v) for v in a.values())} messages on {len(topics)} topics"
