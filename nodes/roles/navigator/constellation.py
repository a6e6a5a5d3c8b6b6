"""The truth GPS constellation: the nominal 24-slot reference, its orbits, and the broadcast-ephemeris
and SV-clock error model (seed 000, Table 2: "21+3 GPS SVs", "sinusoidal ephemeris model with 2 meter
amplitudes for each component").

Slots: GPS SPS Performance Standard (2001), Table 3-1 (also Kaplan & Hegarty, *Understanding GPS*,
Table 3.1): circular orbits, a = 26 559.7 km, i = 55 deg, at the reference epoch 1993-07-01T00:00:00 UTC.
The table's right ascensions of the node are used as EME2000 right ascensions (the 0.3 deg of
precession between 1993 and J2000 is immaterial for a nominal constellation).

Orbits (what we chose): circular, with the J2 secular node regression, and an argument-of-latitude rate
fixed by the GPS repeat-ground-track condition (two revolutions per nodal day,
u_dot = 2 (omega_E - Omega_dot)), which the GPS operators maintain by station keeping. So the geometry
relative to the Earth at any scenario epoch is that of the reference table, with no 20-year two-body
drift; over a scenario the SVs follow the same smooth secular orbit.

PRN (= the seed's "transmitter ID") assignment, a documented convention: PRN 1-4 are plane A slots 1-4,
PRN 5-8 plane B, ... PRN 21-24 plane F (``SLOT_TABLE``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass

import numpy as np

from nodes.astro.constants import MU_EARTH, OMEGA_EARTH, R_EARTH
from nodes.config import parameters, require

# JGM-2 zonal J2 = -sqrt(5) * C20 (normalised C20 = -4.84165e-4), GMAT's JGM2.cof header field.
J2_EARTH = 1.0826269e-3

GPS_SEMI_MAJOR_AXIS_M = 26_559_700.0
GPS_INCLINATION_DEG = 55.0
REFERENCE_EPOCH_UTC = "1993-07-01T00:00:00"

# (plane, slot, RAAN deg, argument of latitude deg) at the reference epoch: SPS PS 2001, Table 3-1.
_RAAN = {"A": 272.847, "B": 332.847, "C": 32.847, "D": 92.847, "E": 152.847, "F": 212.847}
_ARG_LAT = {
    "A": (268.126, 161.786, 11.676, 41.806),
    "B": (80.956, 173.336, 309.976, 204.376),
    "C": (111.876, 11.796, 339.666, 241.556),
    "D": (135.226, 265.446, 35.156, 167.356),
    "E": (197.046, 302.596, 66.066, 333.686),
    "F": (238.886, 345.226, 105.206, 135.346),
}
SLOT_TABLE = tuple(
    (4 * p + s + 1, plane, s + 1, _RAAN[plane], u)
    for p, plane in enumerate(_RAAN)
    for s, u in enumerate(_ARG_LAT[plane])
)  # (PRN, plane, slot, RAAN deg, argument of latitude deg)

# L1 C/A transmit power referred to the antenna input, dBW (facts file; IIA = the seed's SVEIRP 13.4).
BLOCK_POWER_DBW = {"IIA": 13.4, "IIR": 13.5, "IIR-M": 12.8}


@dataclass(frozen=True)
class GpsOptions:
    """The scenario's ``gps`` section: ``GpsConstellation`` keyword arguments (None: its default)."""

    amplitude_m: float | None = None
    error_period_s: float | None = None
    blocks: dict | None = None  # PRN -> block type


def gps_options(mapping: Mapping[str, object] | None) -> dict[str, object]:
    """Validated ``GpsConstellation`` keyword arguments from a scenario's ``gps`` section."""
    return {k: v for k, v in asdict(parameters(GpsOptions, mapping, "gps")).items() if v is not None}


