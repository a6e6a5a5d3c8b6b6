"""GEONS-like onboard navigation filter (UD-factorised EKF) — pure numpy, no ROS.

Use (e.g. from the ROS node), all times model seconds on the GPS scale, vectors EME2000 SI::

    cfg = GeonsConfig.from_dict(scenario.get("geons"))
    x0, P0 = perturbed_initial_state(truth9, cfg, component_rng(seed, sc, RNG_COMPONENT), clock_from_table4=True)
    f = GeonsFilter(cfg, OnboardDynamics(...), x0, P0, t0)     # or GeonsFilter.from_dict(saved, dynamics)
    outs = f.apply_acceleration(avg)    # each GN&C 10-s average, before any set with t_tag >= avg.t_mark
    outs = f.process(pseudorange_set)   # = propagate_to(t_tag) + update(set); last item: the set's output
    outs = f.propagate_to(t)            # coasting; returns the fixed-interval outputs passed
    saved = f.to_dict()                 # JSON/YAML-safe checkpoint; restart is bit-identical

Every call returns ``GeonsOutput`` records (see ``outputs``) in time order.
"""

from nodes.roles.geons.config import GeonsConfig
from nodes.roles.geons.filter import ACCEL_AVERAGE_S, GeonsFilter, LateAccelerationError
from nodes.roles.geons.init import RNG_COMPONENT, initial_covariance, perturbed_initial_state
from nodes.roles.geons.outputs import GeonsOutput
from nodes.roles.geons.state import NAV9, StateLayout

__all__ = [
    "ACCEL_AVERAGE_S",
    "NAV9",
    "RNG_COMPONENT",
    "GeonsConfig",
    "GeonsFilter",
    "GeonsOutput",
    "LateAccelerationError",
    "StateLayout",
    "initial_covariance",
    "perturbed_initial_state",
]
