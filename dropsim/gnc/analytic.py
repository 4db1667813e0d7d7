"""Analytic terminal guidance with a constant-rate final turn (Slegers & Yakimenko 2011, sec. 3).

Plain functions of floats implementing eq. (1)-(9). All quantities are SI (m, s, m/s, rad) and
expressed in the target frame of :mod:`dropsim.frames`: origin at the target, x along the
direction the assumed wind blows towards (+x is downwind), y to its right, z down.

Sign conventions
----------------
``W_mps``
    Signed wind along the target x axis as it appears in the paper's kinematics eq. (2),
    ``xdot = -W + Vh cos(psi)``. The paper's examples use ``W < 0``: the air moves towards +x
    at ``|W|``. ``|W| > Vh`` is allowed (the parafoil then lands flying backwards), but the
    homing leg towards the TIP needs a positive ground speed ``Vh - W > 0``; every function
    whose formula divides by ``Vh - W`` raises :class:`ValueError` otherwise.
``z_m``
    Down position (negative above the ground), so the altitude is ``-z``.
``L_m``
    Distance of the parafoil upwind of the target (it is at ``x = -L``).

The final turn is a left turn from ``psi = 0`` (downwind) to ``psi = -pi`` (upwind) that moves
the parafoil ``-2 R`` along y, so the turn initiation point (TIP) is at ``(Dswitch, 2 R)`` and
the final approach (FA) is flown along ``y = 0``.

References
----------
.. [1] N. Slegers and O. A. Yakimenko, "Terminal guidance of autonomous parafoils in high
   wind-to-airspeed ratios", Proc. IMechE Part G, J. Aerospace Engineering 225 (2011)
   336-346, DOI 10.1243/09544100JAERO749, section 3, eq. (1)-(9).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dropsim.errors import ParameterError

__all__ = [
    "TerminalPlan",
    "approach_time_s",
    "dswitch_m",
    "fa_start_x_m",
    "final_turn_rate_radps",
    "final_turn_time_s",
    "ground_velocity_target_mps",
    "terminal_plan",
    "touchdown_time_s",
    "zstart_m",
]


def _require_finite(name: str, value: float, unit: str) -> None:
    if not math.isfinite(value):
        raise ParameterError(name, f"expected a finite number [{unit}], got {value!r}")


def _require_positive(name: str, value: float, unit: str) -> None:
    if not (math.isfinite(value) and value > 0.0):
        raise ParameterError(name, f"expected a finite number > 0 [{unit}], got {value!r}")


def _require_nonnegative(name: str, value: float, unit: str) -> None:
    if not (math.isfinite(value) and value >= 0.0):
        raise ParameterError(name, f"expected a finite number >= 0 [{unit}], got {value!r}")


def _require_penetration(Vh_mps: float, W_mps: float) -> float:
    """Validate the homing ground speed ``Vh - W`` and return it [m/s]."""
    _require_positive("Vh_mps", Vh_mps, "m/s")
    _require_finite("W_mps", W_mps, "m/s")
    closing = Vh_mps - W_mps
    if not closing > 0.0:
        raise ValueError(
            f"Vh_mps - W_mps: the downwind homing ground speed must be > 0 [m/s], got "
            f"Vh_mps={Vh_mps!r}, W_mps={W_mps!r} (Vh - W = {closing!r}); W is the signed "
            "target-frame wind of eq. (2), negative when the air moves towards +x"
        )
    return closing


def _in_range(Vh_mps: float, Vv_mps: float, W_mps: float, R_m: float, a: float, b: float) -> bool:
    """True when the arguments of eq. (7)-(9) are certainly valid (the guidance calls these
    every control step): all finite, ``Vh``, ``Vv``, ``R`` and ``Vh - W`` > 0, and ``b`` >= 0
    when it is a duration. On False the caller runs the detailed checks, which raise with the
    message, or pass (a sum that overflows), so the outcome is that of the checks alone."""
    return (
        Vh_mps > 0.0
        and Vv_mps > 0.0
        and R_m > 0.0
        and Vh_mps - W_mps > 0.0
        and math.isfinite(Vh_mps + Vv_mps + W_mps + R_m + a + b)
    )


def touchdown_time_s(tstart_s: float, zstart_m: float, Vv_mps: float) -> float:
    """Touchdown time t2 at a constant descent rate, eq. (1).

    Parameters
    ----------
    tstart_s : float
        Current time [s].
    zstart_m : float
        Current down position (negative above the ground) [m].
    Vv_mps : float
        Descent rate, > 0 [m/s].

    Returns
    -------
    float
        ``t2 = tstart - zstart / Vv`` [s].

    References
    ----------
    Slegers & Yakimenko (2011), eq. (1).
    """
    _require_finite("tstart_s", tstart_s, "s")
    _require_finite("zstart_m", zstart_m, "m")
    _require_positive("Vv_mps", Vv_mps, "m/s")
    return tstart_s - zstart_m / Vv_mps


def ground_velocity_target_mps(
    Vh_mps: float, Vv_mps: float, W_mps: float, psi_rad: float
) -> tuple[float, float, float]:
    """Ground velocity in the target frame from the kinematic model, eq. (2).

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    Vv_mps : float
        Descent rate, > 0 [m/s].
    W_mps : float
        Signed target-frame wind (negative: air moving towards +x) [m/s].
    psi_rad : float
        Heading in the target frame (0 flies downwind, -pi upwind) [rad].

    Returns
    -------
    tuple of float
        ``(xdot, ydot, zdot)`` in the target frame [m/s]:
        ``(-W + Vh cos psi, Vh sin psi, Vv)``.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (2) and (11).
    """
    _require_positive("Vh_mps", Vh_mps, "m/s")
    _require_positive("Vv_mps", Vv_mps, "m/s")
    _require_finite("W_mps", W_mps, "m/s")
    _require_finite("psi_rad", psi_rad, "rad")
    return (-W_mps + Vh_mps * math.cos(psi_rad), Vh_mps * math.sin(psi_rad), Vv_mps)


def final_turn_time_s(Vh_mps: float, R_m: float) -> float:
    """Duration of the constant-rate final turn through 180 deg, eq. (4).

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    R_m : float
        Final-turn radius (relative to the air mass), > 0 [m].

    Returns
    -------
    float
        ``Tturn = pi R / Vh`` [s].

    References
    ----------
    Slegers & Yakimenko (2011), eq. (4).
    """
    _require_positive("Vh_mps", Vh_mps, "m/s")
    _require_positive("R_m", R_m, "m")
    return math.pi * R_m / Vh_mps


def final_turn_rate_radps(Vh_mps: float, R_m: float) -> float:
    """Constant yaw rate of the final turn, eq. (3).

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    R_m : float
        Final-turn radius, > 0 [m].

    Returns
    -------
    float
        ``psidot = -Vh / R`` [rad/s]; negative because the turn is to the left, from
        ``psi = 0`` to ``psi = -pi``.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (3).
    """
    _require_positive("Vh_mps", Vh_mps, "m/s")
    _require_positive("R_m", R_m, "m")
    return -Vh_mps / R_m


def _closing_and_turn_time(
    Vh_mps: float, Vv_mps: float, W_mps: float, R_m: float, L_m: float, z_m: float
) -> tuple[float, float]:
    """``Vh - W`` and eq. (4)'s ``Tturn`` for eq. (7) and (8), their arguments checked."""
    if _in_range(Vh_mps, Vv_mps, W_mps, R_m, L_m, z_m):
        return Vh_mps - W_mps, math.pi * R_m / Vh_mps
    closing = _require_penetration(Vh_mps, W_mps)
    _require_positive("Vv_mps", Vv_mps, "m/s")
    _require_finite("L_m", L_m, "m")
    _require_finite("z_m", z_m, "m")
    return closing, final_turn_time_s(Vh_mps, R_m)


