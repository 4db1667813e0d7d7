"""The optional model terms of ParafoilParams (docs/reference/vehicle.md): off by default
(the paper's plant bit for bit, also pinned by tests/acceptance/test_acceptance.py), a
hand-computed case for each, and the compiled kernel equal to the numpy reference with every term
on."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dropsim.truth import dynamics
from dropsim.truth import trim as trim_analysis
from dropsim.truth.dynamics import IX_P, IX_PHI, IX_U, IX_W, Plant
from dropsim.truth.parafoil import ParafoilParams

PAPER = ParafoilParams()
#: Every optional term on, with values of the size a published model uses.
ALL_ON = dataclasses.replace(
    PAPER,
    aero_x_m=0.1,
    aero_z_m=-1.0,
    aero_axes="canopy",
    payload_drag_area_m2=0.05,
    payload_CD0=0.4,
    payload_CDa2=0.3,
    payload_x_m=0.02,
    payload_z_m=0.2,
    munk_moment=True,
    Clphi=-0.05,
    CLds=0.21,
    CDds=0.3,
    Cmds=-0.02,
    brake_unit="rad",
    brake_max_rad=0.6,
    brake_sign="left_minus_right",
    exact_wind_apparent_mass=True,
    Cm0=0.35 - 0.72 * math.radians(12.0),  # canopy-axis alpha is 12 deg lower
)


def _state(rng: np.random.Generator) -> np.ndarray:
    x = trim_analysis.trim(PAPER).state.copy()
    x[3:6] += rng.normal(0.0, 0.2, 3)
    x[6:9] += rng.normal(0.0, 1.0, 3)
    x[9:12] = rng.normal(0.0, 0.5, 3)
    return x


def _gen_force(params: ParafoilParams, x: np.ndarray, da: float = 0.0, ds: float = 0.0):
    """The generalised force [F; M] the rhs solved for: M6 times the accelerations, minus the
    terms that do not depend on the aerodynamics (removed by differencing two models)."""
    d = dynamics.rhs_reference(x, da, np.zeros(3), params, ds)
    return params.mass_matrix() @ d[6:12]


def test_kernel_equals_reference_with_every_term_on() -> None:
    """The compiled kernel and the numpy reference agree to 1e-12 with all terms on."""
    plant = Plant(ALL_ON)
    rng = np.random.default_rng(12)
    for _ in range(20):
        x = _state(rng)
        da, ds = rng.uniform(-1, 1), rng.uniform(0, 1)
        wind = np.array([rng.normal(0, 3), rng.normal(0, 3), 0.0])
        np.testing.assert_allclose(
            plant.rhs(x, da, wind, ds),
            dynamics.rhs_reference(x, da, wind, ALL_ON, ds),
            rtol=0,
            atol=1e-12,
        )


def test_each_term_off_is_the_paper_plant_exactly() -> None:
    """Each term at its off value gives the paper's derivative bit for bit."""
    rng = np.random.default_rng(1)
    x = _state(rng)
    wind = np.array([2.0, -1.0, 0.0])
    off = dataclasses.replace(
        PAPER, aero_x_m=0.0, payload_drag_area_m2=0.0, CLds=0.0, brake_unit="fraction"
    )
    expected = Plant(PAPER).rhs(x, 0.4, wind)
    assert np.array_equal(Plant(off).rhs(x, 0.4, wind, 0.7), expected)
    assert np.array_equal(dynamics.pack_params(off), dynamics.pack_params(PAPER))


def _straight(u: float, w: float = 0.0) -> np.ndarray:
    x = np.zeros(12)
    x[IX_U], x[IX_W] = u, w
    return x


def test_moment_of_an_offset_aerodynamic_force() -> None:
    """Aerodynamic reference point 1 m above the mass centre, alpha = 0, no rotation: the
    force (-qS CD0, 0, -qS CL0) at r = (0, 0, -1) adds r x F = (0, qS CD0, 0)."""
    p = dataclasses.replace(PAPER, aero_z_m=-1.0)
    x = _straight(8.0)
    qs = 0.5 * PAPER.air_density_kgpm3 * 64.0 * PAPER.canopy_area_m2
    delta = _gen_force(p, x) - _gen_force(PAPER, x)
    np.testing.assert_allclose(delta, [0, 0, 0, 0, qs * PAPER.CD0, 0], atol=1e-12)


def test_payload_drag_and_its_moment() -> None:
    """S = 1 m^2, CD = 0.5 at (0, 0, 2) m, u = 10 m/s: D = 1/2 1.225 x 0.5 x 100 = 30.625 N
    aft, moment r x F = (0, 2 x -30.625, 0)."""
    p = dataclasses.replace(PAPER, payload_drag_area_m2=1.0, payload_CD0=0.5, payload_z_m=2.0)
    x = _straight(10.0)
    delta = _gen_force(p, x) - _gen_force(PAPER, x)
    np.testing.assert_allclose(delta, [-30.625, 0, 0, 0, -61.25, 0], atol=1e-12)


def test_munk_moment() -> None:
    """Incidence 0, I_AM = diag(A, B, C), v_M = (u, 0, w): -v x (I v) = (0, (C - A) u w, 0)."""
    base = dataclasses.replace(PAPER, incidence_rad=0.0)
    p = dataclasses.replace(base, munk_moment=True)
    x = _straight(6.0, 3.0)
    delta = _gen_force(p, x) - _gen_force(base, x)
    expected = (PAPER.am_C_kg - PAPER.am_A_kg) * 6.0 * 3.0
    np.testing.assert_allclose(delta, [0, 0, 0, 0, expected, 0], atol=1e-12)


