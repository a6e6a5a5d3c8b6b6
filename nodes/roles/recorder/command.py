"""``navloop recover BAG``: rebuild a valid bag after the recorder was killed (e.g. ``kill -9``)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, help="bag directory holding the damaged <name>_0.mcap")


def run(args: argparse.Namespace) -> int:
    from nodes.bag.writer import recover
    from nodes.errors import UserError

    if (args.bag / "metadata.yaml").exists():
        raise UserError(f"{args.bag}: has a metadata.yaml: the bag was closed properly, nothing to recover")
    try:
        counts = recover(args.bag)
    except FileNotFoundError as exc:
        raise UserError(str(exc)) from None
    total = sum(counts.values())
    print(f"navloop recover: {args.bag}: {total} messages on {len(counts)} topics recovered")
    for topic, n in sorted(counts.items()):
        print(f"  {topic}: {n}")
    return 0
