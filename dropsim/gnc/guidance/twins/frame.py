"""Compiled twin of :func:`dropsim.gnc.guidance.frame.frame_heading` (the ``frame`` option).

Memory, float64[N_FRAME]: ``F_HEADING`` (the frame heading [rad]), ``F_LP_SET`` (1.0 once the
estimate has converged: the Python's ``wind_lp_ned_mps`` is not None), ``F_LP_N``, ``F_LP_E``
(the low-passed wind estimate [m/s]).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dropsim.gnc.guidance.frame import _FRAME_TIME_CONSTANT_S, _MIN_WIND_FOR_FRAME_MPS
from dropsim.gnc.guidance.twins.common import py_min
from dropsim.gnc.guidance.twins.layout import E_CONV, E_WE, E_WN
from dropsim.gnc.guidance.twins.pymath import py_hypot

_jit = numba.njit(cache=True, fastmath=False)

F_HEADING, F_LP_SET, F_LP_N, F_LP_E = range(4)
N_FRAME = 4


def initial_frame(assumed_wind_towards_rad: float) -> np.ndarray:
    """The memory at the assumed wind heading (``FrameMemory(heading)``)."""
    mem = np.zeros(N_FRAME)
    mem[F_HEADING] = assumed_wind_towards_rad
    return mem


@_jit
def frame_heading(
    est: np.ndarray, mem: np.ndarray, estimated_wind: bool, dt_s: float
) -> None:  # pragma: no cover - compiled
    """The frame after this sample, in place (``est``: layout ``E_*``)."""
    if not estimated_wind or est[E_CONV] == 0.0:
        return
    wn, we = est[E_WN], est[E_WE]
    if mem[F_LP_SET] == 0.0:
        n, e = wn, we
    else:
        a = py_min(1.0, dt_s / _FRAME_TIME_CONSTANT_S)
        n0, e0 = mem[F_LP_N], mem[F_LP_E]
        n, e = n0 + a * (wn - n0), e0 + a * (we - e0)
    mem[F_LP_SET] = 1.0
    mem[F_LP_N] = n
    mem[F_LP_E] = e
    if py_hypot(n, e) < _MIN_WIND_FOR_FRAME_MPS:
        return
    mem[F_HEADING] = math.atan2(e, n)
