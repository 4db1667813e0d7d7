"""The final turn of the ``slegers2011`` law's twin (:class:`~dropsim.gnc.guidance.slegers2011
.Slegers2011`): the IDVD turn of :mod:`.final_turn`, planned at the TIP with the approach
time eq. (8) predicts and re-solved on schedule, in the winds ``final_turn.solve`` takes
(the estimate's, or the ``forecast`` drift model's band winds).

The state machine is :mod:`.pattern` (layout :mod:`.pattern_base`); the plans the Python
publishes for plots are not made.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.params import GuidanceParams
from dropsim.gnc.guidance.twins import final_turn
from dropsim.gnc.guidance.twins.common import planning_wind_mps
from dropsim.gnc.guidance.twins.drift import D_ON, band_wind_mps
from dropsim.gnc.guidance.twins.homing import approach_time_s
from dropsim.gnc.guidance.twins.layout import S_VV, S_Z
from dropsim.gnc.guidance.twins.pattern_base import (
    P_DT,
    P_R,
    drift,
    forecast_table,
    offsets,
    turn_memory,
    turn_params,
)

FloatArray = NDArray[np.float64]

_jit = numba.njit(cache=True, fastmath=False)


def pack_turn(params: GuidanceParams) -> tuple[FloatArray, int]:
    """(the turn's parameters, the size of its memory)."""
    tp = final_turn.pack_turn_params(params)
    return tp, int(final_turn.turn_mem_size(tp))


@_jit
def _winds(
    s: FloatArray, d: FloatArray, fc: FloatArray, tapp_final: float
) -> tuple[float, float]:  # pragma: no cover - compiled
    """W and W_app of ``final_turn.solve`` [m/s]."""
    if d[D_ON] == 0.0:
        W = planning_wind_mps(s)
        return W, W
    h_fa = s[S_VV] * tapp_final
    return band_wind_mps(d, fc, h_fa, -s[S_Z]), band_wind_mps(d, fc, 0.0, h_fa)


@_jit
def start_final_turn(lp: FloatArray, lm: FloatArray, s: FloatArray) -> bool:  # pragma: no cover
    """``Slegers2011.start_final_turn``; True where the Python raises."""
    d, fail = drift(lp, lm, s)
    if fail:
        return True
    fc = forecast_table(lp)
    tapp_final, fail = approach_time_s(s, lp[P_R], d, fc)
    if fail:
        return True
    W, W_app = _winds(s, d, fc, tapp_final)
    return (
        final_turn.turn_solve_start(
            s, turn_params(lp), tapp_final, lp[P_DT], W, W_app, turn_memory(lm)
        )
        != 0
    )


@_jit
def final_turn_refs(
    lp: FloatArray, lm: FloatArray, s: FloatArray, psi_out: FloatArray
) -> bool:  # pragma: no cover - compiled
    """``Slegers2011.final_turn_refs`` into ``psi_out`` (target frame [rad]); True where the
    Python raises."""
    tp = turn_params(lp)
    tm = turn_memory(lm)
    if final_turn.turn_update_due(s, tm):
        d, fail = drift(lp, lm, s)
        if fail:
            return True
        W, W_app = _winds(s, d, forecast_table(lp), tm[final_turn.M_TAPP_FINAL])
        if final_turn.turn_update(s, tp, lp[P_DT], W, W_app, tm) != 0:
            return True
    return final_turn.turn_refs(s, tp, tm, offsets(lp), psi_out) != 0


@_jit
def final_turn_done(lp: FloatArray, lm: FloatArray, s: FloatArray) -> bool:  # pragma: no cover
    """``Slegers2011.final_turn_done``."""
    return final_turn.turn_exit_due(s, turn_memory(lm))
