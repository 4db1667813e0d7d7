"""Tests of the constant-rate terminal guidance, eq. (1)-(9) of Slegers & Yakimenko (2011).

Reference values come from the paper (section 3, the text describing Fig. 3) and from the
closed-form check table of docs/model/guidance.md#closed-form-check; each assertion states its
source and the
reason for its tolerance.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from dropsim.gnc import analytic as an

# Fig. 3 system (paper, section 3): Vh, Vv, R, Tapp_des, L.
VH = 6.82  # [m/s]
VV = 3.05  # [m/s]
R = 37.5  # [m]
TAPP_DES = 7.5  # [s]
L = 150.0  # [m]


def eq5_residual(Dswitch: float, W: float, Tturn: float, Tapp: float, Vh: float) -> float:
    """Along-track balance, eq. (5), written out independently of the module [m]."""
    return Dswitch - W * Tturn - (Vh + W) * Tapp


def eq6_residual(
    z: float, Dswitch: float, W: float, Tturn: float, Tapp: float, Vh: float, Vv: float, L: float
) -> float:
    """Altitude balance, eq. (6), written out independently of the module [m]."""
    return z + Vv * (L + Dswitch) / (Vh - W) + Vv * Tturn + Vv * Tapp


# docs/model/guidance.md#closed-form-check table (closed form, rounded to 0.01 m) and the paper's
# text
# for Fig. 3 ("starts at an altitude of 110 m ... Dswitch of -33.3 m ... FA beginning 25.7 m
# downwind"; "78 m ... -137 m ... 6.0 m upwind"). Each paper value comes with half a unit of
# its last quoted digit (it is rounded), and each case with its relative tolerance.
FIG3 = [
    pytest.param(
        -3.4,
        (-110.45, -33.08, 25.65),
        ((-110.0, 0.5), (-33.3, 0.05), (25.7, 0.05)),
        0.03,
        id="W=-3.4",
    ),
    pytest.param(
        -7.7,
        (-77.74, -139.61, -6.60),
        ((-78.0, 0.5), (-137.0, 0.5), (-6.0, 0.05)),
        0.10,
        id="W=-7.7",
    ),
]


@pytest.mark.parametrize(("W", "table", "paper", "rel"), FIG3)
def test_fig3_closed_form_matches_equations_table_and_paper(
    W: float,
    table: tuple[float, float, float],
    paper: tuple[tuple[float, float], ...],
    rel: float,
) -> None:
    z = an.zstart_m(VH, VV, W, R, L, TAPP_DES)
    d = an.dswitch_m(VH, VV, W, R, L, z)
    Tapp = an.approach_time_s(VH, VV, W, R, L, z)
    xfa = an.fa_start_x_m(VH, W, Tapp)
    ours = (z, d, xfa)

    # docs/model/guidance.md#closed-form-check table, rounded to 0.01 m: agreement to 0.01 m
    # (rounding plus float noise).
    assert ours == pytest.approx(table, abs=0.01)

    # Paper's text for Fig. 3: its numbers come from its simulation, not the closed form, so
    # they differ by a few per cent (docs/model/guidance.md#closed-form-check): within 3 % in the
    # 50 % wind and 10 % in
    # the 110 % wind, plus the rounding of the quoted value.
    for value, (quoted, half_unit) in zip(ours, paper, strict=True):
        assert abs(value - quoted) <= rel * abs(quoted) + half_unit, (value, quoted)

    # Sign conventions of Fig. 3: the TIP is upwind of the target in both winds; the FA
    # starts downwind in the 50 % wind and upwind (landing backwards) in the 110 % wind.
    assert d < 0.0
    assert (xfa > 0.0) == (abs(W) < VH)


@pytest.mark.parametrize("W", [-3.4, -7.7])
def test_eq7_eq8_at_zstart_satisfy_eq5_eq6(W: float) -> None:
    # Eq. (9) is eq. (8) solved for z, so at z = zstart eq. (8) must return Tapp_des exactly,
    # and eq. (7)-(8) must solve eq. (5)-(6). Tolerances are float round-off on ~100 m terms.
    z = an.zstart_m(VH, VV, W, R, L, TAPP_DES)
    Tturn = an.final_turn_time_s(VH, R)
    d = an.dswitch_m(VH, VV, W, R, L, z)
    Tapp = an.approach_time_s(VH, VV, W, R, L, z)
    assert Tapp == pytest.approx(TAPP_DES, abs=1e-12)
    assert eq5_residual(d, W, Tturn, Tapp, VH) == pytest.approx(0.0, abs=1e-10)
    assert eq6_residual(z, d, W, Tturn, Tapp, VH, VV, L) == pytest.approx(0.0, abs=1e-10)


def test_eq7_eq8_satisfy_eq5_eq6_over_a_random_sweep() -> None:
    # Random states, including |W| > Vh (flying backwards on the FA); the residual of eq. (5)
    # and (6) must vanish to round-off relative to the size of the terms (1e-9 of 1 km).
    rng = np.random.default_rng(20110336)
    for _ in range(500):
        Vh = rng.uniform(3.0, 15.0)
        Vv = rng.uniform(1.0, 6.0)
        W = rng.uniform(-2.0 * Vh, 0.9 * Vh)
        Rr = rng.uniform(10.0, 100.0)
        Ll = rng.uniform(-100.0, 800.0)
        z = rng.uniform(-1500.0, -5.0)
        Tturn = an.final_turn_time_s(Vh, Rr)
        d = an.dswitch_m(Vh, Vv, W, Rr, Ll, z)
        Tapp = an.approach_time_s(Vh, Vv, W, Rr, Ll, z)
        scale = 1.0 + abs(z) + abs(d) + Ll
        assert abs(eq5_residual(d, W, Tturn, Tapp, Vh)) <= 1e-12 * scale
        assert abs(eq6_residual(z, d, W, Tturn, Tapp, Vh, Vv, Ll)) <= 1e-12 * scale
        # Eq. (9) inverts eq. (8) wherever the FA time is non-negative.
        if Tapp >= 0.0:
            assert an.zstart_m(Vh, Vv, W, Rr, Ll, Tapp) == pytest.approx(z, rel=1e-12, abs=1e-9)


def test_constant_rate_turn_geometry_eq3_eq4() -> None:
    # Eq. (3)-(4): Tturn = pi R / Vh and psidot = -Vh / R (left turn). Integrating eq. (2)
    # with psi(t) = psidot t over Tturn must end at psi = -pi, displaced -2R along y (the TIP
    # sits at y = 2R, the FA flies along y = 0) and -W Tturn along x (pure drift: the
    # cos(psi) term integrates to zero over the half turn). quad is exact to ~1e-10 here.
    W = -3.4
    Tturn = an.final_turn_time_s(VH, R)
    rate = an.final_turn_rate_radps(VH, R)
    # docs/model/idvd.md#fig-5-case: "required time Tturn = 17.27 s"
    assert Tturn == pytest.approx(17.27, abs=0.005)
    assert rate == pytest.approx(-math.radians(10.42), abs=math.radians(0.005))
    assert rate * Tturn == pytest.approx(-math.pi, abs=1e-12)
    dx = quad(lambda t: an.ground_velocity_target_mps(VH, VV, W, rate * t)[0], 0.0, Tturn)[0]
    dy = quad(lambda t: an.ground_velocity_target_mps(VH, VV, W, rate * t)[1], 0.0, Tturn)[0]
    assert dy == pytest.approx(-2.0 * R, abs=1e-8)
    assert dx == pytest.approx(-W * Tturn, abs=1e-8)


def test_ground_velocity_eq2_upwind_backwards_flight() -> None:
    # Eq. (2) at psi = -pi (upwind, the FA heading): xdot = -W - Vh. In the 110 % wind of
    # Fig. 3 the ground velocity points downwind (+x): the parafoil flies backwards.
    xdot, ydot, zdot = an.ground_velocity_target_mps(VH, VV, -7.7, -math.pi)
    assert xdot == pytest.approx(7.7 - 6.82, abs=1e-12)
    assert ydot == pytest.approx(0.0, abs=1e-12)
    assert zdot == VV


def test_touchdown_time_eq1_equals_homing_turn_and_approach() -> None:
    # Eq. (1) gives t2 = tstart - zstart / Vv. For the Fig. 3 case leaving energy management at
    # zstart from L upwind, that must equal homing + Tturn + Tapp_des (eq. 6); round-off only.
    W = -3.4
    z = an.zstart_m(VH, VV, W, R, L, TAPP_DES)
    plan = an.terminal_plan(Vh_mps=VH, Vv_mps=VV, W_mps=W, R_m=R, L_m=L, z_m=z)
    homing = (L + plan.dswitch_m) / (VH - W)
    t2 = an.touchdown_time_s(100.0, z, VV)
    assert t2 == pytest.approx(100.0 + homing + plan.turn_time_s + TAPP_DES, abs=1e-9)
    assert plan.time_to_touchdown_s == pytest.approx(t2 - 100.0, abs=1e-9)


def test_terminal_plan_bundles_the_functions() -> None:
    W = -7.7
    z = -90.0
    plan = an.terminal_plan(Vh_mps=VH, Vv_mps=VV, W_mps=W, R_m=R, L_m=L, z_m=z)
    assert plan.dswitch_m == an.dswitch_m(VH, VV, W, R, L, z)
    assert plan.approach_time_s == an.approach_time_s(VH, VV, W, R, L, z)
    assert plan.turn_time_s == an.final_turn_time_s(VH, R)
    assert plan.turn_rate_radps == an.final_turn_rate_radps(VH, R)
    assert plan.tip_y_m == 2.0 * R
    # Eq. (5): the FA starts where the turn's drift -W Tturn takes the TIP.
    assert plan.fa_start_x_m == pytest.approx(plan.dswitch_m - W * plan.turn_time_s, abs=1e-9)
    with pytest.raises(TypeError):
        an.terminal_plan(VH, VV, W, R, L, z)  # type: ignore[call-arg]  # keyword-only


def test_altitude_trend_stated_after_eq8() -> None:
    # Paper after eq. (8): the higher the altitude, the larger Tapp (and Dswitch). Tapp grows
    # with -z at (Vh - W) / (2 Vh Vv) > 0 always; Dswitch grows with altitude at
    # (Vh^2 - W^2) / (2 Vh Vv): downwind when |W| < Vh, further upwind when |W| > Vh
    # (a longer backward FA needs a TIP further upwind).
    for W in (-3.4, -7.7):
        z_lo, z_hi = -80.0, -180.0
        dT = an.approach_time_s(VH, VV, W, R, L, z_hi) - an.approach_time_s(VH, VV, W, R, L, z_lo)
        dD = an.dswitch_m(VH, VV, W, R, L, z_hi) - an.dswitch_m(VH, VV, W, R, L, z_lo)
        assert dT == pytest.approx((VH - W) / (2 * VH * VV) * 100.0, rel=1e-12)
        assert dD == pytest.approx((VH**2 - W**2) / (2 * VH * VV) * 100.0, rel=1e-12)
        assert dT > 0.0
        assert (dD > 0.0) == (abs(W) < VH)


@pytest.mark.parametrize("W", [6.82, 8.0])
def test_no_penetration_on_the_homing_leg_is_an_error(W: float) -> None:
    # Eq. (6)-(9) divide by Vh - W, the ground speed flying downwind towards the TIP.
    for fn in (an.dswitch_m, an.approach_time_s):
        with pytest.raises(ValueError, match=r"Vh_mps - W_mps"):
            fn(VH, VV, W, R, L, -100.0)
    with pytest.raises(ValueError, match=r"Vh_mps - W_mps"):
        an.zstart_m(VH, VV, W, R, L, TAPP_DES)
    with pytest.raises(ValueError, match=r"Vh_mps - W_mps"):
        an.terminal_plan(Vh_mps=VH, Vv_mps=VV, W_mps=W, R_m=R, L_m=L, z_m=-100.0)


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: an.final_turn_time_s(0.0, R), "Vh_mps"),
        (lambda: an.final_turn_rate_radps(VH, -1.0), "R_m"),
        (lambda: an.dswitch_m(VH, 0.0, -3.4, R, L, -100.0), "Vv_mps"),
        (lambda: an.approach_time_s(VH, VV, -3.4, R, math.nan, -100.0), "L_m"),
        (lambda: an.zstart_m(VH, VV, -3.4, R, L, -1.0), "Tapp_des_s"),
        (lambda: an.fa_start_x_m(VH, math.inf, 7.5), "W_mps"),
        (lambda: an.touchdown_time_s(0.0, -100.0, -3.0), "Vv_mps"),
    ],
)
def test_invalid_arguments_name_the_field(call: object, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        call()  # type: ignore[operator]
