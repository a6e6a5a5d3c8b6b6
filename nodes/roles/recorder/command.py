"""``navloop recover BAG``: make a bag whose recorder did not close it valid again, in place."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, help="bag directory holding the damaged <name>_0.mcap")


def run(args: argparse.Namespace) -> int:
    from nodes.bag.recover import recover
    from nodes.errors import UserError

    if not args.bag.is_dir():
        raise UserError(f"{args.bag}: not a directory")
    result = recover(args.bag)
    total = sum(result.counts.values())
    if not result.repaired:
        print(f"navloop recover: {args.bag}: the MCAP file is complete ({total} messages): nothing to repair")
        return 0
    print(
        f"navloop recover: {args.bag}: {total} messages on {len(result.counts)} topics recovered"
        f" (an incomplete tail of {result.cut_bytes} bytes cut off)"
    )
    for topic, n in sorted(result.counts.items()):
        print(f"  {topic}: {n}")
    return 0
