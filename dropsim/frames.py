"""Rotations, angle wrapping and frame conversions.

Frames
------
NED
    Inertial North-East-Down frame; altitude is ``-z``.
body
    x forward, y right, z down, origin at the system mass centre.
target
    Origin at the target, x axis along the direction the (assumed) wind blows *towards*, y to
    its right, z down (Slegers & Yakimenko 2011, section 3). In that frame a heading of 0 flies
    downwind and a heading of -pi flies into the wind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]


def wrap_angle(angle_rad: float | FloatArray) -> float | FloatArray:
    """Wrap an angle to the half-open interval (-pi, pi].

    Parameters
    ----------
    angle_rad : float or ndarray
        Angle(s) [rad].

    Returns
    -------
    float or ndarray
        The same angle(s) in (-pi, pi] [rad].
    """
    if isinstance(angle_rad, float):
        # Scalars (the guidance wraps several every control step): Python's float % is the
        # same floored modulo as np.mod, bit for bit, without numpy's per-call overhead.
        return math.pi - (math.pi - angle_rad) % (2.0 * math.pi)
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle_rad, dtype=float), 2.0 * np.pi)
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped


def dcm_ned_to_body(phi_rad: float, theta_rad: float, psi_rad: float) -> FloatArray:
    """Direction-cosine matrix from NED to body components, 3-2-1 Euler angles.

    Returns
    -------
    ndarray, shape (3, 3)
        ``T_IB`` with ``v_body = T_IB @ v_ned`` (docs/model/frames.md#kinematics).
    """
    # math's (the C library's) sin and cos: numpy's may dispatch to other code on another CPU
    cf, sf = math.cos(phi_rad), math.sin(phi_rad)
    ct, st = math.cos(theta_rad), math.sin(theta_rad)
    cp, sp = math.cos(psi_rad), math.sin(psi_rad)
    return np.array(
        [
            [ct * cp, ct * sp, -st],
            [sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct],
            [cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct],
        ]
    )


def ned_to_target(
    north_m: float | FloatArray,
    east_m: float | FloatArray,
    target_north_m: float,
    target_east_m: float,
    wind_towards_rad: float,
) -> tuple[float | FloatArray, float | FloatArray]:
    """Horizontal NED position to target-frame (x along the wind, y to its right) [m].

    ``wind_towards_rad`` is the direction the wind blows *towards*, clockwise from north.
    """
    dn = np.asarray(north_m) - target_north_m
    de = np.asarray(east_m) - target_east_m
    c, s = math.cos(wind_towards_rad), math.sin(wind_towards_rad)
    x = c * dn + s * de
    y = -s * dn + c * de
    if np.ndim(x) == 0:
        return float(x), float(y)
    return x, y


def target_to_ned(
    x_m: float | FloatArray,
    y_m: float | FloatArray,
    target_north_m: float,
    target_east_m: float,
    wind_towards_rad: float,
) -> tuple[float | FloatArray, float | FloatArray]:
    """Inverse of :func:`ned_to_target` [m]."""
    c, s = math.cos(wind_towards_rad), math.sin(wind_towards_rad)
    x = np.asarray(x_m)
    y = np.asarray(y_m)
    north = target_north_m + c * x - s * y
    east = target_east_m + s * x + c * y
    if np.ndim(north) == 0:
        return float(north), float(east)
    return north, east


@dataclass(frozen=True, kw_only=True)
class Site:
    """The geodetic position of the NED origin (on the ground).

    Plain numbers only; the conversions to and from WGS84 are in ``dropsim.io.geodesy``.
    A scenario's ``site.elevation_m`` (above mean sea level) is used as ``height_m``: the
    geoid separation is ignored (see ``docs/model/atmosphere-and-site.md#the-frame``).

    Attributes
    ----------
    latitude_rad : float
        WGS84 geodetic latitude, in [-pi/2, pi/2] [rad].
    longitude_rad : float
        WGS84 longitude, east positive, in [-pi, pi] [rad].
    height_m : float
        Height of the ground at the origin above the WGS84 ellipsoid [m].
    """

    latitude_rad: float
    longitude_rad: float
    height_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("latitude_rad", "longitude_rad", "height_m"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(name, f"expected a finite number, got {getattr(self, name)}")
        if abs(self.latitude_rad) > math.pi / 2:
            raise ParameterError(
                "latitude", f"expected -90 to 90 deg, got {math.degrees(self.latitude_rad):g} deg"
            )
        if abs(self.longitude_rad) > math.pi:
            raise ParameterError(
                "longitude",
                f"expected -180 to 180 deg, got {math.degrees(self.longitude_rad):g} deg",
            )
        if not -11_000.0 <= self.height_m <= 9_000.0:
            raise ParameterError("elevation", f"expected -11000 to 9000 m, got {self.height_m:g} m")

    @classmethod
    def from_degrees(cls, latitude_deg: float, longitude_deg: float, height_m: float = 0.0) -> Site:
        """A site from degrees (the boundary unit of maps and of the ``--site`` option)."""
        return cls(
            latitude_rad=math.radians(latitude_deg),
            longitude_rad=math.radians(longitude_deg),
            height_m=float(height_m),
        )

    @classmethod
    def parse(cls, text: str) -> Site:
        """``"LAT,LON[,ELEV]"`` (degrees, degrees, metres) as a site.

        Raises
        ------
        ValueError
            One line naming what was expected.
        """
        parts = [p.strip() for p in str(text).split(",")]
        if len(parts) not in (2, 3):
            raise ValueError(f"expected LAT,LON[,ELEV] (degrees, degrees, metres), got {text!r}")
        try:
            values = [float(p) for p in parts]
        except ValueError:
            raise ValueError(
                f"expected LAT,LON[,ELEV] as numbers (degrees, degrees, metres), got {text!r}"
            ) from None
        return cls.from_degrees(*values)
