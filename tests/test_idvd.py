"""Tests of the optimal final turn by IDVD, eq. (10)-(34) of Slegers & Yakimenko (2011).

Reference values come from the paper (section 4, Fig. 4-6) and from the prototype checks in
docs/model/idvd.md; each assertion states its source and the reason for its tolerance.
The heading march of eq. (25)-(30) and the kinematics of eq. (11) are re-implemented here
plainly (loops, no precomputation) as independent oracles.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from scipy.optimize import brentq

from dropsim.frames import wrap_angle
from dropsim.gnc import analytic as an
from dropsim.gnc.idvd import (
    FinalTurn,
    IdvdSettings,
    coefficients,
    evaluate_candidate,
    fa_point_x_m,
    ground_speed_mps,
    remaining_turn_time_s,
    solve_final_turn,
    tau_f_initial_guess,
    turn_entry_lead_rad,
)

VH = 6.82  # [m/s], paper section 3
VV = 3.05  # [m/s]
R = 37.5  # [m]
TAPP_DES = 7.5  # [s]
TTURN = math.pi * R / VH  # eq. (4), 17.27 s
RATE = VH / R  # |eq. (3)|, 0.182 rad/s = 10.4 deg/s
PSIDOT_MAX = math.radians(20.0)  # section 6
MARGIN = IdvdSettings().psidot_margin_radps

# docs/model/idvd.md#fig-5-case: the Fig. 5 case and the W = -7.7 m/s case, both from the TIP
# at y = 2R with psi0 = 0, psidot0 = 0, required time Tturn.
FIG5 = {"W": -3.4, "x0": -33.08, "xf": 25.65}
STRONG = {"W": -7.7, "x0": -139.61, "xf": -6.60}

BC = tuple[float, float, float, float, float, float]


def boundary_conditions(
    x0: float, y0: float, psi0: float, psidot0: float, W: float, Vh: float, xf: float
) -> tuple[BC, BC]:
    """Eq. (16)-(17) for x and y: (p0, p'0, p''0, pf, p'f, p''f), written out from the paper."""
    bx = (x0, -W + Vh * math.cos(psi0), -psidot0 * Vh * math.sin(psi0), xf, -W - Vh, 0.0)
    by = (y0, Vh * math.sin(psi0), psidot0 * Vh * math.cos(psi0), 0.0, 0.0, 0.0)
    return bx, by


def reference_march(
    bx: BC, by: BC, psi0: float, psidot0: float, W: float, Vh: float, tau_f: float, n: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eq. (25)-(30) literally: node times, unwrapped headings and rates, shape (n,)."""
    s = np.linspace(0.0, 1.0, n)
    x, xp, _ = evaluate_candidate(coefficients(*bx, tau_f), s, tau_f)
    y, yp, _ = evaluate_candidate(coefficients(*by, tau_f), s, tau_f)
    d_tau = tau_f / (n - 1)  # eq. (25)
    t, psi, rate = [0.0], [psi0], [psidot0]
    for j in range(1, n):
        vg = math.sqrt(Vh**2 + W**2 - 2.0 * Vh * W * math.cos(psi[-1]))
        dt = math.hypot(x[j] - x[j - 1], y[j] - y[j - 1]) / vg  # eq. (27)
        lam = d_tau / dt  # eq. (28)
        raw = math.atan2(lam * yp[j], lam * xp[j] + W)  # eq. (29)
        new = psi[-1] + float(wrap_angle(raw - psi[-1]))
        rate.append((new - psi[-1]) / dt)  # eq. (30)
        psi.append(new)
        t.append(t[-1] + dt)
    return np.array(t), np.array(psi), np.array(rate)


def reference_cost(
    bx: BC,
    by: BC,
    psi0: float,
    W: float,
    Vh: float,
    tau_f: float,
    required: float,
    settings: IdvdSettings,
) -> tuple[float, float, float]:
    """Eq. (31)-(32): (cost [s^2], total time [s], peak |psidot| over nodes 2..N [rad/s])."""
    t, _, rate = reference_march(bx, by, psi0, 0.0, W, Vh, tau_f, settings.n_nodes)
    peak = float(np.max(np.abs(rate[1:])))
    excess = max(0.0, peak - settings.psidot_max_radps)
    return (t[-1] - required) ** 2 + settings.k_psi * excess**2, float(t[-1]), peak


