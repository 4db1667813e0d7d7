"""Drop-zone polygons (dropsim.io.dz_polygons) and a campaign's proportions in them
(dropsim.campaign.dz), on synthetic squares about a site the test places."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pandas as pd
import pytest

from dropsim.campaign.dz import drop_zone_summary
from dropsim.frames import Site
from dropsim.io.dz_polygons import DropZone, PolygonFileError, read_area
from dropsim.io.geodesy import ned_to_geodetic

SITE = Site.from_degrees(47.0, 8.0, 420.0)


def ring_deg(north: list[float], east: list[float]) -> list[list[float]]:
    """A closed ring of NED corners [m] as GeoJSON positions [lon, lat] in degrees."""
    lat, lon, _ = ned_to_geodetic(np.array(north), np.array(east), 0.0, SITE)
    pts = [[math.degrees(b), math.degrees(a)] for a, b in zip(lat, lon, strict=True)]
    return [*pts, pts[0]]


def square(centre_n: float, centre_e: float, half: float) -> list[list[float]]:
    n = [centre_n - half, centre_n - half, centre_n + half, centre_n + half]
    e = [centre_e - half, centre_e + half, centre_e + half, centre_e - half]
    return ring_deg(n, e)


def geojson(*rings: list[list[float]]) -> bytes:
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {},
                "geometry": {"type": "Polygon", "coordinates": [r]},
            }
            for r in rings
        ],
    }
    return json.dumps(doc).encode()


def kml(outer: list[list[float]], inner: list[list[float]] | None = None) -> bytes:
    def coords(r: list[list[float]]) -> str:
        return " ".join(f"{lon!r},{lat!r},0" for lon, lat in r)

    hole = (
        ""
        if inner is None
        else f"<innerBoundaryIs><LinearRing><coordinates>{coords(inner)}</coordinates>"
        "</LinearRing></innerBoundaryIs>"
    )
    return (
        '<?xml version="1.0" encoding="UTF-8"?><kml xmlns="http://www.opengis.net/kml/2.2">'
        "<Document><Placemark><Polygon><outerBoundaryIs><LinearRing><coordinates>"
        f"{coords(outer)}</coordinates></LinearRing></outerBoundaryIs>{hole}</Polygon>"
        "</Placemark></Document></kml>"
    ).encode()


def test_a_geojson_square_contains_what_lies_inside_it_in_metres() -> None:
    area = read_area(geojson(square(100.0, -50.0, 200.0)), "b.geojson", SITE)
    north = np.array([100.0, 299.0, 301.0, -99.0, np.nan])
    east = np.array([-50.0, 149.0, 0.0, -249.0, 0.0])
    # the vertices went to lat/lon and back: inside to well under a millimetre
    assert area.contains(north, east).tolist() == [True, True, False, True, False]
    assert np.allclose(area.rings_ned[0][0], [-100.0, -250.0], atol=1e-6)


def test_a_kml_polygon_with_a_hole_equals_its_geojson() -> None:
    outer, inner = square(0.0, 0.0, 500.0), square(0.0, 0.0, 100.0)
    from_kml = read_area(kml(outer, inner), "z.kml", SITE)
    doc = {"type": "Polygon", "coordinates": [outer, inner]}
    from_json = read_area(json.dumps(doc).encode(), "z.geojson", SITE)
    pts_n = np.array([0.0, 300.0, 90.0, 600.0])
    pts_e = np.array([0.0, 0.0, 90.0, 0.0])
    expected = [False, True, False, False]  # the hole is not inside
    assert from_kml.contains(pts_n, pts_e).tolist() == expected
    assert from_json.contains(pts_n, pts_e).tolist() == expected
    assert from_kml.geometry.equals(from_json.geometry)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"hello", "expected a GeoJSON object or a KML document"),
        (b'{"type": "Point", "coordinates": [8, 47]}', "expected a FeatureCollection"),
        (b'{"type": "Polygon", "coordinates": [[[8, 47], [8, 47], [8, 47]]]}', "at least 3"),
        (
            b'{"type": "Polygon", "coordinates": [[[8, 97], [8.1, 47], [8, 47.1], [8, 97]]]}',
            "latitude 97",
        ),
        (b"<kml><Placemark/></kml>", "expected at least one polygon"),
        (b'<!DOCTYPE x [<!ENTITY a "b">]><kml/>', "DTD or entities"),
        (b'{"type": "FeatureCollection"', "not valid JSON"),
    ],
)
def test_a_bad_polygon_file_is_a_one_line_error_naming_it(data: bytes, message: str) -> None:
    with pytest.raises(PolygonFileError, match=message) as info:
        read_area(data, "dz.geojson", SITE)
    assert str(info.value).startswith("dz.geojson: ")
    assert "\n" not in str(info.value)


def test_a_self_crossing_polygon_is_an_error() -> None:
    bow = ring_deg([0.0, 100.0, 0.0, 100.0], [0.0, 100.0, 100.0, 0.0])
    with pytest.raises(PolygonFileError, match="a polygon is not valid"):
        read_area(geojson(bow), "bow.geojson", SITE)


def test_the_summary_counts_each_area_with_the_wilson_interval() -> None:
    zone = DropZone(
        boundary=read_area(geojson(square(0.0, 0.0, 300.0)), "boundary.geojson", SITE),
        hazards=(
            read_area(geojson(square(200.0, 200.0, 50.0)), "road.geojson", SITE),
            read_area(geojson(square(-200.0, 0.0, 60.0)), "shed.kml", SITE),
        ),
    )
    # 10 drops: 6 inside and clear, 1 on the road, 1 in the shed, 1 outside, 1 not landed
    north = [0, 10, -10, 50, 100, -100, 200, -200, 400, np.nan]
    east = [0, 10, -10, 50, -100, 100, 200, 0, 0, np.nan]
    status = ["landed"] * 9 + ["timeout"]
    impacts = pd.DataFrame({"status": status, "impact_north_m": north, "impact_east_m": east})
    s = drop_zone_summary(zone, impacts)
    assert (s.drops, s.landed) == (10, 9)
    assert s.inside.count == 8 and s.inside.drops == 10
    assert [h.count for h in s.hazards] == [1, 1]
    assert s.any_hazard.count == 2 and s.good.count == 6
    # Wilson score interval for 0 of n at 95 %: (0, z^2 / (n + z^2)), 0.390 for n = 6
    # (Brown, Cai & DasGupta 2001, Statist. Sci. 16, eq. 4, at x = 0)
    none = drop_zone_summary(
        DropZone(boundary=zone.hazards[0]), impacts.iloc[:6].reset_index(drop=True)
    )
    assert none.inside.count == 0 and abs(none.inside.low) < 1e-12
    assert abs(drop_zone_summary(zone, impacts.iloc[:0]).inside.high - 1.0) < 1e-12
    z = 1.959963984540054
    assert abs(none.inside.high - z * z / (6 + z * z)) < 1e-12
    lines = s.lines()
    assert lines[0].startswith("p(inside the boundary) = 0.800 (95% CI ")
    assert lines[1].startswith("p(in hazard road.geojson) = 0.100")
    assert lines[-1] == "(1 of 10 drops did not land: inside nothing)"


def test_without_shapely_a_polygon_file_is_a_one_line_error_naming_the_extra(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setitem(sys.modules, "shapely", None)  # import shapely raises ImportError
    with pytest.raises(PolygonFileError) as info:
        read_area(geojson(square(0.0, 0.0, 100.0)), "b.geojson", SITE)
    assert str(info.value) == (
        "b.geojson: drop-zone polygons need shapely: install dropsim's terrain extra: "
        "pip install 'dropsim[terrain]'"
    )
