"""Grid references on the briefing card against the ``mgrs`` library's own conversions.

MGRS: the reference the card prints, its spaces removed, goes back through the library's
inverse (``toLatLon``), which since mgrs 1.6.0 returns the centre of the 1 m grid square: the
round trip lies within half the square's diagonal, 0.71 m (checked on the ellipsoid's local
metres per degree), and the reference is the library's own string. DMS: the card's degrees,
minutes and seconds parse back through the library's ``dmstodd`` within the rounding of the
seconds (0.005", 1.4e-6 deg), and agree with its ``ddtodms`` split.
"""

from __future__ import annotations

import math

import mgrs
import pytest

from dropsim.io.grid_refs import GridRefError, dms_parts, dms_text, grid_ref, mgrs_text

#: Places unlike each other: the example site, the southern hemisphere and the west, near the
#: antimeridian, near the equator, a zone boundary (6 deg E), high latitudes (Norway's 32V/31X).
PLACES = [
    (47.0107934, 7.9960550),
    (-33.8688, 151.2093),
    (40.7128, -74.0060),
    (64.1466, -21.9426),
    (0.0001, -179.9999),
    (-0.5, 6.0),
    (59.9, 5.5),
    (78.2232, 15.6267),
    (-79.9, -60.0),
]


def _metres(lat1: float, lon1: float, lat2: float, lon2: float) -> float:
    """Distance on the local tangent plane [m] (WGS84 radii of curvature)."""
    a, e2 = 6378137.0, 6.69437999014e-3
    phi = math.radians(lat1)
    w = math.sqrt(1.0 - e2 * math.sin(phi) ** 2)
    m_per_deg_lat = math.radians(a * (1.0 - e2) / w**3)
    m_per_deg_lon = math.radians(a * math.cos(phi) / w)
    dlon = (lon2 - lon1 + 180.0) % 360.0 - 180.0
    return math.hypot((lat2 - lat1) * m_per_deg_lat, dlon * m_per_deg_lon)


@pytest.mark.parametrize(("lat", "lon"), PLACES)
def test_mgrs_round_trips_through_the_library(lat: float, lon: float) -> None:
    text = mgrs_text(lat, lon)
    compact = text.replace(" ", "")
    m = mgrs.MGRS()
    assert compact == m.toMGRS(lat, lon, MGRSPrecision=5)
    back_lat, back_lon = m.toLatLon(compact)
    assert _metres(lat, lon, back_lat, back_lon) <= math.sqrt(0.5) + 1e-3
    # four groups: zone and band, 100 km square, five-digit easting and northing
    zone, square, east, north = text.split(" ")
    assert zone[-1].isalpha() and len(square) == 2 and len(east) == len(north) == 5


@pytest.mark.parametrize(("lat", "lon"), PLACES)
def test_dms_parses_back_through_the_library(lat: float, lon: float) -> None:
    m = mgrs.MGRS()
    for value, pos, neg in ((lat, "N", "S"), (lon, "E", "W")):
        text = dms_text(value, pos, neg)
        d, mi, s = dms_parts(value)
        assert text == f"{d}°{mi:02d}'{s:05.2f}\"{neg if value < 0 else pos}"
        compact = f"{d}{mi:02d}{s:05.2f}{neg if value < 0 else pos}"
        assert m.dmstodd(compact) == pytest.approx(value, abs=0.005 / 3600.0 + 1e-12)
        ld, lm, ls = m.ddtodms(abs(value))
        assert d * 3600 + mi * 60 + s == pytest.approx(ld * 3600 + lm * 60 + ls, abs=0.005)
        assert 0.0 <= s < 60.0 and 0 <= mi < 60


def test_seconds_round_up_into_the_next_minute_and_degree() -> None:
    # 0.9999999 deg is 59'59.99964": to 2 places that is 1°00'00.00", not 0°59'60.00"
    assert dms_parts(0.9999999) == (1, 0, 0.0)
    assert dms_text(-0.9999999, "N", "S") == "1°00'00.00\"S"


def test_grid_ref_formats_and_bounds() -> None:
    ref = grid_ref(47.0107934, 7.9960550)
    assert ref.decimal == "47.010793 N, 7.996055 E"
    assert ref.dms.endswith('"E') and ref.dms.startswith("47°00'")
    assert ref.mgrs == mgrs_text(47.0107934, 7.9960550)
    with pytest.raises(GridRefError, match="latitude_deg: MGRS"):
        grid_ref(85.0, 0.0)
