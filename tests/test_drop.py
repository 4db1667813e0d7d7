"""Complete guided drops, release to impact (Slegers & Yakimenko 2011, sections 2, 6 and 7)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dropsim.gnc.guidance import GuidanceParams
from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import Scenario
from dropsim.sim import DropConfig, DropResult, simulate_drop
from dropsim.truth.sensors import SensorErrors
from dropsim.truth.wind import DrydenGusts, ProfileWind, RampWind

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
PHASE_ORDER = ["release", "em_exit", "tip", "fa_start", "impact"]


@pytest.fixture(scope="module")
def paper() -> Scenario:
    return load_scenario(SCENARIOS / "slegers2011_montecarlo.yaml")


def _perfect(paper: Scenario) -> DropConfig:
    return paper.nominal_drop(sensor_errors=False).config


def test_nominal_noise_free_drop_flies_every_phase(paper: Scenario) -> None:
    """Section 6 nominal drop (700 m, 760 m upwind, W = 4.75 m/s, no noise): every phase in
    order, impact within 3 m. Bound: the terminal phase alone reaches 0.2 m (Fig. 7/8
    tests); what is left is the wind and Vh estimated in energy management, about 0.1 m/s,
    times the ~26 s from TIP to impact (measured 0.8 m)."""
    sampled = paper.nominal_drop(sensor_errors=False)
    result = simulate_drop(sampled.config, sampled.rng, record=True)
    assert result.status == "landed"
    assert [e.name for e in result.events] == PHASE_ORDER
    times = [e.time_s for e in result.events]
    assert times == sorted(times)
    assert result.miss_m < 3.0
    tr = result.trajectory
    assert tr is not None
    assert np.all(np.isfinite(tr.state))
    assert np.all(np.abs(tr.signal("brake")) <= 1.0)


def test_table1_sensor_errors_stay_inside_paper_spread(paper: Scenario) -> None:
    """Twenty nominal-wind drops with Table 1 sensor biases and noise (seeds 0-19). The paper's
    Fig. 9 spread, all error sources together, has CEP 16.8 m; sensors alone must stay well
    inside it: every miss < 20 m and the median < 8 m (measured: max 8.1 m, median 3.0 m)."""
    misses = []
    for seed in range(20):
        sampled = paper.nominal_drop(sensor_errors=True, root_seed=seed)
        result = simulate_drop(sampled.config, sampled.rng)
        assert result.status == "landed"
        misses.append(result.miss_m)
    assert max(misses) < 20.0
    assert float(np.median(misses)) < 8.0


def test_zero_sigma_sensors_give_true_attitude(paper: Scenario) -> None:
    """With every sensor sigma zero the flight software sees the truth: attitude passes
    through exactly; position is the GPS fix blended with the integrated inertial velocity
    (navigation module), so it may differ from the truth by the blend's lag only: 0.1 m."""
    sampled = paper.nominal_drop(sensor_errors=False)
    result = simulate_drop(sampled.config, sampled.rng, record=True)
    tr = result.trajectory
    assert tr is not None
    for label in ("phi_rad", "theta_rad"):
        np.testing.assert_allclose(tr.signal(f"est_{label}"), tr.true(label), atol=1e-12)
    dpsi = np.angle(np.exp(1j * (tr.signal("est_psi_rad") - tr.true("psi_rad"))))
    assert np.max(np.abs(dpsi)) < 1e-12
    for label in ("north_m", "east_m", "down_m"):
        np.testing.assert_allclose(tr.signal(f"est_{label}"), tr.true(label), atol=0.1)


def test_wind_above_airspeed_still_lands_near_target(paper: Scenario) -> None:
    """W = 8 m/s, 1.2 times Vh: the parafoil cannot penetrate, holds into the wind in energy
    management, and must still land near the target facing the wind (no stall, no loop in the
    approach). Bound 3 m, three times the measured 1.0 m (true wind as the prior; 0.4 m with
    the forecast 4.75 m/s), so that a regression shows."""
    base = _perfect(paper)
    cfg = dataclasses.replace(
        base, wind=RampWind(speed_mps=8.0, towards_rad=0.0), prior_wind_ned_mps=(8.0, 0.0)
    )
    result = simulate_drop(cfg, np.random.default_rng(0), record=True)
    assert result.status == "landed"
    assert [e.name for e in result.events] == PHASE_ORDER
    assert result.miss_m < 3.0
    assert math.cos(result.impact_heading_rad) < -0.9  # facing the wind (it blows north)
    tr = result.trajectory
    assert tr is not None
    final = tr.phase == "final_approach"
    assert np.any(final)
    psi = np.unwrap(tr.true("psi_rad")[final])
    assert np.ptp(psi) < math.radians(90.0)  # no loop during the final approach
    theta = tr.true("theta_rad")
    assert np.max(np.abs(theta)) < math.radians(30.0)  # no stall-like pitch excursion


