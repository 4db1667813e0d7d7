"""The published vehicles shipped in vehicles/, against the numbers their sources publish,
and the vehicle-file rules (docs/reference/vehicle.md)."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from _support import ROOT
from typer.testing import CliRunner

from dropsim.cli import app
from dropsim.io.fields import ScenarioError
from dropsim.io.scenario_reader import load_scenario
from dropsim.io.sections.vehicle import read_parafoil
from dropsim.truth import dynamics
from dropsim.truth import trim as trim_analysis
from dropsim.truth.parafoil import MassPart, ParafoilParams, combine_parts, with_mass

TOGLIA = ROOT / "vehicles" / "toglia2010_paraglider.yaml"
HEAVY = ROOT / "vehicles" / "heavy_cargo_1555kg.yaml"
runner = CliRunner()


# -- Toglia & Vendittelli (2010), 148 kg paraglider -------------------------------------------


def test_toglia_parts_give_the_reports_mass_and_centre() -> None:
    """Table 1: 135 + 13 kg; the mass centre (135 x 0.5 - 13 x 7.5) / 148 = -0.2027 m from
    the joint, so the canopy's aerodynamic centre is 7.297 m above it."""
    p = read_parafoil(TOGLIA).params
    assert p.mass_kg == 148.0
    assert p.aero_z_m == pytest.approx(-7.5 + 30.0 / 148.0, rel=1e-12)
    assert p.payload_z_m == pytest.approx(0.5 + 30.0 / 148.0, rel=1e-12)
    # section 2.3 box inertias plus the parallel-axis terms about the mass centre
    d_pay, d_can = 0.5 + 30.0 / 148.0, -7.5 + 30.0 / 148.0
    ixx = 135 / 12 * 0.5 + 135 * d_pay**2 + 13 / 12 * (49 + 0.09) + 13 * d_can**2
    assert p.Ixx_kgm2 == pytest.approx(ixx, rel=1e-12)
    assert p.Izz_kgm2 == pytest.approx(135 / 12 * 0.5 + 13 / 12 * (9 + 49), rel=1e-12)


def test_toglia_apparent_mass_is_lissaman_brown_of_the_printed_geometry() -> None:
    """Eq. (3) and section 2.2.2 for a planar canopy (a = 0), b = 7, c = 3, t = 0.3 m: the
    file's values to its printed 4-5 figures."""
    p = read_parafoil(TOGLIA).params
    rho, t, b, c = 1.225, 0.3, 7.0, 3.0
    ar = b / c
    expected = {
        "am_A_kg": 0.848 * math.pi / 4 * rho * t**2 * b,
        "am_B_kg": 0.339 * math.pi / 4 * rho * t**2 * c,
        "am_C_kg": ar / (1 + ar) * math.pi / 4 * rho * c**2 * b,
        "ai_P_kgm2": 0.055 * ar / (1 + ar) * rho * c**2 * b**3,
        "ai_Q_kgm2": 0.0308 * ar / (1 + ar) * rho * c**4 * b,
        "ai_R_kgm2": 0.0555 * rho * t**2 * b**3,
    }
    for name, value in expected.items():
        assert getattr(p, name) == pytest.approx(value, rel=2e-4), name


def test_toglia_trim_matches_the_reports_6dof_glide() -> None:
    """Fig. 8(b), 6-DoF curve: 2850 m flown for 735 m of height, glide ratio 3.88; Fig. 9(b):
    pitch settles near +6 deg. Read off the printed curves to about 3 % and 1 deg."""
    t = trim_analysis.trim(read_parafoil(TOGLIA).params)
    assert t.glide_ratio == pytest.approx(3.88, rel=0.03)
    assert math.degrees(t.theta_rad) == pytest.approx(6.0, abs=1.0)


def test_toglia_turn_matches_the_reports_spiral() -> None:
    """Fig. 10(a), 6-DoF: with the left flap at 20 deg (delta_a = +20 deg in the report's
    left-minus-right convention) the spiral spans x 456-561 m and y 18-123 m, radius about
    52.5 m, turning from +X towards +Y (right). Figure read to about 2 m: 5 %."""
    p = read_parafoil(TOGLIA).params
    turn = trim_analysis.steady_turn(p, -1.0)  # full deflection = 20 deg; right minus left = -1
    assert turn.radius_m == pytest.approx(52.5, rel=0.05)
    assert turn.turn_rate_radps > 0.0


# -- Ceaser626/Parafoil_sim, 1555 kg heavy cargo ----------------------------------------------


