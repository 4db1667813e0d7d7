"""The final turn of the ``constant_rate_turn`` law's twin
(:class:`~dropsim.gnc.guidance.constant_rate_turn.ConstantRateTurn`): the turn at ``Vh / R``
of :mod:`.phases` (``crt_*``), with the eq. (33) lead.

The state machine is :mod:`.pattern` (layout :mod:`.pattern_base`); the turn's parameters
are ``entry_lead_time_s`` and ``entry_lead_gain``.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.constant_rate_turn import ConstantRateTurnParams
from dropsim.gnc.guidance.twins import phases
from dropsim.gnc.guidance.twins.pattern_base import P_R, offsets, turn_memory, turn_params

FloatArray = NDArray[np.float64]

_jit = numba.njit(cache=True, fastmath=False)

T_LEAD_TIME, T_LEAD_GAIN = 0, 1


def pack_turn(params: ConstantRateTurnParams) -> tuple[FloatArray, int]:
    """(the turn's parameters, the size of its memory)."""
    tp = np.zeros(2)
    tp[T_LEAD_TIME] = params.entry_lead_time_s
    tp[T_LEAD_GAIN] = params.entry_lead_gain
    return tp, phases.CRT_MEM_SIZE


@_jit
def start_final_turn(lp: FloatArray, lm: FloatArray, s: FloatArray) -> bool:  # pragma: no cover
    """``ConstantRateTurn.start_final_turn`` (it cannot raise)."""
    phases.crt_start(s, lp[P_R], turn_memory(lm))
    return False


@_jit
def final_turn_refs(
    lp: FloatArray, lm: FloatArray, s: FloatArray, psi_out: FloatArray
) -> bool:  # pragma: no cover - compiled
    """``ConstantRateTurn.final_turn_refs`` into ``psi_out``; True where the Python raises."""
    tp = turn_params(lp)
    return (
        phases.crt_refs(
            s, lp[P_R], tp[T_LEAD_TIME], tp[T_LEAD_GAIN], turn_memory(lm), offsets(lp), psi_out
        )
        != 0
    )


@_jit
def final_turn_done(lp: FloatArray, lm: FloatArray, s: FloatArray) -> bool:  # pragma: no cover
    """``ConstantRateTurn.final_turn_done``."""
    return phases.crt_done(s, turn_memory(lm))