def test_symmetric_brake_coefficients() -> None:
    """alpha = 0: delta_s adds -qS CDds ds along x, -qS CLds ds along z, qS c Cmds ds."""
    p = dataclasses.replace(PAPER, CLds=0.2, CDds=0.3, Cmds=-0.1)
    x = _straight(8.0)
    qs = 0.5 * PAPER.air_density_kgpm3 * 64.0 * PAPER.canopy_area_m2
    delta = _gen_force(p, x, ds=0.5) - _gen_force(PAPER, x, ds=0.5)
    expected = [-qs * 0.15, 0, -qs * 0.1, 0, qs * PAPER.chord_m * -0.05, 0]
    np.testing.assert_allclose(delta, expected, atol=1e-12)


def test_roll_moment_of_bank() -> None:
    """Clphi: a roll moment qS b Clphi phi."""
    p = dataclasses.replace(PAPER, Clphi=-0.05)
    x = _straight(8.0)
    x[IX_PHI] = 0.2
    qs = 0.5 * PAPER.air_density_kgpm3 * 64.0 * PAPER.canopy_area_m2
    delta = _gen_force(p, x) - _gen_force(PAPER, x)
    np.testing.assert_allclose(delta, [0, 0, 0, qs * PAPER.span_m * -0.01, 0, 0], atol=1e-12)


def test_brake_units_and_sign() -> None:
    """A derivative per metre times brake_max_m equals the same per fraction; a
    left-minus-right derivative is the right-minus-left one with its sign changed."""
    x = _straight(8.0)
    x[IX_P] = 0.1
    per_m = dataclasses.replace(PAPER, Clda=PAPER.Clda / 0.13, Cnda=PAPER.Cnda / 0.13,
                                brake_unit="m")  # fmt: skip
    np.testing.assert_allclose(_gen_force(per_m, x, 0.6), _gen_force(PAPER, x, 0.6), atol=1e-12)
    flipped = dataclasses.replace(PAPER, Clda=-PAPER.Clda, Cnda=-PAPER.Cnda,
                                  brake_sign="left_minus_right")  # fmt: skip
    np.testing.assert_array_equal(_gen_force(flipped, x, 0.6), _gen_force(PAPER, x, 0.6))
    with pytest.raises(ValueError, match="brake_max_rad"):
        dataclasses.replace(PAPER, brake_unit="rad")


def test_canopy_axis_coefficients() -> None:
    """Canopy axes pitched by the incidence G: alpha_canopy = alpha_body + G, and lift and
    drag stay along the wind, so with CDa2 = 0, no sideslip and no rotation the canopy-axis
    model equals the body-axis one with CL0 + CLa G and Cm0 + Cma G."""
    g = PAPER.incidence_rad
    base = dataclasses.replace(PAPER, CDa2=0.0)
    canopy = dataclasses.replace(base, aero_axes="canopy")
    shifted = dataclasses.replace(base, CL0=base.CL0 + base.CLa * g, Cm0=base.Cm0 + base.Cma * g)
    x = _straight(6.6, 3.5)
    np.testing.assert_allclose(_gen_force(canopy, x), _gen_force(shifted, x), atol=1e-12)


def test_impossible_coefficients_rejected() -> None:
    """CD0 < 0, a zero canopy, a non-positive-definite inertia: ValueError naming the key."""
    for kwargs, key in (
        ({"CD0": -0.2}, "CD0"),
        ({"canopy_area_m2": 0.0}, "canopy_area_m2"),
        ({"Ixz_kgm2": 1.0}, "Ixz_kgm2"),
        ({"payload_CD0": -1.0}, "payload_CD0"),
        ({"aero_axes": "wind"}, "aero_axes"),
    ):
        with pytest.raises(ValueError, match=key):
            dataclasses.replace(PAPER, **kwargs)


def test_trim_refuses_what_no_parafoil_does() -> None:
    """Non-converging or implausible trims and diverging turns are TrimErrors (one line)."""
    with pytest.raises(trim_analysis.TrimError, match="outside the plausible"):
        trim_analysis.trim(dataclasses.replace(PAPER, mass_kg=15550.0))
    with pytest.raises(trim_analysis.TrimError, match="diverges"):
        trim_analysis.steady_turn(dataclasses.replace(PAPER, mass_kg=200.0), 1.0)
    with pytest.raises(trim_analysis.TrimError, match="climbs"):
        trim_analysis.trim(dataclasses.replace(PAPER, CD0=0.0, CDa2=0.0))


@pytest.mark.parametrize("target_mps", [3.01, 7.5, 30.0, 80.0, 149.9])
def test_trim_converges_over_the_plausible_range(target_mps: float) -> None:
    """The wing-loading guess converges for glides from 3 to 150 m/s: the paper's polars
    with the mass scaled to put the trim airspeed at the target (V ~ sqrt(m))."""
    m = PAPER.mass_kg * (target_mps / trim_analysis.trim(PAPER).airspeed_mps) ** 2
    t = trim_analysis.trim(dataclasses.replace(PAPER, mass_kg=m))
    assert t.airspeed_mps == pytest.approx(target_mps, rel=1e-9)
