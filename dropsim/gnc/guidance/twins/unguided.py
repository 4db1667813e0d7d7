"""Compiled twin of the ``unguided`` law (:class:`~dropsim.gnc.guidance.unguided.Unguided`):
zero brake at every sample, the estimated heading as the (unused) reference."""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.base import GuidanceContext, Phase
from dropsim.gnc.guidance.twins.layout import (
    E_PSI,
    N_OUT,
    O_BRAKE,
    O_FAIL,
    O_FRAME,
    O_FREEZE,
    O_N_EVENTS,
    O_PHASE,
)
from dropsim.gnc.guidance.unguided import UnguidedParams

FloatArray = NDArray[np.float64]

LP_CHI = 0  #: the frame heading reported (assumed_wind_towards_rad) [rad]
N_LP = 1
N_LM = 0  #: no memory

_UNGUIDED = float(Phase.UNGUIDED.code)


def pack(params: UnguidedParams, context: GuidanceContext) -> tuple[FloatArray, FloatArray]:
    """(parameters, memory) of an ``Unguided(params, context)``."""
    lp = np.zeros(N_LP)
    lp[LP_CHI] = context.assumed_wind_towards_rad
    return lp, np.zeros(N_LM)


@numba.njit(cache=True, fastmath=False)
def update(
    lp: FloatArray,
    lm: FloatArray,
    est: FloatArray,
    refs_out: FloatArray,
    out: FloatArray,
    events: FloatArray,
) -> None:  # pragma: no cover - compiled
    """One ``Unguided.update``: brake 0, no events."""
    out[:N_OUT] = 0.0
    refs_out[:] = est[E_PSI]
    out[O_PHASE] = _UNGUIDED
    out[O_FRAME] = lp[LP_CHI]
    out[O_FREEZE] = 0.0
    out[O_BRAKE] = 0.0
    out[O_N_EVENTS] = 0.0
    out[O_FAIL] = 0.0
