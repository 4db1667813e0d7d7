"""The slegers2011 law's options beyond the paper, and the assumed and prior winds' default.

The final turn's side (docs/model/idvd.md#side-of-the-final-turn) and the forecast drift
model (docs/model/guidance.md#drift-from-the-forecast). Each test checks a property that must
hold (a mirror image, an identity in a uniform wind, an exact correction, determinism); the
defaults are the paper's, which tests/acceptance/test_acceptance.py checks bit for bit against the
committed campaign.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from _support import ROOT

from dropsim.gnc import analytic
from dropsim.gnc.forecast import WindForecast
from dropsim.gnc.guidance import (
    GuidanceContext,
    GuidanceOutput,
    GuidanceParams,
    Phase,
    Slegers2011,
    TargetFrameState,
    energy_management,
    final_turn,
    homing,
)
from dropsim.gnc.guidance.base import mirrored
from dropsim.gnc.guidance.drift import forecast_drift
from dropsim.gnc.navigation import Estimate, NavigationSettings
from dropsim.io.fields import ScenarioError
from dropsim.io.scenario_reader import load_scenario, parse_scenario, read_scenario_data
from dropsim.scenario import mean_wind_below_ned_mps
from dropsim.sim import simulate_drop
from dropsim.truth.atmosphere import Atmosphere

PAPER = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
OWN = ROOT / "scenarios" / "own_drop_1500m.yaml"
VH, VV, R = 6.63, 3.49, 37.5
P = GuidanceParams()


def state(**kw: float) -> TargetFrameState:
    values: dict[str, float | bool] = {
        "time_s": 0.0,
        "x_m": -33.0,
        "y_m": 2.0 * R,
        "z_m": -93.0,
        "psi_rad": 0.0,
        "psidot_radps": 0.0,
        "W_mps": -3.7,
        "W_cross_mps": 0.4,
        "Vh_mps": VH,
        "Vv_mps": VV,
        "wind_converged": True,
    }
    values.update(kw)
    return TargetFrameState(**values)  # type: ignore[arg-type]


def _mirror_estimate(est: Estimate) -> Estimate:
    """The estimate mirrored about the north axis (the target frame's x axis when the
    assumed wind blows towards north and the target is at the origin)."""
    flip3 = np.array([1.0, -1.0, 1.0])
    return est._replace(
        position_ned_m=est.position_ned_m * flip3,
        velocity_ned_mps=est.velocity_ned_mps * flip3,
        euler_rad=est.euler_rad * np.array([-1.0, 1.0, -1.0]),
        rate_body_radps=est.rate_body_radps * np.array([-1.0, 1.0, -1.0]),
        wind_ned_mps=est.wind_ned_mps * np.array([1.0, -1.0]),
    )


def _estimates_of_a_drop(
    monkeypatch: pytest.MonkeyPatch, path: Path, **guidance: object
) -> list[Estimate]:
    """The navigation estimates of the nominal drop of ``path`` (with its sensor errors, so
    that they are not symmetric about the wind axis), in order."""
    sc = load_scenario(path)
    if guidance:
        nom = sc.nominal
        sc = dataclasses.replace(
            sc,
            nominal=dataclasses.replace(
                nom, guidance=dataclasses.replace(nom.guidance, **guidance)
            ),
        )
    seen: list[Estimate] = []
    update = Slegers2011.update

    def recording(self: Slegers2011, est: Estimate) -> GuidanceOutput:
        seen.append(est)
        return update(self, est)

    monkeypatch.setattr(Slegers2011, "update", recording)
    drop = sc.nominal_drop(sensor_errors=True)
    assert simulate_drop(drop.config, drop.rng, engine="python").status == "landed"
    monkeypatch.undo()
    return seen


# -- the final turn's side -------------------------------------------------------------------


def test_defaults_are_the_papers() -> None:
    assert P.final_turn_side == "left" and P.drift_model == "constant"


def test_right_side_flies_the_mirror_image_of_the_left(monkeypatch: pytest.MonkeyPatch) -> None:
    # The estimates of a whole paper drop (energy management to the ground, sensor noise
    # making them asymmetric), fed to the left law as they are and to the right law
    # mirrored: every reference is the mirror image, every phase and event the same. To
    # 1e-12 rad and m: the heading's wrap into (-pi, pi], (x + pi) mod 2 pi - pi, is odd
    # only to rounding (4e-16 rad seen); the rest is exact.
    ests = _estimates_of_a_drop(monkeypatch, PAPER)
    ctx = GuidanceContext(horizon_steps=10, control_period_s=0.5)
    left = Slegers2011(P, ctx)
    right = Slegers2011(dataclasses.replace(P, final_turn_side="right"), ctx)
    phases = set()
    for est in ests:
        a, b = left.update(est), right.update(_mirror_estimate(est))
        assert b.phase is a.phase and b.events == a.events
        np.testing.assert_allclose(b.heading_refs_rad, -a.heading_refs_rad, rtol=0, atol=1e-12)
        assert (a.plan is None) == (b.plan is None)
        if a.plan is not None and b.plan is not None:
            np.testing.assert_allclose(b.plan.east_m, -a.plan.east_m, rtol=0, atol=1e-9)
            np.testing.assert_allclose(b.plan.north_m, a.plan.north_m, rtol=0, atol=1e-9)
        phases.add(a.phase)
    assert {Phase.ENERGY_MANAGEMENT, Phase.HOMING, Phase.FINAL_TURN, Phase.FINAL_APPROACH} <= phases


@pytest.mark.parametrize(
    "kw",
    [
        {},  # on the homing line at the TIP
        {"y_m": 0.0, "psi_rad": 0.3},
        {"y_m": -10.0, "psi_rad": 0.6, "psidot_radps": 0.05},
        {"y_m": 120.0, "psi_rad": -0.4, "W_mps": -7.7},
        {"y_m": -60.0, "x_m": 20.0, "W_mps": 0.0},
    ],
)
def test_the_idvd_costs_a_state_and_its_mirror_image_the_same(kw: dict[str, float]) -> None:
    # Why the best side is not chosen at the TIP: the IDVD's problem (eq. 15-30, the FA
    # point on the wind axis) and its cost (31)-(32) are symmetric about the axis, so the
    # turns of both sides from one state cost the same, and the turn's direction follows
    # from the geometry alone. Tolerance: rounding of the minimiser's arithmetic.
    s = state(**kw)
    a, _ = final_turn.solve(s, P, 7.5, 0.5)
    b, _ = final_turn.solve(mirrored(s), P, 7.5, 0.5)
    assert b.cost == pytest.approx(a.cost, rel=1e-9, abs=1e-12)
    np.testing.assert_allclose(b.y_m, -a.y_m, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.psi_rad, -a.psi_rad, rtol=0, atol=1e-9)


def _low_estimate(east_m: float) -> Estimate:
    # low enough that energy management is skipped and homing begins at once
    return Estimate(
        time_s=0.0,
        position_ned_m=np.array([-300.0, east_m, -50.0]),
        velocity_ned_mps=np.array([VH - 3.7, 0.0, VV]),
        euler_rad=np.zeros(3),
        rate_body_radps=np.zeros(3),
        wind_ned_mps=np.array([3.7, 0.0]),
        airspeed_h_mps=VH,
        sink_rate_mps=VV,
        wind_converged=True,
    )


@pytest.mark.parametrize(("east_m", "side"), [(-80.0, -1), (-1.0, -1), (0.0, 1), (60.0, 1)])
def test_best_side_homes_on_the_parafoils_side(east_m: float, side: int) -> None:
    ctx = GuidanceContext()
    best = Slegers2011(dataclasses.replace(P, final_turn_side="best"), ctx)
    out = best.update(_low_estimate(east_m))
    assert out.phase is Phase.HOMING and best.side == side
    left = Slegers2011(P, ctx)
    right = Slegers2011(dataclasses.replace(P, final_turn_side="right"), ctx)
    left.update(_low_estimate(east_m))
    right.update(_low_estimate(east_m))
    assert left.side == 1 and right.side == -1
    # best flies what the fixed side of its choice flies
    fresh = Slegers2011(
        dataclasses.replace(P, final_turn_side="left" if side == 1 else "right"), ctx
    )
    np.testing.assert_array_equal(
        out.heading_refs_rad, fresh.update(_low_estimate(east_m)).heading_refs_rad
    )


# -- the forecast drift model --------------------------------------------------------------


def _uniform(north: float, east: float) -> WindForecast:
    alt = np.array([0.0, 300.0, 800.0, 1500.0])
    return WindForecast(alt, np.full(4, north), np.full(4, east))


def test_forecast_drift_equals_the_constant_wind_in_a_uniform_profile() -> None:
    # In a uniform forecast every band wind is the estimate's, so eq. (7), (8), (9), the
    # IDVD's wind and the FA point are those of the constant wind. Tolerance 1e-9: the two
    # are different arithmetic of the same quantities (a mean of a table, a rotation to NED
    # and back), equal to rounding.
    for W, Wc, chi in ((-3.7, 0.4, 0.0), (-7.7, -1.1, 0.7), (2.0, 0.3, -2.1)):
        wn, we = 4.0 * math.cos(chi + 0.2), 4.0 * math.sin(chi + 0.2)
        fc = _uniform(wn, we)
        for kw in ({}, {"x_m": -400.0, "z_m": -300.0}, {"x_m": -900.0, "z_m": -650.0, "y_m": 0.0}):
            s = state(W_mps=W, W_cross_mps=Wc, **kw)
            drift = forecast_drift(fc, s, chi_rad=chi, side=1, estimate_altitude_m=-s.z_m + 40.0)
            assert drift.band_wind_mps(0.0, 700.0) == pytest.approx(min(W, 0.5 * VH), abs=1e-12)
            assert homing.dswitch_m(s, P, drift) == pytest.approx(homing.dswitch_m(s, P), abs=1e-9)
            assert homing.approach_time_s(s, P, drift) == pytest.approx(
                homing.approach_time_s(s, P), abs=1e-9
            )
            # the turn's and the approach's winds (the IDVD's only inputs that change)
            h_fa = VV * 7.5
            for lo, hi in ((h_fa, -s.z_m), (0.0, h_fa)):
                assert drift.band_wind_mps(lo, hi) == pytest.approx(min(W, 0.5 * VH), abs=1e-12)
    s = state()  # at the TIP the turns agree to the minimiser's rounding
    drift = forecast_drift(_uniform(3.7, -0.4), s, chi_rad=0.0, side=1, estimate_altitude_m=93.0)
    a, _ = final_turn.solve(s, P, 7.5, 0.5, drift)
    b, _ = final_turn.solve(s, P, 7.5, 0.5)
    np.testing.assert_allclose(a.x_m, b.x_m, rtol=0, atol=1e-6)
    np.testing.assert_allclose(a.y_m, b.y_m, rtol=0, atol=1e-6)
    # the exit test of eq. (9) agrees away from its boundary (where a rounding may flip it)
    for z in np.linspace(-700.0, -60.0, 60):
        s = state(x_m=-520.0, y_m=R, z_m=float(z), psi_rad=math.pi)
        zs = analytic.zstart_m(VH, VV, -3.7, R, 520.0 - 3.7 * math.pi * R / VH, 7.5)
        if abs(-z - (-zs + VV * math.pi * R / VH)) < 1e-6:
            continue
        drift = forecast_drift(_uniform(3.7, 0.0), s, chi_rad=0.0, side=1, estimate_altitude_m=-z)
        assert energy_management.below_zstart(s, P, drift) == energy_management.below_zstart(s, P)


def test_forecast_drift_corrects_a_scaled_and_rotated_forecast_exactly() -> None:
    # The truth is the forecast x 1.3, rotated by 20 deg (the forecast.speed_scale and
    # rotation_deg dispersions): from the estimate at one altitude the band winds are the
    # truth's own.
    alt = np.array([0.0, 300.0, 600.0, 900.0, 1500.0])
    speed = np.array([3.0, 4.5, 6.0, 7.0, 9.0])
    towards = np.radians([70.0, 80.0, 90.0, 95.0, 110.0])
    fc = WindForecast(alt, speed * np.cos(towards), speed * np.sin(towards))
    k, rot = 1.3, math.radians(20.0)
    truth = WindForecast(alt, k * speed * np.cos(towards + rot), k * speed * np.sin(towards + rot))
    chi = math.radians(95.0)
    c, sn = math.cos(chi), math.sin(chi)
    h_est = 700.0
    tn, te = truth.at_ned_mps(h_est)
    s = state(W_mps=-(c * tn + sn * te), W_cross_mps=-sn * tn + c * te, z_m=-650.0)
    drift = forecast_drift(fc, s, chi_rad=chi, side=1, estimate_altitude_m=h_est)
    for lo, hi in ((0.0, 650.0), (0.0, 26.0), (26.0, 90.0), (420.0, 1500.0)):
        n, e = truth.mean_ned_mps(lo, hi)
        assert drift.band_wind_mps(lo, hi) == pytest.approx(
            min(-(c * n + sn * e), 0.5 * VH), abs=1e-12
        )
    # and the mirrored view predicts the same winds
    side = forecast_drift(fc, mirrored(s), chi_rad=chi, side=-1, estimate_altitude_m=h_est)
    assert side.band_wind_mps(0.0, 650.0) == pytest.approx(
        drift.band_wind_mps(0.0, 650.0), abs=1e-12
    )


def test_forecast_timing_lands_on_the_target_in_its_band_winds() -> None:
    # eq. (7) generalised: homing for th, the turn, the approach, each drifting by its own
    # band's wind, ends at x = 0 (docs/model/guidance.md#drift-from-the-forecast).
    alt = np.array([0.0, 100.0, 400.0, 1000.0])
    fc = WindForecast(alt, np.array([2.0, 3.5, 6.0, 8.0]), np.zeros(4))
    s = state(x_m=-300.0, z_m=-400.0, W_mps=-6.0, W_cross_mps=0.0)
    drift = forecast_drift(fc, s, chi_rad=0.0, side=1, estimate_altitude_m=400.0)
    dswitch, tapp = homing.forecast_timing(s, P, drift)
    T, t_turn = 400.0 / VV, math.pi * R / VH
    t_home = T - t_turn - tapp
    h1, h2 = 400.0 - VV * t_home, VV * tapp
    x = s.x_m + (VH - drift.band_wind_mps(h1, 400.0)) * t_home
    assert x == pytest.approx(dswitch, abs=1e-9)
    x -= drift.band_wind_mps(h2, h1) * t_turn
    x -= (VH + drift.band_wind_mps(0.0, h2)) * tapp
    assert x == pytest.approx(0.0, abs=1e-9)


def test_the_wind_lag_is_the_steady_state_kalman_filters() -> None:
    # a first-order filter of gain K follows a ramp dt (1 - K) / K behind; simulated here
    s = NavigationSettings()
    lag = s.wind_lag_s(0.5, VH)
    Q = s.wind_random_walk_mps_per_rts**2 * 0.5
    Rn = 2.0 * s.gps_noise_m**2 / 0.25 + (VH * s.heading_noise_rad) ** 2
    p = 1.0
    for _ in range(20000):  # the Riccati recursion to its fixed point
        m = p + Q
        k = m / (m + Rn)
        p = (1.0 - k) * m
    x, truth = 0.0, 0.0
    for _ in range(4000):  # a ramp of 0.01 m/s per sample
        truth += 0.01
        x += k * (truth - x)
    assert (truth - x) / 0.01 * 0.5 == pytest.approx(lag, rel=1e-6)
    assert 15.0 < lag < 25.0  # the "roughly 20 s" of docs/model/navigation (module text)


def test_forecast_needs_a_forecast() -> None:
    with pytest.raises(ValueError, match="drift_model: 'forecast' needs the forecast"):
        Slegers2011(dataclasses.replace(P, drift_model="forecast"), GuidanceContext())


def test_a_drop_is_told_the_nominal_wind_never_its_own() -> None:
    sc = load_scenario(OWN)
    cfg = sc.sample(5, 3).config
    assert cfg.forecast_wind is sc.nominal.wind
    assert not np.array_equal(cfg.wind.arrays(None)[1], sc.nominal.wind.arrays(None)[1])


@pytest.mark.parametrize("changes", [{"drift_model": "forecast"}, {"final_turn_side": "best"}])
def test_options_are_deterministic(changes: dict[str, str]) -> None:
    sc = load_scenario(OWN)
    nom = sc.nominal
    sc = dataclasses.replace(
        sc,
        nominal=dataclasses.replace(
            nom, guidance=dataclasses.replace(nom.guidance, **changes), release_altitude_m=400.0
        ),
    )
    runs = []
    for _ in range(2):
        drop = sc.nominal_drop(sensor_errors=True)
        runs.append(simulate_drop(drop.config, drop.rng))
    assert runs[0].status == "landed" and runs[0] == runs[1]


@pytest.mark.parametrize(
    ("key", "value", "expected"),
    [
        ("final_turn_side", "up", "expected one of: left, right, best; got 'up'"),
        ("drift_model", "sounding", "expected one of: constant, forecast; got 'sounding'"),
    ],
)
def test_a_bad_option_names_the_key(key: str, value: str, expected: str) -> None:
    data, text = read_scenario_data(PAPER)
    data["guidance"][key] = value
    with pytest.raises(ScenarioError, match=f"guidance.{key}") as info:
        parse_scenario(data, path=PAPER, text=text)
    assert expected in str(info.value)


# -- the assumed and prior winds' default -------------------------------------------------


def test_default_assumed_and_prior_winds_are_the_mean_wind_below() -> None:
    # scenarios/own_drop_1500m.yaml sets neither: both are the descent-time weighted mean of
    # its sounding below the release (6.15 m/s towards 95.2 deg, against the release's
    # 9.0 m/s towards 110 deg)
    sc = load_scenario(OWN)
    nom = sc.nominal
    below = mean_wind_below_ned_mps(
        nom.wind,
        nom.release_altitude_m,
        atmosphere=nom.atmosphere,
        ground_elevation_m=nom.ground_elevation_m,
    )
    assert nom.prior_wind_ned_mps == below
    assert nom.assumed_wind_towards_rad == math.atan2(below[1], below[0])
    assert math.hypot(*below) == pytest.approx(6.145, abs=5e-4)
    assert math.degrees(math.atan2(below[1], below[0])) == pytest.approx(95.21, abs=5e-3)
    # a scenario that sets them keeps them (the paper's)
    paper = load_scenario(PAPER).nominal
    assert paper.prior_wind_ned_mps == (4.75, 0.0) and paper.assumed_wind_towards_rad == 0.0


def test_mean_wind_below_by_descent_time() -> None:
    sc = load_scenario(OWN)
    nom = sc.nominal
    plain = mean_wind_below_ned_mps(nom.wind, 1500.0)
    # in constant density the weights are uniform: the altitude average (to the grid's rounding)
    constant = mean_wind_below_ned_mps(nom.wind, 1500.0, atmosphere=Atmosphere())
    assert constant == pytest.approx(plain, abs=1e-12)
    # in the ISA the air is thinner aloft, the descent faster there, and the stronger wind
    # aloft weighs less: the mean speed drops (by 0.04 m/s here, 1500 m above 420 m)
    isa = mean_wind_below_ned_mps(
        nom.wind, 1500.0, atmosphere=nom.atmosphere, ground_elevation_m=420.0
    )
    assert math.hypot(*isa) < math.hypot(*plain) - 0.02
    # a wind the same at every altitude below the release is returned as it is (a ramp
    # before its turn initiation point, the paper's sweep: its prior is unchanged)
    ramp = load_scenario(ROOT / "scenarios" / "slegers2011_sweep.yaml").nominal
    w = 0.15 * 6.625
    wind = dataclasses.replace(ramp.wind, speed_mps=w)
    assert mean_wind_below_ned_mps(wind, 700.0) == (w, 0.0)
