"""Soundings in the text formats radiosonde and dropsonde users have: the University of
Wyoming's text listing and NCAR EOL's dropsonde "cls" (EOL Sounding Composite) format.

Both name the unit of every column in the file (a line under the column names); the reader
converts from the units it finds and refuses a unit it does not know. Missing values (blank
in Wyoming's fixed columns, 999-style sentinels in EOL's) drop the row from the wind; the
temperature and pressure are kept only where every wind row has them.

References
----------
University of Wyoming, Department of Atmospheric Science, upper-air soundings, "Text: List"
output (fixed columns of seven characters: PRES hPa, HGHT m (geopotential height), TEMP C,
..., DRCT deg, SKNT knot).
NCAR Earth Observing Laboratory, "EOL Sounding Composite (ESC) format" and the AVAPS
dropsonde "cls" files: twelve ``keyword: value`` header lines, column names, units, a line
of dashes, then whitespace-separated rows (Press mb, Temp C, Ucmp/Vcmp m/s, Alt m above
mean sea level).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from dropsim.io.weather.profile import (
    FloatArray,
    WeatherFileError,
    WeatherProfile,
    geometric_from_geopotential_height_m,
)

#: Largest sounding file read [bytes] (a 2 Hz dropsonde from 14 km is about 0.5 MB).
MAX_SOUNDING_BYTES = 20_000_000

#: Units of the columns, to SI: factor (and offset for temperatures, K = v * a + b).
PRESSURE_UNITS: Mapping[str, float] = {"hPa": 100.0, "mb": 100.0, "mbar": 100.0, "Pa": 1.0}
HEIGHT_UNITS: Mapping[str, float] = {"m": 1.0, "ft": 0.3048}
SPEED_UNITS: Mapping[str, float] = {
    "m/s": 1.0,
    "knot": 1852.0 / 3600.0,
    "knots": 1852.0 / 3600.0,
    "kt": 1852.0 / 3600.0,
    "km/h": 1.0 / 3.6,
}
TEMPERATURE_UNITS: Mapping[str, tuple[float, float]] = {
    "C": (1.0, 273.15),
    "K": (1.0, 0.0),
}
DIRECTION_UNITS: Mapping[str, float] = {"deg": 1.0}

#: The formats :func:`read_sounding` knows, by the name ``wind.format`` gives.
SOUNDING_FORMATS = ("wyoming", "eol-cls")


def _read_text(path: Path) -> str:
    try:
        size = path.stat().st_size
        if size > MAX_SOUNDING_BYTES:
            raise WeatherFileError(
                path, f"{size} bytes, larger than a sounding (at most {MAX_SOUNDING_BYTES})"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise WeatherFileError(path, f"cannot be read ({exc.strerror or exc})") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return data.decode("latin-1")


def detect_sounding_format(text: str) -> str | None:
    """``"wyoming"``, ``"eol-cls"`` or ``None`` (neither) from a file's text."""
    head = text[:20_000]
    if re.search(r"^\s*PRES\s+HGHT\s+TEMP", head, re.MULTILINE):
        return "wyoming"
    if head.lstrip().startswith("Data Type:") and re.search(r"^\s*Time\s+Press\s", head, re.M):
        return "eol-cls"
    return None


def read_sounding(path: str | Path, fmt: str | None = None) -> WeatherProfile:
    """The profile of a Wyoming or EOL cls sounding file (``fmt`` ``None``: detected).

    Raises
    ------
    WeatherFileError
        A file that is not such a sounding, a unit it does not know, too few levels.
    """
    p = Path(path)
    return parse_sounding(_read_text(p), p, fmt)


