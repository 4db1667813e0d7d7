"""Scenario files, their validation, and the seeded per-drop sampling.

References: Slegers & Yakimenko (2011), section 6 (Monte Carlo case, Fig. 7 and 8) and
section 7 (flight test); ``docs/guide/results.md#same-seed-same-results`` (seeding).
"""

from __future__ import annotations

import dataclasses
import math
import re
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from _support import SCENARIOS
from typer.testing import CliRunner

from dropsim.cli import app
from dropsim.io.campaign_folder import read_input_copies, write_input_copies
from dropsim.io.fields import ScenarioError
from dropsim.io.scenario_identity import scenario_from_stored_text
from dropsim.io.scenario_reader import load_scenario, parse_scenario
from dropsim.io.scenario_writer import resolved_summary, scenario_to_text
from dropsim.io.sections.vehicle import load_parafoil
from dropsim.scenario import (
    STREAMS,
    Dispersions,
    Fixed,
    Normal,
    Scenario,
    Uniform,
    distribution_by_name,
    stream_seed,
)
from dropsim.sim import DropConfig
from dropsim.truth.parafoil import PARAFOIL_VARIANTS
from dropsim.truth.sensors import MEASUREMENT_NAMES, SensorErrors
from dropsim.truth.trim import trim
from dropsim.truth.wind import ProfileWind, RampWind

SHIPPED = sorted(SCENARIOS.glob("*.yaml"))
MONTECARLO = SCENARIOS / "slegers2011_montecarlo.yaml"


# -- helpers ------------------------------------------------------------------------------------


