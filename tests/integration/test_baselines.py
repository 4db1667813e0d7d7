"""The baselines the paper argues against, and a user's own law loaded from outside dropsim.

Slegers & Yakimenko (2011): section 1 describes the spiral strategy of fielded systems
("In theory, this simple strategy limits the error to the spiral radius"); Fig. 5 compares
the constant-rate final turn with the IDVD turn; Fig. 7 is the terminal case from the TIP
(-33, 75, -93) m in W = -3.7 m/s.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import numpy as np
import pytest
from _support import ROOT, SCENARIOS

from dropsim.gnc import analytic
from dropsim.gnc.guidance import ConstantRateTurnParams, Phase, SpiralParams, guidance_law
from dropsim.io.fields import ScenarioError
from dropsim.io.scenario_reader import load_scenario
from dropsim.sim import DropConfig, simulate_drop
from dropsim.truth import dynamics
from dropsim.truth import trim as trim_analysis
from dropsim.truth.parafoil import ParafoilParams
from dropsim.truth.sensors import SensorErrors
from dropsim.truth.wind import RampWind

GUIDE = ROOT / "docs" / "model" / "guidance-laws.md"


def test_registry_lists_the_built_in_laws_and_rejects_others() -> None:
    for name in ("slegers2011", "constant_rate_turn", "spiral"):
        assert guidance_law(name).Params is not None
    with pytest.raises(ValueError, match="expected one of: slegers2011, constant_rate_turn"):
        guidance_law("slegers2012")
    with pytest.raises(ValueError, match="cannot import module"):
        guidance_law("no_such_module_here:Law")
    with pytest.raises(ValueError, match="is not a guidance law"):
        guidance_law("math:pi")


def _eq7_tip_x_m(vh: float, vv: float, w: float) -> float:
    """The TIP's x by eq. (7) at 93 m for this plant: x = Dswitch(L = -x), a fixed point."""
    x = -33.0
    for _ in range(100):
        x = analytic.dswitch_m(vh, vv, -w, 37.5, -x, -93.0)
    return x


@pytest.mark.parametrize("wind_mps", [3.7, 7.7])
def test_constant_rate_turn_lands_within_a_few_metres(wind_mps: float) -> None:
    """The Fig. 7 (W = -3.7 m/s) and Fig. 8 (-7.7 m/s) cases flown with the constant-rate
    turn (exact wind, no noise), from the TIP that eq. (7) places for this plant (Vh = 6.63,
    Vv = 3.49 m/s; the paper's TIPs at x = -33 / -137 m are for its own 6.82 / 3.05): the
    kinematic pattern then lands on the target. What is left is the turn's entry lag: the
    parafoil's turn starts about half a second behind the constant-rate command (its roll
    mode), so it drifts about 0.5 s x (Vh + W) = 5 m further downwind, and there is no update
    to take it out. Measured 5.8 / 4.9 m downwind (the IDVD turn: 0.8 / 1.0 m); bound 8 m.
    From the paper's TIPs as printed it lands 12.6 / 14.4 m downwind (IDVD: 0.15 / 0.22 m)."""
    trim = trim_analysis.trim(ParafoilParams())
    x_tip = _eq7_tip_x_m(trim.Vh_mps, trim.Vv_mps, wind_mps)
    cfg = DropConfig(
        release_north_m=x_tip,
        release_east_m=75.0,
        release_altitude_m=93.0,
        wind=RampWind(speed_mps=wind_mps, towards_rad=0.0),
        sensors=SensorErrors.none(),
        start="tip",
        prior_wind_ned_mps=(wind_mps, 0.0),
        guidance_law="constant_rate_turn",
        guidance=ConstantRateTurnParams(),
    )
    result = simulate_drop(cfg, np.random.default_rng(0), record=True)
    assert result.status == "landed"
    assert [e.name for e in result.events] == ["release", "tip", "fa_start", "impact"]
    assert result.miss_m < 8.0
    assert result.impact_north_m > 0.0  # downwind: the lag's drift, not a random error
    fa = result.event("fa_start")
    t_turn = math.pi * 37.5 / trim.Vh_mps  # eq. (4): the turn's duration at Vh / R
    assert fa is not None and fa.time_s == pytest.approx(t_turn, abs=0.5)  # within a sample
    assert result.trajectory is not None and len(result.trajectory.plans) == 1


