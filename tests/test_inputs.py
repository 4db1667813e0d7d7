"""Inputs that cannot silently mislead: one wind-direction convention per key, the prior from
the forecast, plausibility warnings, and the registry of dispersed quantities.

Sources of the requirements: the project's standards (every direction says its convention in
its name; legal but probably wrong input gets a one-line warning; adding a random stream or
quantity must not reshuffle the others) and the paper's section 6 system, whose assumed wind
heading is 0 deg ("the prevailing wind is assumed by the system to travel down range at a
heading of zero degrees"), Slegers & Yakimenko (2011).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dropsim import sim
from dropsim.cli import app
from dropsim.io.fields import ScenarioError
from dropsim.io.plausibility import check_scenario
from dropsim.io.scenario_reader import load_scenario
from dropsim.io.scenario_writer import scenario_to_text
from dropsim.scenario import (
    DISPERSED,
    STREAMS,
    Dispersions,
    Fixed,
    Normal,
    forecast_wind_ned_mps,
    mean_wind_below_ned_mps,
)
from dropsim.truth.parafoil import PARAFOIL_VARIANTS, with_mass
from dropsim.truth.wind import ProfileWind, RampWind

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SHIPPED = sorted(SCENARIOS.glob("*.yaml"))
MONTECARLO = SCENARIOS / "slegers2011_montecarlo.yaml"

#: A valid ramp scenario; the cases edit it.
BASE: dict[str, Any] = {
    "schema_version": 1,
    "target": {"north_m": 0.0, "east_m": 0.0},
    "release": {"north_m": -760.0, "east_m": 0.0, "altitude_m": 700.0},
    "wind": {"model": "ramp", "speed_mps": 4.75, "towards_deg": 0.0},
    "campaign": {"drops": 4, "seed": 1},
}
#: A sounding blowing from 250-290 deg (towards east), a release 3 km upwind at 1500 m.
SOUNDING: dict[str, Any] = {
    "schema_version": 1,
    "target": {"north_m": 1200.0, "east_m": -300.0},
    "release": {"north_m": 1200.0, "east_m": -3300.0, "altitude_m": 1500.0},
    "wind": {
        "model": "profile",
        "table": [
            {"altitude_m": 0.0, "speed_mps": 3.0, "from_deg": 250.0},
            {"altitude_m": 300.0, "speed_mps": 4.0, "from_deg": 260.0},
            {"altitude_m": 600.0, "speed_mps": 5.0, "from_deg": 270.0},
            {"altitude_m": 900.0, "speed_mps": 5.5, "from_deg": 280.0},
            {"altitude_m": 1200.0, "speed_mps": 6.0, "from_deg": 285.0},
            {"altitude_m": 1600.0, "speed_mps": 6.5, "from_deg": 290.0},
        ],
    },
    "campaign": {"drops": 4, "seed": 1},
}
runner = CliRunner()


def write(tmp_path: Path, data: dict[str, Any], name: str = "case.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def edited(base: dict[str, Any], edit: dict[str, Any]) -> dict[str, Any]:
    """``base`` with dotted keys set (value ``...`` deletes the key)."""
    data = yaml.safe_load(yaml.safe_dump(base))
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


# -- one convention per key name -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("edit", "key", "stem"),
    [
        ({"wind.towards_deg": ..., "wind.heading_deg": 0.0}, "wind.heading_deg", ""),
        (
            {"prior.wind": {"speed_mps": 4.75, "heading_deg": 0.0}},
            "prior.wind.heading_deg",
            "",
        ),
        (
            {"dispersions.wind.heading_deg": {"distribution": "normal", "mean": 0, "std": 15}},
            "dispersions.wind.heading_deg",
            "",
        ),
        (
            {"guidance.assumed_wind_heading_deg": 0.0},
            "guidance.assumed_wind_heading_deg",
            "assumed_wind_",
        ),
    ],
    ids=["wind", "prior", "dispersion", "assumed"],
)
def test_old_heading_keys_are_refused_with_a_hint(
    tmp_path: Path, edit: dict[str, Any], key: str, stem: str
) -> None:
    path = write(tmp_path, edited(BASE, edit))
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: {key}: ambiguous wind direction")
    assert f"{stem}towards_deg" in message and f"{stem}from_deg" in message
    # The same through the command line: one line, exit 2.
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2
    assert res.stderr.strip().splitlines() == [f"dropsim: error: {message}"]


def test_from_is_towards_plus_180(tmp_path: Path) -> None:
    towards = load_scenario(
        write(
            tmp_path,
            edited(
                BASE,
                {
                    "wind.towards_deg": 30.0,
                    "guidance.assumed_wind_towards_deg": 30.0,
                    "prior.wind": {"speed_mps": 4.0, "towards_deg": 30.0},
                    "dispersions.wind.towards_deg": {
                        "distribution": "normal",
                        "mean": 30.0,
                        "std": 15.0,
                    },
                },
            ),
            "t.yaml",
        )
    )
    from_ = load_scenario(
        write(
            tmp_path,
            edited(
                BASE,
                {
                    "wind.towards_deg": ...,
                    "wind.from_deg": 210.0,
                    "guidance.assumed_wind_from_deg": 210.0,
                    "prior.wind": {"speed_mps": 4.0, "from_deg": 210.0},
                    "dispersions.wind.from_deg": {
                        "distribution": "normal",
                        "mean": 210.0,
                        "std": 15.0,
                    },
                },
            ),
            "f.yaml",
        )
    )
    rad = math.radians(30.0)
    for sc in (towards, from_):
        wind = sc.nominal.wind
        assert isinstance(wind, RampWind)
        assert wind.towards_rad == pytest.approx(rad, abs=1e-12)
        assert sc.nominal.assumed_wind_towards_rad == pytest.approx(rad, abs=1e-12)
        assert sc.nominal.prior_wind_ned_mps == pytest.approx(
            (4.0 * math.cos(rad), 4.0 * math.sin(rad)), abs=1e-12
        )
    d_t, d_f = towards.dispersions.wind_towards_rad, from_.dispersions.wind_towards_rad
    assert isinstance(d_t, Normal) and isinstance(d_f, Normal)
    assert d_f.std == d_t.std
    assert math.remainder(d_f.mean - d_t.mean, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    for i in range(4):  # the same drops, to rounding
        a = towards.sample(1, i).inputs["wind_towards_rad"]
        b = from_.sample(1, i).inputs["wind_towards_rad"]
        assert math.remainder(float(a) - float(b), 2 * math.pi) == pytest.approx(0.0, abs=1e-12)
    # Written back in the towards convention, the way the fields hold it.
    text = scenario_to_text(from_)
    wind_lines = [line for line in text.splitlines() if not line.startswith("release:")]
    assert not any("heading_deg" in line for line in wind_lines)  # only the vehicle's heading
    assert "assumed_wind_towards_deg: 30.0" in text


def test_both_conventions_at_once_are_refused(tmp_path: Path) -> None:
    path = write(tmp_path, edited(BASE, {"wind.from_deg": 180.0}))
    with pytest.raises(ScenarioError, match=r"wind.from_deg: give either towards_deg or from_deg"):
        load_scenario(path)


# -- the prior from the forecast -----------------------------------------------------------------


def test_without_a_prior_the_flight_software_starts_from_the_forecast(tmp_path: Path) -> None:
    ramp = load_scenario(write(tmp_path, edited(BASE, {"wind.towards_deg": 60.0}), "r.yaml"))
    h = math.radians(60.0)
    assert ramp.nominal.prior_wind_ned_mps == pytest.approx(
        (4.75 * math.cos(h), 4.75 * math.sin(h)), abs=1e-12
    )
    assert ramp.nominal.assumed_wind_towards_rad == pytest.approx(h, abs=1e-12)
    # A profile: the mean of the table below the release altitude, 1500 m (no atmosphere
    # given, so by altitude: the descent time at a constant sink rate), written out here
    # independently of the code: the trapezoids of the rows at 0-1200 m and of the wind at
    # 1500 m, a quarter of the way from the 1200 m row (6.0 m/s from 285 deg) to the 1600 m
    # row (6.5 m/s from 290 deg), in components.
    prof = load_scenario(write(tmp_path, SOUNDING, "p.yaml"))

    def towards(speed: float, from_deg: float) -> np.ndarray:
        t = math.radians(from_deg + 180.0)
        return np.array([speed * math.cos(t), speed * math.sin(t)])

    at_release = 0.25 * towards(6.0, 285.0) + 0.75 * towards(6.5, 290.0)
    rows = [towards(3.0, 250.0), towards(4.0, 260.0), towards(5.0, 270.0)]
    rows += [towards(5.5, 280.0), towards(6.0, 285.0), at_release]
    expected = sum(0.5 * (a + b) * 300.0 for a, b in itertools.pairwise(rows)) / 1500.0
    assert prof.nominal.prior_wind_ned_mps == pytest.approx(tuple(expected), abs=1e-12)
    assert prof.nominal.assumed_wind_towards_rad == pytest.approx(
        math.atan2(expected[1], expected[0]), abs=1e-12
    )
    assert isinstance(prof.nominal.wind, ProfileWind)
    assert forecast_wind_ned_mps(prof.nominal.wind, 1500.0) == pytest.approx(tuple(at_release))
    # Explicit values are still allowed, as the paper's system does (heading 0, calm).
    calm = load_scenario(
        write(
            tmp_path,
            edited(SOUNDING, {"prior.wind": "calm", "guidance.assumed_wind_towards_deg": 0.0}),
            "c.yaml",
        )
    )
    assert calm.nominal.prior_wind_ned_mps is None
    assert calm.nominal.assumed_wind_towards_rad == 0.0


def test_mean_wind_below_the_release() -> None:
    # Linear in altitude from (2, 0) at the ground to (6, 0) at 1000 m: mean 4 m/s to 1000 m,
    # and 3.5 m/s to 500 m once the constant 6 m/s above the table is added up to 1500 m:
    # (1000 * 4 + 500 * 6) / 1500.
    wind = ProfileWind(
        altitude_m=np.array([0.0, 1000.0]),
        speed_mps=np.array([2.0, 6.0]),
        from_direction_rad=np.array([math.pi, math.pi]),
    )
    assert mean_wind_below_ned_mps(wind, 1000.0) == pytest.approx((4.0, 0.0), abs=1e-12)
    assert mean_wind_below_ned_mps(wind, 500.0) == pytest.approx((3.0, 0.0), abs=1e-12)
    assert mean_wind_below_ned_mps(wind, 1500.0) == pytest.approx((14.0 / 3.0, 0.0), abs=1e-12)


def test_flipped_assumed_heading_warns_and_strict_refuses(tmp_path: Path) -> None:
    text = MONTECARLO.read_text()
    assert "assumed_wind_towards_deg: 0.0" in text
    path = tmp_path / "flipped.yaml"
    path.write_text(
        text.replace("assumed_wind_towards_deg: 0.0", "assumed_wind_towards_deg: 180.0")
    )
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 0
    lines = res.stderr.strip().splitlines()
    # then the nominal drop's own warnings: the pattern laid out against the wind flies badly
    assert len(lines) >= 1 and all("nominal drop" in line for line in lines[1:])
    assert lines[0].startswith(
        f"dropsim: warning: {path}: guidance.assumed_wind_towards_deg: the assumed wind blows "
        "towards 180 deg (from 0), 180 deg off the mean wind below the release"
    )
    res = runner.invoke(app, ["validate", str(path), "--strict"])
    assert res.exit_code == 2
    assert res.stderr.strip().splitlines() == [lines[0].replace("warning", "error", 1)]
    for command in (["run", "--drops", "1"], ["fly"], ["budget", "--drops", "1"]):
        out = tmp_path / command[0]
        res = runner.invoke(
            app, [command[0], str(path), *command[1:], "--strict", "--out", str(out)]
        )
        assert res.exit_code == 2, command
        assert "guidance.assumed_wind_towards_deg" in res.stderr
        assert not out.exists()  # refused before anything was flown


#: Shipped scenarios that fly the paper's hand-tuned guidance values on the own drop, to
#: compare with the derived ones: their nominal drop reaches its TIP below the altitude its
#: final turn needs (46-48 m against 62 m, with the assumed wind the mean below the release),
#: and that warning, and only it, is what validate must say of them.
PAPER_VALUES_ON_THE_OWN_DROP = {"own_drop_1500m_paper_guidance", "law_options_sweep"}


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_shipped_scenarios_pass_strict(path: Path) -> None:
    assert check_scenario(load_scenario(path)) == []
    res = runner.invoke(app, ["validate", str(path), "--strict"])
    if path.stem in PAPER_VALUES_ON_THE_OWN_DROP:
        lines = res.stderr.strip().splitlines()
        assert res.exit_code == 2 and len(lines) == 1, res.stderr
        assert "guidance.approach_time_s: the nominal drop reaches its turn initiation" in lines[0]
        return
    assert res.exit_code == 0, res.stderr
    assert res.stderr == ""


# -- the other warnings --------------------------------------------------------------------------


def warning_keys(tmp_path: Path, data: dict[str, Any]) -> list[str]:
    return [w.key for w in check_scenario(load_scenario(write(tmp_path, data)))]


def test_prior_wind_off_the_mean_wind_warns(tmp_path: Path) -> None:
    # Sounding from 250-290 deg: a prior blowing towards 270 deg (from 90) is 175 deg off.
    data = edited(SOUNDING, {"prior.wind": {"speed_mps": 5.0, "towards_deg": 270.0}})
    assert warning_keys(tmp_path, data) == ["prior.wind"]
    # 40 deg off is within the 45 deg allowed (the mean wind blows towards about 95 deg).
    data = edited(SOUNDING, {"prior.wind": {"speed_mps": 5.0, "towards_deg": 135.0}})
    assert warning_keys(tmp_path, data) == []


def test_release_out_of_reach_warns(tmp_path: Path) -> None:
    # At 700 m the trim glide (Vh 6.625, Vv 3.489 m/s) lasts 200.6 s and reaches 1329.0 m
    # about the point a 4.75 m/s wind carries it to, 952.9 m downwind: a target 2 km upwind of
    # the release is 2952.9 - 1329.0 = 1623.9 m out of reach.
    data = edited(BASE, {"release.north_m": 2000.0})
    assert warning_keys(tmp_path, data) == ["release"]
    (w,) = check_scenario(load_scenario(write(tmp_path, data)))
    assert "the target is 1624 m beyond the reach" in w.message


def test_guidance_geometry_that_does_not_fit_warns(tmp_path: Path) -> None:
    # 150 m up: a still-air glide of 285 m, shorter than one circuit of the paper's box
    # (2 x 125 m + 2 pi 37.5 m = 486 m), set here (the derived box fits: 0.7 brake's turn).
    paper_box = {"away_distance_m": 450.0, "cycle_distance_m": 125.0, "turn_radius_m": 37.5}
    low = edited(
        BASE, {"release.north_m": -100.0, "release.altitude_m": 150.0, "guidance": paper_box}
    )
    assert warning_keys(tmp_path, low) == ["guidance.cycle_distance_m"]
    # The vehicle turns no tighter than about 13.5 m at full brake (its steady turn).
    tight = edited(BASE, {"guidance.turn_radius_m": 5.0})
    assert warning_keys(tmp_path, tight) == ["guidance.turn_radius_m"]


def test_zero_width_dispersion_warns(tmp_path: Path) -> None:
    data = edited(
        BASE,
        {
            "dispersions.release.east_offset_m": {"distribution": "normal", "mean": 0, "std": 0},
            "dispersions.wind.speed_mps": {"distribution": "uniform", "low": 4, "high": 4},
            "dispersions.release.north_offset_m": {"distribution": "fixed", "value": 3.0},
        },
    )
    assert warning_keys(tmp_path, data) == [
        "dispersions.release.east_offset_m",
        "dispersions.wind.speed_mps",
    ]


# -- the registry of dispersed quantities --------------------------------------------------------


def test_registry_keeps_the_historical_streams() -> None:
    # The committed campaign was drawn from these (stream, index) pairs: they never change.
    by_field = {q.field: (q.stream, q.index) for q in DISPERSED}
    assert by_field["release_north_m"] == ("release", 0)
    assert by_field["release_east_m"] == ("release", 1)
    assert by_field["release_altitude_m"] == ("release", 2)
    assert by_field["wind_speed_mps"] == ("wind", 0)
    assert by_field["wind_towards_rad"] == ("wind", 1)
    assert by_field["wind_ground_increment_mps"] == ("wind", 2)
    assert (STREAMS["release"], STREAMS["wind"]) == (0, 1)
    pairs = [(q.stream, q.index) for q in DISPERSED]
    assert len(set(pairs)) == len(pairs)  # no two quantities share a random stream
    assert len({q.field for q in DISPERSED}) == len(DISPERSED)
    assert len({(q.group, q.yaml_key) for q in DISPERSED}) == len(DISPERSED)


def test_unknown_dispersion_is_an_error() -> None:
    with pytest.raises(ValueError, match=r"wind_heading_rad: unknown dispersed quantity"):
        Dispersions(wind_heading_rad=Fixed(value=0.0))


MASS = {"distribution": "normal", "mean": 2.3, "std": 0.2}


def test_dispersed_parafoil_mass_changes_only_the_truth(tmp_path: Path) -> None:
    plain = load_scenario(write(tmp_path, BASE, "plain.yaml"))
    heavy = load_scenario(
        write(tmp_path, edited(BASE, {"dispersions.parafoil.mass_kg": MASS}), "m.yaml")
    )
    assert heavy.dispersions.parafoil_mass_kg == Normal(mean=2.3, std=0.2)
    nominal = PARAFOIL_VARIANTS["slegers2011"]
    masses = []
    for i in range(4):
        a, b = plain.sample(1, i), heavy.sample(1, i)
        # Every other input is the very same draw: the mass has its own stream.
        assert {k: v for k, v in b.inputs.items() if k != "parafoil_mass_kg"} == a.inputs
        assert "parafoil_mass_kg" not in a.inputs  # recorded only where it is dispersed
        # The flight software's vehicle is the nominal; only the truth's mass changes.
        assert b.config.parafoil == nominal
        truth = b.config.truth_parafoil
        assert truth is not None and truth.mass_kg == b.inputs["parafoil_mass_kg"]
        # the inertia scales with the mass (truth.parafoil.with_mass), nothing else moves
        assert truth == with_mass(nominal, truth.mass_kg)
        assert truth.Ixx_kgm2 == pytest.approx(nominal.Ixx_kgm2 * truth.mass_kg / 2.3)
        assert dataclasses.replace(b.config, truth_parafoil=None) == a.config
        masses.append(truth.mass_kg)
    assert len(set(masses)) == 4 and all(1.5 < m < 3.1 for m in masses)  # 4 sigma
    # The file round trip keeps it.
    again = load_scenario(write(tmp_path, yaml.safe_load(scenario_to_text(heavy)), "again.yaml"))
    assert again.dispersions.parafoil_mass_kg == heavy.dispersions.parafoil_mass_kg


def test_mass_dispersion_that_can_reach_zero_is_refused(tmp_path: Path) -> None:
    path = write(
        tmp_path,
        edited(
            BASE,
            {"dispersions.parafoil.mass_kg": {"distribution": "normal", "mean": 2.3, "std": 0.5}},
        ),
    )
    with pytest.raises(ScenarioError, match=r"dispersions.parafoil.mass_kg: the dispersed mass"):
        load_scenario(path)


def test_flight_software_never_sees_the_true_mass(monkeypatch: pytest.MonkeyPatch) -> None:
    """The truth flies the heavier vehicle (it sinks faster and lands sooner) while the MPC
    model and the navigation's prior glide are built from the nominal vehicle."""
    nominal = PARAFOIL_VARIANTS["slegers2011"]
    heavy = dataclasses.replace(nominal, mass_kg=3.0)
    config = sim.DropConfig(
        parafoil=nominal,
        release_north_m=-33.0,
        release_east_m=75.0,
        release_altitude_m=93.0,
        start="tip",
        wind=RampWind(speed_mps=3.7, towards_rad=0.0),
        prior_wind_ned_mps=(3.7, 0.0),
    )
    seen: list[Any] = []
    real_controller, real_navigator = sim._controller, sim.Navigator

    def controller(params: Any, *args: Any) -> Any:
        seen.append(("controller", params))
        return real_controller(params, *args)

    def navigator(*args: Any, **kwargs: Any) -> Any:
        seen.append(("prior Vh", kwargs["prior_airspeed_h_mps"]))
        return real_navigator(*args, **kwargs)

    monkeypatch.setattr(sim, "_controller", controller)
    monkeypatch.setattr(sim, "Navigator", navigator)
    light = sim.simulate_drop(config, np.random.default_rng(0))
    loaded = sim.simulate_drop(
        dataclasses.replace(config, truth_parafoil=heavy), np.random.default_rng(0)
    )
    assert light.status == loaded.status == "landed"
    assert loaded.impact_time_s < light.impact_time_s  # sink ~ sqrt(mass): the truth sees it
    assert len(seen) == 4
    assert seen[0] == ("controller", nominal) and seen[2] == ("controller", nominal)
    assert seen[1] == seen[3] == ("prior Vh", sim._trim(nominal).Vh_mps)


def test_dispersions_survive_pickling_to_the_workers() -> None:
    import pickle

    d = Dispersions(release_north_m=Normal(mean=0.0, std=50.0), parafoil_mass_kg=Fixed(value=2.0))
    again = pickle.loads(pickle.dumps(d))
    assert again == d and hash(again) == hash(d)
    assert again.parafoil_mass_kg == Fixed(value=2.0) and again.wind_speed_mps is None
    with pytest.raises(AttributeError, match="immutable"):
        d.release_north_m = Fixed(value=1.0)  # type: ignore[misc]