def assert_same(a: Any, b: Any, where: str = "") -> None:
    """Bitwise equality of nested dataclasses / arrays / floats (dataclass == fails on arrays)."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert np.array_equal(a, b), where
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            assert_same(x, y, f"{where}[{i}]")
    else:
        assert a == b, where


#: A small valid scenario; each malformed case below edits one thing in it.
BASE = {
    "schema_version": 1,
    "parafoil": "slegers2011",
    "target": {"north_m": 0.0, "east_m": 0.0},
    "release": {"north_m": -760.0, "east_m": 0.0, "altitude_m": 700.0},
    "wind": {"model": "ramp", "speed_mps": 4.75, "towards_deg": 0.0},
    "dispersions": {
        "release": {"north_offset_m": {"distribution": "normal", "mean": 0.0, "std": 50.0}}
    },
    "campaign": {"drops": 10, "seed": 1},
}


def write(tmp_path: Path, data: Any, name: str = "case.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def edited(edit: dict[str, Any]) -> dict[str, Any]:
    """BASE with dotted keys set (value ``...`` deletes the key)."""
    data = yaml.safe_load(yaml.safe_dump(BASE))
    for dotted, value in edit.items():
        *parents, last = dotted.split(".")
        node = data
        for p in parents:
            node = node.setdefault(p, {})
        if value is ...:
            del node[last]
        else:
            node[last] = value
    return data


# -- the shipped scenarios ----------------------------------------------------------------------


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenario_loads_and_samples(path: Path) -> None:
    s = load_scenario(path)
    assert s.name == path.stem
    assert s.source_text == path.read_text()
    drop = s.sample(s.campaign.root_seed, 0)
    assert isinstance(drop.config, DropConfig)
    assert drop.config.release_altitude_m > 0.0


def test_shipped_scenarios_are_all_there() -> None:
    # Section 6 (Monte Carlo, Fig. 7, Fig. 8) and section 7 (flight test).
    assert {p.stem for p in SHIPPED} >= {
        "slegers2011_montecarlo",
        "slegers2011_fig7",
        "slegers2011_fig8",
        "flight_test_2010",
    }


def test_montecarlo_values_are_section_6() -> None:
    s = load_scenario(MONTECARLO)
    nom = s.nominal
    g = nom.guidance
    assert s.campaign.n_drops == 100
    assert (nom.target_north_m, nom.target_east_m) == (0.0, 0.0)
    assert (nom.release_north_m, nom.release_east_m, nom.release_altitude_m) == (-760, 0, 700)
    assert (g.away_distance_m, g.cycle_distance_m, g.turn_radius_m) == (450, 125, 37.5)
    assert (g.approach_time_s, g.fa_efficiency, g.exit_lead_s) == (7.5, 0.95, 3.0)
    assert (g.entry_lead_time_s, g.entry_lead_gain, g.n_updates) == (6.0, 1.0, 2)
    assert nom.guidance_law == "slegers2011" and nom.assumed_wind_towards_rad == 0.0
    assert g.idvd.n_nodes == 25 and g.idvd.k_psi == 400.0
    assert g.idvd.psidot_max_radps == pytest.approx(math.radians(20.0), rel=1e-12)
    assert nom.sensors == SensorErrors()  # Table 1
    d = s.dispersions
    for dist in (d.release_north_m, d.release_east_m, d.release_altitude_m):
        assert dist == Normal(mean=0.0, std=50.0)
    assert d.wind_speed_mps == Normal(mean=4.75, std=2.0)
    assert d.wind_ground_increment_mps == Normal(mean=0.0, std=1.5)
    assert isinstance(d.wind_towards_rad, Normal)
    assert d.wind_towards_rad.std == pytest.approx(math.radians(15.0), rel=1e-12)


@pytest.mark.parametrize(
    ("stem", "north", "speed"),
    [("slegers2011_fig7", -33.0, 3.7), ("slegers2011_fig8", -137.0, 7.7)],
)
def test_fig7_fig8_start_at_the_tip(stem: str, north: float, speed: float) -> None:
    # Section 6: TIP (x0, y0, z0) = (north, 75, -93) m, psi0 = 0, constant wind, no errors.
    s = load_scenario(SCENARIOS / f"{stem}.yaml")
    drop = s.sample(s.campaign.root_seed, 0)
    c = drop.config
    assert c.start == "tip"
    assert (c.release_north_m, c.release_east_m, c.release_altitude_m) == (north, 75.0, 93.0)
    assert c.release_heading_rad == 0.0
    assert c.wind == RampWind(speed_mps=speed, towards_rad=0.0, ground_increment_mps=0.0)
    assert c.sensors == SensorErrors.none()
    assert np.all(c.sensor_biases.values == 0.0)  # type: ignore[union-attr]
    assert c.prior_wind_ned_mps == pytest.approx((speed, 0.0))  # prior = the true wind
    assert c.guidance.turn_radius_m * 2 == 75.0


def test_flight_test_reading_of_the_range_axes() -> None:
    # Section 7: 330 m down range, -240 m cross range, 610 m; wind from 310 deg, 4.9-6.7 m/s.
    s = load_scenario(SCENARIOS / "flight_test_2010.yaml")
    nom = s.nominal
    g = nom.guidance
    assert (g.away_distance_m, g.cycle_distance_m, g.turn_radius_m) == (200, 120, 30)
    assert (nom.release_north_m, nom.release_east_m, nom.release_altitude_m) == (330, -240, 610)
    assert nom.assumed_wind_towards_rad == pytest.approx(math.radians(130.0), rel=1e-12)
    assert isinstance(nom.wind, ProfileWind)
    assert nom.wind.speed_mps.min() == 4.9 and nom.wind.speed_mps.max() == 6.7
    # The chosen reading puts the release upwind of the target, within 15 deg of the wind line.
    bearing = math.degrees(math.atan2(nom.release_east_m, nom.release_north_m)) % 360.0
    assert abs(bearing - 310.0) < 15.0


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_resolved_text_reads_back_to_the_same_scenario(path: Path, tmp_path: Path) -> None:
    """The resolved text is a scenario file; one that names files (a sounding, a vehicle)
    names them and records their digest, and reads back from a campaign folder's copies."""
    s = load_scenario(path)
    text = scenario_to_text(s)
    if s.input_files:
        assert f"input_files: {{files: {len(s.input_files)}, sha256: " in text
        write_input_copies(tmp_path, s.input_files)
        copies = read_input_copies(tmp_path)
        again = scenario_from_stored_text(text, str(tmp_path), copies=copies)
        assert again.input_files == s.input_files
    else:
        assert "input_files" not in text
        again = load_scenario(write(tmp_path, text, f"{s.name}.yaml"))
    assert scenario_to_text(again) == text
    a = s.sample(s.campaign.root_seed, 3).inputs
    b = again.sample(again.campaign.root_seed, 3).inputs
    assert a.keys() == b.keys()
    for k, v in a.items():
        if isinstance(v, float):
            assert b[k] == pytest.approx(v, rel=1e-12, abs=1e-12), k
        else:
            assert b[k] == v, k


