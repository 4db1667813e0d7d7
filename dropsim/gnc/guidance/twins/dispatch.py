"""Placeholder until the pattern laws' twins land: only the ``unguided`` law."""

from __future__ import annotations

import math
from typing import Any

import numba
import numpy as np

from dropsim.gnc.guidance.base import GuidanceContext, Phase
from dropsim.gnc.guidance.twins import layout as L

CODE_UNGUIDED = 3


def twin_for(
    law_cls: type, params: Any, context: GuidanceContext
) -> tuple[int, np.ndarray, np.ndarray]:
    from dropsim.gnc.guidance.unguided import Unguided

    if law_cls is Unguided:
        return CODE_UNGUIDED, np.array([context.assumed_wind_towards_rad]), np.zeros(1)
    raise L.TwinUnsupported(f"no compiled twin of {law_cls.__name__}")


_UNGUIDED_CODE = float(Phase.UNGUIDED.code)


@numba.njit(cache=True, fastmath=False)
def law_update(code, lp, lm, est, refs_out, out, events):  # pragma: no cover - compiled
    out[L.O_FAIL] = 0.0
    out[L.O_N_EVENTS] = 0.0
    if code == CODE_UNGUIDED:
        refs_out[:] = est[L.E_PSI]
        out[L.O_PHASE] = _UNGUIDED_CODE
        out[L.O_FRAME] = lp[0]
        out[L.O_FREEZE] = 0.0
        out[L.O_BRAKE] = 0.0
        return
    out[L.O_FAIL] = 1.0
    out[L.O_BRAKE] = math.nan
