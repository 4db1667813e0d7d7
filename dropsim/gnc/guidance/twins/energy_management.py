"""Compiled twin of :mod:`dropsim.gnc.guidance.energy_management` (the box and eq. (9)).

The leg is an integer code, its index in :data:`EM_LEGS` (the Python's :data:`EmLeg`
strings). ``d`` and ``fc`` are the drift and forecast arrays of :mod:`.drift`.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dropsim.gnc.guidance.energy_management import _EM_TURN_DONE_RAD
from dropsim.gnc.guidance.twins import analytic
from dropsim.gnc.guidance.twins.common import (
    follow_line,
    planning_wind_mps,
    py_max,
    turn_refs,
    wrap_angle,
)
from dropsim.gnc.guidance.twins.drift import D_ON
from dropsim.gnc.guidance.twins.homing import forecast_timing
from dropsim.gnc.guidance.twins.layout import S_PSI, S_VH, S_VV, S_X, S_Z

_jit = numba.njit(cache=True, fastmath=False)

#: The legs, in the order of their codes.
EM_LEGS = ("", "upwind", "downwind", "turn_to_upwind", "turn_to_downwind")
LEG_NONE, UPWIND, DOWNWIND, TURN_TO_UPWIND, TURN_TO_DOWNWIND = range(5)


@_jit
def first_leg(s: np.ndarray, away_m: float) -> int:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.energy_management.first_leg`."""
    return DOWNWIND if s[S_X] < -away_m else UPWIND


@_jit
def below_zstart(
    s: np.ndarray, R: float, Tapp: float, d: np.ndarray, fc: np.ndarray
) -> tuple[bool, bool]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.energy_management.below_zstart`: (below, fail)."""
    rate = py_max(s[S_VH], 1.0) / R
    t_turn = abs(wrap_angle(0.0 - s[S_PSI])) / rate
    W = planning_wind_mps(s)
    if d[D_ON] != 0.0:
        x = s[S_X] - W * t_turn
        z = s[S_Z] + s[S_VV] * t_turn
        _, t_app, fail = forecast_timing(x, z, s[S_VH], s[S_VV], R, d, fc)
        return t_app <= Tapp, fail
    zs, fail = analytic.zstart_m(s[S_VH], s[S_VV], W, R, -s[S_X] + W * t_turn, Tapp)
    return s[S_Z] + s[S_VV] * t_turn >= zs, fail


@_jit
def hold_reaches_box(
    s: np.ndarray, R: float, away_m: float, Tapp: float, turn_first: bool
) -> tuple[bool, bool]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.energy_management.hold_reaches_box`: (reaches, fail)."""
    W = planning_wind_mps(s)
    Vh = py_max(s[S_VH], 1.0)
    back_mps = -W - Vh
    if back_mps <= 0.0:
        return False, False
    t_turn = math.pi * R / Vh if turn_first else 0.0
    zs, fail = analytic.zstart_m(Vh, s[S_VV], W, R, -s[S_X], Tapp)
    if fail or s[S_VV] == 0.0:
        return False, True
    t_hold = py_max((zs - s[S_Z]) / s[S_VV] - t_turn, 0.0)
    x_after = s[S_X] - W * t_turn + back_mps * t_hold
    return x_after >= -away_m, False


@_jit
def energy_management(
    s: np.ndarray,
    R: float,
    away_m: float,
    cycle_m: float,
    Tapp: float,
    leg: int,
    offsets_s: np.ndarray,
    out: np.ndarray,
) -> tuple[int, bool, float, bool]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.energy_management.energy_management`: (new leg, True
    when the headings are in ``out``, else the one heading [rad], fail)."""
    x_up = -(away_m + cycle_m)
    W = planning_wind_mps(s)
    Vh = py_max(s[S_VH], 1.0)
    drift = py_max(-W * math.pi * R / Vh, 0.0)
    x_down = -away_m - drift
    if leg == DOWNWIND:
        turn = s[S_X] >= x_down
        if not turn:
            turn, fail = hold_reaches_box(s, R, away_m, Tapp, True)
            if fail:
                return leg, False, 0.0, True
        if turn:
            leg = TURN_TO_UPWIND
    elif leg == UPWIND and s[S_X] <= x_up:
        hold, fail = hold_reaches_box(s, R, away_m, Tapp, False)
        if fail:
            return leg, False, 0.0, True
        if not hold:
            leg = TURN_TO_DOWNWIND
    if leg == TURN_TO_UPWIND or leg == TURN_TO_DOWNWIND:
        heading = math.pi if leg == TURN_TO_UPWIND else 0.0
        if abs(wrap_angle(heading - s[S_PSI])) < _EM_TURN_DONE_RAD:
            leg = UPWIND if leg == TURN_TO_UPWIND else DOWNWIND
        else:
            turn_refs(s, heading, 1, R, offsets_s, out)
            return leg, True, 0.0, False
    if leg == UPWIND:
        return leg, False, follow_line(s, math.pi, R), False
    return leg, False, follow_line(s, 0.0, -R), False
