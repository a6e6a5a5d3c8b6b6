"""Truth world: the true orbit, the GPS constellation and the true USO clock of one spacecraft."""
