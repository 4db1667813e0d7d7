"""Soundings in the University of Wyoming text listing and NCAR EOL's dropsonde cls format:
units read from the file, missing values, order, and one-line errors for bad files."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from _support.weather_files import WYOMING_UNITS, cls_text, wyoming_text

from dropsim.io.weather import (
    WeatherFileError,
    detect_sounding_format,
    geometric_from_geopotential_height_m,
    read_sounding,
)

KT = 1852.0 / 3600.0  # the international knot [m/s]

# PRES HGHT TEMP DWPT RELH MIXR DRCT SKNT THTA: a Payerne-like winter sounding
ROWS = [
    (1000.0, 111, None, None, None, None, None, None, None),  # below the ground: no wind
    (958.0, 491, 2.4, 0.2, 85, 4.0, 230, 6, 279.0),
    (925.0, 780, 0.6, -1.4, 86, 3.6, 245, 12, 280.0),
    (850.0, 1474, -3.1, -6.1, 80, 2.9, 260, 21, 283.0),
    (700.0, 3011, -12.5, -20.5, 52, 1.2, 275, 33, 289.0),
]


def test_wyoming(tmp_path: Path) -> None:
    path = tmp_path / "payerne.txt"
    path.write_text(wyoming_text(ROWS))
    assert detect_sounding_format(path.read_text()) == "wyoming"
    p = read_sounding(path)
    rows = ROWS[1:]
    hght = np.array([r[1] for r in rows], float)
    # geopotential heights to geometric altitudes, but the surface row (HGHT 491, the
    # station's elevation) stays at the station's elevation
    assert p.altitude_msl_m[0, 0] == 491.0
    np.testing.assert_allclose(
        p.altitude_msl_m[0, 1:], geometric_from_geopotential_height_m(hght[1:])
    )
    speed = np.array([r[7] for r in rows], float) * KT
    np.testing.assert_allclose(p.speed_mps[0], speed, rtol=1e-12)
    np.testing.assert_allclose(p.from_deg[0], [r[6] for r in rows], rtol=1e-12)
    # from 230 deg (south-west): the air moves north-east, u > 0 and v > 0
    assert p.u_mps[0, 0] > 0.0 and p.v_mps[0, 0] > 0.0
    assert p.temperature_K is not None and p.pressure_Pa is not None
    np.testing.assert_allclose(p.temperature_K[0], [r[2] + 273.15 for r in rows])
    np.testing.assert_allclose(p.pressure_Pa[0], [r[0] * 100.0 for r in rows])
    assert (p.latitude_deg, p.longitude_deg) == (46.81, 6.94)
    assert p.time_utc is not None and p.time_utc.isoformat() == "2026-12-24T12:00:00+00:00"
    assert p.notes == ()


def test_wyoming_units_come_from_the_file(tmp_path: Path) -> None:
    """SPED in m/s and heights in feet where the units line says so."""
    columns = ("PRES", "HGHT", "TEMP", "DWPT", "RELH", "MIXR", "DRCT", "SPED", "THTA")
    units = ("hPa", "ft", "K", "C", "%", "g/kg", "deg", "m/s", "K")
    rows = [
        (958.0, 1611, 275.5, 0, 85, 4, 230, 3.1, 279),
        (850.0, 4836, 270.0, 0, 80, 3, 260, 10.8, 283),
    ]
    path = tmp_path / "feet.txt"
    path.write_text(wyoming_text(rows, columns=columns, units=units))
    p = read_sounding(path, "wyoming")
    np.testing.assert_allclose(
        p.altitude_msl_m[0], geometric_from_geopotential_height_m(np.array([1611, 4836]) * 0.3048)
    )
    np.testing.assert_allclose(p.speed_mps[0], [3.1, 10.8], rtol=1e-12)
    assert p.temperature_K is not None
    np.testing.assert_allclose(p.temperature_K[0], [275.5, 270.0])


def test_wyoming_missing_temperature_drops_the_column_with_a_note(tmp_path: Path) -> None:
    rows = [*ROWS[1:4], (700.0, 3011, None, None, None, None, 275, 33, None)]
    path = tmp_path / "cold.txt"
    path.write_text(wyoming_text(rows))
    p = read_sounding(path)
    assert p.temperature_K is None and p.pressure_Pa is not None
    assert len(p.notes) == 1 and "temperature missing on 1 of 4 wind levels" in p.notes[0]


def test_wyoming_unknown_unit(tmp_path: Path) -> None:
    units = list(WYOMING_UNITS)
    units[7] = "furlong"
    path = tmp_path / "odd.txt"
    path.write_text(wyoming_text(ROWS, units=units))
    with pytest.raises(WeatherFileError, match=r"column SKNT: unit 'furlong' \(expected one of"):
        read_sounding(path)


def test_wyoming_truncated(tmp_path: Path) -> None:
    text = wyoming_text(ROWS)
    path = tmp_path / "cut.txt"
    path.write_text(text[: text.index("  958.0")])
    with pytest.raises(WeatherFileError, match=r"0 level\(s\) with a height and a wind"):
        read_sounding(path)


def _drop(alt: float, u: float, v: float, t: float, p: float) -> dict[str, float]:
    return {"Time": 0.0, "Alt": alt, "Ucmp": u, "Vcmp": v, "Temp": t, "Press": p}


def test_eol_cls_dropsonde(tmp_path: Path) -> None:
    rows = [  # as a dropsonde reports: from the top down, some rows without wind or height
        _drop(3000.0, 9.0, -3.0, -8.0, 701.0),
        {"Time": 1.0, "Alt": 2950.0, "Temp": -7.7, "Press": 705.0},  # no wind yet
        _drop(2000.0, 6.5, -2.0, -2.0, 795.0),
        {"Time": 2.0, "Ucmp": 5.0, "Vcmp": -1.0, "Temp": 0.0, "Press": 850.0},  # no height
        _drop(1000.0, 4.0, -1.5, 4.0, 899.0),
        _drop(500.0, 2.5, -0.5, 6.5, 956.0),
    ]
    path = tmp_path / "D20261224_120000_P.1.cls"
    path.write_text(cls_text(rows))
    assert detect_sounding_format(path.read_text()) == "eol-cls"
    p = read_sounding(path)
    np.testing.assert_array_equal(p.altitude_msl_m[0], [500.0, 1000.0, 2000.0, 3000.0])
    np.testing.assert_array_equal(p.u_mps[0], [2.5, 4.0, 6.5, 9.0])
    np.testing.assert_array_equal(p.v_mps[0], [-0.5, -1.5, -2.0, -3.0])
    assert p.pressure_Pa is not None and p.temperature_K is not None
    np.testing.assert_allclose(p.pressure_Pa[0], [95_600.0, 89_900.0, 79_500.0, 70_100.0])
    np.testing.assert_allclose(p.temperature_K[0], [279.65, 277.15, 271.15, 265.15])
    assert (p.latitude_deg, p.longitude_deg) == (47.0, 8.0)
    assert p.time_utc is not None and p.time_utc.hour == 12
    # u = 2.5, v = -0.5: towards the east-south-east, from the west-north-west
    assert p.from_deg[0, 0] == pytest.approx(math.degrees(math.atan2(-2.5, 0.5)) % 360.0)


def test_eol_cls_units_and_truncation(tmp_path: Path) -> None:
    rows = [_drop(500.0, 2.5, -0.5, 6.5, 956.0), _drop(1000.0, 4.0, -1.5, 4.0, 899.0)]
    knots = tmp_path / "kt.cls"
    knots.write_text(cls_text(rows, units=CLS_UNITS_KNOTS))
    p = read_sounding(knots)
    np.testing.assert_allclose(p.u_mps[0], np.array([2.5, 4.0]) * KT, rtol=1e-12)
    cut = tmp_path / "cut.cls"
    cut.write_text(cls_text(rows)[:-40])
    with pytest.raises(WeatherFileError, match=r"line 17: \d+ values \(expected 21: truncated\?\)"):
        read_sounding(cut)


CLS_UNITS_KNOTS = (
    "sec mb C C % knot knot m/s deg m/s deg deg deg deg m code code code code code code"
)


def test_not_a_sounding(tmp_path: Path) -> None:
    path = tmp_path / "notes.txt"
    path.write_text("altitude,speed\n1,2\n")
    with pytest.raises(WeatherFileError, match="not a sounding dropsim knows") as info:
        read_sounding(path)
    assert str(info.value).startswith(str(path))
    with pytest.raises(WeatherFileError, match="not a wyoming sounding"):
        read_sounding(path, "wyoming")
    with pytest.raises(WeatherFileError, match=r"format 'igra' \(expected one of wyoming, eol-cls"):
        read_sounding(path, "igra")
