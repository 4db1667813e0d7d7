"""Synthetic forecasts as GRIB2, written through ecCodes from its ``regular_ll_pl_grib2``
sample with IEEE 64-bit packing (every value stored exactly): for tests, examples and for
checking a set-up without a real forecast (``docs/guide/winds-from-a-forecast.md``).
Needs the ``weather`` extra."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from datetime import datetime
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

#: ``field(name, lat_deg, lon_deg, level, step_h, member)`` -> values on the grid (``lat``,
#: ``lon`` 2-D arrays [deg]) in the GRIB parameter's units (m/s, K, m^2/s^2, gpm).
Field = Callable[[str, NDArray[np.float64], NDArray[np.float64], float, float, int], Any]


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
    run: datetime,
) -> Path:
    """A GRIB2 file at ``path`` (returned) of ``names`` on a regular latitude/longitude
    grid: one message per name, level, step and member, of values
    ``field(name, lat, lon, level, step_h, member)``
    (``lat``, ``lon`` as 2-D arrays). ``lats`` north to south, ``lons`` west to east, evenly
    spaced. ``surface``: constant surface fields (``{"orog": 420.0}``)."""

    lat, lon = np.meshgrid(np.asarray(lats, float), np.asarray(lons, float), indexing="ij")
    with path.open("wb") as f:
        for member in members if members is not None else [None]:
            for step in steps_h:
                for name in names:
                    for level in levels:
                        values = field(name, lat, lon, float(level), float(step), member or 0)
                        _message(
                            f, name, type_of_level, level, step, member, lats, lons, values, run
                        )
                for name, value in (surface or {}).items():
                    values = np.full(lat.shape, value)
                    _message(f, name, "surface", 0, step, member, lats, lons, values, run)
    return path


def _message(
    f: IO[bytes],
    name: str,
    type_of_level: str,
    level: float,
    step: int,
    member: int | None,
    lats: Sequence[float],
    lons: Sequence[float],
    values: NDArray[np.float64],
    run: datetime,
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
        eccodes.codes_set(h, "dataDate", int(run.strftime("%Y%m%d")))
        eccodes.codes_set(h, "dataTime", int(run.strftime("%H%M")))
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
