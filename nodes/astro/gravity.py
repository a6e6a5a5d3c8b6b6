"""Spherical-harmonic gravity field: potential, acceleration and its gradient, in the Earth-fixed frame.

Method. With rho = R/r, u = z/r and c = (x + i y)/r, the (unnormalized) exterior solid harmonics of
Cunningham's formulation are

    H_nm = V_nm + i W_nm = rho^(n+1) c^m Q_nm(u),   Q_nm = d^m P_n / du^m,

and the potential is U = (GM/R) sum Re[N_nm (C_nm - i S_nm) H_nm], N_nm the full-normalization factor.
Their Cartesian derivatives are again solid harmonics one degree up (Cunningham 1970; Montenbruck & Gill,
*Satellite Orbits*, sec. 3.2.5):

    (d/dx + i d/dy) H_nm = -H_(n+1,m+1) / R
    (d/dx - i d/dy) H_nm = (n-m+2)(n-m+1) H_(n+1,m-1) / R      (m >= 1; for m = 0 the conjugate of the first)
    d/dz H_nm          = -(n-m+1) H_(n+1,m) / R

so the acceleration and the gradient da/dr are fixed linear functionals of the H_nm up to degree n+1 and
n+2. They are precomputed once per field (``_Plan``); an evaluation computes the needed H_nm and applies
one complex matrix product. This vectorises over any number of positions.

The H_nm themselves come from one of two evaluators giving the same numbers:
- degree + 2 <= ``POLYNOMIAL_MAX_DEGREE``: each Q_nm is a polynomial of degree n - m, evaluated in the
  Chebyshev basis T_k(u) = Re[((z + i sqrt(x^2 + y^2))/r)^k] (coefficients fitted once, exactly, at
  Chebyshev nodes). No per-degree Python loop: a 21x21 acceleration costs ~9 us at one position, ~5 us
  per position in batches (tests/benchmarks/bench_gravity.py). Rounding error is ~1e-11 of a normalized
  Legendre function at degree 23, i.e. ~1e-19 of the central acceleration; a 30x30 gradient (degree 32)
  agrees with the recursion to ~1e-11 of the harmonic part (tests/astro/test_gravity.py);
- otherwise the standard forward column recursion in n (stable; checked to degree 70 against the
  textbook evaluation with the full JGM-2 file). Degree is capped at ``RECURSION_MAX_DEGREE`` because the
  normalization factors sqrt((n-m)!/(n+m)!) underflow in double beyond n + m ~ 170.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

POLYNOMIAL_MAX_DEGREE = 32
RECURSION_MAX_DEGREE = 80
# Shipped fields (degree and order 30 of the 70x70 files): name -> package file. JGM-2 is the model of
# both seeds; JGM-3 is its published successor, whose difference from JGM-2 the ground OD analysis
# uses as a gravity-field error.
FIELDS = {"jgm2": "data/jgm2_30.txt", "jgm3": "data/jgm3_30.txt"}
SHIPPED_DEGREE = 30
DEFAULT_MODEL = "jgm2"
SMALL_BATCH = 4  # up to this many positions, the scalar path per position beats the batch path
_SYMMETRIC = np.array([3, 4, 5, 4, 6, 7, 5, 7, 8])  # outputs a_x a_y a_z, then xx xy xz yy yz zz -> 3x3
_ROWS = np.concatenate([[0, 1, 2], _SYMMETRIC])  # the same outputs as the 4 x 3 stack [a; da/dr]


@dataclass(frozen=True)
class GravityCoefficients:
    """Fully normalized coefficients C[n, m], S[n, m] (n, m <= degree), GM (m^3/s^2), radius (m)."""

    mu: float
    radius: float
    c: np.ndarray
    s: np.ndarray

    @property
    def degree(self) -> int:
        return self.c.shape[0] - 1


def load_coefficients(
    path: str | Path | None = None, degree: int = 21, model: str = DEFAULT_MODEL
) -> GravityCoefficients:
    """Read a field up to ``degree``: a file in navloop's text format (``data/jgm2_30.txt``) or GMAT's
    ``.cof`` format, or without ``path`` the shipped field called ``model`` (a key of ``FIELDS``).

    C00 = 1 is set here (the files list n >= 2). Raises ValueError if the file lacks the degree.
    """
    if path is None:
        if model not in FIELDS:
            raise ValueError(f"gravity model {model!r}: expected one of {', '.join(FIELDS)}")
        name = FIELDS[model]
        text = resources.files("nodes.astro").joinpath(name).read_text()
    else:
        text, name = Path(path).read_text(), str(path)
    mu = radius = None
    terms = []
    for line in text.splitlines():
        if line.startswith("POTFIELD"):  # GMAT: POTFIELD nmax mmax flag GM radius scale
            mu, radius = float(line.split()[4]), float(line.split()[5])
        elif line.startswith("RECOEF"):  # GMAT fixed width; the two numbers may touch
            terms.append((int(line[6:11]), int(line[11:14]), float(line[17:38]), float(line[38:59] or 0.0)))
        elif line.startswith(("# mu_m3ps2", "# radius_m")):
            key, value = line.split()[1:3]
            mu, radius = (float(value), radius) if key == "mu_m3ps2" else (mu, float(value))
        elif line[:1].isdigit():
            n, m, cnm, snm = line.split()
            terms.append((int(n), int(m), float(cnm), float(snm)))
    c = np.zeros((degree + 1, degree + 1))
    s = np.zeros((degree + 1, degree + 1))
    c[0, 0] = 1.0
    top = max((n for n, *_ in terms), default=0)
    for n, m, cnm, snm in terms:
        if n <= degree:
            c[n, m], s[n, m] = cnm, snm
    if mu is None or radius is None:
        raise ValueError(f"gravity file {name}: no GM / radius header")
    if top < degree:
        raise ValueError(f"gravity file {name}: degree {degree} requested, file stops at {top}")
    return GravityCoefficients(mu, radius, c, s)


def normalization(n: int, m: int) -> float:
    """N_nm with C_unnormalized = N_nm C_normalized: sqrt((2 - d_m0)(2n + 1)(n - m)!/(n + m)!)."""
    return math.sqrt((2 - (m == 0)) * (2 * n + 1) * math.factorial(n - m) / math.factorial(n + m))


def _derivative_operators(nmax: int, radius: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Real matrices Dx, Dy, Dz with d/dq h = Dq @ h, h = [Re H_nm..., Im H_nm...] over n, m <= nmax."""
    index = {(n, m): k for k, (n, m) in enumerate((n, m) for n in range(nmax + 1) for m in range(n + 1))}
    size = len(index)
    plus, minus, dz = (np.zeros((2 * size, 2 * size)) for _ in range(3))
    for (n, m), k in index.items():
        if n == nmax:
            continue
        re, im = (k, k + size), (index[n + 1, m + 1], index[n + 1, m + 1] + size)
        plus[re, im] = -1.0 / radius
        if m >= 1:
            j = index[n + 1, m - 1]
            minus[(k, k + size), (j, j + size)] = (n - m + 2) * (n - m + 1) / radius
        else:  # conj(-H_(n+1,1)) / R
            j = index[n + 1, 1]
            minus[k, j], minus[k + size, j + size] = -1.0 / radius, 1.0 / radius
        j = index[n + 1, m]
        dz[(k, k + size), (j, j + size)] = -(n - m + 1) / radius
    dx = 0.5 * (plus + minus)
    half = 0.5 * (plus - minus)  # = i d/dy
    dy = np.vstack([half[size:], -half[:size]])  # divide by i: (re, im) -> (im, -re)
    return dx, dy, dz


