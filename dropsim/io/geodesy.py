"""Local NED coordinates <-> WGS84 geodetic coordinates about a site.

The simulation works in a flat North-East-Down frame whose origin is a point on the ground
(the *site*; in the shipped scenarios the target). Maps need WGS84 latitude, longitude and
height. This module is the one place where the two meet, so that the numerical core never
sees a geodetic coordinate: it is an adapter of the io layer, used by the map exports and
(later) by scenario files that give a site or forecast winds on a latitude/longitude grid.

The conversion is delegated to :mod:`pymap3d` (``ned2geodetic`` / ``geodetic2ned``): NED
about the site -> ECEF -> geodetic on the WGS84 ellipsoid, exact rather than a flat-earth
approximation, vectorised over numpy arrays, pure Python with numpy as its only dependency.

Interface: numpy arrays in SI units and radians; heights are above the WGS84 ellipsoid
(what RFC 7946 GeoJSON means by a third coordinate).
"""

from __future__ import annotations

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray

from dropsim.frames import Site

__all__ = ["Site", "geodetic_to_ned", "ned_to_geodetic"]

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
    n, e, d = pymap3d.geodetic2ned(
        lat, lon, h, site.latitude_rad, site.longitude_rad, site.height_m, deg=False
    )
    return (np.asarray(n, dtype=float), np.asarray(e, dtype=float), np.asarray(d, dtype=float))
