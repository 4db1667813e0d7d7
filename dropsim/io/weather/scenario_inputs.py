"""Weather files a scenario names: a gridded forecast (GRIB, netCDF) read at the site and a
time, for ``wind: {model: gridded}`` and ``atmosphere: {model: profile, file: ...}``; the
scenario reader's sections call it with their field reader (``r``: its ``error``,
``string``, ``inputs``, ``base_dir`` and ``rel_dir``).

The file is read through the scenario's input files (its digest recorded, a copy kept in
the campaign folder) and at most :data:`MAX_FORECAST_BYTES` long: a campaign folder keeps a
copy of it. A larger forecast is cut first (``dropsim weather show --out``, or
``dropsim weather fetch``'s box).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from dropsim.frames import Site
from dropsim.io.weather import (
    GriddedRequest,
    WeatherFileError,
    WeatherProfile,
    read_gridded_profile,
    utc_time,
)
from dropsim.io.weather.gridded import is_gridded_file, starts_like_a_forecast
from dropsim.io.weather.scenario_winds import read_gridded_data

#: Largest forecast file a scenario names [bytes]: the largest copy a campaign folder keeps
#: (``dropsim.io.campaign_folder.MAX_COPY_BYTES``; tests/integration/test_weather_scenario.py checks
#: that they agree).
MAX_FORECAST_BYTES = 64 << 20


def names_a_forecast(r: Any, node: Any) -> bool:
    """Whether the file ``node`` names starts like a GRIB or netCDF file (its copy, in a
    campaign folder)."""
    if not isinstance(node, str):
        return False
    if r.inputs.copies is not None and r.inputs.source is not None:
        f = r.inputs.copies.get(r.inputs.name_of(node, r.rel_dir))
        return f is not None and bool(starts_like_a_forecast(r.inputs.source.read(f)[:8]))
    path = Path(node) if Path(node).is_absolute() else r.base_dir / node
    return is_gridded_file(path)


def forecast_profile(
    r: Any,
    m: Mapping[str, Any],
    key: str,
    site: Site | None,
    ground_elevation_m: float | None,
    member: int | None = None,
) -> WeatherProfile:
    """The profile at the site and ``m["time_utc"]`` of the forecast ``m["file"]`` names."""
    fkey, tkey = f"{key}.file" if key else "file", f"{key}.time_utc" if key else "time_utc"
    if site is None:
        raise r.error(
            fkey,
            "a gridded forecast is read at the site (expected site: {latitude_deg, "
            "longitude_deg, elevation_m})",
        )
    if "time_utc" not in m:
        raise r.error(tkey, "missing required key (the drop's time, e.g. 2026-12-24T15:00Z)")
    try:
        when = utc_time(r.string(m["time_utc"], tkey), tkey)
    except ValueError as exc:
        raise r.error(tkey, str(exc).removeprefix(f"{tkey}: ")) from None
    request = GriddedRequest(
        math.degrees(site.latitude_rad),
        math.degrees(site.longitude_rad),
        when,
        member,
        ground_elevation_m,
    )
    name = r.string(m["file"], fkey)
    if r.inputs.copies is None:
        path = Path(name) if Path(name).is_absolute() else r.base_dir / name
        if not path.is_file():
            raise r.error(
                fkey, f"forecast file {str(path)!r}: no such file (expected GRIB or netCDF)"
            )
    path, data = r.inputs.read_bytes(
        r,
        name,
        fkey,
        max_bytes=MAX_FORECAST_BYTES,
        what="forecast file",
        limit="dropsim.io.weather.scenario_inputs.MAX_FORECAST_BYTES",
    )
    try:
        if r.inputs.copies is None:
            return read_gridded_profile(path, request)
        return read_gridded_data(data, str(path), request)
    except WeatherFileError as exc:
        raise r.error(fkey, str(exc)) from None
