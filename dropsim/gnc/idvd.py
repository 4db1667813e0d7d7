"""Optimal final turn by inverse dynamics in the virtual domain (Slegers & Yakimenko 2011, sec. 4).

The final turn is posed as a two-point boundary-value problem in the target frame of
:mod:`dropsim.frames` (x along the direction the assumed wind blows towards, y to its right):
from the current state ``(x0, y0, psi0, psidot0)`` reach the final-approach (FA) point
``(xf, 0)`` flying upwind (``psi = -pi``) in a required time, with ``|psidot| <= psidot_max``.
Each coordinate is a cubic polynomial plus two sine harmonics of the scaled virtual argument
``s = tau / tau_f`` (eq. 15) whose six coefficients are fixed by position, velocity and
acceleration at both ends (eq. 16-20). The heading and the physical time along the path follow
from the kinematics (eq. 27-30), which leaves a single free parameter, the virtual arc length
``tau_f``; it is chosen by a bounded scalar minimisation of the cost (31)-(32).

Signed wind ``W_mps`` is the scalar of the paper's kinematics ``xdot = -W + Vh cos(psi)``,
``ydot = Vh sin(psi)`` (eq. 11): negative in the paper's examples, where the air moves towards
+x at ``|W|``.

References
----------
.. [1] N. Slegers and O. A. Yakimenko, "Terminal guidance of autonomous parafoils in high
   wind-to-airspeed ratios", Proc. IMechE Part G, J. Aerospace Engineering 225 (2011)
   336-346, DOI 10.1243/09544100JAERO749, section 4, eq. (10)-(34).
.. [2] G. E. Forsythe, M. A. Malcolm and C. B. Moler, "Computer Methods for Mathematical
   Computations", Prentice-Hall (1977), procedure ``fmin`` (golden-section search with
   parabolic interpolation), which :func:`~dropsim.gnc.idvd_search.bounded_minimum`
   implements (the same arithmetic as ``scipy.optimize.minimize_scalar(method="bounded")``,
   which dropsim used before).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError
from dropsim.gnc.analytic import (
    _require_finite,
    _require_nonnegative,
    _require_positive,
    fa_start_x_m,
)
from dropsim.gnc.idvd_search import (
    MIN_DT_S,
    MIN_GROUND_SPEED_SQ,
    BoundedMinimum,
    _minimize_kernel,
)

FloatArray = NDArray[np.float64]

__all__ = [
    "FinalTurn",
    "IdvdSettings",
    "coefficients",
    "evaluate_candidate",
    "fa_point_x_m",
    "ground_speed_mps",
    "remaining_turn_time_s",
    "solve_final_turn",
    "tau_f_initial_guess",
    "turn_entry_lead_rad",
]

_PI = math.pi
_TWO_PI = 2.0 * math.pi
#: Most IDVD nodes: forty times the paper's N = 25 (each cost evaluation marches them all).
MAX_NODES = 1000
#: Most iterations of the final-time minimiser (the default 100 converges in about 20).
MAX_ITERATIONS = 10_000


# ---------------------------------------------------------------------------------------------
# Settings
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class IdvdSettings:
    """Settings of the optimal-final-turn solver.

    Attributes
    ----------
    n_nodes : int
        N, number of nodes evenly spaced along the virtual arc, eq. (25)-(26) [-]; 3 to
        :data:`MAX_NODES`.
    psidot_max_radps : float
        Yaw-rate limit of eq. (32) [rad/s]; the paper's section 6 uses 20 deg/s.
    k_psi : float
        Weight of the yaw-rate penalty in eq. (31) [s^4/rad^2], so that the cost is in s^2
        when the yaw-rate excess is in rad/s; the paper uses 400.
    bracket_lo, bracket_hi : float
        Search interval for ``tau_f`` as multiples of the required time [-]:
        ``tau_f in [bracket_lo, bracket_hi] * required_time_s``. With the speed factor
        ``lambda = d tau / dt`` set to 1 at both ends (eq. 21-23) the virtual argument is
        measured in seconds, and the minimum of the cost lies close to the required time
        itself: ``tau_f / T_required`` is 0.98 for the Fig. 5 case, 1.16 for the
        W = -7.7 m/s case and about 0.65-1.3 over the 1-sigma TIP errors of Fig. 4. The
        guess of eq. (24) is a length in metres, roughly ten times larger, and on an interval
        that wide the cost is multimodal (looping paths make the yaw-rate penalty spike), so
        Brent's method can stop in a wrong valley (docs/model/idvd.md#search-interval): a mid-turn
        update
        searched over [0.01, 2] times (24) that returned a 98 s path for a 13.7 s
        requirement. The default [0.5, 1.5] contains every solution found in those studies.
    xtol_s : float
        Absolute tolerance on ``tau_f`` at which the minimiser stops [s]. The total time grows
        with ``tau_f`` at a slope close to 1, so this is also roughly the timing resolution.
    max_iterations : int
        Cap on the cost evaluations of the minimiser [-], at most :data:`MAX_ITERATIONS`.
    psidot_margin_radps : float
        Allowance above ``psidot_max_radps`` within which a solution still counts as
        feasible [rad/s]. The penalty (32) is soft: at the optimum the peak rate sits slightly
        above the limit wherever the penalty's slope balances the timing error (the Fig. 5
        case peaks at 20.04 deg/s). The default is 0.5 deg/s, 2.5 % of the paper's limit.
    time_tol_s : float
        Largest ``|total time - required time|`` for a feasible solution [s].

    References
    ----------
    Slegers & Yakimenko (2011), eq. (24)-(32) and section 6 (N = 25, psidot_max = 20 deg/s,
    k_psi = 400).
    """

    n_nodes: int = 25
    psidot_max_radps: float = math.radians(20.0)
    k_psi: float = 400.0
    bracket_lo: float = 0.5
    bracket_hi: float = 1.5
    xtol_s: float = 1.0e-3
    max_iterations: int = 100
    psidot_margin_radps: float = math.radians(0.5)
    time_tol_s: float = 0.05

    def __post_init__(self) -> None:
        n = self.n_nodes
        if isinstance(n, bool) or not isinstance(n, int) or not 3 <= n <= MAX_NODES:
            raise ParameterError("n_nodes", f"expected an integer 3-{MAX_NODES} [-], got {n!r}")
        _require_positive("psidot_max_radps", self.psidot_max_radps, "rad/s")
        _require_nonnegative("k_psi", self.k_psi, "s^4/rad^2")
        _require_positive("bracket_lo", self.bracket_lo, "multiple of the required time")
        _require_positive("bracket_hi", self.bracket_hi, "multiple of the required time")
        if not self.bracket_lo < self.bracket_hi:
            raise ValueError(
                "bracket_lo, bracket_hi: expected bracket_lo < bracket_hi [multiples of the "
                f"required time], got {self.bracket_lo!r} and {self.bracket_hi!r}"
            )
        _require_positive("xtol_s", self.xtol_s, "s")
        if (
            isinstance(self.max_iterations, bool)
            or not isinstance(self.max_iterations, int)
            or not 1 <= self.max_iterations <= MAX_ITERATIONS
        ):
            raise ParameterError(
                "max_iterations",
                f"expected an integer 1-{MAX_ITERATIONS} [-], got {self.max_iterations!r}",
            )
        _require_nonnegative("psidot_margin_radps", self.psidot_margin_radps, "rad/s")
        _require_positive("time_tol_s", self.time_tol_s, "s")


# ---------------------------------------------------------------------------------------------
# Small documented pieces of section 4
# ---------------------------------------------------------------------------------------------


def remaining_turn_time_s(z_m: float, Vv_mps: float, Tapp_final_s: float) -> float:
    """Time left until the FA must begin, eq. (10).

    Parameters
    ----------
    z_m : float
        Current down position, negative above the ground [m].
    Vv_mps : float
        Descent rate, > 0 [m/s].
    Tapp_final_s : float
        Last FA duration computed with eq. (8) before the final turn began [s].

    Returns
    -------
    float
        ``tf = -z / Vv - Tapp_final`` [s]; at the TIP it equals ``Tturn``. It is the
        ``required_time_s`` of :func:`solve_final_turn` on updates during the turn.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (10).
    """
    _require_finite("z_m", z_m, "m")
    _require_positive("Vv_mps", Vv_mps, "m/s")
    _require_finite("Tapp_final_s", Tapp_final_s, "s")
    return -z_m / Vv_mps - Tapp_final_s


def ground_speed_mps(Vh_mps: float, W_mps: float, psi_rad: float) -> float:
    """Horizontal ground speed for a heading in a constant wind, eq. (14).

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    W_mps : float
        Signed target-frame wind [m/s].
    psi_rad : float
        Target-frame heading [rad].

    Returns
    -------
    float
        ``sqrt(Vh^2 + W^2 - 2 Vh W cos psi)`` [m/s].

    References
    ----------
    Slegers & Yakimenko (2011), eq. (14).
    """
    _require_positive("Vh_mps", Vh_mps, "m/s")
    _require_finite("W_mps", W_mps, "m/s")
    _require_finite("psi_rad", psi_rad, "rad")
    return math.sqrt(
        max(Vh_mps * Vh_mps + W_mps * W_mps - 2.0 * Vh_mps * W_mps * math.cos(psi_rad), 0.0)
    )


def turn_entry_lead_rad(Vh_mps: float, R_m: float, K_turn: float) -> float:
    """Yaw-command lead applied for the first ``tpre`` seconds after the TIP, eq. (33).

    The paper augments the command as ``psi_c <- psi_c - Kturn Vh / R`` to make up for the
    roll and sideslip dynamics that the kinematic model (2) ignores at turn entry. As printed
    the added term is a rate (rad/s) added to an angle. **Reading taken here:** the lead is the
    yaw that the nominal constant-rate turn (3) sweeps in one second, scaled by ``Kturn``,
    i.e. ``Kturn * (Vh / R) * (1 s)``. With ``Kturn = 1``, ``Vh = 6.82 m/s`` and
    ``R = 37.5 m`` it is 0.18 rad (10.4 deg).

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    R_m : float
        Final-turn radius, > 0 [m].
    K_turn : float
        Correction gain ``Kturn``, >= 0 [-]; the paper's section 6 uses 1.0.

    Returns
    -------
    float
        The lead [rad], >= 0. The caller *subtracts* it from the yaw command, leading the
        left (negative) final turn.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (33) and eq. (3).
    """
    _require_positive("Vh_mps", Vh_mps, "m/s")
    _require_positive("R_m", R_m, "m")
    _require_nonnegative("K_turn", K_turn, "-")
    one_second = 1.0  # [s], the interval over which the nominal turn's sweep is taken
    return K_turn * Vh_mps / R_m * one_second


def fa_point_x_m(Vh_mps: float, W_mps: float, Tapp_des_s: float, eta_final: float) -> float:
    """Target-frame x of the FA point corrected for FA efficiency, eq. (34).

    The paper prints ``xf = Vh Tapp_des eta_final``. **Reading taken here:**
    ``xf = (Vh + W) Tapp_des eta_final``, because the printed form drops the wind, which
    contradicts the final state of eq. (17) and the backward landings of Fig. 3. The FA is
    then shortened by the factor ``eta_final`` whichever side of the target it starts.

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    W_mps : float
        Signed target-frame wind [m/s].
    Tapp_des_s : float
        Desired FA duration, >= 0 [s].
    eta_final : float
        FA efficiency, > 0 [-] (normally <= 1; the paper's section 6 uses 0.95).

    Returns
    -------
    float
        ``xf`` [m]; negative when ``W < -Vh`` (the FA starts upwind of the target).

    References
    ----------
    Slegers & Yakimenko (2011), eq. (34) and eq. (17).
    """
    _require_nonnegative("Tapp_des_s", Tapp_des_s, "s")
    _require_positive("eta_final", eta_final, "-")
    return fa_start_x_m(Vh_mps, W_mps, Tapp_des_s) * eta_final


def tau_f_initial_guess(x0_m: float, y0_m: float, xf_m: float, yf_m: float) -> float:
    """The paper's initial guess of the virtual arc length, eq. (24).

    ``tau_f = (pi / 2) * |(xf, yf) - (x0, y0)|``, the length of the half circle on the chord
    joining the end points. It is a length in metres, whereas with ``lambda = 1`` at the ends
    ``tau_f`` is a time in seconds, so :func:`solve_final_turn` does not start from it; see
    :class:`IdvdSettings` (``bracket_lo``, ``bracket_hi``). It is kept for reference.

    Parameters
    ----------
    x0_m, y0_m : float
        Start position in the target frame [m].
    xf_m, yf_m : float
        End position in the target frame [m].

    Returns
    -------
    float
        The guess [m].

    References
    ----------
    Slegers & Yakimenko (2011), eq. (24).
    """
    return 0.5 * _PI * math.hypot(xf_m - x0_m, yf_m - y0_m)


# ---------------------------------------------------------------------------------------------
# Candidate trajectory, eq. (15)-(20)
# ---------------------------------------------------------------------------------------------


def _coefficient_parts(
    p0: float, dp0: float, ddp0: float, pf: float, dpf: float, ddpf: float
) -> FloatArray:
    """Eq. (20) split by powers of ``tau_f``: rows ``K0, K1, K2`` with
    ``coeffs = K0 + tau_f K1 + tau_f^2 K2``, shape (3, 6)."""
    return np.array(
        [
            [p0, pf - p0, 0.0, 0.0, 0.0, 12.0 * (p0 - pf) / (24.0 * _PI)],
            [0.0, 0.0, 0.0, 0.0, 2.0 * (dp0 - dpf) / (4.0 * _PI), 6.0 * (dp0 + dpf) / (24.0 * _PI)],
            [
                0.0,
                -(2.0 * ddp0 + ddpf) / 6.0,
                ddp0 / 2.0,
                -(ddp0 - ddpf) / 6.0,
                (ddp0 + ddpf) / (4.0 * _PI),
                (ddp0 - ddpf) / (24.0 * _PI),
            ],
        ]
    )


def coefficients(
    p0: float, dp0: float, ddp0: float, pf: float, dpf: float, ddpf: float, tau_f: float
) -> FloatArray:
    """Closed-form coefficients of one coordinate of the candidate path, eq. (20).

    Solves the linear system (19) for ``P(s) = a0 + a1 s + a2 s^2 + a3 s^3 + b1 sin(pi s)
    + b2 sin(2 pi s)`` given position, first and second derivative at both ends. The
    derivatives are taken with respect to the virtual argument ``tau = s tau_f``; with the
    speed factor ``lambda = 1`` and ``lambda' = 0`` at the ends (eq. 21-23) they equal the
    physical time derivatives. The sign of ``a1`` follows docs/model/idvd.md#candidate-path (the
    extracted paper
    text garbles it): ``a1 = (pf - p0) - (2 ddp0 + ddpf) tau_f^2 / 6``.

    Parameters
    ----------
    p0, pf : float
        Coordinate at the start and end [m].
    dp0, dpf : float
        Its first derivative at the start and end [m/s].
    ddp0, ddpf : float
        Its second derivative at the start and end [m/s^2].
    tau_f : float
        Virtual arc length [s].

    Returns
    -------
    ndarray, shape (6,)
        ``[a0, a1, a2, a3, b1, b2]`` [m].

    References
    ----------
    Slegers & Yakimenko (2011), eq. (15), (19) and (20).
    """
    parts = _coefficient_parts(p0, dp0, ddp0, pf, dpf, ddpf)
    coeffs: FloatArray = parts[0] + tau_f * (parts[1] + tau_f * parts[2])
    return coeffs


def evaluate_candidate(
    coeffs: ArrayLike, s: ArrayLike, tau_f_s: float
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Value and virtual-domain derivatives of one coordinate of the candidate path.

    Parameters
    ----------
    coeffs : array_like, shape (6,)
        ``[a0, a1, a2, a3, b1, b2]`` of eq. (15) [m], e.g. from :func:`coefficients`.
    s : array_like
        Scaled virtual argument ``tau / tau_f`` in [0, 1] [-].
    tau_f_s : float
        Virtual arc length [s].

    Returns
    -------
    p : ndarray
        ``P(s)`` [m], same shape as ``s``.
    dp_dtau : ndarray
        ``dP/dtau = P'(s) / tau_f`` [m/s].
    d2p_dtau2 : ndarray
        ``d2P/dtau2 = P''(s) / tau_f^2`` [m/s^2].

    References
    ----------
    Slegers & Yakimenko (2011), eq. (15) and (18).
    """
    a0, a1, a2, a3, b1, b2 = (float(c) for c in np.asarray(coeffs, dtype=float).reshape(6))
    s_arr = np.asarray(s, dtype=float)
    sin1, cos1 = np.sin(_PI * s_arr), np.cos(_PI * s_arr)
    sin2, cos2 = np.sin(_TWO_PI * s_arr), np.cos(_TWO_PI * s_arr)
    p = a0 + s_arr * (a1 + s_arr * (a2 + s_arr * a3)) + b1 * sin1 + b2 * sin2
    dp = a1 + s_arr * (2.0 * a2 + 3.0 * a3 * s_arr) + _PI * b1 * cos1 + _TWO_PI * b2 * cos2
    ddp = 2.0 * a2 + 6.0 * a3 * s_arr - _PI**2 * b1 * sin1 - _TWO_PI**2 * b2 * sin2
    return p, dp / tau_f_s, ddp / tau_f_s**2


