"""``navloop run SCENARIO``: validate, start every node, record, supervise, summarise."""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import shutil
import sys
from pathlib import Path

from nodes.config import SEED_MAX
from nodes.launch.graph import COMPOSE_SCOPES
from nodes.launch.watchdog import STALL_S
from nodes.roles import ESTIMATORS

LOW_SPACE_BYTES = 4 << 20  # free space under which a failed run is put down to a full disk


def add_run_options(parser: argparse.ArgumentParser) -> None:
    """The options of every command that runs nodes under the launcher (run, replay --rerun)."""
    parser.add_argument(
        "--domain",
        type=int,
        help="ROS domain of the run (default: ROS_DOMAIN_ID if set, else a free one of 101..199)",
    )
    add_network_option(parser)
    parser.add_argument(
        "--stall-timeout",
        type=float,
        default=STALL_S,
        metavar="S",
        help=f"stop the run, naming the node, when a node has had inputs to process for S wall seconds "
        f"without progress (default {STALL_S:.0f}; 0: never); start-up may take at least {STALL_S:.0f} s. "
        "A stopped node (SIGSTOP, debugger) is waited for",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress lines")


def add_network_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--network",
        choices=["shm", "loopback", "subnet"],
        help="how the processes talk (default: NAVLOOP_NETWORK, else shm: shared memory only, no socket; "
        "loopback: UDP on 127.0.0.1; subnet: UDP on every interface, traffic leaves this machine)",
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", type=Path, help="scenario YAML file (see scenarios/README.md)")
    parser.add_argument("--seed", type=int, help=f"override the scenario's seed (0..{SEED_MAX})")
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
        "--estimator",
        choices=sorted(ESTIMATORS),
        help="the onboard estimator to run (sets the scenario's onboard.estimator; default: the scenario's)",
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
    parser.add_argument(
        "--only",
        type=lambda text: [name.strip() for name in text.split(",") if name.strip()],
        metavar="SC,...",
        help="a run split across hosts: start only these spacecraft's nodes here (with the clock driver and "
        "the recorder, unless --join); the other spacecraft join from another host (see README)",
    )
    parser.add_argument(
        "--join",
        metavar="RUN_ID",
        help="with --only: join the run RUN_ID that another host started (on its ROS domain: --domain)",
    )
    parser.add_argument(
        "--compose",
        nargs="?",
        const="spacecraft",
        choices=COMPOSE_SCOPES,
        help="run the nodes composed in processes that share one DDS participant and executor: one per "
        "spacecraft (and one for the recorder and the clock driver; the default scope), or one for the whole "
        "run (default: one process per node; each node's own command is unchanged)",
    )
    parser.add_argument(
        "--external-quiet-s",
        type=float,
        default=30.0,
        metavar="S",
        help="an external node that publishes no progress is recorded until S wall seconds after its last "
        "message, once the navloop nodes are done (default 30)",
    )
    add_run_options(parser)


def apply_network(args: argparse.Namespace) -> str:
    """Put the chosen network mode in this process's environment (before rclpy starts); the mode."""
    from nodes.errors import UserError
    from nodes.rosenv import NETWORK_VAR, apply_safe_defaults, network

    if getattr(args, "network", None):
        os.environ[NETWORK_VAR] = args.network
    try:
        mode = network()
    except ValueError as exc:
        raise UserError(str(exc)) from None
    apply_safe_defaults()
    return mode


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
    from nodes.launch.graph import build_graph, compose, split
    from nodes.scenario import load_scenario

    overrides = {"onboard": {"estimator": args.estimator}} if args.estimator else None
    scenario = load_scenario(args.scenario, overrides)
    for warning in scenario.warnings:
        print(f"navloop run: warning: {warning}", file=sys.stderr)
    seed = scenario.seed if args.seed is None else args.seed
    if not 0 <= seed <= SEED_MAX:
        raise UserError(f"--seed {seed}: must be an integer in 0..{SEED_MAX}")
    if args.rate < 0:
        raise UserError(f"--rate {args.rate}: must be >= 0")
    view = view_parameters(args.foxglove, args.view_interval)
    run_id = split_run_id(args, scenario, seed)
    if args.stall_timeout < 0:
        raise UserError(f"--stall-timeout {args.stall_timeout}: must be >= 0 (0: never)")
    if args.external_quiet_s < 0:
        raise UserError(f"--external-quiet-s {args.external_quiet_s}: must be >= 0")
    stamp = dt.datetime.now(dt.UTC).strftime("%Y%m%dT%H%M%SZ")
    out = args.out or Path("bags") / f"{scenario.name}-{seed}-{stamp}"
    if out.exists() and not out.is_dir():
        raise UserError(f"--out {out}: exists and is not a directory")
    if out.exists() and any(out.iterdir()):
        raise UserError(f"--out {out}: exists and is not empty")
    scenario_path = args.scenario.resolve()
    if overrides:  # the nodes read the scenario with the override, from the run directory
        scenario_path = (out / "scenario.yaml").resolve()
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"--out {out}: cannot create it: {exc.strerror}") from None
        scenario_path.write_text(scenario.to_yaml())
    graph = build_graph(
        scenario.names,
        str(scenario_path),
        seed,
        str(out.resolve()),
        args.rate,
        tuple(args.external),
        args.external_quiet_s,
        view,
        run_id,
    )
    if args.only:
        split(graph, args.only, joining=bool(args.join))
    if args.compose:
        graph = compose(graph, args.compose)
    names = args.only or scenario.names
    outcome = supervise(graph, out, scenario, args, f"{scenario.name} ({', '.join(names)}), seed {seed}")
    return report_run(out, outcome, str(args.scenario), seed, joined=bool(args.join))


