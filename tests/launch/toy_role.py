"""A toy role plugged into the emulator the way a new one is added: a contract row with its codec, its
role among truth/odom's consumers, a model, and its entry among the spacecraft roles.

It publishes the orbit radius every 60 s (``toy/radius``), which the analysis reads. Run as
``python toy_role.py run SCENARIO ...`` it is ``navloop`` with the toy registered (the launcher starts
``python -m toy_role --ros-args ...`` for it, with this directory on PYTHONPATH).
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from msgs_py import contract
from msgs_py.codec import Codec
from nodes.roles import SPACECRAFT_ROLES, Role

RADIUS_DTYPE = np.dtype([("radius", "<f8")])


class Radius(NamedTuple):
    t: float
    radius: float  # m


def encode_radius(codec: Codec, rec: Radius) -> bytes:
    return codec.cloud(rec.t, np.array([(rec.radius,)], RADIUS_DTYPE))


def decode_radius(codec: Codec, data: bytes) -> Radius:
    t, rows = codec.points(data, RADIUS_DTYPE)
    return Radius(t, float(rows["radius"][0]))


TOY_RADIUS = contract.Topic(
    "toy/radius", "sensor_msgs/msg/PointCloud2", "toy", (contract.ANALYSIS,), 11, encode_radius, decode_radius,
    "orbit radius every 60 s",
)  # fmt: skip


class ToyModel:
    role = "toy"

    def __init__(self, scenario: Any, spacecraft: str, seed: int) -> None:
        self.end = scenario.duration_s
        self.watermark = -math.inf

    def step(self, events: list[tuple[float, str, Any]], through: float) -> list[tuple[str, Any]]:
        self.watermark = min(through, self.end)
        return [(TOY_RADIUS.name, Radius(t, float(np.linalg.norm(s.r)))) for t, _, s in events if t % 60 == 0]


def register() -> None:
    """The edits a new role makes: its row, its role among truth/odom's consumers, its registry entry."""
    odom = contract.TRUTH_ODOM.name
    rows = [
        dataclasses.replace(t, consumers=(*t.consumers, "toy")) if t.name == odom else t
        for t in contract.TOPICS
    ]
    contract.TOPICS = (*rows, TOY_RADIUS)
    SPACECRAFT_ROLES["toy"] = Role("toy_role", "toy_role:ToyModel")


if __name__ == "__main__":
    register()
    if "--ros-args" in sys.argv:
        from nodes.sim.node import run_model

        raise SystemExit(run_model(ToyModel))
    here = str(Path(__file__).resolve().parent)
    os.environ["PYTHONPATH"] = os.pathsep.join(filter(None, [here, os.environ.get("PYTHONPATH")]))
    from nodes.cli import main

    raise SystemExit(main(sys.argv[1:]))
