"""Homing: along the line ``y = +2R`` downwind to the turn initiation point of eq. (7).

The target frame puts the TIP at ``y = +2R`` so that the left final turn (psi from 0 to
-pi, eq. 3) ends on ``y = 0``, as in Fig. 7 and 8. The final turn is initiated when
``x >= Dswitch`` of eq. (7) for the current estimates (a late arrival moves Dswitch upwind by
itself, eq. 5). A heading change of more than 90 deg is flown as a turn at ``Vh / R``: the
shorter way, except that a turn begun in energy management carries on clockwise unless that
is more than 200 deg, and near a reversal (within 20 deg) towards the side of the homing line.

Memory: whether energy management ended in one of its (clockwise) end turns.

References
----------
Slegers & Yakimenko (2011), section 2, eq. (5)-(8).
"""

from __future__ import annotations

import math

from dropsim.gnc import analytic
from dropsim.gnc.guidance.base import FloatArray, TargetFrameState
from dropsim.gnc.guidance.common import (
    RAMP_TURN_ABOVE_RAD,
    follow_line,
    planning_wind_mps,
    turn_refs,
)
from dropsim.gnc.guidance.drift import ForecastDrift
from dropsim.gnc.guidance.params import PatternParams

# Within this of a reversal the shorter way is ambiguous and the homing line's side decides.
_AMBIGUOUS_TURN_RAD = math.radians(20.0)
# The final turn plans for at least this much final approach, even when homing arrives late
# (eq. 8 then predicts less, or a negative time, and eq. 7 has moved the TIP upwind).
MIN_APPROACH_TIME_S = 2.0


def homing(
    s: TargetFrameState, p: PatternParams, offsets_s: FloatArray, *, in_end_turn: bool
) -> float | FloatArray:
    """Heading(s) of the homing law, target frame [rad].

    ``in_end_turn``: energy management ended in a clockwise end turn (carry on with it
    unless that is clearly the long way round).
    """
    y_line = 2.0 * p.turn_radius_m
    psi_d = follow_line(s, 0.0, y_line)
    change = psi_d - s.psi_rad  # the shorter way, |change| <= pi
    if abs(change) > RAMP_TURN_ABOVE_RAD:
        clockwise = (psi_d - s.psi_rad) % (2.0 * math.pi)
        if in_end_turn and clockwise <= math.pi + _AMBIGUOUS_TURN_RAD:
            direction = +1
        elif abs(change) > math.pi - _AMBIGUOUS_TURN_RAD:
            # about to reverse: turn towards the side of the homing line
            side = (y_line - s.y_m) * math.cos(s.psi_rad)
            direction = -1 if side < 0.0 else +1
        else:
            direction = 1 if change > 0.0 else -1
        return turn_refs(s, psi_d, direction, p.turn_radius_m, offsets_s)
    return psi_d


def dswitch_m(s: TargetFrameState, p: PatternParams, drift: ForecastDrift | None = None) -> float:
    """Dswitch of eq. (7) for the current estimates [m] (target-frame x of the TIP); with a
    ``drift`` (the ``forecast`` drift model), :func:`forecast_timing`'s."""
    if drift is not None:
        return forecast_timing(s, p, drift)[0]
    W = planning_wind_mps(s)
    return analytic.dswitch_m(s.Vh_mps, s.Vv_mps, W, p.turn_radius_m, -s.x_m, s.z_m)


def tip_reached(s: TargetFrameState, p: PatternParams, drift: ForecastDrift | None = None) -> bool:
    """The turn initiation point is reached: ``x >= Dswitch`` (eq. 7)."""
    return s.x_m >= dswitch_m(s, p, drift)


def approach_time_s(
    s: TargetFrameState, p: PatternParams, drift: ForecastDrift | None = None
) -> float:
    """The final-approach time eq. (8) predicts from here (with a ``drift``,
    :func:`forecast_timing`'s), at least ``MIN_APPROACH_TIME_S`` [s]."""
    if drift is not None:
        t = forecast_timing(s, p, drift)[1]
    else:
        t = analytic.approach_time_s(
            s.Vh_mps, s.Vv_mps, planning_wind_mps(s), p.turn_radius_m, -s.x_m, s.z_m
        )
    return max(t, MIN_APPROACH_TIME_S)


def forecast_timing(
    s: TargetFrameState, p: PatternParams, drift: ForecastDrift
) -> tuple[float, float]:
    """Eq. (7) and (8) with the wind of each leg from the forecast: (Dswitch [m], Tapp [s]).

    From altitude ``H = -z`` the parafoil has ``T = H / Vv`` left: homing for ``th``, the
    turn for ``Tturn = pi R / Vh`` (no net air distance along x), the approach for
    ``Tapp = T - th - Tturn`` at ``Vh`` upwind. Touching down on the target,
    ``x + Vh th - Vh Tapp - Wall T = 0``, where ``Wall`` is the mean W over the whole
    descent ``[0, H]``: the total drift does not depend on where the turn begins, so
    ``th = (-x + Vh (T - Tturn) + Wall T) / (2 Vh)`` and
    ``Dswitch = x + (Vh - Whome) th``, with ``Whome`` the mean W over the homing band
    ``[H - Vv th, H]``. With one W everywhere these are eq. (7) and (8)
    (docs/model/guidance.md#drift-from-the-forecast).
    """
    Vh, Vv = s.Vh_mps, s.Vv_mps
    H = -s.z_m
    T = H / Vv
    t_turn = analytic.final_turn_time_s(Vh, p.turn_radius_m)
    W_all = drift.band_wind_mps(0.0, H)
    t_home = (-s.x_m + Vh * (T - t_turn) + W_all * T) / (2.0 * Vh)
    W_home = drift.band_wind_mps(H - Vv * t_home, H)
    return s.x_m + (Vh - W_home) * t_home, T - t_home - t_turn
