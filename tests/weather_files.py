"""Weather files the tests write, with known values: GRIB2 through ecCodes (from its
``regular_ll_pl_grib2`` sample, IEEE 64-bit packing so that every value is stored exactly),
netCDF through xarray, and Wyoming and EOL cls soundings as text."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np

#: The reference time of every forecast written here.
RUN = datetime(2026, 12, 24, 12, 0, tzinfo=UTC)

Field = Callable[[str, np.ndarray, np.ndarray, float, float, int], np.ndarray]


def write_grib2(
    path: Path,
    field: Field,
    *,
    lats: Sequence[float],
    lons: Sequence[float],
    levels: Sequence[float],
    steps_h: Sequence[int] = (0,),
    members: Sequence[int] | None = None,
    names: Sequence[str] = ("u", "v", "t", "z"),
    type_of_level: str = "isobaricInhPa",
    surface: dict[str, float] | None = None,
) -> Path:
    """A GRIB2 file of ``names`` on a regular latitude/longitude grid: one message per
    name, level, step and member, values ``field(name, lat, lon, level, step_h, member)``
    (``lat``, ``lon`` as 2-D arrays). ``lats`` north to south, ``lons`` west to east, evenly
    spaced. ``surface``: constant surface fields (``{"orog": 420.0}``)."""

    lat, lon = np.meshgrid(np.asarray(lats, float), np.asarray(lons, float), indexing="ij")
    with path.open("wb") as f:
        for member in members if members is not None else [None]:
            for step in steps_h:
                for name in names:
                    for level in levels:
                        values = field(name, lat, lon, float(level), float(step), member or 0)
                        _message(f, name, type_of_level, level, step, member, lats, lons, values)
                for name, value in (surface or {}).items():
                    values = np.full(lat.shape, value)
                    _message(f, name, "surface", 0, step, member, lats, lons, values)
    return path


def _message(
    f: object,
    name: str,
    type_of_level: str,
    level: float,
    step: int,
    member: int | None,
    lats: Sequence[float],
    lons: Sequence[float],
    values: np.ndarray,
) -> None:
    import eccodes

    h = eccodes.codes_grib_new_from_samples("regular_ll_pl_grib2")
    try:
        if member is not None:
            eccodes.codes_set(h, "productDefinitionTemplateNumber", 1)
            eccodes.codes_set(h, "typeOfEnsembleForecast", 3)
            eccodes.codes_set(h, "numberOfForecastsInEnsemble", 10)
            eccodes.codes_set(h, "perturbationNumber", member)
        grid = {
            "Ni": len(lons),
            "Nj": len(lats),
            "latitudeOfFirstGridPointInDegrees": lats[0],
            "latitudeOfLastGridPointInDegrees": lats[-1],
            "longitudeOfFirstGridPointInDegrees": lons[0],
            "longitudeOfLastGridPointInDegrees": lons[-1],
            "iDirectionIncrementInDegrees": abs(lons[1] - lons[0]),
            "jDirectionIncrementInDegrees": abs(lats[1] - lats[0]),
            "jScansPositively": 0,
        }
        for key, value in grid.items():
            eccodes.codes_set(h, key, value)
        eccodes.codes_set(h, "dataDate", int(RUN.strftime("%Y%m%d")))
        eccodes.codes_set(h, "dataTime", int(RUN.strftime("%H%M")))
        eccodes.codes_set(h, "typeOfLevel", type_of_level)
        if type_of_level != "surface":
            eccodes.codes_set(h, "level", int(level))
        eccodes.codes_set(h, "shortName", name)
        eccodes.codes_set(h, "stepUnits", 1)
        eccodes.codes_set(h, "forecastTime", int(step))
        eccodes.codes_set(h, "packingType", "grid_ieee")
        eccodes.codes_set(h, "precision", 2)
        eccodes.codes_set_values(h, np.ascontiguousarray(values, dtype=np.float64).ravel())
        eccodes.codes_write(h, f)
    finally:
        eccodes.codes_release(h)


def valid_time(step_h: float) -> datetime:
    return RUN + timedelta(hours=step_h)
