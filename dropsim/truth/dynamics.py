"""6-DoF parafoil-and-payload dynamics with apparent mass, RK4 propagation, trim, linearisation.

State layout (12 floats, float64), the same everywhere in dropsim::

    [north_m, east_m, down_m, phi, theta, psi, u, v, w, p, q, r]

NED position of the mass centre [m]; 3-2-1 Euler angles [rad]; inertial velocity in body axes
[m/s]; body rates [rad/s]. The control is the normalised asymmetric brake
``delta_a / d`` in [-1, 1] (positive turns right). Wind is the air velocity in NED [m/s].

The equations are those of ``docs/model/plant.md#equations-of-motion``. Two evaluations exist:

* :func:`rhs_reference` writes them in matrix form with numpy, readable against the docs page;
* a compiled scalar version (numba, on-disk cache) used by :class:`Plant` for propagation,
  which costs well under a microsecond per call instead of tens of microseconds. The two agree
  to round-off (tested to 1e-12).

References
----------
Slegers & Yakimenko (2011), section 5 and Appendix 2; Slegers, Beyer & Costello, JGCD 31(3)
2008 (the model's source); docs/model/plant.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import NDArray

from dropsim.truth.parafoil import ParafoilParams, skew

FloatArray = NDArray[np.float64]

N_STATES = 12
#: Indices into the state vector.
IX_N, IX_E, IX_D, IX_PHI, IX_THETA, IX_PSI, IX_U, IX_V, IX_W, IX_P, IX_Q, IX_R = range(12)
#: Smallest airspeed used in the rate-damping scalings b/(2 Va), c/(2 Va) [m/s].
MIN_AIRSPEED_MPS = 0.5

# Layout of the packed parameter vector given to the compiled kernels.
_P_SCALARS = 22  # m S b c rho g CD0 CDa2 CYb CL0 CLa Cm0 Cma Cmq Clb Clp Clr Clda Cnb Cnp Cnr Cnda
_P_RBM = _P_SCALARS
_P_IAM = _P_RBM + 3
_P_IROT = _P_IAM + 9
_P_MINV = _P_IROT + 9
_P_EXACT = _P_MINV + 36
_P_SIZE = _P_EXACT + 1


@dataclass(frozen=True)
class WindTable:
    """Piecewise-linear horizontal wind against altitude (held constant outside the table).

    Parameters
    ----------
    altitude_m : ndarray, shape (n,)
        Strictly increasing altitudes above the ground [m].
    north_mps, east_mps : ndarray, shape (n,)
        Air velocity components, NED, the direction the air moves towards [m/s].
    """

    altitude_m: FloatArray
    north_mps: FloatArray
    east_mps: FloatArray

    def __post_init__(self) -> None:
        for name in ("altitude_m", "north_mps", "east_mps"):
            arr = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if arr.ndim != 1 or arr.size == 0:
                raise ValueError(f"{name}: expected a non-empty 1-D array")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: expected finite values")
            object.__setattr__(self, name, arr)
        if not (self.altitude_m.size == self.north_mps.size == self.east_mps.size):
            raise ValueError("altitude_m, north_mps, east_mps: expected arrays of equal length")
        if np.any(np.diff(self.altitude_m) <= 0.0):
            raise ValueError("altitude_m: expected strictly increasing altitudes")

    @classmethod
    def uniform(cls, north_mps: float, east_mps: float) -> WindTable:
        """A wind that is the same at every altitude [m/s]."""
        return cls(np.array([0.0]), np.array([north_mps]), np.array([east_mps]))

    def at(self, altitude_m: float) -> tuple[float, float]:
        """Wind (north, east) at an altitude [m/s]."""
        return (
            float(np.interp(altitude_m, self.altitude_m, self.north_mps)),
            float(np.interp(altitude_m, self.altitude_m, self.east_mps)),
        )


@dataclass(frozen=True)
class DensityTable:
    """Piecewise-linear air density against altitude above the ground (held constant outside
    the table), the plant's per-step density input.

    Parameters
    ----------
    altitude_m : ndarray, shape (n,)
        Strictly increasing altitudes above the ground [m].
    density_kgpm3 : ndarray, shape (n,)
        Air density [kg/m^3] (> 0).
    """

    altitude_m: FloatArray
    density_kgpm3: FloatArray

    def __post_init__(self) -> None:
        for name in ("altitude_m", "density_kgpm3"):
            arr = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
                raise ValueError(f"{name}: expected a non-empty 1-D array of finite values")
            object.__setattr__(self, name, arr)
        if self.altitude_m.size != self.density_kgpm3.size:
            raise ValueError("altitude_m, density_kgpm3: expected arrays of equal length")
        if np.any(np.diff(self.altitude_m) <= 0.0):
            raise ValueError("altitude_m: expected strictly increasing altitudes")
        if np.any(self.density_kgpm3 <= 0.0):
            raise ValueError("density_kgpm3: expected > 0 kg/m^3")

    @classmethod
    def constant(cls, density_kgpm3: float) -> DensityTable:
        """The same density at every altitude [kg/m^3] (the paper's 1.225)."""
        return cls(np.array([0.0]), np.array([float(density_kgpm3)]))

    def at(self, altitude_m: float) -> float:
        """Density at an altitude above the ground [kg/m^3]."""
        return float(np.interp(altitude_m, self.altitude_m, self.density_kgpm3))


def pack_params(params: ParafoilParams) -> FloatArray:
    """Flatten the parameters and the inverted mass matrix for the compiled kernels."""
    p = params
    out = np.empty(_P_SIZE)
    out[:_P_SCALARS] = [
        p.mass_kg, p.canopy_area_m2, p.span_m, p.chord_m, p.air_density_kgpm3, p.gravity_mps2,
        p.CD0, p.CDa2, p.CYb, p.CL0, p.CLa, p.Cm0, p.Cma, p.Cmq,
        p.Clb, p.Clp, p.Clr, p.Clda, p.Cnb, p.Cnp, p.Cnr, p.Cnda,
    ]  # fmt: skip
    out[_P_RBM:_P_IAM] = p.r_bm_m()
    out[_P_IAM:_P_IROT] = p.apparent_mass_kg().ravel()
    out[_P_IROT:_P_MINV] = (p.inertia_kgm2() + p.apparent_inertia_kgm2()).ravel()
    out[_P_MINV:_P_EXACT] = np.linalg.inv(p.mass_matrix()).ravel()
    out[_P_EXACT] = 1.0 if p.exact_wind_apparent_mass else 0.0
    return out


# ---------------------------------------------------------------------------------------------
# Readable reference (numpy, matrix form)
# ---------------------------------------------------------------------------------------------


def aero_angles(v_air_body_mps: FloatArray) -> tuple[float, float, float]:
    """Airspeed [m/s], angle of attack and sideslip [rad] from the body-axis air velocity."""
    va = float(np.linalg.norm(v_air_body_mps))
    alpha = math.atan2(v_air_body_mps[2], v_air_body_mps[0])
    beta = math.asin(max(-1.0, min(1.0, v_air_body_mps[1] / max(va, 1e-12))))
    return va, alpha, beta


def rhs_reference(
    state: FloatArray,
    delta_a: float,
    wind_ned_mps: FloatArray,
    params: ParafoilParams,
    air_density_kgpm3: float | None = None,
) -> FloatArray:
    """Time derivative of the state, written in the matrix form of docs/model/plant.md#mass-matrix.

    Parameters
    ----------
    state : ndarray, shape (12,)
        Plant state (module docstring layout).
    delta_a : float
        Normalised asymmetric brake delta_a / d [-], clipped to [-1, 1].
    wind_ned_mps : ndarray, shape (3,)
        Air velocity at the mass centre, NED [m/s].
    params : ParafoilParams

    Returns
    -------
    ndarray, shape (12,)
    """
    p = params
    phi, theta, psi = state[3:6]
    vel = state[6:9]
    omega = state[9:12]
    da = min(1.0, max(-1.0, delta_a))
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
    va, alpha, beta = aero_angles(v_air)
    rho = p.air_density_kgpm3 if air_density_kgpm3 is None else air_density_kgpm3
    qbar = 0.5 * rho * va**2
    ca, sa, cb, sb = math.cos(alpha), math.sin(alpha), math.cos(beta), math.sin(beta)
    cl = p.CL0 + p.CLa * alpha  # MODEL 3.3
    cd = p.CD0 + p.CDa2 * alpha**2
    cy = -p.CYb * beta
    x_w = np.array([ca * cb, sb, sa * cb])
    y_w = np.array([-ca * sb, cb, -sa * sb])
    z_w = np.array([-sa, 0.0, ca])
    f_aero = qbar * p.canopy_area_m2 * (-cd * x_w + cy * y_w - cl * z_w)
    vd = max(va, MIN_AIRSPEED_MPS)
    m_aero = (
        qbar
        * p.canopy_area_m2
        * np.array(  # MODEL 3.4
            [
                p.span_m
                * (
                    p.Clb * beta
                    + p.span_m / (2 * vd) * (p.Clp * omega[0] + p.Clr * omega[2])
                    + p.Clda * da
                ),
                p.chord_m * (p.Cm0 + p.Cma * alpha + p.chord_m / (2 * vd) * p.Cmq * omega[1]),
                p.span_m
                * (
                    p.Cnb * beta
                    + p.span_m / (2 * vd) * (p.Cnp * omega[0] + p.Cnr * omega[2])
                    + p.Cnda * da
                ),
            ]
        )
    )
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


@numba.njit(cache=True, fastmath=False)
def _rhs_kernel(
    x: FloatArray, da: float, wn: float, we: float, rho: float, P: FloatArray, out: FloatArray
) -> None:
    m, S, b, c, g = P[0], P[1], P[2], P[3], P[5]  # P[4]: the vehicle's density, unused here
    phi, theta, psi = x[3], x[4], x[5]
    u, v, w, p, q, r = x[6], x[7], x[8], x[9], x[10], x[11]
    if da > 1.0:
        da = 1.0
    elif da < -1.0:
        da = -1.0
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
    Va = math.sqrt(ua * ua + va_ * va_ + wa * wa)
    alpha = math.atan2(wa, ua)
    sbeta = va_ / Va if Va > 1e-12 else 0.0
    if sbeta > 1.0:
        sbeta = 1.0
    elif sbeta < -1.0:
        sbeta = -1.0
    beta = math.asin(sbeta)
    qS = 0.5 * rho * Va * Va * S
    ca, sa, cb = math.cos(alpha), math.sin(alpha), math.cos(beta)
    sb = sbeta
    CL = P[9] + P[10] * alpha
    CD = P[6] + P[7] * alpha * alpha
    CY = -P[8] * beta
    fx = qS * (-CD * ca * cb - CY * ca * sb + CL * sa)
    fy = qS * (-CD * sb + CY * cb)
    fz = qS * (-CD * sa * cb - CY * sa * sb - CL * ca)
    vd = Va if Va > MIN_AIRSPEED_MPS else MIN_AIRSPEED_MPS
    mx = qS * b * (P[14] * beta + b / (2.0 * vd) * (P[15] * p + P[16] * r) + P[17] * da)
    my = qS * c * (P[11] + P[12] * alpha + c / (2.0 * vd) * P[13] * q)
    mz = qS * b * (P[18] * beta + b / (2.0 * vd) * (P[19] * p + P[20] * r) + P[21] * da)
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
    # docs/model/plant.md#exact-wind-apparent-mass: -I_AM (omega x W_body) and its moment
    if P[_P_EXACT] != 0.0:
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
        k = _P_MINV + 6 * i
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


@numba.njit(cache=True)
def _propagate_kernel(
    x0: FloatArray,
    da: float,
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
    n = x0.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    xs = np.empty(n)
    x = x0.copy()
    out[0, :] = x
    for step in range(n_steps):
        h = -x[2]
        rho = np.interp(h, ralt, rhot)
        _rhs_kernel(x, da, np.interp(h, alt, wnt), np.interp(h, alt, wet), rho, P, k1)
        for i in range(n):
            xs[i] = x[i] + 0.5 * dt * k1[i]
        h = -xs[2]
        rho = np.interp(h, ralt, rhot)
        _rhs_kernel(xs, da, np.interp(h, alt, wnt), np.interp(h, alt, wet), rho, P, k2)
        for i in range(n):
            xs[i] = x[i] + 0.5 * dt * k2[i]
        h = -xs[2]
        rho = np.interp(h, ralt, rhot)
        _rhs_kernel(xs, da, np.interp(h, alt, wnt), np.interp(h, alt, wet), rho, P, k3)
        for i in range(n):
            xs[i] = x[i] + dt * k3[i]
        h = -xs[2]
        rho = np.interp(h, ralt, rhot)
        _rhs_kernel(xs, da, np.interp(h, alt, wnt), np.interp(h, alt, wet), rho, P, k4)
        for i in range(n):
            x[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        out[step + 1, :] = x
        if x[2] >= 0.0:  # reached the ground
            return step + 1
    return n_steps


@dataclass(frozen=True)
class Trim:
    """Steady straight glide (delta_a = 0, still air).

    Attributes
    ----------
    state : ndarray, shape (12,)  trim state at the origin, heading north
    Vh_mps, Vv_mps : horizontal speed and sink rate [m/s]
    airspeed_mps : |V_a| [m/s]
    alpha_rad, theta_rad : angle of attack and pitch [rad]
    glide_ratio : Vh / Vv [-]
    """

    state: FloatArray
    Vh_mps: float
    Vv_mps: float
    airspeed_mps: float
    alpha_rad: float
    theta_rad: float
    glide_ratio: float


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
        air_density_kgpm3: float | None = None,
    ) -> FloatArray:
        """State derivative from the compiled kernel (same as :func:`rhs_reference`).

        ``air_density_kgpm3`` (``None``: the vehicle's ``air_density_kgpm3``) is the density
        at the state's altitude [kg/m^3].
        """
        out = np.empty(N_STATES)
        x = np.ascontiguousarray(state, dtype=np.float64)
        rho = self.params.air_density_kgpm3 if air_density_kgpm3 is None else air_density_kgpm3
        _rhs_kernel(x, float(delta_a), float(wind_ned_mps[0]), float(wind_ned_mps[1]),
                    float(rho), self._packed, out)  # fmt: skip
        return out

    def propagate(
        self,
        state: FloatArray,
        delta_a: float,
        n_steps: int,
        dt_s: float,
        wind: WindTable,
        out: FloatArray | None = None,
        density: DensityTable | None = None,
    ) -> tuple[FloatArray, int]:
        """Advance with fixed-step RK4 under a constant brake command.

        Stops early, after the step on which the mass centre reaches the ground (down >= 0).

        Parameters
        ----------
        state : ndarray, shape (12,)
        delta_a : float
            Normalised brake delta_a / d, held over the interval (clipped to [-1, 1]).
        n_steps : int
            Number of RK4 steps.
        dt_s : float
            Step [s] (the paper: 0.05 s; docs/model/plant.md#integration gives the stability
            margin).
        wind : WindTable
            Wind as a function of altitude, evaluated at each RK4 stage.
        out : ndarray, shape (>= n_steps + 1, 12), optional
            Buffer to write into (avoids an allocation per call).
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
        rho = self._density if density is None else density
        n_done = _propagate_kernel(
            np.ascontiguousarray(state, dtype=np.float64), float(delta_a), int(n_steps),
            float(dt_s), wind.altitude_m, wind.north_mps, wind.east_mps, rho.altitude_m,
            rho.density_kgpm3, self._packed, out,
        )  # fmt: skip
        return out, int(n_done)


def trim(params: ParafoilParams) -> Trim:
    """Solve the steady straight glide in still air (delta_a = 0).

    Unknowns u, w, theta with phi = v = p = q = r = 0; equations u_dot = w_dot = q_dot = 0.
    """
    zero_wind = np.zeros(3)

    def residual(z: FloatArray) -> FloatArray:
        x = np.zeros(N_STATES)
        x[IX_U], x[IX_W], x[IX_THETA] = z
        d = rhs_reference(x, 0.0, zero_wind, params)
        return np.array([d[IX_U], d[IX_W], d[IX_Q]])

    sol = scipy.optimize.root(residual, np.array([6.6, 3.5, 0.0]), tol=1e-13)
    if not sol.success:
        raise RuntimeError(f"trim did not converge: {sol.message}")
    x = np.zeros(N_STATES)
    x[IX_U], x[IX_W], x[IX_THETA] = sol.x
    d = rhs_reference(x, 0.0, zero_wind, params)
    vh = math.hypot(d[IX_N], d[IX_E])
    vv = d[IX_D]
    return Trim(
        state=x,
        Vh_mps=vh,
        Vv_mps=vv,
        airspeed_mps=math.hypot(x[IX_U], x[IX_W]),
        alpha_rad=math.atan2(x[IX_W], x[IX_U]),
        theta_rad=float(x[IX_THETA]),
        glide_ratio=vh / vv,
    )


@dataclass(frozen=True)
class SteadyTurn:
    """A steady turn at constant brake in still air (averaged over the last seconds)."""

    delta_a: float
    turn_rate_radps: float
    radius_m: float
    Vh_mps: float
    sink_rate_mps: float
    bank_rad: float
    sideslip_rad: float


def steady_turn(
    params: ParafoilParams, delta_a: float, duration_s: float = 60.0, dt_s: float = 0.05
) -> SteadyTurn:
    """Fly ``duration_s`` from trim at a constant brake and measure the settled turn.

    The rates are averaged over the last 10 s of the run (the yaw-rate response settles in
    well under a second, docs/model/plant.md#steady-turns, the lateral oscillation in about 4 s).
    """
    plant = Plant(params)
    x0 = trim(params).state.copy()
    x0[IX_D] = -1.0e5  # keep clear of the ground
    n = round(duration_s / dt_s)
    states, _ = plant.propagate(x0, delta_a, n, dt_s, WindTable.uniform(0.0, 0.0))
    tail = states[-round(10.0 / dt_s) :]
    psi = np.unwrap(tail[:, IX_PSI])
    rate = (psi[-1] - psi[0]) / (dt_s * (len(tail) - 1))
    d = np.array([plant.rhs(s, delta_a, np.zeros(3)) for s in tail])
    vh = float(np.mean(np.hypot(d[:, IX_N], d[:, IX_E])))
    vv = float(np.mean(d[:, IX_D]))
    x_end = tail[-1]
    va = x_end[IX_U : IX_W + 1]
    return SteadyTurn(
        delta_a=delta_a,
        turn_rate_radps=float(rate),
        radius_m=vh / abs(rate) if rate != 0 else math.inf,
        Vh_mps=vh,
        sink_rate_mps=vv,
        bank_rad=float(np.mean(tail[:, IX_PHI])),
        sideslip_rad=math.asin(va[1] / np.linalg.norm(va)),
    )


def linearize_roll_yaw(
    params: ParafoilParams, sample_time_s: float = 0.5
) -> tuple[FloatArray, FloatArray]:
    """Discrete roll/yaw model [phi, psi, p, r] about the trim, zero-order hold.

    The Jacobian of [phi_dot, psi_dot, p_dot, r_dot] with respect to [phi, psi, p, r, delta_a]
    is taken with u, v, w, theta and q frozen at trim (so Va is constant), as the paper does for
    its eq. (35), then discretised exactly with a zero-order hold.

    Returns
    -------
    Ad : ndarray, shape (4, 4)
    Bd : ndarray, shape (4,)
        Per unit of normalised brake delta_a / d (docs/model/plant.md#linearisation: the paper's B
        is 0.221 times
        this; its input is not delta_a / d).

    References
    ----------
    Slegers & Yakimenko (2011), eq. (35); docs/model/plant.md#linearisation.
    """
    if not sample_time_s > 0.0:
        raise ValueError(f"sample_time_s: expected > 0 s, got {sample_time_s!r}")
    x_trim = trim(params).state
    idx = (IX_PHI, IX_PSI, IX_P, IX_R)
    zero_wind = np.zeros(3)
    jac = np.zeros((4, 5))
    eps = 1e-6
    for j in range(5):
        xp, xm = x_trim.copy(), x_trim.copy()
        dp, dm = 0.0, 0.0
        if j < 4:
            xp[idx[j]] += eps
            xm[idx[j]] -= eps
        else:
            dp, dm = eps, -eps
        fp = rhs_reference(xp, dp, zero_wind, params)
        fm = rhs_reference(xm, dm, zero_wind, params)
        jac[:, j] = (fp[list(idx)] - fm[list(idx)]) / (2 * eps)
    aug = np.zeros((5, 5))
    aug[:4, :] = jac * sample_time_s
    phi = scipy.linalg.expm(aug)
    return phi[:4, :4], phi[:4, 4]


def compiled_kernels_cached() -> bool:
    """Whether numba's on-disk cache holds a current build of every compiled kernel here.

    False means the next call compiles (about 20-60 s, once per install or upgrade). Reads
    numba's cache index (not a public API): anything unexpected counts as cached, so that
    at worst a notice is missing.
    """
    kernels: tuple[Any, ...] = (_rhs_kernel, _propagate_kernel)
    for kernel in kernels:
        try:
            if not kernel._cache._cache_file._load_index():
                return False
        except Exception:
            return True
    return True
