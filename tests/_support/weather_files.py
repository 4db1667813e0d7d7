"""Weather files the tests write, with known values: GRIB2 through ecCodes (from its
``regular_ll_pl_grib2`` sample, IEEE 64-bit packing so that every value is stored exactly),
netCDF through xarray, and Wyoming and EOL cls soundings as text."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np

#: The reference time of every forecast written here.
RUN = datetime(2026, 12, 24, 12, 0, tzinfo=UTC)

Field = Callable[[str, np.ndarray, np.ndarray, float, float, int], np.ndarray]


def write_grib2(path: Path, field: Field, *, run: datetime = RUN, **grid: Any) -> Path:
    """:func:`dropsim.io.weather.synthetic.write_grib2`, run at :data:`RUN` by default."""
    from dropsim.io.weather.synthetic import write_grib2 as write

    return write(path, field, run=run, **grid)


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

    formats = {"HGHT": "7.0f", "RELH": "7.0f", "DRCT": "7.0f", "SKNT": "7.0f", "MIXR": "7.2f"}

    def cell(column: str, v: float | None) -> str:
        return " " * 7 if v is None else format(v, formats.get(column, "7.1f"))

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
        *("".join(cell(c, v) for c, v in zip(columns, row, strict=True)) for row in rows),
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


#: The synthetic forecast of the gridded-reader tests: its grid and its fields.
G0 = 9.80665
LATS = (48.0, 47.5, 47.0, 46.5)
LONS = (7.0, 7.5, 8.0, 8.5)
LEVELS = (1000.0, 925.0, 850.0, 700.0, 500.0)
#: Geopotential height of each level at (0 N, 0 E) [gpm] (plus 10 gpm per degree north and
#: 4 per degree east below): about the standard atmosphere's.
H0 = {1000.0: 110.0, 925.0: 760.0, 850.0: 1460.0, 700.0: 3010.0, 500.0: 5570.0}


def height_gpm(lat: np.ndarray, lon: np.ndarray, level: float, step: float) -> np.ndarray:
    return H0[level] + 10.0 * (lat - 47.0) + 4.0 * (lon - 7.0) + 2.0 * step + 0.0 * lat


def field(name: str, lat: np.ndarray, lon: np.ndarray, level: float, step: float, m: int):
    """Bilinear in (lat, lon), linear in the step, a different value per level and member."""
    if name == "u":
        return 1.0 + 0.5 * lat + 0.25 * lon + 0.1 * lat * lon + 2.0 * step + 3.0 * m - level / 100
    if name == "v":
        return -2.0 + 0.3 * lat - 0.2 * lon - 0.05 * lat * lon + step - m + level / 200
    if name == "t":
        return 290.0 - 0.0065 * height_gpm(lat, lon, level, step) + 0.1 * m
    if name == "z":
        return G0 * height_gpm(lat, lon, level, step)
    if name == "gh":
        return height_gpm(lat, lon, level, step)
    raise AssertionError(name)
