"""Compiled twin of :func:`dropsim.gnc.idvd.solve_final_turn` and of
:meth:`~dropsim.gnc.idvd.FinalTurn.heading_command_rad` (numba, no fast-math).

Written operation for operation as the Python (the problem's set-up, the compiled search
:func:`~dropsim.gnc.idvd_search._minimize_kernel` it already flies, the node march that
records the plan, the checks that raise), so that a plan solved here has the same bits as the
:class:`~dropsim.gnc.idvd.FinalTurn`; where the Python raises, the twin returns 1 (the drop
is then flown in Python, which gives the message). The compiled drop
(:mod:`dropsim.gnc.guidance.twins.final_turn`) calls it with flat arrays:

* the settings ``ip`` from :func:`pack_idvd_settings` (layout ``I_*``, then the basis of
  eq. (15) at the nodes and its s-derivative, each N x 6, row by row, as
  :func:`dropsim.gnc.idvd._basis` computes them);
* the plan ``plan``, float64[:func:`plan_size`] (layout ``P_*``, then the five node arrays
  of the :class:`~dropsim.gnc.idvd.FinalTurn`, N each, from :func:`plan_nodes`).

The hypotenuse is ``np.hypot`` (the C library's, as the Python's ``np.hypot`` on arrays),
not ``math.hypot``, which the interpreter (``NUMBA_DISABLE_JIT=1``) would run as CPython's
own algorithm. References: those of :mod:`dropsim.gnc.idvd`.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.idvd import IdvdSettings, _basis
from dropsim.gnc.idvd_search import MIN_DT_S, MIN_GROUND_SPEED_SQ, _minimize_kernel

FloatArray = NDArray[np.float64]

_PI = math.pi
_TWO_PI = 2.0 * math.pi

# -- the packed settings, float64[idvd_settings_size(n_nodes)] ---------------------------------
I_N_NODES = 0  #: IdvdSettings.n_nodes (an integer as a float)
I_PSIDOT_MAX = 1  #: psidot_max_radps
I_K_PSI = 2  #: k_psi
I_BRACKET_LO = 3  #: bracket_lo
I_BRACKET_HI = 4  #: bracket_hi
I_XTOL = 5  #: xtol_s
I_MAX_ITERATIONS = 6  #: max_iterations (an integer as a float)
I_MARGIN = 7  #: psidot_margin_radps
I_TIME_TOL = 8  #: time_tol_s
I_BASIS = 9  #: phi (N x 6), then dphi (N x 6), row-major

# -- the plan, float64[plan_size(n_nodes)] (a FinalTurn) ---------------------------------------
P_TAU_F = 0  #: tau_f_s
P_TOTAL = 1  #: total_time_s
P_REQUIRED = 2  #: required_time_s
P_COST = 3  #: cost
P_FEASIBLE = 4  #: feasible (1.0 or 0.0)
P_CONVERGED = 5  #: converged (1.0 or 0.0)
P_N_EVALUATIONS = 6  #: n_evaluations (an integer as a float)
P_COEFFS_X = 7  #: coeffs_x, 6 entries
P_COEFFS_Y = 13  #: coeffs_y, 6 entries
P_NODES = 19  #: time_s, x_m, y_m, psi_rad, psidot_radps, N entries each
N_PLAN_NODE_ARRAYS = 5


def idvd_settings_size(n_nodes: int) -> int:
    """Length of the packed settings for ``n_nodes`` nodes [-]."""
    return I_BASIS + 12 * n_nodes


def pack_idvd_settings(settings: IdvdSettings) -> FloatArray:
    """The settings and the basis of eq. (15) at the nodes, float64[idvd_settings_size(N)]."""
    n = settings.n_nodes
    phi, dphi = _basis(n)
    ip = np.empty(idvd_settings_size(n))
    ip[I_N_NODES] = float(n)
    ip[I_PSIDOT_MAX] = settings.psidot_max_radps
    ip[I_K_PSI] = settings.k_psi
    ip[I_BRACKET_LO] = settings.bracket_lo
    ip[I_BRACKET_HI] = settings.bracket_hi
    ip[I_XTOL] = settings.xtol_s
    ip[I_MAX_ITERATIONS] = float(settings.max_iterations)
    ip[I_MARGIN] = settings.psidot_margin_radps
    ip[I_TIME_TOL] = settings.time_tol_s
    ip[I_BASIS : I_BASIS + 6 * n] = phi.ravel()
    ip[I_BASIS + 6 * n :] = dphi.ravel()
    return ip


@numba.njit(cache=True, fastmath=False)
def plan_size(n_nodes: int) -> int:  # pragma: no cover - compiled
    """Length of a plan of ``n_nodes`` nodes [-]."""
    return P_NODES + N_PLAN_NODE_ARRAYS * n_nodes


@numba.njit(cache=True, fastmath=False)
def plan_nodes(plan: FloatArray, n_nodes: int, k: int) -> FloatArray:  # pragma: no cover
    """Node array ``k`` of a plan (0 time_s, 1 x_m, 2 y_m, 3 psi_rad, 4 psidot_radps), a view."""
    start = P_NODES + k * n_nodes
    return plan[start : start + n_nodes]


@numba.njit(cache=True, fastmath=False)
def _finite(v: float) -> bool:  # pragma: no cover - compiled
    return not (math.isinf(v) or math.isnan(v))


@numba.njit(cache=True, fastmath=False)
def _coefficient_parts(
    p0: float, dp0: float, ddp0: float, pf: float, dpf: float, ddpf: float, out: FloatArray
) -> None:  # pragma: no cover - compiled
    """:func:`dropsim.gnc.idvd._coefficient_parts` into ``out`` (3, 6)."""
    out[:, :] = 0.0
    out[0, 0] = p0
    out[0, 1] = pf - p0
    out[0, 5] = 12.0 * (p0 - pf) / (24.0 * _PI)
    out[1, 4] = 2.0 * (dp0 - dpf) / (4.0 * _PI)
    out[1, 5] = 6.0 * (dp0 + dpf) / (24.0 * _PI)
    out[2, 1] = -(2.0 * ddp0 + ddpf) / 6.0
    out[2, 2] = ddp0 / 2.0
    out[2, 3] = -(ddp0 - ddpf) / 6.0
    out[2, 4] = (ddp0 + ddpf) / (4.0 * _PI)
    out[2, 5] = (ddp0 - ddpf) / (24.0 * _PI)


@numba.njit(cache=True, fastmath=False)
def _stacked_products(
    ip: FloatArray, n: int, kx: FloatArray, ky: FloatArray
) -> FloatArray:  # pragma: no cover - compiled
    """``_Problem``'s ``stacked`` (3, 4 (N-1)): the segment rows of the basis (``np.diff``
    of phi) and dphi at nodes 2..N times each power's coefficients, summed over the six
    basis functions in order, as ``_basis_products_kernel``."""
    m = n - 1
    phi0 = I_BASIS
    dphi0 = I_BASIS + 6 * n
    out = np.empty((3, 4 * m))
    for p in range(3):
        for i in range(m):
            sx = 0.0
            sy = 0.0
            dx = 0.0
            dy = 0.0
            for j in range(6):
                seg = ip[phi0 + 6 * (i + 1) + j] - ip[phi0 + 6 * i + j]
                dphi = ip[dphi0 + 6 * (i + 1) + j]
                sx += seg * kx[p, j]
                sy += seg * ky[p, j]
                dx += dphi * kx[p, j]
                dy += dphi * ky[p, j]
            out[p, i] = sx
            out[p, m + i] = sy
            out[p, 2 * m + i] = dx
            out[p, 3 * m + i] = dy
    return out


# Above the complexity bound of issue 22 on purpose: the twin of solve_final_turn with its
# checks, the set-up of _Problem, the search, the recorded march and FinalTurn's checks in
# one compiled function, in the order of the Python.
@numba.njit(cache=True, fastmath=False)
def solve_final_turn_twin(  # noqa: C901 - a numba kernel (above)
    x0: float,
    y0: float,
    psi0: float,
    psidot0: float,
    W: float,
    Vh: float,
    xf: float,
    required: float,
    ip: FloatArray,
    plan: FloatArray,
) -> int:  # pragma: no cover - compiled
    """:func:`dropsim.gnc.idvd.solve_final_turn` into ``plan``; 0, or 1 where the Python
    raises (``plan`` is then undefined)."""
    for v in (x0, y0, psi0, psidot0, W, xf):
        if not _finite(v):
            return 1
    if not (_finite(Vh) and Vh > 0.0) or not (_finite(required) and required > 0.0):
        return 1
    n = int(ip[I_N_NODES])
    m = n - 1
    c0, s0 = math.cos(psi0), math.sin(psi0)
    bx1 = -W + Vh * c0
    bx2 = -psidot0 * Vh * s0
    bx4 = -W - Vh
    by1 = Vh * s0
    by2 = psidot0 * Vh * c0
    kx = np.empty((3, 6))
    ky = np.empty((3, 6))
    _coefficient_parts(x0, bx1, bx2, xf, bx4, 0.0, kx)
    _coefficient_parts(y0, by1, by2, 0.0, 0.0, 0.0, ky)
    stacked = _stacked_products(ip, n, kx, ky)
    gs_a = Vh * Vh + W * W
    gs_b = 2.0 * Vh * W
    w_scaled = W * (n - 1)
    k_psi = ip[I_K_PSI]
    psidot_max = ip[I_PSIDOT_MAX]
    lo = ip[I_BRACKET_LO] * required
    hi = ip[I_BRACKET_HI] * required
    if not (_finite(lo) and _finite(hi) and lo <= hi):
        return 1
    tau_f, fun, status, n_eval = _minimize_kernel(
        stacked[0], stacked[1], stacked[2], m, psi0, gs_a, gs_b, w_scaled, required,
        k_psi, psidot_max, lo, hi, ip[I_XTOL], int(ip[I_MAX_ITERATIONS]),
    )  # fmt: skip

    # the trace: _Problem._node_lists and _march with a record
    times = plan_nodes(plan, n, 0)
    psis = plan_nodes(plan, n, 3)
    rates = plan_nodes(plan, n, 4)
    c_0, c_1, c_2 = stacked[0], stacked[1], stacked[2]
    times[0] = 0.0
    psis[0] = psi0
    rates[0] = psidot0
    psi = psi0
    total = 0.0
    peak = 0.0
    for k in range(m):
        vx = c_0[k] + tau_f * (c_1[k] + tau_f * c_2[k])
        vy = c_0[m + k] + tau_f * (c_1[m + k] + tau_f * c_2[m + k])
        seg = np.hypot(vx, vy)
        dxds = c_0[2 * m + k] + tau_f * (c_1[2 * m + k] + tau_f * c_2[2 * m + k])
        dyds = c_0[3 * m + k] + tau_f * (c_1[3 * m + k] + tau_f * c_2[3 * m + k])
        gs_sq = gs_a - gs_b * math.cos(psi)
        if gs_sq < MIN_GROUND_SPEED_SQ:
            gs_sq = MIN_GROUND_SPEED_SQ
        dt = seg / math.sqrt(gs_sq)  # eq. (27)
        if dt < MIN_DT_S:
            dt = MIN_DT_S
        heading = math.atan2(dyds, dxds + w_scaled * dt)  # eq. (28)-(29)
        dpsi = (heading - psi + _PI) % _TWO_PI - _PI
        psi += dpsi
        rate = dpsi / dt  # eq. (30)
        total += dt
        if abs(rate) > peak:
            peak = abs(rate)
        times[k + 1] = total
        psis[k + 1] = psi
        rates[k + 1] = rate

    # coefficients(*bc, tau_f) and the node positions (_fixed_order.matvec)
    xs = plan_nodes(plan, n, 1)
    ys = plan_nodes(plan, n, 2)
    for j in range(6):
        plan[P_COEFFS_X + j] = kx[0, j] + tau_f * (kx[1, j] + tau_f * kx[2, j])
        plan[P_COEFFS_Y + j] = ky[0, j] + tau_f * (ky[1, j] + tau_f * ky[2, j])
    for i in range(n):
        sx = 0.0
        sy = 0.0
        for j in range(6):
            phi = ip[I_BASIS + 6 * i + j]
            sx += phi * plan[P_COEFFS_X + j]
            sy += phi * plan[P_COEFFS_Y + j]
        xs[i] = sx
        ys[i] = sy
    time_error = total - required
    feasible = peak <= psidot_max + ip[I_MARGIN] and abs(time_error) <= ip[I_TIME_TOL]
    plan[P_TAU_F] = tau_f
    plan[P_TOTAL] = total
    plan[P_REQUIRED] = required
    plan[P_COST] = fun
    plan[P_FEASIBLE] = 1.0 if feasible else 0.0
    plan[P_CONVERGED] = 1.0 if status == 0 else 0.0
    plan[P_N_EVALUATIONS] = float(n_eval)

    # FinalTurn.__post_init__: strictly increasing node times, tau_f finite and > 0
    for k in range(m):
        if not times[k + 1] - times[k] > 0.0:
            return 1
    if not (_finite(tau_f) and tau_f > 0.0):
        return 1
    return 0


@numba.njit(cache=True, fastmath=False)
def heading_command_twin(
    plan: FloatArray, n_nodes: int, t: float
) -> float:  # pragma: no cover - compiled
    """:meth:`dropsim.gnc.idvd.FinalTurn.heading_command_rad` at one time [rad]: ``np.interp``
    of the node headings over the node times, written as numpy's C loop evaluates it (the
    node left of ``t``, an exact node, the slope ``(dy[j+1] - dy[j]) / (dx[j+1] - dx[j])``
    times ``t - dx[j]`` plus ``dy[j]``, and its fall-backs for a NaN) with the first and last
    headings outside the nodes."""
    dx = plan_nodes(plan, n_nodes, 0)
    dy = plan_nodes(plan, n_nodes, 3)
    if math.isnan(t):
        return t
    if t > dx[n_nodes - 1]:
        return float(dy[n_nodes - 1])
    if t < dx[0]:
        return float(dy[0])
    lo = 0  # the largest j with dx[j] <= t (node times strictly increase)
    hi = n_nodes - 1
    if dx[hi] <= t:
        lo = hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if dx[mid] <= t:
            lo = mid
        else:
            hi = mid
    j = lo
    if j == n_nodes - 1 or dx[j] == t:
        return float(dy[j])
    slope = (dy[j + 1] - dy[j]) / (dx[j + 1] - dx[j])
    res: float = slope * (t - dx[j]) + dy[j]
    if math.isnan(res):
        res = slope * (t - dx[j + 1]) + dy[j + 1]
        if math.isnan(res) and dy[j] == dy[j + 1]:
            res = dy[j]
    return res
