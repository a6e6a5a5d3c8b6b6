"""The view's model: the 3-sigma ellipsoid against analytic cases, the errors against an orbit known in
closed form, and the scene's independence of how its inputs are batched."""

from __future__ import annotations

import math

import numpy as np
import pytest

from msgs_py.codec import Codec
from msgs_py.records import PSEUDORANGE_DTYPE, Estimate, OrbitState, PseudorangeSet, TruthClock
from msgs_py.view import (
    DELETEALL,
    LINE_LIST,
    SCENE_TOPIC,
    SPHERE,
    decode_scene,
    encode_scene,
    encode_series,
    errors_topic,
    pair_topic,
)
from nodes.astro.constants import C_LIGHT
from nodes.roles.view.ellipsoid import ellipsoid, quaternion, rotation
from nodes.roles.view.model import ViewModel


def _rot(axis: int, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    i, j = [k for k in range(3) if k != axis]
    m = np.eye(3)
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def test_quaternion_of_a_rotation_about_z() -> None:
    q = quaternion(_rot(2, 0.7))
    assert np.allclose(q, [0, 0, math.sin(0.35), math.cos(0.35)], atol=1e-15)


@pytest.mark.parametrize("sigmas", [(30.0, 20.0, 5.0), (1.0, 7.0, 3.0), (2.0, 2.0, 0.0)])
def test_ellipsoid_of_a_rotated_diagonal_covariance(sigmas) -> None:
    r = _rot(2, 0.5) @ _rot(0, -1.1) @ _rot(1, 2.3)
    p = r @ np.diag(np.square(sigmas)) @ r.T
    axes, q = ellipsoid(p, n_sigma=3.0)
    assert np.allclose(axes, 3.0 * np.sort(sigmas)[::-1], rtol=1e-12, atol=1e-7)
    m = rotation(q)
    assert np.allclose(m @ m.T, np.eye(3), atol=1e-14) and np.linalg.det(m) > 0
    # the unit sphere scaled by the semi-axes and rotated by q is P's 3-sigma surface
    assert np.allclose(m @ np.diag(np.square(axes / 3.0)) @ m.T, p, atol=1e-9 * p.max())
    if min(sigmas) > 0:
        u = np.random.default_rng(3).normal(size=(50, 3))
        x = (m @ (axes[:, None] * (u / np.linalg.norm(u, axis=1, keepdims=True)).T)).T
        assert np.allclose(np.einsum("ni,ij,nj->n", x, np.linalg.inv(p), x), 9.0)


def test_ellipsoid_refuses_a_non_finite_covariance() -> None:
    with pytest.raises(ValueError, match="finite 3x3"):
        ellipsoid(np.full((3, 3), np.nan))


# ---- a formation on circular orbits, known in closed form -------------------------------------------
W, RADIUS = 2 * math.pi / 86400.0 * 3, 4.2e7  # rad/s, m
OFFSET = {"mms1": np.array([12.0, -5.0, 3.0]), "mms2": np.array([-4.0, 8.0, 1.0])}  # estimate - truth, m
BIAS_ERR = {"mms1": 2e-9, "mms2": -1e-9}  # s
TAG = 0.0137  # s: estimates tagged off the truth steps, so the errors need interpolation


def _orbit(t: float, phase: float) -> tuple[np.ndarray, np.ndarray]:
    a = W * t + phase
    return RADIUS * np.array([math.cos(a), math.sin(a), 0.1]), RADIUS * W * np.array(
        [-math.sin(a), math.cos(a), 0]
    )


def _bias(t: float) -> tuple[float, float]:
    return 1e-4 + 1e-9 * t + 1e-14 * t * t, 1e-9 + 2e-14 * t


def _events(names, end: float) -> list:
    sv = np.zeros(3, PSEUDORANGE_DTYPE)
    sv["x"], sv["y"], sv["z"] = [2.6e7, 0, 0], [0, 2.6e7, 0], [0, 0, 2.6e7]
    events = []
    for k, n in enumerate(names):
        phase = 1e-3 * k
        for t in np.arange(0.0, end + 1, 10.0):
            r, v = _orbit(t, phase)
            events += [(t, f"/{n}/truth/odom", OrbitState(t, r, v))]
            events += [(t, f"/{n}/truth/clock", TruthClock(t, np.array([*_bias(t), 2e-14])))]
        for t in np.arange(30.0, end, 30.0) + TAG:
            events.append((t, f"/{n}/gps/pseudoranges", PseudorangeSet(t, sv[: 1 + int(t) % 3])))
            state = np.zeros(9)
            state[:3], state[6] = _orbit(t, phase)[0] + OFFSET[n], _bias(t)[0] + BIAS_ERR[n]
            cov = np.diag([25.0, 16.0, 9.0, 1, 1, 1, 1e-18, 1, 1])
            events.append((t, f"/{n}/geons/state", Estimate(t, state, cov, 5, 1)))
    model = ViewModel(names, 60.0, end, lambda t: np.zeros((24, 3)))
    rank = model.topics
    return sorted(events, key=lambda e: (e[0], rank[e[1]]))


def _run(names, events, cuts, end) -> list[tuple[str, bytes]]:
    model, codec = ViewModel(names, 60.0, end, lambda t: np.full((24, 3), 2.6e7)), Codec((1_000_000_000, 0))
    out, start = [], 0
    for cut in [*cuts, len(events)]:
        through = events[cut][0] - 1e-6 if cut < len(events) else math.inf
        out += model.step(events[start:cut], through)
        start = cut
    enc = {SCENE_TOPIC: encode_scene}
    return [(topic, enc.get(topic, encode_series)(codec, rec)) for topic, rec in out], out


def test_errors_scene_and_pairs_of_a_known_formation() -> None:
    names, end = ("mms1", "mms2"), 600.0
    _, out = _run(names, _events(names, end), [], end)
    errors = [r for topic, r in out if topic == errors_topic("mms1")]
    assert len(errors) == 19 and all(math.isclose(r.t % 30, TAG, abs_tol=1e-9) for r in errors)
    for r in errors:
        assert r.values[0] == pytest.approx(np.linalg.norm(OFFSET["mms1"]), abs=1e-6)
        assert r.values[1] == pytest.approx(3 * math.sqrt(50.0))
        assert r.values[2] == pytest.approx(C_LIGHT * BIAS_ERR["mms1"], abs=1e-6)
    pairs = [r for topic, r in out if topic == pair_topic("mms1", "mms2")]
    assert len(pairs) == 19 and pairs[0].frame_id == "mms1-mms2"
    assert pairs[0].values[0] == pytest.approx(np.linalg.norm(OFFSET["mms1"] - OFFSET["mms2"]), abs=1e-6)
    separation = np.linalg.norm(_orbit(pairs[0].t, 0)[0] - _orbit(pairs[0].t, 1e-3)[0])
    assert pairs[0].values[1] == pytest.approx(max(0.01 * separation, 100.0))
    scenes = [r for topic, r in out if topic == SCENE_TOPIC]
    assert [s.t for s in scenes] == [60.0 * k for k in range(11)]
    markers = decode_scene(encode_scene(Codec((0, 0)), scenes[5]))
    assert markers[0]["action"] == DELETEALL
    sigma = next(m for m in markers if m["ns"] == "mms1/3sigma")
    assert sigma["type"] == SPHERE
    assert (sigma["scale.x"], sigma["scale.y"], sigma["scale.z"]) == pytest.approx((0.03, 0.024, 0.018))
    est = _orbit(270 + TAG, 0)[0] + OFFSET["mms1"]  # the latest estimate at 300 s
    assert sigma["pose.position.x"] == pytest.approx(est[0] * 1e-3, abs=1e-9)
    lines = next(m for m in markers if m["ns"] == "mms1/tracked")
    assert lines["type"] == LINE_LIST and len(lines["points"]) == 2 * (1 + 270 % 3)


def test_outputs_do_not_depend_on_batching() -> None:
    names, end = ("mms1", "mms2"), 900.0
    events = _events(names, end)
    whole, _ = _run(names, events, [], end)
    rng = np.random.default_rng(5)
    for _ in range(3):
        cuts = sorted(rng.choice(np.arange(1, len(events)), 25, replace=False).tolist())
        assert _run(names, events, cuts, end)[0] == whole