def fly_heading_command(turn: FinalTurn, x0: float, y0: float, W: float, Vh: float) -> np.ndarray:
    """Integrate eq. (11) exactly under the piecewise-linear heading command; end (x, y) [m].

    Over a segment where psi goes linearly from a to b in dt, the integral of cos(psi) is
    dt cos((a+b)/2) sinc((b-a)/2) and that of sin(psi) is dt sin((a+b)/2) sinc((b-a)/2).
    """
    dt = np.diff(turn.time_s)
    a, b = turn.psi_rad[:-1], turn.psi_rad[1:]
    shrink = np.sinc((b - a) / (2.0 * math.pi))  # numpy's sinc is sin(pi u) / (pi u)
    mid = 0.5 * (a + b)
    x = x0 + np.sum(-W * dt + Vh * dt * np.cos(mid) * shrink)
    y = y0 + np.sum(Vh * dt * np.sin(mid) * shrink)
    return np.array([x, y])


def solve(
    case: dict[str, float],
    *,
    y0: float = 2.0 * R,
    psi0: float = 0.0,
    psidot0: float = 0.0,
    required: float = TTURN,
    settings: IdvdSettings | None = None,
) -> FinalTurn:
    return solve_final_turn(
        x0_m=case["x0"],
        y0_m=y0,
        psi0_rad=psi0,
        psidot0_radps=psidot0,
        W_mps=case["W"],
        Vh_mps=VH,
        xf_m=case["xf"],
        required_time_s=required,
        settings=IdvdSettings() if settings is None else settings,
    )


# ------------------------------------------------------------------------------------------
# Eq. (19)-(20) and the candidate path
# ------------------------------------------------------------------------------------------


def test_closed_form_eq20_equals_linear_solve_of_eq19() -> None:
    # The matrix of eq. (19) (docs/model/idvd.md#candidate-path) solved numerically must give the
    # closed form of
    # eq. (20), including the corrected sign of a1. Tolerance: round-off of a well-conditioned
    # 6x6 solve on inputs of order 100.
    m = np.array(
        [
            [1, 0, 0, 0, 0, 0],
            [1, 1, 1, 1, 0, 0],
            [0, 1, 0, 0, math.pi, 2 * math.pi],
            [0, 1, 2, 3, -math.pi, 2 * math.pi],
            [0, 0, 2, 0, 0, 0],
            [0, 0, 2, 6, 0, 0],
        ],
        dtype=float,
    )
    rng = np.random.default_rng(19)
    for _ in range(200):
        p0, pf = rng.uniform(-200.0, 200.0, 2)
        dp0, dpf = rng.uniform(-15.0, 15.0, 2)
        ddp0, ddpf = rng.uniform(-3.0, 3.0, 2)
        tau = rng.uniform(1.0, 60.0)
        rhs = np.array([p0, pf, dp0 * tau, dpf * tau, ddp0 * tau**2, ddpf * tau**2])
        expected = np.linalg.solve(m, rhs)
        got = coefficients(p0, dp0, ddp0, pf, dpf, ddpf, tau)
        scale = 1.0 + np.max(np.abs(rhs))
        np.testing.assert_allclose(got, expected, rtol=0.0, atol=1e-12 * scale)


def test_evaluate_candidate_derivatives_match_finite_differences() -> None:
    # Eq. (18): dP/dtau = P'(s) / tau_f and d2P/dtau2 = P''(s) / tau_f^2. Central differences
    # in tau with h = 1e-4 s are accurate to ~h^2 |P'''| ~ 1e-7; allow 1e-5 (m/s, m/s^2).
    coeffs = np.array([10.0, -40.0, 25.0, -7.0, 12.0, -3.0])
    tau_f = 17.0
    tau = np.linspace(0.5, 16.5, 9)
    h = 1e-4
    p, dp, ddp = evaluate_candidate(coeffs, tau / tau_f, tau_f)
    p_hi, dp_hi, _ = evaluate_candidate(coeffs, (tau + h) / tau_f, tau_f)
    p_lo, dp_lo, _ = evaluate_candidate(coeffs, (tau - h) / tau_f, tau_f)
    np.testing.assert_allclose(dp, (p_hi - p_lo) / (2 * h), atol=1e-5)
    np.testing.assert_allclose(ddp, (dp_hi - dp_lo) / (2 * h), atol=1e-5)
    assert p.shape == tau.shape