@dataclass
class _Plan:
    """Which H_nm one evaluation needs, and the complex weights turning them into the outputs."""

    n: np.ndarray  # (k,) degree of each needed H
    m: np.ndarray  # (k,) order
    nmax: int
    mmax: int
    weights_t: np.ndarray  # (outputs, k) complex: out = Re(weights_t @ H)
    chebyshev: np.ndarray | None  # (k, nmax + 1) Chebyshev coefficients of Q_nm, or None: use recursion

    powers_t: np.ndarray = field(init=False)  # exponents of T_k, rho^(n+1), c^m
    powers_n: np.ndarray = field(init=False)
    powers_m: np.ndarray = field(init=False)
    # (outputs, 2k) real: [Re w, -Im w] interleaved, so out = weights_ri @ H.view(float) (one real product)
    weights_ri: np.ndarray = field(init=False)
    rows_ri: np.ndarray | None = field(init=False)  # weights_ri rows giving [a; da/dr] (12,) (gradient plans)

    def __post_init__(self) -> None:
        w = self.weights_t
        self.weights_ri = np.ascontiguousarray(np.stack([w.real, -w.imag], axis=-1).reshape(w.shape[0], -1))
        self.rows_ri = np.ascontiguousarray(self.weights_ri[_ROWS]) if len(w) == 9 else None
        self.powers_t = np.arange(self.nmax + 1)
        self.powers_n = np.arange(1, self.nmax + 2)
        self.powers_m = np.arange(self.mmax + 1)


