"""The estimator's state layout: named blocks, their internal units and their output (SI) units.

Internally the clock is carried in metres-equivalent (c·bias [m], c·drift [m/s], c·drift rate [m/s²]) so
that every state is O(1e0..1e7) in SI-like units and the covariance is well conditioned; on output it is
converted to s, s/s, s/s². A further state (e.g. C_R) is added by appending a block here; the filter
indexes only through the layout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nodes.astro.constants import C_LIGHT


@dataclass(frozen=True)
class Block:
    name: str
    start: int
    size: int
    output_names: tuple[str, ...]  # one output field name per component (geons/state fields)
    to_output: float  # output value = internal value * to_output

    @property
    def sl(self) -> slice:
        return slice(self.start, self.start + self.size)


class StateLayout:
    """An ordered table of state blocks; ``layout["clock"]`` is the clock block's slice."""

    def __init__(self, blocks: list[tuple[str, tuple[str, ...], float]]) -> None:
        self.blocks: dict[str, Block] = {}
        start = 0
        for name, output_names, to_output in blocks:
            self.blocks[name] = Block(name, start, len(output_names), output_names, to_output)
            start += len(output_names)
        self.n = start
        self.output_names = tuple(n for b in self.blocks.values() for n in b.output_names)
        self.to_output = np.concatenate([np.full(b.size, b.to_output) for b in self.blocks.values()])

    def __getitem__(self, name: str) -> slice:
        return self.blocks[name].sl

    def index(self, output_name: str) -> int:
        """The state index of one output field (e.g. ``"clock_bias"``)."""
        return self.output_names.index(output_name)


# Orbit (EME2000 position m, velocity m/s) then the three-state receiver clock (seed 000 eq. 4).
# The clock block's internal unit is metres-equivalent; output = internal / c.
NAV9 = StateLayout(
    [
        ("position", ("x", "y", "z"), 1.0),
        ("velocity", ("vx", "vy", "vz"), 1.0),
        ("clock", ("clock_bias", "clock_drift", "clock_drift_rate"), 1.0 / C_LIGHT),
    ]
)
