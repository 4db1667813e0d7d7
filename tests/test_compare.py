"""`dropsim compare`: paired and unpaired comparison of two campaigns' impacts.

Requirements: issue 13 item 6 (paired statistics when the root seed and the sampled inputs per
drop id agree, the distributions otherwise; one-line errors with exit 2). The campaigns are a
handful of drops of the short dispersed scenario of tests/test_campaign.py (flown from the turn
initiation point of Slegers & Yakimenko 2011, Fig. 7), without gusts, so they stay fast.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dropsim import summary_frame
from dropsim.campaign.compare import compare_tables, compared_rows, input_columns
from dropsim.campaign.runner import run_campaign
from dropsim.campaign.stats import bootstrap_cep_ci, bootstrap_rng, cep
from dropsim.cli import app
from dropsim.io.impacts_table import read_impacts
from dropsim.io.scenario_reader import load_scenario
from dropsim.plots import comparison_plot

SMALL_YAML = """\
schema_version: 1
name: small_compare
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -33.0, east_m: 75.0, altitude_m: 93.0, heading_deg: 0.0}
start: tip
GUIDANCE
sensors: table1
wind: {model: ramp, speed_mps: 3.7, towards_deg: 0.0, ground_increment_mps: 0.0}
prior: {wind: true_wind}
dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
  wind:
    speed_mps: {distribution: normal, mean: 3.7, std: 1.0}
    towards_deg: {distribution: normal, mean: 0.0, std: 10.0}
campaign: {drops: 4, seed: 11}
simulation: {max_time_s: 300.0}
"""
N_DROPS = 4
SEED = 11
cli = CliRunner()


def _campaign(tmp: Path, guidance: str, seed: int) -> Path:
    path = tmp / "scenario.yaml"
    path.write_text(SMALL_YAML.replace("GUIDANCE", guidance))
    run_campaign(load_scenario(path), n_drops=N_DROPS, root_seed=seed, jobs=1, out_dir=tmp)
    return tmp / "impacts.parquet"


@pytest.fixture(scope="module")
def table_a(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The reference design: the assumed wind is the mean wind (towards 0 deg)."""
    return _campaign(tmp_path_factory.mktemp("a"), "", SEED)


