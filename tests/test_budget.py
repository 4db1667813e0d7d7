"""Error budget (``dropsim budget``): variant construction, named-stream invariance, the command.

Source of the requirements: the budget's definition (each error source of the section 6
Monte Carlo of Slegers & Yakimenko 2011 alone, each removed, all, none; a source that is off
sits at its mean, sensors off are perfect) and ARCHITECTURE.md ("per-drop randomness is split
into named streams ..., so adding a new uncertainty source does not reshuffle the others"),
which is what makes the variants comparable drop by drop.

The campaigns are small: 4 drops of the Fig. 7 terminal-guidance run from the TIP at 93 m
with every source dispersed, about 30 ms of simulation a drop, in this process (jobs=1).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import dropsim
from dropsim.campaign.budget import (
    KINDS,
    SENSOR_PARTS,
    SOURCE_INPUTS,
    SOURCES,
    Variant,
    budget_variants,
    run_budget,
    scenario_sources,
    variant_scenario,
)
from dropsim.campaign.stats import campaign_stats
from dropsim.cli import app
from dropsim.io.impacts_table import read_impacts
from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import DISPERSED, Fixed, Normal, Scenario, Uniform
from dropsim.summaries import ErrorBudget
from dropsim.truth.wind import RampWind

YAML = """\
# Every error source of section 6 dispersed, from the turn initiation point of Fig. 7.
schema_version: 1
name: budget_test
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -33.0, east_m: 75.0, altitude_m: 93.0, heading_deg: 0.0}
start: tip
sensors: table1
wind:
  {model: ramp, speed_mps: 3.0, towards_deg: 0.0, ground_increment_mps: 0.0,
   gusts: {model: dryden, intensity: surface_wind}}
prior: {wind: true_wind}
dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 1.0, std: 6.0}
    east_offset_m: {distribution: normal, mean: -2.0, std: 6.0}
    altitude_offset_m: {distribution: uniform, low: -2.0, high: 4.0}
  wind:
    speed_mps: {distribution: normal, mean: 3.7, std: 1.0}
    towards_deg: {distribution: normal, mean: 5.0, std: 10.0}
    ground_increment_mps: {distribution: normal, mean: 0.5, std: 1.0}
