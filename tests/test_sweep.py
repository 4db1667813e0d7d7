"""`dropsim sweep`: a campaign per grid point and law with common random numbers.

Requirements: issue 13 item 5. The same drop id has the same sampled inputs at every grid point
and with every law except the swept key; ``--vary`` fixes a key and removes its dispersion,
``--vary-mean`` moves a dispersion's mean and keeps its spread (the same standard-normal draw
at every point); a sweep stopped in the middle and resumed writes the same table as one run
without a stop; a truth that depends on the law (the paper's ``ramp_top: guidance_tip``) is
refused. The scenario is a short drop (160 m release, three drops), so the whole file runs in
seconds.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dropsim.campaign.compare import input_columns
from dropsim.campaign.runner import CampaignInterrupted
from dropsim.campaign.sweep import (
    SWEEP_TABLE,
    SweepMismatchError,
    SweepProgress,
    read_sweep,
    run_sweep,
)
from dropsim.cli import app
from dropsim.io.atomic import ResultsError
from dropsim.io.fields import ScenarioError
from dropsim.io.scenario_reader import load_scenario
from dropsim.io.sweep_yaml import RATIO_KEY, SweepError, load_sweep, parse_axis
from dropsim.plots import sweep_plot

SMALL_YAML = """\
schema_version: 1
name: small_sweep
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -150.0, east_m: 20.0, altitude_m: 160.0, heading_deg: 0.0}
guidance: {law: slegers2011, away_distance_m: 120.0, cycle_distance_m: 40.0}
sensors: table1
wind: {model: ramp, speed_mps: 3.0, towards_deg: 0.0, ground_increment_mps: 0.0,
       ramp_top: RAMP_TOP, ramp_top_altitude_m: 60.0}
dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 10.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 10.0}
  wind:
    speed_mps: {distribution: normal, mean: 3.0, std: 1.0}
    towards_deg: {distribution: normal, mean: 0.0, std: 10.0}
    ground_increment_mps: {distribution: normal, mean: 0.0, std: 0.5}
campaign: {drops: 3, seed: 7}
simulation: {max_time_s: 300.0}
sweep:
  laws:
    slegers2011: {}
    spiral: {}
    adaptive: {frame: estimated_wind, unreachable_target: min_miss}
  vary: {wind_to_airspeed_ratio: "0:0.8:2"}
  drops: 3