@lru_cache(maxsize=8)
def _basis(n_nodes: int) -> tuple[FloatArray, FloatArray]:
    """Basis of eq. (15) and its s-derivative at the N evenly spaced nodes, shape (N, 6).

    The sines, cosines and cubes are the C library's, element by element (``math``), not
    numpy's array functions, which may dispatch to other code on another CPU
    (dropsim/_fixed_order.py); they are the values numpy's loops give where they call it.
    """
    s = np.linspace(0.0, 1.0, n_nodes)

    def sin(k: float) -> FloatArray:
        return _fixed_order.elementwise(math.sin, k * s)

    def cos(k: float) -> FloatArray:
        return _fixed_order.elementwise(math.cos, k * s)

    cube = _fixed_order.elementwise(lambda v: math.pow(v, 3.0), s)
    phi = np.stack([np.ones_like(s), s, s * s, cube, sin(_PI), sin(_TWO_PI)], axis=1)
    dphi = np.stack(
        [
            np.zeros_like(s),
            np.ones_like(s),
            2.0 * s,
            3.0 * (s * s),
            _PI * cos(_PI),
            _TWO_PI * cos(_TWO_PI),
        ],
        axis=1,
    )
    phi.setflags(write=False)
    dphi.setflags(write=False)
    return phi, dphi