def dswitch_m(
    Vh_mps: float, Vv_mps: float, W_mps: float, R_m: float, L_m: float, z_m: float
) -> float:
    """Target-frame x of the turn initiation point for an exact touchdown, eq. (7).

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    Vv_mps : float
        Descent rate, > 0 [m/s].
    W_mps : float
        Signed target-frame wind, with ``Vh - W > 0`` [m/s].
    R_m : float
        Final-turn radius, > 0 [m].
    L_m : float
        Current distance of the parafoil upwind of the target (it is at ``x = -L``) [m].
    z_m : float
        Current down position, negative above the ground [m].

    Returns
    -------
    float
        ``Dswitch``, the target-frame x coordinate at which to begin the final turn [m]
        (negative: upwind of the target). The TIP itself is at ``(Dswitch, 2 R)``.

    Raises
    ------
    ValueError
        If ``Vh - W <= 0`` or an argument is out of range.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (5)-(7).
    """
    closing, Tturn = _closing_and_turn_time(Vh_mps, Vv_mps, W_mps, R_m, L_m, z_m)
    # eq. (7)
    bracket = -z_m / Vv_mps - Tturn - (L_m + W_mps * Tturn) / closing
    return W_mps * Tturn + (Vh_mps**2 - W_mps**2) / (2.0 * Vh_mps) * bracket


