"""The n-sigma ellipsoid of a 3-D Gaussian error: its semi-axes and orientation from the full covariance.

For an error with covariance P, the surface x^T P^-1 x = n^2 is the n-sigma ellipsoid. With
P = V diag(lambda) V^T (symmetric eigen-decomposition, V orthonormal), its principal axes are the
columns of V and its semi-axes n sqrt(lambda). A renderer draws it as a unit sphere scaled by the semi-
axes along its body x, y, z and rotated by V: so V is ordered (largest axis first) and made a proper
rotation (det +1, by flipping the last axis, which leaves the ellipsoid unchanged) and returned as a
quaternion.
"""

from __future__ import annotations

import numpy as np


def ellipsoid(covariance: np.ndarray, n_sigma: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
    """(semi-axes (3,), descending, in the covariance's length unit; rotation body -> frame as a
    quaternion (x, y, z, w)) of the ``n_sigma`` ellipsoid of a 3x3 covariance (made symmetric first;
    negative eigenvalues of a numerically indefinite matrix count as zero)."""
    p = np.asarray(covariance, float)
    if p.shape != (3, 3) or not np.all(np.isfinite(p)):
        raise ValueError(f"ellipsoid: a finite 3x3 covariance is required, got {p!r}")
    eigenvalues, vectors = np.linalg.eigh(0.5 * (p + p.T))
    eigenvalues, vectors = eigenvalues[::-1], vectors[:, ::-1].copy()
    if np.linalg.det(vectors) < 0.0:
        vectors[:, 2] = -vectors[:, 2]
    return n_sigma * np.sqrt(np.clip(eigenvalues, 0.0, None)), quaternion(vectors)


def quaternion(rotation: np.ndarray) -> np.ndarray:
    """The unit quaternion (x, y, z, w), w >= 0, of a proper rotation matrix (Shepperd's method: from the
    largest of the four squared components, so no division by a small number)."""
    m = np.asarray(rotation, float)
    trace = np.trace(m)
    squares = np.array(
        [1.0 + 2.0 * m[0, 0] - trace, 1.0 + 2.0 * m[1, 1] - trace, 1.0 + 2.0 * m[2, 2] - trace, 1.0 + trace]
    )
    k = int(np.argmax(squares))
    q = np.empty(4)
    q[k] = 0.5 * np.sqrt(squares[k])
    f = 0.25 / q[k]
    if k == 3:
        q[:3] = f * np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]])
    else:
        i, j = (k + 1) % 3, (k + 2) % 3
        q[3] = f * (m[j, i] - m[i, j])
        q[i] = f * (m[i, k] + m[k, i])
        q[j] = f * (m[j, k] + m[k, j])
    return q if q[3] >= 0.0 else -q


def rotation(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = np.asarray(q, float)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
