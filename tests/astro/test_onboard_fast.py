"""The onboard dynamics' single-state fast path gives today's numbers.

Reference figures below were produced by the code before the single-state fast path (commit b26a857,
the (N, 3)-vectorised ``ForceModel`` with N = 1) with this file's ``_dynamics()`` set-up:
``OnboardDynamics.propagate(0, X0, 21600)`` (720 RK4 steps of 30 s from the oracle L3 state: the arc
crosses the first perigee with drag on and an umbra) and one ``rk4_step(100, X0, 30, A_EXTRA)``.
Agreement is required to 1e-12 relative (floating-point rounding only: the fast path sums the same
terms in another order).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from nodes.astro import srp
from nodes.astro.forces import ForceModel, ForceModelConfig, onboard_default, truth_default
from nodes.astro.propagators import OnboardDynamics
from nodes.astro.spacecraft import SpacecraftProperties
from nodes.astro.time import Epoch

_L3 = json.loads((Path(__file__).parent / "oracle_states.json").read_text())["cases"]["L3"]
EPOCH = Epoch.from_iso(_L3["epoch"]["TT"], "TT")
X0 = np.array(_L3["initial_state_eme2000"]["pos_m"] + _L3["initial_state_eme2000"]["vel_mps"])
A_EXTRA = np.array([1e-6, -2e-6, 3e-6])

# 6-hour propagation: final state (m, m/s) and Phi(21600, 0)
XF = [50145392.78909726, -48215647.490936846, -29858487.9287523, 2188.460468488964, -760.8775949542702, -599.7154784643443]  # fmt: skip
PHI = [
    [5.529938012231998, 5.899993332337706, 1.7669189056874832, 10926.394421077257, -2994.593951902206, -2252.4538743580742],
    [42.23290033562473, -8.155539735374829, -3.583711088185235, 30842.5031536294, 48587.444011079555, 20784.92180845063],
    [20.80005924539154, -0.20493473711221732, -10.844233923382422, 15469.132212914927, 23905.973379511513, 14557.010476053936],
    [-0.0006924757578985523, 0.00036209232093174846, 0.00022515996314884662, -0.2195019149591235, -1.0228958584705847, -0.5143611162700598],
    [0.0024259758090284596, -0.0005430969963097773, -0.0003461033757174247, 1.6795147238343258, 2.916808001195254, 1.3675472937139803],
    [0.0013054604437563319, -0.0001540411684778464, -0.0005145386600618497, 0.9006848155147835, 1.6165934339978687, 0.7728816970425378],
]  # fmt: skip
# one step from t = 100 s with A_EXTRA
X1 = [-7218859.68985555, 1924500.7553251334, 1674247.759122963, -3394.0030351284463, -8427.728304311264, -4099.760976076196]  # fmt: skip
P1 = [
    [1.0006480941929128, -0.00030682331403855873, -0.00025845910656632255, 30.006530706769347, -0.003013832076628211, -0.002560604483375639],
    [-0.00030681915798111317, 0.9996895549192087, 7.568225408728448e-05, -0.003013832047883102, 29.996859076905587, 0.0007325736570040781],
    [-0.00025845692094396075, 7.568263823498216e-05, 0.9996625114829308, -0.002560604467522366, 0.0007325736594013168, 29.9966102161163],
    [4.353902406202622e-05, -2.0088142147812704e-05, -1.7068080870160008e-05, 1.0006578823936556, -0.0002957765187326103, -0.00025354699622482047],
    [-2.008758880774905e-05, -2.0926532251775215e-05, 4.88705680199992e-06, -0.00029577237181902113, 0.9996825842259515, 7.092008649363878e-05],
    [-1.7067789869845343e-05, 4.887107950109897e-06, -2.2591096731550844e-05, -0.00025354481525959434, 7.092046980694276e-05, 0.9996596936977213],
]  # fmt: skip
RTOL = 1e-12


def _dynamics() -> OnboardDynamics:
    # the onboard model the references were produced with: its Sun and Moon then came from the
    # low-precision series (today's default is the DE421 fit, nodes/astro/ephemeris.py)
    config = onboard_default().with_(ephemeris="analytic")
    return OnboardDynamics(config, SpacecraftProperties(srp_area_m2=2.02), EPOCH)


def _assert_close(got: np.ndarray, ref: list) -> None:
    """Element-wise within RTOL of each column's largest reference element (a Phi column mixes scales)."""
    ref = np.asarray(ref)
    scale = np.abs(ref).max(axis=0) if ref.ndim == 2 else np.abs(ref).reshape(2, 3).max(axis=1).repeat(3)
    assert np.all(np.abs(got - ref) <= RTOL * scale), np.max(np.abs(got - ref) / scale)


