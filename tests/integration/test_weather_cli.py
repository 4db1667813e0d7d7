"""``dropsim weather show``: prints the profile, writes dropsim's sounding CSV (which a
scenario's ``wind: {model: profile, file: ...}`` and ``atmosphere: {model: profile}`` read
back to the same numbers) and plots it; bad input is a one-line error with exit code 2."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("cfgrib")

from _support import ROOT
from _support.weather_files import LATS, LEVELS, LONS, field, write_grib2, wyoming_text

import dropsim
from dropsim.cli import app
from dropsim.io.weather import GriddedRequest, read_gridded_profile, utc_time
from dropsim.io.weather.scenario_winds import member_winds

runner = CliRunner()


@pytest.fixture(scope="module")
def grib(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("cli") / "ens.grib2"
    return write_grib2(
        path, field, lats=LATS, lons=LONS, levels=LEVELS, steps_h=(0, 3), members=(0, 1, 2)
    )


def scenario_with(tmp_path: Path, wind: str, atmosphere: str = "{model: isa}") -> Path:
    text = (ROOT / "scenarios" / "own_drop_1500m.yaml").read_text()
    head, rest = text.split("\nwind:\n", 1)
    rest = rest[rest.index("\ndispersions:") :]
    head = head.replace(
        "atmosphere: {model: isa, temperature_offset_K: 0.0}", f"atmosphere: {atmosphere}"
    )
    path = tmp_path / "scenario.yaml"
    path.write_text(f"{head}\nwind: {wind}\n{rest}")
    return path


def test_show_prints_and_writes_a_sounding_the_scenario_reads_back(
    tmp_path: Path, grib: Path
) -> None:
    out = tmp_path / "profile.csv"
    res = runner.invoke(
        app,
        [
            "weather",
            "show",
            str(grib),
            "--site",
            "47.1,7.9",
            "--time",
            "2026-12-24T13:00Z",
            "--member",
            "1",
            "--out",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    assert "member 1" in res.output and "altitude_msl_m" in res.output
    assert len(res.output.splitlines()) == 3 + len(LEVELS) + 1
    want = read_gridded_profile(
        grib, GriddedRequest(47.1, 7.9, utc_time("2026-12-24T13:00Z"), member=1)
    )
    s = dropsim.load_scenario(
        scenario_with(
            tmp_path, f"{{model: profile, file: {out}}}", f"{{model: profile, file: {out}}}"
        )
    )
    wind = s.nominal.wind
    ground = 420.0  # the scenario's site.elevation_m; rows below it become one at the ground
    above = want.altitude_msl_m[0] > ground
    np.testing.assert_array_equal(wind.altitude_m[1:], want.altitude_msl_m[0][above] - ground)
    np.testing.assert_array_equal(wind.speed_mps[1:], want.speed_mps[0][above])
    np.testing.assert_array_equal(
        wind.from_direction_rad[1:], want.from_deg[0][above] * (math.pi / 180)
    )
    assert s.nominal.atmosphere.model == "profile"
    # the library's conversion of a member to a profile wind gives the same bits
    direct = member_winds(want, ground)[0]
    for name in ("altitude_m", "speed_mps", "from_direction_rad"):
        np.testing.assert_array_equal(getattr(direct, name), getattr(wind, name), err_msg=name)


def test_show_every_member_writes_an_ensemble_folder(tmp_path: Path, grib: Path) -> None:
    out = tmp_path / "members"
    plot = tmp_path / "profile.png"
    res = runner.invoke(
        app,
        [
            "weather",
            "show",
            str(grib),
            "--site",
            "47.1,7.9",
            "--time",
            "2026-12-24T13:00Z",
            "--out",
            str(out),
            "--plot",
            str(plot),
        ],
    )
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == [
        "member_000.csv",
        "member_001.csv",
        "member_002.csv",
    ]
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    s = dropsim.load_scenario(scenario_with(tmp_path, f"{{model: ensemble, members: {out}}}"))
    assert len(s.wind_ensemble) == 3


def test_show_a_wyoming_sounding(tmp_path: Path) -> None:
    path = tmp_path / "payerne.txt"
    path.write_text(
        wyoming_text(
            [(958.0, 491, 2.4, 0, 85, 4, 230, 6, 279), (850.0, 1474, -3.1, 0, 80, 3, 260, 21, 283)]
        )
    )
    res = runner.invoke(app, ["weather", "show", str(path)])
    assert res.exit_code == 0, res.output
    assert "heights from geopotential height (Wyoming HGHT)" in res.output


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--site", "47,x"], "--site: expected LAT,LON in degrees"),
        (
            ["--site", "60,7.5", "--time", "2026-12-24T13:00Z"],
            "latitude 60 outside the file's grid",
        ),
        (["--site", "47,7.5", "--time", "tomorrow"], "--time: 'tomorrow' is not a time"),
        (["--site", "47,7.5"], "2 valid times from 2026-12-24T12:00:00Z"),
        (
            ["--site", "47,7.5", "--time", "2026-12-24T13:00Z", "--member", "x"],
            "--member: expected",
        ),
        ([], "expected exactly one of --site LAT,LON or --scenario FILE"),
    ],
)
def test_show_bad_input_is_one_line(grib: Path, args: list[str], message: str) -> None:
    res = runner.invoke(app, ["weather", "show", str(grib), *args])
    assert res.exit_code == 2
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], res.output
