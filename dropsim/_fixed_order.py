"""Small linear algebra and elementwise functions whose operations run in a fixed order.

A drop, and the set-up a campaign computes for it (trims, MPC gains, gust filters, the
IDVD's basis), must give the same bits whatever numpy's and OpenBLAS's dispatch chooses:
OpenBLAS picks its dot-product, matrix and LAPACK kernels by the CPU (they sum in different
orders and use fused multiply-adds), and numpy sends some float64 functions on arrays (sin,
cos, exp, power, arctan2) to AVX-512 code where the CPU has it. So these paths never call
``@``, ``np.dot``, ``np.linalg`` or ``scipy.linalg``, nor those numpy functions on arrays:
they use the plain Python loops below (each product and sum in the order written, one
rounding each, no fused multiply-add) and the C library's scalar functions through
:mod:`math`, as the compiled kernels do (docs/reference/reproducible-environment.md).

The matrices are small (at most the MPC's horizon, a few tens), so Python loops cost
microseconds to a millisecond, once per vehicle; the per-step paths have their own compiled
loops (``dropsim.gnc.mpc``, ``dropsim.gnc.idvd``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
Rows = list[list[float]]


def _rows(a: ArrayLike) -> Rows:
    m = np.asarray(a, dtype=np.float64)
    if m.ndim != 2:
        raise ValueError(f"expected a 2-D array, got shape {m.shape}")
    rows: Rows = m.tolist()
    return rows


def dot(x: Sequence[float], y: Sequence[float]) -> float:
    """``sum_i x[i] y[i]``, added from i = 0 up, from 0.0."""
    s = 0.0
    for a, b in zip(x, y, strict=True):
        s += a * b
    return s


def matmul(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """The matrix product ``a b`` of two 2-D arrays; entry (i, j) is :func:`dot` of row i of
    ``a`` and column j of ``b``."""
    ra, rb = _rows(a), _rows(b)
    if len(ra[0]) != len(rb):
        raise ValueError(f"matmul: shapes ({len(ra)}, {len(ra[0])}) and ({len(rb)}, ...) differ")
    cols = [list(c) for c in zip(*rb, strict=True)]
    return np.array([[dot(row, col) for col in cols] for row in ra], dtype=np.float64)


def matvec(a: ArrayLike, x: ArrayLike) -> FloatArray:
    """``a x`` for a 2-D ``a`` and a 1-D ``x``."""
    v = np.asarray(x, dtype=np.float64).tolist()
    return np.array([dot(row, v) for row in _rows(a)], dtype=np.float64)


def solve(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """``a^-1 b`` by Gaussian elimination with partial pivoting (the first largest
    ``|pivot|`` of each column), then back substitution.

    ``b`` is 1-D (one right-hand side) or 2-D (one per column); the result has its shape.

    Raises
    ------
    ValueError
        ``a`` is not square, the shapes differ, or ``a`` is singular (a zero pivot).
    """
    m = _rows(a)
    n = len(m)
    if any(len(row) != n for row in m):
        raise ValueError(f"solve: expected a square matrix, got {n} rows of {len(m[0])}")
    rhs = np.asarray(b, dtype=np.float64)
    vector = rhs.ndim == 1
    r: Rows = (rhs[:, None] if vector else rhs).tolist()
    if len(r) != n:
        raise ValueError(f"solve: {n} equations but {len(r)} right-hand-side rows")
    _eliminate(m, r)
    x = _back_substitute(m, r)
    out = np.array(x, dtype=np.float64)
    return out[:, 0] if vector else out


def _eliminate(m: Rows, r: Rows) -> None:
    """Reduce ``m`` to upper-triangular form in place, with the same row operations on the
    right-hand sides ``r`` (partial pivoting: the first largest ``|pivot|`` of a column)."""
    n = len(m)
    for k in range(n):
        piv = k
        for i in range(k + 1, n):
            if abs(m[i][k]) > abs(m[piv][k]):
                piv = i
        if m[piv][k] == 0.0 or not math.isfinite(m[piv][k]):
            raise ValueError("solve: singular matrix")
        if piv != k:
            m[k], m[piv] = m[piv], m[k]
            r[k], r[piv] = r[piv], r[k]
        pivot_row, pivot_rhs, p = m[k], r[k], m[k][k]
        for i in range(k + 1, n):
            f = m[i][k] / p
            if f == 0.0:
                continue
            row = m[i]
            for j in range(k + 1, n):
                row[j] -= f * pivot_row[j]
            row[k] = 0.0
            ri = r[i]
            for j in range(len(ri)):
                ri[j] -= f * pivot_rhs[j]


def _back_substitute(m: Rows, r: Rows) -> Rows:
    """The solution of the upper-triangular system ``m x = r``, row by row from the last."""
    n = len(m)
    x: Rows = [[0.0] * len(r[0]) for _ in range(n)]
    for i in range(n - 1, -1, -1):
        row = m[i]
        for j in range(len(r[0])):
            s = r[i][j]
            for k in range(i + 1, n):
                s -= row[k] * x[k][j]
            x[i][j] = s / row[i]
    return x


def inv(a: ArrayLike) -> FloatArray:
    """``a^-1``: :func:`solve` with the identity."""
    n = np.asarray(a).shape[0]
    return solve(a, np.eye(n))


#: Taylor terms of :func:`expm`: with ``||A / 2^s||_1 <= 1``, the 22nd term is below
#: ``1 / 22! = 9e-22`` of the sum, far under a float64's last bit.
_EXPM_TERMS = 22


def expm(a: ArrayLike) -> FloatArray:
    """The matrix exponential by scaling and squaring of a Taylor series.

    ``A`` is scaled by ``2^-s`` so that its 1-norm is at most 1, the series summed to
    :data:`_EXPM_TERMS` terms (Horner's scheme) and the result squared ``s`` times. The
    relative error is a few units of round-off, as with a Pade approximant (Moler & Van
    Loan, "Nineteen dubious ways to compute the exponential of a matrix, twenty-five years
    later", SIAM Review 45(1) 2003, method 3); the matrices here (a linearised plant times
    a control period) are small and well scaled.
    """
    m = np.asarray(a, dtype=np.float64)
    if m.ndim != 2 or m.shape[0] != m.shape[1]:
        raise ValueError(f"expm: expected a square matrix, got shape {m.shape}")
    if not np.isfinite(m).all():
        raise ValueError("expm: expected finite entries")
    n = m.shape[0]
    rows = m.tolist()
    norm = max((sum(abs(rows[i][j]) for i in range(n)) for j in range(n)), default=0.0)
    s = 0
    if norm > 1.0:
        s = math.frexp(norm)[1]  # 2^s > norm
    scaled = np.array([[v * 2.0**-s for v in row] for row in rows])  # exact: a power of 2
    eye = np.eye(n)
    result = eye.copy()
    for k in range(_EXPM_TERMS, 0, -1):  # I + A/1 (I + A/2 (I + ... (I + A/K)))
        result = eye + matmul(scaled, result) / float(k)
    for _ in range(s):
        result = matmul(result, result)
    return result


def pairwise_sum(values: ArrayLike) -> float:
    """The sum of a 1-D float64 array, added in the order of ``np.sum`` (numpy's pairwise
    summation: blocks of up to 128 split in halves, eight running sums inside a block),
    written out so that it cannot depend on how numpy is built or dispatched; equal to
    ``np.sum`` bit for bit (tests/test_fixed_order.py)."""
    v = np.asarray(values, dtype=np.float64).ravel().tolist()
    return 0.0 + _pairwise(v, 0, len(v))  # np.add.reduce: its identity plus the block sums


def _pairwise(v: list[float], start: int, n: int) -> float:
    if n < 8:
        res = -0.0
        for i in range(start, start + n):
            res += v[i]
        return res
    if n <= 128:
        r = v[start : start + 8]
        i = 8
        while i < n - (n % 8):
            for j in range(8):
                r[j] += v[start + i + j]
            i += 8
        res = (r[0] + r[1] + (r[2] + r[3])) + (r[4] + r[5] + (r[6] + r[7]))
        for i in range(n - (n % 8), n):
            res += v[start + i]
        return res
    n2 = n // 2
    n2 -= n2 % 8
    return _pairwise(v, start, n2) + _pairwise(v, start + n2, n - n2)


def mean(values: ArrayLike) -> float:
    """``np.mean`` of a 1-D float64 array: :func:`pairwise_sum` divided by the count."""
    v = np.asarray(values, dtype=np.float64).ravel()
    return pairwise_sum(v) / v.size if v.size else math.nan


def elementwise(f: Callable[..., float], *arrays: ArrayLike) -> FloatArray:
    """``f`` (a :mod:`math` function, so the C library's) applied to each element [same
    shape as the arrays, which must have one shape]."""
    arrs = [np.asarray(x, dtype=np.float64) for x in arrays]
    shape = arrs[0].shape
    if any(x.shape != shape for x in arrs):
        raise ValueError(f"elementwise: shapes {[x.shape for x in arrs]} differ")
    flat = [x.ravel().tolist() for x in arrs]
    return np.array([f(*args) for args in zip(*flat, strict=True)], dtype=np.float64).reshape(shape)


def characteristic_polynomial(a: ArrayLike) -> list[float]:
    """Coefficients ``[1, c1, ..., cn]`` of ``det(s I - A) = s^n + c1 s^(n-1) + ... + cn``,
    by the Faddeev-LeVerrier recursion (``M_k = A M_(k-1) + c_(k-1) I``,
    ``c_k = -tr(A M_k) / k``); for the small matrices of a stability check."""
    m = np.asarray(a, dtype=np.float64)
    n = m.shape[0]
    if m.ndim != 2 or m.shape[1] != n:
        raise ValueError(f"expected a square matrix, got shape {m.shape}")
    eye = np.eye(n)
    coeffs = [1.0]
    mk = np.zeros((n, n))
    for k in range(1, n + 1):
        mk = matmul(m, mk) + coeffs[-1] * eye
        am = matmul(m, mk)
        coeffs.append(-pairwise_sum(np.diagonal(am)) / k)
    return coeffs


def _hurwitz(coeffs: list[float]) -> bool:
    """Whether every root of the polynomial (leading coefficient 1) has a negative real part:
    the first column of its Routh array is positive (Routh-Hurwitz criterion)."""
    if not all(c > 0.0 for c in coeffs):  # necessary, and it excludes NaN
        return False
    upper, lower = coeffs[0::2], coeffs[1::2]
    while lower:
        if not lower[0] > 0.0:
            return False
        k = upper[0] / lower[0]
        nxt = [
            upper[j + 1] - k * (lower[j + 1] if j + 1 < len(lower) else 0.0)
            for j in range(len(upper) - 1)
        ]
        upper, lower = lower, nxt
    return True


def eigenvalues_left_of(a: ArrayLike, sigma: float) -> bool:
    """Whether every eigenvalue of the square matrix ``a`` has a real part below ``sigma``
    (Routh-Hurwitz on the characteristic polynomial of ``a - sigma I``); a root on the line
    counts as not below it."""
    m = np.asarray(a, dtype=np.float64)
    return _hurwitz(characteristic_polynomial(m - sigma * np.eye(m.shape[0])))


def spectral_abscissa(a: ArrayLike) -> float:
    """The largest real part of the eigenvalues of a small square matrix, by bisection on
    :func:`eigenvalues_left_of` between minus and plus its infinity norm (which bounds every
    eigenvalue), 100 halvings."""
    m = np.asarray(a, dtype=np.float64)
    if not np.isfinite(m).all():
        return math.nan
    bound = max((sum(abs(v) for v in row) for row in m.tolist()), default=0.0) + 1.0
    lo, hi = -bound, bound
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if eigenvalues_left_of(m, mid):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)
