"""``dropsim plan``: the launch acceptability region (LAR) and the computed air release point.

The cases are short (120 m releases, 34 s flights) so that a plan is a few dozen drops; the
properties checked are those docs/guide/plan.md states: the bound holds the LAR, the region is
centred on the drift-shifted point, the search finds a dense grid's region with fewer drops
(guided and unguided, calm, a ramp and a sheared sounding), p at a point is the fraction of a
plain campaign there, a point stops once its interval is decided, the budget stops a search
with exit 4, plan.json is checked against its table, a re-plan after a new wind says where the
CARP went, and a killed plan resumes to the identical table.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dropsim.campaign.plan import (
    PlanError,
    PlanSettings,
    _settings_doc,
    decided,
    kinematic_estimate,
    outline_rings,
    plan_release,
    scenario_at,
    stages,
    wilson_interval,
)
from dropsim.campaign.runner import run_campaign
from dropsim.cli import app
from dropsim.io.scenario_reader import load_scenario

ROOT = Path(__file__).resolve().parents[1]

CALM_YAML = """\
schema_version: 1
name: plan_calm
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -150.0, east_m: 0.0, altitude_m: 120.0, heading_deg: 0.0}
start: release
guidance: {away_distance_m: 100.0, cycle_distance_m: 50.0, turn_radius_m: 37.5,
           assumed_wind_towards_deg: 0.0}
sensors: none
wind: {model: ramp, speed_mps: WIND, towards_deg: 0.0, ground_increment_mps: 0.0,
       ramp_top: altitude, ramp_top_altitude_m: 30.0}
campaign: {drops: 1, seed: 3}
simulation: {max_time_s: 300.0}
"""

DISPERSED_YAML = """\
schema_version: 1
name: plan_small
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: RN, east_m: RE, altitude_m: 120.0, heading_deg: 0.0}
start: release
guidance: {away_distance_m: 100.0, cycle_distance_m: 50.0, turn_radius_m: 37.5,
           assumed_wind_towards_deg: 0.0}
sensors: table1
wind: {model: ramp, speed_mps: 2.0, towards_deg: 0.0, ground_increment_mps: 0.0,
       ramp_top: altitude, ramp_top_altitude_m: 30.0}
dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 10.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 10.0}
  wind:
    speed_mps: {distribution: normal, mean: 2.0, std: 0.5}
    ground_increment_mps: {distribution: normal, mean: 0.0, std: 0.5}
campaign: {drops: 10, seed: 3}
simulation: {max_time_s: 300.0}
"""

#: The dispersed case released 150 m upwind, its ramp from each drop's own TIP (the paper's
#: reading, which a plan anchors).
TIP_YAML = (
    DISPERSED_YAML.replace("RN", "-150.0")
    .replace("RE", "0.0")
    .replace("ramp_top: altitude, ramp_top_altitude_m: 30.0", "ramp_top: guidance_tip")
)


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / f"{name}.yaml"
    path.write_text(text)
    return path


def centroid(north: Any, east: Any) -> tuple[float, float]:
    """Area centroid of a polygon (north, east) [m]."""
    y, x = np.asarray(north, float), np.asarray(east, float)
    a = x * np.roll(y, -1) - np.roll(x, -1) * y
    area = a.sum() / 2.0
    return (
        float(((y + np.roll(y, -1)) * a).sum() / (6 * area)),
        float(((x + np.roll(x, -1)) * a).sum() / (6 * area)),
    )


def inside_polygon(n: float, e: float, bn: Any, be: Any) -> bool:
    """Ray casting, north/east polygon."""
    inside = False
    m = len(bn)
    for i in range(m):
        n1, e1, n2, e2 = bn[i], be[i], bn[(i + 1) % m], be[(i + 1) % m]
        if (n1 > n) != (n2 > n):
            e_cross = e1 + (n - n1) * (e2 - e1) / (n2 - n1)
            if e < e_cross:
                inside = not inside
    return inside


# -- statistics ---------------------------------------------------------------------------------


def test_wilson_interval_matches_scipy() -> None:
    """The Wilson score interval (Wilson 1927) against scipy's implementation, to 1e-12."""
    from scipy.stats import binomtest

    for k, n in ((45, 50), (50, 50), (0, 50), (3, 7), (1, 1)):
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        lo, hi = wilson_interval(k, n)
        assert lo == pytest.approx(ci.low, abs=1e-12)
        assert hi == pytest.approx(ci.high, abs=1e-12)