# Mid-turn update: on the constant-rate turn 3.57 s after the Fig. 5 TIP, turning at -Vh/R,
# with 13.70 s left, like the 13.7 s update of docs/model/idvd.md#search-interval.
T_IN = 3.57  # [s]
MID_CASE = {"W": -3.4, "x0": -33.08 + 3.4 * T_IN + R * math.sin(RATE * T_IN), "xf": 25.65}
MID_KW: dict[str, Any] = {
    "y0": 2 * R + R * (math.cos(RATE * T_IN) - 1.0),
    "psi0": -RATE * T_IN,
    "psidot0": -RATE,
    "required": TTURN - T_IN,
}

CASES = [
    pytest.param(FIG5, {}, id="fig5"),
    pytest.param(STRONG, {}, id="W=-7.7"),
    pytest.param(FIG5, {"psi0": math.radians(12.0), "y0": 69.0}, id="fig5-heading-error"),
    pytest.param(MID_CASE, MID_KW, id="mid-turn"),
]


@pytest.mark.parametrize(("case", "kw"), CASES)
def test_path_meets_all_twelve_boundary_conditions(
    case: dict[str, float], kw: dict[str, Any]
) -> None:
    # Eq. (16)-(17): position, velocity and acceleration of x and y at s = 0 and s = 1 (with
    # lambda = 1 at the ends, virtual derivatives are physical ones, eq. 21-23). These hold
    # exactly for any tau_f, so the tolerance is round-off: 1e-9 (m, m/s, m/s^2).
    turn = solve(case, **kw)
    bx, by = boundary_conditions(
        case["x0"],
        kw.get("y0", 2 * R),
        kw.get("psi0", 0.0),
        kw.get("psidot0", 0.0),
        case["W"],
        VH,
        case["xf"],
    )
    for coeffs, bc in ((turn.coeffs_x, bx), (turn.coeffs_y, by)):
        p, dp, ddp = evaluate_candidate(coeffs, np.array([0.0, 1.0]), turn.tau_f_s)
        got = (p[0], dp[0], ddp[0], p[1], dp[1], ddp[1])
        np.testing.assert_allclose(got, bc, rtol=0.0, atol=1e-9)
    # The stored nodes lie on that polynomial, and the heading ends upwind (-pi): the end
    # velocity (-W - Vh, 0) is the air-relative velocity (-Vh, 0).
    s = np.linspace(0.0, 1.0, turn.time_s.size)
    for nodes, coeffs in ((turn.x_m, turn.coeffs_x), (turn.y_m, turn.coeffs_y)):
        np.testing.assert_allclose(
            nodes, evaluate_candidate(coeffs, s, turn.tau_f_s)[0], rtol=0.0, atol=1e-9
        )
    assert turn.psi_rad[0] == kw.get("psi0", 0.0)
    assert turn.psi_rad[-1] == pytest.approx(-math.pi, abs=1e-9)