def test_heavy_cargo_trims_at_the_sources_angle_of_attack() -> None:
    """The source's initial state u = 15.65, w = 8.27 m/s is at alpha = atan(8.27 / 15.65) =
    27.85 deg, the alpha where its Cm0 + Cma alpha vanishes; printed to 4 figures (0.01 deg).
    Its speed, 17.70 m/s, is not a trim of the printed parameters (the weight needs 19.74 m/s
    with the canopy and payload drag as printed); the source does not call it one."""
    t = trim_analysis.trim(read_parafoil(HEAVY).params)
    assert math.degrees(t.alpha_rad) == pytest.approx(math.degrees(math.atan2(8.27, 15.65)),
                                                      abs=0.01)  # fmt: skip


def test_heavy_cargo_turn_matches_the_sources_figure() -> None:
    """The source's README figure (Fig1.png): from (-200, -800) m at 1200 m, u = 15.65,
    w = 8.27 m/s, wind 3 m/s towards +X, delta_r = 0.3 (delta_a = 0.3, delta_s = 0); the
    track bends right through about half a circle, reaching about x = 430-450 m and landing
    near x = -100..-150, y = 0..+50 m. Read by eye off a 3-D perspective plot: 60 m."""
    p = read_parafoil(HEAVY).params
    x = np.zeros(12)
    x[0], x[1], x[2], x[6], x[8] = -200.0, -800.0, -1200.0, 15.65, 8.27
    states, n = dynamics.Plant(p).propagate(x, 0.3, 4000, 0.05, dynamics.WindTable.uniform(3, 0))
    track = states[: n + 1]
    assert track[:, 0].max() == pytest.approx(440.0, abs=60.0)
    assert track[-1, 0] == pytest.approx(-125.0, abs=60.0)
    assert track[-1, 1] == pytest.approx(25.0, abs=60.0)


# -- vehicle files -----------------------------------------------------------------------------


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "foil.yaml"
    path.write_text("schema_version: 1\n" + text)
    return path


def test_missing_keys_are_listed(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match=r"missing required keys: canopy_area_m2, span_m"):
        read_parafoil(_write(tmp_path, "mass_kg: 100\n"))


def test_base_lists_inherited_keys_and_warns_on_mass_only(tmp_path: Path) -> None:
    v = read_parafoil(_write(tmp_path, "base: slegers2011\nmass_kg: 3.0\n"))
    assert v.base == "slegers2011"
    assert "Ixx_kgm2" in v.inherited and "mass_kg" not in v.inherited
    assert len(v.warnings) == 1 and "+30%" in v.warnings[0]
    quiet = read_parafoil(_write(tmp_path, "base: slegers2011\nmass_kg: 2.4\n"))
    assert quiet.warnings == ()  # +4 %: within the 10 % allowance
    result = runner.invoke(app, ["trim", "--parafoil", str(tmp_path / "foil.yaml")])
    assert result.exit_code == 0 and "inherited keys: canopy_area_m2" in result.output


def test_complete_file_inherits_nothing() -> None:
    v = read_parafoil(HEAVY)
    assert v.base is None and v.inherited == () and v.warnings == ()


def test_parts_combine_by_the_parallel_axis_rule() -> None:
    """Two point masses 1 kg at z = 0 and 3 kg at z = 4: centre at z = 3, Ixx = Iyy = 1 x 9
    + 3 x 1 = 12 kg m^2, Izz = 0."""
    m, x, z, inertia = combine_parts((MassPart(mass_kg=1.0), MassPart(mass_kg=3.0, z_m=4.0)))
    assert (m, x, z) == (4.0, 0.0, 3.0)
    np.testing.assert_allclose(np.diag(inertia), [12.0, 12.0, 0.0])
    heavier = with_mass(ParafoilParams(), 4.6)
    assert heavier.Ixx_kgm2 == pytest.approx(2 * ParafoilParams().Ixx_kgm2)


@pytest.mark.parametrize(
    ("text", "word"),
    [
        ("base: slegers2011\nCD0: -0.2\n", "CD0"),
        ("base: slegers2011\nIxz_kgm2: 1.0\n", "positive definite"),
        ("base: slegers2011\ncanopy_area_m2: 0.0\n", "canopy_area_m2"),
        ("base: slegers2011\nmass_kg: 15550\n", "outside the plausible"),
        ("base: slegers2011\nmass_kg: 200\n", "diverges"),
        ("base: slegers2011\nvariant: slegers2011\n", "renamed"),
    ],
)
def test_malformed_vehicle_is_one_line_exit_2(tmp_path: Path, text: str, word: str) -> None:
    result = runner.invoke(app, ["trim", "--parafoil", str(_write(tmp_path, text))])
    assert result.exit_code == 2, result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and word in lines[0] and "foil.yaml" in lines[0]
    assert "Traceback" not in result.output


def test_trim_prints_the_turns_asked_for() -> None:
    result = runner.invoke(app, ["trim", "--brake", "0.2,0.42,1.0"])
    assert result.exit_code == 0, result.output
    rows = [line.split() for line in result.output.splitlines() if line.startswith("       0.")]
    assert [r[0] for r in rows] == ["0.20", "0.42"]
    # docs/model/plant.md#steady-turns: the full-brake rate, the row for 1.00
    assert "28.41" in result.output
    bad = runner.invoke(app, ["trim", "--brake", "0.2,x"])
    assert bad.exit_code == 2 and "--brake" in bad.output