def test_release_too_low_goes_straight_to_homing(paper: Scenario) -> None:
    """Released at 150 m, 300 m upwind: below eq. (9)'s exit altitude from the start, so
    energy management is skipped (reported as the event em_skipped) and the drop homes."""
    cfg = dataclasses.replace(_perfect(paper), release_north_m=-300.0, release_altitude_m=150.0)
    result = simulate_drop(cfg, np.random.default_rng(0))
    names = [e.name for e in result.events]
    assert names[:2] == ["release", "em_skipped"]
    assert "em_exit" not in names
    assert names[-3:] == ["tip", "fa_start", "impact"]
    assert result.status == "landed"
    assert result.miss_m < 9.0  # three times the measured 2.9 m


# The paper's flight test (section 7): EM exit at 211 m, 97 s; homing ends 60 m upwind at
# 121 s at 103 m; final turn 9.0 s; FA starts 58 m above ground; impact 7.4 m at 146 s.
PAPER_FLIGHT_TEST = {
    "em_exit": (97.0, 211.0),
    "tip": (121.0, 103.0),
    "fa_start": (130.0, 58.0),
    "impact": (146.0, 0.0),
}


def test_flight_test_replay() -> None:
    """Section 7 replay (nominal wind of flight_test_2010.yaml, Table 1 sensors): the events
    come in the paper's order and the impact is within 20 m of the target (the paper: 7.4 m).
    Our plant sinks at 3.5 m/s against the test's average 4.2 m/s (610 m in 146 s), so the
    times differ; the table is printed for the record. The 20 m bound is a chosen acceptance
    bound (docs/validation/tolerances.md#flight-test): one drop is one draw from a dispersion
    whose CEP is about 15 m. The measured 4.0 m is also held to 12 m (three times) so that a
    regression shows."""
    sc = load_scenario(SCENARIOS / "flight_test_2010.yaml")
    sampled = sc.nominal_drop(sensor_errors=True)
    result = simulate_drop(sampled.config, sampled.rng)
    names = [e.name for e in result.events]
    assert names == PHASE_ORDER
    assert result.status == "landed"
    assert result.miss_m < 20.0
    assert result.miss_m < 12.0
    print("\nevent       dropsim t[s]  alt[m]   paper t[s]  alt[m]")
    for ev in result.events[1:]:
        pt, ph = PAPER_FLIGHT_TEST[ev.name]
        print(f"{ev.name:<11} {ev.time_s:12.1f} {ev.altitude_m:7.1f} {pt:12.1f} {ph:7.1f}")
    print(f"miss {result.miss_m:.1f} m (paper 7.4 m)")


def test_backing_approach_when_the_tip_is_behind(paper: Scenario) -> None:
    """Drop 73 of the paper campaign: W = 8.1 m/s (1.2 Vh), WF = -2.5 m/s. Holding into the
    wind it drifts to its TIP before it is low enough, so the paper's pattern starts the final
    turn facing the wind and lands 139 m upwind. With strong_wind_approach="backing" it backs
    in from there without a turn, setting its drift with the heading offset: measured
    29 m (the weaker ground wind, unknown to the frozen estimate, makes it land short).
    Bound 60 m, about twice that, and far inside the paper pattern's 139 m."""
    sampled = paper.sample(paper.campaign.root_seed, 73)
    base = simulate_drop(sampled.config, sampled.rng)
    sampled = paper.sample(paper.campaign.root_seed, 73)
    guidance = dataclasses.replace(sampled.config.guidance, strong_wind_approach="backing")
    cfg = dataclasses.replace(sampled.config, guidance=guidance)
    result = simulate_drop(cfg, sampled.rng)
    assert base.miss_m > 100.0  # the failure mode this option is for (measured 139 m)
    assert result.status == "landed"
    assert [e.name for e in result.events] == ["release", "em_exit", "fa_start", "impact"]
    assert result.miss_m < 60.0
    assert math.cos(result.impact_heading_rad) < 0.0  # still roughly facing the wind


def _fly_min_miss(mode: str, **config: Any) -> DropResult:
    """A noise-free drop from 700 m whose prior wind is the true one at the release."""
    cfg = DropConfig(
        release_altitude_m=700.0,
        sensors=SensorErrors.none(),
        guidance=GuidanceParams(unreachable_target=mode),
        **config,
    )
    return simulate_drop(cfg, np.random.default_rng(0))