def split_run_id(args: argparse.Namespace, scenario, seed: int) -> str:
    """The run's id: fresh, or (``--join``) the first host's, checked against this host's scenario,
    seed and external roles (its last 4 hex digits, :func:`nodes.launch.graph.fingerprint`)."""
    from nodes.errors import UserError
    from nodes.launch.graph import fingerprint, new_run_id

    agreed = fingerprint(scenario.to_yaml(), seed, sorted(args.external))
    if args.only is not None:
        unknown = [n for n in args.only if n not in scenario.names]
        if unknown or not args.only:
            raise UserError(
                f"--only {','.join(args.only)}: {', '.join(unknown) or 'no spacecraft'}: "
                f"not a spacecraft of {args.scenario} ({', '.join(scenario.names)})"
            )
    if args.join is None:
        return new_run_id(agreed)
    if not args.only:
        raise UserError(f"--join {args.join}: needs --only SC,... (the spacecraft this host runs)")
    if args.domain is None and not os.environ.get("ROS_DOMAIN_ID", "").strip():
        raise UserError(
            f"--join {args.join}: needs the run's ROS domain: --domain N (the first host printed it)"
        )
    if args.foxglove or args.view_interval:
        raise UserError(
            f"--join {args.join}: the view is the first host's (its recorder): no --foxglove here"
        )
    if len(args.join) != 12 or any(c not in "0123456789abcdef" for c in args.join):
        raise UserError(f"--join {args.join!r}: not a run id (12 hex digits, as the first host printed it)")
    if args.join[8:] != agreed:
        raise UserError(
            f"--join {args.join}: {args.scenario} (seed {seed}, external {', '.join(args.external) or 'none'}) "
            "is not the run's: give this host the first host's scenario file, --seed and --external"
        )
    return args.join


def supervise(graph, out: Path, scenario, args: argparse.Namespace, what: str):
    """Run a graph of processes on a ROS domain of its own; the Outcome. The domain is chosen and
    printed before anything starts (an external node can be started with it first)."""
    from msgs_py.codec import Codec
    from nodes.errors import UserError
    from nodes.launch.domain import acquire_domain
    from nodes.launch.graph import external_outputs
    from nodes.launch.supervisor import Supervisor

    mode = apply_network(args)
    lock = acquire_domain(domain=args.domain)
    try:
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UserError(f"--out {out}: cannot create it: {exc.strerror}") from None
        started = [p for p in graph if not p.external and not p.remote]
        print(f"navloop run: {what}, {len(started)} processes -> {out}")
        print(
            f'ROS domain {lock.domain}, network {mode} (to join: eval "$(navloop env --domain {lock.domain})")'
        )
        _say_split(graph, args, mode, lock.domain)
        nodes = [n for p in graph for n in p.nodes()]
        address = next((n.params["foxglove"] for n in nodes if n.params.get("foxglove")), None)
        if address:
            print(f"Foxglove: open ws://{address} (Open connection > Foxglove WebSocket)", flush=True)
        for p in graph:
            if p.external:
                print(
                    f"external {p.name}: start it now on ROS domain {lock.domain}; simulated time starts once it "
                    f"subscribes to {', '.join(p.subscribes)} and publishes {', '.join(external_outputs([p.name]))}"
                    f" (also recorded: {', '.join(t for t in p.publishes[1:-1])})",
                    flush=True,
                )
        return Supervisor(
            graph,
            out / "logs",
            Codec(scenario.epoch.ros_stamp()),
            scenario.duration_s,
            args.quiet,
            lock.domain,
            stall_s=args.stall_timeout if args.stall_timeout > 0 else float("inf"),
            lock_fd=lock.fileno(),
        ).run()
    finally:
        lock.release()  # the nodes hold it on until the last of them exits


