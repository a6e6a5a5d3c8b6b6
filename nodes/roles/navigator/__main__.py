from nodes.roles.navigator.model import NavigatorModel
from nodes.sim.node import run_model

raise SystemExit(run_model(NavigatorModel))
