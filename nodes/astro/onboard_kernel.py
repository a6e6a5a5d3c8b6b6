"""The onboard filter's RK4 step of the state and its STM, compiled (numba): the same model as
``OnboardDynamics`` on the force model's Python path (``ForceModel.accel_and_jacobian_one``).

Terms: the gravity field to degree and order (the Chebyshev evaluation of ``nodes.astro.gravity``,
acceleration and gradient), the Sun and Moon point masses (``third_body_terms`` in floats), solar
radiation pressure in full sun. A step whose stages need drag (below the drag ceiling) or may be in
the Earth's shadow is left to the Python path (``step`` returns False): both are a few per cent of an
MMS orbit's steps. The sums run in a fixed order, not numpy's (BLAS) order, so results agree with the
Python path to rounding (~1e-15 relative per step), not bit for bit.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def _gravity(cheb, rows, n_idx, m_idx, radius, x, y, z, out):
    """Earth-fixed acceleration and gradient at (x, y, z) m: out (12,) = [a (3), da/dr rows (9)]."""
    nmax = cheb.shape[1] - 1
    rxy2 = x * x + y * y
    rn = math.sqrt(rxy2 + z * z)
    inv = 1.0 / rn
    wr, wi = z * inv, math.sqrt(rxy2) * inv
    tk = np.empty(nmax + 1)
    rho_pow = np.empty(nmax + 1)
    c_re = np.empty(nmax + 1)
    c_im = np.empty(nmax + 1)
    pr, pi, rho, rp, cr, ci = 1.0, 0.0, radius * inv, radius * inv, 1.0, 0.0
    ur, ui = x * inv, y * inv
    for k in range(nmax + 1):
        tk[k] = pr  # Re((z + i rxy)/r)^k)
        pr, pi = pr * wr - pi * wi, pr * wi + pi * wr
        rho_pow[k] = rp  # rho^(k + 1)
        rp *= rho
        c_re[k], c_im[k] = cr, ci  # ((x + i y)/r)^k
        cr, ci = cr * ur - ci * ui, cr * ui + ci * ur
    for o in range(12):
        out[o] = 0.0
    for j in range(n_idx.shape[0]):
        q = 0.0
        for k in range(nmax + 1):
            q += cheb[j, k] * tk[k]
        s = q * rho_pow[n_idx[j]]
        hr, hi = s * c_re[m_idx[j]], s * c_im[m_idx[j]]
        for o in range(12):
            out[o] += rows[o, 2 * j] * hr + rows[o, 2 * j + 1] * hi


@njit(cache=True)
def _derivs(Y, R, bodies, sun, cr_am, p_d2, a_extra, grav, cheb, rows, n_idx, m_idx, radius, limits, out):
    """d/dt of Y = [x | Phi] (6 x 7) at one stage: False where the step needs the Python path."""
    x, y, z = Y[0, 0], Y[1, 0], Y[2, 0]
    rn2 = x * x + y * y + z * z
    drag_ceiling2, margin, shadow_radius = limits[0], limits[1], limits[2]
    if rn2 < drag_ceiling2:
        return False
    sx, sy, sz = sun[0], sun[1], sun[2]
    if limits[3] > 0.0:  # shadow modelled: leave any stage that may be shadowed to the Python path
        along = x * sun[3] + y * sun[4] + z * sun[5]  # along the Sun direction
        cone = shadow_radius * 1.01 - 0.0053 * along
        if along < margin and rn2 - along * along < cone * cone:
            return False
    # gravity: Earth-fixed r_ef = R r, a = R^T a_ef, G = R^T G_ef R
    xe = R[0, 0] * x + R[0, 1] * y + R[0, 2] * z
    ye = R[1, 0] * x + R[1, 1] * y + R[1, 2] * z
    ze = R[2, 0] * x + R[2, 1] * y + R[2, 2] * z
    _gravity(cheb, rows, n_idx, m_idx, radius, xe, ye, ze, grav)
    a = np.zeros(3)
    G = np.zeros((3, 3))
    for j in range(3):
        for i in range(3):
            a[j] += grav[i] * R[i, j]
    for i in range(3):
        for j in range(3):
            gr = 0.0
            for k in range(3):
                gr += grav[3 + 3 * i + k] * R[k, j]  # (G_ef R)[i, j]
            for l in range(3):
                G[l, j] += R[i, l] * gr
    # Sun and Moon
    for b in range(bodies.shape[0]):
        gm, dx, dy, dz, dd = bodies[b, 0], bodies[b, 1], bodies[b, 2], bodies[b, 3], bodies[b, 4]
        q = (rn2 - 2.0 * (x * dx + y * dy + z * dz)) / dd
        rho2 = dd * (1.0 + q)
        f = q * (3.0 + q * (3.0 + q)) / (1.0 + (1.0 + q) * math.sqrt(1.0 + q))
        w = gm / (rho2 * math.sqrt(rho2))
        a[0] -= w * (x + f * dx)
        a[1] -= w * (y + f * dy)
        a[2] -= w * (z + f * dz)
        px, py, pz, kk = dx - x, dy - y, dz - z, 3.0 * w / rho2
        G[0, 0] += kk * px * px - w
        G[0, 1] += kk * px * py
        G[0, 2] += kk * px * pz
        G[1, 1] += kk * py * py - w
        G[1, 2] += kk * py * pz
        G[2, 2] += kk * pz * pz - w
        G[1, 0] += kk * px * py
        G[2, 0] += kk * px * pz
        G[2, 1] += kk * py * pz
    if cr_am > 0.0:  # solar radiation pressure, full sun
        fx, fy, fz = x - sx, y - sy, z - sz
        d2 = fx * fx + fy * fy + fz * fz
        scale = p_d2 * cr_am / (d2 * math.sqrt(d2))
        a[0] += scale * fx
        a[1] += scale * fy
        a[2] += scale * fz
    for i in range(3):
        for j in range(7):
            out[i, j] = Y[3 + i, j]
            out[3 + i, j] = G[i, 0] * Y[0, j] + G[i, 1] * Y[1, j] + G[i, 2] * Y[2, j]
        out[3 + i, 0] = a[i] + a_extra[i]
    return True


@njit(cache=True)
def step(x6, h, Rs, bodies, suns, cr_am, p_d2, a_extra, cheb, rows, n_idx, m_idx, radius, limits, Y_out):
    """One RK4 step over h from the stage terms at t, t + h/2, t + h (Rs (3, 3, 3), bodies (3, K, 5),
    suns (3, 6): Sun position and unit vector); Y_out (6, 7) = [x6(t + h) | Phi]. False: a stage needs the Python path."""
    Y0 = np.zeros((6, 7))
    for i in range(6):
        Y0[i, 0] = x6[i]
        Y0[i, 1 + i] = 1.0
    grav = np.empty(12)
    k1 = np.empty((6, 7))
    k2 = np.empty((6, 7))
    k3 = np.empty((6, 7))
    k4 = np.empty((6, 7))
    h2 = 0.5 * h
    args = (cr_am, p_d2, a_extra, grav, cheb, rows, n_idx, m_idx, radius, limits)
    if not _derivs(Y0, Rs[0], bodies[0], suns[0], *args, k1):
        return False
    if not _derivs(Y0 + h2 * k1, Rs[1], bodies[1], suns[1], *args, k2):
        return False
    if not _derivs(Y0 + h2 * k2, Rs[1], bodies[1], suns[1], *args, k3):
        return False
    if not _derivs(Y0 + h * k3, Rs[2], bodies[2], suns[2], *args, k4):
        return False
    Y_out[:, :] = Y0 + (h / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    return True
