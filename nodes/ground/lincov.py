"""Batch least-squares linear covariance with solve-for and consider parameters (ODEAS-style).

Model. The batch estimates z = (x(t_e), p, b) -- the state at the epoch t_e of the definitive arc, the
solve-for dynamic parameters p (e.g. C_D) and measurement parameters b (e.g. a station's range bias) --
from measurements y_i = h_i(x(t_i)) + G_b,i b + C_i c + eps_i:

    A_i = [H_i Phi(t_i, t_e), H_i Psi_p(t_i, t_e), G_b,i]   (partials w.r.t. z)
    C_i = H_i Psi_c(t_i, t_e) + G_i                     (dynamic + measurement consider parameters)
    M   = A^T W A + Pbar^-1,  W = diag(1 / sigma_weight^2)
    z_hat - z = M^-1 (A^T W (C c + eps) + Pbar^-1 (zbar - z))

so with the *actual* noise R = diag(sigma_noise^2) (which differs from the weights, Table A-3)

    P_noise(t_e) = M^-1 (A^T W R W A + Pbar^-1) M^-1,   S = M^-1 A^T W C.

Mapped to any time t the error of the estimated trajectory (which uses the nominal c = 0) is

    dx(t) = [Phi(t, t_e), Psi_p(t, t_e), 0] dz_hat - Psi_c(t, t_e) c,

hence P_noise(t) = F P_noise(t_e) F^T and the consider part D(t) = F S - Psi_c(t, t_e), column j
times sigma_j being parameter j's signed contribution (what Appendix B differences between
spacecraft). P_total = P_noise + D diag(sigma^2) D^T. Consider parameters are independent (diagonal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nodes.ground.measurements import Measurements


@dataclass(frozen=True)
class Parameter:
    """A consider (or solve-for) parameter: 1-sigma in its own units; ``correlated`` says whether its
    error is common to all spacecraft (Appendix B)."""

    name: str
    sigma: float
    correlated: bool


@dataclass
class Arc:
    """A reference trajectory on a uniform grid with its variational partials from the grid start:
    ``phi[k]`` = dx(t_k)/dx(t_0) (N, 6, 6), ``psi[k]`` = dx(t_k)/dp (N, 6, nd) for ``dyn_names``."""

    t: np.ndarray
    x: np.ndarray
    phi: np.ndarray
    psi: np.ndarray
    dyn_names: list[str]


@dataclass
class BatchSolution:
    arc: Arc
    k_epoch: int
    solve_names: list[str]  # "X", "Y", "Z", "VX", "VY", "VZ", then dynamic and measurement solve-fors
    consider: list[Parameter]
    p_noise_epoch: np.ndarray  # (ns, ns)
    sens: np.ndarray  # S (ns, q)
    info: np.ndarray  # M (ns, ns)
    m: int  # number of measurements

    @property
    def sigmas(self) -> np.ndarray:
        return np.array([c.sigma for c in self.consider])

    def mapping(self, k: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """F = [Phi, Psi_p, 0] (n, 6, ns) and Psi_c (n, 6, q) from the epoch to grid indices k (default
        all); measurement solve-for parameters do not move the state, hence their zero columns."""
        k = np.arange(len(self.arc.t)) if k is None else np.atleast_1d(k)
        inv0 = np.linalg.inv(self.arc.phi[self.k_epoch])
        phi = self.arc.phi[k] @ inv0
        psi = self.arc.psi[k] - phi @ self.arc.psi[self.k_epoch]
        idx = {n: i for i, n in enumerate(self.arc.dyn_names)}
        zero = np.zeros((len(k), 6))
        extra = [psi[:, :, idx[n]] if n in idx else zero for n in self.solve_names[6:]]
        f = np.concatenate([phi, *(e[:, :, None] for e in extra)], axis=2)
        psi_c = np.zeros((len(k), 6, len(self.consider)))
        for j, c in enumerate(self.consider):
            if c.name in idx:
                psi_c[:, :, j] = psi[:, :, idx[c.name]]
        return f, psi_c

    def p_noise(self, k: np.ndarray | None = None) -> np.ndarray:
        """(n, 6, 6) noise (+ a priori) covariance of the estimated state at grid indices k."""
        f, _ = self.mapping(k)
        return f @ self.p_noise_epoch @ np.swapaxes(f, 1, 2)

    def contributions(self, k: np.ndarray | None = None) -> np.ndarray:
        """(n, 6, q) signed 1-sigma error of each consider parameter at grid indices k: D(t) sigma."""
        f, psi_c = self.mapping(k)
        return (f @ self.sens - psi_c) * self.sigmas

    def p_consider(self, k: np.ndarray | None = None) -> np.ndarray:
        d = self.contributions(k)
        return d @ np.swapaxes(d, 1, 2)

    def p_total(self, k: np.ndarray | None = None) -> np.ndarray:
        return self.p_noise(k) + self.p_consider(k)


STATE_NAMES = ["X", "Y", "Z", "VX", "VY", "VZ"]


def batch_lincov(
    arc: Arc,
    meas: Measurements,
    k_epoch: int,
    solve: list[str],
    apriori_sigma: np.ndarray,
    consider: list[Parameter],
) -> BatchSolution:
    """Linear covariance of a batch estimate with epoch at grid index ``k_epoch``.

    ``solve`` lists the solve-for parameters beyond the state: dynamic ones (in ``arc.dyn_names``) or
    measurement ones (columns of ``meas.hc``); ``apriori_sigma`` (6 + len(solve)) is the a priori
    1-sigma of the solve-for vector. Consider parameters are likewise dynamic or measurement ones; a
    measurement parameter no measurement depends on contributes nothing as a consider parameter and
    stays at its a priori as a solve-for one."""
    sol = BatchSolution(arc, k_epoch, STATE_NAMES + list(solve), list(consider), None, None, None, meas.m)
    f, psi_c = sol.mapping(meas.k)
    hx = meas.hx[:, None, :]
    a = (hx @ f)[:, 0, :]
    for j, n in enumerate(solve):
        if n not in arc.dyn_names:
            a[:, 6 + j] = meas.hc.get(n, 0.0)
    c_dyn = (hx @ psi_c)[:, 0, :]
    c_meas = np.zeros((meas.m, len(consider)))
    for j, c in enumerate(consider):
        c_meas[:, j] = meas.hc.get(c.name, 0.0)
    w = 1.0 / meas.sigma_weight**2
    pbar_inv = np.diag(1.0 / np.asarray(apriori_sigma, float) ** 2)
    info = a.T @ (w[:, None] * a) + pbar_inv
    minv = np.linalg.inv(info)
    aw = a.T * w  # (ns, m)
    noise_info = (aw * meas.sigma_noise**2) @ aw.T + pbar_inv
    sol.p_noise_epoch = minv @ noise_info @ minv
    sol.sens = minv @ (aw @ (c_dyn + c_meas))
    sol.info = info
    return sol
