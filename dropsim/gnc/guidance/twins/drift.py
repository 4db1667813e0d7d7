"""Compiled twins of the ``forecast`` drift model (:mod:`dropsim.gnc.guidance.drift`) and of
the forecast's lookups (:class:`dropsim.gnc.forecast.WindForecast`).

Layouts:

* the forecast table, float64[1 + 3 n] (:func:`pack_forecast`): ``n``, then the altitudes,
  the north and the east components;
* a forecast mapped onto one estimate (:class:`~dropsim.gnc.guidance.drift.ForecastDrift`),
  float64[N_DRIFT]: ``D_ON`` (1.0; 0.0 is the paper's constant wind, ``drift=None``), the
  frame's x axis ``D_AXN``, ``D_AXE``, the complex ratio ``D_RRE + i D_RIM``, the shift
  ``D_SRE + i D_SIM`` and ``D_VH``.

The complex arithmetic is written out as CPython does it (``_Py_c_prod``, ``_Py_c_quot``:
Smith's division, and ``abs`` the C library's ``hypot``), ``np.interp`` as numpy's
``arr_interp`` does it.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dropsim.gnc.forecast import WindForecast
from dropsim.gnc.guidance.common import MAX_TAILWIND_FRACTION
from dropsim.gnc.guidance.drift import MIN_SCALED_FORECAST_MPS
from dropsim.gnc.guidance.twins.common import py_max, py_min
from dropsim.gnc.guidance.twins.layout import S_VH, S_W, S_WC

_jit = numba.njit(cache=True, fastmath=False)

D_ON, D_AXN, D_AXE, D_RRE, D_RIM, D_SRE, D_SIM, D_VH = range(8)
N_DRIFT = 8


def pack_forecast(forecast: WindForecast | None) -> np.ndarray:
    """The forecast table as float64[1 + 3 n] (``[0.0]`` without a forecast)."""
    if forecast is None:
        return np.zeros(1)
    return np.concatenate(
        (
            [float(forecast.altitude_m.size)],
            forecast.altitude_m,
            forecast.north_mps,
            forecast.east_mps,
        )
    )


@_jit
def interp(x: float, xp: np.ndarray, fp: np.ndarray) -> float:  # pragma: no cover - compiled
    """``float(np.interp(x, xp, fp))`` for a scalar ``x`` (numpy's algorithm: constant
    beyond the ends, the node's value on a node, the slope from the node below)."""
    n = xp.size
    if n == 1:  # numpy's own branch: the value everywhere, NaN included
        return float(fp[0])
    if math.isnan(x):
        return x
    if x > xp[n - 1]:
        return float(fp[n - 1])
    if x < xp[0]:
        return float(fp[0])
    lo, hi = 0, n  # the last j with xp[j] <= x
    while lo < hi:
        mid = lo + ((hi - lo) >> 1)
        if x >= xp[mid]:
            lo = mid + 1
        else:
            hi = mid
    j = lo - 1
    if j == n - 1 or xp[j] == x:
        return float(fp[j])
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    r = slope * (x - xp[j]) + fp[j]
    if math.isnan(r):
        r = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(r) and fp[j] == fp[j + 1]:
            r = fp[j]
    return float(r)


@_jit
def at_ned_mps(fc: np.ndarray, altitude_m: float) -> tuple[float, float]:  # pragma: no cover
    """:meth:`WindForecast.at_ned_mps` of the packed table ``fc`` [m/s]."""
    n = int(fc[0])
    alt = fc[1 : 1 + n]
    return (
        interp(altitude_m, alt, fc[1 + n : 1 + 2 * n]),
        interp(altitude_m, alt, fc[1 + 2 * n : 1 + 3 * n]),
    )


@_jit
def mean_ned_mps(
    fc: np.ndarray, low_m: float, high_m: float
) -> tuple[float, float]:  # pragma: no cover - compiled
    """:meth:`WindForecast.mean_ned_mps` of the packed table ``fc`` [m/s]: the trapezoids
    over ``lo``, the nodes strictly inside, ``hi``, summed in that order from 0.0."""
    if low_m <= high_m:
        lo, hi = low_m, high_m
    else:
        lo, hi = high_m, low_m
    if not hi - lo > 1e-9 * py_max(1.0, abs(hi)):
        return at_ned_mps(fc, lo)
    n = int(fc[0])
    alt = fc[1 : 1 + n]
    north = fc[1 + n : 1 + 2 * n]
    east = fc[1 + 2 * n : 1 + 3 * n]
    z0 = lo
    n0 = interp(lo, alt, north)
    e0 = interp(lo, alt, east)
    sn = 0.0
    se = 0.0
    for k in range(n + 1):
        if k < n:
            z1 = alt[k]
            if not (z1 > lo and z1 < hi):
                continue
        else:
            z1 = hi
        n1 = interp(z1, alt, north)
        e1 = interp(z1, alt, east)
        dz = z1 - z0
        sn += (0.5 * (n1 + n0)) * dz
        se += (0.5 * (e1 + e0)) * dz
        z0, n0, e0 = z1, n1, e1
    width = hi - lo
    return sn / width, se / width


@_jit
def _c_quot(
    ar: float, ai: float, br: float, bi: float
) -> tuple[float, float]:  # pragma: no cover - compiled
    """CPython's complex division ``a / b`` (``b`` nonzero; Smith's algorithm)."""
    abs_br = -br if br < 0 else br
    abs_bi = -bi if bi < 0 else bi
    if abs_br >= abs_bi:
        ratio = bi / br
        denom = br + bi * ratio
        return (ar + ai * ratio) / denom, (ai - ar * ratio) / denom
    if abs_bi >= abs_br:
        ratio = br / bi
        denom = br * ratio + bi
        return (ar * ratio + ai) / denom, (ai * ratio - ar) / denom
    return math.nan, math.nan


@_jit
def forecast_drift(
    fc: np.ndarray,
    s: np.ndarray,
    chi_rad: float,
    side: float,
    estimate_altitude_m: float,
    d: np.ndarray,
) -> bool:  # pragma: no cover - compiled
    """:func:`~dropsim.gnc.guidance.drift.forecast_drift` into ``d``; True where the Python
    raises (``abs`` of the forecast wind overflowing)."""
    c, sn = math.cos(chi_rad), math.sin(chi_rad)
    along, cross = -s[S_W], side * s[S_WC]
    est_re = c * along - sn * cross
    est_im = sn * along + c * cross
    fn, fe = at_ned_mps(fc, estimate_altitude_m)
    if math.isinf(fn) or math.isinf(fe):
        size = math.inf
    elif math.isnan(fn) or math.isnan(fe):
        size = math.nan
    else:
        size = math.hypot(fn, fe)
        if math.isinf(size):
            return True
    d[D_ON] = 1.0
    d[D_AXN] = c
    d[D_AXE] = sn
    if size >= MIN_SCALED_FORECAST_MPS:
        rr, ri = _c_quot(est_re, est_im, fn, fe)
        d[D_RRE], d[D_RIM] = rr, ri
        d[D_SRE], d[D_SIM] = 0.0, 0.0
    else:
        d[D_RRE], d[D_RIM] = 1.0, 0.0
        d[D_SRE], d[D_SIM] = est_re - fn, est_im - fe
    d[D_VH] = s[S_VH]
    return False


@_jit
def band_wind_mps(
    d: np.ndarray, fc: np.ndarray, low_m: float, high_m: float
) -> float:  # pragma: no cover - compiled
    """:meth:`~dropsim.gnc.guidance.drift.ForecastDrift.band_wind_mps` [m/s]."""
    n, e = mean_ned_mps(fc, low_m, high_m)
    ar, ai = d[D_RRE], d[D_RIM]
    w_re = (ar * n - ai * e) + d[D_SRE]
    w_im = (ar * e + ai * n) + d[D_SIM]
    W = -(d[D_AXN] * w_re + d[D_AXE] * w_im)
    return py_min(W, MAX_TAILWIND_FRACTION * d[D_VH])
