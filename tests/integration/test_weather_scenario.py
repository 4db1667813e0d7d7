"""Scenarios flown from real-weather files: ``wind: {model: gridded}`` on a GRIB2 ensemble
(written by ecCodes) with its temperature and pressure as the atmosphere, and a Wyoming
sounding as ``wind: {model: profile, file: ...}``; the forecast is an input file (digest,
copy in the campaign folder), so the campaign resumes and exports without it."""

from __future__ import annotations

import shutil
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

pytest.importorskip("cfgrib")

from _support import ROOT
from _support.weather_files import write_grib2, wyoming_text

from dropsim.cli import app
from dropsim.io.campaign_folder import MAX_COPY_BYTES, stored_scenario
from dropsim.io.fields import ScenarioError
from dropsim.io.impacts_table import read_impacts
from dropsim.io.scenario_reader import load_scenario
from dropsim.io.sections.wind import ensemble_mean
from dropsim.io.weather import GriddedRequest, read_gridded_profile, read_sounding
from dropsim.io.weather.scenario_inputs import MAX_FORECAST_BYTES
from dropsim.io.weather.scenario_winds import member_winds

DROP = datetime(2026, 12, 24, 13, 30, tzinfo=UTC)
LEVELS = (1000.0, 950.0, 900.0, 850.0, 800.0, 750.0, 700.0)
SOUNDING_ROWS = [
    (1000.0, 111, None, None, None, None, None, None, None),
    (958.0, 491, 2.4, 0.2, 85, 4.0, 230, 6, 279.0),
    (925.0, 780, 0.6, -1.4, 86, 3.6, 245, 12, 280.0),
    (850.0, 1474, -3.1, -6.1, 80, 2.9, 260, 18, 283.0),
    (800.0, 1967, -5.9, -9.9, 73, 2.3, 265, 20, 285.1),
    (700.0, 3011, -12.5, -20.5, 52, 1.2, 275, 24, 289.0),
]


def field(name: str, lat: np.ndarray, lon: np.ndarray, level: float, step: float, m: int):
    """A flyable forecast: 3-9 m/s veering with height, members 0.5 m/s apart."""
    height = 44_330.8 * (1.0 - (level / 1013.25) ** 0.190263) + 2.0 * (lat - 47.0)
    speed = 3.0 + 2.0 * height / 1000.0 + 0.1 * step + 0.5 * m + 0.0 * lon
    from_rad = np.radians(250.0 + 12.0 * height / 1000.0)
    return {
        "u": -speed * np.sin(from_rad),
        "v": -speed * np.cos(from_rad),
        "t": 285.0 - 0.0065 * height,
        "gh": height,
    }[name]


def scenario(
    folder: Path, wind: str, atmosphere: str = "{model: isa}", elevation: float = 420.0
) -> Path:
    text = (ROOT / "scenarios" / "own_drop_1500m.yaml").read_text()
    head, rest = text.split("\nwind:\n", 1)
    head = head.replace(
        "atmosphere: {model: isa, temperature_offset_K: 0.0}", f"atmosphere: {atmosphere}"
    )
    head = head.replace("elevation_m: 420.0", f"elevation_m: {elevation}")
    path = folder / "drop.yaml"
    path.write_text(f"{head}\nwind: {wind}\n{rest[rest.index(chr(10) + 'dispersions:') :]}")
    return path


@pytest.fixture(scope="module")
def forecast_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("forecast")
    write_grib2(
        folder / "ens.grib2",
        field,
        lats=(47.5, 47.0, 46.5),
        lons=(7.5, 8.0, 8.5),
        levels=LEVELS,
        steps_h=(0, 3),
        members=(0, 1, 2),
        names=("u", "v", "t", "gh"),
    )
    return folder


GRIDDED = '{model: gridded, file: ens.grib2, time_utc: "2026-12-24T13:30Z"}'
FROM_FILE = '{model: profile, file: ens.grib2, time_utc: "2026-12-24T13:30Z"}'


