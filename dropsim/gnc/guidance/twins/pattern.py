"""Compiled twin of the pattern's state machine (:class:`~dropsim.gnc.guidance.pattern
.PatternLaw`) for its two built-in laws, ``slegers2011`` and ``constant_rate_turn``.

:func:`update` is :meth:`PatternLaw.update` operation for operation: the frame during energy
management, the target-frame state and its mirrored view on the side flown, the altitude
the wind estimate belongs to, the entry rule of the first update, the min-miss watch, the
rows of :data:`~dropsim.gnc.guidance.pattern.TRANSITIONS` in their order with their guards
and events, the phase's law and the references in NED. The final turn is the law's
(:mod:`.slegers2011`, :mod:`.constant_rate_turn`), chosen by ``lp[P_KIND]``. Parameters and
memory are laid out in :mod:`.pattern_base`; :func:`pack` builds them. Where the Python
raises, ``out[O_FAIL]`` is set and the update returns (the drop is re-flown in Python).
"""

from __future__ import annotations

import math
import platform
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.base import GuidanceContext
from dropsim.gnc.guidance.constant_rate_turn import ConstantRateTurn
from dropsim.gnc.guidance.params import PatternParams
from dropsim.gnc.guidance.pattern import _MAX_ESTIMATE_LAG_M
from dropsim.gnc.guidance.slegers2011 import Slegers2011
from dropsim.gnc.guidance.twins import constant_rate_turn as crt
from dropsim.gnc.guidance.twins import phases
from dropsim.gnc.guidance.twins import slegers2011 as sy
from dropsim.gnc.guidance.twins.analytic import EXACT_POW
from dropsim.gnc.guidance.twins.common import final_approach, py_min
from dropsim.gnc.guidance.twins.drift import pack_forecast
from dropsim.gnc.guidance.twins.energy_management import (
    LEG_NONE,
    TURN_TO_DOWNWIND,
    TURN_TO_UPWIND,
    below_zstart,
    energy_management,
    first_leg,
)
from dropsim.gnc.guidance.twins.frame import F_HEADING, N_FRAME, frame_heading, initial_frame
from dropsim.gnc.guidance.twins.frame_state import mirrored, target_state
from dropsim.gnc.guidance.twins.homing import homing, tip_reached
from dropsim.gnc.guidance.twins.layout import (
    EVENT_CODES,
    MAX_EVENTS,
    N_S,
    O_BRAKE,
    O_FAIL,
    O_FRAME,
    O_FREEZE,
    O_N_EVENTS,
    O_PHASE,
    S_CONV,
    S_TIME,
    S_VV,
    S_Y,
    S_Z,
    TwinUnsupported,
)
from dropsim.gnc.guidance.twins.pattern_base import (
    BACKING,
    EM,
    FINAL_APPROACH,
    FINAL_TURN,
    HOMING,
    KIND_CONSTANT_RATE_TURN,
    KIND_SLEGERS2011,
    M_BACKING_SIDE,
    M_EM_EXITED,
    M_EST_ALT,
    M_FIRST,
    M_FRAME,
    M_GAVE_UP,
    M_LEG,
    M_MM_BACKING,
    M_PHASE,
    M_REACH,
    M_S,
    M_S_FRAME,
    M_SIDE,
    M_TURN,
    M_WATCHED,
    MIN_MISS,
    N_P,
    P_AWAY,
    P_BACKING,
    P_BEST,
    P_CYCLE,
    P_DT,
    P_ESTIMATED_FRAME,
    P_FC_AT,
    P_FORECAST,
    P_FREEZE,
    P_HP,
    P_KIND,
    P_LAG,
    P_OFFSETS_AT,
    P_R,
    P_TAPP,
    P_TE,
    P_TN,
    P_TURN_AT,
    P_TURN_SIZE,
    P_WATCH,
    drift,
    forecast_table,
    offsets,
)
from dropsim.gnc.guidance.twins.phases import REACH_MEM_SIZE

FloatArray = NDArray[np.float64]

_jit = numba.njit(cache=True, fastmath=False)

_EM_SKIPPED = float(EVENT_CODES.index("em_skipped"))
_UNREACHABLE = float(EVENT_CODES.index("unreachable"))
_EM_EXIT = float(EVENT_CODES.index("em_exit"))
_TIP = float(EVENT_CODES.index("tip"))
_FA_START = float(EVENT_CODES.index("fa_start"))
_NO_EVENT = -1.0

