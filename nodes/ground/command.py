"""``navloop lincov SCENARIO [--out DIR]``: ground orbit-determination linear covariance analysis."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("scenario", help="lincov scenario YAML (see scenarios/lincov/README.md)")
    parser.add_argument("--out", default="lincov_out", help="output directory (default: %(default)s)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    parser.add_argument("--case", action="append", help="run only this case (repeatable)")
    parser.add_argument("--no-variants", action="store_true", help="skip the scenario's variants")


def run(args: argparse.Namespace) -> int:
    import dataclasses
    import time

    from nodes.config import output_directory
    from nodes.errors import ConfigError
    from nodes.ground import report, scenario, study

    scen = scenario.load(args.scenario)
    if args.case:
        unknown = sorted(set(args.case) - {c.name for c in scen.cases})
        if unknown:
            raise ConfigError(
                f"{scen.path}: --case: {unknown[0]!r}: no such case (have {', '.join(c.name for c in scen.cases)})"
            )
        variants = tuple(
            dataclasses.replace(
                v, cases=tuple(set(v.cases) & set(args.case)), scenario=v.scenario.only(args.case)
            )
            for v in scen.variants
            if set(v.cases) & set(args.case)
        )
        scen = dataclasses.replace(scen.only(args.case), variants=variants)
    output_directory(Path(args.out), "the lincov report")
    t0 = time.perf_counter()
    result = study.run_study(
        scen, lambda m: print(f"[{time.perf_counter() - t0:6.1f} s] {m}"), variants=not args.no_variants
    )
    files = report.write_all(result, Path(args.out), not args.no_plots)
    print(f"wrote {len(files)} files to {args.out} in {time.perf_counter() - t0:.1f} s")
    return 0
