"""Domain records exchanged between the models (and, through ``msgs_py``, between the nodes).

Conventions everywhere in navloop:
- inertial vectors are EME2000 (J2000 mean equator and equinox), SI units (m, m/s, m/s^2, s);
- model time ``t`` is SI seconds elapsed since the scenario epoch, on the GPS time scale;
  absolute instants are ``nodes.astro.time.Epoch`` values (GPS scale).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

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


@dataclass(frozen=True)
class AveragedAcceleration:
    """One GN&C 10-s average: the mean measured thrust acceleration over [t_mark - 10 s, t_mark]."""

    t_mark: float  # the whole 10-s mark the average belongs to (model seconds)
    accel: np.ndarray  # (3,) EME2000, m/s^2
    covariance: np.ndarray  # (3, 3) its knowledge uncertainty, (m/s^2)^2


@dataclass(frozen=True)
class Progress:
    """A flow-control record (``nodes.sim.flow``): all outputs of ``node`` stamped <= ``t`` are out."""

    node: str  # the producer's full node name, e.g. "/mms1/truth_world"
    t: float  # watermark, model seconds
    published: Mapping[str, int]  # full topic name -> messages published so far
    done: bool = False  # the producer has published everything it ever will
    run: str = ""  # the run it belongs to (the launcher's run id): another run's records are an error
