"""The ROS nodes, one folder per role: the pure model(s) of the role beside its thin ROS adapter,
started as ``python -m nodes.roles.<role>``.

Per spacecraft (the producers of the contract's per-spacecraft topics, ``msgs_py.contract``):
``truth_world``, ``navigator``, ``gnc_averager``, ``geons``, each a ``model.py`` driven by the generic
``nodes.sim.node.ModelNode``; per run: ``sim_clock`` (the clock driver), ``recorder``, ``replay``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass


@dataclass(frozen=True)
class Role:
    node: str  # the module ``python -m`` runs: the role's ROS node
    model: str  # "module:Class" of its pure model (a nodes.sim.node.Model), which the batch runner builds

    def model_class(self) -> type:
        module, _, name = self.model.partition(":")
        return getattr(importlib.import_module(module), name)


def _builtin(role: str, model_class: str) -> Role:
    return Role(f"nodes.roles.{role}", f"nodes.roles.{role}.model:{model_class}")


# The onboard estimators the geons role can run (a scenario's onboard.estimator): name -> "module:Class",
# each taking (config, dynamics, x0, P0, t0) and implementing nodes.roles.geons.estimator.Estimator.
ESTIMATORS = {
    "geons": "nodes.roles.geons.filter:GeonsFilter",
    "ekf": "nodes.roles.geons.ekf:PlainEkf",
}

# The spacecraft roles: each contract producer of per-spacecraft topics has its entry here.
SPACECRAFT_ROLES: dict[str, Role] = {
    "truth_world": _builtin("truth_world", "TruthWorldModel"),
    "navigator": _builtin("navigator", "NavigatorModel"),
    "gnc_averager": _builtin("gnc_averager", "GncAveragerModel"),
    "geons": _builtin("geons", "GeonsModel"),
}

# The run-wide nodes a composed process can host (nodes.sim.compose): module -> "module:Class".
RUN_NODES = {
    "nodes.roles.sim_clock": "nodes.roles.sim_clock.node:SimClock",
    "nodes.roles.recorder": "nodes.roles.recorder.node:RecorderNode",
}