def test_a_point_stops_once_its_interval_is_decided() -> None:
    """Stages of 10, then doubling up to M; with P = 0.9, 0 of 10 is decided (its Wilson
    interval ends at 0.28), 10 of 10 is not (it starts at 0.72), 40 of 40 is (0.912)."""
    assert stages(50) == (10, 20, 40, 50)
    assert stages(7) == (7,)
    assert stages(10) == (10,)
    assert decided(0, 10, 0.9) and not decided(10, 10, 0.9) and decided(40, 40, 0.9)
    assert not decided(45, 50, 0.9)


def test_the_outline_of_a_region_keeps_holes_and_corner_touching_squares_apart() -> None:
    mask = np.zeros((7, 7), dtype=bool)
    mask[1:4, 1:4] = True
    mask[2, 2] = False  # a hole
    mask[4, 4] = True  # touches the block at a corner only: a region of its own
    rings = outline_rings(mask)
    assert len(rings) == 3
    areas = sorted(
        0.5 * sum(r[k - 1][1] * r[k][0] - r[k][1] * r[k - 1][0] for k in range(len(r))) / 4
        for r in rings
    )
    assert areas == [-1.0, 1.0, 9.0]  # the hole clockwise, in lattice cells


def test_settings_are_checked() -> None:
    for bad in ({"radius_m": 0.0}, {"probability": 1.0}, {"drops_per_point": 0}, {"max_drops": 5}):
        with pytest.raises(PlanError):
            PlanSettings(**bad)  # type: ignore[arg-type]
    with pytest.raises(PlanError, match="heading: expected one of into_wind"):
        PlanSettings(heading="upwind")


# -- refusals -----------------------------------------------------------------------------------


def test_a_ramp_at_each_drops_tip_is_anchored_at_the_median_tip_of_the_scenarios_drops(
    tmp_path: Path,
) -> None:
    """wind.ramp_top: guidance_tip would let each point's (and the unguided canopy's) own
    TIP move the wind; the plan fixes the ramp's top at the median TIP altitude of M drops at
    the scenario's own release, so it is the plan of the same scenario with that fixed top."""
    tip_text = TIP_YAML
    sc = load_scenario(write(tmp_path, "tip", tip_text))
    assert sc.truth_depends_on_law
    settings = PlanSettings(
        radius_m=30.0,
        probability=0.8,
        drops_per_point=6,
        resolution_m=80.0,
        heading="scenario",
        unguided=True,
        root_seed=17,
    )
    lines: list[str] = []
    result = plan_release(sc, settings, out_dir=tmp_path / "tip", jobs=1, progress=lines.append)
    anchor = result.anchor
    assert anchor is not None and anchor.drops == 6
    pilot = pd.read_parquet(tmp_path / "tip" / "anchor" / "impacts.parquet")
    tips = pilot["tip_altitude_m"].dropna()
    assert anchor.tips == len(tips) > 0
    assert anchor.altitude_m == round(float(np.median(tips)), 1)
    assert lines[0].startswith("wind.ramp_top: guidance_tip starts the ground-wind ramp")
    # the same plan as the scenario written with the ramp from that altitude
    fixed_text = tip_text.replace(
        "ramp_top: guidance_tip", f"ramp_top: altitude, ramp_top_altitude_m: {anchor.altitude_m!r}"
    )
    fixed = plan_release(
        load_scenario(write(tmp_path, "fixed", fixed_text)),
        settings,
        out_dir=tmp_path / "fixed",
        jobs=1,
    )
    assert fixed.anchor is None
    a = pd.read_parquet(tmp_path / "tip" / "plan.parquet")
    b = pd.read_parquet(tmp_path / "fixed" / "plan.parquet")
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert json.loads((tmp_path / "tip" / "plan.json").read_text())["ramp_anchor"] == {
        "altitude_m": anchor.altitude_m,
        "drops": 6,
        "tips": anchor.tips,
    }


