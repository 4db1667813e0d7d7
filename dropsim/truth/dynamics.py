"""6-DoF parafoil-and-payload dynamics with apparent mass and RK4 propagation.

State layout (12 floats, float64), the same everywhere in dropsim::

    [north_m, east_m, down_m, phi, theta, psi, u, v, w, p, q, r]

NED position of the mass centre [m]; 3-2-1 Euler angles [rad]; inertial velocity in body axes
[m/s]; body rates [rad/s]. The control is the normalised asymmetric brake
``delta_a / d`` in [-1, 1] (positive turns right). Wind is the air velocity in NED [m/s].

The equations are those of ``docs/model/plant.md#equations-of-motion``. Two evaluations exist:

* :func:`rhs_reference` writes them in matrix form with numpy, readable against the docs page
  (its products go through BLAS, whose order varies with the CPU: a reference only);
* a compiled scalar version (numba, on-disk cache) used by :class:`Plant` for propagation
  (and by :mod:`dropsim.truth.trim` for the trim and the linearisation), which costs well
  under a microsecond per call instead of tens of microseconds, its operations in a fixed
  order. The two agree to round-off (tested
  to 1e-12).

References
----------
Slegers & Yakimenko (2011), section 5 and Appendix 2; Slegers, Beyer & Costello, JGCD 31(3)
2008 (the model's source); docs/model/plant.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.errors import ParameterError
from dropsim.truth.parafoil import ParafoilParams, skew
from dropsim.truth.plant_inputs import (
    IX_D,
    IX_E,
    IX_N,
    IX_P,
    IX_PHI,
    IX_PSI,
    IX_Q,
    IX_R,
    IX_THETA,
    IX_U,
    IX_V,
    IX_W,
    MIN_AIRSPEED_MPS,
    N_STATES,
    P_EXACT,
    P_MINV,
    P_X,
    X_AERO,
    X_AX,
    X_AZ,
    X_CANOPY,
    X_CDDS,
    X_CG,
    X_CLDS,
    X_CLPHI,
    X_CMDS,
    X_MUNK,
    X_PAY,
    X_PCD0,
    X_PCDA2,
    X_PS,
    X_PX,
    X_PZ,
    X_SG,
    DensityTable,
    WindTable,
    pack_params,
)

FloatArray = NDArray[np.float64]

__all__ = [
    "IX_D", "IX_E", "IX_N", "IX_P", "IX_PHI", "IX_PSI", "IX_Q", "IX_R", "IX_THETA", "IX_U",
    "IX_V", "IX_W", "MIN_AIRSPEED_MPS", "N_STATES", "DensityTable", "Plant", "WindTable",
    "aero_angles", "compiled_kernels_cached", "pack_params", "rhs_reference",
]  # fmt: skip


# ---------------------------------------------------------------------------------------------
# Readable reference (numpy, matrix form)
# ---------------------------------------------------------------------------------------------


def aero_angles(v_air_body_mps: FloatArray) -> tuple[float, float, float]:
    """Airspeed [m/s], angle of attack and sideslip [rad] from the body-axis air velocity.

    Parameters
    ----------
    v_air_body_mps : ndarray, shape (3,)
        Air velocity in body axes (the body's velocity minus the wind) [m/s].
    """
    va = float(np.linalg.norm(v_air_body_mps))
    alpha = math.atan2(v_air_body_mps[2], v_air_body_mps[0])
    beta = math.asin(max(-1.0, min(1.0, v_air_body_mps[1] / max(va, 1e-12))))
    return va, alpha, beta


def rhs_reference(
    state: FloatArray,
    delta_a: float,
    wind_ned_mps: FloatArray,
    params: ParafoilParams,
    delta_s: float = 0.0,
    air_density_kgpm3: float | None = None,
) -> FloatArray:
    """Time derivative of the state, written in the matrix form of docs/model/plant.md#mass-matrix.

    Parameters
    ----------
    state : ndarray, shape (12,)
        Plant state (module docstring layout).
    delta_a : float
        Normalised asymmetric brake delta_a / d [-], right minus left, clipped to [-1, 1].
    wind_ned_mps : ndarray, shape (3,)
        Air velocity at the mass centre, NED [m/s].
    params : ParafoilParams
    delta_s : float
        Normalised symmetric brake delta_s / d [-], clipped to [0, 1] (acts only through
        ``CLds``, ``CDds``, ``Cmds``).
    air_density_kgpm3 : float or None
        Air density [kg/m^3]; None for the vehicle's ``air_density_kgpm3``.

    Returns
    -------
    ndarray, shape (12,)
    """
    p = params
    phi, theta, psi = state[3:6]
    vel = state[6:9]
    omega = state[9:12]
    da = min(1.0, max(-1.0, delta_a))
    ds = min(1.0, max(0.0, delta_s))
    clda, cnda, clds, cdds, cmds = p.brake_derivatives()
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    t_ib = np.array(
        [
            [ct * cp, ct * sp, -st],
            [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
            [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
        ]
    )
    wind_body = t_ib @ np.asarray(wind_ned_mps, dtype=float)
    v_air = vel - wind_body  # MODEL 3.2
    # the air velocity and rates the canopy's coefficients are defined for
    r_aero = p.r_aero_m()
    v_aero = v_air + np.cross(omega, r_aero)
    t_cb = p.canopy_to_body_dcm() if p.aero_axes == "canopy" else np.eye(3)
    v_aero = t_cb @ v_aero
    w_aero = t_cb @ omega
    va, alpha, beta = aero_angles(v_aero)
    rho = p.air_density_kgpm3 if air_density_kgpm3 is None else air_density_kgpm3
    qbar = 0.5 * rho * va**2
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    cl = p.CL0 + p.CLa * alpha + clds * ds  # MODEL 3.3
    cd = p.CD0 + p.CDa2 * alpha**2 + cdds * ds
    cy = -p.CYb * beta
    x_w = np.array([ca * cb, sb, sa * cb])
    y_w = np.array([-ca * sb, cb, -sa * sb])
    z_w = np.array([-sa, 0.0, ca])
    f_aero = qbar * p.canopy_area_m2 * (-cd * x_w + cy * y_w - cl * z_w)
    vd = max(va, MIN_AIRSPEED_MPS)
    pa, qa, ra = w_aero
    m_aero = (
        qbar
        * p.canopy_area_m2
        * np.array(  # MODEL 3.4
            [
                p.span_m
                * (
                    p.Clb * beta
                    + p.span_m / (2 * vd) * (p.Clp * pa + p.Clr * ra)
                    + clda * da
                    + p.Clphi * phi
                ),
                p.chord_m * (p.Cm0 + p.Cma * alpha + p.chord_m / (2 * vd) * p.Cmq * qa + cmds * ds),
                p.span_m
                * (p.Cnb * beta + p.span_m / (2 * vd) * (p.Cnp * pa + p.Cnr * ra) + cnda * da),
            ]
        )
    )
    f_aero = t_cb.T @ f_aero
    m_aero = t_cb.T @ m_aero + np.cross(r_aero, f_aero)
    if p.payload_drag_area_m2 > 0.0:
        r_pay = p.r_payload_m()
        v_pay = v_air + np.cross(omega, r_pay)
        alpha_pay = math.atan2(v_pay[2], v_pay[0])
        cd_pay = p.payload_CD0 + p.payload_CDa2 * alpha_pay**2
        f_pay = -0.5 * rho * p.payload_drag_area_m2 * cd_pay * (np.linalg.norm(v_pay) * v_pay)
        f_aero = f_aero + f_pay
        m_aero = m_aero + np.cross(r_pay, f_pay)
    f_weight = p.mass_kg * p.gravity_mps2 * np.array([-st, sf * ct, cf * ct])  # MODEL 3.5
    i_am = p.apparent_mass_kg()
    r_bm = p.r_bm_m()
    s_w = skew(omega)
    v_m = v_air + np.cross(omega, r_bm)  # MODEL 3.2
    rhs = np.concatenate(  # MODEL 3.7
        [
            f_weight + f_aero - p.mass_kg * s_w @ vel - s_w @ i_am @ v_m,
            m_aero
            - s_w @ (p.inertia_kgm2() + p.apparent_inertia_kgm2()) @ omega
            - skew(r_bm) @ s_w @ i_am @ v_m,
        ]
    )
    if p.munk_moment:  # the apparent mass's Munk moment about its own centre
        rhs[3:] -= np.cross(v_m, i_am @ v_m)
    if p.exact_wind_apparent_mass:  # docs/model/plant.md#exact-wind-apparent-mass
        f_extra = -i_am @ np.cross(omega, wind_body)
        rhs = rhs + np.concatenate([f_extra, np.cross(r_bm, f_extra)])
    acc = np.linalg.solve(p.mass_matrix(), rhs)
    pos_dot = t_ib.T @ vel  # MODEL 3.1
    q, r = omega[1], omega[2]
    euler_dot = np.array(
        [
            omega[0] + (q * sf + r * cf) * math.tan(theta),
            q * cf - r * sf,
            (q * sf + r * cf) / ct,
        ]
    )
    return np.concatenate([pos_dot, euler_dot, acc])


# ---------------------------------------------------------------------------------------------
# Compiled kernels
# ---------------------------------------------------------------------------------------------


# Above the complexity bound of issue 22 (mccabe 15 > 12) on purpose: a compiled kernel, the
# equations of motion with their optional terms in one function, so that numba compiles one
# call per RK4 stage with its operations in a fixed order.
@numba.njit(cache=True, fastmath=False)
def _rhs_kernel(  # noqa: C901 - a numba kernel (above)
    x: FloatArray,
    da: float,
    ds: float,
    wn: float,
    we: float,
    rho: float,
    P: FloatArray,
    out: FloatArray,
) -> None:
    m, S, b, c, g = P[0], P[1], P[2], P[3], P[5]  # P[4]: the vehicle's density, unused here
    phi, theta, psi = x[3], x[4], x[5]
    u, v, w, p, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    X = P_X
    if da > 1.0:
        da = 1.0
    elif da < -1.0:
        da = -1.0
    if ds > 1.0:
        ds = 1.0
    elif ds < 0.0:
        ds = 0.0
    cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    t00, t01, t02 = ct * cp, ct * sp, -st
    t10, t11, t12 = sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct
    t20, t21, t22 = cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct
    # wind and air velocity in body axes (wind horizontal)
    wbx = t00 * wn + t01 * we
    wby = t10 * wn + t11 * we
    wbz = t20 * wn + t21 * we
    ua = u - wbx
    va_ = v - wby
    wa = w - wbz
    # air velocity and rates the coefficients are defined for: at the aerodynamic reference
    # point, in body or canopy axes (ParafoilParams aero_x_m, aero_z_m, aero_axes)
    xa, ya, za = ua, va_, wa
    pa, ra = p, r
    ax, az = P[X + X_AX], P[X + X_AZ]
    if P[X + X_AERO] != 0.0:
        xa = ua + q * az
        ya = va_ + (r * ax - p * az)
        za = wa - q * ax
    canopy = P[X + X_CANOPY] != 0.0
    cg, sg = P[X + X_CG], P[X + X_SG]
    if canopy:
        xa, za = cg * xa - sg * za, sg * xa + cg * za
        pa, ra = cg * p - sg * r, sg * p + cg * r
    Va = math.sqrt(xa * xa + ya * ya + za * za)
    alpha = math.atan2(za, xa)
    sbeta = ya / Va if Va > 1e-12 else 0.0
    if sbeta > 1.0:
        sbeta = 1.0
    elif sbeta < -1.0:
        sbeta = -1.0
    beta = math.asin(sbeta)
    qS = 0.5 * rho * Va * Va * S
    ca, sa, cb = math.cos(alpha), math.sin(alpha), math.cos(beta)
    sb = sbeta
    CL = P[9] + P[10] * alpha + P[X + X_CLDS] * ds
    CD = P[6] + P[7] * alpha * alpha + P[X + X_CDDS] * ds
    CY = -P[8] * beta
    fx = qS * (-CD * ca * cb - CY * ca * sb + CL * sa)
    fy = qS * (-CD * sb + CY * cb)
    fz = qS * (-CD * sa * cb - CY * sa * sb - CL * ca)
    vd = Va if Va > MIN_AIRSPEED_MPS else MIN_AIRSPEED_MPS
    mx = qS * b * (
        P[14] * beta + b / (2.0 * vd) * (P[15] * pa + P[16] * ra) + P[17] * da
        + P[X + X_CLPHI] * phi
    )  # fmt: skip
    my = qS * c * (P[11] + P[12] * alpha + c / (2.0 * vd) * P[13] * q + P[X + X_CMDS] * ds)
    mz = qS * b * (P[18] * beta + b / (2.0 * vd) * (P[19] * pa + P[20] * ra) + P[21] * da)
    if canopy:  # back to body axes
        fx, fz = cg * fx + sg * fz, -sg * fx + cg * fz
        mx, mz = cg * mx + sg * mz, -sg * mx + cg * mz
    if P[X + X_AERO] != 0.0:  # moment of the aerodynamic force about the mass centre
        mx += -az * fy
        my += az * fx - ax * fz
        mz += ax * fy
    if P[X + X_PAY] != 0.0:  # payload drag against the payload's own air velocity
        px_, pz_ = P[X + X_PX], P[X + X_PZ]
        bx = ua + q * pz_
        by = va_ + (r * px_ - p * pz_)
        bz = wa - q * px_
        ab = math.atan2(bz, bx)
        kd = (
            -0.5 * rho * P[X + X_PS] * (P[X + X_PCD0] + P[X + X_PCDA2] * ab * ab)
            * math.sqrt(bx * bx + by * by + bz * bz)
        )  # fmt: skip
        dx, dy, dz = kd * bx, kd * by, kd * bz
        fx += dx
        fy += dy
        fz += dz
        mx += -pz_ * dy
        my += pz_ * dx - px_ * dz
        mz += px_ * dy
    mg = m * g
    fx += -mg * st
    fy += mg * sf * ct
    fz += mg * cf * ct
    rx, ry, rz = P[22], P[23], P[24]
    # v_M = v_air + omega x r_BM
    vmx = ua + (q * rz - r * ry)
    vmy = va_ + (r * rx - p * rz)
    vmz = wa + (p * ry - q * rx)
    # h = I_AM v_M
    hx = P[25] * vmx + P[26] * vmy + P[27] * vmz
    hy = P[28] * vmx + P[29] * vmy + P[30] * vmz
    hz = P[31] * vmx + P[32] * vmy + P[33] * vmz
    # omega x h
    ohx = q * hz - r * hy
    ohy = r * hx - p * hz
    ohz = p * hy - q * hx
    # force equation right-hand side
    e0 = fx - m * (q * w - r * v) - ohx
    e1 = fy - m * (r * u - p * w) - ohy
    e2 = fz - m * (p * v - q * u) - ohz
    # (I_T + I_AI) omega and omega x it
    lx = P[34] * p + P[35] * q + P[36] * r
    ly = P[37] * p + P[38] * q + P[39] * r
    lz = P[40] * p + P[41] * q + P[42] * r
    # moment right-hand side: M_A - omega x L - r_BM x (omega x h)
    e3 = mx - (q * lz - r * ly) - (ry * ohz - rz * ohy)
    e4 = my - (r * lx - p * lz) - (rz * ohx - rx * ohz)
    e5 = mz - (p * ly - q * lx) - (rx * ohy - ry * ohx)
    if P[X + X_MUNK] != 0.0:  # Munk moment -v_M x (I_AM v_M)
        e3 -= vmy * hz - vmz * hy
        e4 -= vmz * hx - vmx * hz
        e5 -= vmx * hy - vmy * hx
    # docs/model/plant.md#exact-wind-apparent-mass: -I_AM (omega x W_body) and its moment
    if P[P_EXACT] != 0.0:
        cx = q * wbz - r * wby
        cy_ = r * wbx - p * wbz
        cz = p * wby - q * wbx
        gx = -(P[25] * cx + P[26] * cy_ + P[27] * cz)
        gy = -(P[28] * cx + P[29] * cy_ + P[30] * cz)
        gz = -(P[31] * cx + P[32] * cy_ + P[33] * cz)
        e0 += gx
        e1 += gy
        e2 += gz
        e3 += ry * gz - rz * gy
        e4 += rz * gx - rx * gz
        e5 += rx * gy - ry * gx
    for i in range(6):
        k = P_MINV + 6 * i
        out[6 + i] = (
            P[k] * e0
            + P[k + 1] * e1
            + P[k + 2] * e2
            + P[k + 3] * e3
            + P[k + 4] * e4
            + P[k + 5] * e5
        )
    out[0] = t00 * u + t10 * v + t20 * w
    out[1] = t01 * u + t11 * v + t21 * w
    out[2] = t02 * u + t12 * v + t22 * w
    qs_rc = q * sf + r * cf
    out[3] = p + qs_rc * st / ct
    out[4] = q * cf - r * sf
    out[5] = qs_rc / ct


# The wind and density lookups of the RK4 stages. They are written into the propagation loop
# (helpers only where they take no array or cannot raise): numba does not inline one compiled
# function into another by itself, and a call, or a function inlined at numba's IR level
# (``inline="always"``) that can raise (a division: ZeroDivisionError), increments and
# decrements the reference count of each array it is given (an atomic operation in numba's
# runtime), which cost more than the lookups' arithmetic (three lookups and a derivative
# made 16 such operations per stage). The floating-point operations are those of
# :func:`_interp`, which is numba's ``np.interp`` for one point.

#: What :func:`_locate` found: the table's value at a node, between two nodes, a NaN.
_AT_NODE, _BETWEEN, _NAN = 0, 1, 2


# Above the complexity bound (13 > 12) on purpose: the holds and the search in one function
# with one exit, which numba inlines without counting references (above).
@numba.njit(cache=True, inline="always")
def _locate(x: float, xp: FloatArray, j: int) -> tuple[int, int]:  # noqa: C901 - (above)
    """Where ``np.interp(x, xp, fp)`` takes its value (``xp`` strictly increasing), its
    search started from the segment ``j`` (any index; the previous stage's).

    Returns ``(i, kind)``: ``_AT_NODE``, ``fp[i]`` (a one-node table, a hold outside the
    table, a node hit exactly); ``_BETWEEN``, between the nodes ``i`` and ``i + 1``
    (:func:`_between`); ``_NAN``, ``x`` itself (``i`` is ``j``). The same cases, in the same
    order, as numba's ``np.interp``. Inside the table the segment, the largest ``i`` with
    ``xp[i] <= x``, has one answer, the one numba's binary search over the whole table
    finds. Along a descent the altitude moves by a fraction of a gust table's 1 m spacing
    per stage, so the guess ``j`` or a neighbour is nearly always the answer; otherwise a
    binary search over the rest of the table.
    """
    n = xp.shape[0]
    i, kind = 0, _AT_NODE  # one exit, no call: numba then drops its counting of xp's references
    if n == 1:
        pass
    elif math.isnan(x):
        i, kind = j, _NAN
    elif x > xp[n - 1]:
        i = n - 1
    elif x < xp[0]:
        pass
    else:
        lo, hi = 0, 0  # a range [lo, hi) to search, when the neighbours are not the answer
        if xp[j] <= x:
            if j + 1 == n or x < xp[j + 1]:
                i = j
            elif j + 2 == n or x < xp[j + 2]:
                i = j + 1
            else:
                lo, hi = j + 3, n  # xp[j + 2] <= x
        elif xp[j - 1] <= x:  # x < xp[j], so j >= 1
            i = j - 1
        else:
            lo, hi = 1, j - 1  # xp[0] <= x < xp[j - 1]
        if lo > 0:
            while lo < hi:  # the first index in [lo, hi) with x < xp[index]
                mid = lo + ((hi - lo) >> 1)
                if x >= xp[mid]:
                    lo = mid + 1
                else:
                    hi = mid
            i = lo - 1
        if i != n - 1 and xp[i] != x:
            kind = _BETWEEN
    return i, kind


@numba.njit(cache=True, inline="always")
def _between(x: float, x0: float, x1: float, f0: float, f1: float) -> float:
    """``np.interp``'s value at ``x0 < x < x1`` between the nodes ``(x0, f0)``, ``(x1, f1)``:
    the slope formed on the fly, and a NaN from one side retried from the other."""
    slope = (f1 - f0) / (x1 - x0)
    res: float = slope * (x - x0) + f0
    if math.isnan(res):
        res = slope * (x - x1) + f1
        if math.isnan(res) and f0 == f1:
            res = f0
    return res


@numba.njit(cache=True)
def _interp(x: float, xp: FloatArray, fp: FloatArray) -> float:
    """``np.interp(x, xp, fp)`` for one point, without allocating (``xp`` strictly increasing).

    The same arithmetic, branch for branch, as numba's ``np.interp`` (itself a facsimile of
    NumPy's ``arr_interp`` for a scalar, where the slope is formed on the fly): held at the
    end values outside the table, a one-point table is its value everywhere, a NaN
    altitude gives NaN, a node hit exactly gives its value, and a NaN from one side is
    retried from the other. :func:`_propagate_kernel` makes the same lookups inline (its
    searches started from the previous stage's segment). Tested equal to ``np.interp``
    and to the plain binary search the plant used before, on edge cases and random
    points (tests/unit/test_wind_interp.py).
    """
    i, kind = _locate(x, xp, 0)
    if kind == _AT_NODE:
        return float(fp[i])
    if kind == _BETWEEN:
        return _between(x, xp[i], xp[i + 1], fp[i], fp[i + 1])
    return x


# Above the complexity bound (16 > 12) on purpose: the lookups are written into the loop
# (above), so that a stage makes no call but the derivative's.
@numba.njit(cache=True)
def _propagate_kernel(  # noqa: C901 - a numba kernel (above)
    x0: FloatArray,
    da_steps: FloatArray,
    ds: float,
    n_steps: int,
    dt: float,
    alt: FloatArray,
    wnt: FloatArray,
    wet: FloatArray,
    ralt: FloatArray,
    rhot: FloatArray,
    P: FloatArray,
    out: FloatArray,
) -> int:
    """RK4 steps from ``x0`` (:meth:`Plant.propagate`), the wind (``alt``, ``wnt``, ``wet``)
    and the density (``ralt``, ``rhot``) interpolated at each stage's altitude as
    :func:`_interp` does; writes ``out[0 .. n_done]`` and returns ``n_done``.

    The four stages are one loop: the derivative ``kd`` of each stage is summed into ``acc``
    as it comes, ``((k1 + 2 k2) + 2 k3) + k4``, the order of the RK4 formula's sum.
    """
    n = x0.shape[0]
    kd = np.empty(n)  # the stage's derivative
    acc = np.empty(n)  # k1 + 2 k2 + 2 k3 + k4, so far
    xs = np.empty(n)  # the stage's state
    x = x0.copy()
    half, sixth = 0.5 * dt, dt / 6.0
    jw = jr = 0  # the tables' segments at the last stage (searches start there)
    out[0, :] = x
    for step in range(n_steps):
        da = da_steps[step]
        for i in range(n):
            xs[i] = x[i]
        for stage in range(4):
            h = -xs[2]
            jr, kind = _locate(h, ralt, jr)
            if kind == _AT_NODE:
                rho = rhot[jr]
            elif kind == _BETWEEN:
                rho = _between(h, ralt[jr], ralt[jr + 1], rhot[jr], rhot[jr + 1])
            else:
                rho = h
            jw, kind = _locate(h, alt, jw)
            if kind == _AT_NODE:
                wn, we = wnt[jw], wet[jw]
            elif kind == _BETWEEN:
                wn = _between(h, alt[jw], alt[jw + 1], wnt[jw], wnt[jw + 1])
                we = _between(h, alt[jw], alt[jw + 1], wet[jw], wet[jw + 1])
            else:
                wn = we = h
            _rhs_kernel(xs, da, ds, wn, we, rho, P, kd)
            if stage == 0:
                for i in range(n):
                    acc[i] = kd[i]
                    xs[i] = x[i] + half * kd[i]
            elif stage == 1:
                for i in range(n):
                    acc[i] = acc[i] + 2.0 * kd[i]
                    xs[i] = x[i] + half * kd[i]
            elif stage == 2:
                for i in range(n):
                    acc[i] = acc[i] + 2.0 * kd[i]
                    xs[i] = x[i] + dt * kd[i]
            else:
                for i in range(n):
                    x[i] = x[i] + sixth * (acc[i] + kd[i])
        out[step + 1, :] = x
        if x[2] >= 0.0:  # reached the ground
            return step + 1
    return n_steps


class Plant:
    """The 6-DoF plant of one parafoil, ready for compiled propagation.

    Parameters
    ----------
    params : ParafoilParams
    """

    def __init__(self, params: ParafoilParams) -> None:
        self.params = params
        self._packed = pack_params(params)
        self._density = DensityTable.constant(params.air_density_kgpm3)

    def rhs(
        self,
        state: FloatArray,
        delta_a: float,
        wind_ned_mps: FloatArray,
        delta_s: float = 0.0,
        air_density_kgpm3: float | None = None,
    ) -> FloatArray:
        """State derivative from the compiled kernel (same as :func:`rhs_reference`).

        ``air_density_kgpm3`` (``None``: the vehicle's ``air_density_kgpm3``) is the density
        at the state's altitude [kg/m^3].
        """
        out = np.empty(N_STATES)
        x = np.ascontiguousarray(state, dtype=np.float64)
        rho = self.params.air_density_kgpm3 if air_density_kgpm3 is None else air_density_kgpm3
        _rhs_kernel(x, float(delta_a), float(delta_s), float(wind_ned_mps[0]),
                    float(wind_ned_mps[1]), float(rho), self._packed, out)  # fmt: skip
        return out

    def propagate(
        self,
        state: FloatArray,
        delta_a: float | FloatArray,
        n_steps: int,
        dt_s: float,
        wind: WindTable,
        out: FloatArray | None = None,
        *,
        delta_s: float = 0.0,
        density: DensityTable | None = None,
    ) -> tuple[FloatArray, int]:
        """Advance with fixed-step RK4 under a brake held over each step.

        Stops early, after the step on which the mass centre reaches the ground (down >= 0).

        Parameters
        ----------
        state : ndarray, shape (12,)
        delta_a : float or ndarray, shape (n_steps,)
            Normalised asymmetric brake delta_a / d (clipped to [-1, 1]): one value held over
            the interval, or the value of each step (a servo's output).
        n_steps : int
            Number of RK4 steps.
        dt_s : float
            Step [s] (the paper: 0.05 s; docs/model/plant.md#integration gives the stability
            margin).
        wind : WindTable
            Wind as a function of altitude, evaluated at each RK4 stage.
        out : ndarray, shape (>= n_steps + 1, 12), optional
            Buffer to write into (avoids an allocation per call).
        delta_s : float
            Normalised symmetric brake delta_s / d, held over the interval ([0, 1]).
        density : DensityTable, optional
            Air density as a function of altitude, evaluated at each RK4 stage like the
            wind (``None``: the vehicle's constant ``air_density_kgpm3``).

        Returns
        -------
        states : ndarray, shape (n_steps + 1, 12)
            ``states[0]`` is the initial state; rows past ``n_done`` are not written.
        n_done : int
            Steps actually taken (< n_steps when the ground was reached).
        """
        if out is None:
            out = np.empty((n_steps + 1, N_STATES))
        if isinstance(delta_a, np.ndarray) and delta_a.ndim == 1:
            da_steps = np.ascontiguousarray(delta_a, dtype=np.float64)
            if da_steps.shape != (int(n_steps),):
                raise ParameterError(
                    "delta_a", f"expected one value per step ({n_steps}), got {da_steps.shape}"
                )
        elif np.ndim(delta_a) == 0:
            da_steps = np.full(int(n_steps), float(delta_a))
        else:
            da_steps = np.ascontiguousarray(delta_a, dtype=np.float64)
            if da_steps.shape != (int(n_steps),):
                raise ParameterError(
                    "delta_a", f"expected one value per step ({n_steps}), got {da_steps.shape}"
                )
        rho = self._density if density is None else density
        n_done = _propagate_kernel(
            np.ascontiguousarray(state, dtype=np.float64), da_steps, float(delta_s),
            int(n_steps), float(dt_s), wind.altitude_m, wind.north_mps, wind.east_mps,
            rho.altitude_m, rho.density_kgpm3, self._packed, out,
        )  # fmt: skip
        return out, int(n_done)

    def stepper(
        self,
        n_steps: int,
        dt_s: float,
        out: FloatArray,
        *,
        delta_s: float = 0.0,
        density: DensityTable | None = None,
    ) -> Callable[[FloatArray, FloatArray, WindTable], int]:
        """:meth:`propagate` for a drop's loop, its fixed arguments checked once here.

        Returns ``step(state, delta_a_steps, wind) -> n_done``, which writes ``out`` as
        :meth:`propagate` does, with the same kernel and so the same values. ``state`` must
        be a contiguous float64 array of 12 and ``delta_a_steps`` one of ``n_steps`` (the
        brake of each step, as the loop holds it); they are not checked again.
        """
        n = int(n_steps)
        if n < 1:
            raise ParameterError("n_steps", f"expected >= 1, got {n_steps!r}")
        if out.dtype != np.float64 or out.ndim != 2 or out.shape[0] < n + 1:
            raise ParameterError("out", f"expected a float64 array of shape ({n + 1}, 12)")
        if out.shape[1] != N_STATES or not out.flags.c_contiguous:
            raise ParameterError(
                "out", f"expected a contiguous float64 array of shape ({n + 1}, 12)"
            )
        rho = self._density if density is None else density
        ds, dt = float(delta_s), float(dt_s)
        ralt, rhot, packed, kernel = (
            rho.altitude_m,
            rho.density_kgpm3,
            self._packed,
            _propagate_kernel,
        )

        def step(state: FloatArray, delta_a_steps: FloatArray, wind: WindTable) -> int:
            return int(
                kernel(state, delta_a_steps, ds, n, dt, wind.altitude_m, wind.north_mps,
                       wind.east_mps, ralt, rhot, packed, out)
            )  # fmt: skip

        return step


def compiled_kernels_cached() -> bool:
    """Whether numba's on-disk cache holds a current build of every compiled kernel here.

    False means the next call compiles (about 20-60 s, once per install or upgrade). Reads
    numba's cache index (not a public API): anything unexpected counts as cached, so that
    at worst a notice is missing.
    """
    kernels: tuple[Any, ...] = (_rhs_kernel, _propagate_kernel)  # (the rest is inlined)
    for kernel in kernels:
        try:
            if not kernel._cache._cache_file._load_index():
                return False
        except Exception:
            return True
    return True