@pytest.mark.parametrize(("case", "kw"), CASES)
def test_heading_march_matches_a_literal_eq25_to_eq31(
    case: dict[str, float], kw: dict[str, Any]
) -> None:
    # The solver's precomputed march must reproduce eq. (25)-(30) written out node by node,
    # and report the cost (31)-(32) of its own tau_f; round-off tolerance.
    turn = solve(case, **kw)
    psi0, psidot0 = kw.get("psi0", 0.0), kw.get("psidot0", 0.0)
    bx, by = boundary_conditions(
        case["x0"], kw.get("y0", 2 * R), psi0, psidot0, case["W"], VH, case["xf"]
    )
    t, psi, rate = reference_march(bx, by, psi0, psidot0, case["W"], VH, turn.tau_f_s, 25)
    np.testing.assert_allclose(turn.time_s, t, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(turn.psi_rad, psi, rtol=0.0, atol=1e-10)
    np.testing.assert_allclose(turn.psidot_radps, rate, rtol=0.0, atol=1e-9)
    cost, total, peak = reference_cost(
        bx, by, psi0, case["W"], VH, turn.tau_f_s, turn.required_time_s, IdvdSettings()
    )
    assert turn.total_time_s == pytest.approx(total, abs=1e-10)
    assert turn.peak_psidot_radps == pytest.approx(peak, abs=1e-10)
    assert turn.cost == pytest.approx(cost, rel=1e-9, abs=1e-14)


# ------------------------------------------------------------------------------------------
# The paper's cases
# ------------------------------------------------------------------------------------------


def test_fig5_optimal_turn() -> None:
    turn = solve(FIG5)
    # docs/model/idvd.md#fig-5-case: tau_f = 16.85, total 17.30 s, peak 20.0 deg/s, yaw
    # from 0 to -180 deg. Those figures are rounded to the last digit shown; our tau_f is
    # resolved to xtol = 1e-3 s, so 0.01 (s, s) and 0.05 deg/s.
    assert turn.tau_f_s == pytest.approx(16.85, abs=0.01)
    assert turn.total_time_s == pytest.approx(17.30, abs=0.01)
    assert math.degrees(turn.peak_psidot_radps) == pytest.approx(20.0, abs=0.05)
    # Paper, Fig. 5: "the system still captures the FA in exactly Tturn seconds": within the
    # 0.05 s feasibility tolerance, with the yaw rate within the limit plus the stated margin.
    assert abs(turn.time_error_s) <= 0.05
    assert turn.peak_psidot_radps <= PSIDOT_MAX + MARGIN
    assert turn.feasible and turn.converged
    # One smooth left turn: heading never increases (tolerance: round-off).
    assert np.all(np.diff(turn.psi_rad) <= 1e-12)

    # Paper, Fig. 5: "the optimal final turn and constant turn rate commands are similar;
    # however ... the yaw angle changes smoothly at departure from the TIP and arrival at
    # the FA". Constant-rate turn: psi = -(Vh/R) t, path x0 - W t + R sin(Vh t/R),
    # 2R + R (cos(Vh t/R) - 1), compared at the optimal turn's node times.
    t = turn.time_s
    psi_const = np.maximum(-RATE * t, -math.pi)
    x_const = FIG5["x0"] - FIG5["W"] * t + R * np.sin(np.minimum(RATE * t, math.pi))
    y_const = 2 * R + R * (np.cos(np.minimum(RATE * t, math.pi)) - 1.0)
    # "Similar": the optimal turn starts at zero rate so it lags the constant-rate turn
    # early and catches up late; the lag peaks at ~10 deg (prototype). Allow 15 deg, well
    # under the 180 deg swept, and a path within 0.15 R (5.6 m; measured 3.2 m).
    assert np.max(np.abs(turn.psi_rad - psi_const)) < math.radians(15.0)
    assert np.max(np.hypot(turn.x_m - x_const, turn.y_m - y_const)) < 0.15 * R
    # "Smooth at both ends": the first and last planned rates (backward differences over a
    # ~0.7 s segment, so they average a rate rising from zero) are under a quarter of the
    # constant rate's 10.4 deg/s, which a constant-rate turn would show from the first
    # instant; mid-turn the rate is about twice the constant rate.
    assert abs(turn.psidot_radps[1]) < 0.25 * RATE
    assert abs(turn.psidot_radps[-1]) < 0.25 * RATE
    assert turn.peak_psidot_radps > 1.5 * RATE
    # Paper: ten iterations on the flight computer; docs/model/idvd.md#fig-5-case: 13 here.
    assert turn.n_evaluations <= 25


def test_fig5_eq24_guess_is_a_length_far_above_the_solution() -> None:
    # docs/model/idvd.md#fig-5-case: the eq. (24) guess is 149.6 (rounded to 0.1) against tau_f =
    # 16.85 s,
    # which is why the search brackets the required time instead (IdvdSettings).
    guess = tau_f_initial_guess(FIG5["x0"], 2 * R, FIG5["xf"], 0.0)
    assert guess == pytest.approx(149.6, abs=0.05)
    assert guess > 5.0 * solve(FIG5).tau_f_s


def test_strong_wind_case_trades_timing_for_the_yaw_rate_limit() -> None:
    turn = solve(STRONG)
    # docs/model/idvd.md#fig-5-case: tau_f = 20.09, total 17.77 s (rounded to 0.01): "the yaw-rate
    # penalty binds and trades 0.5 s of timing for the limit".
    assert turn.tau_f_s == pytest.approx(20.09, abs=0.01)
    assert turn.total_time_s == pytest.approx(17.77, abs=0.01)
    assert turn.time_error_s > 0.4
    assert turn.peak_psidot_radps > PSIDOT_MAX + MARGIN
    assert not turn.feasible
    assert turn.psi_rad[-1] == pytest.approx(-math.pi, abs=1e-9)  # still reaches the FA
    # The compromise really is the cost minimum: the path that meets the time exactly (found
    # by root-finding the total time, monotonic in tau_f per docs/model/idvd.md#fig-5-case) costs
    # more.
    settings = IdvdSettings()
    bx, by = boundary_conditions(STRONG["x0"], 2 * R, 0.0, 0.0, STRONG["W"], VH, STRONG["xf"])

    def time_error(tau: float) -> float:
        return reference_cost(bx, by, 0.0, STRONG["W"], VH, tau, TTURN, settings)[1] - TTURN

    tau_exact = brentq(time_error, 0.5 * TTURN, turn.tau_f_s)
    cost_exact = reference_cost(bx, by, 0.0, STRONG["W"], VH, tau_exact, TTURN, settings)[0]
    assert cost_exact > turn.cost
    # Lift the limit and the same solver meets the time: the penalty is what binds.
    relaxed = solve(STRONG, settings=IdvdSettings(psidot_max_radps=math.radians(40.0)))
    assert abs(relaxed.time_error_s) <= 0.05
    assert relaxed.feasible


def test_fig4_fig6_initial_errors_still_reach_the_fa_point() -> None:
    # Paper, Fig. 4 and 6: TIP errors of 6 m per axis, 10 deg of heading and 0.5 m/s of
    # wind (1 sigma) at the start of the turn; with the optimal turn "the systems still
    # arrive at the FA in the predetermined time, Tturn". The FA point stays the nominal one
    # (25.65, 0); the planner and the kinematics use the perturbed wind.
    rng = np.random.default_rng(20110346)
    base = IdvdSettings()
    relaxed = IdvdSettings(psidot_max_radps=math.radians(45.0))
    n_met = 0
    for _ in range(24):
        dx, dy = rng.normal(0.0, 6.0, size=2)
        psi0 = rng.normal(0.0, math.radians(10.0))
        W = FIG5["W"] + rng.normal(0.0, 0.5)
        case = {"W": W, "x0": FIG5["x0"] + dx, "xf": FIG5["xf"]}
        y0 = 2 * R + dy
        for settings in (base, relaxed):
            turn = solve(case, y0=y0, psi0=psi0, settings=settings)
            # Ends at the FA point flying upwind (boundary conditions; round-off).
            assert turn.x_m[-1] == pytest.approx(FIG5["xf"], abs=1e-9)
            assert turn.y_m[-1] == pytest.approx(0.0, abs=1e-9)
            assert turn.psi_rad[-1] == pytest.approx(-math.pi, abs=1e-9)
            # Flying the heading command open loop through eq. (11) lands near the FA point
            # at the planned time. Eq. (27) prices each segment with the heading at its
            # start, a first-order scheme whose error halves as N doubles (2.4 m nominal at
            # N = 25, 4.3 m worst over 200 perturbed prototype cases); 6 m is R / 6, and is
            # what the paper's updates during the turn remove.
            end = fly_heading_command(turn, case["x0"], y0, W, VH)
            assert np.hypot(*(end - [FIG5["xf"], 0.0])) < 6.0
            met = abs(turn.time_error_s) <= base.time_tol_s
            if settings is relaxed:
                # With yaw rate available, every perturbed case meets Tturn (0.05 s).
                assert met and turn.feasible
            else:
                n_met += met
                # At 20 deg/s the nominal turn already peaks at the limit, so a perturbation
                # that tightens the turn cannot meet Tturn within it: a missed time must be
                # explained by the yaw-rate limit binding, and be flagged.
                if not met:
                    assert turn.peak_psidot_radps > base.psidot_max_radps
                    assert not turn.feasible
                else:
                    assert turn.feasible == (
                        turn.peak_psidot_radps <= base.psidot_max_radps + base.psidot_margin_radps
                    )
    # Perturbations that loosen the turn meet Tturn even at 20 deg/s.
    assert n_met >= 3


def test_mid_turn_update_with_a_turning_start() -> None:
    # docs/model/idvd.md#search-interval: a mid-turn update (13.7 s left) that a wide bracket
    # got wrong (98 s). From a point on the constant-rate turn, turning at -Vh/R, the plan
    # meets the remaining time (0.05 s) and its first planned rate continues the current
    # one (the acceleration boundary condition of eq. 16): within 10 % of Vh/R.
    case, kw = MID_CASE, MID_KW
    turn = solve(case, **kw)
    assert turn.required_time_s == pytest.approx(TTURN - T_IN)
    assert abs(turn.time_error_s) <= 0.05
    assert turn.feasible
    assert turn.psidot_radps[0] == -RATE
    assert turn.psidot_radps[1] == pytest.approx(-RATE, rel=0.10)
    # The reason for the bracket (IdvdSettings): searched over [0.01, 2] times the eq. (24)
    # guess, Brent's method stops in a wrong valley, a path far longer than required that
    # breaks the yaw-rate limit (docs/model/idvd.md#search-interval: 98 s for 13.7 s; the valley
    # found depends on
    # the details, so only "far off" is asserted: more than twice the required time).
    guess = tau_f_initial_guess(case["x0"], kw["y0"], case["xf"], 0.0)
    wide = IdvdSettings(
        bracket_lo=0.01 * guess / turn.required_time_s,
        bracket_hi=2.0 * guess / turn.required_time_s,
    )
    lost = solve(case, **kw, settings=wide)
    assert lost.total_time_s > 2.0 * turn.required_time_s
    assert not lost.feasible


# ------------------------------------------------------------------------------------------
# Result object, settings and the small functions
# ------------------------------------------------------------------------------------------


def test_heading_command_interpolates_and_clamps() -> None:
    turn = solve(FIG5)
    np.testing.assert_allclose(turn.heading_command_rad(turn.time_s), turn.psi_rad)
    mid = 0.5 * (turn.time_s[3] + turn.time_s[4])
    assert turn.heading_command_rad(mid) == pytest.approx(0.5 * (turn.psi_rad[3] + turn.psi_rad[4]))
    assert turn.heading_command_rad(-1.0) == turn.psi_rad[0]
    assert turn.heading_command_rad(turn.total_time_s + 5.0) == pytest.approx(-math.pi)
    assert isinstance(turn.heading_command_rad(1.0), float)
    assert np.shape(turn.heading_command_rad(np.zeros((2, 3)))) == (2, 3)


def test_final_turn_is_immutable() -> None:
    turn = solve(FIG5)
    with pytest.raises(ValueError, match="read-only"):
        turn.psi_rad[0] = 1.0
    with pytest.raises(AttributeError):
        turn.tau_f_s = 1.0  # type: ignore[misc]
    assert turn.time_s[0] == 0.0
    assert turn.total_time_s == turn.time_s[-1]


def test_settings_defaults_are_the_papers() -> None:
    # Section 6 of the paper: N = 25, psidot_max = 20 deg/s, k_psi = 400;
    # docs/model/idvd.md#evaluation-and-cost
    # search interval [0.5, 1.5] x required time.
    s = IdvdSettings()
    assert (s.n_nodes, s.k_psi, s.bracket_lo, s.bracket_hi) == (25, 400.0, 0.5, 1.5)
    assert s.psidot_max_radps == pytest.approx(math.radians(20.0))
    with pytest.raises(TypeError):
        IdvdSettings(25)  # type: ignore[call-arg]  # keyword-only


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"n_nodes": 2}, r"n_nodes.*\[-\]"),
        ({"n_nodes": 25.0}, r"n_nodes"),
        ({"psidot_max_radps": 0.0}, r"psidot_max_radps.*rad/s"),
        ({"k_psi": -1.0}, r"k_psi.*s\^4/rad\^2"),
        ({"bracket_lo": 1.5, "bracket_hi": 0.5}, r"bracket_lo < bracket_hi"),
        ({"bracket_lo": 0.0}, r"bracket_lo"),
        ({"xtol_s": math.nan}, r"xtol_s.*\[s\]"),
        ({"max_iterations": 0}, r"max_iterations"),
        ({"psidot_margin_radps": -0.1}, r"psidot_margin_radps.*rad/s"),
        ({"time_tol_s": 0.0}, r"time_tol_s.*\[s\]"),
    ],
)
def test_settings_validation_names_field_and_unit(kw: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        IdvdSettings(**kw)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        ({"required": 0.0}, "required_time_s"),
        ({"psi0": math.nan}, "psi0_rad"),
        ({"psidot0": math.inf}, "psidot0_radps"),
    ],
)
def test_solver_rejects_bad_inputs(kw: dict[str, Any], field: str) -> None:
    with pytest.raises(ValueError, match=field):
        solve(FIG5, **kw)


