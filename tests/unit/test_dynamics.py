"""The 6-DoF plant against the published and specified values.

Sources: docs/model/plant.md#checks (trim, steady turns, modes, the eq. (35) linearisation);
Slegers & Yakimenko (2011) Appendix 2.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dropsim.truth import dynamics
from dropsim.truth import trim as trim_analysis
from dropsim.truth.dynamics import IX_D, IX_E, IX_N, IX_PSI, Plant, WindTable
from dropsim.truth.parafoil import ParafoilParams, parafoil_by_name

PARAMS = ParafoilParams()

# The paper's eq. (35) discrete roll/yaw model, T = 0.5 s.
A_EQ35 = np.array(
    [
        [0.962, 0.0, 0.153, 0.012],
        [0.0078, 1.0, -0.011, 0.043],
        [-0.103, 0.0, 0.033, 0.004],
        [0.0191, 0.0, -0.0023, -0.003],
    ]
)
B_EQ35 = np.array([-0.006, 0.0501, -0.0131, 0.1098])


def test_trim_matches_model_spec() -> None:
    """docs/model/plant.md#trim: Vh 6.625, Vv 3.489 m/s, alpha 27.85 deg. 0.5 %: the page quotes
    four significant figures, and the solver converges to 1e-13."""
    t = trim_analysis.trim(PARAMS)
    assert t.Vh_mps == pytest.approx(6.625, rel=5e-3)
    assert t.Vv_mps == pytest.approx(3.489, rel=5e-3)
    assert math.degrees(t.alpha_rad) == pytest.approx(27.85, rel=5e-3)
    assert abs(math.degrees(t.theta_rad)) < 0.5  # docs/model/plant.md#trim: theta = 0.08 deg


def test_recalibrated_variant_trims_at_quoted_speeds() -> None:
    """docs/model/plant.md#recalibrated-variant: CD0 = 0.214, Cm0 = 0.3654 glide at the
    paper's 6.82 / 3.05 m/s."""
    t = trim_analysis.trim(parafoil_by_name("slegers2011_recalibrated"))
    assert t.Vh_mps == pytest.approx(6.82, rel=5e-3)
    assert t.Vv_mps == pytest.approx(3.05, rel=5e-3)


@pytest.mark.parametrize(("delta_a", "rate_degps"), [(0.25, 6.96), (0.5, 13.99), (1.0, 28.41)])
def test_steady_turn_rates(delta_a: float, rate_degps: float) -> None:
    """docs/model/plant.md#steady-turns; 2 % covers the averaging window and RK4 step choice."""
    turn = trim_analysis.steady_turn(PARAMS, delta_a)
    assert math.degrees(turn.turn_rate_radps) == pytest.approx(rate_degps, rel=0.02)
    assert turn.bank_rad > 0.0  # a right brake banks right


def test_linearisation_reproduces_eq35() -> None:
    """docs/model/plant.md#linearisation: every entry of A within 0.01 of eq. (35) (the paper
    prints 2-3 significant figures; the documented fit is 0.0032)."""
    ad, _ = trim_analysis.linearize_roll_yaw(PARAMS, 0.5)
    assert np.max(np.abs(ad - A_EQ35)) < 0.01


def test_linearisation_input_is_paper_b_over_0221() -> None:
    """docs/model/plant.md#linearisation: the paper's B equals 0.221 x our B per unit delta_a/d.

    5 % is a chosen bound (docs/validation/tolerances.md#eq-35-input-scale): the print has
    two to three figures and 0.221 is a fit with a 3 % spread. Three of the four entries meet it
    elementwise; the roll-rate
    entry B[2] (paper -0.0131) is 6.1 % off (the docs' own ratio for it is 0.208, not
    0.221), more than the 0.4 % rounding of a three-figure print. We therefore assert 5 %
    on the vector (relative to its norm) and elementwise on the three others, and pin B[2]
    at its measured 6.1 % so a change of the model shows up.
    """
    _, bd = trim_analysis.linearize_roll_yaw(PARAMS, 0.5)
    expected = B_EQ35 / 0.221
    assert np.linalg.norm(bd - expected) / np.linalg.norm(expected) < 0.05
    for i in (0, 1, 3):
        assert bd[i] == pytest.approx(expected[i], rel=0.05)
    assert bd[2] / expected[2] == pytest.approx(1.061, abs=0.005)


def test_compiled_rhs_equals_numpy_reference() -> None:
    """The compiled kernel and the matrix-form reference implement the same equations."""
    plant = Plant(PARAMS)
    plant_exact = Plant(dataclasses.replace(PARAMS, exact_wind_apparent_mass=True))
    rng = np.random.default_rng(20111)
    x_trim = trim_analysis.trim(PARAMS).state
    for _ in range(200):
        x = x_trim + rng.normal(scale=[5, 5, 5, 0.3, 0.2, 3, 1, 1, 1, 0.5, 0.5, 0.5])
        da = float(rng.uniform(-1.2, 1.2))
        wind = np.array([*rng.normal(scale=5.0, size=2), 0.0])
        np.testing.assert_allclose(
            plant.rhs(x, da, wind), dynamics.rhs_reference(x, da, wind, PARAMS), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            plant_exact.rhs(x, da, wind),
            dynamics.rhs_reference(x, da, wind, plant_exact.params),
            rtol=0,
            atol=1e-12,
        )


def _turning_flight(dt_s: float) -> np.ndarray:
    plant = Plant(PARAMS)
    x0 = trim_analysis.trim(PARAMS).state.copy()
    x0[IX_D] = -1000.0
    n = round(60.0 / dt_s)
    states, n_done = plant.propagate(x0, 0.5, n, dt_s, WindTable.uniform(3.0, 1.0))
    assert n_done == n
    return states[-1]