_KINDS = {Slegers2011: KIND_SLEGERS2011, ConstantRateTurn: KIND_CONSTANT_RATE_TURN}


def pack(
    law_cls: type[Any], params: PatternParams, context: GuidanceContext
) -> tuple[FloatArray, FloatArray]:
    """(parameters, initial memory) of ``law_cls(params, context)``, ``law_cls`` one of
    :class:`Slegers2011` and :class:`ConstantRateTurn` (exactly; a subclass is a plug-in).

    Raises
    ------
    TwinUnsupported
        Another class, what the law's constructor refuses (it then raises in Python), or a
        machine where the twin cannot reproduce CPython's ``x ** 2`` (:mod:`.analytic`).
    """
    kind = _KINDS.get(law_cls)
    if kind is None:
        raise TwinUnsupported(f"{law_cls.__name__} has no compiled pattern twin")
    if not EXACT_POW:
        raise TwinUnsupported(f"no exact x ** 2 on a {platform.machine()} machine")
    if not isinstance(params, law_cls.Params):
        raise TwinUnsupported(f"params: expected {law_cls.Params.__name__}")
    forecast_on = getattr(params, "drift_model", "constant") == "forecast"
    if forecast_on and context.forecast is None:
        raise TwinUnsupported("drift_model 'forecast' without a forecast (the law refuses it)")
    if kind == KIND_SLEGERS2011:
        tp, turn_mem = sy.pack_turn(params)
    else:
        tp, turn_mem = crt.pack_turn(params)
    fc = pack_forecast(context.forecast if forecast_on else None)
    offs = context.horizon_offsets_s
    head = np.zeros(N_P)
    head[P_KIND] = kind
    head[P_TN] = context.target_north_m
    head[P_TE] = context.target_east_m
    head[P_HP] = context.horizon_steps
    head[P_DT] = context.control_period_s
    head[P_ESTIMATED_FRAME] = params.frame == "estimated_wind"
    head[P_FREEZE] = params.air_data_after_tip == "freeze"
    head[P_WATCH] = params.unreachable_target == "min_miss"
    side = getattr(params, "final_turn_side", "left")
    head[P_BEST] = side == "best"
    head[P_FORECAST] = forecast_on
    head[P_LAG] = context.wind_estimate_lag_s
    head[P_AWAY] = params.away_distance_m
    head[P_CYCLE] = params.cycle_distance_m
    head[P_R] = params.turn_radius_m
    head[P_TAPP] = params.approach_time_s
    head[P_BACKING] = params.strong_wind_approach == "backing"
    head[P_OFFSETS_AT] = N_P
    head[P_FC_AT] = N_P + offs.size
    head[P_TURN_AT] = N_P + offs.size + fc.size
    head[P_TURN_SIZE] = tp.size
    lp = np.concatenate((head, offs, fc, tp))

    lm = np.zeros(M_TURN + turn_mem)
    lm[M_PHASE] = FINAL_TURN if context.start == "tip" else EM
    lm[M_FIRST] = 1.0
    lm[M_LEG] = LEG_NONE
    lm[M_BACKING_SIDE] = 1.0
    lm[M_SIDE] = -1.0 if side == "right" else 1.0
    lm[M_EST_ALT] = 0.0
    lm[M_FRAME : M_FRAME + N_FRAME] = initial_frame(context.assumed_wind_towards_rad)
    lm[M_REACH : M_REACH + REACH_MEM_SIZE] = 0.0  # ReachMemory(): within reach
    return lp, lm


# -- the final turn of the law ----------------------------------------------------------------


@_jit
def _start_final_turn(lp: FloatArray, lm: FloatArray, s: FloatArray) -> bool:  # pragma: no cover
    if lp[P_KIND] == KIND_SLEGERS2011:
        return sy.start_final_turn(lp, lm, s)
    return crt.start_final_turn(lp, lm, s)


@_jit
def _final_turn_refs(
    lp: FloatArray, lm: FloatArray, s: FloatArray, psi_out: FloatArray
) -> bool:  # pragma: no cover - compiled
    if lp[P_KIND] == KIND_SLEGERS2011:
        return sy.final_turn_refs(lp, lm, s, psi_out)
    return crt.final_turn_refs(lp, lm, s, psi_out)


