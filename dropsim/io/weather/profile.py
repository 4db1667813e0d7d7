"""A vertical profile of the weather at one place and time, as plain arrays, and the
conversions every reader shares: geopotential to geometric altitude, pressure to altitude
through the standard atmosphere, and dropsim's sounding CSV.

Heights
-------
A forecast gives the height of a level as geopotential ``Phi`` [m^2/s^2] or geopotential
height ``H = Phi / g0`` [gpm] with the standard gravity ``g0 = 9.80665 m/s^2`` (the WMO's
geopotential metre). The geometric altitude above mean sea level is

    z = r0 H / (r0 - H),   r0 = 6 356 766 m,

the inverse of the 1976 U.S. Standard Atmosphere's ``H = r0 z / (r0 + z)`` (the same model
of gravity, ``g(z) = g0 (r0 / (r0 + z))^2``, that :mod:`dropsim.truth.atmosphere` uses for the
ISA): the geopotential altitude is about ``z^2 / r0`` below the geometric one, 1.4 m at 3 km.
Latitude's effect on gravity (0.5 % between the equator and the poles, a few metres at 3 km)
is ignored, as the standard does.

A file that gives no heights at all (pressure levels without geopotential) is placed through
the 1976 standard atmosphere's pressure-altitude relation, with a warning: on a day 10 K off
standard that is about 3 % of the height wrong (100 m at 3 km).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from datetime import datetime

import numpy as np
from numpy.typing import NDArray

from dropsim.truth.atmosphere import (
    ISA_G0_MPS2,
    ISA_LAPSE_KPM,
    ISA_P0_PA,
    ISA_R0_M,
    ISA_R_JPKGK,
    ISA_T0_K,
    ISA_TROPOPAUSE_M,
)

FloatArray = NDArray[np.float64]


class WeatherFileError(ValueError):
    """A weather file that cannot be read: ``str()`` is one line, ``"<file>: <reason>"``."""

    def __init__(self, path: object, reason: str) -> None:
        self.path = str(path)
        self.reason = reason
        super().__init__(f"{self.path}: {reason}")


def geometric_from_geopotential_height_m(height_gpm: FloatArray) -> FloatArray:
    """Geometric altitude above mean sea level [m] of a geopotential height [gpm].

    ``z = r0 H / (r0 - H)`` with the effective Earth radius ``r0 = 6 356 766 m`` of the 1976
    U.S. Standard Atmosphere (gravity ``g0 (r0 / (r0 + z))^2``, no latitude term).
    """
    h = np.asarray(height_gpm, dtype=np.float64)
    return ISA_R0_M * h / (ISA_R0_M - h)


def geometric_from_geopotential_m(geopotential_m2ps2: FloatArray) -> FloatArray:
    """Geometric altitude above mean sea level [m] of a geopotential [m^2/s^2]:
    ``H = Phi / g0`` (``g0 = 9.80665 m/s^2``), then
    :func:`geometric_from_geopotential_height_m`."""
    phi = np.asarray(geopotential_m2ps2, dtype=np.float64)
    return geometric_from_geopotential_height_m(phi / ISA_G0_MPS2)


def standard_altitude_from_pressure_m(pressure_Pa: FloatArray) -> FloatArray:
    """Geometric altitude above mean sea level [m] at which the 1976 standard atmosphere has
    the pressure ``pressure_Pa`` [Pa] (its two lowest layers, to 20 km geopotential).

    Troposphere: ``H = (T0 / L) ((p / p0)^(-R L / g0) - 1)``; above the tropopause
    (11 km, ``T11 = 216.65 K``, ``p11``): ``H = 11 000 - (R T11 / g0) ln(p / p11)``.
    """
    p = np.asarray(pressure_Pa, dtype=np.float64)
    expo = -ISA_R_JPKGK * ISA_LAPSE_KPM / ISA_G0_MPS2
    t11 = ISA_T0_K + ISA_LAPSE_KPM * ISA_TROPOPAUSE_M
    p11 = ISA_P0_PA * (t11 / ISA_T0_K) ** (1.0 / expo)
    low = ISA_T0_K / ISA_LAPSE_KPM * ((p / ISA_P0_PA) ** expo - 1.0)
    high = ISA_TROPOPAUSE_M - ISA_R_JPKGK * t11 / ISA_G0_MPS2 * np.log(p / p11)
    return geometric_from_geopotential_height_m(np.where(p >= p11, low, high))


def from_direction_deg(u_mps: FloatArray, v_mps: FloatArray) -> FloatArray:
    """Meteorological direction the wind blows FROM [deg], clockwise from north, in [0, 360),
    of its eastward ``u`` and northward ``v`` components [m/s]."""
    d = np.degrees(np.arctan2(-np.asarray(u_mps), -np.asarray(v_mps))) % 360.0
    return np.asarray(d, dtype=np.float64)


def components_from_speed_direction(
    speed_mps: FloatArray, from_deg: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Eastward and northward components [m/s] of a wind of ``speed_mps`` blowing FROM
    ``from_deg`` (clockwise from north)."""
    d = np.radians(np.asarray(from_deg, dtype=np.float64))
    s = np.asarray(speed_mps, dtype=np.float64)
    return -s * np.sin(d), -s * np.cos(d)


