"""Continuous turbulence: the low-altitude Dryden gusts, their realisation and their use.

References: MIL-F-8785C (1980) and MIL-HDBK-1797 (1997), low-altitude Dryden model
(h < 1000 ft): sigma_w = 0.1 W20, sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4,
L_u = L_v = h / (0.177 + 0.000823 h)^1.2, h in feet; W20 = 15 / 30 / 45 kt for light /
moderate / severe turbulence. The paper's own Monte Carlo had no turbulence.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from dropsim.campaign.budget import budget_variants, scenario_sources
from dropsim.io.scenario_reader import load_scenario, parse_scenario
from dropsim.io.scenario_writer import resolved_summary, scenario_to_text
from dropsim.scenario import Scenario, stream_seed
from dropsim.sim import DropConfig, release_state, simulate_drop
from dropsim.truth import dynamics
from dropsim.truth.wind import (
    DRYDEN_INTENSITIES_W20_MPS,
    DrydenGusts,
    GustProfile,
    RampWind,
    with_gusts,
)

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
FT = 0.3048
KT = 1852.0 / 3600.0
#: The default parafoil's trim (docs/model/plant.md#trim): airspeed and sink rate [m/s].
V_MPS = math.hypot(6.625, 3.489)
VV_MPS = 3.489


@pytest.fixture(scope="module")
def gusty() -> Scenario:
    return load_scenario(SCENARIOS / "slegers2011_montecarlo_gusts.yaml")


@pytest.fixture(scope="module")
def calm() -> Scenario:
    return load_scenario(SCENARIOS / "slegers2011_montecarlo.yaml")


# -- the model's published values --------------------------------------------------------------


def test_intensity_names_are_the_handbook_w20() -> None:
    assert DRYDEN_INTENSITIES_W20_MPS["light"] == pytest.approx(15.0 * KT, rel=1e-12)
    assert DRYDEN_INTENSITIES_W20_MPS["moderate"] == pytest.approx(30.0 * KT, rel=1e-12)
    assert DRYDEN_INTENSITIES_W20_MPS["severe"] == pytest.approx(45.0 * KT, rel=1e-12)


def test_sigma_and_scale_length_against_hand_values() -> None:
    """Hand-evaluated handbook formulas at 20 ft and 100 ft (to 4 digits, hence 1e-3), and the
    model's own continuity at its 1000-ft ceiling: isotropic, sigma_u = sigma_w = 0.1 W20
    and L_u = L_w = h = 1000 ft. Outside the band the end values hold."""
    g = DrydenGusts(w20_mps=10.0)
    # 20 ft: 0.177 + 0.01646 = 0.19346; ^0.4 = 0.5184; ^1.2 = 0.1393
    assert g.sigma_mps(20 * FT) == pytest.approx(1.0 / 0.5184, rel=1e-3)
    assert g.scale_length_m(20 * FT) == pytest.approx(20 / 0.1393 * FT, rel=1e-3)
    # 100 ft: 0.177 + 0.0823 = 0.2593; ^0.4 = 0.5828; ^1.2 = 0.1980
    assert g.sigma_mps(100 * FT) == pytest.approx(1.0 / 0.5828, rel=1e-3)
    assert g.scale_length_m(100 * FT) == pytest.approx(100 / 0.1980 * FT, rel=1e-3)
    assert g.sigma_mps(1000 * FT) == pytest.approx(1.0, rel=1e-12)
    assert g.scale_length_m(1000 * FT) == pytest.approx(1000 * FT, rel=1e-12)
    assert g.sigma_mps(700.0) == g.sigma_mps(1000 * FT)
    assert g.sigma_mps(0.0) == g.sigma_mps(10 * FT)
    assert g.scale_length_m(0.5) == g.scale_length_m(10 * FT)


@pytest.mark.parametrize("bad", [-1.0, math.nan, math.inf])
def test_bad_intensity_is_refused(bad: float) -> None:
    with pytest.raises(ValueError, match="w20_mps"):
        DrydenGusts(w20_mps=bad)


# -- a realisation has the model's statistics --------------------------------------------------


@pytest.fixture(scope="module")
def realisations() -> tuple[DrydenGusts, np.ndarray, np.ndarray]:
    """500 realisations, 700 m to the ground: (model, altitudes, gusts [n_real, 2, n_alt])."""
    g = DrydenGusts(w20_mps=DRYDEN_INTENSITIES_W20_MPS["moderate"])
    rng = np.random.default_rng(2026)
    profiles = [
        g.realise(rng, top_altitude_m=700.0, airspeed_mps=V_MPS, sink_rate_mps=VV_MPS)
        for _ in range(500)
    ]
    alt = profiles[0].altitude_m
    data = np.array([[p.north_mps, p.east_mps] for p in profiles])
    return g, alt, data


@pytest.mark.parametrize("altitude_m", [2.0, 20.0, 100.0, 250.0, 600.0])
def test_realisations_have_the_model_sigma(
    realisations: tuple[DrydenGusts, np.ndarray, np.ndarray], altitude_m: float
) -> None:
    """1000 samples per altitude (two components of 500 draws): the standard error of a
    sample standard deviation is about 1 / sqrt(2000) = 2.2 %; the bound is 4.5 of those."""
    g, alt, data = realisations
    k = int(np.argmin(np.abs(alt - altitude_m)))
    assert np.std(data[:, :, k]) == pytest.approx(float(g.sigma_mps(alt[k])), rel=0.10)
    assert abs(float(np.mean(data[:, :, k]))) < 0.15 * float(g.sigma_mps(alt[k]))


@pytest.mark.parametrize(("upper_m", "lag_m"), [(600.0, 30.0), (600.0, 100.0), (30.0, 5.0)])
def test_correlation_in_altitude_is_the_dryden_time_scale(
    realisations: tuple[DrydenGusts, np.ndarray, np.ndarray], upper_m: float, lag_m: float
) -> None:
    """The parafoil crosses the frozen field at its airspeed V, so the gust it meets has the
    Dryden time scale L_u / V; descending at Vv that is a correlation length L_u Vv / V in
    altitude: the correlation between two altitudes lag_m apart is exp(-integral of dh /
    ell). Standard error about (1 - rho^2) / sqrt(1000) < 0.03; the bound is 0.06."""
    g, alt, data = realisations
    hi = int(np.argmin(np.abs(alt - upper_m)))
    lo = int(np.argmin(np.abs(alt - (upper_m - lag_m))))
    h = alt[lo : hi + 1]
    ell = g.scale_length_m(h) * VV_MPS / V_MPS
    expected = math.exp(-float(np.sum(np.diff(h) / ell[:-1])))
    x = data[:, :, hi].ravel()
    y = data[:, :, lo].ravel()
    assert float(np.corrcoef(x, y)[0, 1]) == pytest.approx(expected, abs=0.06)


def test_north_and_east_are_independent(
    realisations: tuple[DrydenGusts, np.ndarray, np.ndarray],
) -> None:
    """Isotropic horizontal gusts: the components are uncorrelated (500 samples: standard
    error 0.045; the bound is 3.3 of those)."""
    _, alt, data = realisations
    k = int(np.argmin(np.abs(alt - 50.0)))
    assert abs(float(np.corrcoef(data[:, 0, k], data[:, 1, k])[0, 1])) < 0.15


def test_zero_intensity_is_calm() -> None:
    p = DrydenGusts(w20_mps=0.0).realise(
        np.random.default_rng(1), top_altitude_m=50.0, airspeed_mps=V_MPS, sink_rate_mps=VV_MPS
    )
    assert not np.any(p.north_mps) and not np.any(p.east_mps)
    assert p.altitude_m[0] == 0.0 and p.altitude_m[-1] >= 50.0


# -- the gusts in the wind the plant flies -----------------------------------------------------


def test_with_gusts_adds_the_two_piecewise_linear_winds_exactly() -> None:
    mean = RampWind(speed_mps=5.0, towards_rad=0.3, ground_increment_mps=-2.0).arrays(120.0)
    gusts = GustProfile(
        altitude_m=np.array([0.0, 40.0, 90.0, 300.0]),
        north_mps=np.array([0.5, -1.0, 0.3, 0.0]),
        east_mps=np.array([-0.2, 0.1, 0.9, 0.4]),
    )
    alt, north, east = with_gusts(mean, gusts)
    h = np.random.default_rng(3).uniform(-10.0, 400.0, 200)
    for total, m, g in ((north, mean[1], gusts.north_mps), (east, mean[2], gusts.east_mps)):
        expected = np.interp(h, mean[0], m) + np.interp(h, gusts.altitude_m, g)
        assert np.allclose(np.interp(h, alt, total), expected, rtol=0.0, atol=1e-12)
    assert with_gusts(mean, None) is mean


def test_zero_intensity_gusts_fly_the_same_drop(calm: Scenario) -> None:
    """W20 = 0 adds a table of zeros: the drop differs from the calm one by round-off only
    (the union of the nodes interpolates the same straight segments)."""
    zero = dataclasses.replace(calm, gusts=DrydenGusts(w20_mps=0.0))
    a = calm.sample(calm.campaign.root_seed, 4)
    b = zero.sample(calm.campaign.root_seed, 4)
    ra = simulate_drop(a.config, a.rng)
    rb = simulate_drop(b.config, b.rng)
    assert ra.status == rb.status == "landed"
    assert (
        math.hypot(ra.impact_north_m - rb.impact_north_m, ra.impact_east_m - rb.impact_east_m)
        < 1e-6
    )


def test_gusts_have_their_own_stream(gusty: Scenario, calm: Scenario) -> None:
    """Turning gusts on changes nothing else a drop draws: release, wind, sensor biases and
    the sensor noise stream are those of the calm scenario."""
    seed = calm.campaign.root_seed
    for i in (0, 17):
        a, b = calm.sample(seed, i), gusty.sample(seed, i)
        assert {k: v for k, v in b.inputs.items() if k != "gust_rms_mps"} == a.inputs
        assert a.rng.standard_normal(4).tolist() == b.rng.standard_normal(4).tolist()
        assert a.config.gusts is None and b.config.gusts is not None
        assert b.inputs["gust_rms_mps"] == b.config.gusts.rms_mps(calm.nominal.release_altitude_m)


def test_a_drop_redrawn_alone_meets_the_same_gusts(gusty: Scenario) -> None:
    seed = gusty.campaign.root_seed
    alone = gusty.sample(seed, 9).config.gusts
    for i in range(9):
        gusty.sample(seed, i)
    assert gusty.sample(seed, 9).config.gusts == alone
    assert gusty.sample(seed, 10).config.gusts != alone


def test_gusty_drop_lands_and_moves_the_impact(gusty: Scenario, calm: Scenario) -> None:
    """The same drop, calm and in light turbulence: both land with a finite miss, and the
    gusts move the impact (by more than the 1e-6 m of round-off of the zero-gust test)."""
    seed = calm.campaign.root_seed
    a, b = calm.sample(seed, 2), gusty.sample(seed, 2)
    ra, rb = simulate_drop(a.config, a.rng), simulate_drop(b.config, b.rng)
    assert ra.status == rb.status == "landed"
    assert math.isfinite(rb.miss_m)
    assert (
        math.hypot(ra.impact_north_m - rb.impact_north_m, ra.impact_east_m - rb.impact_east_m) > 0.1
    )


def test_nominal_drop_has_no_gusts(gusty: Scenario) -> None:
    drop = gusty.nominal_drop()
    assert drop.config.gusts is None
    assert drop.inputs["gust_rms_mps"] == 0.0


def test_scenario_text_round_trip_keeps_the_gusts(gusty: Scenario) -> None:
    text = scenario_to_text(gusty)
    again = parse_scenario(yaml.safe_load(text), path="resolved.yaml", text=text)
    assert again.gusts == gusty.gusts
    assert again.gusts is not None and again.gusts.w20_mps is None  # surface_wind
    light = dataclasses.replace(gusty, gusts=DrydenGusts(w20_mps=15.0 * KT))
    text = scenario_to_text(light)
    assert parse_scenario(yaml.safe_load(text), path="light.yaml", text=text).gusts == light.gusts


def test_surface_wind_intensity_follows_each_drops_own_wind(gusty: Scenario) -> None:
    """``intensity: surface_wind``: W20 is the drop's dispersed mean wind at the ground,
    W + WF (the handbook's sigma_w = 0.1 W20). The gusts are linear in W20, so each drop's
    profile divided by the same draw at W20 = 1 m/s is its own W + WF at every node."""
    assert gusty.gusts is not None and gusty.gusts.w20_mps is None
    seed = gusty.campaign.root_seed
    w20s = []
    for i in range(6):
        drop = gusty.sample(seed, i)
        w20 = max(0.0, drop.inputs["wind_speed_mps"] + drop.inputs["wind_ground_increment_mps"])
        unit = DrydenGusts(w20_mps=1.0).realise(
            np.random.default_rng(stream_seed(seed, i, "gusts")),
            top_altitude_m=max(drop.config.release_altitude_m, gusty.nominal.release_altitude_m),
            airspeed_mps=gusty.trim_airspeed_mps,
            sink_rate_mps=gusty.trim_Vv_mps,
        )
        assert drop.config.gusts is not None
        assert np.allclose(drop.config.gusts.north_mps, w20 * unit.north_mps, rtol=1e-12)
        assert np.allclose(drop.config.gusts.east_mps, w20 * unit.east_mps, rtol=1e-12)
        w20s.append(w20)
    assert len(set(w20s)) == len(w20s)  # the intensity really does vary from drop to drop


def test_budget_variants_keep_each_drops_gusts(gusty: Scenario) -> None:
    """A surface-wind intensity comes from the full scenario's wind in every variant where
    gusts are on, so fixing W or WF at its mean does not change a drop's gusts. (A variant
    that fixes the release altitude draws them up to 700 m only; below, they are the same.)"""
    seed = gusty.campaign.root_seed
    variants = {v.name: v.scenario for v in budget_variants(gusty)}
    for i in (0, 1, 2):
        full = gusty.sample(seed, i).config.gusts
        assert full is not None
        for name in ("alone_gusts", "without_wind_speed", "without_wind_increment"):
            drop = variants[name].sample(seed, i)
            got = drop.config.gusts
            assert got is not None
            n = min(got.altitude_m.size, full.altitude_m.size)
            assert got.altitude_m[n - 1] >= 700.0
            for a, b in ((got.north_mps, full.north_mps), (got.east_mps, full.east_mps)):
                assert np.array_equal(a[:n], b[:n]), (name, i)
            assert drop.inputs["gust_rms_mps"] == gusty.sample(seed, i).inputs["gust_rms_mps"]
        off = variants["without_gusts"].sample(seed, i).config.gusts
        assert off is not None and not np.any(off.north_mps) and not np.any(off.east_mps)


def test_step_bound_is_a_quarter_of_the_shortest_correlation_length() -> None:
    """L_u(10 ft) = 10 / (0.177 + 0.00823)^1.2 ft = 75.6 ft = 23.05 m (hand value, 4 digits);
    times Vv / V of the default trim, over 4: 2.69 m."""
    bound = DrydenGusts.max_step_m(airspeed_mps=V_MPS, sink_rate_mps=VV_MPS)
    assert bound == pytest.approx(23.05 * VV_MPS / V_MPS / 4.0, rel=1e-3)
    assert DrydenGusts(w20_mps=1.0).altitude_step_m < bound


def test_a_calm_scenario_has_no_gust_source_in_its_budget(calm: Scenario) -> None:
    names = [v.name for v in budget_variants(calm)]
    # none, 11 sources alone and removed (release, W, direction, WF, 7 sensor parts), all
    assert len(names) == 24 and "alone_gusts" not in names
    assert scenario_sources(calm)[-1] == "sensor_body_rates"


def test_validate_summary_names_the_gusts(gusty: Scenario, calm: Scenario) -> None:
    assert "gusts: low-altitude Dryden, horizontal, W20 = each drop's surface wind" in (
        resolved_summary(gusty)
    )
    assert "gusts:" not in resolved_summary(calm)


def test_gusts_met_in_flight_have_the_dryden_time_scale() -> None:
    """The whole chain, in the plant: 200 straight glides from 700 m, each through its own
    realisation (calm mean wind). Above 1000 ft, L_u = 1000 ft, so the gust the parafoil
    meets 10 s apart is correlated by exp(-V 10 s / L_u) = 0.78 (Dryden, frozen field
    crossed at the airspeed V), whatever the plant's sink rate does in the gusts; its
    spread is sigma_u = 0.1 W20. 400 samples: standard error about 0.02 for the
    correlation (bound 0.06) and 3.5 % for sigma (bound 12 %). Measured: 0.764 against
    0.782, and 1.525 m/s against 1.543 m/s."""
    g = DrydenGusts(w20_mps=DRYDEN_INTENSITIES_W20_MPS["moderate"])
    config = DropConfig(release_altitude_m=700.0, release_north_m=0.0)
    plant = dynamics.Plant(config.parafoil)
    rng = np.random.default_rng(7)
    dt, t1, t2 = 0.05, 20.0, 30.0
    first, second = [], []
    for _ in range(200):
        profile = g.realise(rng, top_altitude_m=700.0, airspeed_mps=V_MPS, sink_rate_mps=VV_MPS)
        table = dynamics.WindTable(
            *with_gusts(RampWind(speed_mps=0.0, towards_rad=0.0).arrays(None), profile)
        )
        state = release_state(config, *table.at(700.0))
        states, _ = plant.propagate(state, 0.0, round(t2 / dt), dt, table)
        for t, out in ((t1, first), (t2, second)):
            h = -float(states[round(t / dt), dynamics.IX_D])
            assert h > 1000 * FT  # both samples in the band where L_u is constant
            out.extend(table.at(h))
    a, b = np.array(first), np.array(second)
    expected = math.exp(-V_MPS * (t2 - t1) / (1000 * FT))
    assert float(np.corrcoef(a, b)[0, 1]) == pytest.approx(expected, abs=0.06)
    assert float(np.std(a)) == pytest.approx(0.1 * g.w20_mps, rel=0.12)  # type: ignore[operator]