campaign: {drops: 4, seed: 11}
simulation: {max_time_s: 300.0}
"""
N_DROPS = 4
SEED = 11
#: Every source but the parafoil mass, which this scenario does not disperse.
# the ramp scenario here cannot disperse the forecast quantities of a profile (issue 11)
ON = tuple(s for s in SOURCES if s != "parafoil_mass" and not s.startswith("forecast_"))
NAMES = (
    "none",
    *(f"alone_{s}" for s in ON),
    *(f"without_{s}" for s in ON),
    "all",
)


@pytest.fixture(scope="module")
def scenario_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("scenario") / "budget.yaml"
    path.write_text(YAML)
    return path


@pytest.fixture(scope="module")
def scenario(scenario_path: Path) -> Scenario:
    return load_scenario(scenario_path)


@pytest.fixture(scope="module")
def variants(scenario: Scenario) -> dict[str, Variant]:
    return {v.name: v for v in budget_variants(scenario)}


@pytest.fixture(scope="module")
def budget(scenario: Scenario, tmp_path_factory: pytest.TempPathFactory) -> ErrorBudget:
    out = tmp_path_factory.mktemp("budget")
    return run_budget(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out)


def mean_inputs(scenario: Scenario) -> dict[str, float]:
    """The value every input takes when its source is off (written out independently)."""
    nom = scenario.nominal
    wind = nom.wind
    assert isinstance(wind, RampWind)
    values = {
        # Release dispersions are offsets: nominal + mean offset (uniform: its midpoint).
        "release_north_m": nom.release_north_m + 1.0,
        "release_east_m": nom.release_east_m - 2.0,
        "release_altitude_m": nom.release_altitude_m + 1.0,
        # Wind dispersions are values: the distribution's mean.
        "wind_speed_mps": 3.7,
        "wind_towards_rad": math.radians(5.0),
        "wind_ground_increment_mps": 0.5,
        # Gusts off: zero intensity, a calm realisation.
        "gust_rms_mps": 0.0,
    }
    assert (nom.release_north_m, nom.release_altitude_m, wind.speed_mps) == (
        -33.0,
        93.0,
        3.0,
    )
    for part in SENSOR_PARTS:
        values.update(dict.fromkeys(SOURCE_INPUTS[f"sensor_{part}"], 0.0))
    return values


def inputs(scenario: Scenario, drop_id: int) -> dict[str, Any]:
    return scenario.sample(SEED, drop_id).inputs


# -- variant construction ------------------------------------------------------------------------


def test_variants_names_kinds_and_order(scenario: Scenario, variants: dict[str, Variant]) -> None:
    assert scenario_sources(scenario) == ON
    assert tuple(variants) == NAMES
    n = len(ON)
    assert [v.kind for v in variants.values()] == ["none"] + ["alone"] * n + ["without"] * n + [
        "all"
    ]
    assert set(KINDS) == {v.kind for v in variants.values()}
    for s in ON:
        assert variants[f"alone_{s}"].sources_on == (s,)
        assert variants[f"without_{s}"].sources_on == tuple(x for x in ON if x != s)
    assert variants["all"].sources_on == ON
    assert variants["none"].sources_on == ()
    assert len({v.label for v in variants.values()}) == len(NAMES)


def test_all_sources_is_the_scenario_as_is(
    scenario: Scenario, variants: dict[str, Variant]
) -> None:
    assert variant_scenario(scenario, on=SOURCES) == scenario
    assert variants["all"].scenario == scenario  # source_text is not compared
    for i in range(N_DROPS):
        assert inputs(variants["all"].scenario, i) == inputs(scenario, i)


@pytest.mark.parametrize("source", list(ON))
def test_source_alone_turns_every_other_source_off(
    scenario: Scenario, variants: dict[str, Variant], source: str
) -> None:
    sc = variants[f"alone_{source}"].scenario
    means = mean_inputs(scenario)
    for q in DISPERSED:
        dist = sc.dispersions.get(q.field)
        if dist is not None:
            assert isinstance(dist, Fixed) == (q.source != source), q.field
    for i in range(N_DROPS):
        got, full = inputs(sc, i), inputs(scenario, i)
        for other in ON:
            for name in SOURCE_INPUTS[other]:
                if other == source:
                    assert got[name] == full[name], name  # the very same draw
                else:
                    assert got[name] == pytest.approx(means[name], abs=1e-12), name
    # The source itself really is dispersed: its draws vary from drop to drop (the GPS
    # noise has no per-drop input: it is drawn on every sample).
    for first in SOURCE_INPUTS[source][:1]:
        assert len({inputs(sc, i)[first] for i in range(N_DROPS)}) == N_DROPS


@pytest.mark.parametrize("source", list(ON))
def test_source_removed_keeps_every_other_source(
    scenario: Scenario, variants: dict[str, Variant], source: str
) -> None:
    sc = variants[f"without_{source}"].scenario
    means = mean_inputs(scenario)
    for i in range(N_DROPS):
        got, full = inputs(sc, i), inputs(scenario, i)
        for other in ON:
            for name in SOURCE_INPUTS[other]:
                if other == source:
                    assert got[name] == pytest.approx(means[name], abs=1e-12), name
                else:
                    assert got[name] == full[name], name


def test_none_has_no_randomness(scenario: Scenario, variants: dict[str, Variant]) -> None:
    sc = variants["none"].scenario
    means = mean_inputs(scenario)
    for i in range(N_DROPS):
        got = inputs(sc, i)
        for name, value in means.items():
            assert got[name] == pytest.approx(value, abs=1e-12), name
    for name in ("release_north_m", "release_east_m", "release_altitude_m"):
        assert isinstance(getattr(sc.dispersions, name), Fixed)


#: The channels (measurement order) of each sensor part, for biases and noises, written out
#: from Table 1's rows: GPS north/east, altitude, roll/pitch/yaw, u/v/w, p/q/r.
PART_CHANNELS = {
    "gps_bias": ((0, 1), ()),
    "gps_noise": ((), (0, 1)),
    "altimeter": ((2,), (2,)),
    "heading": ((5,), (5,)),
    "attitude": ((3, 4), (3, 4)),
    "velocity": ((6, 7, 8), (6, 7, 8)),
    "body_rates": ((9, 10, 11), (9, 10, 11)),
}


def test_sensor_parts_split_table_1(scenario: Scenario, variants: dict[str, Variant]) -> None:
    table1 = scenario.nominal.sensors
    assert np.all(table1.bias_sigmas() > 0) and np.all(table1.noise_sigmas() > 0)
    assert set(PART_CHANNELS) == set(SENSOR_PARTS)
    for v in variants.values():
        sensors = v.scenario.nominal.sensors
        bias_on = np.zeros(12, dtype=bool)
        noise_on = np.zeros(12, dtype=bool)
        for part, (b, n) in PART_CHANNELS.items():
            if f"sensor_{part}" in v.sources_on:
                bias_on[list(b)] = True
                noise_on[list(n)] = True
        np.testing.assert_array_equal(sensors.bias_sigmas()[bias_on], table1.bias_sigmas()[bias_on])
        assert np.all(sensors.bias_sigmas()[~bias_on] == 0.0), v.name
        np.testing.assert_array_equal(
            sensors.noise_sigmas()[noise_on], table1.noise_sigmas()[noise_on]
        )
        assert np.all(sensors.noise_sigmas()[~noise_on] == 0.0), v.name
        assert sensors.sample_period_s == table1.sample_period_s
        if not (bias_on.any() or noise_on.any()):
            drop = v.scenario.sample(SEED, 3)
            assert np.all(drop.config.sensor_biases.values == 0.0)  # type: ignore[union-attr]
    assert variants["all"].scenario.nominal.sensors == table1


def test_off_means_the_distribution_mean_not_the_nominal(scenario: Scenario) -> None:
    # A uniform offset on [0, 10] m sits at 5 m when off; an undispersed wind stays nominal.
    sc = dataclasses.replace(
        scenario,
        dispersions=scenario.dispersions.replace(
            release_north_m=Uniform(low=0.0, high=10.0),
            wind_towards_rad=None,
        ),
    )
    off = variant_scenario(sc, on=("sensor_gps_bias",))
    assert off.dispersions.release_north_m == Fixed(value=5.0)
    assert off.dispersions.wind_towards_rad is None
    assert off.dispersions.wind_speed_mps == Fixed(value=3.7)
    assert sc.dispersions.wind_speed_mps == Normal(mean=3.7, std=1.0)
    assert inputs(off, 0)["wind_towards_rad"] == 0.0  # the nominal heading


def test_unknown_source_is_an_error(scenario: Scenario) -> None:
    with pytest.raises(ValueError, match=r"unknown error source 'wind'.*release"):
        variant_scenario(scenario, on=("release", "wind"))


def test_variant_source_text_names_the_variant(variants: dict[str, Variant]) -> None:
    texts = {v.scenario.source_text for v in variants.values()}
    assert len(texts) == len(variants)  # each variant is its own campaign identity
    for v in variants.values():
        assert v.scenario.source_text.startswith(YAML)
        assert f"dropsim budget variant {v.name!r}" in v.scenario.source_text


# -- the campaigns ---------------------------------------------------------------------------


def table(budget: ErrorBudget, name: str) -> pd.DataFrame:
    df, meta = read_impacts(budget.row(name).impacts_path)
    assert meta.root_seed == SEED and meta.n_drops == N_DROPS
    return df.set_index("drop_id").sort_index()


def test_budget_rows_match_their_campaigns(budget: ErrorBudget, tmp_path: Path) -> None:
    assert tuple(r.name for r in budget.rows) == NAMES
    for r in budget.rows:
        assert r.out_dir == budget.out_dir / r.name
        df, meta = read_impacts(r.impacts_path)
        assert len(df) == N_DROPS and r.n_drops == N_DROPS
        stats = campaign_stats(df, meta.root_seed)
        assert (r.cep_m, r.cep_ci_low_m, r.cep_ci_high_m, r.r90_m) == (
            stats.cep_m,
            stats.cep_ci_low_m,
            stats.cep_ci_high_m,
            stats.r90_m,
        )
        assert r.cep_ci_low_m <= r.cep_m <= r.cep_ci_high_m
        landed = df[df["status"] == "landed"]
        assert r.n_landed == len(landed) and r.n_failed == N_DROPS - len(landed)
        radial = np.hypot(landed["miss_downwind_m"], landed["miss_crosswind_m"])
        assert r.mean_miss_m == pytest.approx(float(radial.mean()), rel=1e-12)
        assert r.mean_miss_m == pytest.approx(float(landed["miss_m"].mean()), rel=1e-9)


def test_summary_frame_has_a_row_per_variant(budget: ErrorBudget) -> None:
    """dropsim.summary_frame of a budget: its variants in table order, indexed by name, with
    each row's own CEP, interval and counts."""
    frame = dropsim.summary_frame(budget)
    assert list(frame.index) == [r.name for r in budget.rows]
    for r in budget.rows:
        got = frame.loc[r.name]
        assert got["kind"] == r.kind and got["n_landed"] == r.n_landed
        for col in ("cep_m", "cep_ci_low_m", "cep_ci_high_m", "r90_m", "wall_time_s"):
            assert got[col] == getattr(r, col) or (
                math.isnan(got[col]) and math.isnan(getattr(r, col))
            )


