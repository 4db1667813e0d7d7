"""Compiled twin of the ``spiral`` law (:class:`~dropsim.gnc.guidance.spiral.Spiral`),
operation for operation as the Python, with the law contract of :mod:`.layout`:
:func:`pack` builds the parameters and the initial memory, :func:`update` is one
``Spiral.update``.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.base import GuidanceContext, Phase
from dropsim.gnc.guidance.spiral import SpiralParams
from dropsim.gnc.guidance.twins.common import (
    RAMP_TURN_ABOVE_RAD,
    follow_line,
    np_minimum,
    py_hypot,
    py_max,
    py_min,
    wrap_angle,
)
from dropsim.gnc.guidance.twins.frame_state import target_state
from dropsim.gnc.guidance.twins.layout import (
    EVENT_CODES,
    N_OUT,
    N_S,
    O_BRAKE,
    O_FAIL,
    O_FRAME,
    O_FREEZE,
    O_N_EVENTS,
    O_PHASE,
    S_PSI,
    S_TIME,
    S_VH,
    S_VV,
    S_W,
    S_WC,
    S_X,
    S_Y,
    S_Z,
    TwinUnsupported,
)

FloatArray = NDArray[np.float64]

# The parameters, float64[N_LP].
LP_HAS_RADIUS, LP_RADIUS = 0, 1  #: spiral_radius_m (LP_HAS_RADIUS 0.0: None)
LP_HAS_HFA, LP_HFA = 2, 3  #: approach_altitude_m (LP_HAS_HFA 0.0: None)
LP_RATE = 4  #: max_turn_rate_radps
LP_TN, LP_TE, LP_CHI = 5, 6, 7  #: the target (north, east) [m], the frame heading [rad]
LP_DT = 8  #: control_period_s
N_LP = 9
# The memory, float64[N_LM].
LM_PHASE = 0  #: Phase.code
LM_HAS_RADIUS, LM_RADIUS = 1, 2  #: the radius in use (LM_HAS_RADIUS 0.0: not yet set)
LM_FA_COURSE = 3  #: the final line's direction [rad]
N_LM = 4

_HOMING = float(Phase.HOMING.code)
_EM = float(Phase.ENERGY_MANAGEMENT.code)
_FA = float(Phase.FINAL_APPROACH.code)
_EM_EXIT = float(EVENT_CODES.index("em_exit"))
_FA_START = float(EVENT_CODES.index("fa_start"))


def pack(params: SpiralParams, context: GuidanceContext) -> tuple[FloatArray, FloatArray]:
    """(parameters, initial memory) of a ``Spiral(params, context)``."""
    if not isinstance(params, SpiralParams):
        raise TwinUnsupported(f"spiral twin: params are a {type(params).__name__}")
    lp = np.zeros(N_LP)
    if params.spiral_radius_m is not None:
        lp[LP_HAS_RADIUS] = 1.0
        lp[LP_RADIUS] = params.spiral_radius_m
    if params.approach_altitude_m is not None:
        lp[LP_HAS_HFA] = 1.0
        lp[LP_HFA] = params.approach_altitude_m
    lp[LP_RATE] = params.max_turn_rate_radps
    lp[LP_TN] = context.target_north_m
    lp[LP_TE] = context.target_east_m
    lp[LP_CHI] = context.assumed_wind_towards_rad
    lp[LP_DT] = context.control_period_s
    lm = np.zeros(N_LM)
    lm[LM_PHASE] = _HOMING
    lm[LM_HAS_RADIUS] = lp[LP_HAS_RADIUS]
    lm[LM_RADIUS] = lp[LP_RADIUS]
    return lp, lm


@numba.njit(cache=True, fastmath=False)
def course_heading(s: FloatArray, course_rad: float) -> float:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.spiral.course_heading` [rad]."""
    wx = -s[S_W]
    wy = s[S_WC]
    w_perp = -wx * math.sin(course_rad) + wy * math.cos(course_rad)
    sin_crab = -w_perp / py_max(s[S_VH], 0.1)
    return course_rad + math.asin(py_max(-1.0, py_min(1.0, sin_crab)))


