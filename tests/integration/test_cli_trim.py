"""`dropsim trim` and `dropsim fly` through the CLI (typer's CliRunner)."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
from _support import ROOT
from typer.testing import CliRunner

from dropsim.cli import app

runner = CliRunner()


def test_trim_prints_tables() -> None:
    result = runner.invoke(app, ["trim"])
    assert result.exit_code == 0, result.output
    out = result.output
    assert "6.625 m/s" in out  # docs/model/plant.md#trim Vh
    assert "28.41" in out  # docs/model/plant.md#steady-turns full-brake turn rate [deg/s]
    assert "A[1]" in out and "B[3]" in out


def test_trim_of_a_users_parafoil(tmp_path: Path) -> None:
    foil = tmp_path / "foil.yaml"
    foil.write_text("schema_version: 1\nbase: slegers2011_recalibrated\n")
    result = runner.invoke(app, ["trim", "--parafoil", str(foil)])
    assert result.exit_code == 0, result.output
    assert "6.820 m/s" in result.output  # docs/model/plant.md#recalibrated-variant


def test_trim_bad_parafoil_is_one_line(tmp_path: Path) -> None:
    foil = tmp_path / "foil.yaml"
    foil.write_text("schema_version: 1\nbase: slegers2011\nmass_kg: -2.3\n")
    result = runner.invoke(app, ["trim", "--parafoil", str(foil)])
    assert result.exit_code == 2
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1
    assert "mass_kg" in lines[0] and "foil.yaml" in lines[0]
    assert "Traceback" not in result.output


def test_fly_writes_trajectory_and_plot(tmp_path: Path) -> None:
    result = runner.invoke(
        app, ["fly", str(ROOT / "scenarios" / "slegers2011_fig7.yaml"), "--out", str(tmp_path)]
    )
    assert result.exit_code == 0, result.output
    assert "tip" in result.output and "miss" in result.output
    table = pd.read_parquet(tmp_path / "trajectory.parquet")
    assert {"time_s", "true_north_m", "est_psi_rad", "brake", "phase"} <= set(table.columns)
    assert table["phase"].iloc[0] == "final_turn"
    assert table["phase"].iloc[-1] == "final_approach"
    assert (tmp_path / "trajectory.png").stat().st_size > 10_000


def test_fly_keeps_a_trajectory_unless_forced(tmp_path: Path) -> None:
    """Issue 21: `fly --out` replaced the trajectory there silently; like `run`, it refuses
    (exit 2, one line) and replaces it with --force."""
    args = ["fly", str(ROOT / "scenarios" / "slegers2011_fig7.yaml"), "--out", str(tmp_path)]
    assert runner.invoke(app, args).exit_code == 0
    before = (tmp_path / "trajectory.parquet").read_bytes()
    again = runner.invoke(app, [*args, "--nominal"])
    assert again.exit_code == 2 and "Traceback" not in again.output
    (line,) = again.stderr.splitlines()
    assert "trajectory.parquet: already there" in line and "--force" in line
    assert (tmp_path / "trajectory.parquet").read_bytes() == before
    forced = runner.invoke(app, [*args, "--nominal", "--force"])
    assert forced.exit_code == 0, forced.output
    assert (tmp_path / "trajectory.parquet").read_bytes() != before


def test_a_fly_trajectory_exports_at_the_scenarios_site(tmp_path: Path) -> None:
    """Issue 21: exporting a `fly` trajectory asked for --site although its scenario names
    one; the site is stored with the trajectory, and the map's origin is the scenario's."""
    scenario = ROOT / "scenarios" / "example_site.yaml"
    res = runner.invoke(app, ["fly", str(scenario), "--nominal", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    gj = tmp_path / "t.geojson"
    res = runner.invoke(app, ["export", str(tmp_path / "trajectory.parquet"), "--geojson", str(gj)])
    assert res.exit_code == 0, res.output
    doc = json.loads(gj.read_text())
    assert doc["site"] == {"latitude_deg": 47.0, "longitude_deg": 8.0, "height_m": 420.0}


def test_validate_says_which_air_the_trim_glide_is_in() -> None:
    """Issue 21: the sea-level trim Vh and W/Vh were printed for a scenario flying the ISA
    without a word; the line names the vehicle's density and the scenario's atmosphere
    (1.015 kg/m^3 at 1920 m above sea level: the U.S. Standard Atmosphere 1976 gives 1.0147)."""
    res = runner.invoke(app, ["validate", str(ROOT / "scenarios" / "example_site.yaml")])
    assert res.exit_code == 0, res.output
    line = next(ln for ln in res.output.splitlines() if ln.startswith("trim glide"))
    assert "in the vehicle's air, 1.225 kg/m^3" in line
    assert "isa atmosphere: 1.015 kg/m^3 at the release" in line
    paper = runner.invoke(
        app, ["validate", str(ROOT / "scenarios" / "slegers2011_montecarlo.yaml")]
    )
    line = next(ln for ln in paper.output.splitlines() if ln.startswith("trim glide"))
    assert "atmosphere" not in line  # the paper's constant 1.225 is the vehicle's own


def test_fly_bad_arguments() -> None:
    result = runner.invoke(app, ["fly", str(ROOT / "scenarios" / "missing.yaml")])
    assert result.exit_code == 2
    assert "missing.yaml" in result.output and "Traceback" not in result.output
    result = runner.invoke(
        app, ["fly", str(ROOT / "scenarios" / "slegers2011_fig7.yaml"), "--drop", "-1"]
    )
    assert result.exit_code == 2


def test_fly_drop_equals_its_campaign_row(tmp_path: Path) -> None:
    """`dropsim fly SCENARIO --drop I` is drop I of `dropsim run`, bit for bit: compared
    against the committed reference campaign of the paper scenario."""
    import json

    import pyarrow.parquet as pq

    ref = pd.read_parquet(ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet")
    for drop in (7, 42):
        out = tmp_path / f"d{drop}"
        scenario = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
        result = runner.invoke(app, ["fly", str(scenario), "--drop", str(drop), "--out", str(out)])
        assert result.exit_code == 0, result.output
        meta = pq.read_schema(out / "trajectory.parquet").metadata
        row = json.loads(meta[b"drop"])
        expected = ref.loc[ref["drop_id"] == drop].iloc[0]
        for col in ("impact_north_m", "impact_east_m", "miss_m", "impact_time_s", "tip_time_s"):
            assert row[col] == expected[col], col
