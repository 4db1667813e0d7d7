"""Compiled twins of :func:`~dropsim.gnc.guidance.base.target_state` and
:func:`~dropsim.gnc.guidance.base.mirrored`: the estimate array (``layout.E_*``) expressed
in a target frame, the target-frame state array (``layout.S_*``), operation for operation
as the Python."""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.base import TargetFrameState
from dropsim.gnc.guidance.twins.common import wrap_angle
from dropsim.gnc.guidance.twins.layout import (
    E_CONV,
    E_D,
    E_E,
    E_N,
    E_P,
    E_PHI,
    E_PSI,
    E_Q,
    E_R,
    E_THETA,
    E_TIME,
    E_VD,
    E_VH,
    E_VN,
    E_VV,
    E_WE,
    E_WN,
    N_EST,
    N_S,
    S_CONV,
    S_PSI,
    S_PSIDOT,
    S_TIME,
    S_VH,
    S_VV,
    S_W,
    S_WC,
    S_X,
    S_Y,
    S_Z,
)
from dropsim.gnc.navigation import Estimate

FloatArray = NDArray[np.float64]


@numba.njit(cache=True, fastmath=False)
def target_state(
    est: FloatArray,
    target_north_m: float,
    target_east_m: float,
    chi_rad: float,
    s_out: FloatArray,
) -> int:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.base.target_state` of the estimate ``est`` into
    ``s_out``; returns 1 (and leaves ``s_out`` unspecified) where the Python raises (the
    sine or cosine of an infinite angle: ``math``'s domain error), else 0."""
    phi = est[E_PHI]
    theta = est[E_THETA]
    if math.isinf(phi) or math.isinf(theta) or math.isinf(chi_rad):
        return 1
    dn = est[E_N] - target_north_m
    de = est[E_E] - target_east_m
    c = math.cos(chi_rad)
    s = math.sin(chi_rad)
    wn = est[E_WN]
    we = est[E_WE]
    s_out[S_TIME] = est[E_TIME]
    s_out[S_X] = c * dn + s * de
    s_out[S_Y] = -s * dn + c * de
    s_out[S_Z] = est[E_D]
    s_out[S_PSI] = wrap_angle(est[E_PSI] - chi_rad)
    s_out[S_PSIDOT] = (est[E_Q] * math.sin(phi) + est[E_R] * math.cos(phi)) / math.cos(theta)
    s_out[S_W] = -(c * wn + s * we)
    s_out[S_WC] = -s * wn + c * we
    s_out[S_VH] = est[E_VH]
    s_out[S_VV] = est[E_VV]
    s_out[S_CONV] = 1.0 if est[E_CONV] != 0.0 else 0.0  # bool(): NaN is true
    return 0


@numba.njit(cache=True, fastmath=False)
def mirrored(s: FloatArray, s_out: FloatArray) -> None:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.base.mirrored` of ``s`` into ``s_out`` (not ``s``)."""
    s_out[S_TIME] = s[S_TIME]
    s_out[S_X] = s[S_X]
    s_out[S_Y] = -s[S_Y]
    s_out[S_Z] = s[S_Z]
    s_out[S_PSI] = -s[S_PSI]
    s_out[S_PSIDOT] = -s[S_PSIDOT]
    s_out[S_W] = s[S_W]
    s_out[S_WC] = -s[S_WC]
    s_out[S_VH] = s[S_VH]
    s_out[S_VV] = s[S_VV]
    s_out[S_CONV] = s[S_CONV]


def state_array(s: TargetFrameState) -> FloatArray:
    """The array ``layout.S_*`` of a target-frame state (tests; packing in Python)."""
    out = np.empty(N_S)
    out[S_TIME] = s.time_s
    out[S_X] = s.x_m
    out[S_Y] = s.y_m
    out[S_Z] = s.z_m
    out[S_PSI] = s.psi_rad
    out[S_PSIDOT] = s.psidot_radps
    out[S_W] = s.W_mps
    out[S_WC] = s.W_cross_mps
    out[S_VH] = s.Vh_mps
    out[S_VV] = s.Vv_mps
    out[S_CONV] = 1.0 if s.wind_converged else 0.0
    return out


def estimate_array(est: Estimate) -> FloatArray:
    """The array ``layout.E_*`` of a navigation estimate (tests; packing in Python)."""
    out = np.empty(N_EST)
    out[E_TIME] = est.time_s
    out[E_N : E_D + 1] = est.position_ned_m
    out[E_VN : E_VD + 1] = est.velocity_ned_mps
    out[E_PHI : E_PSI + 1] = est.euler_rad
    out[E_P : E_R + 1] = est.rate_body_radps
    out[E_WN : E_WE + 1] = est.wind_ned_mps
    out[E_VH] = est.airspeed_h_mps
    out[E_VV] = est.sink_rate_mps
    out[E_CONV] = 1.0 if est.wind_converged else 0.0
    return out