@dataclasses.dataclass(frozen=True, kw_only=True)
class WeatherProfile:
    """The weather above one place at one time, for one or more ensemble members.

    Attributes
    ----------
    source : str
        The file it was read from.
    latitude_deg, longitude_deg : float
        Where (WGS84, east positive) [deg]; NaN where the file does not say (a sounding).
    time_utc : datetime or None
        When (timezone-aware UTC), ``None`` where the file does not say.
    members : tuple of int
        The ensemble member numbers of the rows (``(0,)`` for a single forecast).
    altitude_msl_m : ndarray, shape (n_members, n_levels)
        Geometric altitude above mean sea level [m], strictly increasing along each row.
    u_mps, v_mps : ndarray, shape (n_members, n_levels)
        Eastward and northward wind components [m/s] (the direction the air moves TO).
    temperature_K, pressure_Pa : ndarray, shape (n_members, n_levels), or None
        Air temperature [K] and pressure [Pa] where the file has them.
    heights_from : str
        How the altitudes were obtained (``"geopotential"``, ``"standard atmosphere"``, ...).
    notes : tuple of str
        Warnings about the reading (legal but worth a look), one line each.
    """

    source: str
    latitude_deg: float
    longitude_deg: float
    time_utc: datetime | None
    members: tuple[int, ...]
    altitude_msl_m: FloatArray
    u_mps: FloatArray
    v_mps: FloatArray
    temperature_K: FloatArray | None = None
    pressure_Pa: FloatArray | None = None
    heights_from: str = ""
    notes: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        shape = self.altitude_msl_m.shape
        if len(shape) != 2 or shape[0] != len(self.members) or shape[1] < 2:
            raise ValueError(f"altitude_msl_m: expected (members, >= 2 levels), got {shape}")
        for name in ("u_mps", "v_mps", "temperature_K", "pressure_Pa"):
            a = getattr(self, name)
            if a is not None and a.shape != shape:
                raise ValueError(f"{name}: expected shape {shape}, got {a.shape}")
        if not np.all(np.diff(self.altitude_msl_m, axis=1) > 0.0):
            raise ValueError("altitude_msl_m: expected strictly increasing altitudes")

    @property
    def speed_mps(self) -> FloatArray:
        """Horizontal wind speed [m/s], shape (n_members, n_levels)."""
        return np.asarray(np.hypot(self.u_mps, self.v_mps), dtype=np.float64)

    @property
    def from_deg(self) -> FloatArray:
        """Direction the wind blows FROM [deg], clockwise from north, in [0, 360)."""
        return from_direction_deg(self.u_mps, self.v_mps)

    def member(self, index: int) -> WeatherProfile:
        """The profile of the ``index``-th row alone (not the member *number*)."""
        keep = slice(index, index + 1)
        return dataclasses.replace(
            self,
            members=(self.members[index],),
            altitude_msl_m=self.altitude_msl_m[keep],
            u_mps=self.u_mps[keep],
            v_mps=self.v_mps[keep],
            temperature_K=None if self.temperature_K is None else self.temperature_K[keep],
            pressure_Pa=None if self.pressure_Pa is None else self.pressure_Pa[keep],
        )


def sorted_profile_rows(
    altitude_m: FloatArray, u: FloatArray, v: FloatArray, *optional: FloatArray | None
) -> tuple[FloatArray, FloatArray, FloatArray, list[FloatArray | None]]:
    """The rows (last axis) of a profile in increasing altitude, every column alike.

    ``altitude_m`` has shape (n_members, n_levels); the order is that of the first member
    (a forecast's levels are ordered alike in every member)."""
    order = np.argsort(altitude_m[0], kind="stable")
    rest = [None if c is None else c[:, order] for c in optional]
    return altitude_m[:, order], u[:, order], v[:, order], rest


#: The columns of dropsim's sounding CSV that :func:`sounding_csv_text` writes.
CSV_COLUMNS = ("altitude_msl_m", "speed_mps", "from_deg", "temperature_K", "pressure_Pa")


def sounding_csv_text(profile: WeatherProfile, index: int = 0) -> str:
    """dropsim's sounding CSV of one member (``wind: {model: profile, file: ...}`` and
    ``atmosphere: {model: profile, file: ...}`` read it): ``#`` lines saying where it came
    from, then ``altitude_msl_m, speed_mps, from_deg`` and, where present, ``temperature_K``
    and ``pressure_Pa``. Values are written with every digit (``repr``), so the file reads
    back to the same numbers."""
    p = profile.member(index)
    when = "unknown time" if p.time_utc is None else p.time_utc.strftime("%Y-%m-%dT%H:%MZ")
    where = (
        "an unknown place"
        if math.isnan(p.latitude_deg)
        else f"{p.latitude_deg:.5f} N, {p.longitude_deg:.5f} E"
    )
    cols: list[FloatArray] = [p.altitude_msl_m[0], p.speed_mps[0], p.from_deg[0]]
    names = list(CSV_COLUMNS[:3])
    for name, arr in (("temperature_K", p.temperature_K), ("pressure_Pa", p.pressure_Pa)):
        if arr is not None:
            cols.append(arr[0])
            names.append(name)
    lines = [
        f"# dropsim sounding from {p.source}: {where}, {when}, member {p.members[0]}",
        f"# heights from {p.heights_from}; from_deg: direction the wind blows from, "
        "clockwise from north",
        ",".join(names),
    ]
    lines += [",".join(repr(float(c[i])) for c in cols) for i in range(len(cols[0]))]
    return "\n".join(lines) + "\n"


def members_label(members: Sequence[int]) -> str:
    """``"member 3"`` or ``"members 0-4"`` (for messages and titles)."""
    if len(members) == 1:
        return f"member {members[0]}"
    return f"{len(members)} members ({members[0]}-{members[-1]})"