def approach_time_s(
    Vh_mps: float, Vv_mps: float, W_mps: float, R_m: float, L_m: float, z_m: float
) -> float:
    """Final-approach duration that results from turning at ``Dswitch``, eq. (8).

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    Vv_mps : float
        Descent rate, > 0 [m/s].
    W_mps : float
        Signed target-frame wind, with ``Vh - W > 0`` [m/s].
    R_m : float
        Final-turn radius, > 0 [m].
    L_m : float
        Current distance of the parafoil upwind of the target [m].
    z_m : float
        Current down position, negative above the ground [m].

    Returns
    -------
    float
        ``Tapp`` [s]. A negative value means the parafoil is too low to fly the homing leg
        and the final turn before touchdown; it is returned, not clipped, so that the caller
        can see by how much.

    Raises
    ------
    ValueError
        If ``Vh - W <= 0`` or an argument is out of range.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (5), (6) and (8).
    """
    closing, Tturn = _closing_and_turn_time(Vh_mps, Vv_mps, W_mps, R_m, L_m, z_m)
    # eq. (8)
    return closing / (2.0 * Vh_mps) * (-z_m / Vv_mps - Tturn) - (L_m + W_mps * Tturn) / (
        2.0 * Vh_mps
    )


def zstart_m(
    Vh_mps: float, Vv_mps: float, W_mps: float, R_m: float, L_m: float, Tapp_des_s: float
) -> float:
    """Down position at which to leave energy management for a desired FA time, eq. (9).

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    Vv_mps : float
        Descent rate, > 0 [m/s].
    W_mps : float
        Signed target-frame wind, with ``Vh - W > 0`` [m/s].
    R_m : float
        Final-turn radius, > 0 [m].
    L_m : float
        Distance upwind of the target at which homing starts [m].
    Tapp_des_s : float
        Desired final-approach duration, >= 0 [s].

    Returns
    -------
    float
        ``zstart`` [m], negative: the altitude is ``-zstart``. Substituting it for ``z`` in
        eq. (8) returns ``Tapp_des_s``.

    Raises
    ------
    ValueError
        If ``Vh - W <= 0`` or an argument is out of range.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (9), which is eq. (8) solved for z.
    """
    if Tapp_des_s >= 0.0 and _in_range(Vh_mps, Vv_mps, W_mps, R_m, L_m, Tapp_des_s):
        closing = Vh_mps - W_mps
        Tturn = math.pi * R_m / Vh_mps
    else:
        closing = _require_penetration(Vh_mps, W_mps)
        _require_positive("Vv_mps", Vv_mps, "m/s")
        _require_finite("L_m", L_m, "m")
        _require_nonnegative("Tapp_des_s", Tapp_des_s, "s")
        Tturn = final_turn_time_s(Vh_mps, R_m)
    # eq. (9)
    return -Vv_mps * (Tturn + (L_m + W_mps * Tturn) / closing + 2.0 * Vh_mps / closing * Tapp_des_s)