@pytest.mark.parametrize(
    ("wind_towards_rad", "release_north_m", "release_east_m"),
    [(0.0, -500.0, 0.0), (0.5 * math.pi, 0.0, -500.0), (0.25 * math.pi, -350.0, -350.0)],
    ids=["along", "across", "diagonal"],
)
def test_min_miss_when_the_target_is_out_of_reach(
    wind_towards_rad: float, release_north_m: float, release_east_m: float
) -> None:
    """A constant 10 m/s wind (1.5 Vh) and a release 500 m upwind of the target: drifting at
    least W - Vh while facing the wind, the parafoil cannot get back. The guidance frame is
    the assumed north, so the 'across' and 'diagonal' cases put the wind in W_cross. With
    unreachable_target="min_miss" it gives up on the pattern once the target is confirmed
    outside the reachable disc (radius Vh t_go about p + W t_go) and flies the air heading
    towards D = target - p - W t_go. In a constant wind that gap |D| - Vh t_go stays
    constant, so the miss must equal the gap at the 'unreachable' event: within 3 % (the
    glide speeds are the trim's, 6.625 / 3.489 m/s, while the turn onto D costs a little).
    The paper's pattern, flown regardless, misses by more."""
    wn, we = 10.0 * math.cos(wind_towards_rad), 10.0 * math.sin(wind_towards_rad)
    config = {
        "release_north_m": release_north_m,
        "release_east_m": release_east_m,
        "release_heading_rad": wind_towards_rad,
        "wind": RampWind(speed_mps=10.0, towards_rad=wind_towards_rad),
        "prior_wind_ned_mps": (wn, we),
    }
    mm = _fly_min_miss("min_miss", **config)
    paper = _fly_min_miss("paper", **config)
    assert mm.status == "landed"
    assert [e.name for e in mm.events] == ["release", "unreachable", "em_exit", "impact"]
    ev = mm.event("unreachable")
    assert ev is not None
    t_go = ev.altitude_m / 3.489
    gap = math.hypot(ev.north_m + wn * t_go, ev.east_m + we * t_go) - 6.625 * t_go
    assert gap > 100.0  # really out of reach
    assert mm.miss_m == pytest.approx(gap, rel=0.03)
    assert mm.miss_m < paper.miss_m


@pytest.mark.parametrize("release_north_m", [-300.0, -500.0])
def test_min_miss_resumes_the_pattern_when_the_wind_weakens(release_north_m: float) -> None:
    """10 m/s down to 350 m, 2 m/s below 250 m (a shear the guidance cannot foresee). By the
    wind it estimates aloft the target is out of reach, so min-miss gives up on it; as the
    wind weakens the target comes back within reach and the pattern resumes in energy
    management (it is still high), through the TIP and the final approach. It must land as
    the paper's pattern does, which holds into the wind all along (measured 5.4 / 2.3 m for
    the paper, 6.4 / 5.4 m with min-miss; bound 15 m), with one em_exit event."""
    wind = ProfileWind(
        altitude_m=np.array([0.0, 250.0, 350.0, 2000.0]),
        speed_mps=np.array([2.0, 2.0, 10.0, 10.0]),
        from_direction_rad=np.full(4, math.pi),
    )
    config = {"release_north_m": release_north_m, "wind": wind, "prior_wind_ned_mps": (10.0, 0.0)}
    mm = _fly_min_miss("min_miss", **config)
    assert mm.status == "landed"
    names = [e.name for e in mm.events]
    assert names == ["release", "unreachable", "em_exit", "tip", "fa_start", "impact"]
    assert mm.miss_m < 15.0
    assert _fly_min_miss("paper", **config).miss_m < 15.0


def test_min_miss_does_not_give_up_on_a_reachable_target_in_gusts() -> None:
    """Drop 0 of the paper campaign with the adaptive options and surface-wind gusts:
    W = 6.1 m/s, below the airspeed. A gust once pushed the wind estimate to 8.2 m/s, and
    without the wind-error margin min-miss gave up on the target and landed 65 m off; the
    pattern lands it at 2.9 m. With the margin it must not give up."""
    adaptive = load_scenario(SCENARIOS / "slegers2011_montecarlo_adaptive.yaml")
    gusty = dataclasses.replace(adaptive, gusts=DrydenGusts(w20_mps=None))
    drop = gusty.sample(adaptive.campaign.root_seed, 0)
    assert drop.config.guidance.unreachable_target == "min_miss"
    result = simulate_drop(drop.config, drop.rng)
    assert result.status == "landed"
    assert "unreachable" not in [e.name for e in result.events]
    assert result.miss_m < 10.0
