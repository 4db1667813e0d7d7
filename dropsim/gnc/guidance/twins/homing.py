"""Compiled twins of :mod:`dropsim.gnc.guidance.homing` (the homing law, eq. (7) and (8),
and their ``forecast`` drift model timing).

``d`` and ``fc`` are the drift and forecast arrays of :mod:`.drift` (``d[D_ON] == 0.0``: the
paper's constant wind, the Python's ``drift=None``). Functions that can raise in Python
return a ``fail`` flag with their value.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dropsim.gnc.guidance.common import RAMP_TURN_ABOVE_RAD
from dropsim.gnc.guidance.homing import _AMBIGUOUS_TURN_RAD, MIN_APPROACH_TIME_S
from dropsim.gnc.guidance.twins import analytic
from dropsim.gnc.guidance.twins.common import follow_line, planning_wind_mps, py_max, turn_refs
from dropsim.gnc.guidance.twins.drift import D_ON, band_wind_mps
from dropsim.gnc.guidance.twins.layout import S_PSI, S_VH, S_VV, S_X, S_Y, S_Z

_jit = numba.njit(cache=True, fastmath=False)


@_jit
def homing(
    s: np.ndarray, R: float, offsets_s: np.ndarray, in_end_turn: bool, out: np.ndarray
) -> tuple[bool, float]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.homing.homing`: (True: the headings are in ``out``;
    else the one heading) [rad]."""
    y_line = 2.0 * R
    psi_d = follow_line(s, 0.0, y_line)
    change = psi_d - s[S_PSI]
    if abs(change) > RAMP_TURN_ABOVE_RAD:
        clockwise = (psi_d - s[S_PSI]) % (2.0 * math.pi)
        if in_end_turn and clockwise <= math.pi + _AMBIGUOUS_TURN_RAD:
            direction = 1
        elif abs(change) > math.pi - _AMBIGUOUS_TURN_RAD:
            side = (y_line - s[S_Y]) * math.cos(s[S_PSI])
            direction = -1 if side < 0.0 else 1
        else:
            direction = 1 if change > 0.0 else -1
        turn_refs(s, psi_d, direction, R, offsets_s, out)
        return True, 0.0
    return False, psi_d


@_jit
def forecast_timing(
    x: float, z: float, Vh: float, Vv: float, R: float, d: np.ndarray, fc: np.ndarray
) -> tuple[float, float, bool]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.homing.forecast_timing` of a state at ``x``, ``z`` with
    the estimates ``Vh``, ``Vv``: (Dswitch [m], Tapp [s], fail)."""
    H = -z
    if Vv == 0.0:  # ZeroDivisionError
        return math.nan, math.nan, True
    T = H / Vv
    t_turn, fail = analytic.final_turn_time_s(Vh, R)
    if fail:
        return math.nan, math.nan, True
    W_all = band_wind_mps(d, fc, 0.0, H)
    t_home = (-x + Vh * (T - t_turn) + W_all * T) / (2.0 * Vh)
    W_home = band_wind_mps(d, fc, H - Vv * t_home, H)
    return x + (Vh - W_home) * t_home, T - t_home - t_turn, False


@_jit
def dswitch_m(
    s: np.ndarray, R: float, d: np.ndarray, fc: np.ndarray
) -> tuple[float, bool]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.homing.dswitch_m` [m]."""
    if d[D_ON] != 0.0:
        dsw, _, fail = forecast_timing(s[S_X], s[S_Z], s[S_VH], s[S_VV], R, d, fc)
        return dsw, fail
    W = planning_wind_mps(s)
    return analytic.dswitch_m(s[S_VH], s[S_VV], W, R, -s[S_X], s[S_Z])


@_jit
def tip_reached(
    s: np.ndarray, R: float, d: np.ndarray, fc: np.ndarray
) -> tuple[bool, bool]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.homing.tip_reached`: (reached, fail)."""
    dsw, fail = dswitch_m(s, R, d, fc)
    return s[S_X] >= dsw, fail


@_jit
def approach_time_s(
    s: np.ndarray, R: float, d: np.ndarray, fc: np.ndarray
) -> tuple[float, bool]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.homing.approach_time_s` [s]."""
    if d[D_ON] != 0.0:
        _, t, fail = forecast_timing(s[S_X], s[S_Z], s[S_VH], s[S_VV], R, d, fc)
    else:
        t, fail = analytic.approach_time_s(
            s[S_VH], s[S_VV], planning_wind_mps(s), R, -s[S_X], s[S_Z]
        )
    return py_max(t, MIN_APPROACH_TIME_S), fail