# ---------------------------------------------------------------------------------------------
# Node march, eq. (25)-(30)
# ---------------------------------------------------------------------------------------------


def _march(
    seg_m: list[float],
    dxds: list[float],
    dyds: list[float],
    psi0: float,
    gs_a: float,
    gs_b: float,
    w_scaled: float,
    record: tuple[list[float], list[float], list[float]] | None,
) -> tuple[float, float]:
    """Walk the nodes j = 2..N of eq. (27)-(30); return (total time [s], peak |psidot| [rad/s]).

    ``seg_m[k]`` is the length of segment k (nodes k+1 to k+2 in the paper's 1-based count),
    ``dxds[k], dyds[k]`` the s-derivatives of the path at its far node. The ground speed is
    ``sqrt(gs_a - gs_b cos psi)`` (eq. 14). Eq. (29) is evaluated as
    ``atan2(y_s, x_s + W (N-1) dt)``: since ``lambda x' = x_s / ((N-1) dt)``, that is eq. (29)
    with both arguments multiplied by ``(N-1) dt > 0``, which leaves the angle unchanged.
    ``record`` collects time, heading and rate.
    """
    psi = psi0
    total = 0.0
    peak = 0.0
    sqrt, cos, atan2 = math.sqrt, math.cos, math.atan2
    for k in range(len(seg_m)):
        gs_sq = gs_a - gs_b * cos(psi)
        if gs_sq < MIN_GROUND_SPEED_SQ:
            gs_sq = MIN_GROUND_SPEED_SQ
        dt = seg_m[k] / sqrt(gs_sq)  # eq. (27)
        if dt < MIN_DT_S:
            dt = MIN_DT_S
        heading = atan2(dyds[k], dxds[k] + w_scaled * dt)  # eq. (28)-(29)
        dpsi = (heading - psi + _PI) % _TWO_PI - _PI  # unwrap node to node
        psi += dpsi
        rate = dpsi / dt  # eq. (30)
        total += dt
        if abs(rate) > peak:
            peak = abs(rate)
        if record is not None:
            record[0].append(total)
            record[1].append(psi)
            record[2].append(rate)
    return total, peak


