"""Compiled twins of the pattern's optional phases and of the constant-rate final turn:
:mod:`~dropsim.gnc.guidance.backing`, :mod:`~dropsim.gnc.guidance.min_miss` and the final
turn of :class:`~dropsim.gnc.guidance.constant_rate_turn.ConstantRateTurn`, operation for
operation as the Python, over the target-frame state array ``s`` (``layout.S_*``).

Memory lives in small float arrays the caller owns:

* the reach memory (:class:`~dropsim.gnc.guidance.min_miss.ReachMemory`),
  float64[:data:`REACH_MEM_SIZE`]: ``[RM_HAS_SINCE]`` 1.0 when ``unreachable_since_s`` is
  set (0.0: ``None``), ``[RM_SINCE]`` its value [s];
* the constant-rate turn's, float64[:data:`CRT_MEM_SIZE`]: the TIP's time and heading, the
  turn's rate and its duration (``CRT_T0``, ``CRT_PSI0``, ``CRT_RATE``, ``CRT_DURATION``).

Where the Python raises, a twin returns a fail flag instead (the drop is then re-flown in
Python); the flags are documented per function.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.backing import (
    _BACKING_HEADING_RAD,
    _BACKING_MARGIN_M,
    _BACKING_MAX_OFFSET_RAD,
    _BACKING_SIDE_SWITCH_RAD,
)
from dropsim.gnc.guidance.min_miss import (
    _REACH_BURN_SCALE_M,
    REACH_CONFIRM_S,
    REACH_MARGIN_M,
    REACH_WIND_ERROR_MPS,
)
from dropsim.gnc.guidance.twins.common import (
    RAMP_TURN_ABOVE_RAD,
    fa_offset_rad,
    np_minimum,
    py_hypot,
    py_max,
    py_min,
    py_round,
    turn_refs,
    wrap_angle,
)
from dropsim.gnc.guidance.twins.layout import (
    S_PSI,
    S_TIME,
    S_VH,
    S_VV,
    S_W,
    S_WC,
    S_X,
    S_Y,
    S_Z,
)

FloatArray = NDArray[np.float64]

_TWO_PI = 2.0 * math.pi

# The reach memory.
RM_HAS_SINCE, RM_SINCE = 0, 1
REACH_MEM_SIZE = 2
# The constant-rate turn's memory.
CRT_T0, CRT_PSI0, CRT_RATE, CRT_DURATION = 0, 1, 2, 3
CRT_MEM_SIZE = 4


# -- backing ----------------------------------------------------------------------------------


@numba.njit(cache=True, fastmath=False)
def backing_due(
    s: FloatArray, backing_on: bool, past_tip: bool
) -> int:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.backing.backing_due` (``backing_on``: the option
    ``strong_wind_approach`` is ``"backing"``): 1 due, 0 not, -1 where the Python raises
    (ZeroDivisionError: a sink rate of exactly 0)."""
    if not backing_on:
        return 0
    back_mps = -s[S_W] - s[S_VH]
    if back_mps <= 0.0 or abs(s[S_PSI]) < math.pi - _BACKING_HEADING_RAD:
        return 0
    if past_tip:
        return 1
    if s[S_VV] == 0.0:
        return -1
    return 1 if s[S_X] + back_mps * (-s[S_Z] / s[S_VV]) >= -_BACKING_MARGIN_M else 0


@numba.njit(cache=True, fastmath=False)
def backing_approach(
    s: FloatArray, side: int, dt_s: float
) -> tuple[float, int, int]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.backing.backing_approach`: (heading [rad], the new weave
    side, fail: 1 where the Python raises ZeroDivisionError, else 0)."""
    if s[S_VV] == 0.0:
        return math.nan, side, 1
    t_left = py_max(-s[S_Z] / s[S_VV], dt_s)
    if t_left == 0.0:
        return math.nan, side, 1
    need_mps = -s[S_X] / t_left
    cos_along = (-s[S_W] - need_mps) / py_max(s[S_VH], 0.1)
    along = math.acos(py_max(math.cos(_BACKING_MAX_OFFSET_RAD), py_min(1.0, cos_along)))
    d_lat = fa_offset_rad(s)
    if d_lat * side < -_BACKING_SIDE_SWITCH_RAD:
        side = -side
    if d_lat * side >= 0.0:
        delta = side * py_max(along, abs(d_lat))
    else:
        delta = side * along
    return s[S_PSI] + wrap_angle(-math.pi + delta - s[S_PSI]), side, 0


# -- min-miss ---------------------------------------------------------------------------------


@numba.njit(cache=True, fastmath=False)
def reach_mem_reset(rm: FloatArray) -> None:  # pragma: no cover - compiled
    """``ReachMemory()`` (and ``ReachMemory(None)``): the target is within reach."""
    rm[RM_HAS_SINCE] = 0.0
    rm[RM_SINCE] = 0.0


@numba.njit(cache=True, fastmath=False)
def reach_gap_m(s: FloatArray) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.min_miss.reach_gap_m`: (gap [m], heading of D [rad],
    t_go [s])."""
    t_go = py_max(-s[S_Z] / py_max(s[S_VV], 0.1), 0.0)
    dx = -s[S_X] + s[S_W] * t_go
    dy = -s[S_Y] - s[S_WC] * t_go
    return py_hypot(dx, dy) - s[S_VH] * t_go, math.atan2(dy, dx), t_go


@numba.njit(cache=True, fastmath=False)
def give_up(s: FloatArray, rm: FloatArray) -> bool:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.min_miss.give_up`; ``rm`` becomes the new memory."""
    gap, _, t_go = reach_gap_m(s)
    if gap <= py_max(REACH_MARGIN_M, REACH_WIND_ERROR_MPS * t_go):
        reach_mem_reset(rm)
        return False
    since = s[S_TIME] if rm[RM_HAS_SINCE] == 0.0 else rm[RM_SINCE]
    rm[RM_HAS_SINCE] = 1.0
    rm[RM_SINCE] = since
    return bool(s[S_TIME] - since >= REACH_CONFIRM_S - 1e-9)