def test_named_streams_survive_switching_sources_off(budget: ErrorBudget) -> None:
    full = table(budget, "all")
    for s in ON:
        names = SOURCE_INPUTS[s]
        alone = table(budget, f"alone_{s}")
        without = table(budget, f"without_{s}")
        others = [n for o in ON if o != s for n in SOURCE_INPUTS[o]]
        pd.testing.assert_frame_equal(alone[list(names)], full[list(names)], check_exact=True)
        pd.testing.assert_frame_equal(without[others], full[others], check_exact=True)
        assert (alone[others].nunique() == 1).all()  # everything else is constant
    # Different inputs give different flights: switching a source off changes the misses.
    assert not np.array_equal(table(budget, "alone_release")["miss_m"], full["miss_m"])


def test_none_is_one_deterministic_drop_repeated(budget: ErrorBudget) -> None:
    df = table(budget, "none")
    assert (df["status"] == "landed").all()
    assert df["impact_north_m"].nunique() == 1 and df["impact_east_m"].nunique() == 1
    r = budget.row("none")
    assert r.cep_m == r.cep_ci_low_m == r.cep_ci_high_m == r.mean_miss_m == r.r90_m


def test_dominant_sources_and_table(budget: ErrorBudget) -> None:
    alone = {s: budget.row(f"alone_{s}").cep_m for s in ON}
    without = {s: budget.row(f"without_{s}").cep_m for s in ON}
    assert budget.dominant_alone == max(alone, key=alone.__getitem__)
    assert budget.dominant_removed == min(without, key=without.__getitem__)
    lines = budget.lines()
    assert f"largest CEP alone: {SOURCES[budget.dominant_alone]}" in "\n".join(lines)
    body = lines[2 : 2 + len(NAMES)]
    assert body[0].startswith("none (guidance residual)")  # the residual first
    residual = budget.row("none").cep_m
    for line, r in zip(body, budget.rows, strict=True):
        assert line.startswith(r.label)
        assert f"{r.cep_m:.2f}" in line and f"{r.r90_m:.2f}" in line
        assert f"{r.cep_ci_low_m:.2f}-{r.cep_ci_high_m:.2f}" in line
        if r.kind == "alone":  # each source alone also as its increment over the residual
            assert f"{r.cep_m - residual:+.2f}" in line
            assert budget.increment_m(r.source or "") == r.cep_m - residual
    with pytest.raises(KeyError, match="no variant 'wind'"):
        budget.row("wind")


