"""The compiled onboard RK4 step (nodes.astro.onboard_kernel) against the force model's Python path."""

from __future__ import annotations

import numpy as np
import pytest

from nodes.astro.constants import EARTH_SHADOW_RADIUS
from nodes.astro.forces import onboard_default
from nodes.astro.propagators import OnboardDynamics
from nodes.astro.spacecraft import SpacecraftProperties
from nodes.astro.time import Epoch

EPOCH = Epoch.from_iso("2017-05-15T00:00:00", "UTC")
A_EXTRA = np.array([1e-4, -2e-4, 3e-5])


def _python_step(dyn: OnboardDynamics, t, x, h, a_extra):
    kernel, dyn._kernel = dyn._kernel, None
    try:
        return dyn.rk4_step(t, x, h, a_extra)
    finally:
        dyn._kernel = kernel


@pytest.mark.parametrize("config", [onboard_default(), onboard_default().with_(drag=None, srp=False)])
def test_kernel_step_equals_the_python_path_to_rounding(config) -> None:
    dyn = OnboardDynamics(config, SpacecraftProperties(srp_area_m2=2.02), EPOCH)
    rng = np.random.default_rng(11)
    done = 0
    for k in range(60):
        r = rng.normal(size=3)
        r *= rng.uniform(1.0e7, 1.6e8) / np.linalg.norm(r)  # 1.6 to 25 Earth radii
        x = np.concatenate([r, rng.normal(size=3) * 2000.0])
        t, a_extra = float(rng.uniform(0.0, 5.0e5)), A_EXTRA if k % 2 else None
        Y = dyn._kernel(t, x, 30.0, a_extra)
        if Y is None:  # a possibly shadowed stage
            continue
        x_ref, phi_ref = _python_step(dyn, t, x, 30.0, a_extra)
        assert np.abs(Y[:, 0] - x_ref).max() <= 1e-14 * np.abs(x_ref[:3]).max()
        assert np.abs(Y[:, 1:] - phi_ref).max() <= 1e-13 * np.abs(phi_ref).max()
        assert np.abs(Y[:, 1:] - np.eye(6)).max() > 1e-6  # the STM moved: the check is not vacuous
        done += 1
    assert done > 50


def test_drag_and_shadow_stages_are_left_to_the_python_path() -> None:
    dyn = OnboardDynamics(onboard_default(), SpacecraftProperties(), EPOCH)
    low = np.array([7.0e6, 0.0, 0.0, 0.0, 7.5e3, 0.0])  # 630 km altitude: drag on
    assert dyn._kernel(0.0, low, 30.0, None) is None
    sun = dyn.force_model.sun_moon(0.0)[:3]
    behind = -sun / np.linalg.norm(sun) * 3.0 * EARTH_SHADOW_RADIUS  # in the umbra, above the drag ceiling
    x = np.concatenate([behind, [0.0, 0.0, 3.0e3]])
    assert dyn._kernel(0.0, x, 30.0, None) is None
    x_next, phi = dyn.rk4_step(0.0, x, 30.0)  # still stepped, by the Python path
    assert np.all(np.isfinite(x_next)) and np.all(np.isfinite(phi))