@pytest.fixture(scope="module")
def table_b(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The same drops with the guidance assuming the wind blows 90 deg off its true mean."""
    return _campaign(
        tmp_path_factory.mktemp("b"), "guidance: {assumed_wind_towards_deg: 90.0}", SEED
    )


@pytest.fixture(scope="module")
def table_other_seed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The reference design with another root seed: other drops."""
    return _campaign(tmp_path_factory.mktemp("c"), "", SEED + 1)


def test_self_comparison_is_exactly_zero(table_a: Path) -> None:
    df, meta = read_impacts(table_a)
    c = compare_tables(df, meta.root_seed, df, meta.root_seed)
    assert c.paired and c.unpaired_reason == "" and c.differing_inputs == ()
    assert c.n_landed_both == N_DROPS
    assert c.mean_difference_m == 0.0 and c.median_difference_m == 0.0
    assert c.mean_difference_ci_m == (0.0, 0.0)
    assert c.median_difference_ci_m == (0.0, 0.0)
    assert c.cep_difference_m == 0.0 and c.cep_difference_ci_m == (0.0, 0.0)
    assert c.share_closer == 0.0 and c.share_farther == 0.0
    assert c.top_changes == ()
    # The CEP and its interval are those `dropsim cep` prints (same seeded bootstrap).
    r = np.hypot(df["miss_downwind_m"], df["miss_crosswind_m"]).to_numpy()
    assert c.cep_a_m == cep(r)
    assert c.cep_a_ci_m == bootstrap_cep_ci(r, bootstrap_rng(meta.root_seed))


def test_paired_design_change_has_the_right_sign(table_a: Path, table_b: Path) -> None:
    """Guidance that lays the final turn and approach out along a wind 90 deg off the true one
    (3.7 m/s mean, 10 deg spread) misjudges the drift for the whole approach, so every drop
    lands farther: the paired difference B - A must be positive with an interval above zero."""
    df_a, meta_a = read_impacts(table_a)
    df_b, meta_b = read_impacts(table_b)
    c = compare_tables(df_a, meta_a.root_seed, df_b, meta_b.root_seed)
    assert c.paired, c.unpaired_reason
    assert c.n_landed_both == N_DROPS
    assert c.mean_difference_m > 0.0 and c.mean_difference_ci_m[0] > 0.0
    assert c.cep_difference_m > 0.0
    assert c.share_farther == 1.0 and c.share_closer == 0.0
    # The listed changes are the per-drop differences, largest first.
    d = [t.difference_m for t in c.top_changes]
    assert len(d) == N_DROPS and d == sorted(d, key=abs, reverse=True)
    assert math.isclose(float(np.mean(d)), c.mean_difference_m, rel_tol=1e-12)
    # Swapping A and B flips the sign exactly.
    r = compare_tables(df_b, meta_b.root_seed, df_a, meta_a.root_seed)
    assert r.mean_difference_m == -c.mean_difference_m
    assert r.share_closer == c.share_farther
    # As a one-row DataFrame (dropsim.summary_frame): the numbers, each interval in two columns.
    row = summary_frame(c).iloc[0]
    assert row["cep_difference_m"] == c.cep_difference_m and bool(row["paired"])
    assert (row["cep_difference_ci_low_m"], row["cep_difference_ci_high_m"]) == (
        c.cep_difference_ci_m
    )
    assert (row["cep_a_ci_low_m"], row["cep_a_ci_high_m"]) == c.cep_a_ci_m
    assert row["n_landed_both"] == N_DROPS and "top_changes" not in row.index


def test_different_seeds_are_unpaired(table_a: Path, table_other_seed: Path) -> None:
    df_a, meta_a = read_impacts(table_a)
    df_c, meta_c = read_impacts(table_other_seed)
    c = compare_tables(df_a, meta_a.root_seed, df_c, meta_c.root_seed)
    assert not c.paired
    assert "root seeds differ (11 and 12)" in c.unpaired_reason
    assert "release_north_m" in c.differing_inputs
    assert math.isnan(c.mean_difference_m) and c.top_changes == ()
    assert 0.0 <= c.mannwhitney_p <= 1.0 and 0.0 <= c.mannwhitney_u <= N_DROPS * N_DROPS
    out = "\n".join(c.lines())
    assert "not paired: root seeds differ" in out and "Mann-Whitney U" in out


def test_a_changed_input_is_named_and_failed_drops_are_left_out(table_a: Path) -> None:
    df, meta = read_impacts(table_a)
    other = df.copy()
    other.loc[other["drop_id"] == 1, "wind_speed_mps"] += 0.5
    c = compare_tables(df, meta.root_seed, other, meta.root_seed)
    assert not c.paired and c.differing_inputs == ("wind_speed_mps",)
    assert "sampled inputs differ in wind_speed_mps" in c.unpaired_reason
    failed = df.copy()
    failed.loc[failed["drop_id"] == 2, ["status", "miss_downwind_m"]] = ["timeout", math.nan]
    c = compare_tables(df, meta.root_seed, failed, meta.root_seed)
    assert c.paired and c.n_landed_b == N_DROPS - 1 and c.n_landed_both == N_DROPS - 1
    assert c.mean_difference_m == 0.0
    rows_a, rows_b = compared_rows(df, failed, paired=True)
    assert rows_a.sum() == rows_b.sum() == N_DROPS - 1 and not rows_a[df["drop_id"] == 2].any()
    assert "B 4 (1 failed)" in c.lines()[0]


def test_input_columns_are_the_sampled_ones(table_a: Path) -> None:
    df, _ = read_impacts(table_a)
    cols = input_columns(list(df.columns))
    assert "release_north_m" in cols and "wind_towards_rad" in cols
    assert "sensor_bias_psi_rad" in cols
    assert "miss_m" not in cols and "wind_to_airspeed_ratio" not in cols


def test_cli_paired_with_plot(table_a: Path, table_b: Path, tmp_path: Path) -> None:
    png = tmp_path / "cmp.png"
    result = cli.invoke(app, ["compare", str(table_a), str(table_b), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    assert "paired: root seed 11" in result.output
    assert "CEP difference B - A: +" in result.output
    assert "redrawn in A's frame" in result.output  # B assumes another wind heading
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_errors_are_one_line(table_a: Path, tmp_path: Path) -> None:
    missing = tmp_path / "nope.parquet"
    result = cli.invoke(app, ["compare", str(missing), str(table_a)])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and str(missing) in lines[0] and "no such impacts file" in lines[0]
    df, meta = read_impacts(table_a)
    bad = tmp_path / "nomiss.parquet"
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df.drop(columns=["miss_downwind_m"]), preserve_index=False)
    pq.write_table(table.replace_schema_metadata(meta.to_parquet_metadata()), bad)
    result = cli.invoke(app, ["compare", str(table_a), str(bad)])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    # read_impacts checks the declared schema first, so the missing column is named there
    assert len(lines) == 1 and f"{bad}: column 'miss_downwind_m'" in lines[0]
    assert "miss_downwind_m" in lines[0]
    plain = tmp_path / "plain.parquet"
    pd.DataFrame({"x": [1.0]}).to_parquet(plain)
    result = cli.invoke(app, ["compare", str(plain), str(table_a)])
    assert result.exit_code == 2 and len(result.output.strip().splitlines()) == 1


def test_comparison_plot_draws_both_campaigns() -> None:
    fig = comparison_plot(
        [1.0, -2.0, math.nan], [0.5, 1.0, 0.0], [3.0, 4.0], [0.0, -1.0], cep_a_m=1.2, cep_b_m=3.5
    )
    ax = fig.axes[0]
    assert [len(c.get_offsets()) for c in ax.collections] == [2, 2]  # NaN left out
    radii = sorted(p.get_radius() for p in ax.patches)  # type: ignore[attr-defined]
    assert radii == [1.2, 3.5]
    assert ax.get_xlabel() == "Cross range [m]" and ax.get_ylabel() == "Down range [m]"


def test_a_changed_sigma_pairs_with_its_columns_differing_by_design(
    table_a: Path, tmp_path: Path
) -> None:
    """Issue 21: two campaigns of one scenario that differ only in one sensor's bias sigma
    (GPS 3 m instead of Table 1's) draw the same seed streams: every drop's release and wind
    are the same, its GPS biases the same normals times another sigma. They are paired, the
    GPS bias columns listed as differing by design; any other difference still unpairs."""
    df_a, _ = read_impacts(table_a)
    path = tmp_path / "scenario.yaml"
    path.write_text(
        SMALL_YAML.replace("GUIDANCE", "").replace("sensors: table1", "sensors: {gps_bias_m: 3.0}")
    )
    run_campaign(load_scenario(path), n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=tmp_path)
    df_b, _ = read_impacts(tmp_path)
    gps = ("sensor_bias_gps_north_m", "sensor_bias_gps_east_m")
    unaware = compare_tables(df_a, SEED, df_b, SEED)  # (as before: every input compared)
    assert not unaware.paired and set(unaware.differing_inputs) == set(gps)
    table1 = load_scenario(table_a.parent / "scenario.yaml").nominal.sensors.gps_bias_m
    for column in gps:  # the same standard normals, times each campaign's sigma
        np.testing.assert_allclose(df_b[column], df_a[column] * 3.0 / table1, rtol=1e-12)
    res = cli.invoke(app, ["compare", str(table_a), str(tmp_path / "impacts.parquet")])
    assert res.exit_code == 0, res.output
    assert (
        "paired: root seed 11, the same seed streams per drop id; differing by design: "
        + ("sensor_bias_gps_north_m, sensor_bias_gps_east_m")
        in res.output
    )
    assert "miss difference B - A" in res.output and "not paired" not in res.output
    shifted = df_b.copy()
    shifted["wind_speed_mps"] += 0.5  # a difference no distribution explains
    c = compare_tables(df_a, SEED, shifted, SEED, by_design=gps)
    assert not c.paired and "sampled inputs differ in wind_speed_mps" in c.unpaired_reason