# -- command line --------------------------------------------------------------------------------


def invoke(*args: str) -> Any:
    res = CliRunner().invoke(app, list(args))
    assert "Traceback" not in res.output
    return res


def test_cli_budget_prints_every_variant(
    scenario_path: Path, budget: ErrorBudget, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    res = invoke("budget", str(scenario_path), "--jobs", "1")
    assert res.exit_code == 0, res.output
    for r in budget.rows:
        assert r.label in res.stdout
    # The default directory, and the same numbers as the library call: same seed, same drops.
    for line in budget.lines():
        assert line in res.stdout
    for name in NAMES:
        assert (
            tmp_path / "results" / "budget_test" / "budget" / name / "impacts.parquet"
        ).is_file()
    assert "wall time" in res.stdout
    assert res.stderr.count(f"/{len(NAMES)}]") == len(NAMES)  # one progress line per variant

    # A finished budget is refused without --resume, and read back with it.
    res = invoke("budget", str(scenario_path), "--jobs", "1")
    assert res.exit_code == 2
    assert len(res.stderr.strip().splitlines()) == 1 and "--resume" in res.stderr
    res = invoke("budget", str(scenario_path), "--jobs", "1", "--resume")
    assert res.exit_code == 0, res.output
    for line in budget.lines():
        assert line in res.stdout


def test_cli_budget_drops_and_seed_options(scenario_path: Path, tmp_path: Path) -> None:
    res = invoke(
        "budget",
        str(scenario_path),
        "--drops",
        "2",
        "--seed",
        "5",
        "-j",
        "1",
        "--out",
        str(tmp_path),
    )
    assert res.exit_code == 0, res.output
    assert "2 drops a variant  root seed 5" in res.stdout
    _, meta = read_impacts(tmp_path / "without_sensor_gps_bias")
    assert meta.n_drops == 2 and meta.root_seed == 5


@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("--drops", "0"), "--drops"),
        (("--jobs", "0"), "--jobs"),
        (("--seed", "-1"), "--seed"),
        (("--seed", str(2**63)), "--seed"),
    ],
    ids=["drops", "jobs", "seed-negative", "seed-too-large"],
)
def test_cli_budget_bad_arguments(
    scenario_path: Path, tmp_path: Path, args: tuple[str, ...], words: str
) -> None:
    res = invoke("budget", str(scenario_path), *args, "--out", str(tmp_path / "out"))
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dropsim: error: ") and words in lines[0]
    assert not (tmp_path / "out").exists()  # refused before anything was flown