def _say_split(graph, args: argparse.Namespace, mode: str, domain: int) -> None:
    """For a run split across hosts: what the other host runs (first host), or whom this one joins."""
    from msgs_py.contract import RUN_NAMESPACE

    if not getattr(args, "only", None):  # a run on one host (or a replay --rerun)
        return
    run_id = graph[0].nodes()[0].params["run_id"]
    others = sorted({p.namespace.strip("/") for p in graph if p.remote and p.namespace != RUN_NAMESPACE})
    if args.join:
        print(f"joining run {run_id}: the clock driver and the recorder run on the first host", flush=True)
    elif others:
        print(
            f"run {run_id}: simulated time starts once {', '.join(others)} join from another host: there run "
            f"navloop run {args.scenario} --network {mode} --domain {domain} --only {','.join(others)} "
            f"--join {run_id}{_agreed_options(args)}",
            flush=True,
        )
    if mode == "shm":
        print(
            "navloop run: warning: --network shm reaches only processes sharing this machine's /dev/shm; "
            "another host needs --network subnet on both sides",
            file=sys.stderr,
        )


def _agreed_options(args: argparse.Namespace) -> str:
    """The options every host of a split run must give alike (they change what the nodes compute)."""
    out = f" --seed {args.seed}" if args.seed is not None else ""
    out += f" --estimator {args.estimator}" if args.estimator else ""
    return out + (f" --external {' '.join(args.external)}" if args.external else "")


def _last_line(path: Path) -> str:
    try:
        lines = [ln for ln in path.read_text(errors="replace").splitlines() if ln.strip()]
    except OSError:
        return ""
    return lines[-1].strip() if lines else ""


def _disk_full(out: Path) -> bool:
    try:
        return shutil.disk_usage(out).free < LOW_SPACE_BYTES
    except OSError:
        return False


def report_run(out: Path, outcome, label: str, seed: int, joined: bool = False) -> int:
    """Print the run summary, write ``run.json``; 0 if every node succeeded and nothing was lost
    (``joined``: this host joined a run whose recorder, and so its counts, is on the first host)."""
    counts_path = out / "counts.json"
    try:
        counts = json.loads(counts_path.read_text()) if counts_path.exists() else {}
    except (OSError, ValueError):
        counts = {}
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
        "cpu_s": outcome.cpu_s,  # per process, sampled every 2 s (the last seconds are missed)
        "cpu_split": outcome.cpu_split,  # per process, measured by itself at exit (nodes.sim.cpu)
        "exit_codes": outcome.exit_codes,
        "interrupted": outcome.interrupted,
        "stalled": outcome.stalled,
        "counts": counts,
    }
    try:
        (out / "run.json").write_text(json.dumps(summary, indent=1))
    except OSError as exc:
        print(f"navloop: cannot write {out / 'run.json'}: {exc.strerror}")
    _print_summary(summary, lost)
    if outcome.interrupted:
        print("navloop: interrupted; the bag holds everything recorded up to the interrupt")
        return 130
    if outcome.stalled:
        print(f"navloop: FAILED: the run stalled ({'; '.join(outcome.stalled)})")
        return 1
    if outcome.failed:
        from nodes.launch.supervisor import log_name

        said = []
        for name in outcome.failed:
            log = out / "logs" / log_name(name)
            why = _last_line(log)
            said.append(why)
            print(
                f"navloop: FAILED node {name} (exit {outcome.exit_codes[name]}){f': {why}' if why else ''}; see {log}"
            )
        if _disk_full(out):
            closed = any("bag was closed" in why for why in said)
            print(
                f"navloop: FAILED: {out}: no space left on device; the run was stopped"
                + ("" if closed else f". 'navloop recover {out}' makes what was recorded a valid bag")
            )
        return 1
    if joined:
        print("navloop: this host's nodes are done; the first host recorded the run and checks its counts")
        return 0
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
        mark = "  <- LOST" if topic in lost else ("  (external)" if "external" in c else "")
        print(
            f"{topic:<{width}}  {c['published'] if c['published'] is not None else '-':>9}  {c['recorded']:>8}{mark}"
        )
    external: dict[str, list[int]] = {}
    for c in s["counts"].values():
        if "external" in c:
            node = c["external"]["node"]
            external.setdefault(node, [0, c["external"]["ended_by"]])[0] += c["recorded"]
    for node, (n, ended_by) in external.items():
        print(f"external {node}: {n} messages recorded; recording ended by {ended_by}")
        if n == 0:
            print(f"navloop: WARNING: nothing recorded from the external {node}")
