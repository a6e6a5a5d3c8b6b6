"""Prediction with the onboard dynamics, for the relative predicted position error requirement.

Several spacecraft are propagated together with one vectorised RK4 of the onboard force model
(``nodes.astro.forces.ForceModel``; the configuration and spacecraft properties the filter uses, from the
bag's scenario as ``nodes.scenario`` resolves it): ``nodes.astro.propagators.rk4_step``, the onboard
integrator, without the state transition matrix, which the prediction does not need and which would cost
a Jacobian per stage and spacecraft.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from nodes.astro.forces import ForceModel, ForceModelConfig, area_to_mass, onboard_default
from nodes.astro.propagators import rk4_step
from nodes.astro.spacecraft import SpacecraftProperties
from nodes.astro.time import Epoch


def onboard_models(
    scenario: dict[str, Any], names: list[str], where: Path | str = "bag"
) -> tuple[ForceModelConfig, list[SpacecraftProperties]]:
    """The filter's force model and spacecraft models, resolved by ``nodes.scenario`` as the emulator does;
    a bag whose scenario names no spacecraft (a synthetic bag) gets the Table 1 GEONS defaults."""
    if not scenario.get("spacecraft"):
        return onboard_default(), [SpacecraftProperties() for _ in names]
    from nodes.scenario import parse_scenario

    resolved = parse_scenario(scenario, Path(where))
    return resolved.onboard_force_model, [resolved.spacecraft_named(n).onboard_properties for n in names]


class OnboardPredictor:
    """Propagates (N, 6) EME2000 states of the named spacecraft with fixed-step RK4 (``step`` s).

    Pickles without its force model (rebuilt on first use), so process pools can share the work."""

    def __init__(
        self, epoch: Epoch, scenario: dict[str, Any], names: list[str], step: float = 30.0, where: str = "bag"
    ) -> None:
        config, props = onboard_models(scenario, names, where)
        self.config, self.epoch, self.step = config, epoch, step
        am = np.array([area_to_mass(p) for p in props])
        self._cd_am, self._cr_am = am[:, 0], am[:, 1]
        self._force_model: ForceModel | None = None

    @property
    def force_model(self) -> ForceModel:
        if self._force_model is None:
            self._force_model = ForceModel(self.config, self.epoch)
        return self._force_model

    def __getstate__(self) -> dict[str, Any]:
        return {**self.__dict__, "_force_model": None}

    def _f(self, t: float, x: np.ndarray) -> np.ndarray:
        a = self.force_model.accel(t, x[:, :3], x[:, 3:], self._cd_am, self._cr_am)
        return np.concatenate([x[:, 3:], a], axis=1)

    def __call__(self, t0: float, x0: np.ndarray, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        """(times (K,), states (K, N, 6)) from t0 to t_end inclusive."""
        n = max(1, int(np.ceil((t_end - t0) / self.step - 1e-9)))
        times = np.minimum(t0 + self.step * np.arange(n + 1), t_end)
        out = np.empty((n + 1, *np.shape(x0)))
        out[0] = x = np.asarray(x0, float)
        for k in range(n):
            out[k + 1] = x = rk4_step(self._f, times[k], x, times[k + 1] - times[k])
        return times, out
