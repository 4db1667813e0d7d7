"""The guidance values derived from the vehicle and the forecast, and the nominal-drop warnings.

Sources: the rule of docs/model/guidance.md#derived-pattern-values (eq. 4, 5 and 9 of
Slegers & Yakimenko 2011 with the forecast profile), the paper's section 6 system (Vh 6.82,
Vv 3.05 m/s, R 37.5 m, W = -3.4 m/s) for a closed-form case, and the own drop of
``scenarios/own_drop_1500m.yaml`` (issue 23: with the earlier fixed-share rule its nominal drop
began the final turn at 24 m and missed by 68.7 m).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from typer.testing import CliRunner

from dropsim.cli import app
from dropsim.gnc import analytic
from dropsim.gnc.guidance.derived import (
    APPROACH_TURN_RADII,
    CYCLE_TURN_RADII,
    EXIT_SHARE_OF_RELEASE,
    HOMING_TIME_S,
    MAX_TURN_RATE_RADPS,
    MIN_TURN_RATE_RADPS,
    WINDY_TIP_SHARE,
    DerivedPattern,
    choose_pattern,
    derive_pattern,
)
from dropsim.io.plausibility import MAX_NOMINAL_MISS_M, nominal_drop_warnings
from dropsim.io.scenario_reader import load_scenario
from dropsim.sim import simulate_drop

ROOT = Path(__file__).resolve().parents[1]
OWN_DROP = ROOT / "scenarios" / "own_drop_1500m.yaml"
runner = CliRunner()

# The paper's section 6 system (quoted glide), its turn radius and wind.
VH, VV, R, W = 6.82, 3.05, 37.5, -3.4


def constant(w_mps: float, cross_mps: float = 0.0) -> dict[str, np.ndarray]:
    return {
        "altitude_m": np.array([0.0, 3000.0]),
        "W_mps": np.array([w_mps, w_mps]),
        "W_cross_mps": np.array([cross_mps, cross_mps]),
    }


def sheared(aloft_mps: float, ground_mps: float, top_m: float = 1500.0) -> dict[str, np.ndarray]:
    return {
        "altitude_m": np.array([0.0, top_m]),
        "W_mps": np.array([ground_mps, aloft_mps]),
        "W_cross_mps": np.zeros(2),
    }


def derive(release_m: float = 700.0, **profile: np.ndarray) -> DerivedPattern:
    return derive_pattern(
        Vh_mps=VH, Vv_mps=VV, turn_radius_m=R, release_altitude_m=release_m, **profile
    )


def test_constant_wind_gives_the_closed_form() -> None:
    """In a constant wind nothing is added to the margin, and the box is the TIP's distance
    of eq. (5) plus a half turn and 3 tau of homing at Vh - W (exact: the way back is
    integrated in whole steps of a constant speed)."""
    d = derive(**constant(W))
    t_turn = math.pi * R / VH
    margin = APPROACH_TURN_RADII * R / VH
    tip = -(W * t_turn + (VH + W) * margin)
    assert d.approach_time_s == pytest.approx(margin, abs=1e-3)
    assert d.shear_delay_s == pytest.approx(0.0, abs=1e-3)
    assert d.tip_upwind_m == pytest.approx(tip, rel=1e-12)
    assert d.away_distance_m == pytest.approx(tip + (VH - W) * (t_turn + HOMING_TIME_S), rel=1e-9)
    assert d.cycle_distance_m == pytest.approx(CYCLE_TURN_RADII * R, rel=1e-12)
    # the paper's own box was 450 m: the rule's is 390 m, the same pattern a little closer
    assert 380.0 < d.away_distance_m < 400.0
    assert d.tip_altitude_m == pytest.approx(VV * (t_turn + margin), abs=0.05)


def test_exit_leaves_the_way_back_the_turn_and_the_margin_in_a_shear() -> None:
    """Eq. (9)'s exit from the box's far side, planned with the wind at the exit altitude, and
    the way back flown down the profile (integrated here independently, by scipy) reach the
    TIP with the final turn and the margin left."""
    prof = sheared(aloft_mps=-9.0, ground_mps=-3.0)
    d = derive(release_m=1500.0, **prof)
    assert d.shear_delay_s > 1.0  # a weakening wind costs approach time

    def W_at(h: float) -> float:
        return float(np.interp(h, prof["altitude_m"], prof["W_mps"]))

    far = d.away_distance_m + d.cycle_distance_m
    h = 1000.0
    for _ in range(100):  # eq. (9) with the wind where the exit is
        h = -analytic.zstart_m(VH, VV, W_at(h), R, far, d.approach_time_s)

    def rhs(_t: float, s: np.ndarray) -> list[float]:
        return [VH - W_at(s[1]), -VV]

    def at_tip(_t: float, s: np.ndarray) -> float:
        return s[0] - (far - d.tip_upwind_m)

    at_tip.terminal = True  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0.0, 1000.0), [0.0, h], events=at_tip, rtol=1e-9, atol=1e-9)
    arrival = float(sol.y_events[0][0][1])
    needed = VV * (math.pi * R / VH + d.margin_approach_s)
    # 0.5 m: the module integrates the way back in 0.5 s steps of a sink of 3 m/s
    assert arrival == pytest.approx(needed, abs=0.5)
    assert d.tip_altitude_m == pytest.approx(needed, abs=0.05)


def test_monotone_in_wind_and_shear_and_not_in_release_altitude() -> None:
    aways = [derive(**constant(-f * VH)).away_distance_m for f in (0.0, 0.5, 0.9, 1.2)]
    assert aways == sorted(aways) and aways[0] < aways[-1]  # a stronger wind, a farther box
    approaches = [derive(**sheared(-9.0, g)).approach_time_s for g in (-9.0, -6.0, -3.0, 0.0)]
    assert approaches == sorted(approaches)  # a stronger shear, more approach planned
    exits = [derive(**sheared(-9.0, g)).exit_altitude_m for g in (-9.0, -6.0, -3.0, 0.0)]
    assert exits == sorted(exits)
    # the box does not grow with the release (the fixed share of the range did)
    boxes = {round(derive(release_m=h, **constant(W)).away_distance_m, 9) for h in (300, 3000)}
    assert len(boxes) == 1
    assert not derive(release_m=100.0, **constant(W)).em_flown


def test_crosswind_slows_the_way_back_and_shortens_the_box() -> None:
    calm_cross = derive(**constant(W))
    cross = derive(**constant(W, cross_mps=4.0))
    assert cross.away_distance_m < calm_cross.away_distance_m


def test_bad_profile_is_refused() -> None:
    with pytest.raises(ValueError, match="altitude_m"):
        derive(altitude_m=np.array([0.0, 0.0]), W_mps=np.zeros(2), W_cross_mps=np.zeros(2))
    with pytest.raises(ValueError, match="Vv_mps"):
        derive_pattern(
            Vh_mps=VH, Vv_mps=0.0, turn_radius_m=R, release_altitude_m=700.0, **constant(W)
        )


def with_radius(
    radius_m: float, exit_m: float = 100.0, tip_wind_mps: float = 0.0
) -> DerivedPattern:
    return dataclasses.replace(
        derive(**constant(W)),
        turn_radius_m=radius_m,
        exit_altitude_m=exit_m,
        tip_wind_mps=tip_wind_mps,
    )


def test_choose_pattern_in_a_strong_wind_takes_the_tightest_turn_the_final_turn_can_fly() -> None:
    windy = -1.1 * WINDY_TIP_SHARE * VH  # a headwind on the final approach, above the share
    limit_m = VH / MAX_TURN_RATE_RADPS  # the radius turned at the final turn's rate limit
    cands = [with_radius(k * limit_m, tip_wind_mps=windy) for k in (2.0, 1.2, 0.8)]
    assert choose_pattern(cands, VH, 700.0) is cands[1]  # the 0.8 one turns faster than the limit
    assert choose_pattern(cands[2:], VH, 700.0) is cands[2]  # none slow enough: the lightest


def test_choose_pattern_in_a_light_wind_takes_the_lightest_turn_that_fits() -> None:
    light = -0.9 * WINDY_TIP_SHARE * VH
    slow = VH / MIN_TURN_RATE_RADPS * 1.5  # turns at 2/3 of the least rate
    fast = VH / MIN_TURN_RATE_RADPS * 0.9
    high = EXIT_SHARE_OF_RELEASE * 700.0 + 1.0
    cands = [
        with_radius(slow, tip_wind_mps=light),
        with_radius(fast, high, tip_wind_mps=light),
        with_radius(fast * 0.8, tip_wind_mps=light),
    ]
    assert choose_pattern(cands, VH, 700.0) is cands[2]
    assert choose_pattern(cands[:2], VH, 700.0) is cands[1]  # none fits: the tightest


def test_tip_wind_is_the_mean_forecast_below_the_tip() -> None:
    assert derive(**constant(W)).tip_wind_mps == pytest.approx(W, rel=1e-12)


def test_tip_to_ground_phase_scales_with_the_turn_radius() -> None:
    """Why the tightest turn: the final turn and the approach, flown on the wind estimated at
    the TIP, take Tturn + Tm = (pi + 4/3) R / Vh, so the TIP is Vv (pi + 4/3) R / Vh up (exact
    in a constant wind; the 0.5 s integration step of the module's way back is the tolerance)."""
    for radius_m in (R / 2.0, R):
        d = derive_pattern(
            Vh_mps=VH, Vv_mps=VV, turn_radius_m=radius_m, release_altitude_m=700.0, **constant(W)
        )
        expected = VV * (math.pi + APPROACH_TURN_RADII) * radius_m / VH
        assert d.tip_altitude_m == pytest.approx(expected, abs=VV * 0.5)


# -- the own drop and the warnings ---------------------------------------------------------------


def test_own_drop_nominal_reaches_its_tip_high_and_lands_close() -> None:
    """Regression of issue 23: the derived values fly the own drop's nominal drop to a TIP above
    the altitude its final turn needs (Vv pi R / Vh, the warning's bound) and land it within
    MAX_NOMINAL_MISS_M (twice the paper's 1,000-drop CEP; measured: TIP 56 m, miss 8.7 m,
    against 24 m and 68.7 m with the fixed shares of the still-air range)."""
    sc = load_scenario(OWN_DROP)
    assert sc.notes and "approach margin" in sc.notes[0]
    drop = sc.nominal_drop(root_seed=sc.campaign.root_seed)
    result = simulate_drop(drop.config, drop.rng)
    events = {e.name: e for e in result.events}
    g = sc.nominal.guidance
    turn_m = sc.trim_Vv_mps * math.pi * g.turn_radius_m / sc.trim_Vh_mps
    assert "em_exit" in events
    assert events["tip"].altitude_m > turn_m
    assert result.status == "landed" and result.miss_m < MAX_NOMINAL_MISS_M
    assert nominal_drop_warnings(sc, result) == []


def fixed_share_scenario(tmp_path: Path) -> Path:
    """The own drop with the values the fixed shares of the still-air range gave it."""
    text = OWN_DROP.read_text().replace(
        "campaign:",
        "guidance: {away_distance_m: 949.3, cycle_distance_m: 263.7, turn_radius_m: 37.74,\n"
        "           approach_time_s: 6.662}\n\ncampaign:",
    )
    path = tmp_path / "fixed_share.yaml"
    path.write_text(text)
    return path


def test_low_tip_and_large_miss_warn_and_strict_refuses(tmp_path: Path) -> None:
    path = fixed_share_scenario(tmp_path)
    keys = [w.key for w in nominal_drop_warnings(load_scenario(path))]
    assert keys == ["guidance.approach_time_s", "guidance"]
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 0
    assert "below the 62 m its final turn needs" in res.stderr
    assert "misses by 65.2 m" in res.stderr
    out = tmp_path / "fly"
    res = runner.invoke(app, ["fly", str(path), "--nominal", "--out", str(out)])
    assert res.exit_code == 0 and "misses by 65.2 m" in res.stderr
    res = runner.invoke(app, ["validate", str(path), "--strict"])
    assert res.exit_code == 2
    assert "error:" in res.stderr and "its final turn needs" in res.stderr


def test_strict_refuses_on_the_nominal_drop_alone(tmp_path: Path) -> None:
    """Without the own drop's vehicle warning (its inertia given), --strict refuses the
    nominal drop's warnings alone, before fly writes anything."""
    text = (
        fixed_share_scenario(tmp_path)
        .read_text()
        .replace(
            "parafoil: {base: slegers2011, mass_kg: 2.99}",
            "parafoil: {base: slegers2011, mass_kg: 2.99, Ixx_kgm2: 0.55, Iyy_kgm2: 0.52,"
            " Izz_kgm2: 0.068, Ixz_kgm2: 0.035}",
        )
    )
    path = tmp_path / "inertia.yaml"
    path.write_text(text)
    res = runner.invoke(app, ["validate", str(path), "--strict"])
    assert res.exit_code == 2
    assert "error:" in res.stderr and "its final turn needs" in res.stderr
    out = tmp_path / "fly"
    res = runner.invoke(app, ["fly", str(path), "--nominal", "--strict", "--out", str(out)])
    assert res.exit_code == 2 and not (out / "trajectory.parquet").exists()


def test_energy_management_that_never_ends_warns() -> None:
    sc = load_scenario(OWN_DROP)
    drop = sc.nominal_drop(root_seed=sc.campaign.root_seed)
    result = simulate_drop(drop.config, drop.rng)
    stuck = dataclasses.replace(
        result, events=tuple(e for e in result.events if e.name not in ("em_exit", "tip"))
    )
    keys = [w.key for w in nominal_drop_warnings(sc, stuck)]
    assert keys == ["guidance.away_distance_m"]