def test_spiral_in_calm_air_lands_within_its_radius_plus_the_approach_error() -> None:
    """Calm air, no sensor errors, the paper's release: the bound is the paper's "limits the
    error to the spiral radius". At the approach altitude h_fa = r Vv / Vh the parafoil is
    on the circle within its tracking error e (measured over the last circle), and the
    straight final aims at the target and covers at most the still-air glide r from there,
    so the impact is within r + e of the target (on the near side: the turn onto the
    final costs some of the glide)."""
    sc = load_scenario(SCENARIOS / "slegers2011_montecarlo.yaml")
    nominal = sc.nominal_drop(sensor_errors=False).config
    cfg = dataclasses.replace(
        nominal,
        wind=RampWind(speed_mps=0.0, towards_rad=0.0),
        prior_wind_ned_mps=None,
        guidance_law="spiral",
        guidance=SpiralParams(),
    )
    result = simulate_drop(cfg, np.random.default_rng(0), record=True)
    assert result.status == "landed"
    tr = result.trajectory
    assert tr is not None
    r = 2.0 * trim_analysis.trim(cfg.parafoil).Vh_mps / math.radians(20.0)  # the default radius
    assert r == pytest.approx(38.0, abs=0.2)
    phase = tr.phase
    state = tr.state
    t = tr.time_s
    spiral = phase == Phase.ENERGY_MANAGEMENT.value
    assert spiral.any() and (phase == Phase.FINAL_APPROACH.value).any()
    last_circle = spiral & (t >= t[spiral][-1] - 2.0 * math.pi * r / 6.6)
    d = np.hypot(state[last_circle, 0], state[last_circle, 1])
    e = float(np.max(np.abs(d - r)))
    assert e < 10.0  # it does hold the circle
    assert result.miss_m <= r + e
    assert [e.name for e in result.events] == ["release", "em_exit", "fa_start", "impact"]


def _docs_law(tmp_path: Path) -> str:
    """The minimal law of docs/model/guidance-laws.md, written as a module outside dropsim."""
    text = GUIDE.read_text()
    section = text[text.index("### A minimal law") :]
    code = re.search(r"```python\n(.*?)```", section, re.S)
    assert code is not None
    (tmp_path / "head_for_target.py").write_text(code.group(1))
    return "head_for_target"


def _scenario_with_law(tmp_path: Path, law: str) -> Path:
    text = (SCENARIOS / "slegers2011_montecarlo.yaml").read_text()
    start = text.index("guidance:\n")
    end = text.index("\ncontrol:")
    path = tmp_path / "mine.yaml"
    path.write_text(
        text[:start] + f"guidance:\n  law: {law}\n  final_altitude_m: 30.0\n" + text[end:]
    )
    return path


