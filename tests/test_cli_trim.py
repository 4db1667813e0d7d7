"""`dropsim trim` and `dropsim fly` through the CLI (typer's CliRunner)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from typer.testing import CliRunner

from dropsim.cli import app

ROOT = Path(__file__).resolve().parents[1]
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
