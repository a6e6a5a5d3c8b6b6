from nodes.roles.truth_world.model import TruthWorldModel
from nodes.sim.node import run_model

raise SystemExit(run_model(TruthWorldModel))