def test_turn_entry_lead_eq33() -> None:
    # docs/model/idvd.md#turn-entry-lead reading of eq. (33): Kturn Vh / R, the yaw swept by the
    # nominal turn in
    # one second: 0.18 rad = 10.4 deg for Kturn = 1, R = 37.5 m (rounded; 0.005 rad).
    assert turn_entry_lead_rad(VH, R, 1.0) == pytest.approx(0.18, abs=0.005)
    assert math.degrees(turn_entry_lead_rad(VH, R, 1.0)) == pytest.approx(10.4, abs=0.05)
    assert turn_entry_lead_rad(VH, R, 2.0) == pytest.approx(2.0 * RATE, rel=1e-12)
    assert turn_entry_lead_rad(VH, R, 0.0) == 0.0
    with pytest.raises(ValueError, match="K_turn"):
        turn_entry_lead_rad(VH, R, -1.0)


def test_fa_point_eq34_keeps_the_wind() -> None:
    # docs/model/idvd.md#fa-point reading of eq. (34): xf = (Vh + W) Tapp_des eta_final. With eta =
    # 1 it is
    # the FA start of the Fig. 3 table (25.65 m, -6.60 m); eta = 0.95 (section 6) shortens
    # the FA on either side of the target. Exact arithmetic up to round-off.
    assert fa_point_x_m(VH, -3.4, TAPP_DES, 1.0) == pytest.approx(25.65, abs=1e-9)
    assert fa_point_x_m(VH, -7.7, TAPP_DES, 1.0) == pytest.approx(-6.60, abs=1e-9)
    assert fa_point_x_m(VH, -3.4, TAPP_DES, 0.95) == pytest.approx(0.95 * 25.65, abs=1e-9)
    assert fa_point_x_m(VH, -7.7, TAPP_DES, 0.95) == pytest.approx(-0.95 * 6.60, abs=1e-9)
    with pytest.raises(ValueError, match="eta_final"):
        fa_point_x_m(VH, -3.4, TAPP_DES, 0.0)


