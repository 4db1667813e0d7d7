"""Issue 11: a sounding's temperature and pressure (or density) set the density profile the
plant flies (``atmosphere: {model: profile, ...}``,
docs/model/atmosphere-and-site.md#a-measured-density-profile)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dropsim.campaign.runner import run_drop
from dropsim.io.campaign_folder import read_input_copies, write_input_copies
from dropsim.io.fields import ScenarioError
from dropsim.io.plausibility import check_scenario
from dropsim.io.scenario_identity import scenario_from_stored_text
from dropsim.io.scenario_reader import load_scenario
from dropsim.io.scenario_writer import scenario_to_text
from dropsim.truth.atmosphere import (
    ISA_G0_MPS2,
    ISA_LAPSE_KPM,
    ISA_P0_PA,
    ISA_R_JPKGK,
    ISA_T0_K,
    Atmosphere,
    density_from_temperature_pressure_kgpm3,
    isa_density_kgpm3,
)

#: A short drop at a site 1500 m above sea level (release 250 m above the ground).
SHORT = """schema_version: 1
name: short
parafoil: slegers2011
site: {{latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 1500.0}}
{atmosphere}
target: {{north_m: 100.0, east_m: -50.0}}
release: {{bearing_deg: 270.0, range_m: 300.0, altitude_agl_m: 250.0, heading_deg: 90.0}}
sensors: table1
wind:
  model: profile
  file: {wind_file}