@numba.njit(cache=True, fastmath=False)
def _basis_products_kernel(
    seg: FloatArray, dphi: FloatArray, kx: FloatArray, ky: FloatArray, out: FloatArray
) -> None:  # pragma: no cover - compiled
    """``out[p] = [seg kx[p], seg ky[p], dphi kx[p], dphi ky[p]]`` (shape (3, 4 m)): the
    basis rows times each power's coefficient row, each product summed over the six basis
    functions in order (no BLAS, whose order varies with the CPU)."""
    m = seg.shape[0]
    for p in range(3):
        for i in range(m):
            sx = 0.0
            sy = 0.0
            dx = 0.0
            dy = 0.0
            for j in range(6):
                sx += seg[i, j] * kx[p, j]
                sy += seg[i, j] * ky[p, j]
                dx += dphi[i, j] * kx[p, j]
                dy += dphi[i, j] * ky[p, j]
            out[p, i] = sx
            out[p, m + i] = sy
            out[p, 2 * m + i] = dx
            out[p, 3 * m + i] = dy


class _Problem:
    """One boundary-value problem with everything that does not depend on tau_f precomputed.

    Node positions and s-derivatives are quadratic in ``tau_f`` (eq. 20 is), so each is
    stored as three coefficient vectors and a candidate costs three small vector operations
    and one pass of :func:`_march`.
    """

    def __init__(
        self,
        *,
        bc_x: tuple[float, float, float, float, float, float],
        bc_y: tuple[float, float, float, float, float, float],
        psi0: float,
        W: float,
        Vh: float,
        required_time: float,
        settings: IdvdSettings,
    ) -> None:
        n = settings.n_nodes
        phi, dphi = _basis(n)
        self.kx = _coefficient_parts(*bc_x)
        self.ky = _coefficient_parts(*bc_y)
        seg_basis = np.diff(phi, axis=0)
        # rows dx, dy of the segments, then x_s, y_s at nodes 2..N, for tau_f^0, ^1, ^2
        stacked = np.empty((3, 4 * (n - 1)))
        _basis_products_kernel(seg_basis, dphi[1:], self.kx, self.ky, stacked)
        self.c0, self.c1, self.c2 = stacked[0], stacked[1], stacked[2]
        self.m = n - 1
        self.psi0 = psi0
        self.gs_a = Vh * Vh + W * W
        self.gs_b = 2.0 * Vh * W
        self.w_scaled = W * (n - 1)
        self.required_time = required_time
        self.k_psi = settings.k_psi
        self.psidot_max = settings.psidot_max_radps

    def _node_lists(self, tau_f: float) -> tuple[list[float], list[float], list[float]]:
        m = self.m
        v = self.c0 + tau_f * (self.c1 + tau_f * self.c2)
        seg = np.hypot(v[:m], v[m : 2 * m]).tolist()
        return seg, v[2 * m : 3 * m].tolist(), v[3 * m :].tolist()

    def cost(self, tau_f: float) -> float:
        """Eq. (31)-(32) for one candidate [s^2]."""
        seg, dxds, dyds = self._node_lists(tau_f)
        total, peak = _march(seg, dxds, dyds, self.psi0, self.gs_a, self.gs_b, self.w_scaled, None)
        excess = peak - self.psidot_max
        penalty = excess * excess if excess > 0.0 else 0.0
        err = total - self.required_time
        return err * err + self.k_psi * penalty

    def minimize(self, lo: float, hi: float, xatol: float, max_evaluations: int) -> BoundedMinimum:
        """:func:`~dropsim.gnc.idvd_search.bounded_minimum` of :meth:`cost` on ``[lo, hi]``,
        compiled: the search and the cost in one call of :func:`_minimize_kernel`, with the
        operations of the Python versions in their order, so the same optimum to the last bit
        (tests/test_idvd.py)."""
        if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi):
            raise ParameterError("bounds", f"expected finite lo <= hi, got ({lo!r}, {hi!r})")
        x, fx, status, n = _minimize_kernel(
            self.c0, self.c1, self.c2, self.m, self.psi0, self.gs_a, self.gs_b, self.w_scaled,
            self.required_time, self.k_psi, self.psidot_max, float(lo), float(hi),
            float(xatol), int(max_evaluations),
        )  # fmt: skip
        return BoundedMinimum(x, fx, int(status), int(n))

    def trace(self, tau_f: float) -> tuple[list[float], list[float], list[float], float]:
        """Time, heading and rate at nodes 2..N, and the peak |rate|, for one candidate."""
        seg, dxds, dyds = self._node_lists(tau_f)
        record: tuple[list[float], list[float], list[float]] = ([], [], [])
        _, peak = _march(seg, dxds, dyds, self.psi0, self.gs_a, self.gs_b, self.w_scaled, record)
        return record[0], record[1], record[2], peak


