"""Finite constant-thrust burns (seed 000, Table 1: the truth models finite burns)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nodes.astro.constants import G0
from nodes.astro.frames import rotation_eme2000_to_vnb
from nodes.config import require

FRAMES = ("inertial", "vnb")
KINDS = ("formation_maintenance", "apogee_raising")


@dataclass(frozen=True)
class FiniteBurn:
    """A constant-thrust burn.

    ``start_s`` is in model seconds (GPS seconds since the scenario epoch). ``direction`` is a unit
    vector in EME2000 (``frame="inertial"``) or in the velocity-normal-binormal frame of the current
    state (``frame="vnb"``: V along the inertial velocity, N along r x v, B = V x N).
    """

    start_s: float
    duration_s: float
    thrust_n: float
    isp_s: float
    direction: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    frame: str = "inertial"
    kind: str = "formation_maintenance"

    def __post_init__(self) -> None:
        d = np.asarray(self.direction, dtype=float).reshape(-1)
        ok = d.shape == (3,) and bool(np.all(np.isfinite(d))) and abs(np.linalg.norm(d) - 1.0) <= 1e-9
        require(ok, "direction", self.direction, "a unit 3-vector")
        object.__setattr__(self, "direction", d)
        require(self.frame in FRAMES, "frame", self.frame, f"one of {FRAMES}")
        require(self.kind in KINDS, "kind", self.kind, f"one of {KINDS}")
        for name in ("duration_s", "thrust_n", "isp_s"):
            require(getattr(self, name) > 0.0, name, getattr(self, name), "> 0")
        require(bool(np.isfinite(self.start_s)), "start_s", self.start_s, "finite")

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s

    @property
    def mass_flow_kg_s(self) -> float:
        """Propellant mass flow thrust / (Isp g0), kg/s (positive)."""
        return self.thrust_n / (self.isp_s * G0)

    def unit_vector_eme2000(self, r: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Thrust direction in EME2000 for the state (r, v) (EME2000, m and m/s)."""
        if self.frame == "inertial":
            return self.direction
        return self.direction @ rotation_eme2000_to_vnb(r, v)
