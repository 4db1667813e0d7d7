"""A scenario with a terrain file, a drop-zone boundary and two hazards, end to end through
the CLI (issue 26, "done means"): it runs, ``dropsim cep`` reports p inside and p in each
hazard, the map has the polygons, ``dropsim plan --criterion dz`` plans for them, and the
files are the campaign's input files (digest and copy). The shipped example is
scenarios/example_site_dz.yaml (benchmarks/example_site_terrain.py writes its files)."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from _support import ROOT
from matplotlib.path import Path as MplPath
from typer.testing import CliRunner

from dropsim.campaign.dz import drop_zone_summary, target_frame_zone
from dropsim.cli import app
from dropsim.frames import target_to_ned
from dropsim.io.campaign_folder import read_input_copies
from dropsim.io.scenario_reader import load_scenario

EXAMPLE = ROOT / "scenarios" / "example_site_dz.yaml"
runner = CliRunner()


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("dz") / "run"
    res = runner.invoke(
        app, ["run", str(EXAMPLE), "--drops", "12", "--jobs", "1", "--out", str(out)]
    )
    assert res.exit_code == 0, res.stderr
    return out


@pytest.mark.slow
def test_the_drops_end_on_the_terrain_and_the_table_says_its_elevation(campaign: Path) -> None:
    sc = load_scenario(EXAMPLE)
    terrain = sc.nominal.terrain
    assert terrain is not None
    df = pd.read_parquet(campaign / "impacts.parquet")
    assert (df["status"] == "landed").all()
    ground = sc.nominal.ground_elevation_m + terrain.heights(
        df["impact_north_m"].to_numpy(), df["impact_east_m"].to_numpy()
    )
    assert np.array_equal(df["impact_ground_elevation_m"].to_numpy(), ground)
    # the ground is the terrain's under the target (no target.elevation_m in the scenario)
    at_target = terrain.height_at(sc.nominal.target_north_m, sc.nominal.target_east_m)
    assert abs(at_target) < 1e-9  # round-off of the subtraction
    assert 420.0 < sc.nominal.ground_elevation_m < 425.0


@pytest.mark.slow
def test_cep_reports_p_inside_and_in_each_hazard(campaign: Path) -> None:
    res = runner.invoke(app, ["cep", str(campaign)])
    assert res.exit_code == 0, res.stderr
    lines = res.stdout.splitlines()
    zone = load_scenario(EXAMPLE).drop_zone
    assert zone is not None
    s = drop_zone_summary(zone, pd.read_parquet(campaign / "impacts.parquet"))
    assert s.lines() == lines[-len(s.lines()) :]
    assert any(ln.startswith("p(inside the boundary) = ") for ln in lines)
    hazards = [ln for ln in lines if ln.startswith("p(in hazard ")]
    assert [h.split(")")[0] for h in hazards] == [
        "p(in hazard dz/example_site_road.geojson",
        "p(in hazard dz/example_site_shed.kml",
    ]


@pytest.mark.slow
def test_the_files_are_the_campaigns_input_files(campaign: Path) -> None:
    copies = read_input_copies(campaign)
    assert copies is not None
    named = {f.key: f.name for f in copies.files}
    assert named["site.terrain"] == "terrain/example_site_terrain.csv"
    assert named["dz.boundary"] == "dz/example_site_boundary.geojson"
    assert named["dz.hazards[1]"] == "dz/example_site_shed.kml"
    # cep reads the polygons from the folder's copies, not from the scenario's folder
    moved = campaign.parent / "moved"
    shutil.copytree(campaign, moved)
    res = runner.invoke(app, ["cep", str(moved)])
    assert res.exit_code == 0 and "p(in hazard dz/example_site_shed.kml)" in res.stdout


@pytest.mark.slow
def test_the_map_draws_the_boundary_and_the_hazards(campaign: Path) -> None:
    path = campaign / "map.geojson"
    res = runner.invoke(app, ["export", str(campaign), "--geojson", str(path)])
    assert res.exit_code == 0, res.stderr
    doc = json.loads(path.read_text())
    dz = [f for f in doc["features"] if f["properties"].get("folder") == "drop zone"]
    assert [f["properties"]["kind"] for f in dz] == ["dz_boundary", "dz_hazard", "dz_hazard"]
    assert all(f["geometry"]["type"] == "Polygon" for f in dz)
    assert dz[0]["properties"]["line"].startswith("p(inside the boundary) = ")


@pytest.mark.slow
def test_the_cep_plot_draws_the_drop_zone_in_the_tables_target_frame(
    campaign: Path, tmp_path: Path
) -> None:
    plot = tmp_path / "cep.svg"
    res = runner.invoke(app, ["cep", str(campaign), "--plot", str(plot)])
    assert res.exit_code == 0, res.stderr
    ids = {e.get("id") for e in ET.parse(plot).iter()}
    assert {"dz_boundary_0", "dz_hazard_0_0", "dz_hazard_1_0"} <= ids
    # the rings are in the frame of the table's misses: an impact is inside the boundary
    # drawn in that frame exactly where the polygon geometry puts it inside in NED
    sc = load_scenario(EXAMPLE)
    zone, nom = sc.drop_zone, sc.nominal
    assert zone is not None
    boundary, hazards = target_frame_zone(
        zone, nom.target_north_m, nom.target_east_m, nom.assumed_wind_towards_rad
    )
    assert [h[0] for h in hazards] == [f"hazard {h.name}" for h in zone.hazards]
    df = pd.read_parquet(campaign / "impacts.parquet")
    misses = df[["miss_downwind_m", "miss_crosswind_m"]].to_numpy()
    drawn = MplPath(boundary[0]).contains_points(misses)
    inside = zone.boundary.contains(df["impact_north_m"].to_numpy(), df["impact_east_m"].to_numpy())
    assert np.array_equal(drawn, inside)
    for ring_xy, ring_ned in zip(boundary, zone.boundary.rings_ned, strict=True):
        north, east = target_to_ned(
            ring_xy[:, 0], ring_xy[:, 1], nom.target_north_m, nom.target_east_m,
            nom.assumed_wind_towards_rad,
        )  # fmt: skip
        assert np.allclose(np.column_stack([north, east]), ring_ned, rtol=0, atol=1e-9)


@pytest.mark.slow
def test_plan_with_the_dz_criterion(tmp_path: Path) -> None:
    out = tmp_path / "plan"
    args = ["plan", str(EXAMPLE), "--criterion", "dz", "--probability", "0.8"]
    args += ["--drops-per-point", "10", "--resolution-m", "1000", "--max-drops", "30"]
    args += ["--no-unguided", "--jobs", "1", "--out", str(out), "-q"]
    res = runner.invoke(app, args)
    assert res.exit_code in (0, 4), res.stderr  # 4: stopped at --max-drops (a small budget)
    assert "inside the DZ, clear  P = 0.8" in res.stdout
    doc = json.loads((out / "plan.json").read_text())
    assert doc["settings"]["criterion"] == "dz"
    # each point's successes are its drops inside the boundary and clear of every hazard
    zone = load_scenario(EXAMPLE).drop_zone
    assert zone is not None
    table = pd.read_parquet(out / "plan.parquet")
    assert len(table) >= 1
    for row in table.to_dict("records"):
        df = pd.read_parquet(out / "points" / row["point"] / "impacts.parquet")
        assert row["within"] == drop_zone_summary(zone, df.iloc[: row["drops"]]).good.count


def test_criterion_dz_without_a_drop_zone_is_a_one_line_error(tmp_path: Path) -> None:
    out = tmp_path / "plan"
    path = ROOT / "scenarios" / "example_site.yaml"
    res = runner.invoke(app, ["plan", str(path), "--criterion", "dz", "--out", str(out)])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "criterion: 'dz' plans for a drop zone" in lines[0], lines
    assert not out.exists()  # refused before the plan's folder is made


def test_an_unknown_criterion_is_a_one_line_error() -> None:
    res = runner.invoke(app, ["plan", str(EXAMPLE), "--criterion", "circle"])
    assert res.exit_code == 2
    assert res.stderr.strip() == (
        "dropsim: error: --criterion: expected 'radius' or 'dz', got 'circle'"
    )


def test_a_dz_without_a_site_and_a_missing_file_are_one_line_errors(tmp_path: Path) -> None:
    base = EXAMPLE.read_text()
    no_site = base.replace("  terrain: terrain/example_site_terrain.csv\n", "")
    no_site = no_site.replace(
        "site:\n  latitude_deg: 47.0\n  longitude_deg: 8.0\n  elevation_m: 420.0\n", ""
    )
    no_site = no_site.replace(
        "target: {latitude_deg: 47.0107934, longitude_deg: 7.9960550}",
        "target: {north_m: 1200.0, east_m: -300.0}",
    )
    path = tmp_path / "no_site.yaml"
    path.write_text(no_site)
    shutil.copytree(ROOT / "scenarios" / "dz", tmp_path / "dz")
    shutil.copytree(ROOT / "scenarios" / "soundings", tmp_path / "soundings")
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2
    assert res.stderr.strip().endswith(
        "dz: drop-zone polygons are in latitude and longitude: they need a site (site:)"
    )
    missing = tmp_path / "missing.yaml"
    missing.write_text(base.replace("dz/example_site_shed.kml", "dz/nowhere.kml"))
    shutil.copytree(ROOT / "scenarios" / "terrain", tmp_path / "terrain")
    res = runner.invoke(app, ["validate", str(missing)])
    assert res.exit_code == 2
    assert "dz.hazards[1]: polygon file" in res.stderr and "file not found" in res.stderr


@pytest.mark.slow
def test_the_report_has_the_drop_zone_section(campaign: Path) -> None:
    from dropsim.report import build_report

    text = build_report(campaign)
    assert "<h2>Drop zone</h2>" in text
    assert "p(in hazard dz/example_site_shed.kml) = " in text
    assert 'alt="impacts on the drop zone"' in text


def test_a_target_elevation_off_the_terrain_is_warned_about(tmp_path: Path) -> None:
    from dropsim.io.plausibility import check_scenario

    for sub in ("dz", "terrain", "soundings"):
        shutil.copytree(ROOT / "scenarios" / sub, tmp_path / sub)
    text = EXAMPLE.read_text().replace(
        "longitude_deg: 7.9960550}", "longitude_deg: 7.9960550, elevation_m: 430.0}"
    )
    (tmp_path / "off.yaml").write_text(text)
    warnings = [str(w) for w in check_scenario(load_scenario(tmp_path / "off.yaml"))]
    assert any(
        w.startswith("target.elevation_m: 430 m, 8.8 m above the terrain under the target")
        for w in warnings
    ), warnings
    assert check_scenario(load_scenario(EXAMPLE)) == []  # the terrain's own: no warning


def test_a_geotiff_terrain_is_a_binary_input_file_read_back_from_its_copy(tmp_path: Path) -> None:
    """site.terrain naming a GeoTIFF: read through the input files as bytes, its digest
    recorded, and the resolved scenario rebuilt from the campaign folder's copy."""
    from _support.terrain import geotiff, north_up

    from dropsim.io.campaign_folder import write_input_copies
    from dropsim.io.scenario_identity import scenario_from_stored_text
    from dropsim.io.scenario_writer import scenario_to_text

    # a plane 421 m + 1 % northwards (the sounding starts at 420 m) over the example's area
    lons, lats = np.linspace(7.90, 8.02, 121), np.linspace(47.04, 46.97, 71)
    rows = 421.0 + 0.01 * (lats[:, None] - 47.0107934) * 111_200.0 + 0.0 * lons[None, :]
    data = geotiff("EPSG:4326", north_up(7.90 - 0.0005, 47.04 + 0.0005, 0.001, 0.001), rows)
    for sub in ("dz", "soundings"):
        shutil.copytree(ROOT / "scenarios" / sub, tmp_path / sub)
    (tmp_path / "dem.tif").write_bytes(data)
    text = EXAMPLE.read_text().replace("terrain/example_site_terrain.csv", "dem.tif")
    (tmp_path / "tif.yaml").write_text(text)
    sc = load_scenario(tmp_path / "tif.yaml")
    assert sc.nominal.terrain is not None
    assert abs(sc.nominal.ground_elevation_m - 421.0) < 0.05  # the plane under the target
    (f,) = [f for f in sc.input_files if f.key == "site.terrain"]
    assert f.name == "dem.tif" and f.size_bytes == len(data)
    folder = tmp_path / "campaign"
    folder.mkdir()
    write_input_copies(folder, sc.input_files)
    (tmp_path / "dem.tif").unlink()  # the copy is what is read back
    again = scenario_from_stored_text(
        scenario_to_text(sc), str(folder), copies=read_input_copies(folder)
    )
    assert again.nominal.terrain == sc.nominal.terrain
    assert again.nominal.ground_elevation_m == sc.nominal.ground_elevation_m