def test_six_hour_propagation_matches_reference():
    _, xs, phi = _dynamics().propagate(0.0, X0, 21600.0)
    _assert_close(xs[-1], XF)
    _assert_close(phi, PHI)


def test_step_with_extra_acceleration_matches_reference():
    x1, p1 = _dynamics().rk4_step(100.0, X0, 30.0, A_EXTRA)
    _assert_close(x1, X1)
    _assert_close(p1, P1)


def _states_along_orbit() -> np.ndarray:
    """States over one 6-h onboard arc (drag near perigee, an umbra) plus one placed in the penumbra."""
    _, xs, _ = _dynamics().propagate(0.0, X0, 21600.0, step=300.0)
    sun = ForceModel(onboard_default(), EPOCH).sun_moon(10800.0)[:3]
    s_hat = sun / np.linalg.norm(sun)
    perp = np.cross(s_hat, [0.0, 0.0, 1.0])
    perp /= np.linalg.norm(perp)
    # 5e7 m behind the Earth, just outside the umbra's edge: nu ~ 0.5 (checked below)
    xs[len(xs) // 2] = np.concatenate([-5e7 * s_hat + 6.38e6 * perp, [0.0, 1500.0, 0.0]])
    assert 0.05 < srp.shadow_fraction(xs[len(xs) // 2, :3], sun) < 0.95
    return xs


@pytest.mark.parametrize(
    "config",
    [onboard_default(), truth_default(), ForceModelConfig(0, 0, ("moon",), "analytic", None, True, False)],
    ids=["onboard", "truth", "point-mass"],
)
def test_single_state_path_matches_batched_path(config):
    """N = 1 (the scalar fast path) against the same states evaluated as one (N, 3) batch."""
    fm = ForceModel(config, EPOCH)
    xs = _states_along_orbit()
    times = np.linspace(0.0, 21600.0, len(xs))
    batch = ForceModel(config, EPOCH)
    for t, x in zip(times, xs, strict=True):
        pair_r, pair_v = np.array([x[:3], x[:3]]), np.array([x[3:], x[3:]])
        a2, G2, D2 = batch.accel_and_jacobian(t, pair_r, pair_v, 1e-3, 2e-3)
        a1, G1, D1 = fm.accel_and_jacobian(t, x[None, :3], x[None, 3:], 1e-3, 2e-3)
        assert a1.shape == (1, 3) and G1.shape == D1.shape == (1, 3, 3)
        np.testing.assert_allclose(a1[0], a2[0], rtol=0, atol=RTOL * np.abs(a2[0]).max())
        np.testing.assert_allclose(G1[0], G2[0], rtol=0, atol=RTOL * np.abs(G2[0]).max())
        np.testing.assert_allclose(D1[0], D2[0], rtol=0, atol=RTOL * max(np.abs(D2[0]).max(), 1e-30))
        acc = fm.accel(t, x[None, :3], x[None, 3:], 1e-3, 2e-3)
        np.testing.assert_allclose(acc[0], a2[0], rtol=0, atol=RTOL * np.abs(a2[0]).max())