"""
SEED = 7
N_DROPS = 3
cli = CliRunner()


@pytest.fixture()
def small(tmp_path: Path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_YAML.replace("RAMP_TOP", "altitude"))
    return path


def _inputs(design, n: int = 6) -> dict[tuple[int, str], pd.DataFrame]:
    out = {}
    for point in design.points:
        for law in design.laws:
            sc = design.scenario(point, law)
            rows = [sc.sample(SEED, i).inputs for i in range(n)]
            out[(point.index, law.label)] = pd.DataFrame(rows)
    return out


def test_common_random_numbers_across_points_and_laws(small: Path) -> None:
    """Every (point, law) draws the same inputs per drop id except the swept wind speed, which
    is the grid value itself (W = ratio x Vh, its N(3, 1) dispersion removed)."""
    design = load_sweep(small)
    assert [v.label for v in design.laws] == ["slegers2011", "spiral", "adaptive"]
    assert any("dispersions.wind.speed_mps" in n and "removed" in n for n in design.notes)
    tables = _inputs(design)
    ref = tables[(0, "slegers2011")]
    columns = [c for c in input_columns(list(ref.columns)) if c != "wind_speed_mps"]
    assert "release_north_m" in columns and "wind_towards_rad" in columns
    assert "wind_ground_increment_mps" in columns and "sensor_bias_gps_north_m" in columns
    vh = design.base.trim_Vh_mps
    for (point, _), df in tables.items():
        pd.testing.assert_frame_equal(df[columns], ref[columns], check_exact=True)
        ratio = design.points[point].values[0][1]
        assert np.all(df["wind_speed_mps"] == ratio * vh)
        np.testing.assert_allclose(df["wind_to_airspeed_ratio"], ratio, rtol=1e-12, atol=1e-15)
    # the other drops differ from each other: the check above compares real draws
    assert ref["release_north_m"].nunique() == len(ref)


def test_vary_mean_keeps_the_spread(small: Path) -> None:
    """--vary-mean: the same standard-normal draw at every mean, so the per-drop wind speed
    moves by exactly the mean's shift (the std of 1 m/s stays), and the other inputs stay."""
    axis = parse_axis("wind.speed_mps=2:4:3", mean_only=True)
    design = load_sweep(small, axes=[axis], laws=["slegers2011"])
    tables = _inputs(design, n=8)
    w = [tables[(k, "slegers2011")]["wind_speed_mps"].to_numpy() for k in range(3)]
    np.testing.assert_allclose(w[1] - w[0], 1.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(w[2] - w[0], 2.0, rtol=0, atol=1e-12)
    assert np.std(w[0]) > 0.3  # still dispersed
    # the nominal, and with it the forecast prior, follows the mean
    sc = design.scenario(design.points[2], design.laws[0])
    assert sc.nominal.wind.speed_mps == 4.0
    assert sc.nominal.prior_wind_ned_mps is not None
    assert math.isclose(math.hypot(*sc.nominal.prior_wind_ned_mps), 4.0, rel_tol=1e-12)


def test_grid_and_option_errors_are_one_line(small: Path) -> None:
    assert parse_axis(f"{RATIO_KEY}=0:1.5:11").values[1] == 0.15  # not 0.15000000000000002
    assert parse_axis("release.altitude_m=100,150").values == (100.0, 150.0)
    for bad in ("wind.speed_mps", "wind.speed_mps=1:2", "wind.speed_mps=1:2:0", "Wind=1:2:3"):
        with pytest.raises(SweepError, match="--vary"):
            parse_axis(bad)
    with pytest.raises(SweepError, match=r"not a law of sweep\.laws nor a guidance law"):
        load_sweep(small, laws=["nope"])
    with pytest.raises(SweepError, match="does not disperse it"):
        load_sweep(small, axes=[parse_axis("release.altitude_m=100:150:2", mean_only=True)])
    result = cli.invoke(app, ["sweep", str(small), "--vary", "wind.speed_mps=1:x:3"])
    assert result.exit_code == 2
    assert len(result.output.strip().splitlines()) == 1, result.output
    assert "START:STOP:N" in result.output


def test_the_sweep_section_is_checked_with_the_scenario(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(SMALL_YAML.replace("RAMP_TOP", "altitude").replace("  drops: 3", "  drop: 3"))
    with pytest.raises(ScenarioError, match=r"sweep\.drop: unknown key"):
        load_scenario(path)
    path.write_text(SMALL_YAML.replace("RAMP_TOP", "altitude").replace("frame:", "frme:"))
    with pytest.raises(ScenarioError, match=r"sweep\.laws\.adaptive\.frme: unknown key"):
        load_scenario(path)


def test_a_truth_that_depends_on_the_law_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "tip.yaml"
    text = SMALL_YAML.replace("RAMP_TOP", "guidance_tip").replace(", ramp_top_altitude_m: 60.0", "")
    path.write_text(text)
    with pytest.raises(SweepError, match="ramp_top"):
        load_sweep(path)
    result = cli.invoke(app, ["sweep", str(path), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "ramp_top" in lines[0] and "guidance_tip" in lines[0]
    assert not (tmp_path / "out").exists()  # refused before anything is written


def _sweep(small: Path, out: Path, **kw) -> pd.DataFrame:
    run_sweep(
        load_sweep(small), n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out, chunk_size=1, **kw
    )
    df, _ = read_sweep(out / SWEEP_TABLE)
    return df


def test_stopped_and_resumed_sweep_equals_an_uninterrupted_one(small: Path, tmp_path: Path) -> None:
    """Stopped in the third campaign after one drop, then resumed: the same table, bit for bit,
    as a sweep run at once; and a sweep folder refuses another sweep or a second start."""
    whole = _sweep(small, tmp_path / "whole")
    calls = []

    def stop(p: SweepProgress) -> None:
        calls.append((p.campaign.index, p.progress.n_done))
        if p.campaign.index == 2 and p.progress.n_done == 1:
            raise KeyboardInterrupt

    out = tmp_path / "stopped"
    with pytest.raises(CampaignInterrupted, match="1 of 3 drops saved"):
        _sweep(small, out, progress=stop)
    assert not (out / SWEEP_TABLE).exists()
    with pytest.raises(ResultsError, match="--resume"):
        _sweep(small, out)
    resumed = _sweep(small, out, resume=True)
    pd.testing.assert_frame_equal(resumed, whole, check_exact=True)
    assert len(whole) == 2 * 3 * N_DROPS
    assert list(whole.columns[:3]) == ["point", "law", f"point_{RATIO_KEY}"]
    assert set(whole["law"]) == {"slegers2011", "spiral", "adaptive"}
    for _, ids in whole.groupby(["point", "law"])["drop_id"]:
        assert sorted(ids) == list(range(N_DROPS))  # every drop once per point and law
    other = load_sweep(small, laws=["slegers2011"])
    with pytest.raises(SweepMismatchError, match="laws"):
        run_sweep(other, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out, resume=True)


def test_cli_prints_the_table_and_writes_the_plot(small: Path, tmp_path: Path) -> None:
    out = tmp_path / "cli"
    result = cli.invoke(
        app, ["sweep", str(small), "--law", "slegers2011,spiral", "--jobs", "1", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    assert "2 points x 2 laws (slegers2011, spiral) x 3 drops = 12 drops" in result.output
    assert "is removed" in result.output  # --vary says that the dispersion goes
    summary, meta = read_sweep(out / "summary.parquet")
    assert meta["root_seed"] == SEED and [a["key"] for a in meta["axes"]] == [RATIO_KEY]
    assert len(summary) == 4 and summary["paired"].all()
    assert (summary["drops"] == N_DROPS).all()
    counts = summary[[c for c in summary.columns if c.startswith("n_")]].sum(axis=1)
    assert (counts == summary["drops"]).all()
    # the table's CEP is the median radial miss of the drops of that point and law
    table, _ = read_sweep(out / SWEEP_TABLE)
    for _, row in summary.iterrows():
        rows = table[(table["point"] == row["point"]) & (table["law"] == row["law"])]
        landed = rows[rows["status"] == "landed"]
        assert row["cep_m"] == pytest.approx(float(np.median(np.hypot(
            landed["miss_downwind_m"], landed["miss_crosswind_m"]))), rel=1e-12)  # fmt: skip
        assert row["cep_ci_low_m"] <= row["cep_m"] <= row["cep_ci_high_m"]
    ref = summary[summary["law"] == "slegers2011"]
    assert (ref["cep_diff_m"] == 0.0).all()
    for line in ("wind_to_airspeed_ratio  law", "0.8  spiral"):
        assert line in result.output
    assert (out / "cep_sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_plot_draws_a_line_and_a_band_per_law() -> None:
    fig = sweep_plot(
        [0.0, 0.5, 0.0, 0.5],
        [5.0, 7.0, 20.0, math.nan],
        [4.0, 6.0, 18.0, math.nan],
        [6.0, 8.0, 22.0, math.nan],
        ["a", "a", "b", "b"],
        x_label="wind-to-airspeed ratio W / Vh [-]",
        failed_share=[0.0, 0.1, 0.0, 1.0],
    )
    ax = fig.axes[0]
    assert [line.get_label() for line in ax.get_lines()][:2] == ["a", "b"]
    assert len(ax.collections) >= 2  # the bands (and the circle of a point with failures)
    with pytest.raises(ValueError, match="equal lengths"):
        sweep_plot([0.0], [1.0, 2.0], [1.0], [1.0], ["a"], x_label="x")


@pytest.mark.slow
def test_dask_backend_equals_one_process(
    small: Path, tmp_path: Path, local_clusters_started: list[int]
) -> None:
    """The sweep runs each campaign through the campaign runner, so its table does not depend
    on the backend or the number of workers (a drop is a pure function of its id); its
    campaigns share one local dask cluster instead of starting one each."""
    started = local_clusters_started
    axes = [parse_axis(f"{RATIO_KEY}=0.4:0.8:2")]
    kw = {"n_drops": 2, "root_seed": SEED}
    run_sweep(load_sweep(small, axes=axes, laws=["spiral"]), jobs=1, out_dir=tmp_path / "a", **kw)
    run_sweep(
        load_sweep(small, axes=axes, laws=["spiral"]),
        jobs=2,
        out_dir=tmp_path / "b",
        backend="dask",
        **kw,
    )
    assert started == [2]  # one cluster for the sweep's two campaigns
    one, _ = read_sweep(tmp_path / "a" / SWEEP_TABLE)
    dask, _ = read_sweep(tmp_path / "b" / SWEEP_TABLE)
    assert len(one) == 4
    pd.testing.assert_frame_equal(dask, one, check_exact=True)


ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("axis", ["wind.speed_mps=2,4", f"{RATIO_KEY}=0.5,1"])
def test_a_ramp_key_on_a_sounding_scenario_says_what_to_vary(axis: str) -> None:
    """Issue 21: --vary wind.speed_mps on a sounding scenario failed with "wind.speed_mps:
    unknown key (expected one of: model, table, file, gusts)". It says why and what to vary."""
    own = ROOT / "scenarios" / "own_drop_1500m.yaml"
    with pytest.raises(SweepError) as err:
        load_sweep(own, axes=[parse_axis(axis)], laws=[])
    text = str(err.value)
    assert "\n" not in text and "wind is a profile" in text and "unknown key" not in text
    assert "--vary-mean forecast.speed_scale=START:STOP:N" in text


def test_the_forecast_speed_scale_of_a_profile_is_swept_by_its_mean(small: Path) -> None:
    """What the message above proposes works: --vary-mean forecast.speed_scale moves the
    mean of the scale's dispersion (its spread kept); on a ramp scenario it is refused."""
    site = ROOT / "scenarios" / "example_site.yaml"
    design = load_sweep(site, axes=[parse_axis("forecast.speed_scale=0.8,1.2", mean_only=True)],
                        laws=[])  # fmt: skip
    base = load_scenario(site).dispersions.forecast_speed_scale
    for point, mean in zip(design.points, (0.8, 1.2), strict=True):
        scaled = design.scenario(point, design.laws[0]).dispersions.forecast_speed_scale
        assert scaled.expected_mean == pytest.approx(mean, rel=1e-12)
        assert scaled.expected_std == base.expected_std
    with pytest.raises(SweepError, match="acts on a wind profile"):
        load_sweep(small, axes=[parse_axis("forecast.speed_scale=0.8,1.2", mean_only=True)])
