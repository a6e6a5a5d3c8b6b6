"""State transition and parameter-sensitivity matrices along a reference trajectory.

The state transition matrix comes from the propagator's own variational step (``step``); the
sensitivity to constant dynamic parameters p obeys dPsi/dt = A(t) Psi + B(t), B = [0; da/dp], whose
solution over one step h is Psi_{k+1} = Phi_step Psi_k + int Phi(t_{k+1}, tau) B(tau) dtau. The integral
is taken by the trapezoid rule, (h/2)(Phi_step B_k + B_{k+1}), second-order accurate: with the 10-s
data-interval grid the relative error is ~(h / (r/v))^2 / 12 < 1e-4 even at a 185-km perigee.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from nodes.ground.lincov import Arc

StepFn = Callable[[float, np.ndarray, float], tuple[np.ndarray, np.ndarray]]
RatesFn = Callable[[np.ndarray, np.ndarray], np.ndarray]


def propagate_arc(
    step: StepFn, accel_partials: RatesFn, t: np.ndarray, x0: np.ndarray, dyn_names: list[str]
) -> Arc:
    """Reference states, STMs and parameter sensitivities on the uniform grid ``t`` (s).

    ``step(t, x, h) -> (x_next, phi_step)`` advances one step; ``accel_partials(t, x) -> (N, 3, nd)``
    is da/dp for the parameters ``dyn_names`` at all grid times t (N,) and states x (N, 6) at once
    (nd may be 0)."""
    n, nd = len(t), len(dyn_names)
    x = np.empty((n, 6))
    phi = np.empty((n, 6, 6))
    steps = np.empty((n - 1, 6, 6))
    x[0], phi[0] = x0, np.eye(6)
    for k in range(n - 1):
        x[k + 1], steps[k] = step(t[k], x[k], t[k + 1] - t[k])
        phi[k + 1] = steps[k] @ phi[k]
    psi = np.zeros((n, 6, nd))
    if nd:
        b = np.zeros((n, 6, nd))
        b[:, 3:] = accel_partials(t, x)
        half = 0.5 * np.diff(t)
        for k in range(n - 1):
            psi[k + 1] = steps[k] @ (psi[k] + half[k] * b[k]) + half[k] * b[k + 1]
    return Arc(t, x, phi, psi, list(dyn_names))


def interpolate_arc(arc: Arc, t: np.ndarray, points: int = 6) -> Arc:
    """The arc resampled at times ``t`` (inside the grid) by ``points``-point Lagrange interpolation.

    The propagation grid can then be coarser than the 10-s data interval: with 60-s nodes and 6 points
    the interpolation error is ~(h / (r/v))^6 ~ 1e-7 relative even at a 185-km perigee, below the
    RK4 error, and the STM and sensitivities come out as smooth as the states."""
    h = arc.t[1] - arc.t[0]
    x = (np.asarray(t, float) - arc.t[0]) / h
    half = points // 2
    i0 = np.clip(np.floor(x).astype(int) - half + 1, 0, len(arc.t) - points)
    p = x - i0  # position of t among nodes i0 .. i0 + points - 1
    nodes = np.arange(points)
    w = np.ones((len(t), points))
    for j in range(points):
        for m in range(points):
            if m != j:
                w[:, j] *= (p - m) / (j - m)
    idx = i0[:, None] + nodes

    def interp(a: np.ndarray) -> np.ndarray:
        return np.einsum("np,np...->n...", w, a[idx])

    return Arc(np.asarray(t, float), interp(arc.x), interp(arc.phi), interp(arc.psi), list(arc.dyn_names))