@numba.njit(cache=True, fastmath=False)
def spiral_course_rad(s: FloatArray, radius_m: float) -> float:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.spiral.spiral_course_rad` [rad]."""
    d = py_hypot(s[S_X], s[S_Y])
    bearing = math.atan2(s[S_Y], s[S_X])
    return bearing + 0.5 * math.pi + math.atan((d - radius_m) / radius_m)


@numba.njit(cache=True, fastmath=False)
def ground_speed_mps(s: FloatArray, heading_rad: float) -> float:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.spiral.ground_speed_mps` [m/s]."""
    return py_hypot(
        -s[S_W] + s[S_VH] * math.cos(heading_rad),
        s[S_WC] + s[S_VH] * math.sin(heading_rad),
    )


@numba.njit(cache=True, fastmath=False)
def _ramped(
    s: FloatArray, psi_rad: float, rate: float, dt: float, refs: FloatArray
) -> None:  # pragma: no cover - compiled
    """``Spiral._ramped`` into ``refs`` (the offsets are ``k dt``, k = 1..len(refs))."""
    change = psi_rad - s[S_PSI]
    if abs(change) <= RAMP_TURN_ABOVE_RAD:
        refs[:] = psi_rad
        return
    sign = math.copysign(1.0, change)
    for k in range(refs.shape[0]):
        step = np_minimum(rate * (float(k + 1) * dt), abs(change))
        refs[k] = s[S_PSI] + sign * step


@numba.njit(cache=True, fastmath=False)
def _continued(s: FloatArray, psi_rad: float) -> float:  # pragma: no cover - compiled
    return float(s[S_PSI] + wrap_angle(psi_rad - s[S_PSI]))


@numba.njit(cache=True, fastmath=False)
def update(
    lp: FloatArray,
    lm: FloatArray,
    est: FloatArray,
    refs_out: FloatArray,
    out: FloatArray,
    events: FloatArray,
) -> None:  # pragma: no cover - compiled
    """One ``Spiral.update`` of the estimate ``est`` (``layout.E_*``): NED heading references
    into ``refs_out``, the output record into ``out`` (``layout.O_*``), its events into the
    rows of ``events``; the memory ``lm`` advances."""
    out[:N_OUT] = 0.0
    s = np.empty(N_S)
    chi = lp[LP_CHI]
    if target_state(est, lp[LP_TN], lp[LP_TE], chi, s) != 0:
        out[O_FAIL] = 1.0
        return
    if lm[LM_HAS_RADIUS] == 0.0:
        lm[LM_RADIUS] = 2.0 * py_max(s[S_VH], 0.1) / lp[LP_RATE]
        lm[LM_HAS_RADIUS] = 1.0
    r = lm[LM_RADIUS]
    rate = lp[LP_RATE]
    dt = lp[LP_DT]
    phase = lm[LM_PHASE]
    n_events = 0
    if phase == _HOMING and py_hypot(s[S_X], s[S_Y]) <= r:
        phase = _EM
    if lp[LP_HAS_HFA] != 0.0:
        h_fa = lp[LP_HFA]
    else:
        h_fa = r * s[S_VV] / py_max(s[S_VH], 0.1)
    if phase != _FA and -s[S_Z] <= h_fa:
        if phase == _EM:
            events[n_events, 0] = _EM_EXIT
            events[n_events, 1] = s[S_TIME]
            n_events += 1
        events[n_events, 0] = _FA_START
        events[n_events, 1] = s[S_TIME]
        n_events += 1
        phase = _FA
        lm[LM_FA_COURSE] = math.atan2(-s[S_Y], -s[S_X])
    lm[LM_PHASE] = phase
    if phase == _HOMING:
        psi = _continued(s, course_heading(s, math.atan2(-s[S_Y], -s[S_X])))
        _ramped(s, psi, rate, dt, refs_out)
    elif phase == _EM:
        psi = _continued(s, course_heading(s, spiral_course_rad(s, r)))
        if abs(psi - s[S_PSI]) > RAMP_TURN_ABOVE_RAD:
            _ramped(s, psi, rate, dt, refs_out)
        else:  # the circle's own turn rate over the horizon, clockwise
            circle_rate = ground_speed_mps(s, psi) / r
            for k in range(refs_out.shape[0]):
                refs_out[k] = psi + circle_rate * (float(k + 1) * dt)
    else:
        _ramped(s, follow_line(s, lm[LM_FA_COURSE], 0.0), rate, dt, refs_out)
    for k in range(refs_out.shape[0]):
        refs_out[k] = refs_out[k] + chi
    out[O_PHASE] = phase
    out[O_FRAME] = chi
    out[O_FREEZE] = 0.0
    out[O_BRAKE] = math.nan
    out[O_N_EVENTS] = float(n_events)
    out[O_FAIL] = 0.0