def test_resolved_summary_shows_degrees() -> None:
    text = resolved_summary(load_scenario(MONTECARLO))
    assert "psidot_max_degps: 20.0" in text
    assert "towards_deg: {distribution: normal, mean: 0.0, std: 15.0}" in text
    assert not re.search(r"_rad(ps)?\b", text)


def test_parafoil_file_relative_to_the_scenario(tmp_path: Path) -> None:
    (tmp_path / "foils").mkdir()
    write(
        tmp_path,
        {"schema_version": 1, "base": "slegers2011", "mass_kg": 2.5, "incidence_deg": -10.0},
        "foils/heavy.yaml",
    )
    params = load_parafoil(tmp_path / "foils" / "heavy.yaml")
    assert params.mass_kg == 2.5
    assert params.incidence_rad == pytest.approx(math.radians(-10.0), rel=1e-12)
    s = load_scenario(write(tmp_path, edited({"parafoil": "foils/heavy.yaml"})))
    assert s.nominal.parafoil == params
    inline = edited({"parafoil": {"file": "foils/heavy.yaml", "span_m": 1.4}})
    assert load_scenario(write(tmp_path, inline)).nominal.parafoil.span_m == 1.4
    variant = edited({"parafoil": {"base": "slegers2011_recalibrated"}})
    assert (
        load_scenario(write(tmp_path, variant)).nominal.parafoil
        == PARAFOIL_VARIANTS["slegers2011_recalibrated"]
    )


def test_optional_sections_take_the_paper_defaults(tmp_path: Path) -> None:
    s = load_scenario(write(tmp_path, edited({"dispersions": ..., "campaign": ...})))
    assert s.nominal.sensors == SensorErrors()
    assert s.campaign.n_drops == 100
    assert s.dispersions == Dispersions()
    assert s.name == "case"
    # YAML 1.1 reads 1e3 as a string; the loader takes it as the number it looks like.
    t = write(tmp_path, "schema_version: 1\nsimulation: {max_time_s: 1e3}\n" + _tail())
    assert load_scenario(t).nominal.sim.max_time_s == 1000.0


def _tail() -> str:
    return (
        "target: {north_m: 0, east_m: 0}\n"
        "release: {north_m: -760, east_m: 0, altitude_m: 700}\n"
        "wind: {model: ramp, speed_mps: 4.75, towards_deg: 0}\n"
    )


# -- malformed files ----------------------------------------------------------------------------

PROFILE = {
    "model": "profile",
    "table": [
        {"altitude_m": 0.0, "speed_mps": 4.9, "from_deg": 310.0},
        {"altitude_m": 300.0, "speed_mps": 6.0, "from_deg": 310.0},
        {"altitude_m": 300.0, "speed_mps": 6.7, "from_deg": 310.0},
    ],
}

