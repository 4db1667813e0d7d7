"""Sounding (CSV) files: the reader of their numeric table, for the wind and the atmosphere."""

from __future__ import annotations

import dataclasses
import math
import os
import stat
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from dropsim.io.fields import DEG, FieldReader, short_repr
from dropsim.io.safe_yaml import (
    cut,
)
from dropsim.io.weather.profile import WeatherFileError
from dropsim.io.weather.scenario_winds import from_the_ground
from dropsim.io.weather.soundings import detect_sounding_format, parse_sounding
from dropsim.truth.wind import (
    ProfileWind,
)

#: Header spellings of a sounding file's columns: factor to SI and whether above sea level.
SOUNDING_ALTITUDES: Mapping[str, tuple[float, bool]] = {
    "altitude_agl_m": (1.0, False),
    "altitude_msl_m": (1.0, True),
    "altitude_agl_ft": (0.3048, False),
    "altitude_msl_ft": (0.3048, True),
}
SOUNDING_SPEEDS: Mapping[str, float] = {
    "speed_mps": 1.0,
    "speed_kt": 1852.0 / 3600.0,
    "speed_kmh": 1.0 / 3.6,
}
#: Largest wind speed of a sounding row accepted [m/s] (about 190 kt, a jet-stream core).
MAX_SOUNDING_SPEED_MPS = 100.0
#: Largest sounding file read [bytes].
MAX_SOUNDING_BYTES = 1_000_000


#: Temperature and pressure columns of a sounding (the atmosphere's ``profile``): to SI.
SOUNDING_TEMPERATURES: Mapping[str, tuple[float, float]] = {  # K = value * a + b
    "temperature_K": (1.0, 0.0),
    "temperature_C": (1.0, 273.15),
}
SOUNDING_PRESSURES: Mapping[str, float] = {"pressure_Pa": 1.0, "pressure_hPa": 100.0}
SOUNDING_DENSITY = "density_kgpm3"
SOUNDING_THERMO = (*SOUNDING_TEMPERATURES, *SOUNDING_PRESSURES, SOUNDING_DENSITY)


def not_a_regular_file(path: Path) -> str:
    """What ``path`` is when it is not a regular file (after symlinks), or ''."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        return "no such file" if not path.is_symlink() else "a broken symbolic link"
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if stat.S_ISREG(mode):
        return ""
    kinds = (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a named pipe"),
        (stat.S_ISSOCK, "a socket"),
    )
    kind = next((word for test, word in kinds if test(mode)), "not a regular file")
    link = f" (a symbolic link to {cut(os.path.realpath(path), 120)})" if path.is_symlink() else ""
    return f"{kind}{link}, not a file"


@dataclasses.dataclass(frozen=True)
class CsvTable:
    """A sounding file's numeric rows: ``rows`` are ``(line number, values)``."""

    path: Path
    header_line: int
    header: list[str]
    rows: list[tuple[int, list[float]]]

    def column(self, names: Sequence[str]) -> str | None:
        """The one header column among ``names`` (``None`` if none)."""
        found = [h for h in self.header if h in names]
        return found[0] if len(found) == 1 else None