@_jit
def _final_turn_done(lp: FloatArray, lm: FloatArray, s: FloatArray) -> bool:  # pragma: no cover
    if lp[P_KIND] == KIND_SLEGERS2011:
        return sy.final_turn_done(lp, lm, s)
    return crt.final_turn_done(lp, lm, s)


# -- the state machine -------------------------------------------------------------------------


@_jit
def _view(lm: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """``PatternLaw.view`` of the state in the frame, into the scratch state."""
    s_frame = lm[M_S_FRAME : M_S_FRAME + N_S]
    s = lm[M_S : M_S + N_S]
    if lm[M_SIDE] == 1.0:
        s[:] = s_frame
    else:
        mirrored(s_frame, s)
    return s


@_jit
def _after_tip(lm: FloatArray) -> bool:  # pragma: no cover - compiled
    phase = lm[M_PHASE]
    return bool(
        phase == FINAL_TURN
        or phase == FINAL_APPROACH
        or phase == BACKING
        or (phase == MIN_MISS and lm[M_MM_BACKING] != 0.0)
    )


@_jit
def _event(code: float, t: float, out: FloatArray, events: FloatArray) -> bool:  # pragma: no cover
    """Append an event; True (a failure: re-fly in Python) when the array is full."""
    n = int(out[O_N_EVENTS])
    if n >= MAX_EVENTS:
        return True
    events[n, 0] = code
    events[n, 1] = t
    out[O_N_EVENTS] = n + 1
    return False


@_jit
def _choose_homing_side(lp: FloatArray, lm: FloatArray, s: FloatArray) -> None:  # pragma: no cover
    if lp[P_BEST] == 0.0:
        return
    y = lm[M_SIDE] * s[S_Y]
    side = 1.0 if y >= 0.0 else -1.0
    if side != lm[M_SIDE]:
        lm[M_SIDE] = side
        lm[M_LEG] = LEG_NONE


@_jit
def _start(
    lp: FloatArray, lm: FloatArray, s: FloatArray, out: FloatArray, events: FloatArray
) -> bool:  # pragma: no cover - compiled
    """``PatternLaw._start``; True where the Python raises."""
    if lm[M_PHASE] == FINAL_TURN:
        if _event(_TIP, s[S_TIME], out, events):
            return True
        return _start_final_turn(lp, lm, s)
    lm[M_LEG] = first_leg(s, lp[P_AWAY])
    d, fail = drift(lp, lm, s)
    if fail:
        return True
    below, fail = below_zstart(s, lp[P_R], lp[P_TAPP], d, forecast_table(lp))
    if fail:
        return True
    if below:
        if _event(_EM_SKIPPED, s[S_TIME], out, events):
            return True
        lm[M_PHASE] = HOMING
        _choose_homing_side(lp, lm, s)
    return False


@_jit
def _transition(
    lp: FloatArray,
    lm: FloatArray,
    s: FloatArray,
    source: float,
    target: float,
    first: float,
    second: float,
    out: FloatArray,
    events: FloatArray,
) -> bool:  # pragma: no cover - compiled
    """``PatternLaw._transition`` of the row (``source``, ``target``, events ``first``,
    ``second``; ``_NO_EVENT`` for none); True where the Python raises."""
    for name in (first, second):
        if name == _NO_EVENT:
            continue
        if name == _EM_EXIT:
            if lm[M_EM_EXITED] != 0.0:
                continue
            lm[M_EM_EXITED] = 1.0
        if _event(name, s[S_TIME], out, events):
            return True
    lm[M_PHASE] = target
    if target == MIN_MISS:
        lm[M_LEG] = LEG_NONE
        lm[M_MM_BACKING] = 1.0 if source == BACKING else 0.0
    if source == MIN_MISS:
        phases.reach_mem_reset(lm[M_REACH : M_REACH + REACH_MEM_SIZE])
        if target == EM:
            lm[M_LEG] = first_leg(s, lp[P_AWAY])
    if target == HOMING:
        _choose_homing_side(lp, lm, s)
    if target == FINAL_TURN:
        return _start_final_turn(lp, lm, s)
    return False


@_jit
def _below_zstart(
    lp: FloatArray, lm: FloatArray, s: FloatArray
) -> tuple[bool, bool]:  # pragma: no cover
    d, fail = drift(lp, lm, s)
    if fail:
        return False, True
    return below_zstart(s, lp[P_R], lp[P_TAPP], d, forecast_table(lp))


@_jit
def _tip_reached(
    lp: FloatArray, lm: FloatArray, s: FloatArray
) -> tuple[bool, bool]:  # pragma: no cover
    d, fail = drift(lp, lm, s)
    if fail:
        return False, True
    return tip_reached(s, lp[P_R], d, forecast_table(lp))


@_jit
def _guard(
    lp: FloatArray, lm: FloatArray, s: FloatArray, row: int
) -> tuple[bool, bool]:  # pragma: no cover
    """The guard of ``TRANSITIONS[row]``: (holds, fail)."""
    watched = lm[M_WATCHED] != 0.0
    from_backing = lm[M_MM_BACKING] != 0.0
    if row == 0:  # EM -> HOMING
        return _below_zstart(lp, lm, s)
    if row <= 3:  # EM, HOMING, BACKING -> MIN_MISS
        return lm[M_GAVE_UP] != 0.0, False
    if row == 4:  # MIN_MISS -> EM
        if not (watched and not from_backing and phases.within_reach_again(s)):
            return False, False
        below, fail = _below_zstart(lp, lm, s)
        return not below, fail
    if row == 5:  # MIN_MISS -> HOMING
        return watched and not from_backing and phases.within_reach_again(s), False
    if row == 6:  # MIN_MISS -> BACKING
        return watched and from_backing and phases.within_reach_again(s), False
    if row == 7:  # EM -> BACKING
        due = phases.backing_due(s, lp[P_BACKING] != 0.0, False)
        return due == 1, due < 0
    if row == 8:  # HOMING -> BACKING
        tip, fail = _tip_reached(lp, lm, s)
        if fail or not tip:
            return False, fail
        due = phases.backing_due(s, lp[P_BACKING] != 0.0, True)
        return due == 1, due < 0
    if row == 9:  # HOMING -> FINAL_TURN
        return _tip_reached(lp, lm, s)
    return _final_turn_done(lp, lm, s), False  # FINAL_TURN -> FINAL_APPROACH


# The rows of TRANSITIONS: source, target and up to two events.
_ROWS = np.array(
    [
        (EM, HOMING, _EM_EXIT, _NO_EVENT),
        (EM, MIN_MISS, _UNREACHABLE, _EM_EXIT),
        (HOMING, MIN_MISS, _UNREACHABLE, _NO_EVENT),
        (BACKING, MIN_MISS, _UNREACHABLE, _NO_EVENT),
        (MIN_MISS, EM, _NO_EVENT, _NO_EVENT),
        (MIN_MISS, HOMING, _NO_EVENT, _NO_EVENT),
        (MIN_MISS, BACKING, _NO_EVENT, _NO_EVENT),
        (EM, BACKING, _EM_EXIT, _FA_START),
        (HOMING, BACKING, _FA_START, _NO_EVENT),
        (HOMING, FINAL_TURN, _TIP, _NO_EVENT),
        (FINAL_TURN, FINAL_APPROACH, _FA_START, _NO_EVENT),
    ]
)


@_jit
def _phase_law(
    lp: FloatArray, lm: FloatArray, s: FloatArray, psi_out: FloatArray
) -> tuple[bool, float, bool]:  # pragma: no cover - compiled
    """``PatternLaw._phase_law``: (True: the headings are in ``psi_out``, else the one
    heading [rad]; fail)."""
    phase = lm[M_PHASE]
    offs = offsets(lp)
    R = lp[P_R]
    if phase == EM:
        leg, ramped, psi, fail = energy_management(
            s, R, lp[P_AWAY], lp[P_CYCLE], lp[P_TAPP], int(lm[M_LEG]), offs, psi_out
        )
        lm[M_LEG] = leg
        return ramped, psi, fail
    if phase == HOMING:
        leg = lm[M_LEG]
        in_end_turn = leg == TURN_TO_UPWIND or leg == TURN_TO_DOWNWIND
        ramped, psi = homing(s, R, offs, in_end_turn, psi_out)
        return ramped, psi, False
    if phase == FINAL_TURN:
        return True, 0.0, _final_turn_refs(lp, lm, s, psi_out)
    if phase == MIN_MISS:
        ramped, psi = phases.min_miss(s, R, offs, psi_out)
        return ramped, psi, False
    if phase == BACKING:
        psi, side, failed = phases.backing_approach(s, int(lm[M_BACKING_SIDE]), lp[P_DT])
        lm[M_BACKING_SIDE] = side
        return False, psi, failed != 0
    return False, final_approach(s), False


@_jit
def _advance(
    lp: FloatArray, lm: FloatArray, s: FloatArray, out: FloatArray, events: FloatArray
) -> tuple[FloatArray, bool]:  # pragma: no cover - compiled
    """The entry rule of the first update, the min-miss watch and the transition table:
    (the state as the side flown after them sees it, fail)."""
    side = lm[M_SIDE]
    if lm[M_FIRST] != 0.0:
        lm[M_FIRST] = 0.0
        if _start(lp, lm, s, out, events):
            return s, True
        if lm[M_SIDE] != side:  # the side was chosen: the rest sees its view
            side = lm[M_SIDE]
            s = _view(lm)
    lm[M_GAVE_UP] = 0.0
    watched = lp[P_WATCH] != 0.0 and s[S_CONV] != 0.0
    lm[M_WATCHED] = 1.0 if watched else 0.0
    phase = lm[M_PHASE]
    if watched and (phase == EM or phase == HOMING or phase == BACKING):
        gave_up = phases.give_up(s, lm[M_REACH : M_REACH + REACH_MEM_SIZE])
        lm[M_GAVE_UP] = 1.0 if gave_up else 0.0
    for row in range(_ROWS.shape[0]):
        if _ROWS[row, 0] != lm[M_PHASE]:
            continue
        holds, fail = _guard(lp, lm, s, row)
        if fail:
            return s, True
        if not holds:
            continue
        source, target = _ROWS[row, 0], _ROWS[row, 1]
        if _transition(lp, lm, s, source, target, _ROWS[row, 2], _ROWS[row, 3], out, events):
            return s, True
        if lm[M_SIDE] != side:
            side = lm[M_SIDE]
            s = _view(lm)
    return s, False


@_jit
def _references(
    lm: FloatArray, ramped: bool, psi: float, refs_out: FloatArray
) -> None:  # pragma: no cover - compiled
    """``PatternLaw._references``: the phase law's heading ``psi`` (or, ``ramped``, the
    headings already in ``refs_out``) in NED, in place."""
    chi = lm[M_FRAME + F_HEADING]
    side = lm[M_SIDE]
    if not ramped:
        refs_out[:] = side * psi + chi
    elif side == 1.0:
        for k in range(refs_out.size):
            refs_out[k] = refs_out[k] + chi
    else:
        for k in range(refs_out.size):
            refs_out[k] = chi - refs_out[k]


@_jit
def update(
    lp: FloatArray,
    lm: FloatArray,
    est: FloatArray,
    refs_out: FloatArray,
    out: FloatArray,
    events: FloatArray,
) -> None:  # pragma: no cover - compiled
    """One ``PatternLaw.update`` of the navigation estimate ``est`` (layout ``E_*``):
    ``refs_out`` the NED heading references, ``out`` the output record (``O_*``),
    ``events`` its events in the order the Python appends them."""
    out[O_N_EVENTS] = 0.0
    out[O_FAIL] = 0.0
    out[O_BRAKE] = math.nan
    if lm[M_PHASE] == EM:
        frame_heading(est, lm[M_FRAME : M_FRAME + N_FRAME], lp[P_ESTIMATED_FRAME] != 0.0, lp[P_DT])
    s_frame = lm[M_S_FRAME : M_S_FRAME + N_S]
    if target_state(est, lp[P_TN], lp[P_TE], lm[M_FRAME + F_HEADING], s_frame) != 0:
        out[O_FAIL] = 1.0
        return
    freeze = lp[P_FREEZE] != 0.0
    if not (freeze and _after_tip(lm)):  # the air data are still estimated
        lag_m = s_frame[S_VV] * lp[P_LAG]
        lm[M_EST_ALT] = -s_frame[S_Z] + py_min(lag_m, _MAX_ESTIMATE_LAG_M)
    s, fail = _advance(lp, lm, _view(lm), out, events)
    if fail:
        out[O_FAIL] = 1.0
        return
    ramped, psi, fail = _phase_law(lp, lm, s, refs_out)
    if fail:
        out[O_FAIL] = 1.0
        return
    _references(lm, ramped, psi, refs_out)
    out[O_PHASE] = lm[M_PHASE]
    out[O_FRAME] = lm[M_FRAME + F_HEADING]
    out[O_FREEZE] = 1.0 if (freeze and _after_tip(lm)) else 0.0