#: (id, edit of BASE or raw text, dotted key the message must name, a word it must contain)
MALFORMED: list[tuple[str, dict[str, Any] | str, str, str]] = [
    ("unknown key", {"wind.sped_mps": 5.0}, "wind.sped_mps", "unknown key"),
    ("unknown section", {"winds": {}}, "winds", "unknown key"),
    (
        "gusts: intensity and w20 both",
        {"wind.gusts": {"model": "dryden", "intensity": "light", "w20_mps": 5.0}},
        "wind.gusts",
        "exactly one of intensity or w20_mps",
    ),
    (
        "gusts: unknown intensity",
        {"wind.gusts": {"model": "dryden", "intensity": "strong"}},
        "wind.gusts.intensity",
        "light, moderate, severe",
    ),
    (
        "gusts: negative w20",
        {"wind.gusts": {"model": "dryden", "w20_mps": -1.0}},
        "wind.gusts.w20_mps",
        "expected 0 to 50 m/s",
    ),
    (
        "gusts: unknown model",
        {"wind.gusts": {"model": "karman", "intensity": "light"}},
        "wind.gusts.model",
        "dryden",
    ),
    (
        "gusts: step too coarse for the parafoil",
        {"wind.gusts": {"model": "dryden", "intensity": "light", "altitude_step_m": 5.0}},
        "wind.gusts.altitude_step_m",
        "quarter of its shortest gust correlation length",
    ),
    (
        "gusts: implausible w20",
        {"wind.gusts": {"model": "dryden", "w20_mps": 1e3}},
        "wind.gusts.w20_mps",
        "expected 0 to 50 m/s",
    ),
    ("gusts: not a mapping", {"wind.gusts": "light"}, "wind.gusts", "expected none or a mapping"),
    ("gusts: typo", {"wind.gust": {"model": "dryden"}}, "wind.gust", "did you mean gusts"),
    (
        "gusts: coarse grid",
        {"wind.gusts": {"model": "dryden", "intensity": "light", "altitude_step_m": 50.0}},
        "wind.gusts.altitude_step_m",
        "<= 10 m",
    ),
    ("wrong type", {"release.altitude_m": "high"}, "release.altitude_m", "number"),
    ("float for an int", {"guidance.n_updates": 2.5}, "guidance.n_updates", "integer"),
    (
        "negative std",
        {"dispersions.release.north_offset_m.std": -5.0},
        "dispersions.release.north_offset_m.std",
        ">= 0",
    ),
    ("missing schema_version", {"schema_version": ...}, "schema_version", "missing"),
    ("future schema_version", {"schema_version": 2}, "schema_version", "unsupported"),
    (
        "bad distribution",
        {"dispersions.release.north_offset_m.distribution": "gauss"},
        "dispersions.release.north_offset_m.distribution",
        "normal",
    ),
    (
        "bad distribution parameter",
        {"dispersions.release.north_offset_m": {"distribution": "normal", "mean": 0, "sigma": 5}},
        "dispersions.release.north_offset_m.sigma",
        "unknown key",
    ),
    ("non-increasing profile", {"wind": PROFILE}, "wind.table[2].altitude_m", "increasing"),
    ("release below ground", {"release.altitude_m": -5.0}, "release.altitude_m", "below ground"),
    ("missing required key", {"release.altitude_m": ...}, "release.altitude_m", "missing"),
    (
        "negative mass",
        {"parafoil": {"base": "slegers2011", "mass_kg": -1.0}},
        "parafoil.mass_kg",
        "> 0",
    ),
    (
        "inertia not positive definite",
        {"parafoil": {"base": "slegers2011", "Ixz_kgm2": 0.5}},
        "parafoil.Ixz_kgm2",
        "positive definite",
    ),
    ("unknown parafoil", {"parafoil": "slegers2012"}, "parafoil", "slegers2011"),
    ("yaml syntax", "schema_version: 1\nrelease: {north_m: -760\n", "line 3, column 1", "YAML"),
    ("duplicate key", "schema_version: 1\nwind: {}\nwind: {}\n", "line 3, column 1", "duplicate"),
    ("empty file", "", "", "empty"),
    ("sensor preset", {"sensors": "table2"}, "sensors", "table1"),
    ("negative sensor sigma", {"sensors": {"gps_bias_m": -1.0}}, "sensors.gps_bias_m", ">= 0"),
    (
        "degree field checked in radians",
        {"guidance.idvd": {"psidot_max_degps": 0.0}},
        "guidance.idvd.psidot_max_degps",
        "> 0",
    ),
    (
        "dispersed release below ground",
        {
            "dispersions.release.altitude_offset_m": {
                "distribution": "normal",
                "mean": 0,
                "std": 200,
            }
        },
        "dispersions.release.altitude_offset_m",
        "below ground",
    ),
    (
        "wind dispersion of a profile",
        {
            "wind": {"model": "profile", "table": PROFILE["table"][:2]},
            "dispersions.wind": {"speed_mps": {"distribution": "uniform", "low": 3, "high": 6}},
        },
        "dispersions.wind.speed_mps",
        "ramp",
    ),
    (
        "uniform high < low",
        {"dispersions.release.east_offset_m": {"distribution": "uniform", "low": 5, "high": -5}},
        "dispersions.release.east_offset_m.high",
        "low",
    ),
    ("dt too large", {"simulation": {"dt_s": 0.2}}, "simulation.dt_s", "0.1"),
    ("control model", {"control": {"model": "pid"}}, "control.model", "paper_eq35"),
    ("negative seed", {"campaign.seed": -1}, "campaign.seed", "seed"),
    ("zero drops", {"campaign.drops": 0}, "campaign.drops", "1 to 100000000"),
    ("start", {"start": "midair"}, "start", "tip"),
    ("wind model", {"wind.model": "gusty"}, "wind.model", "ramp"),
    ("section not a mapping", {"guidance": [1, 2]}, "guidance", "mapping"),
    ("boolean for a number", {"target.north_m": True}, "target.north_m", "number"),
    ("infinite number", {"target.east_m": float("inf")}, "target.east_m", "finite"),
]