def read_sounding_csv(
    r: FieldReader,
    node: Any,
    key: str,
    known: Sequence[str],
    expected: str,
    fmt: str | None = None,
) -> CsvTable:
    """The numeric table of a sounding file: ``#`` comment lines, a header of ``known``
    columns (each at most once), then one row of finite numbers per line; or, for a
    Wyoming or EOL cls sounding (detected, or named by ``fmt``), the table of its levels
    (:func:`weather_sounding_table`)."""
    name = r.string(node, key)
    if r.inputs.copies is None:
        path = Path(name) if Path(name).is_absolute() else r.base_dir / name
        not_a_file = not_a_regular_file(path)
        if not_a_file:
            raise r.error(key, f"sounding file {str(path)!r}: {not_a_file} (expected a CSV file)")
    path, text = r.inputs.read_text(
        r,
        name,
        key,
        max_bytes=MAX_SOUNDING_BYTES,
        what="sounding file",
        limit="dropsim.io.sections.soundings.MAX_SOUNDING_BYTES",
    )
    # A byte-order mark (as spreadsheet programs write) is not part of the header.
    text = text.removeprefix("\ufeff")
    if fmt is not None or detect_sounding_format(text) is not None:
        return weather_sounding_table(r, key, path, text, fmt)
    lines = [
        (i + 1, ln.strip())
        for i, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise r.error(key, f"{path}: empty sounding (expected a header and rows)")
    header = [h.strip() for h in lines[0][1].split(",")]
    unknown = [h for h in header if h not in known]
    if unknown or len(set(header)) != len(header):
        what = f"unknown column {short_repr(unknown[0])}" if unknown else "repeated columns"
        raise r.error(key, f"{path}: line {lines[0][0]}: {what} (expected {expected})")
    rows: list[tuple[int, list[float]]] = []
    for lineno, ln in lines[1:]:
        cells = [c.strip() for c in ln.split(",")]
        if len(cells) != len(header):
            raise r.error(
                key, f"{path}: line {lineno}: expected {len(header)} values, got {len(cells)}"
            )
        try:
            values = [float(c) for c in cells]
        except ValueError:
            shown = short_repr(ln)
            raise r.error(key, f"{path}: line {lineno}: expected numbers, got {shown}") from None
        if not all(math.isfinite(v) for v in values):
            raise r.error(
                key, f"{path}: line {lineno}: expected finite numbers, got {short_repr(ln)}"
            )
        rows.append((lineno, values))
    if not rows:
        raise r.error(key, f"{path}: no rows after the header")
    return CsvTable(path, lines[0][0], header, rows)


def csv_altitudes_agl(
    r: FieldReader, csv: CsvTable, key: str, ground_elevation_m: float | None, expected: str
) -> list[float]:
    """The altitude column of a sounding, above the ground [m], strictly increasing."""
    col = csv.column(tuple(SOUNDING_ALTITUDES))
    if col is None:
        raise r.error(
            key,
            f"{csv.path}: line {csv.header_line}: missing or repeated columns "
            f"(expected {expected})",
        )
    factor, msl = SOUNDING_ALTITUDES[col]
    if msl and ground_elevation_m is None:
        raise r.error(
            key,
            f"{csv.path}: altitudes above sea level need the ground's elevation "
            "(give site.elevation_m or target.elevation_m, or use altitude_agl_m)",
        )
    offset = ground_elevation_m if msl and ground_elevation_m is not None else 0.0
    i = csv.header.index(col)
    alt: list[float] = []
    for lineno, values in csv.rows:
        a = values[i] * factor - offset
        if alt and not a > alt[-1]:
            word = "duplicate" if a == alt[-1] else "unsorted"
            raise r.error(
                key,
                f"{csv.path}: line {lineno}: {word} altitude {values[i]!r} (expected strictly "
                "increasing altitudes)",
            )
        alt.append(a)
    return alt


def weather_sounding_table(
    r: FieldReader, key: str, path: Path, text: str, fmt: str | None
) -> CsvTable:
    """A Wyoming or EOL cls sounding as the table a CSV sounding would give: altitude above
    sea level, speed, direction from and, where present, temperature and pressure, one row
    per level (numbered from 1 in messages: a level, not the file's line)."""
    try:
        profile = parse_sounding(text, path, fmt)
    except WeatherFileError as exc:
        raise r.error(key, str(exc)) from None
    r.notes.extend(profile.notes)
    header = ["altitude_msl_m", "speed_mps", "from_deg"]
    columns = [profile.altitude_msl_m[0], profile.speed_mps[0], profile.from_deg[0]]
    if profile.temperature_K is not None and profile.pressure_Pa is not None:
        header += ["temperature_K", "pressure_Pa"]
        columns += [profile.temperature_K[0], profile.pressure_Pa[0]]
    rows = [(k + 1, [float(c[k]) for c in columns]) for k in range(len(columns[0]))]
    return CsvTable(path, 0, header, rows)


def sounding_file(
    r: FieldReader, node: Any, key: str, ground_elevation_m: float | None, fmt: str | None = None
) -> ProfileWind:
    """A sounding from a CSV file: ``#`` comment lines, a header naming an altitude column
    (``altitude_agl_m``/``altitude_msl_m``, or ``_ft``), a speed column (``speed_mps``,
    ``speed_kt`` or ``speed_kmh``) and ``from_deg`` (meteorological, clockwise from
    north), one row per level, strictly increasing altitude. Temperature, pressure and
    density columns (the atmosphere's) may be present; the wind does not read them. A
    Wyoming or EOL cls sounding (detected, or ``fmt``) is read as its levels' table."""
    expected = (
        f"a header with one of {', '.join(SOUNDING_ALTITUDES)}, one of "
        f"{', '.join(SOUNDING_SPEEDS)} and from_deg"
    )
    known = (*SOUNDING_ALTITUDES, *SOUNDING_SPEEDS, "from_deg", *SOUNDING_THERMO)
    csv = read_sounding_csv(r, node, key, known, expected, fmt)
    path = csv.path
    alt = csv_altitudes_agl(r, csv, key, ground_elevation_m, expected)
    speed_col = csv.column(tuple(SOUNDING_SPEEDS))
    if speed_col is None or "from_deg" not in csv.header:
        raise r.error(
            key,
            f"{path}: line {csv.header_line}: missing or repeated columns (expected {expected})",
        )
    i_speed, i_dir = csv.header.index(speed_col), csv.header.index("from_deg")
    speed: list[float] = []
    from_rad: list[float] = []
    for lineno, values in csv.rows:
        v = values[i_speed] * SOUNDING_SPEEDS[speed_col]
        d = values[i_dir]
        if not 0.0 <= v <= MAX_SOUNDING_SPEED_MPS:
            raise r.error(
                key,
                f"{path}: line {lineno}: speed {values[i_speed]!r} not physical (expected 0 to "
                f"{MAX_SOUNDING_SPEED_MPS:g} m/s)",
            )
        if not 0.0 <= d <= 360.0:
            raise r.error(
                key, f"{path}: line {lineno}: from_deg {d!r} (expected 0 to 360 deg, from north)"
            )
        speed.append(v)
        from_rad.append(d * DEG)
    wind = ProfileWind(
        altitude_m=np.array(alt), speed_mps=np.array(speed), from_direction_rad=np.array(from_rad)
    )
    # Rows below the ground (a sounding from a lower station): replaced by one row at the
    # ground, interpolated in components like every other altitude.
    return from_the_ground(wind)