def test_rk4_step_convergence() -> None:
    """RK4 at 0.05 s against 0.01 s on a 60 s turn at half brake in wind: the end points
    agree within 0.05 m (RK4's error scales as dt^4; the fastest mode, -22.5 1/s, has
    |lambda dt| = 1.13 at 0.05 s, inside the stability limit, docs/model/plant.md#integration)."""
    coarse, fine = _turning_flight(0.05), _turning_flight(0.01)
    assert math.hypot(coarse[IX_N] - fine[IX_N], coarse[IX_E] - fine[IX_E]) < 0.05
    assert abs(coarse[IX_PSI] - fine[IX_PSI]) < 1e-3


@pytest.mark.parametrize(("exact", "tol_m"), [(True, 1e-4), (False, 1.5)])
def test_uniform_wind_shifts_track(exact: bool, tol_m: float) -> None:
    """In a uniform wind the ground track is the still-air track shifted by wind x time.

    Exactly with the exact apparent-mass wind term (docs/model/plant.md#exact-wind-apparent-mass):
    measured 4e-6 m after
    800 steps, round-off; 1e-4 m allows for it. Without the term, the default, the omitted
    force -I_AM (omega x W_body), of order 0.6 N in this turn, moves the track by a bounded
    amount: measured 0.89 m after 40 s of turning at 0.3 brake in 4.7 m/s; bound 1.5 m."""
    params = dataclasses.replace(PARAMS, exact_wind_apparent_mass=exact)
    plant = Plant(params)
    x0 = trim_analysis.trim(PARAMS).state.copy()
    x0[IX_D] = -500.0
    wn, we = 4.0, -2.5
    n, dt = 800, 0.05
    calm, _ = plant.propagate(x0, 0.3, n, dt, WindTable.uniform(0.0, 0.0))
    x0w = x0.copy()
    # same air-relative initial condition: add the wind, in body axes, to the velocity
    from dropsim.frames import dcm_ned_to_body

    x0w[6:9] += dcm_ned_to_body(*x0[3:6]) @ np.array([wn, we, 0.0])
    windy, _ = plant.propagate(x0w, 0.3, n, dt, WindTable.uniform(wn, we))
    t = np.arange(n + 1) * dt
    np.testing.assert_allclose(windy[:, IX_N], calm[:, IX_N] + wn * t, atol=tol_m)
    np.testing.assert_allclose(windy[:, IX_E], calm[:, IX_E] + we * t, atol=tol_m)
    np.testing.assert_allclose(windy[:, IX_D], calm[:, IX_D], atol=tol_m)


def test_propagation_stops_at_ground() -> None:
    plant = Plant(PARAMS)
    x0 = trim_analysis.trim(PARAMS).state.copy()
    x0[IX_D] = -10.0
    states, n_done = plant.propagate(x0, 0.0, 1000, 0.05, WindTable.uniform(0.0, 0.0))
    assert n_done < 1000
    assert states[n_done, IX_D] >= 0.0 > states[n_done - 1, IX_D]
    assert np.all(np.isfinite(states[: n_done + 1]))


def test_wind_table_interpolates_and_holds() -> None:
    table = WindTable(np.array([0.0, 100.0]), np.array([6.0, 4.0]), np.array([0.0, 2.0]))
    assert table.at(50.0) == pytest.approx((5.0, 1.0))
    assert table.at(500.0) == pytest.approx((4.0, 2.0))
    with pytest.raises(ValueError, match="altitude_m"):
        WindTable(np.array([10.0, 0.0]), np.array([1.0, 1.0]), np.array([0.0, 0.0]))


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("mass_kg", -1.0, "mass_kg"),
        ("Ixz_kgm2", 0.2, "Ixz_kgm2"),
        ("Izz_kgm2", 0.0, "Izz_kgm2"),
        ("Cma", 0.1, "Cma"),
        ("span_m", math.nan, "span_m"),
    ],
)
def test_parameter_validation_names_the_field(field: str, value: float, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        dataclasses.replace(PARAMS, **{field: value})


def test_unknown_variant_lists_valid_names() -> None:
    with pytest.raises(ValueError, match="slegers2011_recalibrated"):
        parafoil_by_name("snowflake")


def test_the_loops_stepper_is_propagate_with_its_checks_done_once() -> None:
    """Plant.stepper (what a drop's loop calls every control period) writes the same states
    as Plant.propagate, bit for bit, with a brake per step, a wind table and a density
    table, through to the ground; and refuses a wrong buffer once, at setup."""
    params = parafoil_by_name("slegers2011")
    plant = Plant(params)
    x0 = trim_analysis.trim(params).state.copy()
    x0[IX_D] = -40.0
    wind = WindTable(
        np.array([0.0, 30.0, 100.0]), np.array([1.0, 2.0, 3.0]), np.array([0.5, -1.0, 0.0])
    )
    density = dynamics.DensityTable(np.array([0.0, 100.0]), np.array([1.2, 1.1]))
    brake = np.linspace(-0.3, 0.4, 10)
    buf = np.empty((11, dynamics.N_STATES))
    step = plant.stepper(10, 0.05, buf, density=density)
    x = x0
    for _ in range(40):
        want, n_want = plant.propagate(x, brake, 10, 0.05, wind, density=density)
        n_done = step(x, brake, wind)
        assert n_done == n_want
        np.testing.assert_array_equal(buf[: n_done + 1], want[: n_done + 1])
        if n_done < 10:
            break
        x = buf[n_done].copy()
    assert n_done < 10  # the ground was reached
    with pytest.raises(ValueError, match="out: expected"):
        plant.stepper(10, 0.05, np.empty((10, dynamics.N_STATES)))