def _malformed_path(tmp_path: Path, case: dict[str, Any] | str) -> Path:
    return write(tmp_path, case if isinstance(case, str) else edited(case))


def _check_message(message: str, path: Path, key: str, word: str) -> None:
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    assert f": {key}: " in message or (not key and message.count(": ") >= 1)
    assert word in message


@pytest.mark.parametrize(
    ("case", "key", "word"), [c[1:] for c in MALFORMED], ids=[c[0] for c in MALFORMED]
)
def test_malformed_file_gives_one_line_error(
    tmp_path: Path, case: dict[str, Any] | str, key: str, word: str
) -> None:
    path = _malformed_path(tmp_path, case)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    _check_message(str(info.value), path, key, word)
    assert isinstance(info.value, ValueError)
    assert info.value.key == key


def test_file_not_found(tmp_path: Path) -> None:
    path = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError, match=r"nope\.yaml: file not found$"):
        load_scenario(path)


def test_error_inside_a_parafoil_file_names_that_file(tmp_path: Path) -> None:
    foil = write(tmp_path, {"schema_version": 1, "chord_m": "wide"}, "foil.yaml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, edited({"parafoil": "foil.yaml"})))
    assert str(info.value).startswith(f"{foil}: chord_m: expected a number")


def test_unknown_key_lists_the_valid_ones(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, edited({"wind.sped_mps": 5.0})))
    assert str(info.value).endswith(
        "wind.sped_mps: unknown key (expected one of: model, gusts, speed_mps, towards_deg, "
        "from_deg, ground_increment_mps, ramp_top_altitude_m, ramp_top); did you mean speed_mps?"
    )


# -- the same through the command line ----------------------------------------------------------

runner = CliRunner()


@pytest.mark.parametrize(
    ("case", "key", "word"), [c[1:] for c in MALFORMED], ids=[c[0] for c in MALFORMED]
)
def test_cli_validate_rejects_malformed_file(
    tmp_path: Path, case: dict[str, Any] | str, key: str, word: str
) -> None:
    path = _malformed_path(tmp_path, case)
    result = runner.invoke(app, ["validate", str(path)])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert result.exception is None or isinstance(result.exception, SystemExit)
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert len(lines) == 1
    assert lines[0].startswith(f"dropsim: error: {path}: ")
    assert word in lines[0] and key in lines[0]


def test_cli_validate_missing_file(tmp_path: Path) -> None:
    result = runner.invoke(app, ["validate", str(tmp_path / "nope.yaml")])
    assert result.exit_code == 2
    assert "Traceback" not in result.output
    assert "file not found" in result.output


def test_cli_validate_prints_resolved_values() -> None:
    result = runner.invoke(app, ["validate", str(MONTECARLO)])
    assert result.exit_code == 0, result.output
    assert "assumed_wind_towards_deg: 0.0" in result.output
    assert "psidot_max_degps: 20.0" in result.output
    assert "valid" in result.output.splitlines()[-1]


# -- distributions ------------------------------------------------------------------------------


def test_distribution_registry() -> None:
    assert distribution_by_name("normal", {"mean": 1.0, "std": 2.0}) == Normal(mean=1.0, std=2.0)
    assert distribution_by_name("uniform", {"low": 0, "high": 1}) == Uniform(low=0, high=1)
    assert distribution_by_name("fixed", {"value": 3.0}) == Fixed(value=3.0)
    with pytest.raises(ValueError, match="expected one of: fixed, gauss_markov, normal, uniform"):
        distribution_by_name("gauss", {})
    with pytest.raises(ValueError, match="std"):
        Normal(mean=0.0, std=-1.0)


# -- sampling -----------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def montecarlo() -> Scenario:
    return load_scenario(MONTECARLO)


