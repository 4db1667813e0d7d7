"""Weather files the tests write, with known values: GRIB2 through ecCodes (from its
``regular_ll_pl_grib2`` sample, IEEE 64-bit packing so that every value is stored exactly),
netCDF through xarray, and Wyoming and EOL cls soundings as text."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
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
    run: datetime = RUN,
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
                        _message(
                            f, name, type_of_level, level, step, member, lats, lons, values, run
                        )
                for name, value in (surface or {}).items():
                    values = np.full(lat.shape, value)
                    _message(f, name, "surface", 0, step, member, lats, lons, values, run)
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


def valid_time(step_h: float) -> datetime:
    return RUN + timedelta(hours=step_h)


#: The columns and units of the University of Wyoming's "Text: List" sounding.
WYOMING_COLUMNS = ("PRES", "HGHT", "TEMP", "DWPT", "RELH", "MIXR", "DRCT", "SKNT", "THTA")
WYOMING_UNITS = ("hPa", "m", "C", "C", "%", "g/kg", "deg", "knot", "K")


def wyoming_text(
    rows: Sequence[Sequence[float | None]],
    *,
    columns: Sequence[str] = WYOMING_COLUMNS,
    units: Sequence[str] = WYOMING_UNITS,
) -> str:
    """A Wyoming listing as its web page has it (seven-character right-aligned columns,
    blank where missing) of ``rows`` (one value or None per column)."""

    def cell(v: float | None) -> str:
        if v is None:
            return " " * 7
        return f"{v:7.1f}" if v != int(v) or abs(v) > 999 else f"{int(v):7d}"

    dashes = "-" * (7 * len(columns))
    lines = [
        "<HTML><TITLE>University of Wyoming - Radiosonde Data</TITLE>",
        '<BODY BGCOLOR="white">',
        "<H2>06610 Payerne Observations at 12Z 24 Dec 2026</H2>",
        "<PRE>",
        dashes,
        "".join(f"{c:>7}" for c in columns),
        "".join(f"{u:>7}" for u in units),
        dashes,
        *("".join(cell(v) for v in row) for row in rows),
        "</PRE><H3>Station information and sounding indices</H3><PRE>",
        "                         Station identifier: 06610",
        "                             Station number: 6610",
        "                           Observation time: 261224/1200",
        "                           Station latitude: 46.81",
        "                          Station longitude: 6.94",
        "                          Station elevation: 491.0",
        "</PRE>",
    ]
    return "\n".join(lines) + "\n"


#: The columns and units of an NCAR EOL dropsonde "cls" file.
CLS_COLUMNS = (
    "Time Press Temp Dewpt RH Ucmp Vcmp spd dir Wcmp Lon Lat Ele Azi Alt Qp Qt Qrh Qu Qv QdZ"
).split()
CLS_UNITS = "sec mb C C % m/s m/s m/s deg m/s deg deg deg deg m code code code code code code"


def cls_text(rows: Sequence[Mapping[str, float]], *, units: str = CLS_UNITS) -> str:
    """An EOL cls dropsonde file of ``rows`` (column -> value; the others get their
    missing-value sentinels)."""
    missing = {"Press": 9999.0, "Ucmp": 9999.0, "Vcmp": 9999.0, "Alt": 99999.0, "Lon": 9999.0}
    header = [
        "Data Type:                         AVAPS SOUNDING DATA, Channel 1/Descending",
        "Project ID:                        DROPSIM-TEST",
        "Release Site Type/Site ID:         Test aircraft/D20261224_120000_P.1",
        "Release Location (lon,lat,alt):    008 00.00'E, 47 00.00'N, 8.000, 47.000, 3000.0",
        "UTC Release Time (y,m,d,h,m,s):    2026, 12, 24, 12:00:00",
        "Sonde Id/Sonde Type:               000000000/RD41",
        "Reference Launch Data Source/Time: IWGADTS Format (IWG1)/12:00:00",
        "System Operator/Comments:          none",
        "Post Processing Comments:          Aspen Version 4.0",
        "/",
        "/",
        "/",
        " ".join(f"{c:>6}" for c in CLS_COLUMNS),
        " ".join(f"{u:>6}" for u in units.split()),
        " ".join("-" * 6 for _ in CLS_COLUMNS),
    ]
    body = [
        " ".join(f"{row.get(c, missing.get(c, 999.0)):6.1f}" for c in CLS_COLUMNS) for row in rows
    ]
    return "\n".join(header + body) + "\n"