def test_remaining_time_eq10_equals_tturn_at_the_tip() -> None:
    # docs/model/idvd.md#boundary-value-problem: at the TIP tf equals Tturn. For the Fig. 3 case the
    # parafoil leaves
    # energy management at zstart, descends while homing to Dswitch, and at the TIP eq. (10)
    # with Tapp_final = Tapp_des must give Tturn; round-off only.
    W = -3.4
    z_exit = an.zstart_m(VH, VV, W, R, 150.0, TAPP_DES)
    d = an.dswitch_m(VH, VV, W, R, 150.0, z_exit)
    z_tip = z_exit + VV * (150.0 + d) / (VH - W)
    assert remaining_turn_time_s(z_tip, VV, TAPP_DES) == pytest.approx(TTURN, abs=1e-9)


def test_ground_speed_eq14_is_the_norm_of_eq11() -> None:
    rng = np.random.default_rng(14)
    for _ in range(50):
        W = rng.uniform(-10.0, 5.0)
        psi = rng.uniform(-math.pi, math.pi)
        xdot, ydot, _ = an.ground_velocity_target_mps(VH, VV, W, psi)
        assert ground_speed_mps(VH, W, psi) == pytest.approx(math.hypot(xdot, ydot), rel=1e-12)


def test_bounded_minimum_is_scipys_bounded_search_to_the_last_bit() -> None:
    """The IDVD's own golden-section/parabolic search (Forsythe, Malcolm & Moler's fmin)
    returns exactly what scipy.optimize.minimize_scalar(method="bounded"), which the IDVD
    used before, returns: the same minimiser, value, status and number of evaluations, on
    the IDVD's cost over random final-turn problems and on functions that hit the evaluation
    budget, a flat stretch, a boundary minimum and NaN. Exact equality: the committed
    campaign's tables are compared bit for bit."""
    from scipy.optimize import minimize_scalar

    from dropsim.gnc.idvd import _Problem
    from dropsim.gnc.idvd_search import bounded_minimum

    def check(f: Any, lo: float, hi: float, xatol: float, budget: int) -> None:
        ours = bounded_minimum(f, lo, hi, xatol=xatol, max_evaluations=budget)
        ref = minimize_scalar(
            f, bounds=(lo, hi), method="bounded", options={"xatol": xatol, "maxiter": budget}
        )
        same_x = ours.x == float(ref.x) or (math.isnan(ours.x) and math.isnan(float(ref.x)))
        same_f = ours.fun == float(ref.fun) or (math.isnan(ours.fun) and np.isnan(ref.fun))
        assert same_x and same_f, (ours, ref)
        assert (ours.status, ours.n_evaluations) == (ref.status, ref.nfev)

    rng = np.random.default_rng(20110336)
    settings = IdvdSettings()
    for _ in range(60):
        vh, w = rng.uniform(5.0, 8.0), rng.uniform(-9.0, 0.0)
        psi0, rate0 = rng.uniform(-0.5, 0.5), rng.uniform(-0.3, 0.3)
        c0, s0 = math.cos(psi0), math.sin(psi0)
        problem = _Problem(
            bc_x=(rng.uniform(-20, 60), -w + vh * c0, -rate0 * vh * s0, -30.0, -w - vh, 0.0),
            bc_y=(rng.uniform(40, 90), vh * s0, rate0 * vh * c0, 0.0, 0.0, 0.0),
            psi0=psi0,
            W=w,
            Vh=vh,
            required_time=rng.uniform(8.0, 25.0),
            settings=settings,
        )
        t_req = problem.required_time
        check(problem.cost, settings.bracket_lo * t_req, settings.bracket_hi * t_req, 1e-3, 60)
    check(lambda x: math.cos(3.0 * x) + 0.1 * x, -4.0, 6.0, 1e-9, 8)  # the budget runs out
    check(lambda x: max(0.0, abs(x - 1.0) - 0.5), -3.0, 5.0, 1e-5, 500)  # flat bottom
    check(lambda x: x, 2.0, 3.0, 1e-5, 500)  # minimum at the lower end
    check(lambda x: (x - 0.3) ** 2 if x < 0.9 else math.nan, 0.0, 2.0, 1e-5, 500)
    check(lambda x: math.nan, 0.0, 1.0, 1e-5, 500)
    check(lambda x: (x - 0.5) ** 2, 0.5, 0.5, 1e-5, 500)  # a point


