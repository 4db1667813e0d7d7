"""The wind a flight software is told before it flies: the forecast at the release and the
mean wind below it.
"""

from __future__ import annotations

import math

import numpy as np

from dropsim import _fixed_order
from dropsim.truth.atmosphere import Atmosphere
from dropsim.truth.wind import ProfileWind, RampWind

__all__ = [
    "DESCENT_WEIGHT_STEP_M",
    "forecast_wind_ned_mps",
    "mean_wind_below_ned_mps",
    "wind_at_ned_mps",
]


def wind_at_ned_mps(wind: RampWind | ProfileWind, altitude_m: float) -> tuple[float, float]:
    """Wind at an altitude before the turn initiation point, NED [m/s]."""
    alt, north, east = wind.arrays(None)
    return float(np.interp(altitude_m, alt, north)), float(np.interp(altitude_m, alt, east))


def forecast_wind_ned_mps(wind: RampWind | ProfileWind, altitude_m: float) -> tuple[float, float]:
    """The forecast a flight software starts from: the wind at the release altitude, NED [m/s].

    For the section 6 ramp that is its W along its direction (the ramp starts below, at the
    turn initiation point); for a profile, the table interpolated in components at the
    release. (A scenario file's default prior wind and assumed wind direction are the mean
    wind below the release, :func:`mean_wind_below_ned_mps`.)
    """
    return wind_at_ned_mps(wind, altitude_m)


#: Altitude step of the descent-time weights of :func:`mean_wind_below_ned_mps` [m].
DESCENT_WEIGHT_STEP_M = 10.0


def mean_wind_below_ned_mps(
    wind: RampWind | ProfileWind,
    altitude_m: float,
    *,
    atmosphere: Atmosphere | None = None,
    ground_elevation_m: float = 0.0,
) -> tuple[float, float]:
    """Mean wind between the ground and ``altitude_m``, NED [m/s].

    Without ``atmosphere``, the altitude average of the table (linear between its rows,
    constant beyond them): the mean wind a parafoil descending at a steady sink rate meets.
    With it, the average weighted by the time the descent spends at each altitude: a
    steady glide sinks at ``Vv ~ rho^(-1/2)``, so the weight is ``sqrt(rho(h))`` (the
    trapezoid rule on a :data:`DESCENT_WEIGHT_STEP_M` grid through the table's rows; in
    constant density the two agree). A wind that is the same at every altitude below the
    release is returned as it is. A ramp is taken before its turn initiation point
    (constant W), since that altitude is known only in flight.

    Parameters
    ----------
    wind : RampWind or ProfileWind
    altitude_m : float
        Top of the band, above the ground [m].
    atmosphere : Atmosphere or None
        The air the descent is flown in (``None``: the altitude average).
    ground_elevation_m : float
        Elevation of the ground [m], where ``atmosphere`` is read.
    """
    alt, north, east = wind.arrays(None)
    if not altitude_m > 0.0:
        return wind_at_ned_mps(wind, 0.0)
    inside = alt[(alt > 0.0) & (alt < altitude_m)]
    grid = np.concatenate(([0.0], inside, [altitude_m]))
    n = np.interp(grid, alt, north)
    e = np.interp(grid, alt, east)
    if np.all(n == n[0]) and np.all(e == e[0]):
        return float(n[0]), float(e[0])
    if atmosphere is not None:
        steps = np.arange(DESCENT_WEIGHT_STEP_M, altitude_m, DESCENT_WEIGHT_STEP_M)
        fine = np.union1d(grid, steps)
        rho = np.array(
            [
                atmosphere.density_at_kgpm3(
                    ground_elevation_m + h, ground_elevation_m=ground_elevation_m
                )
                for h in fine
            ]
        )
        # In air of one density every altitude weighs the same: the plain average below,
        # on the table's own grid, so that such a scenario resolves as one without air.
        if not np.all(rho == rho[0]):
            n = np.interp(fine, alt, north)
            e = np.interp(fine, alt, east)
            weight = np.array([math.sqrt(r / rho[0]) for r in rho.tolist()])
            wn, we = n * weight, e * weight
            dz = np.diff(fine)
            total = _fixed_order.pairwise_sum(0.5 * (weight[1:] + weight[:-1]) * dz)
            mean_n = _fixed_order.pairwise_sum(0.5 * (wn[1:] + wn[:-1]) * dz) / total
            mean_e = _fixed_order.pairwise_sum(0.5 * (we[1:] + we[:-1]) * dz) / total
            return mean_n, mean_e
    dz = np.diff(grid)
    mean_n = _fixed_order.pairwise_sum(0.5 * (n[1:] + n[:-1]) * dz) / altitude_m
    mean_e = _fixed_order.pairwise_sum(0.5 * (e[1:] + e[:-1]) * dz) / altitude_m
    return mean_n, mean_e
