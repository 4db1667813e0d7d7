"""Energy management: a box upwind of the target, flown until eq. (9)'s exit altitude.

The box lies upwind of the target between ``x = -away`` and ``x = -(away + cycle)``, its
legs ``2R`` apart on ``y = +R`` (flown upwind) and ``y = -R`` (flown downwind), joined by
right (clockwise) turns at ``Vh / R``. A downwind leg ends at ``x >= -away`` less the
downwind drift of the coming end turn, ``-W pi R / Vh`` (without it, a 8 m/s wind carries the
parafoil 140 m past the box during that turn, and it can no longer lose its height before
drifting past the TIP), or as soon as holding into the wind from there would already drift
past ``x = -away`` before the exit altitude (winds above the airspeed); an upwind leg ends at
``x <= -(away + cycle)``, unless holding on would itself drift past ``x = -away``: in a wind
above the airspeed holding into the wind is the slowest the parafoil can drift, and a turn
downwind would cost it ``-W pi R / Vh`` of its position. The phase ends when the altitude
falls to ``-zstart`` of eq. (9) for the current estimates, with ``L = -x``
(:func:`below_zstart`).

Memory: the leg being flown (:data:`EmLeg`).

References
----------
Slegers & Yakimenko (2011), section 2 and eq. (9).
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Literal

from dropsim.frames import wrap_angle
from dropsim.gnc import analytic
from dropsim.gnc.guidance.base import FloatArray, TargetFrameState
from dropsim.gnc.guidance.common import follow_line, planning_wind_mps, turn_refs
from dropsim.gnc.guidance.drift import ForecastDrift
from dropsim.gnc.guidance.homing import forecast_timing
from dropsim.gnc.guidance.params import PatternParams

#: The leg of the box being flown ("" before the first update, or out of the box).
EmLeg = Literal["", "upwind", "downwind", "turn_to_upwind", "turn_to_downwind"]

# An end turn ends when the heading is this close to the next leg's.
_EM_TURN_DONE_RAD = math.radians(25.0)


def first_leg(s: TargetFrameState, p: PatternParams) -> EmLeg:
    """The leg energy management starts on from here: downwind to the box from beyond its
    far side, else upwind."""
    return "downwind" if s.x_m < -p.away_distance_m else "upwind"


def below_zstart(s: TargetFrameState, p: PatternParams, drift: ForecastDrift | None = None) -> bool:
    """Eq. (9) exit test, anticipating the turn onto the homing heading.

    Eq. (9) assumes the parafoil flies downwind from where it leaves energy management.
    Heading elsewhere, it first turns (at Vh / R) for ``T = |dpsi| R / Vh``, sinking
    ``Vv T`` and drifting ``-W T`` downwind, so the test is applied to that predicted
    state: exit when ``z + Vv T >= zstart(L + W T)``. With a ``drift`` (the ``forecast``
    drift model) the test is the one eq. (9) solves, in the forecast's band winds: exit
    when the approach time :func:`~dropsim.gnc.guidance.homing.forecast_timing` predicts
    from that state is at most ``Tapp_des`` (in one wind the two tests agree, the
    predicted approach time falling as the parafoil sinks).
    """
    rate = max(s.Vh_mps, 1.0) / p.turn_radius_m
    t_turn = abs(float(wrap_angle(0.0 - s.psi_rad))) / rate
    W = planning_wind_mps(s)
    if drift is not None:
        after_turn = replace(s, x_m=s.x_m - W * t_turn, z_m=s.z_m + s.Vv_mps * t_turn)
        return forecast_timing(after_turn, p, drift)[1] <= p.approach_time_s
    zs = analytic.zstart_m(
        s.Vh_mps,
        s.Vv_mps,
        W,
        p.turn_radius_m,
        -s.x_m + W * t_turn,
        p.approach_time_s,
    )
    return s.z_m + s.Vv_mps * t_turn >= zs


def hold_reaches_box(s: TargetFrameState, p: PatternParams, *, turn_first: bool) -> bool:
    """True when holding into the wind from here (after an end turn if ``turn_first``)
    would drift past the box's downwind side before energy management ends: in a wind near
    or above the airspeed, flying downwind only wastes the upwind position the away distance
    bought, so the parafoil holds instead."""
    W = planning_wind_mps(s)
    Vh = max(s.Vh_mps, 1.0)
    back_mps = -W - Vh  # ground speed towards +x while heading upwind
    if back_mps <= 0.0:
        return False
    t_turn = math.pi * p.turn_radius_m / Vh if turn_first else 0.0
    zs = analytic.zstart_m(Vh, s.Vv_mps, W, p.turn_radius_m, -s.x_m, p.approach_time_s)
    t_hold = max((zs - s.z_m) / s.Vv_mps - t_turn, 0.0)
    x_after = s.x_m - W * t_turn + back_mps * t_hold
    return x_after >= -p.away_distance_m


def energy_management(
    s: TargetFrameState, p: PatternParams, leg: EmLeg, offsets_s: FloatArray
) -> tuple[float | FloatArray, EmLeg]:
    """The box law: (heading or headings over the horizon, target frame [rad], new leg).

    Parameters
    ----------
    s : TargetFrameState
    p : PatternParams
    leg : EmLeg
        The leg flown at the previous update.
    offsets_s : ndarray, shape (Hp,)
        Times of the references after now [s].
    """
    R = p.turn_radius_m
    x_up = -(p.away_distance_m + p.cycle_distance_m)
    # The end turn onto the upwind leg drifts -W pi R / Vh downwind: begin it that much
    # early, so the upwind leg starts at the box whatever the wind.
    W = planning_wind_mps(s)
    Vh = max(s.Vh_mps, 1.0)
    drift = max(-W * math.pi * R / Vh, 0.0)
    x_down = -p.away_distance_m - drift
    if leg == "downwind" and (s.x_m >= x_down or hold_reaches_box(s, p, turn_first=True)):
        leg = "turn_to_upwind"
    elif leg == "upwind" and s.x_m <= x_up and not hold_reaches_box(s, p, turn_first=False):
        leg = "turn_to_downwind"
    if leg == "turn_to_upwind" or leg == "turn_to_downwind":
        heading = math.pi if leg == "turn_to_upwind" else 0.0
        if abs(float(wrap_angle(heading - s.psi_rad))) < _EM_TURN_DONE_RAD:
            leg = "upwind" if leg == "turn_to_upwind" else "downwind"
        else:  # clockwise end turns
            return turn_refs(s, heading, +1, R, offsets_s), leg
    if leg == "upwind":
        return follow_line(s, math.pi, R), leg
    return follow_line(s, 0.0, -R), leg
