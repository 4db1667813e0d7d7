"""Compiled twins of the scalar helpers the guidance laws share (:mod:`..common`,
:func:`dropsim.frames.wrap_angle`, :mod:`..final_approach`), and of the Python builtins
whose bits numba's own versions do not reproduce (``math.hypot`` is
:func:`.pymath.py_hypot`, re-exported here).

Every function here is written operation for operation as its Python source, over the
target-frame state array ``s`` (``layout.S_*``), so that the compiled laws give the same
floats as the Python ones (tests/unit/test_twin_phases.py).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.common import (
    CROSS_TRACK_TIME_CONSTANT_S,
    MAX_INTERCEPT_RAD,
    MAX_TAILWIND_FRACTION,
)
from dropsim.gnc.guidance.common import RAMP_TURN_ABOVE_RAD as RAMP_TURN_ABOVE_RAD
from dropsim.gnc.guidance.final_approach import (
    _FA_CROSS_TRACK_TIME_CONSTANT_S,
    _FA_MAX_OFFSET_RAD,
)
from dropsim.gnc.guidance.twins.layout import S_PSI, S_VH, S_W, S_WC, S_X, S_Y
from dropsim.gnc.guidance.twins.pymath import py_hypot as py_hypot

FloatArray = NDArray[np.float64]


_TWO_PI = 2.0 * math.pi


# -- Python's builtins ------------------------------------------------------------------------


@numba.njit(cache=True, fastmath=False)
def py_min(a: float, b: float) -> float:  # pragma: no cover - compiled
    """Python's ``min(a, b)`` of two floats: ``a`` unless ``b < a`` (so a NaN first stays)."""
    return b if b < a else a


@numba.njit(cache=True, fastmath=False)
def py_max(a: float, b: float) -> float:  # pragma: no cover - compiled
    """Python's ``max(a, b)`` of two floats: ``a`` unless ``b > a``."""
    return b if b > a else a


@numba.njit(cache=True, fastmath=False)
def np_minimum(a: float, b: float) -> float:  # pragma: no cover - compiled
    """``np.minimum`` of two floats: a NaN on either side, else the smaller (``b`` on a tie,
    which only tells ``0.0`` from ``-0.0``)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a < b else b


@numba.njit(cache=True, fastmath=False)
def py_round(x: float) -> float:  # pragma: no cover - compiled
    """Python's ``round(x)`` of a finite float, as the float of the int it returns: to the
    nearest, ties to even, and ``0`` never negative (``+ 0.0`` makes ``rint``'s ``-0.0``
    ``0.0``). The caller checks ``x`` is finite (where ``round`` raises)."""
    return float(np.rint(x) + 0.0)


@numba.njit(cache=True, fastmath=False)
def wrap_angle(angle_rad: float) -> float:  # pragma: no cover - compiled
    """:func:`dropsim.frames.wrap_angle` of a float: to (-pi, pi] [rad] (numba's float ``%``
    is Python's floored modulo)."""
    return math.pi - (math.pi - angle_rad) % _TWO_PI


# -- dropsim.gnc.guidance.common --------------------------------------------------------------


@numba.njit(cache=True, fastmath=False)
def planning_wind_mps(s: FloatArray) -> float:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.common.planning_wind_mps` [m/s]."""
    return py_min(s[S_W], MAX_TAILWIND_FRACTION * s[S_VH])


@numba.njit(cache=True, fastmath=False)
def line_heading(
    s: FloatArray, direction_rad: float, offset_m: float
) -> float:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.common.line_heading` [rad]."""
    c = math.cos(direction_rad)
    sn = math.sin(direction_rad)
    e = -s[S_X] * sn + (s[S_Y] - offset_m) * c
    w_par_x = -s[S_W]
    w_par_y = s[S_WC]
    w_perp = -w_par_x * sn + w_par_y * c
    sin_delta = (-e / CROSS_TRACK_TIME_CONSTANT_S - w_perp) / py_max(s[S_VH], 0.1)
    lim = math.sin(MAX_INTERCEPT_RAD)
    return direction_rad + math.asin(py_max(-lim, py_min(lim, sin_delta)))


@numba.njit(cache=True, fastmath=False)
def follow_line(
    s: FloatArray, direction_rad: float, offset_m: float
) -> float:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.common.follow_line` [rad]."""
    psi = line_heading(s, direction_rad, offset_m)
    return float(s[S_PSI] + wrap_angle(psi - s[S_PSI]))


@numba.njit(cache=True, fastmath=False)
def turn_refs(
    s: FloatArray,
    heading_rad: float,
    direction: int,
    turn_radius_m: float,
    offsets_s: FloatArray,
    out: FloatArray,
) -> None:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.common.turn_refs` into ``out`` (``len(offsets_s)``)."""
    rate = py_max(s[S_VH], 1.0) / turn_radius_m
    remaining = (direction * (heading_rad - s[S_PSI])) % _TWO_PI
    for k in range(offsets_s.shape[0]):
        out[k] = s[S_PSI] + direction * np_minimum(rate * offsets_s[k], remaining)


# -- dropsim.gnc.guidance.final_approach ------------------------------------------------------


@numba.njit(cache=True, fastmath=False)
def fa_offset_rad(s: FloatArray) -> float:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.final_approach.fa_offset_rad` [rad]."""
    sin_delta = (s[S_Y] / _FA_CROSS_TRACK_TIME_CONSTANT_S + s[S_WC]) / py_max(s[S_VH], 0.1)
    lim = math.sin(_FA_MAX_OFFSET_RAD)
    return math.asin(py_max(-lim, py_min(lim, sin_delta)))


@numba.njit(cache=True, fastmath=False)
def final_approach(s: FloatArray) -> float:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.final_approach.final_approach` [rad]."""
    psi = -math.pi + fa_offset_rad(s)
    return float(s[S_PSI] + wrap_angle(psi - s[S_PSI]))