def parse_sounding(text: str, source: str | Path, fmt: str | None = None) -> WeatherProfile:
    """:func:`read_sounding` of a file's text (``source`` names it in messages)."""
    p = Path(source)
    found = detect_sounding_format(text)
    if fmt is None:
        if found is None:
            raise WeatherFileError(
                p,
                "not a sounding dropsim knows (expected a Wyoming text listing or an EOL cls file)",
            )
        fmt = found
    if fmt not in SOUNDING_FORMATS:
        raise WeatherFileError(p, f"format {fmt!r} (expected one of {', '.join(SOUNDING_FORMATS)})")
    if found != fmt:
        raise WeatherFileError(p, f"not a {fmt} sounding (expected its column header)")
    return _read_wyoming(p, text) if fmt == "wyoming" else _read_eol_cls(p, text)


def _unit(path: Path, column: str, unit: str, known: Mapping[str, object]) -> str:
    if unit not in known:
        raise WeatherFileError(
            path, f"column {column}: unit {unit!r} (expected one of {', '.join(known)})"
        )
    return unit


def _levels(
    path: Path,
    alt: FloatArray,
    u: FloatArray,
    v: FloatArray,
    thermo: Sequence[FloatArray],
) -> tuple[FloatArray, FloatArray, FloatArray, list[FloatArray | None], list[str]]:
    """Rows with a height and a wind, sorted by altitude, repeated altitudes once (the first
    row); temperature and pressure kept where every such row has them."""
    ok = np.isfinite(alt) & np.isfinite(u) & np.isfinite(v)
    order = np.argsort(alt[ok], kind="stable")
    a = alt[ok][order]
    keep = np.concatenate(([True], np.diff(a) > 0.0)) if a.size else np.zeros(0, bool)
    a = a[keep]
    if a.size < 2:
        raise WeatherFileError(path, f"{a.size} level(s) with a height and a wind (expected >= 2)")
    notes: list[str] = []
    out: list[FloatArray | None] = []
    for name, col in zip(("temperature", "pressure"), thermo, strict=True):
        c = col[ok][order][keep]
        if np.all(np.isfinite(c)):
            out.append(c)
        else:
            out.append(None)
            notes.append(
                f"{path}: {name} missing on {int(np.sum(~np.isfinite(c)))} of {c.size} wind "
                f"levels: the profile has no {name}"
            )
    return a, u[ok][order][keep], v[ok][order][keep], out, notes


# -- University of Wyoming -------------------------------------------------------------------

_WYOMING_COLUMN_WIDTH = 7


def _wyoming_columns(header: str) -> dict[str, tuple[int, int]]:
    """Each column name's character span: right-aligned in seven-character fields."""
    return {
        m.group(0): (max(m.end() - _WYOMING_COLUMN_WIDTH, 0), m.end())
        for m in re.finditer(r"\S+", header)
    }


def _wyoming_value(line: str, span: tuple[int, int]) -> float:
    cell = line[span[0] : span[1]].strip()
    return float(cell) if cell else math.nan


def _wyoming_table(
    path: Path, lines: list[str]
) -> tuple[dict[str, tuple[int, int]], dict[str, str], list[str]]:
    i = next(k for k, ln in enumerate(lines) if re.match(r"^\s*PRES\s+HGHT", ln))
    spans = _wyoming_columns(lines[i])
    if i + 1 >= len(lines):
        raise WeatherFileError(path, "truncated after the column names (expected a units line)")
    units = {name: lines[i + 1][a:b].strip() for name, (a, b) in spans.items()}
    rows: list[str] = []
    for ln in lines[i + 2 :]:
        if ln.startswith("---"):
            if rows:
                break
            continue
        if not re.match(r"^\s*[-\d.]", ln):
            break
        rows.append(ln)
    return spans, units, rows


def _wyoming_station(text: str) -> tuple[float, float, datetime | None, float]:
    """The station's latitude, longitude [deg], the observation time and the station's
    elevation [m] (NaN where the listing does not say)."""

    def number(label: str) -> float:
        m = re.search(rf"{label}:\s*(-?[\d.]+)", text)
        return float(m.group(1)) if m else math.nan

    when = None
    m = re.search(r"Observation time:\s*(\d{6}/\d{4})", text)
    if m:
        when = datetime.strptime(m.group(1), "%y%m%d/%H%M").replace(tzinfo=UTC)
    return (
        number("Station latitude"),
        number("Station longitude"),
        when,
        number("Station elevation"),
    )


