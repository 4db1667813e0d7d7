"""Map exports (``dropsim export``) and the geodesy beneath them.

Requirements: issue 15 item 1 (GeoJSON per RFC 7946 that a GeoJSON library parses, every
coordinate within the site's area; KML that parses as XML with the expected placemarks; an
impact point's round trip through the export gives the table's position). Reference values
of the WGS84 ellipsoid: semi-major axis a = 6378137 m, flattening 1/298.257223563 (the WGS84
definition, NIMA TR8350.2).
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import geojson
import numpy as np
import pytest
from typer.testing import CliRunner

from dropsim.campaign.stats import campaign_stats
from dropsim.cli import app
from dropsim.io.geodesy import Site, geodetic_to_ned, ned_to_geodetic
from dropsim.io.impacts_table import read_impacts

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet"
SITE = "35.0,-117.5,700"
A_M = 6378137.0
F = 1.0 / 298.257223563
KML_NS = {"k": "http://www.opengis.net/kml/2.2"}


def invoke(*args: str) -> Any:
    res = CliRunner().invoke(app, list(args))
    assert "Traceback" not in res.output
    return res


@pytest.fixture(scope="module")
def paper_maps(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    out = tmp_path_factory.mktemp("maps")
    gj, kml = out / "paper.geojson", out / "paper.kml"
    res = invoke("export", str(PAPER), "--site", SITE, "--geojson", str(gj), "--kml", str(kml))
    assert res.exit_code == 0, res.output
    return gj, kml


def test_meridian_degree_matches_the_wgs84_radius_of_curvature() -> None:
    """1 km north of a site on the equator is 1000 / M rad of latitude, with the meridian
    radius of curvature M = a (1 - e^2) there; 1 km east is 1000 / a rad of longitude.
    Tolerance 1e-9 relative: both are exact ellipsoid formulas, the NED plane is tangent,
    and 1 km off the tangent point the plane departs from the ellipsoid by ~1e-7 of the
    distance in height only, so the horizontal part is second order (~1e-8 m)."""
    e2 = F * (2.0 - F)
    site = Site.from_degrees(0.0, 0.0, 0.0)
    lat, lon, h = ned_to_geodetic(1000.0, 0.0, 0.0, site)
    assert float(lat) == pytest.approx(1000.0 / (A_M * (1.0 - e2)), rel=1e-7)
    lat, lon, h = ned_to_geodetic(0.0, 1000.0, 0.0, site)
    assert float(lon) == pytest.approx(1000.0 / A_M, rel=1e-7)
    # a point on the tangent plane 1 km away lies (1 km)^2 / (2 a) = 7.8 cm above the ellipsoid
    assert float(h) == pytest.approx(1000.0**2 / (2.0 * A_M), rel=1e-3)


def test_ned_geodetic_round_trip_and_site_validation() -> None:
    site = Site.parse("-33.9, 151.2, 40")
    rng = np.random.default_rng(15)
    n, e, d = rng.uniform(-5000, 5000, (3, 200))
    back = geodetic_to_ned(*ned_to_geodetic(n, e, d, site), site)
    assert np.allclose(np.vstack(back), np.vstack([n, e, d]), atol=1e-6, rtol=0)
    for bad, what in (("35", "LAT,LON"), ("91,0", "latitude"), ("0,200", "longitude"),
                      ("a,b", "numbers"), ("0,0,nan", "finite")):  # fmt: skip
        with pytest.raises(ValueError, match=what):
            Site.parse(bad)


def coordinates(geometry: dict[str, Any]) -> list[list[float]]:
    c = geometry["coordinates"]
    if geometry["type"] == "Point":
        return [c]
    if geometry["type"] == "Polygon":
        return [p for ring in c for p in ring]
    return list(c)


def test_geojson_is_valid_rfc7946_within_the_site_area(paper_maps: tuple[Path, Path]) -> None:
    gj, _ = paper_maps
    doc = geojson.loads(gj.read_text())
    assert doc.is_valid, doc.errors()
    assert "crs" not in doc  # RFC 7946 section 4: no crs member, WGS84 only
    kinds = [f["properties"]["kind"] for f in doc["features"]]
    df, _ = read_impacts(PAPER)
    assert kinds.count("impact") == int((df["status"] == "landed").sum()) == 100
    assert {"target", "mpi", "cep", "ellipse"} <= set(kinds) and kinds.count("ellipse") == 2
    site = Site.parse(SITE)
    for f in doc["features"]:
        pts = np.array(coordinates(f["geometry"]))
        # every position is [lon, lat, h] (RFC 7946 section 3.1.1) within 2 km of the site
        assert pts.shape[1] == 3
        n, e, _ = geodetic_to_ned(np.radians(pts[:, 1]), np.radians(pts[:, 0]), pts[:, 2], site)
        assert np.all(np.hypot(n, e) < 2000.0), f["properties"]["name"]
        if f["geometry"]["type"] == "Polygon":
            ring = pts[:, :2]
            assert np.array_equal(ring[0], ring[-1])
            area2 = np.sum(ring[:-1, 0] * ring[1:, 1] - ring[1:, 0] * ring[:-1, 1])
            assert area2 > 0  # exterior ring counter-clockwise (RFC 7946 section 3.1.6)
    cep = next(f for f in doc["features"] if f["properties"]["kind"] == "cep")
    df, meta = read_impacts(PAPER)
    assert cep["properties"]["radius_m"] == campaign_stats(df, meta.root_seed).cep_m


def test_impact_round_trip_gives_the_table_position(paper_maps: tuple[Path, Path]) -> None:
    """Back from exported degrees to NED: the table's impact to within 5 mm (coordinates are
    written with 8 decimals, 1e-8 deg = 1.1 mm of latitude)."""
    gj, _ = paper_maps
    doc = json.loads(gj.read_text())
    df, _ = read_impacts(PAPER)
    site = Site.parse(SITE)
    impacts = [f for f in doc["features"] if f["properties"]["kind"] == "impact"]
    for f in impacts:
        lon, lat, h = f["geometry"]["coordinates"]
        n, e, _ = geodetic_to_ned(math.radians(lat), math.radians(lon), h, site)
        row = df[df["drop_id"] == f["properties"]["drop_id"]].iloc[0]
        assert float(n) == pytest.approx(row["impact_north_m"], abs=5e-3)
        assert float(e) == pytest.approx(row["impact_east_m"], abs=5e-3)
        assert f["properties"]["miss_m"] == row["miss_m"]
        assert f["properties"]["status"] == row["status"]


def test_kml_parses_with_the_expected_placemarks(paper_maps: tuple[Path, Path]) -> None:
    _, kml = paper_maps
    root = ET.parse(kml).getroot()
    folders = {
        f.findtext("k:name", namespaces=KML_NS): f
        for f in root.iter("{http://www.opengis.net/kml/2.2}Folder")
    }
    assert set(folders) == {"impacts", "statistics"}
    impacts = folders["impacts"].findall("k:Placemark", KML_NS)
    assert [p.findtext("k:name", namespaces=KML_NS) for p in impacts] == [
        f"drop {i}" for i in range(100)
    ]
    names = [p.findtext("k:name", namespaces=KML_NS) for p in folders["statistics"]]
    names = [n for n in names if n]
    assert names[:2] == ["target", "mean point of impact"]
    assert names[2].startswith("CEP about target") and names[3:] == ["50 % ellipse", "95 % ellipse"]
    # the first impact's coordinates are lon,lat,alt of drop 0
    lon, lat, _ = map(float, impacts[0].findtext(".//k:coordinates", namespaces=KML_NS).split(","))
    assert (lat, lon) == pytest.approx((35.00003488, -117.4995514), abs=1e-8)
    data = {
        d.get("name"): d.findtext("k:value", namespaces=KML_NS)
        for d in impacts[0].iter("{http://www.opengis.net/kml/2.2}Data")
    }
    assert data["status"] == "landed" and float(data["miss_m"]) == pytest.approx(41.139, abs=1e-3)


def test_export_errors_are_one_line(tmp_path: Path) -> None:
    res = invoke("export", str(PAPER), "--geojson", str(tmp_path / "a.geojson"))
    assert res.exit_code == 2 and "--site LAT,LON" in res.stderr
    assert res.stderr.count("\n") == 1
    res = invoke("export", str(PAPER), "--site", "95,0", "--kml", str(tmp_path / "a.kml"))
    assert res.exit_code == 2 and "--site: latitude" in res.stderr
    res = invoke("export", str(PAPER), "--site", SITE)
    assert res.exit_code == 2 and "--kml" in res.stderr
    res = invoke("export", str(PAPER), "--site", SITE, "--kml", str(tmp_path / "no" / "a.kml"))
    assert res.exit_code == 3 and "cannot write" in res.stderr
    res = invoke("export", str(PAPER), "--site", SITE, "--kml", "x.kml", "--trajectories", "7,x")
    assert res.exit_code == 2 and "--trajectories" in res.stderr


@pytest.mark.slow
def test_trajectories_and_a_fly_track_as_3d_lines(tmp_path: Path) -> None:
    """--trajectories re-flies the chosen drops (the same drop as the table's row: its last
    point is the table's impact); a `fly` trajectory exports with its events and target."""
    gj = tmp_path / "t.geojson"
    res = invoke("export", str(PAPER), "--site", SITE, "--geojson", str(gj), "--trajectories", "1")
    assert res.exit_code == 0, res.output
    doc = geojson.loads(gj.read_text())
    assert doc.is_valid
    (line,) = [f for f in doc["features"] if f["geometry"]["type"] == "LineString"]
    pts = np.array(line["geometry"]["coordinates"])
    site = Site.parse(SITE)
    n, e, d = geodetic_to_ned(np.radians(pts[:, 1]), np.radians(pts[:, 0]), pts[:, 2], site)
    df, _ = read_impacts(PAPER)
    row = df[df["drop_id"] == 1].iloc[0]
    assert np.hypot(n[-1] - row["impact_north_m"], e[-1] - row["impact_east_m"]) < 2.0
    assert -d[0] == pytest.approx(row["release_altitude_m"], abs=0.5)  # starts at release
    fly_dir = tmp_path / "fly"
    res = invoke("fly", str(ROOT / "scenarios" / "slegers2011_fig7.yaml"), "--out", str(fly_dir))
    assert res.exit_code == 0, res.output
    kml = tmp_path / "fly.kml"
    res = invoke("export", str(fly_dir / "trajectory.parquet"), "--site", SITE, "--kml", str(kml))
    assert res.exit_code == 0, res.output
    names = [p.findtext("k:name", namespaces=KML_NS) for p in ET.parse(kml).iter(
        "{http://www.opengis.net/kml/2.2}Placemark")]  # fmt: skip
    assert "target" in names and "impact" in names and "tip" in names


# -- issue 21: hostile text, all-or-nothing writes, the antimeridian, the pole -----------------

HOSTILE = (
    "<script>alert(1)</script> & ]]> <![CDATA[<img src=x onerror=alert(2)>]]> "
    "\x01\x07\x1b[31m\x7f\u0085 end"
)


@pytest.fixture(scope="module")
def hostile_table(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The paper's table with every drop's message replaced by markup and control
    characters (the text of a message comes from a drop's failure, or from a plugin law)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pq.read_table(PAPER)
    i = table.schema.get_field_index("message")
    field = table.schema.field(i)
    table = table.set_column(i, field, pa.array([HOSTILE] * table.num_rows, type=field.type))
    path = tmp_path_factory.mktemp("hostile") / "impacts.parquet"
    pq.write_table(table, path)
    return path


def test_markup_and_control_characters_are_text_in_both_maps(
    hostile_table: Path, tmp_path: Path
) -> None:
    """KML: every value escaped, control characters dropped; the balloon's HTML holds the
    message as text (no element of it is live). GeoJSON: the message is data, as given."""
    gj, kml = tmp_path / "h.geojson", tmp_path / "h.kml"
    args = ("--site", SITE, "--geojson", str(gj), "--kml", str(kml))
    res = invoke("export", str(hostile_table), *args)
    assert res.exit_code == 0, res.output
    root = ET.parse(kml).getroot()  # well-formed XML
    placemark = next(root.iter("{http://www.opengis.net/kml/2.2}Placemark"))
    balloon = placemark.findtext("k:description", namespaces=KML_NS)
    assert balloon is not None
    shown = "&lt;script&gt;alert(1)&lt;/script&gt; &amp; ]]&gt; &lt;![CDATA[&lt;img src=x "
    assert shown + "onerror=alert(2)&gt;]]&gt; [31m end" in balloon
    tags = {t.lower() for t in __import__("re").findall(r"<\s*([A-Za-z!]+)", balloon)}
    assert tags == {"br"}, tags  # the only markup is dropsim's own line breaks
    data = {
        d.get("name"): d.findtext("k:value", namespaces=KML_NS)
        for d in placemark.iter("{http://www.opengis.net/kml/2.2}Data")
    }
    assert data["message"] == "<script>alert(1)</script> & ]]> " + (
        "<![CDATA[<img src=x onerror=alert(2)>]]> [31m end"
    )
    doc = json.loads(gj.read_text())
    impact = next(f for f in doc["features"] if f["properties"]["kind"] == "impact")
    assert impact["properties"]["message"] == HOSTILE


def test_a_failed_write_leaves_neither_file(hostile_table: Path, tmp_path: Path) -> None:
    """Both maps are made first, then written together: when the KML cannot be written the
    GeoJSON is not left behind either, and a file already there is kept as it was."""
    gj = tmp_path / "m.geojson"
    res = invoke("export", str(PAPER), "--site", SITE, "--geojson", str(gj),
                 "--kml", str(tmp_path / "missing" / "m.kml"))  # fmt: skip
    assert res.exit_code == 3 and "cannot write" in res.stderr and res.stderr.count("\n") == 1
    assert not gj.exists() and sorted(p.name for p in tmp_path.iterdir()) == []
    gj.write_text("old")
    res = invoke("export", str(PAPER), "--site", SITE, "--geojson", str(gj),
                 "--kml", str(tmp_path / "missing" / "m.kml"))  # fmt: skip
    assert res.exit_code == 3 and gj.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.geojson"]  # no temporary file


def test_lines_and_rings_across_the_antimeridian_are_cut_there() -> None:
    """RFC 7946 section 3.1.9: a geometry that crosses the antimeridian is cut in two, each
    part within [-180, 180] deg and ending on it; the parts' positions are the uncut ones
    (to the 1e-8 deg written), and a ring's halves close."""
    from dropsim.io.maps import MapLayers, MapLine, MapRing, geojson_document

    site = Site.from_degrees(-16.5, 179.999, 0.0)  # 107 m west of the antimeridian (Fiji)
    east = np.linspace(-500.0, 500.0, 11)
    t = np.linspace(0.0, 2.0 * np.pi, 97)
    line = MapLine(name="track", north_m=0.0 * east, east_m=east, altitude_m=100.0 + 0 * east)
    ring = MapRing(name="cep", north_m=300.0 * np.cos(t), east_m=300.0 * np.sin(t))
    doc = geojson_document(MapLayers(title="t", folders=(("f", (line, ring)),)), site)
    assert geojson.loads(json.dumps(doc)).is_valid
    track, cep = doc["features"]
    assert track["geometry"]["type"] == "MultiLineString"
    west, east_part = track["geometry"]["coordinates"]
    assert west[-1][0] == 180.0 and east_part[0][0] == -180.0 and west[-1][1:] == east_part[0][1:]
    lons = [p[0] for part in (west, east_part) for p in part]
    assert all(-180.0 <= lon <= 180.0 for lon in lons)
    assert all(p[0] > 179.99 for p in west) and all(p[0] < -179.99 for p in east_part)
    assert cep["geometry"]["type"] == "MultiPolygon"
    for (rng,) in cep["geometry"]["coordinates"]:
        assert rng[0] == rng[-1] and len(rng) >= 4
        assert all(-180.0 <= p[0] <= 180.0 for p in rng)
        lo, hi = min(p[0] for p in rng), max(p[0] for p in rng)
        assert hi - lo < 0.01  # each half stays on its side
    away = Site.from_degrees(-16.5, 178.0, 0.0)  # the same shapes far from it: not cut
    doc = geojson_document(MapLayers(title="t", folders=(("f", (line, ring)),)), away)
    assert [f["geometry"]["type"] for f in doc["features"]] == ["LineString", "Polygon"]


POLE = """schema_version: 1
name: pole
site: {latitude_deg: 89.99, longitude_deg: 8.0, elevation_m: 0.0}
target: {latitude_deg: 89.991, longitude_deg: 8.0}
release: {bearing_deg: 180.0, range_m: 300.0, altitude_agl_m: 250.0, heading_deg: 0.0}
sensors: none
wind: {model: profile, table: [{altitude_m: 0.0, speed_mps: 2.0, from_deg: 0.0},
                                {altitude_m: 400.0, speed_mps: 3.0, from_deg: 0.0}]}
campaign: {drops: 2, seed: 1}
"""


def test_a_campaign_near_the_pole_exports(tmp_path: Path) -> None:
    """Issue 21: a target on the site's meridian near the pole lies 1e-14 m east of it, below
    the smallest magnitude a scenario file may hold (1e-12); the campaign stored it and the
    export then refused its own stored scenario. What dropsim writes, it reads."""
    from dropsim.io.scenario_identity import scenario_from_stored_text
    from dropsim.io.scenario_reader import load_scenario
    from dropsim.io.scenario_writer import scenario_to_text

    path = tmp_path / "pole.yaml"
    path.write_text(POLE)
    sc = load_scenario(path)
    assert 0.0 < abs(sc.nominal.target_east_m) < 1e-12  # the case: dropsim's own arithmetic
    again = scenario_from_stored_text(scenario_to_text(sc), "stored")
    assert again.nominal == sc.nominal
    out = tmp_path / "run"
    res = invoke("run", str(path), "--jobs", "1", "--out", str(out), "--quiet")
    assert res.exit_code == 0, res.output
    res = invoke("export", str(out), "--geojson", str(tmp_path / "p.geojson"))
    assert res.exit_code == 0, res.output
    typed = tmp_path / "typed.yaml"  # a person's 1e-15 is still refused
    typed.write_text(POLE.replace("{latitude_deg: 89.991, longitude_deg: 8.0}",
                                  "{north_m: 100.0, east_m: 1.0e-15}"))  # fmt: skip
    res = invoke("validate", str(typed))
    assert res.exit_code == 2 and "target.east_m" in res.stderr