def test_cli_budget_bad_scenario(tmp_path: Path) -> None:
    res = invoke("budget", str(tmp_path / "nope.yaml"))
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dropsim: error: ")
    bad = tmp_path / "bad.yaml"
    bad.write_text(YAML.replace("speed_mps: 3.0", "sped_mps: 3.0"))
    res = invoke("budget", str(bad), "--out", str(tmp_path / "out"))
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "sped_mps" in lines[0]


def test_cli_budget_help_lists_options() -> None:
    res = invoke("--help")
    assert res.exit_code == 0 and "budget" in res.stdout
    res = invoke("budget", "--help")
    assert res.exit_code == 0
    for opt in ("--drops", "--seed", "--jobs", "--out", "--resume"):
        assert opt in res.stdout


# -- a budget for any scenario -------------------------------------------------------------------

SENSORS_ONLY = """\
# Table 1 sensors only, from the turn initiation point of Fig. 7: nothing else is dispersed.
schema_version: 1
name: sensors_only
release: {north_m: -33.0, east_m: 75.0, altitude_m: 93.0, heading_deg: 0.0}
target: {north_m: 0.0, east_m: 0.0}
start: tip
sensors: table1
wind: {model: ramp, speed_mps: 3.7, towards_deg: 0.0}
prior: {wind: true_wind}
campaign: {drops: 2, seed: 3}
"""

SHEARED = """\
# A sheared, veering profile and nothing dispersed: no release, wind or sensor error.
schema_version: 1
name: sheared
release: {north_m: -60.0, east_m: 40.0, altitude_m: 93.0, heading_deg: 0.0}
target: {north_m: 0.0, east_m: 0.0}
start: tip
sensors: none
wind:
  model: profile
  table:
    - {altitude_m: 0.0, speed_mps: 1.0, from_deg: 150.0}
    - {altitude_m: 100.0, speed_mps: 5.0, from_deg: 200.0}
prior: {wind: forecast}
campaign: {drops: 2, seed: 3}
"""


def test_budget_of_a_sensor_only_scenario_flies_only_sensor_variants(tmp_path: Path) -> None:
    path = tmp_path / "sensors_only.yaml"
    path.write_text(SENSORS_ONLY)
    sc = load_scenario(path)
    parts = tuple(f"sensor_{p}" for p in SENSOR_PARTS)
    assert scenario_sources(sc) == parts
    result = run_budget(sc, n_drops=2, root_seed=3, jobs=1, out_dir=tmp_path / "b")
    names = [r.name for r in result.rows]
    assert names == [
        "none",
        *(f"alone_{p}" for p in parts),
        *(f"without_{p}" for p in parts),
        "all",
    ]
    assert sorted(d.name for d in (tmp_path / "b").iterdir() if d.is_dir()) == sorted(names)
    # Nothing but the sensors differs between variants: the release and wind are the nominal.
    for r in result.rows:
        df, _ = read_impacts(r.impacts_path)
        assert (df["release_north_m"] == -33.0).all() and (df["wind_speed_mps"] == 3.7).all()


def test_budget_in_a_sheared_profile_without_dispersion_is_all_residual(tmp_path: Path) -> None:
    path = tmp_path / "sheared.yaml"
    path.write_text(SHEARED)
    sc = load_scenario(path)
    assert scenario_sources(sc) == ()
    result = run_budget(sc, n_drops=2, root_seed=3, jobs=1, out_dir=tmp_path / "b")
    assert [r.name for r in result.rows] == ["none"]
    residual = result.row("none")
    assert residual.n_landed == 2 and residual.cep_m > 0.0
    assert result.all_cep_m == result.residual_cep_m == residual.cep_m
    text = "\n".join(result.lines())
    assert (
        f"{residual.cep_m:.2f} m of the {residual.cep_m:.2f} m CEP with every source (100 %)"
        in (text)
    )
    assert "the scenario disperses nothing: its CEP is the guidance's residual" in text
