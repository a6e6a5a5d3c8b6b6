"""The domain records of the topic contract: what the models exchange, one record type per topic.

Conventions everywhere in navloop:
- inertial vectors are EME2000 (J2000 mean equator and equinox), SI units (m, m/s, m/s^2, s);
- model time ``t`` is SI seconds elapsed since the scenario epoch, on the GPS time scale;
  absolute instants are ``nodes.astro.time.Epoch`` values (GPS scale).

Every record carries its own time (``t``, or ``t_tag`` / ``t_mark`` where the name says what instant it
is); a point-cloud topic's rows have a structured dtype here, field for field the message's fields.
The ``/clock`` record is the model time itself (a float); every other record has its time as ``t``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np


class OrbitState(NamedTuple):
    """truth/odom (and the position and velocity of geons/odom): EME2000 position (m), velocity (m/s) at t."""

    t: float
    r: np.ndarray  # (3,)
    v: np.ndarray  # (3,)


class TruthClock(NamedTuple):
    """truth/clock: the true receiver clock at model time t."""

    t: float
    clock: np.ndarray  # (3,) bias s, drift s/s, drift rate s/s^2


CLOCK_DTYPE = np.dtype([("bias", "<f8"), ("drift", "<f8"), ("drift_rate", "<f8")])  # its one point


class Thrust(NamedTuple):
    """truth/thrust: the mean true thrust acceleration (EME2000, m/s^2) over the truth step ending at t."""

    t: float
    accel: np.ndarray  # (3,)


# One tracked GPS SV in a measurement set: exactly the fields of gps/pseudoranges (PointCloud2).
PSEUDORANGE_DTYPE = np.dtype(
    [
        ("x", "<f8"),  # SV position the receiver reports (broadcast ephemeris), EME2000, m
        ("y", "<f8"),
        ("z", "<f8"),
        ("prn", "<u2"),
        ("pseudorange", "<f8"),  # m
        ("sigma", "<f4"),  # 1-sigma noise the receiver assigns, m
        ("cn0", "<f4"),  # dB-Hz
    ]
)


@dataclass(frozen=True)
class PseudorangeSet:
    """The pseudoranges the receiver produces at one measurement epoch.

    ``t_tag`` is the receiver's time tag in model seconds: the instant at which the *receiver clock*
    reads the 30-s measurement mark, i.e. true receive time = t_tag - clock bias.
    """

    t_tag: float
    points: np.ndarray  # PSEUDORANGE_DTYPE, one row per tracked SV, ascending PRN

    @property
    def t(self) -> float:
        return self.t_tag


@dataclass(frozen=True)
class AveragedAcceleration:
    """One GN&C 10-s average: the mean measured thrust acceleration over [t_mark - 10 s, t_mark]."""

    t_mark: float  # the whole 10-s mark the average belongs to (model seconds)
    accel: np.ndarray  # (3,) EME2000, m/s^2
    covariance: np.ndarray  # (3, 3) its knowledge uncertainty, (m/s^2)^2

    @property
    def t(self) -> float:
        return self.t_mark


@dataclass(frozen=True)
class Progress:
    """A flow-control record (``nodes.sim.flow``): all outputs of ``node`` stamped <= ``t`` are out."""

    node: str  # the producer's full node name, e.g. "/mms1/truth_world"
    t: float  # watermark, model seconds
    published: Mapping[str, int]  # full topic name -> messages published so far
    done: bool = False  # the producer has published everything it ever will
    run: str = ""  # the run it belongs to (the launcher's run id): another run's records are an error


# geons/state: the estimate, its full covariance (cov_i_j, i <= j, same order and units), counts.
STATE_NAMES = ("x", "y", "z", "vx", "vy", "vz", "clock_bias", "clock_drift", "clock_drift_rate")
N_STATE = len(STATE_NAMES)
GEONS_STATE_DTYPE = np.dtype(
    [(n, "<f8") for n in STATE_NAMES]
    + [(f"cov_{i}_{j}", "<f8") for i in range(N_STATE) for j in range(i, N_STATE)]
    + [("n_used", "<u4"), ("n_edited", "<u4")]
)


@dataclass(frozen=True)
class Estimate:
    """geons/state and geons/odom: one onboard estimate, state in STATE_NAMES order (m, m/s, s, s/s,
    s/s^2) and its covariance in the same units."""

    t: float
    state: np.ndarray  # (9,)
    covariance: np.ndarray  # (9, 9)
    n_used: int
    n_edited: int


# geons/residuals: one row per processed pseudorange; ``edited`` is 0 for a measurement that was used,
# else the reason it was not (the EDIT_* codes).
RESIDUAL_DTYPE = np.dtype(
    [
        ("prn", "<u2"),
        ("prefit", "<f8"),  # m, z - h(x) before this measurement's update (sequential innovation)
        ("postfit", "<f8"),  # m, z - h(x) with the state after the whole set
        ("edited", "u1"),
        ("innovation_sigma", "<f8"),  # m, sqrt(h P h^T + r) used by the edit test
    ]
)
EDIT_NONE = 0  # used
EDIT_RESIDUAL = 1  # failed the residual ratio test
EDIT_LOW_RAY = 2  # ray passes below the minimum height
EDIT_INVALID = 3  # non-finite pseudorange or SV position, or sigma <= 0


class Residuals(NamedTuple):
    """geons/residuals: the residuals of the measurement set processed at model time t."""

    t: float
    rows: np.ndarray  # RESIDUAL_DTYPE


@dataclass(frozen=True)
class Diagnostic:
    """diagnostics: one node's health at model time t (level 0 OK, 1 WARN, 2 ERROR) and its counters."""

    t: float
    node: str  # the full node name, e.g. "/mms1/navigator"
    level: int
    message: str
    values: Mapping[str, Any] = field(default_factory=dict)
