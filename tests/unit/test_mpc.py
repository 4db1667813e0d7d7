"""Tests of the yaw-tracking MPC (Slegers & Yakimenko 2011, section 5, eq. 35-40)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dropsim.gnc.mpc import (
    PAPER_B_SCALE,
    MpcController,
    MpcSettings,
    RollYawModel,
    prediction_matrices,
)

C = np.array([0.0, 1.0, 0.0, 0.0])  # eq. 35: the output is the yaw angle

# Eq. 35 as printed (sample time 0.5 s), to check paper_eq35 against the source.
PAPER_A = np.array(
    [
        [0.962, 0.0, 0.153, 0.012],
        [0.0078, 1.0, -0.011, 0.043],
        [-0.103, 0.0, 0.033, 0.004],
        [0.0191, 0.0, -0.0023, -0.003],
    ]
)
PAPER_B = np.array([-0.006, 0.0501, -0.0131, 0.1098])


@pytest.fixture(scope="module")
def model() -> RollYawModel:
    return RollYawModel.paper_eq35()


# --- settings and model validation ------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"horizon_steps": 0}, "horizon_steps"),
        ({"horizon_steps": 2.5}, "horizon_steps"),
        ({"horizon_steps": True}, "horizon_steps"),
        ({"tracking_weight": 0.0}, "tracking_weight"),
        ({"control_weight": -1.0}, "control_weight"),
        ({"control_weight": math.nan}, "control_weight"),
        ({"brake_limit": 1.5}, "brake_limit"),
        ({"brake_limit": 0.0}, "brake_limit"),
    ],
)
def test_settings_reject_bad_values_naming_the_field(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        MpcSettings(**kwargs)


def test_settings_are_keyword_only_and_frozen() -> None:
    with pytest.raises(TypeError):
        MpcSettings(10)  # type: ignore[misc]
    s = MpcSettings()
    with pytest.raises(AttributeError):
        s.horizon_steps = 3  # type: ignore[misc]


def test_model_validates_shapes() -> None:
    with pytest.raises(ValueError, match="Ad"):
        RollYawModel(Ad=np.eye(3), Bd=np.zeros(4), sample_time_s=0.5)
    with pytest.raises(ValueError, match="Bd"):
        RollYawModel(Ad=np.eye(4), Bd=np.zeros(3), sample_time_s=0.5)
    with pytest.raises(ValueError, match="sample_time_s"):
        RollYawModel(Ad=np.eye(4), Bd=np.zeros(4), sample_time_s=0.0)


def test_paper_model_is_eq35_with_B_rescaled(model: RollYawModel) -> None:
    # Source: eq. 35 (A, B as printed) and docs/model/plant.md#linearisation (B per unit delta_a/d =
    # B / 0.221).
    # Exact up to round-off: the values are copied constants, so tolerance 1e-15.
    np.testing.assert_allclose(model.Ad, PAPER_A, rtol=0, atol=1e-15)
    np.testing.assert_allclose(model.Bd * PAPER_B_SCALE, PAPER_B, rtol=1e-14)
    assert model.sample_time_s == 0.5
    assert not model.Ad.flags.writeable
    assert model == RollYawModel.paper_eq35() and hash(model) == hash(RollYawModel.paper_eq35())


# --- prediction matrices (eq. 36-38) ------------------------------------------------------------


def test_prediction_matrices_structure(model: RollYawModel) -> None:
    hp = 7
    k_ca, k_cab = prediction_matrices(model, hp)
    assert k_ca.shape == (hp, 4)
    assert k_cab.shape == (hp, hp)
    a, b = model.Ad, model.Bd
    for i in range(hp):
        # eq. 37: row i is C A^(i+1). Matrix powers of a 4 x 4 agree to round-off (1e-14).
        np.testing.assert_allclose(k_ca[i], C @ np.linalg.matrix_power(a, i + 1), atol=1e-14)
        for j in range(hp):
            expected = C @ np.linalg.matrix_power(a, i - j) @ b if j <= i else 0.0
            # eq. 38: lower-triangular Toeplitz with C A^(i-j) B; zeros exactly above.
            assert k_cab[i, j] == pytest.approx(expected, abs=1e-14)
    assert np.all(np.triu(k_cab, 1) == 0.0)
    np.testing.assert_allclose(np.diag(k_cab), C @ b, rtol=1e-14)


def test_prediction_matches_a_simulation_of_the_model(model: RollYawModel) -> None:
    # eq. 36: psi_hat = K_CA x_k + K_CAB U is the model stepped Hp times.
    rng = np.random.default_rng(35)
    hp = 12
    k_ca, k_cab = prediction_matrices(model, hp)
    for _ in range(5):
        x0 = rng.normal(size=4)
        u = rng.uniform(-1.0, 1.0, hp)
        x = x0.copy()
        psi = []
        for k in range(hp):
            x = model.Ad @ x + model.Bd * u[k]
            psi.append(x[1])
        # Same arithmetic in a different order: round-off only (1e-12).
        np.testing.assert_allclose(k_ca @ x0 + k_cab @ u, psi, atol=1e-12)


# --- the constant gain (eq. 39, 40) -------------------------------------------------------------


@pytest.mark.parametrize(
    "settings", [MpcSettings(), MpcSettings(horizon_steps=4, control_weight=0.5)]
)
def test_gain_equals_least_squares_solve_of_eq39(
    model: RollYawModel, settings: MpcSettings
) -> None:
    ctrl = MpcController(model, settings)
    hp = settings.horizon_steps
    k_ca, k_cab = prediction_matrices(model, hp)
    sq, sr = math.sqrt(settings.tracking_weight), math.sqrt(settings.control_weight)
    # J = |sqrt(Q)(psi_c - K_CA x - K_CAB U)|^2 + |sqrt(R_u) U|^2 as one least-squares problem.
    lhs = np.vstack([sq * k_cab, sr * np.eye(hp)])
    rng = np.random.default_rng(40)
    for _ in range(20):
        x = np.array(
            [rng.normal(0, 0.1), rng.uniform(-3.0, 3.0), rng.normal(0, 0.2), rng.normal(0, 0.2)]
        )
        ref = x[1] + np.cumsum(rng.normal(0.0, 0.1, hp))
        ref[0] = x[1] + rng.uniform(-3.0, 3.0)  # first error within pi: no wrap involved
        ref[1:] += ref[0] - x[1]
        rhs = np.concatenate([sq * (ref - k_ca @ x), np.zeros(hp)])
        u_ls = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        # Two solves of the same well-conditioned problem: agreement to 1e-9 of the scale.
        np.testing.assert_allclose(
            ctrl.optimal_sequence(x, ref), u_ls, atol=1e-9 * (1 + np.abs(u_ls).max())
        )
        lim = settings.brake_limit
        assert ctrl.brake_command(x, ref) == pytest.approx(np.clip(u_ls[0], -lim, lim), abs=1e-9)


def test_first_row_and_state_gain_are_consistent(model: RollYawModel) -> None:
    ctrl = MpcController(model, MpcSettings())
    np.testing.assert_array_equal(ctrl.first_row_gain, ctrl.gain_matrix[0])
    k_ca, _ = ctrl.prediction
    np.testing.assert_allclose(ctrl.state_gain, ctrl.first_row_gain @ k_ca, rtol=1e-15)
    # A held heading with the state at rest on it needs no brake: the yaw column of K_CA is 1.
    x = np.array([0.0, 0.7, 0.0, 0.0])
    assert ctrl.brake_command(x, np.full(ctrl.horizon_steps, 0.7)) == pytest.approx(0.0, abs=1e-12)


def test_command_saturates_at_the_brake_limit(model: RollYawModel) -> None:
    ctrl = MpcController(model, MpcSettings(brake_limit=0.6))
    x = np.zeros(4)
    hp = ctrl.horizon_steps
    assert ctrl.brake_command(x, np.full(hp, 1.5)) == 0.6  # 86 deg to the right
    assert ctrl.brake_command(x, np.full(hp, -1.5)) == -0.6
    # Unsaturated for a small error, with the sign of the error (positive brake turns right).
    small = ctrl.brake_command(x, np.full(hp, 0.01))
    assert 0.0 < small < 0.6


def test_heading_error_is_wrapped(model: RollYawModel) -> None:
    ctrl = MpcController(model, MpcSettings())
    hp = ctrl.horizon_steps
    # Estimate just right of -pi, reference just left of +pi: 0.02 rad apart across the cut.
    x = np.array([0.0, -math.pi + 0.01, 0.0, 0.0])
    ref = np.full(hp, math.pi - 0.01)
    u = ctrl.brake_command(x, ref)
    # The equivalent reference on the estimate's side of the cut gives the same command.
    assert u == pytest.approx(ctrl.brake_command(x, ref - 2 * math.pi), abs=1e-12)
    # A small left turn, not a full-brake loop the long way round.
    assert -0.2 < u < 0.0
    # Any whole number of turns added to the reference changes nothing (round-off 1e-9).
    for k in (-3, -1, 1, 2, 5):
        assert ctrl.brake_command(x, ref + 2 * math.pi * k) == pytest.approx(u, abs=1e-9)
    # A continuous reference that runs through +pi is followed through it, not unwound.
    x = np.array([0.0, math.pi - 0.05, 0.0, 0.0])
    ref = math.pi - 0.05 + np.linspace(0.05, 0.5, hp)
    u_cross = ctrl.brake_command(x, ref)
    x_shift = x.copy()
    x_shift[1] -= 2 * math.pi
    assert u_cross > 0.0
    assert ctrl.brake_command(x_shift, ref) == pytest.approx(u_cross, abs=1e-9)


def test_rejects_bad_shapes_and_non_finite_input(model: RollYawModel) -> None:
    ctrl = MpcController(model, MpcSettings())
    with pytest.raises(ValueError, match="psi_ref_rad"):
        ctrl.brake_command(np.zeros(4), np.zeros(3))
    with pytest.raises(ValueError, match="state_est"):
        ctrl.brake_command(np.zeros(3), np.zeros(ctrl.horizon_steps))
    x = np.array([0.0, math.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="non-finite"):
        ctrl.brake_command(x, np.zeros(ctrl.horizon_steps))


# --- on the 6-DoF plant -------------------------------------------------------------------------


def _fly_heading_step(ctrl: MpcController, step_rad: float, duration_s: float):
    """Close the loop on the plant with the true [phi, psi, p, r]; brake held between samples."""
    from dropsim.truth import dynamics
    from dropsim.truth import trim as trim_analysis
    from dropsim.truth.parafoil import ParafoilParams

    params = ParafoilParams()
    plant = dynamics.Plant(params)
    x = trim_analysis.trim(params).state.copy()
    x[2] = -2000.0  # high enough never to land
    wind = dynamics.WindTable.uniform(0.0, 0.0)
    dt_plant = 0.05  # the paper's RK4 step (section 6)
    n_sub = round(ctrl.sample_time_s / dt_plant)
    buf = np.empty((n_sub + 1, 12))
    psi, brake = [], []
    ref = np.full(ctrl.horizon_steps, step_rad)
    for _ in range(round(duration_s / ctrl.sample_time_s)):
        u = ctrl.brake_command(x[[3, 5, 9, 11]], ref)
        psi.append(x[5])
        brake.append(u)
        states, n_done = plant.propagate(x, u, n_sub, dt_plant, wind, out=buf)
        assert n_done == n_sub
        x = states[n_sub].copy()
    return np.array(psi), np.array(brake)


def _plant_model(sample_time_s: float) -> RollYawModel:
    from dropsim.truth import trim as trim_analysis
    from dropsim.truth.parafoil import ParafoilParams

    ad, bd = trim_analysis.linearize_roll_yaw(ParafoilParams(), sample_time_s)
    return RollYawModel(Ad=ad, Bd=bd, sample_time_s=sample_time_s)


@pytest.mark.parametrize("source", ["linearised plant", "paper eq. 35 / 0.221"])
@pytest.mark.parametrize("brake_limit", [1.0, 0.5])
def test_plant_heading_step_settles_without_overshoot(source: str, brake_limit: float) -> None:
    model = _plant_model(0.5) if source == "linearised plant" else RollYawModel.paper_eq35()
    ctrl = MpcController(model, MpcSettings(brake_limit=brake_limit))
    step = math.radians(90.0)
    psi, brake = _fly_heading_step(ctrl, step, duration_s=30.0)
    t = np.arange(psi.size) * ctrl.sample_time_s
    # Never beyond the brake limit (it is the saturation itself, so exact).
    assert np.all(np.abs(brake) <= brake_limit)
    # The brake is used: saturated at the start (90 deg needs >= 3.2 s at the full-brake
    # turn rate of 28.4 deg/s, docs/model/plant.md#steady-turns), off again once settled.
    assert brake[0] == brake_limit
    assert np.all(np.abs(brake[t >= 15.0]) < 0.02)
    # Overshoot bound 1 deg: the Table 1 yaw noise (1 sigma), below which the navigator
    # cannot see it; measured 0.25 deg (0.14 deg at the 0.5 limit) with either model.
    assert np.degrees(psi.max() - step) < 1.0
    # Settled: within 2 deg by 3 s after the 90 deg would take at the limit's steady rate,
    # and within 0.2 deg (a tenth of the Table 1 yaw bias) from 15 s on.
    t_min = step / (math.radians(28.4) * brake_limit)
    assert np.all(np.abs(np.degrees(psi[t >= t_min + 3.0] - step)) < 2.0)
    assert np.all(np.abs(np.degrees(psi[t >= 15.0] - step)) < 0.2)
    # Monotone approach: the heading never turns back by more than 0.1 deg.
    assert np.all(np.diff(psi) > -math.radians(0.1))