# ---------------------------------------------------------------------------------------------
# Result and solver
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True, eq=False)
class FinalTurn:
    """An optimal final turn planned by :func:`solve_final_turn`.

    Node arrays have shape (N,) with N = ``IdvdSettings.n_nodes``; node 0 is the start state.
    Positions and headings are in the target frame.

    Attributes
    ----------
    tau_f_s : float
        Optimal virtual arc length [s].
    time_s : ndarray, shape (N,)
        Cumulative physical time at the nodes from eq. (27), starting at 0 [s].
    x_m, y_m : ndarray, shape (N,)
        Node positions on the candidate path (15) [m].
    psi_rad : ndarray, shape (N,)
        Heading at the nodes from eq. (29), unwrapped node to node so that it continues
        from the given ``psi0_rad`` (a left turn from 0 ends at -pi) [rad].
    psidot_radps : ndarray, shape (N,)
        Yaw rate from eq. (30) at nodes 1..N-1 (backward differences); entry 0 is the given
        initial rate ``psidot0_radps``, a boundary condition the solver does not control
        [rad/s].
    total_time_s : float
        ``time_s[-1]``, the planned duration of the turn [s].
    required_time_s : float
        The time the turn was asked to take [s].
    cost : float
        Value of eq. (31) at the optimum [s^2].
    feasible : bool
        True if ``peak_psidot_radps <= psidot_max + psidot_margin`` and
        ``|total_time_s - required_time_s| <= time_tol_s`` (see :class:`IdvdSettings`).
    converged : bool
        True if the minimiser met ``xtol_s`` within ``max_iterations``.
    n_evaluations : int
        Cost evaluations used by the minimiser (one per iteration of Brent's method, plus
        the first) [-].
    coeffs_x, coeffs_y : ndarray, shape (6,)
        ``[a0, a1, a2, a3, b1, b2]`` of eq. (15) for x and y at ``tau_f_s`` [m]; evaluate them
        with :func:`evaluate_candidate`.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (15)-(32).
    """

    tau_f_s: float
    time_s: FloatArray
    x_m: FloatArray
    y_m: FloatArray
    psi_rad: FloatArray
    psidot_radps: FloatArray
    total_time_s: float
    required_time_s: float
    cost: float
    feasible: bool
    converged: bool
    n_evaluations: int
    coeffs_x: FloatArray
    coeffs_y: FloatArray

    def __post_init__(self) -> None:
        node_fields = ("time_s", "x_m", "y_m", "psi_rad", "psidot_radps")
        for name in (*node_fields, "coeffs_x", "coeffs_y"):
            arr = np.array(getattr(self, name), dtype=np.float64)  # private, read-only copy
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        n = self.time_s.shape
        if len(n) != 1 or n[0] < 2:
            raise ParameterError("time_s", f"expected shape (N,) with N >= 2 [s], got {n}")
        for name in node_fields[1:]:
            if getattr(self, name).shape != n:
                raise ParameterError(
                    name, f"expected shape {n} like time_s, got {getattr(self, name).shape}"
                )
        for name in ("coeffs_x", "coeffs_y"):
            if getattr(self, name).shape != (6,):
                raise ParameterError(
                    name, f"expected shape (6,) [m], got {getattr(self, name).shape}"
                )
        if not np.all(np.diff(self.time_s) > 0.0):
            raise ParameterError("time_s", "expected strictly increasing node times [s]")
        _require_positive("tau_f_s", self.tau_f_s, "s")

    @property
    def peak_psidot_radps(self) -> float:
        """Largest planned ``|psidot|`` over nodes 1..N-1 (excludes the initial rate) [rad/s]."""
        return float(np.max(np.abs(self.psidot_radps[1:])))

    @property
    def time_error_s(self) -> float:
        """``total_time_s - required_time_s`` [s]."""
        return self.total_time_s - self.required_time_s

    def heading_command_rad(self, t_s: float | ArrayLike) -> float | FloatArray:
        """Planned heading at a time since the start of this plan.

        Linear interpolation of ``psi_rad`` over ``time_s``; before 0 it is the start heading
        and beyond ``total_time_s`` it stays at the final heading (upwind, -pi for a left turn
        from 0), which is the FA heading.

        Parameters
        ----------
        t_s : float or array_like
            Time since the state the plan was solved from [s].

        Returns
        -------
        float or ndarray
            Heading command in the target frame, not wrapped [rad]; same shape as ``t_s``.
        """
        out = np.interp(np.asarray(t_s, dtype=float), self.time_s, self.psi_rad)
        if np.ndim(out) == 0:
            return float(out)
        return np.asarray(out, dtype=np.float64)