def _read_wyoming(path: Path, text: str) -> WeatherProfile:
    lines = text.splitlines()
    spans, units, rows = _wyoming_table(path, lines)
    for col in ("HGHT", "DRCT"):
        if col not in spans:
            raise WeatherFileError(path, f"no {col} column (expected HGHT and DRCT)")
    speed_col = next((c for c in ("SKNT", "SPED") if c in spans), None)
    if speed_col is None:
        raise WeatherFileError(path, "no wind speed column (expected SKNT or SPED)")
    f_h = HEIGHT_UNITS[_unit(path, "HGHT", units["HGHT"], HEIGHT_UNITS)]
    f_s = SPEED_UNITS[_unit(path, speed_col, units[speed_col], SPEED_UNITS)]
    _unit(path, "DRCT", units["DRCT"], DIRECTION_UNITS)
    f_p = PRESSURE_UNITS[_unit(path, "PRES", units.get("PRES", ""), PRESSURE_UNITS)]
    t_a, t_b = TEMPERATURE_UNITS[_unit(path, "TEMP", units.get("TEMP", ""), TEMPERATURE_UNITS)]
    try:
        table = np.array(
            [
                [_wyoming_value(ln, spans[c]) for c in ("HGHT", speed_col, "DRCT", "TEMP", "PRES")]
                for ln in rows
            ],
            dtype=np.float64,
        ).reshape(-1, 5)
    except ValueError as exc:
        raise WeatherFileError(path, f"a row that is not numbers ({exc})") from None
    speed, drct = table[:, 1] * f_s, table[:, 2]
    if np.any((drct < 0.0) | (drct > 360.0)):
        raise WeatherFileError(path, "DRCT outside 0-360 deg")
    u, v = -speed * np.sin(np.radians(drct)), -speed * np.cos(np.radians(drct))
    # HGHT is a geopotential height [gpm]: to a geometric altitude like a forecast's; the
    # surface row's HGHT is the station's elevation, a geometric one, and is kept as it is.
    lat, lon, when, elevation = _wyoming_station(text)
    alt = geometric_from_geopotential_height_m(table[:, 0] * f_h)
    alt = np.where(table[:, 0] * f_h == elevation, elevation, alt)
    a, u, v, (t, p), notes = _levels(path, alt, u, v, (table[:, 3] * t_a + t_b, table[:, 4] * f_p))
    return WeatherProfile(
        source=str(path),
        latitude_deg=lat,
        longitude_deg=lon,
        time_utc=when,
        members=(0,),
        altitude_msl_m=a[None, :],
        u_mps=u[None, :],
        v_mps=v[None, :],
        temperature_K=None if t is None else t[None, :],
        pressure_Pa=None if p is None else p[None, :],
        heights_from="geopotential height (Wyoming HGHT)",
        notes=tuple(notes),
    )


# -- NCAR EOL dropsonde / sounding composite "cls" ------------------------------------------

#: Missing-value sentinels of the cls columns dropsim reads.
_CLS_MISSING: Mapping[str, float] = {
    "Press": 9999.0,
    "Temp": 999.0,
    "Ucmp": 9999.0,
    "Vcmp": 9999.0,
    "Alt": 99999.0,
    "Lon": 9999.0,
    "Lat": 999.0,
}


def _cls_header(text: str) -> tuple[float, float, datetime | None]:
    lon = lat = math.nan
    m = re.search(r"Release Location \(lon,lat,alt\):(.*)", text)
    if m:
        parts = [s.strip() for s in m.group(1).split(",")]
        if len(parts) >= 4:
            try:
                lon, lat = float(parts[2]), float(parts[3])
            except ValueError:
                pass
    when = None
    m = re.search(r"UTC Release Time \(y,m,d,h,m,s\):\s*(\d+),\s*(\d+),\s*(\d+),\s*([\d:]+)", text)
    if m:
        y, mo, d, hms = m.groups()
        h, mi, s = ([int(x) for x in hms.split(":")] + [0, 0])[:3]
        when = datetime(int(y), int(mo), int(d), h, mi, s, tzinfo=UTC)
    return lat, lon, when