def _make_plan(coef: GravityCoefficients, order: int, derivatives: int) -> _Plan:
    degree = coef.degree
    nmax = degree + derivatives
    pairs = [(n, m) for n in range(nmax + 1) for m in range(n + 1)]
    size = len(pairs)
    value = np.zeros(2 * size)  # U = (GM/R) value @ h
    for k, (n, m) in enumerate(pairs):
        if n <= degree and m <= order:
            value[k], value[k + size] = normalization(n, m) * coef.c[n, m], normalization(n, m) * coef.s[n, m]
    rows = [value]
    if derivatives:
        d = _derivative_operators(nmax, coef.radius)
        first = [value @ dq for dq in d]
        rows = first
        if derivatives == 2:
            rows = first + [first[i] @ d[j] for i in range(3) for j in range(i, 3)]  # xx xy xz yy yz zz
    functionals = coef.mu / coef.radius * np.array(rows)  # (outputs, 2 size)
    weights = (functionals[:, :size] - 1j * functionals[:, size:]).T
    used = np.flatnonzero(np.any(weights != 0.0, axis=1))
    n_idx = np.array([pairs[k][0] for k in used])
    m_idx = np.array([pairs[k][1] for k in used])
    cheb = _chebyshev_coefficients(n_idx, m_idx, nmax) if nmax <= POLYNOMIAL_MAX_DEGREE else None
    return _Plan(n_idx, m_idx, nmax, int(m_idx.max()), np.ascontiguousarray(weights[used].T), cheb)


def _recursion(rho: np.ndarray, u: np.ndarray, c: np.ndarray, nmax: int, mmax: int) -> np.ndarray:
    """H_nm (npos, nmax+1, mmax+1) by the forward column recursion (Cunningham, unnormalized)."""
    npos = rho.shape[0]
    h = np.zeros((npos, nmax + 1, mmax + 1), dtype=complex)
    m = np.arange(mmax + 1)
    factors = np.where(m == 0, 1.0, 2 * m - 1)[None, :] * np.where(m == 0, 1.0, rho[:, None] * c[:, None])
    h[:, m, m] = rho[:, None] * np.cumprod(factors, axis=1)  # H_mm = (2m-1) rho c H_(m-1,m-1), H_00 = rho
    for n in range(1, nmax + 1):
        k = m[: min(n, mmax + 1)]  # orders below the diagonal at this degree
        a = (2 * n - 1) / (n - k)
        b = (n + k - 1) / (n - k)
        prev2 = h[:, n - 2, k] if n >= 2 else 0.0
        h[:, n, k] = (a * (u * rho)[:, None] * h[:, n - 1, k]) - b * (rho * rho)[:, None] * prev2
    return h