def run_cli(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(app, [*args])
    return res.exit_code, res.stdout, res.stderr


def test_the_limit_is_the_campaign_folder_s_copy_limit() -> None:
    assert MAX_FORECAST_BYTES == MAX_COPY_BYTES


def test_a_campaign_flies_from_a_grib2_ensemble_and_resumes_and_exports(
    forecast_folder: Path, tmp_path: Path
) -> None:
    path = scenario(forecast_folder, GRIDDED, FROM_FILE)
    sc = load_scenario(path)
    profile = read_gridded_profile(forecast_folder / "ens.grib2", GriddedRequest(47.0, 8.0, DROP))
    members = member_winds(profile, 420.0)
    assert sc.wind_ensemble == members  # the three members, exactly
    assert sc.nominal.wind == ensemble_mean(members)
    atm = sc.nominal.atmosphere
    assert atm is not None and atm.model == "profile" and atm.profile_altitude_m[0] == 0.0
    # 1.2 kg/m^3 or so at the ground (285 K at 111 m, about 1000 hPa)
    assert 1.0 < atm.profile_density_kgpm3[0] < 1.3
    assert {f.name for f in sc.input_files} == {"ens.grib2"}

    out = tmp_path / "out"
    code, stdout, stderr = run_cli(
        "run", str(path), "--jobs", "1", "--out", str(out), "--drops", "6"
    )
    assert code == 0, stderr
    table = pd.read_parquet(out / "impacts.parquet")
    assert (table["status"] == "landed").all()
    assert set(table["forecast_member"]) <= {0, 1, 2} and table["forecast_member"].nunique() > 1
    code, stdout, stderr = run_cli(
        "run", str(path), "--jobs", "1", "--out", str(out), "--resume", "--drops", "8"
    )
    assert code == 0, stderr
    assert "flown now 2" in stdout

    # The forecast out of reach: the folder's copy is what export and report read.
    moved = tmp_path / "moved"
    shutil.copytree(out, moved)
    (forecast_folder / "ens.grib2").rename(forecast_folder / "hidden.grib2")
    try:
        code, _, stderr = run_cli("export", str(moved), "--geojson", str(tmp_path / "x.geojson"))
        assert code == 0, stderr
        code, _, stderr = run_cli("report", str(moved), "--out", str(tmp_path / "report.html"))
        assert code == 0, stderr
        _, meta = read_impacts(moved)
        again = stored_scenario(moved, meta)
    finally:
        (forecast_folder / "hidden.grib2").rename(forecast_folder / "ens.grib2")
    assert again.wind_ensemble == sc.wind_ensemble
    assert again.nominal.atmosphere == sc.nominal.atmosphere


def test_one_member(forecast_folder: Path) -> None:
    one = GRIDDED.replace("}", ", member: 2}")
    sc = load_scenario(scenario(forecast_folder, one))
    profile = read_gridded_profile(
        forecast_folder / "ens.grib2", GriddedRequest(47.0, 8.0, DROP, member=2)
    )
    assert sc.wind_ensemble == ()
    assert sc.nominal.wind == member_winds(profile, 420.0)[0]


@pytest.mark.parametrize(
    ("wind", "message"),
    [
        ("{model: gridded, file: ens.grib2}", "wind.time_utc: missing required key"),
        (
            GRIDDED.replace("13:30", "19:30"),
            "wind.file: .*ens.grib2: time 2026-12-24T19:30:00Z outside",
        ),
        (GRIDDED.replace("}", ", member: 5}"), r"wind.file: .*member 5: not in the file"),
        (
            GRIDDED.replace("ens.grib2", "none.grib2"),
            "wind.file: forecast file .*none.grib2.*no such file",
        ),
        (
            GRIDDED.replace("}", ", levels: 3}"),
            r"wind.levels: unknown key \(expected one of: model, file, time_utc, member, gusts\)",
        ),
        (GRIDDED.replace('"2026-12-24T13:30Z"', "noon"), "wind.time_utc: 'noon' is not a time"),
    ],
)
def test_bad_gridded_winds_are_one_line(forecast_folder: Path, wind: str, message: str) -> None:
    with pytest.raises(ScenarioError, match=message) as info:
        load_scenario(scenario(forecast_folder, wind))
    assert "\n" not in str(info.value)


def test_a_gridded_wind_needs_a_site(forecast_folder: Path) -> None:
    path = scenario(forecast_folder, GRIDDED)
    path.write_text(
        path.read_text().replace(
            "site: {latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 420.0}\n", ""
        )
    )
    with pytest.raises(ScenarioError, match=r"wind.file: a gridded forecast is read at the site"):
        load_scenario(path)


@pytest.fixture(scope="module")
def wyoming_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("wyoming")
    (folder / "payerne.txt").write_text(wyoming_text(SOUNDING_ROWS))
    return folder


def test_a_campaign_flies_from_a_wyoming_sounding(wyoming_folder: Path, tmp_path: Path) -> None:
    path = scenario(
        wyoming_folder,
        "{model: profile, file: payerne.txt}",
        "{model: profile, file: payerne.txt}",
        elevation=491.0,
    )
    sc = load_scenario(path)
    assert sc.nominal.wind == member_winds(read_sounding(wyoming_folder / "payerne.txt"), 491.0)[0]
    assert sc.nominal.atmosphere is not None and sc.nominal.atmosphere.model == "profile"
    named = scenario(
        wyoming_folder, "{model: profile, file: payerne.txt, format: wyoming}", elevation=491.0
    )
    assert load_scenario(named).nominal.wind == sc.nominal.wind
    out = tmp_path / "out"
    code, _, stderr = run_cli("run", str(path), "--jobs", "1", "--out", str(out), "--drops", "4")
    assert code == 0, stderr
    assert (pd.read_parquet(out / "impacts.parquet")["status"] == "landed").all()


def test_a_wyoming_file_named_as_another_format(wyoming_folder: Path) -> None:
    path = scenario(
        wyoming_folder, "{model: profile, file: payerne.txt, format: eol-cls}", elevation=491.0
    )
    with pytest.raises(ScenarioError, match=r"wind.file: .*payerne.txt: not a eol-cls sounding"):
        load_scenario(path)


def test_weather_show_takes_the_site_and_time_from_the_scenario(forecast_folder: Path) -> None:
    path = scenario(forecast_folder, GRIDDED)
    code, stdout, stderr = run_cli(
        "weather", "show", str(forecast_folder / "ens.grib2"), "--scenario", str(path)
    )
    assert code == 0, stderr
    assert "3 members (0-2), 2026-12-24T13:30:00+00:00" in stdout


def test_a_replan_takes_a_wyoming_sounding_or_a_forecast(
    forecast_folder: Path, wyoming_folder: Path
) -> None:
    """``plan --update-wind`` (scenario_with_wind) accepts the new formats as they are."""
    from dropsim.io.scenario_identity import scenario_with_wind

    gridded = scenario(forecast_folder, GRIDDED, elevation=491.0)  # Payerne's station
    sc, _ = scenario_with_wind(gridded, forecast_folder / "ens.grib2")
    assert len(sc.wind_ensemble) == 3  # the forecast at the scenario's own time
    sc, _ = scenario_with_wind(gridded, wyoming_folder / "payerne.txt")
    assert sc.nominal.wind == member_winds(read_sounding(wyoming_folder / "payerne.txt"), 491.0)[0]
    profile = scenario(
        forecast_folder,
        "{model: profile, table: [{altitude_m: 0, speed_mps: 3, from_deg: 250},"
        " {altitude_m: 2000, speed_mps: 5, from_deg: 260}]}",
    )
    with pytest.raises(ScenarioError, match=r"a forecast file needs the drop's time"):
        scenario_with_wind(profile, forecast_folder / "ens.grib2")