def _cls_rows(path: Path, lines: list[str]) -> tuple[list[str], dict[str, str], list[list[str]]]:
    i = next(k for k, ln in enumerate(lines) if re.match(r"^\s*Time\s+Press\s", ln))
    if i + 2 >= len(lines):
        raise WeatherFileError(path, "truncated after the column names (expected units, dashes)")
    names = lines[i].split()
    unit_cells = lines[i + 1].split()
    if len(unit_cells) != len(names):
        raise WeatherFileError(
            path, f"{len(names)} columns but {len(unit_cells)} units (expected one unit each)"
        )
    rows: list[list[str]] = []
    for k, ln in enumerate(lines[i + 3 :], start=i + 4):
        if ln.startswith("Data Type:"):
            break  # the next sounding of a composite file
        cells = ln.split()
        if not cells:
            continue
        if len(cells) != len(names):
            raise WeatherFileError(
                path, f"line {k}: {len(cells)} values (expected {len(names)}: truncated?)"
            )
        rows.append(cells)
    return names, dict(zip(names, unit_cells, strict=True)), rows


def _read_eol_cls(path: Path, text: str) -> WeatherProfile:
    names, units, rows = _cls_rows(path, text.splitlines())
    for col in ("Ucmp", "Vcmp", "Alt", "Press", "Temp"):
        if col not in names:
            raise WeatherFileError(path, f"no {col} column (expected Ucmp, Vcmp, Alt, Press, Temp)")
    f_w = SPEED_UNITS[_unit(path, "Ucmp", units["Ucmp"], SPEED_UNITS)]
    if units["Vcmp"] != units["Ucmp"]:
        raise WeatherFileError(path, "Ucmp and Vcmp in different units")
    f_h = HEIGHT_UNITS[_unit(path, "Alt", units["Alt"], HEIGHT_UNITS)]
    f_p = PRESSURE_UNITS[_unit(path, "Press", units["Press"], PRESSURE_UNITS)]
    t_a, t_b = TEMPERATURE_UNITS[_unit(path, "Temp", units["Temp"], TEMPERATURE_UNITS)]
    try:
        table = np.array(
            [
                [float(r[names.index(c)]) for c in ("Alt", "Ucmp", "Vcmp", "Temp", "Press")]
                for r in rows
            ],
            dtype=np.float64,
        ).reshape(-1, 5)
    except ValueError as exc:
        raise WeatherFileError(path, f"a row that is not numbers ({exc})") from None
    for j, c in enumerate(("Alt", "Ucmp", "Vcmp", "Temp", "Press")):
        table[table[:, j] == _CLS_MISSING[c], j] = math.nan
    a, u, v, (t, p), notes = _levels(
        path,
        table[:, 0] * f_h,
        table[:, 1] * f_w,
        table[:, 2] * f_w,
        (table[:, 3] * t_a + t_b, table[:, 4] * f_p),
    )
    if "Data Type:" in text[text.index("Data Type:") + 10 :]:
        notes.append(f"{path}: several soundings in the file: the first one is read")
    lat, lon, when = _cls_header(text)
    return WeatherProfile(
        source=str(path),
        latitude_deg=lat,
        longitude_deg=lon,
        time_utc=when,
        members=(0,),
        altitude_msl_m=a[None, :],
        u_mps=u[None, :],
        v_mps=v[None, :],
        temperature_K=None if t is None else t[None, :],
        pressure_Pa=None if p is None else p[None, :],
        heights_from="geometric altitude (cls Alt)",
        notes=tuple(notes),
    )