campaign: {{drops: 4, seed: 11}}
"""

WIND_ONLY = "altitude_agl_m,speed_mps,from_deg\n0,2,260\n400,4,280\n"


def isa_rows(altitudes_msl_m: list[float]) -> list[tuple[float, float, float]]:
    """(altitude MSL, temperature K, pressure Pa) of the 1976 standard troposphere, written
    out from its own formulas (T = T0 + L H, p = p0 (T / T0)^(-g0 / (R L)), H geopotential)."""
    rows = []
    for z in altitudes_msl_m:
        h = 6_356_766.0 * z / (6_356_766.0 + z)
        t = ISA_T0_K + ISA_LAPSE_KPM * h
        p = ISA_P0_PA * (t / ISA_T0_K) ** (-ISA_G0_MPS2 / (ISA_R_JPKGK * ISA_LAPSE_KPM))
        rows.append((z, t, p))
    return rows


def write(tmp_path: Path, atmosphere: str, wind_file: str = "wind.csv", name: str = "s.yaml"):
    if not (tmp_path / "wind.csv").exists():
        (tmp_path / "wind.csv").write_text(WIND_ONLY)
    p = tmp_path / name
    p.write_text(SHORT.format(atmosphere=atmosphere, wind_file=wind_file))
    return p


def test_sea_level_standard_day_is_the_isa_density() -> None:
    """15 C and 1013.25 hPa give 1.2250 kg/m^3 (U.S. Standard Atmosphere 1976, sea level;
    the standard prints 1.2250, so 5e-5 is the rounding of its last digit)."""
    rho = density_from_temperature_pressure_kgpm3(288.15, 101_325.0)
    assert rho == pytest.approx(1.2250, abs=5e-5)


def test_a_sounding_of_the_isa_flies_like_the_isa(tmp_path: Path) -> None:
    """A sounding whose temperature and pressure are the standard atmosphere's, every 100 m
    from 1450 to 1850 m MSL (one row below the ground, which is replaced by one at it), gives
    the ISA's density to linear-interpolation error (dz^2 rho''/8 ~ 2e-5 relative over
    100 m), and its drop lands within 0.5 m of the same drop in ``model: isa`` (the plant's
    ISA table is 10 m apart; 2e-5 of the density moves a 250 m descent by millimetres, the
    bound leaves room for the closed loop amplifying it)."""
    rows = isa_rows([1450.0, 1550.0, 1650.0, 1750.0, 1850.0])
    text = "# an ISA day\naltitude_msl_m,temperature_C,pressure_hPa,speed_mps,from_deg\n"
    text += "".join(f"{z},{t - 273.15},{p / 100.0},3,270\n" for z, t, p in rows)
    (tmp_path / "snd.csv").write_text(text)
    prof = load_scenario(
        write(tmp_path, "atmosphere: {model: profile, file: snd.csv}", name="p.yaml")
    )
    isa = load_scenario(write(tmp_path, "atmosphere: {model: isa}", name="i.yaml"))
    atm = prof.nominal.atmosphere
    assert atm is not None and atm.model == "profile"
    assert atm.profile_altitude_m[0] == 0.0  # the row below the ground became one at it
    for z in (0.0, 125.0, 250.0, 330.0):
        assert atm.density_at_kgpm3(1500.0 + z, ground_elevation_m=1500.0) == pytest.approx(
            isa_density_kgpm3(1500.0 + z), rel=5e-5
        )
    a, b = run_drop(prof, 11, 0), run_drop(isa, 11, 0)
    assert a["status"] == b["status"] == "landed"
    assert np.hypot(a["impact_north_m"] - b["impact_north_m"],
                    a["impact_east_m"] - b["impact_east_m"]) < 0.5  # fmt: skip


def test_thinner_measured_air_descends_faster(tmp_path: Path) -> None:
    """Lift = weight at the trim angle of attack: the sink rate scales as rho^-1/2, so a
    density 20 % below another's lands sooner (about 1 - sqrt(0.8) = 11 % in time; the
    bound 5 % allows the turns and the flare of the closed loop)."""
    dense = "atmosphere: {model: profile, table: [{altitude_m: 0, density_kgpm3: 1.1}, " \
        "{altitude_m: 400, density_kgpm3: 1.1}]}"  # fmt: skip
    thin = dense.replace("1.1}", "0.88}")
    a = run_drop(load_scenario(write(tmp_path, dense, name="d.yaml")), 11, 1)
    b = run_drop(load_scenario(write(tmp_path, thin, name="t.yaml")), 11, 1)
    assert b["impact_time_s"] < 0.95 * a["impact_time_s"]


def test_inline_temperature_and_pressure_rows(tmp_path: Path) -> None:
    atm = load_scenario(
        write(
            tmp_path,
            "atmosphere: {model: profile, table: [{altitude_m: 0, temperature_K: 278.4, "
            "pressure_Pa: 84556}, {altitude_m: 500, temperature_K: 275.2, pressure_Pa: 79495}]}",
        )
    ).nominal.atmosphere
    assert atm is not None
    assert atm.profile_density_kgpm3 == pytest.approx(
        (84556 / (ISA_R_JPKGK * 278.4), 79495 / (ISA_R_JPKGK * 275.2)), rel=1e-12
    )


def test_the_stored_scenario_keeps_the_profile(tmp_path: Path) -> None:
    """A results file stores the scenario as text, naming the sounding; reading it back
    from the campaign folder's copy gives the same density, with the original gone."""
    rows = isa_rows([1500.0, 1700.0, 1900.0])
    text = "altitude_msl_m,temperature_K,pressure_Pa\n"
    text += "".join(f"{z},{t},{p}\n" for z, t, p in rows)
    (tmp_path / "thermo.csv").write_text(text)
    sc = load_scenario(write(tmp_path, "atmosphere: {model: profile, file: thermo.csv}"))
    stored = scenario_to_text(sc)
    assert "file: thermo.csv" in stored and "density_kgpm3" not in stored
    campaign = tmp_path / "campaign"
    campaign.mkdir()
    write_input_copies(campaign, sc.input_files)
    (tmp_path / "thermo.csv").unlink()
    again = scenario_from_stored_text(stored, "stored", copies=read_input_copies(campaign))
    assert again.nominal.atmosphere == sc.nominal.atmosphere


