"""Trim and steady-turn analysis of the 6-DoF plant: the glide, turns, the roll/yaw model.

Built on :class:`dropsim.truth.dynamics.Plant` (its compiled right-hand side and RK4
propagation): the steady straight glide in still air (:func:`trim`, from the wing-loading
guess :func:`trim_guess`), the settled turn at a constant brake (:func:`steady_turn`), the
discrete roll/yaw model the MPC uses (:func:`linearize_roll_yaw`), the lateral stability
margin (:func:`lateral_eigenvalue`) and a vehicle's plausibility warnings
(:func:`vehicle_warnings`).

References
----------
Slegers & Yakimenko (2011), section 5 and eq. (35); docs/model/plant.md#trim.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError
from dropsim.truth import trim_cache
from dropsim.truth.dynamics import Plant
from dropsim.truth.parafoil import ParafoilParams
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
    N_STATES,
    WindTable,
)

FloatArray = NDArray[np.float64]

__all__ = [
    "TRIM_AIRSPEED_RANGE_MPS", "TURN_ATTITUDE_LIMIT_RAD", "SteadyTurn", "Trim", "TrimError",
    "lateral_eigenvalue", "linearize_roll_yaw", "steady_turn", "trim", "trim_guess",
    "vehicle_warnings",
]  # fmt: skip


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


#: Airspeeds a trim glide must fall within to be taken as a plausible parafoil [m/s].
TRIM_AIRSPEED_RANGE_MPS = (3.0, 150.0)
#: Bank or pitch beyond which a steady-turn run counts as diverged [rad] (as in a drop).
TURN_ATTITUDE_LIMIT_RAD = math.radians(80.0)


class TrimError(RuntimeError):
    """A parafoil without a usable steady glide or turn; ``str()`` is one line naming why."""


def trim_guess(params: ParafoilParams, delta_s: float = 0.0) -> FloatArray:
    """Starting point [u, w, theta] of the trim search, from the wing loading.

    The angle of attack where the canopy's pitch moment vanishes, alpha = -Cm0 / Cma, the
    force coefficient there and the weight give the airspeed, V = sqrt(2 m g / (rho S C_R));
    the glide angle is atan(CD / CL). Rounded to 0.1 m/s and 0.01 rad, so that the guess
    (and with it the converged trim, to the last bit) does not move with round-off in the
    parameters; for the paper's system it is the historical 6.6 / 3.5 m/s.

    Parameters
    ----------
    params : ParafoilParams
        The vehicle.
    delta_s : float
        Normalised symmetric brake [-] held in the glide (clipped to [0, 1]).

    Returns
    -------
    ndarray, shape (3,)
        Body-axis velocities u, w [m/s] and pitch theta [rad].
    """
    p = params
    _, _, clds, cdds, cmds = p.brake_derivatives()
    ds = min(1.0, max(0.0, delta_s))
    alpha = min(1.2, max(-0.2, -(p.Cm0 + cmds * ds) / p.Cma))
    return _guess_at(p, alpha, ds, clds, cdds)


def _guess_at(p: ParafoilParams, alpha: float, ds: float, clds: float, cdds: float) -> FloatArray:
    cl = p.CL0 + p.CLa * alpha + clds * ds
    cd = p.CD0 + p.CDa2 * alpha**2 + cdds * ds
    cd += p.payload_drag_area_m2 * (p.payload_CD0 + p.payload_CDa2 * alpha**2) / p.canopy_area_m2
    c_r = max(math.hypot(cl, cd), 0.05)
    v = math.sqrt(2.0 * p.mass_kg * p.gravity_mps2 / (p.air_density_kgpm3 * p.canopy_area_m2 * c_r))
    gamma = math.atan2(cd, cl) if cl > 0.0 else math.pi / 4
    return np.array(
        [round(v * math.cos(alpha), 1), round(v * math.sin(alpha), 1), round(alpha - gamma, 2)]
    )


def trim(params: ParafoilParams, delta_s: float = 0.0, *, store: bool = False) -> Trim:
    """Solve the steady straight glide in still air (delta_a = 0).

    Unknowns u, w, theta with phi = v = p = q = r = 0; equations u_dot = w_dot = q_dot = 0.
    The search starts from :func:`trim_guess` and, should that fail, from the same wing
    loading at angles of attack from -6 to 63 deg. A solution stored in
    :mod:`dropsim.truth.trim_cache` (on disk, keyed by the exact parameters, the code and
    the environment) is used instead of searching; everything else is computed from it
    each time.

    Parameters
    ----------
    params : ParafoilParams
    delta_s : float
        Normalised symmetric brake [-] held in the glide.
    store : bool
        Also store a solution searched here in the cache (for the vehicles a scenario
        names, which every process of its campaigns trims; not for one drop's vehicle).

    Raises
    ------
    TrimError
        No converged glide, an airspeed outside :data:`TRIM_AIRSPEED_RANGE_MPS`, a climbing
        glide, or a pitch trim that is unstable (a longitudinal eigenvalue with a positive
        real part).
    """
    zero_wind = np.zeros(3)
    plant = Plant(
        params
    )  # the compiled right-hand side: no BLAS, the order of its operations fixed
    cache_key = trim_cache.key(params, delta_s)
    solution = trim_cache.load(cache_key)
    if solution is None:
        solution = _solve_glide(params, delta_s, plant)
        if store:
            trim_cache.store(cache_key, solution)
    x = np.zeros(N_STATES)
    x[IX_U], x[IX_W], x[IX_THETA] = solution
    d = plant.rhs(x, 0.0, zero_wind, delta_s)
    vh = math.hypot(d[IX_N], d[IX_E])
    vv = d[IX_D]
    va = math.hypot(x[IX_U], x[IX_W])
    low, high = TRIM_AIRSPEED_RANGE_MPS
    if not low <= va <= high:
        raise TrimError(
            f"trim airspeed {va:.3g} m/s is outside the plausible {low:g}-{high:g} m/s "
            "(check mass, canopy area and the lift and drag coefficients)"
        )
    if not vv > 0.0:
        raise TrimError(
            f"the trim glide climbs (sink rate {vv:.3g} m/s): no parafoil can; check CD0, "
            "CL0 and CLa"
        )
    jac = _jacobian(plant, x, (IX_U, IX_W, IX_Q, IX_THETA), delta_s, scaled_step=True)
    if not _fixed_order.eigenvalues_left_of(jac, 1e-6):
        worst = _fixed_order.spectral_abscissa(jac)
        raise TrimError(
            f"the pitch trim is unstable (longitudinal eigenvalue with real part {worst:.3g} "
            "1/s > 0): check Cma, Cmq and the aerodynamic reference point"
        )
    return Trim(
        state=x,
        Vh_mps=vh,
        Vv_mps=vv,
        airspeed_mps=va,
        alpha_rad=math.atan2(x[IX_W], x[IX_U]),
        theta_rad=float(x[IX_THETA]),
        glide_ratio=vh / vv,
    )


def _solve_glide(
    params: ParafoilParams, delta_s: float, plant: Plant
) -> tuple[float, float, float]:
    """The root search of :func:`trim`: u [m/s], w [m/s], theta [rad] of the glide."""
    import scipy.optimize  # here, not at the top: a solved trim is usually in trim_cache

    zero_wind = np.zeros(3)

    def residual(z: FloatArray) -> FloatArray:
        x = np.zeros(N_STATES)
        x[IX_U], x[IX_W], x[IX_THETA] = z
        d = plant.rhs(x, 0.0, zero_wind, delta_s)
        return np.array([d[IX_U], d[IX_W], d[IX_Q]])

    _, _, clds, cdds, _ = params.brake_derivatives()
    ds = min(1.0, max(0.0, delta_s))
    starts = [trim_guess(params, delta_s)]
    starts += [_guess_at(params, a, ds, clds, cdds) for a in np.arange(-0.1, 1.15, 0.1)]
    for start in starts:
        with np.errstate(all="ignore"):
            candidate = scipy.optimize.root(residual, start, tol=1e-13)
        if (
            candidate.success
            and np.all(np.isfinite(candidate.x))
            and np.max(np.abs(candidate.fun)) < 1e-8
            and candidate.x[0] > 0.0
            and abs(candidate.x[2]) < math.pi / 2
        ):
            u, w, theta = (float(v) for v in candidate.x)
            return u, w, theta
    raise TrimError(
        f"trim did not converge: no steady glide found from {len(starts)} starting points "
        "(wing-loading guess and alpha from -6 to 63 deg)"
    )


def _jacobian(
    plant: Plant,
    x_trim: FloatArray,
    idx: tuple[int, ...],
    delta_s: float = 0.0,
    *,
    scaled_step: bool = False,
    with_brake: bool = False,
) -> FloatArray:
    """Central-difference Jacobian of the derivatives ``idx`` with respect to the states
    ``idx`` (and, ``with_brake``, the asymmetric brake as a last column) at a trim, still air.

    Steps of 1e-6 (times ``max(1, |x|)`` with ``scaled_step``), the compiled right-hand side.
    """
    zero_wind = np.zeros(3)
    rows = list(idx)
    jac = np.zeros((len(idx), len(idx) + (1 if with_brake else 0)))
    for j in range(jac.shape[1]):
        xp, xm = x_trim.copy(), x_trim.copy()
        dp, dm = 0.0, 0.0
        if j < len(idx):
            k = idx[j]
            eps = 1e-6 * max(1.0, abs(x_trim[k])) if scaled_step else 1e-6
            xp[k] += eps
            xm[k] -= eps
        else:
            eps = 1e-6
            dp, dm = eps, -eps
        fp = plant.rhs(xp, dp, zero_wind, delta_s)
        fm = plant.rhs(xm, dm, zero_wind, delta_s)
        jac[:, j] = (fp[rows] - fm[rows]) / (2 * eps)
    return jac


@dataclass(frozen=True)
class SteadyTurn:
    """A steady turn at constant brake in still air (averaged over the last seconds).

    Attributes
    ----------
    delta_a : float
        Normalised asymmetric brake delta_a / d held [-] (positive turns right).
    turn_rate_radps : float
        Heading rate [rad/s] (positive to the right).
    radius_m : float
        Turn radius Vh / |rate| [m] (infinite without a turn).
    Vh_mps : float
        Horizontal speed [m/s].
    sink_rate_mps : float
        Sink rate [m/s] (positive down).
    bank_rad : float
        Mean bank angle phi [rad].
    sideslip_rad : float
        Sideslip angle at the end of the run [rad].
    """

    delta_a: float
    turn_rate_radps: float
    radius_m: float
    Vh_mps: float
    sink_rate_mps: float
    bank_rad: float
    sideslip_rad: float


def steady_turn(
    params: ParafoilParams,
    delta_a: float,
    duration_s: float = 60.0,
    dt_s: float = 0.05,
    *,
    delta_s: float = 0.0,
) -> SteadyTurn:
    """Fly ``duration_s`` from trim at a constant brake and measure the settled turn.

    The rates are averaged over the last 10 s of the run (the yaw-rate response settles in
    well under a second, docs/model/plant.md#steady-turns, the lateral oscillation in about 4 s).

    Parameters
    ----------
    params : ParafoilParams
        The vehicle.
    delta_a : float
        Normalised asymmetric brake delta_a / d held over the run [-].
    duration_s : float
        Length of the run [s]; its last 10 s are averaged.
    dt_s : float
        RK4 step [s].
    delta_s : float
        Normalised symmetric brake delta_s / d held over the run [-].

    Returns
    -------
    SteadyTurn
        The settled turn.

    Raises
    ------
    TrimError
        No trim, or the turn diverges (a non-finite state, or bank or pitch beyond
        :data:`TURN_ATTITUDE_LIMIT_RAD`, the limit a drop is stopped at).
    """
    plant = Plant(params)
    x0 = trim(params, delta_s).state.copy()
    x0[IX_D] = -1.0e6  # keep clear of the ground
    n = round(duration_s / dt_s)
    with np.errstate(all="ignore"):
        states, _ = plant.propagate(
            x0, delta_a, n, dt_s, WindTable.uniform(0.0, 0.0), delta_s=delta_s
        )
    attitude = np.abs(states[:, IX_PHI : IX_THETA + 1])
    bad = ~np.isfinite(states).all(axis=1) | (attitude > TURN_ATTITUDE_LIMIT_RAD).any(axis=1)
    if bad.any():
        t_bad = float(np.argmax(bad)) * dt_s
        raise TrimError(
            f"the steady turn at delta_a/d = {delta_a:g} diverges: bank or pitch beyond "
            f"{math.degrees(TURN_ATTITUDE_LIMIT_RAD):.0f} deg after {t_bad:.1f} s (check "
            "Clb, Clp, Cnr and the inertia)"
        )
    tail = states[-round(10.0 / dt_s) :]
    psi = np.unwrap(tail[:, IX_PSI])
    rate = (psi[-1] - psi[0]) / (dt_s * (len(tail) - 1))
    d = np.array([plant.rhs(s, delta_a, np.zeros(3), delta_s) for s in tail])
    # np.hypot is the C library's hypot (numpy does not dispatch it); the means in fixed order
    vh = _fixed_order.mean(np.hypot(d[:, IX_N], d[:, IX_E]))
    vv = _fixed_order.mean(d[:, IX_D])
    x_end = tail[-1]
    va = x_end[IX_U : IX_W + 1].tolist()
    return SteadyTurn(
        delta_a=delta_a,
        turn_rate_radps=float(rate),
        radius_m=vh / abs(rate) if rate != 0 else math.inf,
        Vh_mps=vh,
        sink_rate_mps=vv,
        bank_rad=_fixed_order.mean(tail[:, IX_PHI]),
        sideslip_rad=math.asin(va[1] / math.sqrt(_fixed_order.dot(va, va))),
    )


def linearize_roll_yaw(
    params: ParafoilParams, sample_time_s: float = 0.5
) -> tuple[FloatArray, FloatArray]:
    """Discrete roll/yaw model [phi, psi, p, r] about the trim, zero-order hold.

    The Jacobian of [phi_dot, psi_dot, p_dot, r_dot] with respect to [phi, psi, p, r, delta_a]
    is taken with u, v, w, theta and q frozen at trim (so Va is constant), as the paper does for
    its eq. (35), then discretised exactly with a zero-order hold.

    Parameters
    ----------
    params : ParafoilParams
        The vehicle.
    sample_time_s : float
        Sample time of the discrete model [s] (> 0).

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
        raise ParameterError("sample_time_s", f"expected > 0 s, got {sample_time_s!r}")
    x_trim = trim(params).state
    jac = _jacobian(Plant(params), x_trim, (IX_PHI, IX_PSI, IX_P, IX_R), with_brake=True)
    aug = np.zeros((5, 5))
    aug[:4, :] = jac * sample_time_s
    phi = _fixed_order.expm(aug)
    return phi[:4, :4], phi[:4, 4]


def lateral_eigenvalue(params: ParafoilParams) -> float:
    """Largest real part of the eigenvalues of the lateral Jacobian at trim [1/s].

    The Jacobian is that of [v, p, r, phi] (psi, a pure integrator, left out): >= 0 means
    no roll/sideslip stiffness.

    Parameters
    ----------
    params : ParafoilParams
        The vehicle.

    Returns
    -------
    float
        The spectral abscissa [1/s].
    """
    x_trim = trim(params).state
    jac = _jacobian(Plant(params), x_trim, (IX_V, IX_P, IX_R, IX_PHI))
    return _fixed_order.spectral_abscissa(jac)


def vehicle_warnings(
    params: ParafoilParams, glide: Trim, turns: tuple[SteadyTurn, ...] = ()
) -> list[str]:
    """Plausibility warnings for a vehicle, one line each (legal but probably wrong).

    Neutral or unstable roll/sideslip (:func:`lateral_eigenvalue` > -0.01 1/s), a glide
    ratio outside 1-6, a steady turn pulling more than 1 g of centripetal acceleration.

    Parameters
    ----------
    params : ParafoilParams
        The vehicle.
    glide : Trim
        Its trim glide (:func:`trim`).
    turns : tuple of SteadyTurn
        Its steady turns (:func:`steady_turn`), each checked for its acceleration.

    Returns
    -------
    list of str
        One line per warning, empty for a plausible vehicle.
    """
    out = []
    lam = lateral_eigenvalue(params)
    if lam > -0.01:
        out.append(
            f"roll stability: neutral or unstable (lateral eigenvalue {lam:.3g} 1/s; "
            "check Clb, Clphi, the aerodynamic reference point and zBM_m)"
        )
    if not 1.0 <= glide.glide_ratio <= 6.0:
        out.append(f"glide ratio {glide.glide_ratio:.2f} is outside the 1-6 of parafoils")
    for t in turns:
        accel = abs(t.turn_rate_radps) * t.Vh_mps
        if accel > params.gravity_mps2:
            out.append(
                f"the steady turn at delta_a/d = {t.delta_a:g} pulls "
                f"{accel / params.gravity_mps2:.2f} g (above 1 g)"
            )
    return out