def test_the_compiled_search_is_the_python_search_to_the_last_bit() -> None:
    """The solver calls _Problem.minimize: the search and the cost compiled together
    (numba, no fast-math). Over random final-turn problems, including winds beyond the
    airspeed, brackets that run out of budget and tight tolerances, it returns what
    bounded_minimum returns on the Python _Problem.cost (itself scipy's search to the last
    bit, above), and its cost equals the Python cost at random candidates."""
    from dropsim.gnc.idvd import _Problem
    from dropsim.gnc.idvd_search import _cost_kernel, bounded_minimum

    rng = np.random.default_rng(7)
    settings = IdvdSettings()
    for trial in range(300):
        vh, w = rng.uniform(5.0, 8.0), rng.uniform(-12.0, 3.0)
        psi0, rate0 = rng.uniform(-math.pi, math.pi), rng.normal(0.0, 0.2)
        c0, s0 = math.cos(psi0), math.sin(psi0)
        problem = _Problem(
            bc_x=(rng.uniform(-200, 0), -w + vh * c0, -rate0 * vh * s0, -30.0, -w - vh, 0.0),
            bc_y=(rng.uniform(0, 100), vh * s0, rate0 * vh * c0, 0.0, 0.0, 0.0),
            psi0=psi0,
            W=w,
            Vh=vh,
            required_time=rng.uniform(5.0, 40.0),
            settings=settings,
        )
        p = problem
        for tau in rng.uniform(0.1, 3.0, 4) * p.required_time:
            compiled = _cost_kernel(p.c0, p.c1, p.c2, p.m, tau, p.psi0, p.gs_a, p.gs_b,
                                    p.w_scaled, p.required_time, p.k_psi, p.psidot_max)  # fmt: skip
            assert compiled == p.cost(tau)
        lo, hi = settings.bracket_lo * p.required_time, settings.bracket_hi * p.required_time
        xatol, budget = (1e-3, 60) if trial % 3 else (1e-9, 7)
        want = bounded_minimum(p.cost, lo, hi, xatol=xatol, max_evaluations=budget)
        assert tuple(p.minimize(lo, hi, xatol, budget)) == tuple(want)
    with pytest.raises(ValueError, match="bounds"):
        problem.minimize(2.0, 1.0, 1e-3, 10)