def test_a_wind_sounding_may_carry_temperature_and_pressure(tmp_path: Path) -> None:
    """One file for both: the wind reads its columns, the atmosphere its own."""
    (tmp_path / "both.csv").write_text(
        "altitude_agl_m,speed_kt,from_deg,temperature_C,pressure_hPa\n"
        "0,4,250,12.0,845.6\n400,6,265,9.4,805.0\n"
    )
    sc = load_scenario(
        write(tmp_path, "atmosphere: {model: profile, file: both.csv}", wind_file="both.csv")
    )
    assert sc.nominal.atmosphere is not None
    assert sc.nominal.atmosphere.profile_density_kgpm3[0] == pytest.approx(
        84560.0 / (ISA_R_JPKGK * 285.15), rel=1e-12
    )


@pytest.mark.parametrize(
    ("body", "word"),
    [
        ("altitude_agl_m,temperature_C\n0,12\n400,9\n", "no density"),
        ("altitude_agl_m,pressure_hPa\n0,845\n400,805\n", "no density"),
        (
            "altitude_agl_m,temperature_C,pressure_hPa,density_kgpm3\n0,12,845,1\n400,9,805,1\n",
            "more than one way",
        ),
        ("altitude_agl_m,temperature_K,pressure_hPa\n0,12,845\n400,9,805\n", "not physical"),
        ("altitude_agl_m,temperature_C,pressure_Pa\n0,12,845\n400,9,805\n", "not physical"),
        ("altitude_agl_m,density_kgpm3\n0,12\n400,9\n", "not physical"),
        ("altitude_agl_m,density_kgpm3\n20,1.0\n400,1.0\n", "starts 20 m above the ground"),
        ("altitude_agl_m,density_kgpm3\n0,1.0\n200,1.0\n", "below the release"),
        ("altitude_agl_m,density_kgpm3\n0,1.0\n0,1.0\n400,1.0\n", "duplicate"),
        ("altitude_agl_m,density_kgpm3,humidity\n0,1.0,3\n400,1.0,3\n", "unknown column"),
        ("altitude_agl_m,density_kgpm3\n0,1.0\n400,x\n", "numbers"),
    ],
)
def test_bad_density_soundings_are_one_line_errors(tmp_path: Path, body: str, word: str) -> None:
    (tmp_path / "bad.csv").write_text(body)
    with pytest.raises(ScenarioError) as err:
        load_scenario(write(tmp_path, "atmosphere: {model: profile, file: bad.csv}"))
    message = str(err.value)
    assert "\n" not in message and word in message, message
    assert "atmosphere.file" in message and "bad.csv" in message


def test_profile_needs_exactly_one_source(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="exactly one of table"):
        load_scenario(write(tmp_path, "atmosphere: {model: profile}"))


def test_a_density_far_from_the_standard_day_warns(tmp_path: Path) -> None:
    """At 1500 m MSL the ISA gives 1.058 kg/m^3: a sounding of 1.225 there (the sea-level
    value, as if the ground elevation were forgotten) is 16 % off and warns; 1.10 (4 %)
    does not."""
    rows = "atmosphere: {{model: profile, table: [{{altitude_m: 0, density_kgpm3: {}}}, " \
        "{{altitude_m: 400, density_kgpm3: {}}}]}}"  # fmt: skip
    far = load_scenario(write(tmp_path, rows.format(1.225, 1.18), name="f.yaml"))
    near = load_scenario(write(tmp_path, rows.format(1.10, 1.06), name="n.yaml"))
    warned = [w for w in check_scenario(far) if w.key == "atmosphere"]
    assert len(warned) == 1 and "+16 %" in warned[0].message
    assert not [w for w in check_scenario(near) if w.key == "atmosphere"]


def test_profile_atmosphere_validates_its_rows() -> None:
    with pytest.raises(ValueError, match="from the ground"):
        Atmosphere(model="profile", profile_altitude_m=(5.0, 10.0),
                   profile_density_kgpm3=(1.0, 1.0))  # fmt: skip
    with pytest.raises(ValueError, match="strictly increasing"):
        Atmosphere(model="profile", profile_altitude_m=(0.0, 0.0),
                   profile_density_kgpm3=(1.0, 1.0))  # fmt: skip
    with pytest.raises(ValueError, match="only a profile"):
        Atmosphere(model="isa", profile_altitude_m=(0.0,), profile_density_kgpm3=(1.0,))
