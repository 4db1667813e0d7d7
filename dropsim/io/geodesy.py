"""Local NED coordinates <-> WGS84 geodetic coordinates about a site.

The simulation works in a flat North-East-Down frame whose origin is a point on the ground
(the *site*; in the shipped scenarios the target). Maps need WGS84 latitude, longitude and
height. This module is the one place where the two meet, so that the numerical core never
sees a geodetic coordinate: it is an adapter of the io layer, used by the map exports and
(later) by scenario files that give a site or forecast winds on a latitude/longitude grid.

The conversion is delegated to :mod:`pymap3d` (``ned2geodetic`` / ``geodetic2ned``): NED
about the site -> ECEF -> geodetic on the WGS84 ellipsoid, exact rather than a flat-earth
approximation, vectorised over numpy arrays, pure Python with numpy as its only dependency.

A drop's own geodetic columns (its impact point) use :func:`ned_point_to_geodetic` instead,
the same conversion for one point in scalar arithmetic with the C library's functions:
pymap3d calls numpy's sin, cos and arctan2, which numpy may dispatch to other code on a CPU
with AVX-512, and a drop's row must be the same bits everywhere.

Interface: numpy arrays in SI units and radians; heights are above the WGS84 ellipsoid
(what RFC 7946 GeoJSON means by a third coordinate).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dropsim.frames import Site

__all__ = ["Site", "geodetic_to_ned", "ned_point_to_geodetic", "ned_to_geodetic"]

FloatArray = NDArray[np.float64]


def ned_to_geodetic(
    north_m: ArrayLike, east_m: ArrayLike, down_m: ArrayLike, site: Site
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Geodetic coordinates of points given in the NED frame of ``site``.

    Parameters
    ----------
    north_m, east_m, down_m : array_like
        Position relative to the site [m] (broadcast together).
    site : Site
        The NED origin.

    Returns
    -------
    (latitude_rad, longitude_rad, height_m) : tuple of ndarray
        WGS84 latitude and longitude [rad] and height above the ellipsoid [m].
    """
    n, e, d = np.broadcast_arrays(
        np.asarray(north_m, dtype=float),
        np.asarray(east_m, dtype=float),
        np.asarray(down_m, dtype=float),
    )
    import pymap3d  # here: a campaign that writes no geodetic columns does without it

    lat, lon, h = pymap3d.ned2geodetic(
        n, e, d, site.latitude_rad, site.longitude_rad, site.height_m, deg=False
    )
    return (
        np.asarray(lat, dtype=float),
        np.asarray(lon, dtype=float),
        np.asarray(h, dtype=float),
    )


def geodetic_to_ned(
    latitude_rad: ArrayLike, longitude_rad: ArrayLike, height_m: ArrayLike, site: Site
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """NED coordinates about ``site`` of WGS84 geodetic points (inverse of
    :func:`ned_to_geodetic`).

    Parameters
    ----------
    latitude_rad, longitude_rad : array_like
        WGS84 latitude and longitude [rad].
    height_m : array_like
        Height above the ellipsoid [m].
    site : Site

    Returns
    -------
    (north_m, east_m, down_m) : tuple of ndarray
    """
    lat, lon, h = np.broadcast_arrays(
        np.asarray(latitude_rad, dtype=float),
        np.asarray(longitude_rad, dtype=float),
        np.asarray(height_m, dtype=float),
    )
    import pymap3d

    n, e, d = pymap3d.geodetic2ned(
        lat, lon, h, site.latitude_rad, site.longitude_rad, site.height_m, deg=False
    )
    return (np.asarray(n, dtype=float), np.asarray(e, dtype=float), np.asarray(d, dtype=float))


#: WGS84: semi-major axis [m] and flattening (NIMA TR8350.2, 3rd ed., table 3.1).
_WGS84_A_M = 6378137.0
_WGS84_F = 1.0 / 298.257223563
_WGS84_E2 = _WGS84_F * (2.0 - _WGS84_F)
#: Latitude iterations of :func:`ned_point_to_geodetic`: each gains about three orders of
#: magnitude near the ground (h / N ~ 1e-3), so five reach round-off; a fixed count keeps the
#: operations in a fixed order.
_LATITUDE_ITERATIONS = 6


def ned_point_to_geodetic(
    north_m: float, east_m: float, down_m: float, site: Site
) -> tuple[float, float, float]:
    """:func:`ned_to_geodetic` of one point, in scalar arithmetic with the C library's
    functions (``math``), so that a drop's geodetic columns do not depend on numpy's
    dispatch of sin, cos and arctan2 on a CPU with AVX-512.

    NED about the site to ECEF (the site's geodetic-to-ECEF position plus the rotated
    offset), then ECEF to geodetic by the fixed-point iteration of the latitude
    ``phi = atan2(z, p (1 - e^2 N / (N + h)))`` (Heiskanen & Moritz, Physical Geodesy, 1967,
    eq. 5-27), :data:`_LATITUDE_ITERATIONS` times. Agrees with pymap3d's closed form to
    round-off (tests/unit/test_site.py).

    Parameters
    ----------
    north_m, east_m, down_m : float
        The point about the site, NED [m].
    site : Site
        The site: its latitude, longitude and elevation.

    Returns
    -------
    (latitude_rad, longitude_rad, height_m) : tuple of float
        WGS84 latitude and longitude [rad] and height above the ellipsoid [m].
    """
    a, e2 = _WGS84_A_M, _WGS84_E2
    sp, cp = math.sin(site.latitude_rad), math.cos(site.latitude_rad)
    sl, cl = math.sin(site.longitude_rad), math.cos(site.longitude_rad)
    n0 = a / math.sqrt(1.0 - e2 * sp * sp)
    up = -down_m
    x = (n0 + site.height_m) * cp * cl + (-sl * east_m - sp * cl * north_m + cp * cl * up)
    y = (n0 + site.height_m) * cp * sl + (cl * east_m - sp * sl * north_m + cp * sl * up)
    z = (n0 * (1.0 - e2) + site.height_m) * sp + (cp * north_m + sp * up)
    p = math.hypot(x, y)
    lat = math.atan2(z, p * (1.0 - e2))
    h = 0.0
    for _ in range(_LATITUDE_ITERATIONS):
        s = math.sin(lat)
        n = a / math.sqrt(1.0 - e2 * s * s)
        h = p / math.cos(lat) - n if abs(lat) < 1.0 else z / s - n * (1.0 - e2)
        lat = math.atan2(z, p * (1.0 - e2 * n / (n + h)))
    return lat, math.atan2(y, x), h
