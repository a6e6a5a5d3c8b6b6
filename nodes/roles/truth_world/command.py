"""``navloop truth SCENARIO --oem FILE [--step S]``: the truth trajectories of a scenario, without ROS.

Propagates every spacecraft of the scenario's truth world (its truth force model, properties and finite
burns) over the scenario's duration and writes them as a CCSDS OEM 2.0 file: one segment per spacecraft,
EME2000, GPS time, a state every ``--step`` seconds (default: the scenario's truth output step) from the
epoch to the end of the run.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="scenario YAML file")
    parser.add_argument("--oem", required=True, metavar="FILE", help="OEM (KVN) file to write")
    parser.add_argument("--step", type=float, default=None, metavar="S", help="output step in seconds")


def run(args: argparse.Namespace) -> int:
    import time

    import numpy as np

    from nodes.astro.oem import OemSegment, write_oem
    from nodes.astro.propagators import TruthPropagator
    from nodes.errors import UserError
    from nodes.scenario import load_scenario

    scenario = load_scenario(args.scenario)
    step = scenario.truth_output_step_s if args.step is None else args.step
    if not (np.isfinite(step) and step > 0):
        raise UserError(f"--step: {args.step!r}: must be a positive number of seconds")
    t0 = time.perf_counter()
    prop = TruthPropagator(scenario.epoch, scenario.truth_force_model, list(scenario.spacecraft))
    prop.propagate(scenario.duration_s)
    n = int(np.floor(scenario.duration_s / step + 1e-9))
    t = step * np.arange(n + 1)
    if scenario.duration_s - t[-1] > 1e-9:
        t = np.append(t, scenario.duration_s)
    states = prop.states(t)
    epochs = [scenario.epoch + float(ti) for ti in t]
    cfg = scenario.truth_force_model
    model = (
        f"truth force model: JGM-2 {cfg.gravity_degree}x{cfg.gravity_order}, third bodies "
        f"{', '.join(cfg.third_bodies) or 'none'} ({cfg.ephemeris}), drag {cfg.drag or 'none'}, "
        f"SRP {'on' if cfg.srp else 'off'}{' with conical shadow' if cfg.srp and cfg.shadow else ''}"
    )
    segments = []
    for i, sc in enumerate(scenario.spacecraft):
        comments = [f"navloop truth world of scenario {scenario.name}", model]
        comments += [
            f"finite burn {label}: start {b.start_s} s, {b.duration_s} s, {b.thrust_n} N, Isp {b.isp_s} s, "
            f"{b.frame} direction [{', '.join(f'{x:.15g}' for x in b.direction)}]"
            for b, label in zip(sc.burns, sc.burn_labels, strict=True)
        ]
        segments.append(OemSegment(sc.name, epochs, states[i], comments=comments))
    try:
        write_oem(args.oem, segments)
    except OSError as exc:
        raise UserError(f"--oem {args.oem}: cannot write: {exc.strerror}") from None
    print(
        f"navloop truth: {len(segments)} spacecraft x {len(t)} states ({step:g} s) over "
        f"{scenario.duration_s:g} s -> {args.oem} ({time.perf_counter() - t0:.2f} s, "
        f"{prop.evaluations} force evaluations)"
    )
    return 0
