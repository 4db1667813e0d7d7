"""A weather profile as the scenario's inputs: profile winds above the ground (one per
member) and the temperature and pressure rows of a density profile.

The wind of each member is the column's speed and direction (from) above the site's
ground, in exactly the arithmetic a sounding CSV written by ``dropsim weather show`` is read
back with, so that the two ways of flying a forecast give the same bits.
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
from pathlib import Path

import numpy as np

from dropsim.io.weather.gridded import GriddedRequest, read_gridded_profile
from dropsim.io.weather.profile import FloatArray, WeatherFileError, WeatherProfile
from dropsim.truth.wind import ProfileWind

_DEG = math.pi / 180.0


def from_the_ground(wind: ProfileWind) -> ProfileWind:
    """``wind`` with its rows below the ground (negative altitudes, a sounding from a lower
    station or a forecast's lowest pressure levels) replaced by one row at the ground,
    interpolated in north and east components like every other altitude; unchanged when
    no row is below the ground or none above it."""
    if not (wind.altitude_m[0] < 0.0 < wind.altitude_m[-1]):
        return wind
    tab, tn, te = wind.arrays(None)
    n0, e0 = float(np.interp(0.0, tab, tn)), float(np.interp(0.0, tab, te))
    above = wind.altitude_m > 0.0
    return ProfileWind(
        altitude_m=np.concatenate(([0.0], wind.altitude_m[above])),
        speed_mps=np.concatenate(([math.hypot(n0, e0)], wind.speed_mps[above])),
        from_direction_rad=np.concatenate(
            ([math.atan2(-e0, -n0) % (2.0 * math.pi)], wind.from_direction_rad[above])
        ),
    )


def member_winds(profile: WeatherProfile, ground_elevation_m: float) -> tuple[ProfileWind, ...]:
    """One profile wind per member, altitudes above ``ground_elevation_m`` [m above sea
    level], rows below the ground replaced by one at the ground."""
    speed, from_deg = profile.speed_mps, profile.from_deg
    return tuple(
        from_the_ground(
            ProfileWind(
                altitude_m=profile.altitude_msl_m[i] - ground_elevation_m,
                speed_mps=speed[i],
                from_direction_rad=from_deg[i] * _DEG,
            )
        )
        for i in range(len(profile.members))
    )


def thermo_rows(
    profile: WeatherProfile, ground_elevation_m: float
) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """Altitude above the ground [m], temperature [K] and pressure [Pa] of the first member
    (the density is the same for every drop of a campaign), or ``None`` without them."""
    if profile.temperature_K is None or profile.pressure_Pa is None:
        return None
    return (
        profile.altitude_msl_m[0] - ground_elevation_m,
        profile.temperature_K[0],
        profile.pressure_Pa[0],
    )


def read_gridded_data(data: bytes, name: str, request: GriddedRequest) -> WeatherProfile:
    """:func:`read_gridded_profile` of a file's bytes (a campaign folder's copy), written to
    a temporary file, which cfgrib and the netCDF engines need; messages name ``name``."""
    with tempfile.TemporaryDirectory(prefix="dropsim-weather-") as tmp:
        path = Path(tmp) / Path(name).name
        path.write_bytes(data)
        try:
            profile = read_gridded_profile(path, request)
        except WeatherFileError as exc:
            raise WeatherFileError(name, exc.reason) from None
    notes = tuple(n.replace(str(path), name) for n in profile.notes)
    return dataclasses.replace(profile, source=name, notes=notes)
