from nodes.roles.geons.model import GeonsModel
from nodes.sim.node import run_model

raise SystemExit(run_model(GeonsModel))
