from nodes.roles.gnc_averager.model import GncAveragerModel
from nodes.sim.node import run_model

raise SystemExit(run_model(GncAveragerModel))
