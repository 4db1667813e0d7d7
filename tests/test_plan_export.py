"""Issue 14: a release plan's launch acceptability region as a polygon in the map exports
(``dropsim export PLAN_DIR --scenario S``, docs/guide/plan.md#on-a-map). Uses the committed
plan of ``results/slegers2011_montecarlo_plan`` (no drop is flown)."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import geojson
import numpy as np
from typer.testing import CliRunner

from dropsim.cli import app
from dropsim.io.geodesy import Site, geodetic_to_ned

ROOT = Path(__file__).resolve().parents[1]
PLAN = ROOT / "results" / "slegers2011_montecarlo_plan"
SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
SITE = "33.8,-106.4,1300"
runner = CliRunner()


def _no_nan(constant: str) -> float:
    raise AssertionError(f"plan.json holds {constant}, which strict JSON has not")


def test_the_lar_is_a_closed_counter_clockwise_polygon_on_the_plans_boundary(
    tmp_path: Path,
) -> None:
    """Each vertex of the exported polygon, converted back to the site's NED frame, is the
    plan's boundary point to 1 mm (the export rounds to 1e-8 deg, about 1 mm); the ring is
    closed and counter-clockwise (RFC 7946 section 3.1.6); the CARP carries its p and CI."""
    out = tmp_path / "plan.geojson"
    res = runner.invoke(
        app, ["export", str(PLAN), "--scenario", str(SCENARIO), "--site", SITE,
              "--geojson", str(out), "--kml", str(tmp_path / "plan.kml")],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert geojson.loads(out.read_text()).is_valid
    doc = json.loads(out.read_text())  # geojson's objects round coordinates to 6 decimals
    plan = json.loads((PLAN / "plan.json").read_text(), parse_constant=_no_nan)  # strict JSON
    guided = plan["regions"]["guided"]
    polygons = [f for f in doc["features"] if f["geometry"]["type"] == "Polygon"]
    assert len(polygons) == 1  # the unguided LAR of this plan is empty
    ring = np.array(polygons[0]["geometry"]["coordinates"][0])
    assert tuple(ring[0]) == tuple(ring[-1])
    lon, lat = np.radians(ring[:, 0]), np.radians(ring[:, 1])
    x, y = ring[:, 0], ring[:, 1]
    assert np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0  # counter-clockwise
    site = Site.from_degrees(33.8, -106.4, 1300.0)
    n, e, _ = geodetic_to_ned(lat, lon, ring[:, 2], site)
    bn, be = np.array(guided["boundary_north_m"]), np.array(guided["boundary_east_m"])
    found = [np.min(np.hypot(n - a, e - b)) for a, b in zip(bn, be, strict=True)]
    assert max(found) < 1e-3 and len(ring) == len(bn) + 1
    assert polygons[0]["properties"]["area_m2"] == guided["area_m2"]
    carp = [f for f in doc["features"] if f["properties"]["name"].startswith("guided CARP")]
    assert len(carp) == 1 and carp[0]["properties"]["p"] == guided["carp"]["p"]
    # drawn on the ground under the release points, the release altitude said (700 m AGL)
    assert carp[0]["properties"]["release_altitude_agl_m"] == 700.0
    assert polygons[0]["properties"]["release_altitude_agl_m"] == 700.0
    assert "release at 700 m AGL" in polygons[0]["properties"]["name"]
    cn, ce, _ = geodetic_to_ned(
        math.radians(carp[0]["geometry"]["coordinates"][1]),
        math.radians(carp[0]["geometry"]["coordinates"][0]),
        carp[0]["geometry"]["coordinates"][2],
        site,
    )
    assert math.hypot(cn - guided["carp"]["north_m"], ce - guided["carp"]["east_m"]) < 1e-3
    kml = ET.parse(tmp_path / "plan.kml").getroot()
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    outer = kml.findall(".//k:Polygon/k:outerBoundaryIs/k:LinearRing/k:coordinates", ns)
    assert len(outer) == 1 and len(outer[0].text.split()) == len(bn) + 1


def test_a_plan_needs_its_own_scenario(tmp_path: Path) -> None:
    out = str(tmp_path / "x.kml")
    res = runner.invoke(app, ["export", str(PLAN), "--site", SITE, "--kml", out])
    assert res.exit_code == 2 and "pass --scenario FILE" in res.output
    other = ROOT / "scenarios" / "slegers2011_fig7.yaml"
    res = runner.invoke(
        app, ["export", str(PLAN), "--scenario", str(other), "--site", SITE, "--kml", out]
    )
    assert res.exit_code == 2 and "is the plan of another scenario" in res.output
    impacts = ROOT / "results" / "slegers2011_montecarlo"
    res = runner.invoke(
        app, ["export", str(impacts), "--scenario", str(SCENARIO), "--site", SITE, "--kml", out]
    )
    assert res.exit_code == 2 and "only for the folder of a release plan" in res.output
