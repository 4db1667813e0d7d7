"""The IDVD's one-parameter search: the bounded scalar minimisation over the virtual arc
length ``tau_f`` of :mod:`dropsim.gnc.idvd`, in Python (:func:`bounded_minimum`, the
reference) and compiled with the cost (:func:`_minimize_kernel`, what the guidance flies).

References
----------
.. [1] N. Slegers and O. A. Yakimenko, "Terminal guidance of autonomous parafoils in high
   wind-to-airspeed ratios", Proc. IMechE Part G, J. Aerospace Engineering 225 (2011)
   336-346, section 4, eq. (31)-(32) (the cost).
.. [2] G. E. Forsythe, M. A. Malcolm and C. B. Moler, "Computer Methods for Mathematical
   Computations", Prentice-Hall (1977), procedure ``fmin`` (golden-section search with
   parabolic interpolation), which :func:`bounded_minimum` implements (the same arithmetic
   as ``scipy.optimize.minimize_scalar(method="bounded")``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]

__all__ = ["MIN_DT_S", "MIN_GROUND_SPEED_SQ", "BoundedMinimum", "bounded_minimum"]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
#: Floors that keep the cost finite on degenerate candidates (a hovering parafoil, coincident
#: nodes); they only ever make such candidates expensive, never attractive [m^2/s^2], [s].
MIN_GROUND_SPEED_SQ = 1.0e-18
MIN_DT_S = 1.0e-12


# ---------------------------------------------------------------------------------------------
# The one-parameter search
# ---------------------------------------------------------------------------------------------

_SQRT_EPS = math.sqrt(2.2e-16)
_GOLDEN = 0.5 * (3.0 - math.sqrt(5.0))  # the golden section's smaller part, (3 - sqrt 5) / 2


class BoundedMinimum(NamedTuple):
    """Result of :func:`bounded_minimum`.

    Attributes
    ----------
    x : float
        The best point found.
    fun : float
        The function there.
    status : int
        0 converged, 1 evaluation budget spent, 2 a NaN met.
    n_evaluations : int
        Function evaluations made.
    """

    x: float
    fun: float
    status: int
    n_evaluations: int


def _direction(d: float) -> float:
    """+1 for d >= 0 (either zero), -1 for d < 0, NaN for NaN."""
    if d >= 0.0:
        return 1.0
    return -1.0 if d < 0.0 else math.nan


# Above the complexity bound of issue 22 (mccabe 16 > 12) on purpose: the IDVD's search is
# one golden-section/parabolic loop whose branches are fmin's, kept whole so that it reads
# against Forsythe et al. step by step and matches scipy's arithmetic to the last bit.
def bounded_minimum(
    f: Callable[[float], float],
    lo: float,
    hi: float,
    *,
    xatol: float,
    max_evaluations: int,
) -> BoundedMinimum:
    """Minimise ``f`` on ``[lo, hi]``: golden sections with parabolic steps where they fit.

    Forsythe, Malcolm & Moler's ``fmin`` (1977): ``x`` is the best point so far, ``w`` the
    second best and ``v`` the previous ``w``; a parabola through the three is tried first and
    accepted when its step is shorter than half the one before last and lands inside the
    bracket, else the larger part of the bracket is cut at the golden section. No step is
    shorter than ``tol1 = sqrt(eps) |x| + xatol / 3``, and the search stops when ``x`` is
    within ``2 tol1`` of the middle of a bracket of width about ``4 tol1``.

    The operations, their order and the tie rules are those of
    ``scipy.optimize.minimize_scalar(method="bounded")``, so the optimum is the same to the
    last bit (tests/test_idvd.py compares the two); without scipy's option handling and
    numpy scalars it costs a seventh per iteration, and a worker need not import
    ``scipy.optimize`` to plan a turn.

    Parameters
    ----------
    f : callable
        The function of one float.
    lo, hi : float
        The bracket, ``lo <= hi``, finite.
    xatol : float
        Absolute tolerance on ``x``, > 0.
    max_evaluations : int
        Budget of evaluations of ``f`` (status 1 when spent).
    """
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
        raise ParameterError("bounds", f"expected finite lo <= hi, got ({lo!r}, {hi!r})")
    a, b = lo, hi
    x = w = v = a + _GOLDEN * (b - a)
    d = e = 0.0  # the last step and the one before
    fx = f(x)
    n = 1
    fw = fv = fx
    fu = math.inf
    xm = 0.5 * (a + b)
    tol1 = _SQRT_EPS * abs(x) + xatol / 3.0
    tol2 = 2.0 * tol1
    status = 0
    while abs(x - xm) > tol2 - 0.5 * (b - a):
        golden = True
        if abs(e) > tol1:  # try the parabola through (v, w, x)
            golden = False
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = d
            if abs(p) < abs(0.5 * q * r) and p > q * (a - x) and p < q * (b - x):
                d = (p + 0.0) / q
                u = x + d
                if (u - a) < tol2 or (b - u) < tol2:  # not too close to either end
                    d = tol1 * _direction(xm - x)
            else:
                golden = True
        if golden:
            e = a - x if x >= xm else b - x
            d = _GOLDEN * e
        step = abs(d)
        if not (step >= tol1 or step != step):  # at least tol1 (NaN stays NaN)
            step = tol1
        u = x + _direction(d) * step
        fu = f(u)
        n += 1
        if fu <= fx:
            if u >= x:
                a = x
            else:
                b = x
            v, fv = w, fw
            w, fw = x, fx
            x, fx = u, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v, fv = w, fw
                w, fw = u, fu
            elif fu <= fv or v == x or v == w:
                v, fv = u, fu
        xm = 0.5 * (a + b)
        tol1 = _SQRT_EPS * abs(x) + xatol / 3.0
        tol2 = 2.0 * tol1
        if n >= max_evaluations:
            status = 1
            break
    if math.isnan(x) or math.isnan(fx) or math.isnan(fu):
        status = 2
    return BoundedMinimum(x, fx, status, n)


# ---------------------------------------------------------------------------------------------
# The search and the cost, compiled
# ---------------------------------------------------------------------------------------------
#
# numba without fast-math keeps the order of the float operations written here, which are
# those of dropsim.gnc.idvd._Problem.cost (with _node_lists and _march) and of bounded_minimum,
# and calls the
# C library's hypot, cos, sqrt and atan2 as numpy and Python do: the same bits, checked by
# tests/test_idvd.py against the Python versions.


@numba.njit(cache=True, fastmath=False)
def _cost_kernel(
    c0: FloatArray,
    c1: FloatArray,
    c2: FloatArray,
    m: int,
    tau_f: float,
    psi0: float,
    gs_a: float,
    gs_b: float,
    w_scaled: float,
    required_time: float,
    k_psi: float,
    psidot_max: float,
) -> float:  # pragma: no cover - compiled
    psi = psi0
    total = 0.0
    peak = 0.0
    for k in range(m):
        vx = c0[k] + tau_f * (c1[k] + tau_f * c2[k])
        vy = c0[m + k] + tau_f * (c1[m + k] + tau_f * c2[m + k])
        seg = math.hypot(vx, vy)
        dxds = c0[2 * m + k] + tau_f * (c1[2 * m + k] + tau_f * c2[2 * m + k])
        dyds = c0[3 * m + k] + tau_f * (c1[3 * m + k] + tau_f * c2[3 * m + k])
        gs_sq = gs_a - gs_b * math.cos(psi)
        if gs_sq < MIN_GROUND_SPEED_SQ:
            gs_sq = MIN_GROUND_SPEED_SQ
        dt = seg / math.sqrt(gs_sq)
        if dt < MIN_DT_S:
            dt = MIN_DT_S
        heading = math.atan2(dyds, dxds + w_scaled * dt)
        dpsi = (heading - psi + _PI) % _TWO_PI - _PI
        psi += dpsi
        rate = dpsi / dt
        total += dt
        if abs(rate) > peak:
            peak = abs(rate)
    excess = peak - psidot_max
    penalty = excess * excess if excess > 0.0 else 0.0
    err = total - required_time
    return err * err + k_psi * penalty


@numba.njit(cache=True, fastmath=False)
def _direction_kernel(d: float) -> float:  # pragma: no cover - compiled
    if d >= 0.0:
        return 1.0
    return -1.0 if d < 0.0 else math.nan


# Above the complexity bound of issue 22 (mccabe 15 > 12) on purpose: a compiled kernel, the
# loop of bounded_minimum with the cost inlined, in one function so that numba compiles one
# call with the operations in the order of the Python versions.
@numba.njit(cache=True, fastmath=False)
def _minimize_kernel(
    c0: FloatArray,
    c1: FloatArray,
    c2: FloatArray,
    m: int,
    psi0: float,
    gs_a: float,
    gs_b: float,
    w_scaled: float,
    required_time: float,
    k_psi: float,
    psidot_max: float,
    lo: float,
    hi: float,
    xatol: float,
    max_evaluations: int,
) -> tuple[float, float, int, int]:  # pragma: no cover - compiled
    a, b = lo, hi
    x = a + _GOLDEN * (b - a)
    w = x
    v = x
    d = 0.0
    e = 0.0
    fx = _cost_kernel(
        c0, c1, c2, m, x, psi0, gs_a, gs_b, w_scaled, required_time, k_psi, psidot_max
    )
    n = 1
    fw = fx
    fv = fx
    fu = math.inf
    xm = 0.5 * (a + b)
    tol1 = _SQRT_EPS * abs(x) + xatol / 3.0
    tol2 = 2.0 * tol1
    status = 0
    while abs(x - xm) > tol2 - 0.5 * (b - a):
        golden = True
        if abs(e) > tol1:
            golden = False
            r = (x - w) * (fx - fv)
            q = (x - v) * (fx - fw)
            p = (x - v) * q - (x - w) * r
            q = 2.0 * (q - r)
            if q > 0.0:
                p = -p
            q = abs(q)
            r = e
            e = d
            if abs(p) < abs(0.5 * q * r) and p > q * (a - x) and p < q * (b - x):
                d = (p + 0.0) / q
                u = x + d
                if (u - a) < tol2 or (b - u) < tol2:
                    d = tol1 * _direction_kernel(xm - x)
            else:
                golden = True
        if golden:
            e = a - x if x >= xm else b - x
            d = _GOLDEN * e
        step = abs(d)
        if not (step >= tol1 or step != step):
            step = tol1
        u = x + _direction_kernel(d) * step
        fu = _cost_kernel(
            c0, c1, c2, m, u, psi0, gs_a, gs_b, w_scaled, required_time, k_psi, psidot_max
        )
        n += 1
        if fu <= fx:
            if u >= x:
                a = x
            else:
                b = x
            v, fv = w, fw
            w, fw = x, fx
            x, fx = u, fu
        else:
            if u < x:
                a = u
            else:
                b = u
            if fu <= fw or w == x:
                v, fv = w, fw
                w, fw = u, fu
            elif fu <= fv or v == x or v == w:
                v, fv = u, fu
        xm = 0.5 * (a + b)
        tol1 = _SQRT_EPS * abs(x) + xatol / 3.0
        tol2 = 2.0 * tol1
        if n >= max_evaluations:
            status = 1
            break
    if math.isnan(x) or math.isnan(fx) or math.isnan(fu):
        status = 2
    return x, fx, status, n