def test_same_seed_and_index_give_the_same_drop(montecarlo: Scenario) -> None:
    a = montecarlo.sample(123, 5)
    b = montecarlo.sample(123, 5)
    assert_same(a.config, b.config)
    assert a.inputs == b.inputs
    assert np.array_equal(a.rng.standard_normal(50), b.rng.standard_normal(50))


def test_different_indices_and_seeds_differ(montecarlo: Scenario) -> None:
    a = montecarlo.sample(123, 5).inputs
    for other in (montecarlo.sample(123, 6).inputs, montecarlo.sample(124, 5).inputs):
        for k in ("release_north_m", "wind_speed_mps", "sensor_bias_gps_north_m"):
            assert a[k] != other[k], k
    na = montecarlo.sample(123, 5).rng.standard_normal(4)
    nb = montecarlo.sample(123, 6).rng.standard_normal(4)
    assert not np.array_equal(na, nb)


def test_drop_7_alone_equals_drop_7_after_0_to_6(montecarlo: Scenario) -> None:
    alone = montecarlo.sample(99, 7)
    for i in range(7):
        montecarlo.sample(99, i)
    after = montecarlo.sample(99, 7)
    assert_same(alone.config, after.config)
    assert alone.inputs == after.inputs


def test_streams_are_children_of_the_drop_seed_sequence() -> None:
    # ARCHITECTURE.md: the drop's SeedSequence is SeedSequence(root, spawn_key=(i,)).
    children = np.random.SeedSequence(42, spawn_key=(3,)).spawn(len(STREAMS))
    for name, k in STREAMS.items():
        mine = stream_seed(42, 3, name).generate_state(4)
        assert np.array_equal(mine, children[k].generate_state(4)), name


def test_a_new_dispersion_does_not_reshuffle_the_others(montecarlo: Scenario) -> None:
    # East was random in the file; fixing it (a Fixed draws nothing) must not move north,
    # the wind or the sensor biases.
    fixed_east = dataclasses.replace(
        montecarlo,
        dispersions=montecarlo.dispersions.replace(release_east_m=Fixed(value=0)),
    )
    a = montecarlo.sample(7, 11).inputs
    b = fixed_east.sample(7, 11).inputs
    assert b["release_east_m"] == 0.0
    for k, v in a.items():
        if k != "release_east_m":
            assert b[k] == v, k


def test_inputs_record(montecarlo: Scenario) -> None:
    drop = montecarlo.sample(5, 2)
    inputs, c = drop.inputs, drop.config
    assert inputs["release_north_m"] == c.release_north_m
    assert isinstance(c.wind, RampWind)
    assert inputs["wind_speed_mps"] == c.wind.speed_mps
    assert inputs["wind_towards_rad"] == c.wind.towards_rad
    assert inputs["wind_ground_increment_mps"] == c.wind.ground_increment_mps
    for i, name in enumerate(MEASUREMENT_NAMES):
        assert inputs[f"sensor_bias_{name}"] == c.sensor_biases.values[i]  # type: ignore[union-attr]
    vh = trim(c.parafoil).Vh_mps
    assert inputs["wind_to_airspeed_ratio"] == pytest.approx(c.wind.speed_mps / vh, rel=1e-12)
    assert (inputs["root_seed"], inputs["drop_index"]) == (5, 2)
    assert inputs["seed"] == "SeedSequence(5, spawn_key=(2,))"
    # The guidance keeps the assumed wind heading whatever the true one.
    assert c.assumed_wind_towards_rad == 0.0


def test_nominal_drop(montecarlo: Scenario) -> None:
    nominal = montecarlo.nominal_drop()
    c = nominal.config
    assert (c.release_north_m, c.release_east_m, c.release_altitude_m) == (-760.0, 0.0, 700.0)
    assert c.wind == montecarlo.nominal.wind
    assert c.sensors == SensorErrors()
    drop0 = montecarlo.sample(montecarlo.campaign.root_seed, 0)
    assert np.array_equal(c.sensor_biases.values, drop0.config.sensor_biases.values)  # type: ignore[union-attr]
    perfect = montecarlo.nominal_drop(sensor_errors=False).config
    assert perfect.sensors == SensorErrors.none()
    assert np.all(perfect.sensor_biases.values == 0.0)  # type: ignore[union-attr]