class GpsConstellation:
    """Truth positions of the 24 GPS SVs and what their broadcast ephemeris says, in EME2000.

    ``dt_reference_s`` is the GPS-scale SI time from the reference epoch to the scenario epoch
    (``from_epoch`` computes it). Model time ``t`` (s since the scenario epoch) is the argument of every
    method: times of shape (...) give results (..., 24[, 3]), SVs in ``prns`` order (ascending); with
    ``per_sv=True`` the last axis of ``t`` holds one time per SV (shape (..., 24)), e.g. transmit times.

    Broadcast errors (seed Table 2): each SV's reported position is truth plus, in each of its radial,
    along-track and cross-track directions, ``amplitude_m * sin(2 pi t / P + phase)``; the SV clock error
    (metres of range) has the same form. P = ``error_period_s`` (default: the GPS orbital period, so the
    error repeats with the orbit as broadcast-fit errors do); the 4 phases per SV are drawn uniformly
    from ``rng`` (pass ``nodes.rng.component_rng(seed, "gps", "ephemeris")``, one
    constellation shared by all spacecraft). ``rng=None`` or ``amplitude_m=0`` turns the errors off.
    """

    def __init__(
        self,
        dt_reference_s: float,
        rng: np.random.Generator | None = None,
        amplitude_m: float = 2.0,
        error_period_s: float | None = None,
        blocks: Mapping[int, str] | None = None,
    ) -> None:
        self.prns = np.array([row[0] for row in SLOT_TABLE], dtype=np.uint16)
        self.block = {int(p): "IIA" for p in self.prns}
        for prn, block in (blocks or {}).items():
            require(int(prn) in self.block, "gps.blocks", prn, f"a PRN in 1..{len(self.prns)}")
            require(
                block in BLOCK_POWER_DBW, f"gps.blocks[{prn}]", block, f"one of {sorted(BLOCK_POWER_DBW)}"
            )
            self.block[int(prn)] = block
        self.tx_power_dbw = np.array([BLOCK_POWER_DBW[self.block[int(p)]] for p in self.prns])

        a, inc = GPS_SEMI_MAJOR_AXIS_M, math.radians(GPS_INCLINATION_DEG)
        n = math.sqrt(MU_EARTH / a**3)
        self.raan_rate = -1.5 * n * J2_EARTH * (R_EARTH / a) ** 2 * math.cos(inc)  # rad/s
        self.arg_lat_rate = 2.0 * (OMEGA_EARTH - self.raan_rate)  # rad/s, repeat ground track
        self.radius_m, self._cos_i, self._sin_i = a, math.cos(inc), math.sin(inc)
        raan_ref = np.radians([row[3] for row in SLOT_TABLE])
        u_ref = np.radians([row[4] for row in SLOT_TABLE])
        self._raan0 = np.mod(raan_ref + self.raan_rate * dt_reference_s, 2 * math.pi)
        self._u0 = np.mod(u_ref + self.arg_lat_rate * dt_reference_s, 2 * math.pi)

        require(amplitude_m >= 0.0, "gps.ephemeris_amplitude_m", amplitude_m, ">= 0")
        self.error_period_s = (
            2 * math.pi / self.arg_lat_rate if error_period_s is None else float(error_period_s)
        )
        require(self.error_period_s > 0.0, "gps.error_period_s", error_period_s, "> 0")
        self.amplitude_m = 0.0 if rng is None else float(amplitude_m)
        self._phases = (
            np.zeros((len(self.prns), 4)) if rng is None else rng.uniform(0, 2 * math.pi, (len(self.prns), 4))
        )

    @classmethod
    def from_epoch(cls, epoch: object, **kwargs: object) -> GpsConstellation:
        """The constellation at the scenario ``epoch`` (a ``nodes.astro.time.Epoch``)."""
        from nodes.astro.time import Epoch

        return cls(epoch - Epoch.from_iso(REFERENCE_EPOCH_UTC, "UTC"), **kwargs)

    @staticmethod
    def _sv_times(t: np.ndarray | float, per_sv: bool) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return t if per_sv else t[..., None]

    def _frame(self, t: np.ndarray | float, per_sv: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit radial, along-track and orbit-normal vectors (..., 24, 3) at model times ``t``."""
        t = self._sv_times(t, per_sv)
        u = self._u0 + self.arg_lat_rate * t
        raan = self._raan0 + self.raan_rate * t
        cu, su, co, so = np.cos(u), np.sin(u), np.cos(raan), np.sin(raan)
        ci, si = self._cos_i, self._sin_i
        radial = np.stack((co * cu - so * su * ci, so * cu + co * su * ci, su * si), axis=-1)
        along = np.stack((-co * su - so * cu * ci, -so * su + co * cu * ci, cu * si), axis=-1)
        normal = np.stack((so * si, -co * si, np.broadcast_to(ci, cu.shape)), axis=-1)
        return radial, along, normal

    def positions(self, t: np.ndarray | float, per_sv: bool = False) -> np.ndarray:
        """True SV positions (..., 24, 3), EME2000, m."""
        return self.radius_m * self._frame(t, per_sv)[0]

    def states(self, t: np.ndarray | float, per_sv: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """True SV positions and velocities (..., 24, 3), EME2000, m and m/s."""
        radial, along, _ = self._frame(t, per_sv)
        r = self.radius_m * radial
        v = self.radius_m * self.arg_lat_rate * along + self.raan_rate * np.cross([0.0, 0.0, 1.0], r)
        return r, v

    def _errors(self, t: np.ndarray | float, per_sv: bool) -> np.ndarray:
        t = self._sv_times(t, per_sv)[..., None]
        return self.amplitude_m * np.sin(2 * math.pi * t / self.error_period_s + self._phases)

    def broadcast_positions(self, t: np.ndarray | float, per_sv: bool = False) -> np.ndarray:
        """SV positions the broadcast ephemeris gives (truth + the sinusoidal error), EME2000, m."""
        radial, along, normal = self._frame(t, per_sv)
        e = self._errors(t, per_sv)
        return self.radius_m * radial + e[..., :1] * radial + e[..., 1:2] * along + e[..., 2:3] * normal

    def clock_errors_m(self, t: np.ndarray | float, per_sv: bool = False) -> np.ndarray:
        """SV clock error left after the broadcast correction, as range (..., 24), m (adds to the pseudorange)."""
        return self._errors(t, per_sv)[..., 3]