def test_scenario_flying_a_published_vehicle_derives_its_guidance() -> None:
    """The shipped campaign leaves the guidance geometry to the vehicle: the turn radius is
    its own steady turn at 0.7 of full brake (74 m, not the paper's 37.5 m), the tightest of
    the rule's turns, which at 7.5 deg/s is below the optimal final turn's 20 deg/s limit
    (docs/model/guidance.md#derived-pattern-values)."""
    sc = load_scenario(ROOT / "scenarios" / "toglia2010_paraglider_montecarlo.yaml")
    g = sc.nominal.guidance
    vh = sc.trim_Vh_mps
    turn = trim_analysis.steady_turn(sc.nominal.parafoil, 0.7)
    assert vh / turn.radius_m < math.radians(20)
    assert g.turn_radius_m == pytest.approx(turn.radius_m, rel=1e-12)
    assert sc.notes and "turn_radius_m" in sc.notes[0]
    paper = load_scenario(ROOT / "scenarios" / "slegers2011_montecarlo.yaml")
    assert paper.notes == () and paper.nominal.guidance.turn_radius_m == 37.5


def _scenario_with(tmp_path: Path, vehicle: str) -> Path:
    (tmp_path / "foil.yaml").write_text("schema_version: 1\nbase: slegers2011\n" + vehicle)
    text = (ROOT / "scenarios" / "slegers2011_fig7.yaml").read_text()
    text = text.replace("parafoil: slegers2011", "parafoil: foil.yaml")
    assert "parafoil: foil.yaml" in text
    path = tmp_path / "s.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("vehicle", "word"),
    [
        ("mass_kg: 3.0\n", "parafoil: mass_kg: +30%"),  # the vehicle file's own warning
        ("CD0: 0.9\n", "parafoil: glide ratio 0.57 is outside the 1-6"),  # trim's warning
        ("Clb: 0.05\n", "parafoil: the steady turn at delta_a/d = 0.25 diverges"),
    ],
)
def test_vehicle_warnings_are_scenario_warnings_and_strict_refuses(
    tmp_path: Path, vehicle: str, word: str
) -> None:
    """What ``dropsim trim`` warns about a vehicle, and the vehicle file's own warnings, are
    plausibility warnings of every scenario that flies it: printed by validate (exit 0) and
    errors with --strict (exit 2), as docs/reference/plausibility.md says."""
    path = _scenario_with(tmp_path, vehicle)
    res = runner.invoke(app, ["validate", str(path)])
    assert res.exit_code == 0, res.output
    lines = [ln for ln in res.output.splitlines() if ln.startswith("dropsim: warning:")]
    assert any(word in ln for ln in lines), res.output
    res = runner.invoke(app, ["validate", str(path), "--strict"])
    assert res.exit_code == 2
    assert any(word in ln and ln.startswith("dropsim: error:") for ln in res.output.splitlines())


@pytest.mark.parametrize(
    ("files", "word"),
    [
        ({"foil.yaml": "base: foil.yaml\n"}, "names itself"),
        (
            {"foil.yaml": "base: b.yaml", "b.yaml": "base: c.yaml", "c.yaml": "base: foil.yaml"},
            "closes a cycle of bases (foil.yaml -> b.yaml -> c.yaml -> foil.yaml)",
        ),
    ],
)
def test_a_vehicle_that_is_its_own_base_is_one_line(
    tmp_path: Path, files: dict[str, str], word: str
) -> None:
    """Issue 21: a base naming its own file, directly or through others, was a RecursionError
    of thousands of lines (and `trim` said "no steady glide (maximum recursion depth ...)")."""
    for name, text in files.items():
        (tmp_path / name).write_text("schema_version: 1\n" + text)
    with pytest.raises(ScenarioError, match=re.escape(word)):
        read_parafoil(tmp_path / "foil.yaml")
    result = runner.invoke(app, ["trim", "--parafoil", str(tmp_path / "foil.yaml")])
    assert result.exit_code == 2 and "Traceback" not in result.output
    lines = [line for line in result.output.splitlines() if line.strip()]
    assert len(lines) == 1 and word in lines[0] and "recursion" not in lines[0]
    chain = tmp_path / "chain"  # a long chain that is no cycle still reads
    chain.mkdir()
    (chain / "v0.yaml").write_text("schema_version: 1\nbase: slegers2011\n")
    for k in range(1, 10):
        (chain / f"v{k}.yaml").write_text(f"schema_version: 1\nbase: v{k - 1}.yaml\n")
    assert read_parafoil(chain / "v9.yaml").params == read_parafoil(chain / "v0.yaml").params