def test_a_law_from_outside_dropsim_flies_a_drop(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The docs' minimal law, from a module on the path, allowed by plugins=: it lands,
    homing then a final into the wind (calm air: the final heading is that of the still
    air's 'wind', north, within 10 deg). Bound on the miss: below 30 m it turns into the
    wind from wherever its weave over the target left it (within a turn diameter, ~40 m)
    and glides 30 m x Vh / Vv = 57 m straight: 100 m."""
    module = _docs_law(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    path = _scenario_with_law(tmp_path, f"{module}:HeadForTarget")
    with pytest.raises(ScenarioError, match=f"allow it with --plugin {module}"):
        load_scenario(path)
    sc = load_scenario(path, plugins=[module])
    assert sc.nominal.guidance_law == f"{module}:HeadForTarget"
    assert sc.nominal.guidance.final_altitude_m == 30.0
    sampled = sc.nominal_drop(sensor_errors=False)
    result = simulate_drop(sampled.config, sampled.rng, record=True)
    assert result.status == "landed"
    tr = result.trajectory
    assert tr is not None
    phases = tr.phase
    assert phases[0] == Phase.HOMING.value and phases[-1] == Phase.FINAL_APPROACH.value
    assert result.miss_m < 100.0


def test_an_installed_entry_point_law_needs_no_plugin_option(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    module = _docs_law(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    installed = {"head_for_target": f"{module}:HeadForTarget"}
    from dropsim.gnc.guidance import registry
    from dropsim.io.sections import guidance as guidance_section

    monkeypatch.setattr(registry, "entry_point_laws", lambda: installed)
    monkeypatch.setattr(guidance_section, "entry_point_laws", lambda: installed)
    for law in ("head_for_target", f"{module}:HeadForTarget"):
        sc = load_scenario(_scenario_with_law(tmp_path, law))
        assert type(sc.nominal.guidance).__name__ == "HeadForTargetParams"


def _flown_winds(cfg: DropConfig, law: str, params: object) -> tuple[np.ndarray, np.ndarray]:
    """(altitudes [m], true winds met there, NED [m/s]) of ``cfg`` flown by ``law``."""
    flown = dataclasses.replace(cfg, guidance_law=law, guidance=params)
    result = simulate_drop(flown, np.random.default_rng(7), record=True)
    assert result.status == "landed" and result.trajectory is not None
    tr = result.trajectory
    winds = np.column_stack([tr.signal("wind_north_mps"), tr.signal("wind_east_mps")])
    return -tr.state[:, 2], winds


@pytest.mark.slow
def test_two_laws_meet_identical_wind_at_every_altitude() -> None:
    """scenarios/slegers2011_sweep.yaml: the ramp's top is a fixed 93 m, so a drop flown by
    the paper's law and by the spiral (which has no TIP) meets at every altitude exactly the
    wind the scenario drew for it. Under the paper's reading (ramp_top: guidance_tip) the
    same drop does not: the spiral never reaches a TIP and flies in W all the way down."""
    sweep = load_scenario(SCENARIOS / "slegers2011_sweep.yaml")
    assert not sweep.truth_depends_on_law and sweep.truth_law_dependence() == ""
    paper = load_scenario(SCENARIOS / "slegers2011_montecarlo.yaml")
    assert paper.truth_depends_on_law and "ramp_top" in paper.truth_law_dependence()
    cfg = sweep.sample(sweep.campaign.root_seed, 0).config
    assert isinstance(cfg.wind, RampWind) and abs(cfg.wind.ground_increment_mps) > 0.5
    table = dynamics.WindTable(*cfg.wind.arrays(None))  # the scenario's wind, no law in it
    for law, params in (("slegers2011", cfg.guidance), ("spiral", SpiralParams())):
        altitudes, winds = _flown_winds(cfg, law, params)
        expected = np.array([table.at(h) for h in altitudes])
        np.testing.assert_array_equal(winds, expected)
        assert altitudes.min() < 93.0  # it did fly through the ramp
    tip_reading = dataclasses.replace(
        cfg, wind=dataclasses.replace(cfg.wind, ramp_top="guidance_tip", ramp_top_altitude_m=None)
    )
    altitudes, winds = _flown_winds(tip_reading, "spiral", SpiralParams())
    aloft = np.hypot(*table.at(500.0))
    np.testing.assert_allclose(np.hypot(winds[:, 0], winds[:, 1]), aloft, rtol=1e-12)


def test_a_scenario_flips_its_law_keeping_the_shared_parameters() -> None:
    sweep = load_scenario(SCENARIOS / "slegers2011_sweep.yaml")
    crt = sweep.with_guidance_law("constant_rate_turn")
    g, g0 = crt.nominal.guidance, sweep.nominal.guidance
    assert (
        isinstance(g, ConstantRateTurnParams) and crt.nominal.guidance_law == "constant_rate_turn"
    )
    for name in ("away_distance_m", "cycle_distance_m", "turn_radius_m", "approach_time_s"):
        assert getattr(g, name) == getattr(g0, name)
    spiral = sweep.with_guidance_law("spiral")
    assert spiral.nominal.guidance == SpiralParams()
    # every drop keeps its sampled inputs: only the law differs
    a, b = sweep.sample(1, 5).config, spiral.sample(1, 5).config
    assert dataclasses.replace(b, guidance_law=a.guidance_law, guidance=a.guidance) == a
    with pytest.raises(ValueError, match="unknown guidance law"):
        sweep.with_guidance_law("spiraI")


@pytest.mark.parametrize(
    ("wind", "message"),
    [
        ({"ramp_top": "altitude"}, "ramp_top_altitude_m: expected the altitude"),
        ({"ramp_top": "guidance_tip", "ramp_top_altitude_m": 93.0}, "expected null"),
        ({"ramp_top": "tip"}, "ramp_top: expected one of: altitude, guidance_tip"),
    ],
)
def test_ramp_top_is_explicit(tmp_path: Path, wind: dict[str, object], message: str) -> None:
    text = (SCENARIOS / "slegers2011_sweep.yaml").read_text()
    text = text.replace("  ramp_top: altitude", "").replace("  ramp_top_altitude_m: 93.0", "")
    extra = "".join(f"  {k}: {v}\n" for k, v in wind.items())
    text = text.replace("  ground_increment_mps: 0.0\n", "  ground_increment_mps: 0.0\n" + extra, 1)
    path = tmp_path / "ramp.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=message):
        load_scenario(path)


def test_plugin_option_on_the_command_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from typer.testing import CliRunner

    from dropsim.cli import app

    module = _docs_law(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    path = _scenario_with_law(tmp_path, f"{module}:HeadForTarget")
    refused = CliRunner().invoke(app, ["validate", str(path)])
    assert refused.exit_code == 2
    lines = refused.output.strip().splitlines()
    assert len(lines) == 1 and f"--plugin {module}" in lines[0] and "Traceback" not in lines[0]
    allowed = CliRunner().invoke(app, ["validate", str(path), "--plugin", module])
    assert allowed.exit_code == 0, allowed.output
    assert f"law: {module}:HeadForTarget" in allowed.output
