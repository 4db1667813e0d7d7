"""Issue 11: a drop zone on the Earth, the standard atmosphere, soundings and forecast
uncertainty (docs/model/atmosphere-and-site.md, docs/guide/your-own-drop-zone.md)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from _support import ROOT

from dropsim.campaign.runner import run_drop
from dropsim.frames import Site
from dropsim.io.fields import ScenarioError
from dropsim.io.geodesy import geodetic_to_ned, ned_to_geodetic
from dropsim.io.scenario_identity import scenario_from_stored_text
from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import DISPERSED_BY_FIELD, STREAMS, Fixed, GaussMarkov, Scenario
from dropsim.truth import dynamics
from dropsim.truth import trim as trim_analysis
from dropsim.truth.atmosphere import Atmosphere, isa_density_kgpm3
from dropsim.truth.parafoil import ParafoilParams
from dropsim.truth.wind import ProfileWind

EXAMPLE = ROOT / "scenarios" / "example_site.yaml"

#: A short drop (release 250 m up, 300 m upwind), so that flying a few costs little.
SHORT = """schema_version: 1
name: short
parafoil: slegers2011
{site}
{atmosphere}
target: {{north_m: 100.0, east_m: -50.0}}
release: {{bearing_deg: 270.0, range_m: 300.0, altitude_agl_m: 250.0, heading_deg: 90.0}}
sensors: table1
wind:
  model: profile
  table:
    - {{altitude_m: 0.0, speed_mps: 2.0, from_deg: 260.0}}
    - {{altitude_m: 400.0, speed_mps: 4.0, from_deg: 280.0}}
{dispersions}
campaign: {{drops: 10, seed: 11}}
"""


def short(tmp_path: Path, name: str = "s.yaml", **parts: str) -> Scenario:
    fields = {"site": "", "atmosphere": "", "dispersions": "", **parts}
    p = tmp_path / name
    p.write_text(SHORT.format(**fields))
    return load_scenario(p)


# -- the site -----------------------------------------------------------------------------------


def test_geodetic_round_trip_within_a_millimetre_at_10_km() -> None:
    """lat/lon -> NED -> lat/lon (pymap3d, WGS84) returns every point of a 10 km ring to
    1 mm (the issue's tolerance; the conversion is exact, so round-off is ~1e-9 m)."""
    site = Site.from_degrees(47.0, 8.0, 420.0)
    bearings = np.radians(np.arange(0.0, 360.0, 15.0))
    n, e = 10_000.0 * np.cos(bearings), 10_000.0 * np.sin(bearings)
    lat, lon, h = ned_to_geodetic(n, e, np.zeros_like(n), site)
    n2, e2, d2 = geodetic_to_ned(lat, lon, h, site)
    assert np.max(np.hypot(n2 - n, e2 - e)) < 1e-3
    assert np.max(np.abs(d2)) < 1e-3
    for far in (Site.from_degrees(-33.9, 151.2, 10.0), Site.from_degrees(78.2, 15.6, 0.0)):
        lat, lon, h = ned_to_geodetic(n, e, np.zeros_like(n), far)
        n2, e2, _ = geodetic_to_ned(lat, lon, h, far)
        assert np.max(np.hypot(n2 - n, e2 - e)) < 1e-3


def test_moving_a_site_keeps_impacts_relative_to_the_target_bit_for_bit(tmp_path: Path) -> None:
    """The frame is the local NED of the site: the same offsets at another latitude and
    longitude (same elevation) fly the same drop, only its latitude/longitude differ."""
    a = short(
        tmp_path,
        "a.yaml",
        site="site: {latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 420.0}",
    )
    b = short(
        tmp_path,
        "b.yaml",
        site="site: {latitude_deg: -33.9, longitude_deg: 151.2, elevation_m: 420.0}",
    )
    ra, rb = run_drop(a, 11, 3), run_drop(b, 11, 3)
    assert ra["status"] == rb["status"] == "landed"
    for k in ("impact_north_m", "impact_east_m", "miss_m"):
        assert ra[k] == rb[k]
    assert ra["impact_latitude_deg"] != rb["impact_latitude_deg"]
    # the impact's latitude/longitude map back onto its NED point (to a millimetre)
    n, e, _ = geodetic_to_ned(
        math.radians(rb["impact_latitude_deg"]), math.radians(rb["impact_longitude_deg"]),
        420.0, b.site,
    )  # fmt: skip
    assert math.hypot(float(n) - rb["impact_north_m"], float(e) - rb["impact_east_m"]) < 1e-3
    assert "impact_latitude_deg" not in run_drop(short(tmp_path, "c.yaml"), 11, 3)


def test_geodetic_target_bearing_range_release_and_msl_altitude(tmp_path: Path) -> None:
    """The example site: target given geodetically (1200 m N, 300 m W of the site), the
    release 3 km from it on bearing 275 deg, altitudes above the ground."""
    sc = load_scenario(EXAMPLE)
    nom = sc.nominal
    assert nom.target_north_m == pytest.approx(1200.0, abs=0.01)  # 7-decimal degrees: ~1 cm
    assert nom.target_east_m == pytest.approx(-300.0, abs=0.01)
    dn, de = nom.release_north_m - nom.target_north_m, nom.release_east_m - nom.target_east_m
    assert math.hypot(dn, de) == pytest.approx(3000.0, rel=1e-12)
    assert math.degrees(math.atan2(de, dn)) % 360.0 == pytest.approx(275.0, abs=1e-9)
    assert nom.release_altitude_m == 1500.0 and nom.ground_elevation_m == 420.0
    text = EXAMPLE.read_text().replace("altitude_agl_m: 1500.0", "altitude_msl_m: 1920.0")
    p = tmp_path / "msl.yaml"
    p.write_text(text)
    (tmp_path / "soundings").mkdir()
    (tmp_path / "soundings" / "example_site.csv").write_text(
        (ROOT / "scenarios" / "soundings" / "example_site.csv").read_text()
    )
    assert load_scenario(p).nominal.release_altitude_m == 1500.0
    # the resolved text reads back to the same scenario (what resume compares), its
    # sounding from a campaign folder's copy
    again = _stored_again(sc, tmp_path / "campaign")
    assert again.nominal == sc.nominal and again.site == sc.site


def _resolved(sc: Scenario) -> str:
    from dropsim.io.scenario_writer import scenario_to_text

    return scenario_to_text(sc)


def _stored_again(sc: Scenario, folder: Path) -> Scenario:
    """The scenario read back from its resolved text and a campaign folder's input copies."""
    from dropsim.io.campaign_folder import read_input_copies, write_input_copies

    folder.mkdir()
    write_input_copies(folder, sc.input_files)
    copies = read_input_copies(folder)
    return scenario_from_stored_text(_resolved(sc), str(folder), copies=copies)


@pytest.mark.parametrize(
    ("target", "word"),
    [
        ("{latitude_deg: 47.0, longitude_deg: 8.0}", "needs a site"),
        ("{north_m: 0.0, latitude_deg: 47.0, longitude_deg: 8.0}", "not both"),
        ("{east_m: 0.0}", "north_m"),
    ],
)
def test_bad_placement_is_one_line(tmp_path: Path, target: str, word: str) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text(SHORT.format(site="", atmosphere="", dispersions="").replace(
        "{north_m: 100.0, east_m: -50.0}", target
    ))  # fmt: skip
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    assert "\n" not in str(exc.value) and str(p) in str(exc.value) and word in str(exc.value)


# -- the atmosphere -----------------------------------------------------------------------------

#: U.S. Standard Atmosphere 1976, Table I (geometric altitude): density [kg/m^3].
ISA_1976_TABLE = {0.0: 1.2250, 1000.0: 1.1117, 3000.0: 0.90925, 5000.0: 0.73643}


@pytest.mark.parametrize(("z", "rho"), sorted(ISA_1976_TABLE.items()))
def test_isa_density_matches_the_1976_table(z: float, rho: float) -> None:
    """Within 0.1 % (the issue's tolerance; the table's 5 significant figures are 0.005 %)."""
    assert isa_density_kgpm3(z) == pytest.approx(rho, rel=1e-3)
    assert isa_density_kgpm3(z) == pytest.approx(rho, rel=1e-4)  # in fact to the table's digits


def test_isa_temperature_offset_and_site_elevation() -> None:
    """ISA + dT: the same pressure, density scaled by T / (T + dT); the plant's table is
    the ISA at elevation + altitude above the ground."""
    t = 288.15 - 0.0065 * 1000.0 * 6356766.0 / (6356766.0 + 1000.0)
    assert isa_density_kgpm3(1000.0, 15.0) == pytest.approx(
        isa_density_kgpm3(1000.0) * t / (t + 15.0)
    )
    alt, rho = Atmosphere(model="isa").table(ground_elevation_m=420.0, top_altitude_m=1500.0)
    assert alt[0] == 0.0 and alt[-1] >= 1500.0
    assert rho[0] == pytest.approx(isa_density_kgpm3(420.0), rel=1e-15)
    mid = 1234.5
    assert np.interp(mid, alt, rho) == pytest.approx(isa_density_kgpm3(420.0 + mid), rel=1e-6)


def test_density_is_a_per_step_input_of_the_compiled_kernel() -> None:
    """Kernel == numpy reference at another density; a constant 1.225 table flies exactly
    as the vehicle's own density; a glide in thinner air sinks faster by sqrt(rho0/rho)."""
    params = ParafoilParams()
    plant = dynamics.Plant(params)
    x = trim_analysis.trim(params).state.copy()
    x[dynamics.IX_D] = -1500.0
    wind = np.array([2.0, -1.0, 0.0])
    for rho in (1.225, 1.0, 0.8):
        np.testing.assert_allclose(
            plant.rhs(x, 0.2, wind, air_density_kgpm3=rho),
            dynamics.rhs_reference(x, 0.2, wind, params, air_density_kgpm3=rho),
            rtol=0,
            atol=1e-12,
        )
    table = dynamics.WindTable.uniform(0.0, 0.0)
    a, na = plant.propagate(x, 0.0, 400, 0.05, table)
    b, nb = plant.propagate(x, 0.0, 400, 0.05, table, density=dynamics.DensityTable.constant(1.225))
    assert na == nb and np.array_equal(a[: na + 1], b[: nb + 1])
    rho = 0.9
    c, _ = plant.propagate(x, 0.0, 1200, 0.05, table, density=dynamics.DensityTable.constant(rho))
    sink = lambda s: (s[-1, dynamics.IX_D] - s[-201, dynamics.IX_D]) / 10.0  # noqa: E731
    # steady glide: lift = weight at the same angle of attack, so V scales as rho^-1/2
    assert sink(c) / sink(plant.propagate(x, 0.0, 1200, 0.05, table)[0]) == pytest.approx(
        math.sqrt(1.225 / rho), rel=2e-3
    )


def test_constant_density_scenario_unchanged_bit_for_bit(tmp_path: Path) -> None:
    plain = short(tmp_path, "p.yaml")
    const = short(
        tmp_path, "c.yaml", atmosphere="atmosphere: {model: constant, density_kgpm3: 1.225}"
    )
    isa = short(tmp_path, "i.yaml", atmosphere="atmosphere: {model: isa}",
                site="site: {latitude_deg: 47.0, longitude_deg: 8.0, "
                "elevation_m: 1500.0}")  # fmt: skip
    rp, rc, ri = (run_drop(s, 11, 2) for s in (plain, const, isa))
    for k in ("impact_north_m", "impact_east_m", "miss_m", "impact_time_s"):
        assert rp[k] == rc[k]
    assert ri["impact_time_s"] < rp["impact_time_s"]  # thinner air at 1500-1750 m: a faster descent


# -- soundings and forecast uncertainty ----------------------------------------------------------

GOOD = "altitude_agl_m,speed_mps,from_deg\n0,2,260\n400,4,280\n"


@pytest.mark.parametrize(
    ("body", "word"),
    [
        ("altitude_agl_m,speed_mps,from_deg\n0,2,260\n200,4,280\n", "below the release"),
        ("altitude_agl_m,speed_mps,from_deg\n0,2,260\n400,4,280\n300,4,280\n", "unsorted"),
        ("altitude_agl_m,speed_mps,from_deg\n0,2,260\n0,4,280\n400,4,280\n", "duplicate"),
        ("altitude_agl_m,speed_mps,from_deg\n0,2,260\n400,400,280\n", "not physical"),
        ("altitude_agl_m,speed_mps,from_deg\n0,-2,260\n400,4,280\n", "not physical"),
        ("altitude_agl_m,speed_mps,from_deg\n0,2,460\n400,4,280\n", "0 to 360"),
        ("altitude,speed_mps,from_deg\n0,2,260\n400,4,280\n", "unknown column"),
        ("altitude_msl_m,speed_mps,from_deg\n0,2,260\n400,4,280\n", "elevation"),
        ("altitude_agl_m,speed_mps,from_deg\n0,2,x\n400,4,280\n", "numbers"),
    ],
)
def test_bad_sounding_files_are_one_line_errors(tmp_path: Path, body: str, word: str) -> None:
    (tmp_path / "snd.csv").write_text(body)
    p = tmp_path / "bad.yaml"
    p.write_text(SHORT.format(site="", atmosphere="", dispersions="").replace(
        "  table:\n    - {altitude_m: 0.0, speed_mps: 2.0, from_deg: 260.0}\n"
        "    - {altitude_m: 400.0, speed_mps: 4.0, from_deg: 280.0}\n", "  file: snd.csv\n"
    ))  # fmt: skip
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(str(p)) and "wind.file" in msg and word in msg


def test_sounding_file_equals_the_inline_table_and_converts_units(tmp_path: Path) -> None:
    inline = short(tmp_path, "i.yaml")
    body = "# comment\naltitude_msl_ft,speed_kt,from_deg\n" + "".join(
        f"{(a + 100.0) / 0.3048!r},{s / (1852.0 / 3600.0)!r},{d}\n"
        for a, s, d in ((0.0, 2.0, 260.0), (400.0, 4.0, 280.0))
    )
    (tmp_path / "snd.csv").write_text(body)
    p = tmp_path / "f.yaml"
    p.write_text(SHORT.format(site="", atmosphere="", dispersions="").replace(
        "target: {north_m: 100.0, east_m: -50.0}",
        "target: {north_m: 100.0, east_m: -50.0, elevation_m: 100.0}",
    ).replace(
        "  table:\n    - {altitude_m: 0.0, speed_mps: 2.0, from_deg: 260.0}\n"
        "    - {altitude_m: 400.0, speed_mps: 4.0, from_deg: 280.0}\n", "  file: snd.csv\n"
    ))  # fmt: skip
    wind = load_scenario(p).nominal.wind
    assert isinstance(wind, ProfileWind) and isinstance(inline.nominal.wind, ProfileWind)
    np.testing.assert_allclose(wind.altitude_m, inline.nominal.wind.altitude_m, atol=1e-9)
    np.testing.assert_allclose(wind.speed_mps, inline.nominal.wind.speed_mps, rtol=1e-12)


def test_zero_uncertainty_flies_exactly_as_the_fixed_profile(tmp_path: Path) -> None:
    fixed = short(tmp_path, "f.yaml")
    zero = short(
        tmp_path,
        "z.yaml",
        dispersions="""dispersions:
  forecast:
    speed_scale: 1.0
    rotation_deg: 0.0
    error_profile: {distribution: gauss_markov, std: 0.0, correlation_length_m: 200.0}
""",
    )
    assert zero.sample(11, 4).config.wind == fixed.sample(11, 4).config.wind
    rf, rz = run_drop(fixed, 11, 4), run_drop(zero, 11, 4)
    for k in ("impact_north_m", "impact_east_m", "miss_m", "impact_time_s"):
        assert rf[k] == rz[k]
    assert rz["forecast_speed_scale"] == 1.0 and rz["forecast_error_rms_mps"] == 0.0


def test_dispersed_forecast_is_truth_only_with_its_own_stream(tmp_path: Path) -> None:
    """The flight software is told the forecast (the nominal prior and assumed direction),
    never the drop's truth; the forecast rows draw from the new stream only, so the release
    and sensor draws of every drop are those of the undispersed scenario."""
    base = short(
        tmp_path,
        "b.yaml",
        dispersions="""dispersions:
  release: {north_offset_m: {distribution: normal, mean: 0.0, std: 30.0}}
""",
    )
    disp = short(
        tmp_path,
        "d.yaml",
        dispersions="""dispersions:
  release: {north_offset_m: {distribution: normal, mean: 0.0, std: 30.0}}
  forecast:
    speed_scale: {distribution: normal, mean: 1.0, std: 0.2}
    rotation_deg: {distribution: normal, mean: 0.0, std: 20.0}
    error_profile: {distribution: gauss_markov, std: 1.0, correlation_length_m: 200.0}
""",
    )
    assert STREAMS["forecast"] == 6 and max(v for k, v in STREAMS.items() if k != "forecast") == 5
    for i in range(5):
        a, b = base.sample(11, i), disp.sample(11, i)
        assert a.config.prior_wind_ned_mps == b.config.prior_wind_ned_mps
        assert a.config.assumed_wind_towards_rad == b.config.assumed_wind_towards_rad
        assert a.config.release_north_m == b.config.release_north_m
        assert a.config.sensor_biases == b.config.sensor_biases
        assert a.config.wind != b.config.wind
        same = [k for k in a.inputs if not k.startswith("wind_")]  # wind_*: the truth's summary
        assert {k: b.inputs[k] for k in same} == {k: a.inputs[k] for k in same}


def test_gauss_markov_profile_statistics() -> None:
    """Sample std of each component within 3 % of the stated sigma and the correlation at one
    correlation length within 0.03 of exp(-1) (2000 profiles x 2 components x ~10
    independent lengths: the standard errors are ~0.5 % and ~0.01)."""
    gm = GaussMarkov(std=1.5, correlation_length_m=200.0, altitude_step_m=10.0)
    rng = np.random.default_rng(5)
    profiles = np.array([np.stack(gm.realise(rng, 2000.0)[1:]) for _ in range(2000)])
    values = profiles.reshape(-1, profiles.shape[-1])  # every component, every node
    assert np.std(values) == pytest.approx(1.5, rel=0.03)
    assert abs(np.mean(values)) < 0.05
    lag = 20  # 200 m at 10 m
    corr = np.mean(values[:, :-lag] * values[:, lag:]) / np.var(values)
    assert corr == pytest.approx(math.exp(-1.0), abs=0.03)
    assert np.mean(values[:, :-1] * values[:, 1:]) / np.var(values) == pytest.approx(
        math.exp(-0.05), abs=0.01
    )


def test_ensemble_draws_every_member_at_its_rate(tmp_path: Path) -> None:
    """3 members, 3000 drops: each drawn 1000 +- 4 binomial sigma (26); the forecast is
    their mean; a Fixed member (a budget at its mean) flies the forecast."""
    rows = [
        f"{{altitude_m: 0.0, speed_mps: {s:g}, from_deg: 260.0}}, "
        f"{{altitude_m: 400.0, speed_mps: {s + 2:g}, from_deg: 280.0}}"
        for s in (1.0, 2.0, 3.0)
    ]
    members = "".join(f"    - table: [{r}]\n" for r in rows)
    p = tmp_path / "e.yaml"
    p.write_text(SHORT.format(site="", atmosphere="", dispersions="").replace(
        "  model: profile\n  table:\n    - {altitude_m: 0.0, speed_mps: 2.0, from_deg: 260.0}\n"
        "    - {altitude_m: 400.0, speed_mps: 4.0, from_deg: 280.0}\n",
        "  model: ensemble\n  members:\n" + members,
    ))  # fmt: skip
    sc = load_scenario(p)
    assert len(sc.wind_ensemble) == 3
    counts = np.bincount(
        [int(sc.sample(11, i).inputs["forecast_member"]) for i in range(3000)], minlength=3
    )
    assert np.all(np.abs(counts - 1000) < 4 * math.sqrt(3000 * (1 / 3) * (2 / 3)))
    mean = sc.nominal.wind
    assert isinstance(mean, ProfileWind)
    np.testing.assert_allclose(mean.speed_mps, [2.0, 4.0], rtol=1e-12)
    k = int(sc.sample(11, 7).inputs["forecast_member"])
    assert sc.sample(11, 7).config.wind == sc.wind_ensemble[k]
    at_mean = replace(sc, dispersions=sc.dispersions.replace(forecast_member=Fixed(value=1.5)))
    assert at_mean.sample(11, 7).config.wind == sc.nominal.wind
    assert DISPERSED_BY_FIELD["forecast_member"].from_wind_section
    again = _stored_again(sc, tmp_path / "campaign")
    assert again.wind_ensemble == sc.wind_ensemble and again.dispersions == sc.dispersions


def test_gauss_markov_refused_for_a_scalar_quantity(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as exc:
        short(
            tmp_path,
            dispersions="""dispersions:
  release: {north_offset_m: {distribution: gauss_markov, std: 1.0, correlation_length_m: 100.0}}
""",
        )
    assert "dispersions.release.north_offset_m" in str(exc.value)


def test_example_site_passes_strict_validation() -> None:
    from typer.testing import CliRunner

    from dropsim.cli import app

    result = CliRunner().invoke(app, ["validate", "--strict", str(EXAMPLE)])
    assert result.exit_code == 0, result.output


def test_a_drops_geodetic_point_is_pymap3ds_to_round_off() -> None:
    """A drop's impact columns use the scalar conversion (``ned_point_to_geodetic``, math
    only, so no numpy dispatch); it must agree with pymap3d's closed form (You 2000) at sites
    from pole to pole and points 30 km away: to 4 round-offs of an angle (1e-15 rad, 6 nm on
    the ground) and a micrometre in height."""
    from dropsim.io.geodesy import ned_point_to_geodetic

    rng = np.random.default_rng(7)
    for lat0 in (-89.9, -60.0, -33.9, 0.0, 45.0, 80.0, 89.9):
        for lon0 in (-179.9, 0.0, 151.2):
            site = Site(latitude_rad=math.radians(lat0), longitude_rad=math.radians(lon0),
                        height_m=420.0)  # fmt: skip
            for n, e, d in rng.uniform((-3e4, -3e4, -5e3), (3e4, 3e4, 3e3), (20, 3)).tolist():
                lat, lon, h = ned_point_to_geodetic(n, e, d, site)
                ref = [float(v) for v in ned_to_geodetic(n, e, d, site)]
                assert abs(lat - ref[0]) <= 4 * 2.2e-16 * math.pi
                assert abs(math.remainder(lon - ref[1], 2 * math.pi)) <= 4 * 2.2e-16 * math.pi
                assert abs(h - ref[2]) <= 1e-6


# -- issue 21 item 4: sounding and ensemble inputs that were unclear or misread ------------------

PROFILE_TABLE = (
    "  model: profile\n  table:\n    - {altitude_m: 0.0, speed_mps: 2.0, from_deg: 260.0}\n"
    "    - {altitude_m: 400.0, speed_mps: 4.0, from_deg: 280.0}\n"
)


def with_wind(tmp_path: Path, wind: str, name: str = "w.yaml") -> Path:
    p = tmp_path / name
    text = SHORT.format(site="", atmosphere="", dispersions="")
    assert PROFILE_TABLE in text
    p.write_text(text.replace(PROFILE_TABLE, wind))
    return p


def one_line_error(path: Path) -> str:
    with pytest.raises(ScenarioError) as exc:
        load_scenario(path)
    msg = str(exc.value)
    assert "\n" not in msg and msg.startswith(str(path)), msg
    return msg


def test_a_sounding_with_a_byte_order_mark_reads_as_without(tmp_path: Path) -> None:
    """A spreadsheet's CSV starts with U+FEFF; it is no part of the first column's name."""
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + GOOD.encode())
    (tmp_path / "plain.csv").write_text(GOOD)
    bom = load_scenario(with_wind(tmp_path, "  model: profile\n  file: bom.csv\n", "b.yaml"))
    plain = load_scenario(with_wind(tmp_path, "  model: profile\n  file: plain.csv\n", "p.yaml"))
    assert bom.nominal.wind == plain.nominal.wind


@pytest.mark.parametrize(
    ("target", "word"),
    [("/dev/zero", "a character device, not a file"), ("folder", "a folder, not a file"),
     ("absent.csv", "no such file")],
)  # fmt: skip
def test_a_sounding_that_is_not_a_file_says_what_it_is(
    tmp_path: Path, target: str, word: str
) -> None:
    (tmp_path / "folder").mkdir()
    msg = one_line_error(with_wind(tmp_path, f"  model: profile\n  file: {target}\n"))
    assert "wind.file" in msg and word in msg


def test_an_ensemble_folder_is_read_from_any_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``members: folder/`` is relative to the scenario's folder, joined once: the same
    members from the scenario's folder and from elsewhere."""
    (tmp_path / "snd").mkdir()
    for k in (1, 2):
        (tmp_path / "snd" / f"m{k}.csv").write_text(GOOD.replace(",2,", f",{k},"))
    p = with_wind(tmp_path, "  model: ensemble\n  members: snd/\n")
    monkeypatch.chdir(tmp_path)
    here = load_scenario(p.name)
    monkeypatch.chdir(tmp_path.parent)  # the scenario named by a relative path
    elsewhere = load_scenario(Path(tmp_path.name) / p.name)
    assert len(elsewhere.wind_ensemble) == 2 and elsewhere.wind_ensemble == here.wind_ensemble
    speeds = sorted(float(w.speed_mps[0]) for w in elsewhere.wind_ensemble)
    assert speeds == [1.0, 2.0]


@pytest.mark.parametrize(
    ("members", "word"),
    [
        ("[]", "at least 2 members, got 0"),
        ("[snd/m1.csv]", "at least 2 members, got 1"),
        ("[[snd/m1.csv, snd/m2.csv], snd/m1.csv]", "members are not nested"),
        ("{file: snd/m1.csv}", "expected a list of members"),
        ("one/", "at least 2 members, found 1 CSV sounding"),
        ("none/", "found 0 CSV soundings"),
        ("zero/", "a character device"),
    ],
)
def test_an_ensemble_of_too_few_or_nested_members_is_one_clear_line(
    tmp_path: Path, members: str, word: str
) -> None:
    for d in ("snd", "one", "none", "zero"):
        (tmp_path / d).mkdir()
    for name in ("snd/m1.csv", "snd/m2.csv", "one/m1.csv", "zero/m1.csv"):
        (tmp_path / name).write_text(GOOD)
    (tmp_path / "zero" / "m2.csv").symlink_to("/dev/zero")  # not counted as a member
    msg = one_line_error(with_wind(tmp_path, f"  model: ensemble\n  members: {members}\n"))
    assert "wind.members" in msg and word in msg, msg