def fa_start_x_m(Vh_mps: float, W_mps: float, Tapp_s: float) -> float:
    """Target-frame x at which the final approach begins, ``(Vh + W) Tapp``.

    The final approach is flown upwind (``psi = -pi``) along ``y = 0`` and ends at the
    target, so it starts ``(Vh + W) Tapp`` from it. When ``W < -Vh`` the result is negative:
    the FA starts upwind of the target and the parafoil lands flying backwards.

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    W_mps : float
        Signed target-frame wind [m/s].
    Tapp_s : float
        Final-approach duration [s].

    Returns
    -------
    float
        FA start x [m] (positive: downwind of the target).

    References
    ----------
    Slegers & Yakimenko (2011), eq. (5) and the final state of eq. (17).
    """
    _require_positive("Vh_mps", Vh_mps, "m/s")
    _require_finite("W_mps", W_mps, "m/s")
    _require_finite("Tapp_s", Tapp_s, "s")
    return (Vh_mps + W_mps) * Tapp_s


@dataclass(frozen=True, kw_only=True)
class TerminalPlan:
    """The constant-rate terminal plan from the current state, eq. (1)-(8).

    Attributes
    ----------
    turn_time_s : float
        ``Tturn`` of eq. (4) [s].
    turn_rate_radps : float
        ``psidot`` of eq. (3), negative (left turn) [rad/s].
    dswitch_m : float
        Target-frame x of the TIP, eq. (7) [m].
    tip_y_m : float
        Target-frame y of the TIP, ``2 R`` [m].
    approach_time_s : float
        ``Tapp`` of eq. (8) [s]; negative if the parafoil is too low.
    fa_start_x_m : float
        Target-frame x at which the FA begins, ``(Vh + W) Tapp`` [m].
    time_to_touchdown_s : float
        ``-z / Vv``, eq. (1) measured from now [s].

    References
    ----------
    Slegers & Yakimenko (2011), eq. (1)-(8).
    """

    turn_time_s: float
    turn_rate_radps: float
    dswitch_m: float
    tip_y_m: float
    approach_time_s: float
    fa_start_x_m: float
    time_to_touchdown_s: float

    def __post_init__(self) -> None:
        for name, unit in (
            ("turn_time_s", "s"),
            ("turn_rate_radps", "rad/s"),
            ("dswitch_m", "m"),
            ("tip_y_m", "m"),
            ("approach_time_s", "s"),
            ("fa_start_x_m", "m"),
            ("time_to_touchdown_s", "s"),
        ):
            _require_finite(name, getattr(self, name), unit)
        _require_positive("turn_time_s", self.turn_time_s, "s")


def terminal_plan(
    *, Vh_mps: float, Vv_mps: float, W_mps: float, R_m: float, L_m: float, z_m: float
) -> TerminalPlan:
    """Bundle eq. (1)-(8) for the current state of a homing parafoil.

    Parameters
    ----------
    Vh_mps : float
        Horizontal airspeed, > 0 [m/s].
    Vv_mps : float
        Descent rate, > 0 [m/s].
    W_mps : float
        Signed target-frame wind, with ``Vh - W > 0`` [m/s].
    R_m : float
        Final-turn radius, > 0 [m].
    L_m : float
        Current distance upwind of the target [m].
    z_m : float
        Current down position, negative above the ground [m].

    Returns
    -------
    TerminalPlan
        The analytic plan. Its ``fa_start_x_m`` equals ``dswitch_m - W turn_time_s`` (the
        drift during the turn, eq. (5)).

    Raises
    ------
    ValueError
        If ``Vh - W <= 0`` or an argument is out of range.

    References
    ----------
    Slegers & Yakimenko (2011), eq. (1)-(8).
    """
    Tapp = approach_time_s(Vh_mps, Vv_mps, W_mps, R_m, L_m, z_m)
    return TerminalPlan(
        turn_time_s=final_turn_time_s(Vh_mps, R_m),
        turn_rate_radps=final_turn_rate_radps(Vh_mps, R_m),
        dswitch_m=dswitch_m(Vh_mps, Vv_mps, W_mps, R_m, L_m, z_m),
        tip_y_m=2.0 * R_m,
        approach_time_s=Tapp,
        fa_start_x_m=fa_start_x_m(Vh_mps, W_mps, Tapp),
        time_to_touchdown_s=-z_m / Vv_mps,
    )