def solve_final_turn(
    *,
    x0_m: float,
    y0_m: float,
    psi0_rad: float,
    psidot0_radps: float,
    W_mps: float,
    Vh_mps: float,
    xf_m: float,
    required_time_s: float,
    settings: IdvdSettings = IdvdSettings(),  # frozen, so a shared default is safe
) -> FinalTurn:
    """Plan the optimal final turn from the current state to the FA point.

    Boundary conditions (16)-(17): start at ``(x0, y0)`` with ground velocity
    ``(-W + Vh cos psi0, Vh sin psi0)`` and acceleration
    ``(-psidot0 Vh sin psi0, psidot0 Vh cos psi0)``; end at ``(xf, 0)`` with velocity
    ``(-W - Vh, 0)`` (flying upwind, ``psi = -pi``) and zero acceleration. ``tau_f`` is found
    by Brent's bounded minimisation (golden section with parabolic interpolation,
    :func:`~dropsim.gnc.idvd_search.bounded_minimum`) of the cost (31)-(32) over
    ``[bracket_lo, bracket_hi] * required_time_s``.

    Parameters
    ----------
    x0_m, y0_m : float
        Current position in the target frame [m].
    psi0_rad : float
        Current heading in the target frame [rad]; the planned headings continue from it
        without wrapping.
    psidot0_radps : float
        Current yaw rate [rad/s] (0 at the TIP when arriving on a straight leg).
    W_mps : float
        Signed target-frame wind estimate (negative: air moving towards +x) [m/s].
    Vh_mps : float
        Horizontal airspeed estimate, > 0 [m/s].
    xf_m : float
        Target-frame x of the FA point [m], e.g. from :func:`fa_point_x_m`.
    required_time_s : float
        Time in which the turn must reach the FA point, > 0 [s]: ``Tturn`` at the TIP, the
        remaining time of eq. (10) (:func:`remaining_turn_time_s`) on later updates.
    settings : IdvdSettings, optional
        Solver settings.

    Returns
    -------
    FinalTurn
        The plan. It is returned even when infeasible (the yaw-rate limit can then cost
        timing, as in the W = -7.7 m/s case); check ``feasible``.

    Raises
    ------
    ValueError
        If an argument is not finite, ``Vh_mps <= 0`` or ``required_time_s <= 0``.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (15)-(32); Forsythe, Malcolm & Moler (1977), ``fmin``.
    """
    for name, value, unit in (
        ("x0_m", x0_m, "m"),
        ("y0_m", y0_m, "m"),
        ("psi0_rad", psi0_rad, "rad"),
        ("psidot0_radps", psidot0_radps, "rad/s"),
        ("W_mps", W_mps, "m/s"),
        ("xf_m", xf_m, "m"),
    ):
        _require_finite(name, value, unit)
    _require_positive("Vh_mps", Vh_mps, "m/s")
    _require_positive("required_time_s", required_time_s, "s")

    c0, s0 = math.cos(psi0_rad), math.sin(psi0_rad)
    bc_x = (x0_m, -W_mps + Vh_mps * c0, -psidot0_radps * Vh_mps * s0, xf_m, -W_mps - Vh_mps, 0.0)
    bc_y = (y0_m, Vh_mps * s0, psidot0_radps * Vh_mps * c0, 0.0, 0.0, 0.0)
    problem = _Problem(
        bc_x=bc_x,
        bc_y=bc_y,
        psi0=psi0_rad,
        W=W_mps,
        Vh=Vh_mps,
        required_time=required_time_s,
        settings=settings,
    )
    res = problem.minimize(
        settings.bracket_lo * required_time_s,
        settings.bracket_hi * required_time_s,
        settings.xtol_s,
        settings.max_iterations,
    )
    tau_f = float(res.x)

    times, psis, rates, peak = problem.trace(tau_f)
    total = times[-1]
    phi, _ = _basis(settings.n_nodes)
    coeffs_x = coefficients(*bc_x, tau_f)
    coeffs_y = coefficients(*bc_y, tau_f)
    time_error = total - required_time_s
    feasible = (
        peak <= settings.psidot_max_radps + settings.psidot_margin_radps
        and abs(time_error) <= settings.time_tol_s
    )
    return FinalTurn(
        tau_f_s=tau_f,
        time_s=np.array([0.0, *times]),
        x_m=_fixed_order.matvec(phi, coeffs_x),
        y_m=_fixed_order.matvec(phi, coeffs_y),
        psi_rad=np.array([psi0_rad, *psis]),
        psidot_radps=np.array([psidot0_radps, *rates]),
        total_time_s=total,
        required_time_s=required_time_s,
        cost=float(res.fun),
        feasible=bool(feasible),
        converged=res.status == 0,
        n_evaluations=res.n_evaluations,
        coeffs_x=coeffs_x,
        coeffs_y=coeffs_y,
    )