def test_bad_seed_or_index(montecarlo: Scenario) -> None:
    for seed, index in ((-1, 0), (0, -1), (2**63, 0), (1.5, 0)):
        with pytest.raises(ValueError):
            montecarlo.sample(seed, index)  # type: ignore[arg-type]


# -- dispersion statistics ----------------------------------------------------------------------

N_STAT = 4000
#: Standard errors of a mean and of a standard deviation from N normal samples are sigma/sqrt(N)
#: and about sigma/sqrt(2N); 4.5 of them keeps the false-failure rate near 1e-5 per check (the
#: draws are seeded, so a pass is reproducible anyway).
K_SIGMA = 4.5


def _draws(s: Scenario, key: str, n: int) -> np.ndarray:
    return np.array([s.sample(2024, i).inputs[key] for i in range(n)], dtype=float)


@pytest.fixture(scope="module")
def mc_draws(montecarlo: Scenario) -> dict[str, np.ndarray]:
    drops = [montecarlo.sample(2024, i).inputs for i in range(N_STAT)]
    return {k: np.array([d[k] for d in drops]) for k in drops[0] if isinstance(drops[0][k], float)}


@pytest.mark.parametrize(
    ("key", "mean", "std"),
    [
        ("release_north_m", -760.0, 50.0),  # section 6: 50 m 1-sigma about the nominal
        ("release_east_m", 0.0, 50.0),
        ("release_altitude_m", 700.0, 50.0),
        # W ~ N(4.75, 2.0); the clip at 0 (P = 0.9 %) shifts the mean by 0.006 m/s and the
        # std by 0.02 m/s, well inside the tolerances (0.14 and 0.10 m/s).
        ("wind_speed_mps", 4.75, 2.0),
        ("wind_towards_rad", 0.0, math.radians(15.0)),
        ("wind_ground_increment_mps", 0.0, 1.5),
        ("sensor_bias_gps_north_m", 0.0, 2.0),  # Table 1
        ("sensor_bias_altitude_m", 0.0, 2.0),
        ("sensor_bias_psi_rad", 0.0, math.radians(2.0)),
        ("sensor_bias_u_mps", 0.0, 0.1),
        ("sensor_bias_r_radps", 0.0, math.radians(1.0)),
    ],
)
def test_dispersion_statistics(
    mc_draws: dict[str, np.ndarray], key: str, mean: float, std: float
) -> None:
    x = mc_draws[key]
    n = x.size
    assert abs(x.mean() - mean) < K_SIGMA * std / math.sqrt(n)
    assert abs(x.std(ddof=1) - std) < K_SIGMA * std / math.sqrt(2 * n)


def test_streams_are_uncorrelated(mc_draws: dict[str, np.ndarray]) -> None:
    # The correlation of independent samples has a standard error of 1/sqrt(N).
    keys = ("release_north_m", "release_east_m", "wind_speed_mps", "sensor_bias_gps_north_m")
    c = np.corrcoef(np.array([mc_draws[k] for k in keys]))
    off = c[~np.eye(len(keys), dtype=bool)]
    assert np.max(np.abs(off)) < K_SIGMA / math.sqrt(N_STAT)


def test_uniform_dispersion_statistics(montecarlo: Scenario) -> None:
    s = dataclasses.replace(
        montecarlo,
        dispersions=Dispersions(release_east_m=Uniform(low=-100.0, high=300.0)),
    )
    x = _draws(s, "release_east_m", 2000)
    assert x.min() >= -100.0 and x.max() <= 300.0
    std = 400.0 / math.sqrt(12.0)
    assert abs(x.mean() - 100.0) < K_SIGMA * std / math.sqrt(x.size)
    # The std of a uniform sample: standard error sigma * sqrt(0.8 / (4 N)) (kurtosis 1.8).
    assert abs(x.std(ddof=1) - std) < K_SIGMA * std * math.sqrt(0.8 / (4 * x.size))


def test_parse_scenario_from_data() -> None:
    s = parse_scenario(edited({}), path="inline.yaml")
    assert s.name == "inline"
    assert s.dispersions.release_north_m == Normal(mean=0.0, std=50.0)
    text = textwrap.dedent(scenario_to_text(s))
    assert text.splitlines()[1] == "schema_version: 1"
