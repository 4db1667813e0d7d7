"""Real weather as plain arrays: gridded forecasts (GRIB1/GRIB2, CF netCDF) at a site and a
time, and radiosonde/dropsonde files (University of Wyoming text, NCAR EOL cls).

Everything here returns a :class:`WeatherProfile` (altitudes above sea level, u/v, and
temperature and pressure where the file has them, one row per ensemble member) and raises
:class:`WeatherFileError` (one line, naming the file) for a file it cannot use. Reading GRIB
and netCDF needs the ``weather`` extra (``pip install 'dropsim[weather]'``: xarray, cfgrib
and ecCodes); the soundings need nothing more than numpy.
"""

from __future__ import annotations

from pathlib import Path

from dropsim.io.weather.gridded import (
    GriddedRequest,
    gridded_time_range,
    is_gridded_file,
    read_gridded_profile,
    utc_time,
)
from dropsim.io.weather.profile import (
    WeatherFileError,
    WeatherProfile,
    geometric_from_geopotential_height_m,
    geometric_from_geopotential_m,
    sounding_csv_text,
    standard_altitude_from_pressure_m,
)
from dropsim.io.weather.soundings import (
    SOUNDING_FORMATS,
    detect_sounding_format,
    parse_sounding,
    read_sounding,
)

__all__ = [
    "SOUNDING_FORMATS",
    "GriddedRequest",
    "WeatherFileError",
    "WeatherProfile",
    "detect_sounding_format",
    "geometric_from_geopotential_height_m",
    "geometric_from_geopotential_m",
    "gridded_time_range",
    "is_gridded_file",
    "parse_sounding",
    "read_gridded_profile",
    "read_sounding",
    "read_weather_profile",
    "sounding_csv_text",
    "standard_altitude_from_pressure_m",
    "utc_time",
    "weather_file_kind",
]


def read_weather_profile(
    path: str | Path, request: GriddedRequest | None = None, fmt: str | None = None
) -> WeatherProfile:
    """The profile of any weather file dropsim reads: a GRIB or netCDF forecast at
    ``request``'s site and time (required for those), or a sounding (``fmt`` one of
    :data:`SOUNDING_FORMATS`, or ``None`` to detect it; a sounding ignores ``request``).

    Parameters
    ----------
    path : str or Path
        The weather file.
    request : GriddedRequest or None
        The site, time and members to take from a gridded forecast.
    fmt : str or None
        The sounding's format, or None to detect it from the file.
    """
    p = Path(path)
    if not p.is_file():
        raise WeatherFileError(p, "no such file (expected a GRIB, netCDF or sounding file)")
    if fmt is None and is_gridded_file(p):
        if request is None:
            raise WeatherFileError(p, "a gridded forecast needs a site (expected --site LAT,LON)")
        return read_gridded_profile(p, request)
    return read_sounding(p, fmt)


def weather_file_kind(path: str | Path) -> str:
    """``"gridded"`` (GRIB, netCDF), ``"sounding"`` (Wyoming, EOL cls) or ``""`` (neither,
    or no such file), from the file's first bytes.

    Parameters
    ----------
    path : str or Path
        The file to look at.
    """
    p = Path(path)
    if not p.is_file():
        return ""
    if is_gridded_file(p):
        return "gridded"
    try:
        with p.open("rb") as f:
            head = f.read(20_000).decode("utf-8", errors="replace")
    except OSError:
        return ""
    return "sounding" if detect_sounding_format(head) is not None else ""
