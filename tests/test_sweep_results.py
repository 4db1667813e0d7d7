"""The committed sweep, results/slegers2011_sweep/: what the shipped scenario and this code give.

Issue 13's figure: CEP against the wind-to-airspeed ratio W / Vh from 0 to 1.5 (11 points,
200 drops each) for four laws, flown by ``dropsim sweep scenarios/slegers2011_sweep.yaml``
(docs/validation/wind-to-airspeed-sweep.md). The checks are cheap: the tables belong to the
shipped file, every drop id met the same sampled inputs in all 44 campaigns except the swept
wind speed (common random numbers, on the committed data itself), the summary is the
statistics of the table, and a few drops flown again land exactly where the table says.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dropsim.campaign.compare import input_columns
from dropsim.campaign.runner import run_drop
from dropsim.campaign.stats import cep
from dropsim.campaign.sweep import SUMMARY_TABLE, SWEEP_TABLE, read_sweep
from dropsim.io.sweep_yaml import RATIO_KEY, load_sweep

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "slegers2011_sweep.yaml"
RESULTS = ROOT / "results" / "slegers2011_sweep"
LAWS = ["slegers2011", "spiral", "constant_rate_turn", "adaptive"]
N_POINTS, N_DROPS = 11, 200


@pytest.fixture(scope="module")
def table() -> tuple[pd.DataFrame, dict]:
    return read_sweep(RESULTS / SWEEP_TABLE)


def test_the_committed_sweep_is_the_shipped_scenarios(table: tuple[pd.DataFrame, dict]) -> None:
    df, meta = table
    summary, summary_meta = read_sweep(RESULTS / SUMMARY_TABLE)
    assert summary_meta == meta
    grid = [round(0.15 * k, 2) for k in range(N_POINTS)]
    assert meta["axes"] == [{"key": RATIO_KEY, "values": grid, "mean_only": False}]
    assert [v["label"] for v in meta["laws"]] == LAWS and meta["n_drops"] == N_DROPS
    design = load_sweep(SCENARIO)
    from dropsim.io.campaign_folder import scenario_sha256

    assert meta["scenario_sha256"] == scenario_sha256(design.text), (
        "scenarios/slegers2011_sweep.yaml changed since the sweep was committed: run "
        "`dropsim sweep scenarios/slegers2011_sweep.yaml` again"
    )
    assert len(df) == N_POINTS * len(LAWS) * N_DROPS and len(summary) == N_POINTS * len(LAWS)
    for (point, law), rows in df.groupby(["point", "law"]):
        assert sorted(rows["drop_id"]) == list(range(N_DROPS))
        row = summary[(summary["point"] == point) & (summary["law"] == law)].iloc[0]
        landed = rows[rows["status"] == "landed"]
        assert row["landed"] == len(landed) and row["drops"] == N_DROPS
        assert row["cep_m"] == cep(np.hypot(landed["miss_downwind_m"], landed["miss_crosswind_m"]))


def test_common_random_numbers_in_the_committed_table(table: tuple[pd.DataFrame, dict]) -> None:
    df, meta = table
    columns = [c for c in input_columns(list(df.columns)) if c != "wind_speed_mps"]
    assert len(columns) >= 15  # the release, wind direction, WF and the 15 sensor biases
    first = df[(df["point"] == 0) & (df["law"] == LAWS[0])].set_index("drop_id")[columns]
    for _, rows in df.groupby(["point", "law"]):
        pd.testing.assert_frame_equal(
            rows.set_index("drop_id")[columns].sort_index(), first.sort_index(), check_exact=True
        )
    ratio = df[f"point_{RATIO_KEY}"].to_numpy()
    assert np.all(df["wind_speed_mps"].to_numpy() == ratio * meta["trim_Vh_mps"])


def test_drops_flown_again_land_where_the_table_says(table: tuple[pd.DataFrame, dict]) -> None:
    """Same seed, same results: drops 0 and 1 of the W / Vh = 1.2 point for every law."""
    df, meta = table
    design = load_sweep(SCENARIO)
    point = design.points[8]
    assert point.values == ((RATIO_KEY, 1.2),)
    for law in design.laws:
        sc = design.scenario(point, law)
        for drop_id in (0, 1):
            row = run_drop(sc, meta["root_seed"], drop_id)
            committed = df[(df["point"] == 8) & (df["law"] == law.label)]
            committed = committed[committed["drop_id"] == drop_id].iloc[0]
            assert row["status"] == committed["status"]
            assert row["miss_m"] == committed["miss_m"], (law.label, drop_id)


# -- results/law_options_sweep/ (docs/validation/law-options-sweep.md) -------------------------

OPTIONS_SCENARIO = ROOT / "scenarios" / "law_options_sweep.yaml"
OPTIONS_RESULTS = ROOT / "results" / "law_options_sweep"
OPTIONS_LAWS = ["slegers2011", "best_side", "forecast_drift", "both"]
SCALE_KEY = "dispersions.forecast.speed_scale"


def test_the_committed_options_sweep_is_the_shipped_scenarios() -> None:
    from dropsim.io.campaign_folder import scenario_sha256

    df, meta = read_sweep(OPTIONS_RESULTS / SWEEP_TABLE)
    _, summary_meta = read_sweep(OPTIONS_RESULTS / SUMMARY_TABLE)
    assert summary_meta == meta and [v["label"] for v in meta["laws"]] == OPTIONS_LAWS
    design = load_sweep(OPTIONS_SCENARIO)
    assert meta["scenario_sha256"] == scenario_sha256(design.text), (
        "scenarios/law_options_sweep.yaml changed since the sweep was committed: run "
        "`dropsim sweep scenarios/law_options_sweep.yaml` again"
    )
    assert len(df) == 6 * 4 * meta["n_drops"] and (df["status"] == "landed").all()
    # common random numbers: every input but the swept scale (and the sounding's speeds
    # recorded with it, wind_*) is the same for drop i
    columns = [
        c
        for c in input_columns(list(df.columns))
        if c != "forecast_speed_scale" and not c.startswith("wind_")
    ]
    assert "forecast_rotation_rad" in columns and "release_north_m" in columns
    first = df[(df["point"] == 0) & (df["law"] == "slegers2011")].set_index("drop_id")[columns]
    for _, rows in df.groupby(["point", "law"]):
        pd.testing.assert_frame_equal(
            rows.set_index("drop_id")[columns].sort_index(), first.sort_index(), check_exact=True
        )
    scale = df[f"point_{SCALE_KEY}"].to_numpy()
    assert np.all(df["forecast_speed_scale"].to_numpy() == scale)
    np.testing.assert_allclose(df["wind_speed_mps"].to_numpy(), 9.0 * scale, rtol=1e-12)


def test_options_sweep_drops_flown_again_land_where_the_table_says() -> None:
    """Drop 0 of the scale-1.0 point for every law (the options are deterministic)."""
    df, meta = read_sweep(OPTIONS_RESULTS / SWEEP_TABLE)
    design = load_sweep(OPTIONS_SCENARIO)
    point = design.points[4]
    assert point.values == ((SCALE_KEY, 1.0),)
    for law in design.laws:
        row = run_drop(design.scenario(point, law), meta["root_seed"], 0)
        committed = df[(df["point"] == 4) & (df["law"] == law.label) & (df["drop_id"] == 0)]
        assert row["miss_m"] == committed.iloc[0]["miss_m"], law.label