def test_a_drop_starting_at_the_tip_is_refused_in_one_line(tmp_path: Path) -> None:
    res = CliRunner().invoke(
        app,
        ["plan", str(ROOT / "scenarios/slegers2011_fig7.yaml"), "--out", str(tmp_path / "p")],
    )
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "start: a plan moves the release" in lines[0]
    assert not (tmp_path / "p").exists() or not any((tmp_path / "p").iterdir())


def test_bad_options_are_one_line_errors(tmp_path: Path) -> None:
    path = write(tmp_path, "calm", CALM_YAML.replace("WIND", "0.0"))
    res = CliRunner().invoke(app, ["plan", str(path), "--probability", "1.5"])
    assert res.exit_code == 2
    assert res.stderr.strip().splitlines() == [
        "dropsim: error: --probability: expected 0 < P < 1, got 1.5"
    ]


# -- physics ------------------------------------------------------------------------------------


#: A sounding veering from 200 deg at 1 m/s on the ground to 270 deg at 3 m/s at 120 m.
SHEARED_WIND = """wind: {model: profile, table: [
         {altitude_m: 0.0, speed_mps: 1.0, from_deg: 200.0},
         {altitude_m: 60.0, speed_mps: 2.0, from_deg: 240.0},
         {altitude_m: 120.0, speed_mps: 3.0, from_deg: 270.0}]}"""
CALM_WIND = CALM_YAML.split("wind: ")[1].split("campaign:")[0]