@numba.njit(cache=True, fastmath=False)
def within_reach_again(s: FloatArray) -> bool:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.min_miss.within_reach_again`."""
    return reach_gap_m(s)[0] < -REACH_MARGIN_M


@numba.njit(cache=True, fastmath=False)
def min_miss(
    s: FloatArray, turn_radius_m: float, offsets_s: FloatArray, refs_out: FloatArray
) -> tuple[bool, float]:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.min_miss.min_miss`: (ramped, heading [rad]). Where the
    Python returns an array (a ramped turn), ``ramped`` is true and ``refs_out`` holds it;
    else the heading is the float it returns (``refs_out`` untouched)."""
    gap, psi_d, _ = reach_gap_m(s)
    if gap < 0.0:
        side = 1.0 if wrap_angle(s[S_PSI] - psi_d) >= 0.0 else -1.0
        psi_d += side * 0.5 * math.pi * py_min(1.0, -gap / _REACH_BURN_SCALE_M)
    change = wrap_angle(psi_d - s[S_PSI])
    if abs(change) > RAMP_TURN_ABOVE_RAD:
        direction = 1 if change > 0.0 else -1
        turn_refs(s, psi_d, direction, turn_radius_m, offsets_s, refs_out)
        return True, 0.0
    return False, s[S_PSI] + change


# -- the constant-rate final turn -------------------------------------------------------------


@numba.njit(cache=True, fastmath=False)
def crt_start(
    s: FloatArray, turn_radius_m: float, cm: FloatArray
) -> None:  # pragma: no cover - compiled
    """``ConstantRateTurn.start_final_turn`` into the memory ``cm`` (without the planned
    path it publishes for plots, which nothing downstream of the flight reads)."""
    cm[CRT_T0] = s[S_TIME]
    cm[CRT_PSI0] = s[S_PSI]
    rate = py_max(s[S_VH], 1.0) / turn_radius_m
    cm[CRT_RATE] = rate
    turn = (s[S_PSI] + math.pi) % _TWO_PI
    cm[CRT_DURATION] = turn / rate


@numba.njit(cache=True, fastmath=False)
def crt_refs(
    s: FloatArray,
    turn_radius_m: float,
    entry_lead_time_s: float,
    entry_lead_gain: float,
    cm: FloatArray,
    offsets_s: FloatArray,
    refs_out: FloatArray,
) -> int:  # pragma: no cover - compiled
    """``ConstantRateTurn.final_turn_refs`` into ``refs_out`` (target frame [rad]); returns
    1 where the Python raises (the lead's ParameterError: Vh not a finite number > 0;
    ``round`` of a NaN or infinity), else 0."""
    t0 = cm[CRT_T0]
    psi0 = cm[CRT_PSI0]
    rate = cm[CRT_RATE]
    duration = cm[CRT_DURATION]
    vh = s[S_VH]
    # idvd.turn_entry_lead_rad's checks, then its arithmetic
    if not (math.isfinite(vh) and vh > 0.0):
        return 1
    if not (math.isfinite(turn_radius_m) and turn_radius_m > 0.0):
        return 1
    if not (math.isfinite(entry_lead_gain) and entry_lead_gain >= 0.0):
        return 1
    lead = entry_lead_gain * vh / turn_radius_m * 1.0
    for k in range(offsets_s.shape[0]):
        elapsed = s[S_TIME] + offsets_s[k] - t0
        psi = psi0 - rate * np_minimum(elapsed, duration)
        refs_out[k] = psi - (lead if elapsed < entry_lead_time_s else 0.0)
    turns = (s[S_PSI] - refs_out[0]) / _TWO_PI
    if not math.isfinite(turns):
        return 1
    shift = _TWO_PI * py_round(turns)
    for k in range(offsets_s.shape[0]):
        refs_out[k] = refs_out[k] + shift
    return 0


@numba.njit(cache=True, fastmath=False)
def crt_done(s: FloatArray, cm: FloatArray) -> bool:  # pragma: no cover - compiled
    """``ConstantRateTurn.final_turn_done``."""
    return bool(s[S_TIME] - cm[CRT_T0] >= cm[CRT_DURATION])
