"""Issue 14: a release plan's launch acceptability region as a polygon in the map exports
(``dropsim export PLAN_DIR --scenario S``, docs/guide/plan.md#on-a-map). Uses the committed
plan of ``results/slegers2011_montecarlo_plan`` (no drop is flown)."""

from __future__ import annotations

import json
import math
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import geojson
import numpy as np
import pytest
from _support import ROOT
from typer.testing import CliRunner

from dropsim.cli import app
from dropsim.io.geodesy import Site, geodetic_to_ned

PLAN = ROOT / "results" / "slegers2011_montecarlo_plan"
SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
SITE = "33.8,-106.4,1300"
runner = CliRunner()


def _no_nan(constant: str) -> float:
    raise AssertionError(f"plan.json holds {constant}, which strict JSON has not")


def test_the_lar_is_a_closed_counter_clockwise_polygon_on_the_plans_boundary(
    tmp_path: Path,
) -> None:
    """Each vertex of the exported polygons, converted back to the site's NED frame, is the
    plan's outline to 1 mm (the export rounds to 1e-8 deg, about 1 mm); the rings are closed,
    the outer ones counter-clockwise and the holes clockwise (RFC 7946 section 3.1.6); the
    bound searched is drawn too; the CARP carries its p and CI."""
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
    site = Site.from_degrees(33.8, -106.4, 1300.0)

    def ned(ring: list[list[float]]) -> tuple[np.ndarray, np.ndarray]:
        r = np.array(ring)
        n, e, _ = geodetic_to_ned(np.radians(r[:, 1]), np.radians(r[:, 0]), r[:, 2], site)
        return n, e

    def ccw(ring: list[list[float]]) -> bool:
        x, y = np.array(ring)[:, 0], np.array(ring)[:, 1]
        return bool(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]) > 0)

    features = [f for f in doc["features"] if f["geometry"]["type"] == "Polygon"]
    lars = [f for f in features if f["properties"]["kind"] == "ring"]
    assert len(lars) == guided["n_regions"] == len(guided["polygons"]) >= 1
    assert all(f["properties"]["mode"] == "guided" for f in lars)  # the unguided LAR is empty
    for feature, poly in zip(lars, guided["polygons"], strict=True):
        rings = feature["geometry"]["coordinates"]
        assert len(rings) == 1 + len(poly["holes"])
        for k, (ring, want) in enumerate(zip(rings, [poly, *poly["holes"]], strict=True)):
            assert tuple(ring[0]) == tuple(ring[-1]) and len(ring) == len(want["north_m"]) + 1
            assert ccw(ring) == (k == 0)
            n, e = ned(ring)
            found = [
                np.min(np.hypot(n - a, e - b))
                for a, b in zip(want["north_m"], want["east_m"], strict=True)
            ]
            assert max(found) < 1e-3
        assert feature["properties"]["area_m2"] == guided["area_m2"]
        assert feature["properties"]["release_altitude_agl_m"] == 700.0
        assert "release at 700 m AGL" in feature["properties"]["name"]
    # the bound: a circle of the plan's radius about its centre
    bounds = [f for f in features if f["properties"]["kind"] == "bound"]
    assert {f["properties"]["mode"] for f in bounds} == {"guided", "unguided"}
    gb = next(f for f in bounds if f["properties"]["mode"] == "guided")
    n, e = ned(gb["geometry"]["coordinates"][0])
    radius = np.hypot(n - guided["bound"]["centre_north_m"], e - guided["bound"]["centre_east_m"])
    assert radius == pytest.approx(guided["bound"]["radius_m"], abs=1e-3)
    assert gb["properties"]["explored_fraction"] == guided["explored_fraction"]
    carp = [f for f in doc["features"] if f["properties"]["name"].startswith("guided CARP")]
    assert len(carp) == 1 and carp[0]["properties"]["p"] == guided["carp"]["p"]
    assert carp[0]["properties"]["release_altitude_agl_m"] == 700.0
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
    assert len(outer) == len(lars) + len(bounds)
    inner = kml.findall(".//k:Polygon/k:innerBoundaryIs/k:LinearRing/k:coordinates", ns)
    assert len(inner) == sum(len(p["holes"]) for p in guided["polygons"])


def _copy(tmp_path: Path) -> Path:
    out = tmp_path / "plan"
    shutil.copytree(PLAN, out)
    return out


@pytest.mark.parametrize("edit", ["carp", "table", "version"])
def test_an_edited_or_older_plan_is_refused_in_one_line(tmp_path: Path, edit: str) -> None:
    """Issue 21: moving plan.json's CARP 40 km made `run --release-at carp --plan` release
    there. plan.json must equal the summary its table holds and name the table's digest;
    plans of version 1 are refused. Each is one line and exit 2, for run and for export."""
    out = _copy(tmp_path)
    path = out / "plan.json"
    doc = json.loads(path.read_text())
    if edit == "carp":
        doc["regions"]["guided"]["carp"]["north_m"] = 40000.0
        path.write_text(json.dumps(doc))
        want = "does not match the summary in plan.parquet"
    elif edit == "table":
        data = bytearray((out / "plan.parquet").read_bytes())
        data[len(data) // 2] ^= 0xFF
        (out / "plan.parquet").write_bytes(bytes(data))
        want = "does not match the digest in plan.json"
    else:
        doc["plan_version"] = 1
        path.write_text(json.dumps(doc))
        want = "a plan of version 1; this dropsim reads plan version 2 only"
    for args in (
        ["run", str(SCENARIO), "--release-at", "carp", "--plan", str(out), "--drops", "1",
         "--out", str(tmp_path / "run")],
        ["export", str(out), "--scenario", str(SCENARIO), "--site", SITE,
         "--kml", str(tmp_path / "x.kml")],
    ):  # fmt: skip
        res = runner.invoke(app, args)
        assert res.exit_code == 2, res.output
        lines = res.stderr.strip().splitlines()
        assert len(lines) == 1 and want in lines[0], lines
    assert not (tmp_path / "run").exists() and not (tmp_path / "x.kml").exists()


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