def _case(name: str) -> str:
    """The deterministic cases of the brute-force comparison (no dispersion, no sensors)."""
    if name == "calm":
        return CALM_YAML.replace("WIND", "0.0")
    if name == "ramp":
        return CALM_YAML.replace("WIND", "2.0")
    # The sheared case's guidance as it was when the comparison was written (the approach
    # time derived then, the prior the wind at the release), so that a change of the derived
    # defaults does not change the truth the search is compared on: with today's defaults
    # (approach 3.9 s, prior the mean wind below the release) the region has a two-node
    # interior feature the coarse grid does not see (docs/validation/plan-search.md).
    return (
        CALM_YAML.replace("wind: " + CALM_WIND, SHEARED_WIND + "\n")
        .replace(
            "assumed_wind_towards_deg: 0.0}",
            "assumed_wind_towards_deg: 0.0,\n  approach_time_s: 7.62}",
        )
        .replace("campaign:", "prior: {wind: {speed_mps: 3.0, towards_deg: 90.0}}\ncampaign:")
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    ("mode", "wind", "step_m"),
    [("unguided", "calm", 30.0), ("guided", "calm", 80.0), ("guided", "ramp", 80.0),
     ("guided", "sheared", 80.0)],
)  # fmt: skip
def test_refinement_finds_the_dense_grids_boundary_with_fewer_drops(
    tmp_path: Path, mode: str, wind: str, step_m: float
) -> None:
    """Deterministic drops (no dispersion, perfect sensors, one drop a point: p is 0 or 1):
    the search and a dense grid of single drops on the same lattice. The grid flies every
    node of the bound; the search its coarse grid and the cells where p crosses P. Their
    regions' areas agree to 10 %, every node the two decide differently is within one grid
    step of the search's boundary (or is a one-node island or hole of the grid, narrower than
    a coarse cell, which the search does not promise to find: the sheared case has one), and
    the search flies fewer drops. (The grid's points are
    copied into the search's folder first: the same node is the same campaign, so the search
    reads it instead of flying it again, and the test costs the grid alone.)

    The bound holds the region, which is centred on the point the forecast's drift carries
    the still-air reach disc to the target from (target - drift), to half the maneuver margin
    (the law's turns cost more in some directions than in others)."""
    text = _case(wind)
    if mode == "unguided":
        text = text.replace("guidance: {", "guidance: {law: unguided, ").replace(
            "away_distance_m: 100.0, cycle_distance_m: 50.0, turn_radius_m: 37.5,", ""
        )
    sc = load_scenario(write(tmp_path, wind, text))
    common: dict[str, Any] = {
        "radius_m": 80.0 if mode == "unguided" else 40.0,
        "probability": 0.8,
        "drops_per_point": 1,
        "heading": "scenario" if mode == "unguided" else "towards_target",
        "root_seed": 3,
        "unguided": False,
    }
    grid = plan_release(
        sc, PlanSettings(grid_step_m=step_m, **common), out_dir=tmp_path / "g", jobs=1
    ).regions["guided"]
    settings = PlanSettings(resolution_m=step_m, **common)
    (tmp_path / "s").mkdir()
    shutil.copytree(tmp_path / "g" / "points", tmp_path / "s" / "points")
    doc = _settings_doc(sc, settings, None)  # a plan folder with the grid's points in it
    (tmp_path / "s" / "plan_settings.json").write_text(json.dumps(doc))
    search = plan_release(sc, settings, out_dir=tmp_path / "s", jobs=1, resume=True).regions[
        "guided"
    ]
    assert search.stop_reason == "complete" and search.explored_fraction == 1.0
    assert grid.area_m2 > 10 * step_m**2  # a region of many cells
    assert search.area_m2 == pytest.approx(grid.area_m2, rel=0.10)
    assert search.n_drops < grid.n_drops
    # the same lattice: node (i, j) of the search is node (i, j) of the grid
    g, s_ = grid.inside, search.inside
    dh = (g.shape[0] - s_.shape[0]) // 2
    if dh < 0:
        g = np.pad(g, -dh)
    else:
        s_ = np.pad(s_, dh)
    edge = np.zeros_like(s_)
    pad = np.pad(s_, 1, mode="edge")
    for di in range(3):
        for dj in range(3):
            edge |= pad[di : di + s_.shape[0], dj : dj + s_.shape[1]] != s_
    differ = g != s_
    # away from the search's boundary, a difference can only be a one-node island or hole of
    # the grid (narrower than a coarse cell: the search does not promise to find those)
    gp = np.pad(g, 1, mode="edge")
    for i, j in np.argwhere(differ & ~edge):
        neighbours = [gp[i, j + 1], gp[i + 2, j + 1], gp[i + 1, j], gp[i + 1, j + 2]]
        assert all(v != g[i, j] for v in neighbours), (i, j)
    # the bound holds the region, centred on target - drift
    est = search.estimate
    north, east = search.lattice.grids()
    inside = search.inside
    assert np.all(
        np.hypot(north[inside] - est.centre_north_m, east[inside] - est.centre_east_m)
        <= est.radius_m
    )
    if mode == "guided":
        cn, ce = float(north[inside].mean()), float(east[inside].mean())
        assert math.hypot(cn + est.drift_north_m, ce + est.drift_east_m) < est.margin_m / 2.0
        assert search.carp is not None and search.carp.p == 1.0
    else:  # a disc of radius R about the point whose straight glide lands on the target
        glide = kinematic_estimate(sc, settings, "unguided")
        assert glide.radius_m == pytest.approx(glide.margin_m + 80.0)
        far = np.hypot(north[inside] - glide.centre_north_m, east[inside] - glide.centre_east_m)
        assert far.max() <= 80.0 + step_m


@pytest.mark.slow
def test_p_at_a_point_is_the_fraction_of_a_plain_campaign_there(tmp_path: Path) -> None:
    """Same seeds, the release moved in the file: the same drops, so the same fraction."""
    sc = load_scenario(
        write(tmp_path, "d", DISPERSED_YAML.replace("RN", "0.0").replace("RE", "0.0"))
    )
    settings = PlanSettings(
        radius_m=30.0,
        probability=0.8,
        drops_per_point=6,
        resolution_m=80.0,
        heading="scenario",
        unguided=False,
        root_seed=17,
    )
    result = plan_release(sc, settings, out_dir=tmp_path / "plan", jobs=1)
    table = pd.read_parquet(tmp_path / "plan" / "plan.parquet")
    row = table.iloc[2]
    moved = DISPERSED_YAML.replace("RN", repr(float(row["release_north_m"]))).replace(
        "RE", repr(float(row["release_east_m"]))
    )
    path = write(tmp_path, "moved", moved)
    res = CliRunner().invoke(
        app,
        ["run", str(path), "--drops", "6", "--seed", "17", "-j", "1", "--out", str(tmp_path / "c")],
    )
    assert res.exit_code == 0, res.output
    df = pd.read_parquet(tmp_path / "c" / "impacts.parquet")
    within = int(((df["status"] == "landed") & (df["miss_m"] <= 30.0)).sum())
    assert row["p"] == within / 6
    assert row["median_miss_m"] == float(np.median(df["miss_m"]))
    assert result.n_drops == 6 * len(table)
    # and run_campaign on the moved scenario (what the plan flies) equals that file's campaign
    again = run_campaign(
        scenario_at(sc, row["release_north_m"], row["release_east_m"], 0.0),
        n_drops=6,
        root_seed=17,
        jobs=1,
        out_dir=tmp_path / "again",
    )
    a = pd.read_parquet(again.impacts_path)
    pd.testing.assert_series_equal(a["miss_m"], df["miss_m"], check_exact=True)