def _cumulative_powers(base: np.ndarray, top: int) -> np.ndarray:
    """base^k for k = 0..top, (npos, top + 1), by repeated multiplication (exact to ~k ulp)."""
    out = np.empty((len(base), top + 1), dtype=base.dtype)
    out[:, 0] = 1.0
    out[:, 1:] = base[:, None]
    return np.cumprod(out, axis=1)


def _chebyshev_coefficients(n: np.ndarray, m: np.ndarray, nmax: int) -> np.ndarray:
    """Chebyshev coefficients of Q_nm(u) = d^m P_n/du^m, by exact interpolation at nmax+1 Chebyshev nodes."""
    nodes = np.cos(np.pi * (np.arange(nmax + 1) + 0.5) / (nmax + 1))
    sin = np.sqrt(1.0 - nodes**2)
    h = _recursion(np.ones_like(nodes), nodes, sin.astype(complex), nmax, int(m.max()))
    q = h[:, n, m].real / sin[:, None] ** m[None, :]  # strip (1-u^2)^(m/2)
    vander = np.polynomial.chebyshev.chebvander(nodes, nmax)
    return np.ascontiguousarray(np.linalg.solve(vander, q).T)


class GravityField:
    """Spherical-harmonic field truncated at ``degree`` x ``order``, positions and results Earth-fixed (SI).

    ``path``: a coefficient file (navloop text or GMAT .cof); default the shipped field ``model``
    (``FIELDS``: JGM-2 or JGM-3, degree <= 30). Degree 0 is the point mass. ``accel`` and
    ``potential`` include the central term.
    """

    def __init__(
        self,
        degree: int,
        order: int,
        path: str | Path | None = None,
        coefficients: GravityCoefficients | None = None,
        model: str = DEFAULT_MODEL,
    ) -> None:
        if not (isinstance(degree, int) and 0 <= degree <= RECURSION_MAX_DEGREE):
            raise ValueError(f"gravity degree {degree!r}: expected an integer in 0..{RECURSION_MAX_DEGREE}")
        if not (isinstance(order, int) and 0 <= order <= degree):
            raise ValueError(f"gravity order {order!r}: expected an integer in 0..degree ({degree})")
        coef = coefficients or load_coefficients(path, degree, model)
        if coef.degree < degree:
            raise ValueError(f"gravity degree {degree}: the coefficients stop at {coef.degree}")
        self.degree, self.order = degree, order
        self.mu, self.radius = coef.mu, coef.radius
        keep = slice(0, degree + 1)
        self.coefficients = GravityCoefficients(coef.mu, coef.radius, coef.c[keep, keep], coef.s[keep, keep])
        self._plans: dict[int, _Plan] = {}

    @classmethod
    def from_coefficients(cls, mu: float, radius: float, c: np.ndarray, s: np.ndarray) -> GravityField:
        """A field from normalized coefficient arrays (square, (degree+1)^2), full order."""
        c, s = np.array(c, float), np.array(s, float)
        degree = c.shape[0] - 1
        return cls(degree, degree, coefficients=GravityCoefficients(float(mu), float(radius), c, s))

    def _plan(self, derivatives: int) -> _Plan:
        plan = self._plans.get(derivatives)
        if plan is None:
            plan = self._plans[derivatives] = _make_plan(self.coefficients, self.order, derivatives)
        return plan

    def _evaluate(self, r: np.ndarray, derivatives: int) -> np.ndarray:
        plan = self._plan(derivatives)
        r = np.asarray(r, dtype=float)
        if r.shape == (3,) and plan.chebyshev is not None:
            return plan.weights_ri @ self._harmonics_one(plan, r).view(float)
        if r.shape[-1:] != (3,):
            raise ValueError(f"gravity: positions of shape {r.shape}: expected (3,) or (..., 3)")
        pos = r.reshape(-1, 3)
        if len(pos) <= SMALL_BATCH and plan.chebyshev is not None:  # cheaper one by one (fixed costs)
            out = np.array([plan.weights_ri @ self._harmonics_one(plan, p).view(float) for p in pos])
        else:
            out = (self._harmonics_many(plan, pos) @ plan.weights_t.T).real
        return out.reshape(*r.shape[:-1], out.shape[-1])

    def _harmonics_one(self, plan: _Plan, r: np.ndarray) -> np.ndarray:
        """The needed H_nm at one position (a Python-scalar fast path of ``_harmonics_many``)."""
        x, y, z = r.tolist()
        rxy2 = x * x + y * y
        rn = math.sqrt(rxy2 + z * z)
        if not 0.0 < rn < math.inf:
            raise ValueError(f"gravity: position {r!r} m is at the centre or not finite")
        inv = 1.0 / rn
        tk = (complex(z * inv, math.sqrt(rxy2) * inv) ** plan.powers_t).real
        rho_pow = (self.radius * inv) ** plan.powers_n
        c_pow = complex(x * inv, y * inv) ** plan.powers_m
        return np.dot(plan.chebyshev, tk) * rho_pow[plan.n] * c_pow[plan.m]

    def _harmonics_many(self, plan: _Plan, pos: np.ndarray) -> np.ndarray:
        """The needed H_nm at positions (npos, 3) -> (npos, k)."""
        x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
        rxy2 = x * x + y * y
        rn = np.sqrt(rxy2 + z * z)
        if not np.all((rn > 0.0) & np.isfinite(rn)):
            raise ValueError(f"gravity: position {pos[np.argmin(rn)]!r} m is at the centre or not finite")
        inv = 1.0 / rn
        rho, c = self.radius * inv, (x + 1j * y) * inv
        if plan.chebyshev is None:
            return _recursion(rho, z * inv, c, plan.nmax, plan.mmax)[:, plan.n, plan.m]
        tk = _cumulative_powers((z + 1j * np.sqrt(rxy2)) * inv, plan.nmax).real
        rho_pow = rho[:, None] * _cumulative_powers(rho, plan.nmax)  # rho^(n+1)
        c_pow = _cumulative_powers(c, plan.mmax)
        return (tk @ plan.chebyshev.T) * rho_pow[:, plan.n] * c_pow[:, plan.m]

    def potential(self, r_ecef: np.ndarray) -> np.ndarray:
        """U (m^2/s^2, a = grad U; GM/r for the point mass) at (3,) or (..., 3) positions."""
        return self._evaluate(r_ecef, 0)[..., 0]

    def accel(self, r_ecef: np.ndarray) -> np.ndarray:
        """Acceleration (m/s^2, Earth-fixed) at (3,) or (..., 3) Earth-fixed positions (m)."""
        return self._evaluate(r_ecef, 1)

    def accel_and_gradient_rows(self, r_ecef: np.ndarray) -> np.ndarray:
        """One Earth-fixed position (3,), m: ``accel_and_gradient``'s numbers stacked as (4, 3) rows
        [a, da/dr] (one array: one product rotates both; the force model's single-state path)."""
        plan = self._plan(2)
        if plan.chebyshev is None or np.shape(r_ecef) != (3,):
            return np.vstack(self.accel_and_gradient(r_ecef))
        return (plan.rows_ri @ self._harmonics_one(plan, r_ecef).view(float)).reshape(4, 3)

    def accel_and_gradient(self, r_ecef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(acceleration (..., 3), its gradient da/dr (..., 3, 3), symmetric), Earth-fixed."""
        out = self._evaluate(r_ecef, 2)
        if out.ndim == 1:  # one position: the cheaper spelling
            return out[:3], out[_SYMMETRIC].reshape(3, 3)
        return out[..., :3], out[..., _SYMMETRIC].reshape(*out.shape[:-1], 3, 3)
