"""The layout of the pattern twins' parameters and memory (:mod:`.pattern`), shared by the
state machine and its final turns (:mod:`.slegers2011`, :mod:`.constant_rate_turn`).

Parameters ``lp``: the scalars ``P_*``, then three blocks whose starts ``lp`` records:
the MPC's horizon offsets (``P_OFFSETS_AT``, ``horizon_steps`` of them), the forecast table
(``P_FC_AT``, :func:`.drift.pack_forecast`) and the final turn's own parameters
(``P_TURN_AT``, ``P_TURN_SIZE`` of them). Memory ``lm``: the scalars ``M_*`` (the
:class:`~dropsim.gnc.guidance.pattern.PatternLaw`'s attributes), the frame memory
(:mod:`.frame`), the reach memory (:mod:`.phases`), scratch room for the target-frame state
before and after the side's mirroring and for the drift, then the final turn's memory
(``M_TURN``). Flags are 1.0 or 0.0, the EM leg its code in
:data:`.energy_management.EM_LEGS`, the phase its :attr:`Phase.code`.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.base import Phase
from dropsim.gnc.guidance.twins.drift import D_ON, N_DRIFT, forecast_drift
from dropsim.gnc.guidance.twins.frame import F_HEADING, N_FRAME
from dropsim.gnc.guidance.twins.layout import N_S
from dropsim.gnc.guidance.twins.phases import REACH_MEM_SIZE

FloatArray = NDArray[np.float64]

_jit = numba.njit(cache=True, fastmath=False)

# -- lp ----------------------------------------------------------------------------------------
P_KIND = 0  #: which final turn: KIND_SLEGERS2011 or KIND_CONSTANT_RATE_TURN
P_TN, P_TE = 1, 2  #: the target, NED [m]
P_HP = 3  #: horizon_steps
P_DT = 4  #: control_period_s [s]
P_ESTIMATED_FRAME = 5  #: frame == "estimated_wind"
P_FREEZE = 6  #: air_data_after_tip == "freeze"
P_WATCH = 7  #: unreachable_target == "min_miss"
P_BEST = 8  #: final_turn_side == "best"
P_FORECAST = 9  #: drift_model == "forecast"
P_LAG = 10  #: wind_estimate_lag_s [s]
P_AWAY, P_CYCLE, P_R, P_TAPP = 11, 12, 13, 14  #: away, cycle, turn radius [m]; Tapp_des [s]
P_BACKING = 15  #: strong_wind_approach == "backing"
P_OFFSETS_AT, P_FC_AT, P_TURN_AT, P_TURN_SIZE = 16, 17, 18, 19
N_P = 20

KIND_SLEGERS2011 = 0
KIND_CONSTANT_RATE_TURN = 1

# -- lm ----------------------------------------------------------------------------------------
M_PHASE = 0  #: Phase.code
M_FIRST = 1  #: the first update is still to come
M_LEG = 2  #: em_leg (code)
M_EM_EXITED = 3
M_GAVE_UP = 4
M_WATCHED = 5  #: reach_watched
M_MM_BACKING = 6  #: min_miss_from_backing
M_BACKING_SIDE = 7  #: +1.0 or -1.0
M_SIDE = 8  #: +1.0 the paper's side, -1.0 mirrored
M_EST_ALT = 9  #: _estimate_altitude_m [m]
M_FRAME = 10  #: the frame memory, N_FRAME
M_REACH = M_FRAME + N_FRAME  #: the reach memory, REACH_MEM_SIZE
M_S_FRAME = M_REACH + REACH_MEM_SIZE  #: scratch: the state in the frame, N_S
M_S = M_S_FRAME + N_S  #: scratch: the state as the current side sees it, N_S
M_DRIFT = M_S + N_S  #: scratch: the drift, N_DRIFT
M_TURN = M_DRIFT + N_DRIFT  #: the final turn's memory from here on

EM = float(Phase.ENERGY_MANAGEMENT.code)
HOMING = float(Phase.HOMING.code)
FINAL_TURN = float(Phase.FINAL_TURN.code)
FINAL_APPROACH = float(Phase.FINAL_APPROACH.code)
BACKING = float(Phase.BACKING_APPROACH.code)
MIN_MISS = float(Phase.MIN_MISS.code)


@_jit
def offsets(lp: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """The horizon's offsets [s] (a view of ``lp``)."""
    at = int(lp[P_OFFSETS_AT])
    return lp[at : at + int(lp[P_HP])]


@_jit
def forecast_table(lp: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """The packed forecast (a view of ``lp``)."""
    return lp[int(lp[P_FC_AT]) : int(lp[P_TURN_AT])]


@_jit
def turn_params(lp: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """The final turn's parameters (a view of ``lp``)."""
    at = int(lp[P_TURN_AT])
    return lp[at : at + int(lp[P_TURN_SIZE])]


@_jit
def turn_memory(lm: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """The final turn's memory (a view of ``lm``)."""
    return lm[M_TURN:]


@_jit
def drift(
    lp: FloatArray, lm: FloatArray, s: FloatArray
) -> tuple[FloatArray, bool]:  # pragma: no cover
    """``PatternLaw.drift(s)``: the drift array (``D_ON`` 0.0: ``None``) and whether the
    Python raises."""
    d = lm[M_DRIFT : M_DRIFT + N_DRIFT]
    if lp[P_FORECAST] == 0.0:
        d[D_ON] = 0.0
        return d, False
    fail = forecast_drift(
        forecast_table(lp), s, lm[M_FRAME + F_HEADING], lm[M_SIDE], lm[M_EST_ALT], d
    )
    return d, fail