@pytest.mark.slow
def test_resume_after_a_kill_gives_the_identical_table(tmp_path: Path) -> None:
    path = write(tmp_path, "d", DISPERSED_YAML.replace("RN", "0.0").replace("RE", "0.0"))
    args = [
        "plan", str(path), "--radius-m", "30", "--probability", "0.8", "--drops-per-point", "3",
        "--resolution-m", "100", "--no-unguided", "-j", "1", "-q",
    ]  # fmt: skip
    ref = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "ref")])
    assert ref.exit_code == 0, ref.output
    out = tmp_path / "killed"
    cmd = [sys.executable, "-c", "from dropsim.cli import main; main()", *args, "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            done = list((out / "points").glob("*/impacts.parquet")) if out.exists() else []
            if len(done) >= 3:
                break
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert not (out / "plan.parquet").exists()
    res = CliRunner().invoke(app, [*args, "--out", str(out), "--resume"])
    assert res.exit_code == 0, res.output
    assert "found on disk" in res.output
    a = pd.read_parquet(tmp_path / "ref" / "plan.parquet")
    b = pd.read_parquet(out / "plan.parquet")
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    # a plan is not overwritten without --resume
    again = CliRunner().invoke(app, [*args, "--out", str(out)])
    assert again.exit_code == 2
    assert "--resume continues it" in again.stderr
    # dropsim run from the plan's CARP: the very drops the plan flew there (same seeds)
    carp = a[a["carp"]]
    assert len(carp) == 1
    run = CliRunner().invoke(
        app,
        ["run", str(path), "--release-at", "carp", "--plan", str(out), "--drops", "3", "-j", "1",
         "--out", str(tmp_path / "carp")],
    )  # fmt: skip
    assert run.exit_code == 0, run.output
    assert "release at the CARP of" in run.output
    flown = pd.read_parquet(tmp_path / "carp" / "impacts.parquet")
    there = pd.read_parquet(out / "points" / carp["point"].iloc[0] / "impacts.parquet")
    for column in ("release_north_m", "release_east_m", "miss_m"):
        pd.testing.assert_series_equal(flown[column], there[column], check_exact=True)
    # and it says p there against the plan's (the first 3 of the plan's drops at the CARP)
    radius = float(json.loads((out / "plan.json").read_text())["settings"]["radius_m"])
    within = int(((flown["status"] == "landed") & (flown["miss_m"] <= radius)).sum())
    assert f"p(miss <= {radius:g} m) at the CARP: {within / 3:.2f}" in run.output
    assert f"{within} of 3 drops); the plan: {carp['p'].iloc[0]:.2f}" in run.output
    other = write(tmp_path, "other", DISPERSED_YAML.replace("RN", "5.0").replace("RE", "0.0"))
    bad = CliRunner().invoke(app, ["run", str(other), "--release-at", "carp", "--plan", str(out)])
    assert bad.exit_code == 2
    assert "plan of another scenario" in bad.stderr


# -- deployment ---------------------------------------------------------------------------------


DEPLOYED_YAML = """schema_version: 1
name: deployed
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -150.0, east_m: 0.0, altitude_m: 120.0, heading_deg: 90.0}
start: release
guidance: {law: unguided, assumed_wind_towards_deg: 0.0}
sensors: none
wind: {model: ramp, speed_mps: 2.0, towards_deg: 0.0, ground_increment_mps: 0.0,
       ramp_top: altitude, ramp_top_altitude_m: 30.0}
DEPLOYMENT
campaign: {drops: 1, seed: 3}
simulation: {max_time_s: 300.0}
"""


def test_deployment_moves_the_start_of_flight_by_the_throw_drift_and_height_loss(
    tmp_path: Path,
) -> None:
    """Opening 3 s after a release at 40 m/s heading east, in a 2 m/s wind towards north:
    the throw is (40 + Vh) / 2 * 3 s east (Vh = 6.625 m/s, the trim glide), the drift 6 m
    north, and guided flight starts 30 m lower. Without the section nothing changes."""
    from dropsim.io.scenario_writer import scenario_to_text
    from dropsim.sim import simulate_drop

    text = DEPLOYED_YAML.replace(
        "DEPLOYMENT",
        "deployment: {aircraft_speed_mps: 40.0, opening_time_s: 3.0, altitude_loss_m: 30.0}",
    )
    sc = load_scenario(write(tmp_path, "dep", text))
    plain = load_scenario(write(tmp_path, "plain", DEPLOYED_YAML.replace("DEPLOYMENT", "")))
    assert plain.nominal.deployment is None
    assert "deployment" not in scenario_to_text(plain)
    again = load_scenario(write(tmp_path, "again", scenario_to_text(sc)))
    assert again.nominal.deployment == sc.nominal.deployment
    drop = sc.nominal_drop(sensor_errors=False)
    result = simulate_drop(drop.config, drop.rng)
    start = result.event("release")
    assert start is not None
    vh = sc.trim_Vh_mps
    assert start.north_m == pytest.approx(-150.0 + 6.0, abs=1e-9)
    assert start.east_m == pytest.approx(0.5 * (40.0 + vh) * 3.0, abs=1e-9)
    assert start.altitude_m == pytest.approx(90.0, abs=1e-9)
    # the unguided canopy then glides straight at trim on its heading, carried by the wind:
    # Vh * 90 m / Vv east and 2 m/s * 90 m / Vv north of the opened canopy (0.5 m: the
    # impact is interpolated within a 0.05 s step)
    t = 90.0 / sc.trim_Vv_mps
    assert result.impact_east_m == pytest.approx(start.east_m + vh * t, abs=0.5)
    assert result.impact_north_m == pytest.approx(start.north_m + 2.0 * t, abs=0.5)
    # the plan's kinematic estimate knows the opening too: 30 m less glide
    est = kinematic_estimate(sc, PlanSettings(heading="scenario"), "unguided")
    assert est.descent_time_s == pytest.approx(90.0 / sc.trim_Vv_mps)


@pytest.mark.slow
def test_a_dask_plan_is_the_loky_plan_on_one_cluster(
    tmp_path: Path, local_clusters_started: list[int]
) -> None:
    """--backend dask flies the same drops (each point is a campaign of the runner), and the
    plan's points, and its anchor campaign, share one local cluster instead of one each."""
    started = local_clusters_started
    sc = load_scenario(write(tmp_path, "tip", TIP_YAML))
    settings = PlanSettings(
        radius_m=30.0,
        probability=0.8,
        drops_per_point=3,
        resolution_m=100.0,
        heading="scenario",
        unguided=False,
        root_seed=17,
    )
    one = plan_release(sc, settings, out_dir=tmp_path / "loky", jobs=1)
    dask = plan_release(sc, settings, out_dir=tmp_path / "dask", jobs=2, backend="dask")
    assert started == [2]
    assert dask.anchor == one.anchor
    a = pd.read_parquet(tmp_path / "loky" / "plan.parquet")
    b = pd.read_parquet(tmp_path / "dask" / "plan.parquet")
    assert len(a) > 3
    pd.testing.assert_frame_equal(a, b, check_exact=True)


# -- the budget, the digests, the re-plan -------------------------------------------------------


SMALL_ARGS = [
    "--radius-m", "30", "--probability", "0.8", "--drops-per-point", "3",
    "--resolution-m", "150", "--no-unguided", "-j", "1", "-q",
]  # fmt: skip


def test_rays_and_a_half_update_are_one_line_errors(tmp_path: Path) -> None:
    path = write(tmp_path, "calm", CALM_YAML.replace("WIND", "0.0"))
    res = CliRunner().invoke(app, ["plan", str(path), "--rays", "12"])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dropsim: error: --rays: removed")
    res = CliRunner().invoke(app, ["plan", str(path), "--update-wind", str(path)])
    assert res.exit_code == 2 and "give both" in res.stderr


@pytest.mark.slow
def test_the_budget_stops_the_search_says_what_it_explored_and_exits_4(tmp_path: Path) -> None:
    """Three points of three drops fit in --max-drops 10: the search stops there, gives no
    "empty" answer, and says how much of the bound it explored."""
    path = write(tmp_path, "d", DISPERSED_YAML.replace("RN", "0.0").replace("RE", "0.0"))
    out = tmp_path / "p"
    res = CliRunner().invoke(
        app, ["plan", str(path), *SMALL_ARGS, "--max-drops", "10", "--out", str(out)]
    )
    assert res.exit_code == 4, res.output
    doc = json.loads((out / "plan.json").read_text())
    guided = doc["regions"]["guided"]
    assert guided["stop_reason"] == "max_drops" and guided["n_drops"] <= 10
    assert 0.0 <= guided["explored_fraction"] < 1.0 and not guided["shown_empty"]
    line = next(x for x in res.stdout.splitlines() if x.startswith("guided LAR"))
    assert "% of the reachable region explored" in line
    assert "not found within 10 drops" in line or "the search stopped at 10 drops" in line
    assert "empty" not in line


@pytest.mark.slow
def test_a_re_plan_flies_the_old_carp_first_and_says_where_the_carp_went(
    tmp_path: Path,
) -> None:
    """--update-wind with a YAML wind section: the new wind replaces the forecast and the
    centres of its dispersions (dispersions.wind.speed_mps's mean follows speed_mps); the old
    CARP is flown first (level -1) and p there is printed; the new plan says so in plan.json."""
    text = DISPERSED_YAML.replace("RN", "0.0").replace("RE", "0.0")
    path = write(tmp_path, "d", text)
    old = tmp_path / "old"
    res = CliRunner().invoke(app, ["plan", str(path), *SMALL_ARGS, "--out", str(old)])
    assert res.exit_code == 0, res.output
    wind = tmp_path / "new_wind.yaml"
    wind.write_text(
        "wind: {model: ramp, speed_mps: 3.0, towards_deg: 20.0, ground_increment_mps: 0.0,\n"
        "       ramp_top: altitude, ramp_top_altitude_m: 30.0}\n"
    )
    new = tmp_path / "new"
    res = CliRunner().invoke(
        app,
        ["plan", str(path), *SMALL_ARGS, "--update-wind", str(wind), "--from", str(old),
         "--out", str(new)],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    old_doc = json.loads((old / "plan.json").read_text())
    doc = json.loads((new / "plan.json").read_text())
    carp = old_doc["regions"]["guided"]["carp"]
    assert carp is not None
    assert f"old CARP: N {carp['north_m']:.0f} m E {carp['east_m']:.0f} m" in res.stdout
    assert "at the old CARP under the new wind: N" in res.stdout
    assert doc["update"]["old_carp"] == carp
    table = pd.read_parquet(new / "plan.parquet")
    first = table[table["level"] == -1]
    assert carp["point"] in set(first["point"])
    # the new wind is what the points flew: the old CARP's drops differ from the old plan's
    a = pd.read_parquet(old / "points" / carp["point"] / "impacts.parquet")
    b = pd.read_parquet(new / "points" / carp["point"] / "impacts.parquet")
    assert not np.array_equal(a["miss_m"].to_numpy(), b["miss_m"].to_numpy())
    from dropsim.io.scenario_identity import scenario_with_wind

    sc, notes = scenario_with_wind(path, wind)
    assert sc.nominal.wind.speed_mps == 3.0  # type: ignore[union-attr]
    # the scenario states its assumed wind: kept, and said so
    assert len(notes) == 1 and "assumed wind is the scenario's own" in notes[0]
    assert sc.dispersions.wind_speed_mps.mean == 3.0  # type: ignore[union-attr]
