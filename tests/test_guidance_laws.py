"""The guidance phase laws on bare target-frame states (no plant), and the state machine.

Target frame: x along the assumed wind (down range), y to its right; the paper's sign of W
(W < 0: the air moves towards +x). Values of the paper's section 6 system: Vh = 6.63 m/s,
Vv = 3.49 m/s (Appendix 2 trim), R = 37.5 m, box 450/125 m, Tapp = 7.5 s.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dropsim.gnc import analytic
from dropsim.gnc.guidance import (
    PHASES,
    TRANSITIONS,
    GuidanceContext,
    GuidanceOutput,
    GuidanceParams,
    Phase,
    Slegers2011,
    TargetFrameState,
    backing,
    energy_management,
    final_approach,
    final_turn,
    frame,
    guidance_law,
    homing,
    min_miss,
)
from dropsim.gnc.guidance.common import MAX_INTERCEPT_RAD, turn_refs
from dropsim.gnc.navigation import Estimate

VH, VV = 6.63, 3.49
P = GuidanceParams()
OFFSETS = np.arange(1, 11) * 0.5


def state(**kw: float) -> TargetFrameState:
    values: dict[str, float | bool] = {
        "time_s": 0.0,
        "x_m": -500.0,
        "y_m": 0.0,
        "z_m": -600.0,
        "psi_rad": 0.0,
        "psidot_radps": 0.0,
        "W_mps": 0.0,
        "W_cross_mps": 0.0,
        "Vh_mps": VH,
        "Vv_mps": VV,
        "wind_converged": True,
    }
    values.update(kw)
    return TargetFrameState(**values)  # type: ignore[arg-type]


# -- energy management ---------------------------------------------------------------------


def test_em_first_leg_is_downwind_from_beyond_the_box() -> None:
    assert energy_management.first_leg(state(x_m=-700.0), P) == "downwind"
    assert energy_management.first_leg(state(x_m=-300.0), P) == "upwind"


def test_em_upwind_leg_holds_its_line_in_calm_air() -> None:
    """On the upwind leg's line (y = +R, heading pi) in calm air the law holds pi."""
    s = state(x_m=-500.0, y_m=P.turn_radius_m, psi_rad=math.pi)
    psi, leg = energy_management.energy_management(s, P, "upwind", OFFSETS)
    assert leg == "upwind"
    assert float(psi) == pytest.approx(math.pi, abs=1e-12)  # type: ignore[arg-type]


def test_em_upwind_leg_ends_in_a_clockwise_turn_at_the_far_side() -> None:
    """Past x = -(away + cycle) on the upwind leg: a right turn at Vh / R towards heading 0."""
    s = state(x_m=-580.0, y_m=P.turn_radius_m, psi_rad=math.pi)
    refs, leg = energy_management.energy_management(s, P, "upwind", OFFSETS)
    assert leg == "turn_to_downwind"
    refs = np.asarray(refs)
    rate = VH / P.turn_radius_m
    np.testing.assert_allclose(np.diff(refs), rate * 0.5, rtol=1e-12)  # clockwise, Vh / R
    assert refs[0] == pytest.approx(math.pi + rate * 0.5)


def test_em_downwind_leg_turns_early_by_the_end_turn_drift() -> None:
    """In W = -4 m/s the end turn drifts -W pi R / Vh = 71 m: the downwind leg turns there."""
    drift = 4.0 * math.pi * P.turn_radius_m / VH
    on_leg = state(x_m=-P.away_distance_m - drift - 1.0, y_m=-P.turn_radius_m, W_mps=-4.0)
    _, leg = energy_management.energy_management(on_leg, P, "downwind", OFFSETS)
    assert leg == "downwind"
    past = dataclasses.replace(on_leg, x_m=-P.away_distance_m - drift + 1.0)
    _, leg = energy_management.energy_management(past, P, "downwind", OFFSETS)
    assert leg == "turn_to_upwind"


def test_em_exit_altitude_is_eq9_when_heading_downwind() -> None:
    """Heading downwind there is no turn to anticipate: the exit is eq. (9) itself."""
    L = 500.0
    zs = analytic.zstart_m(VH, VV, -2.0, P.turn_radius_m, L, P.approach_time_s)
    assert energy_management.below_zstart(state(x_m=-L, W_mps=-2.0, z_m=zs + 0.01), P)
    assert not energy_management.below_zstart(state(x_m=-L, W_mps=-2.0, z_m=zs - 0.01), P)


# -- homing --------------------------------------------------------------------------------


def test_homing_follows_its_line_and_limits_the_intercept() -> None:
    on_line = state(x_m=-300.0, y_m=2.0 * P.turn_radius_m)
    assert float(homing.homing(on_line, P, OFFSETS, in_end_turn=False)) == pytest.approx(0.0)  # type: ignore[arg-type]
    far_left = state(x_m=-300.0, y_m=-500.0)  # far left of the line: intercept at 60 deg
    psi = float(homing.homing(far_left, P, OFFSETS, in_end_turn=False))  # type: ignore[arg-type]
    assert psi == pytest.approx(MAX_INTERCEPT_RAD, rel=1e-12)


def test_homing_reversal_turns_towards_the_line() -> None:
    """Heading upwind (pi) 40 m to the right of the homing line: the new heading (-60 deg,
    back towards the line) is 120 deg away, so it is a ramped turn, here to the right."""
    s = state(x_m=-300.0, y_m=2.0 * P.turn_radius_m + 40.0, psi_rad=math.pi)
    refs = np.asarray(homing.homing(s, P, OFFSETS, in_end_turn=False))
    assert refs.shape == (10,)
    # heading pi, line to the left (smaller y): turning towards it is a right turn (psi grows)
    assert refs[0] > math.pi and refs[-1] > refs[0]


def test_tip_is_eq7() -> None:
    s = state(x_m=-100.0, y_m=75.0, z_m=-93.0, W_mps=-3.7)
    d = analytic.dswitch_m(VH, VV, -3.7, P.turn_radius_m, 100.0, -93.0)
    assert homing.dswitch_m(s, P) == d
    # Dswitch depends on L = -x itself: compare at the fixed point of x = Dswitch(x)
    x = -100.0
    for _ in range(200):
        x = homing.dswitch_m(dataclasses.replace(s, x_m=x), P)
    assert homing.tip_reached(dataclasses.replace(s, x_m=x + 0.01), P)
    assert not homing.tip_reached(dataclasses.replace(s, x_m=x - 0.01), P)


def test_tailwind_is_limited_for_planning() -> None:
    """A tailwind along x (W > 0) beyond Vh / 2 is planned as Vh / 2: eq. (7) needs Vh > W."""
    s = state(x_m=-100.0, z_m=-93.0, W_mps=10.0)
    d = analytic.dswitch_m(VH, VV, 0.5 * VH, P.turn_radius_m, 100.0, -93.0)
    assert homing.dswitch_m(s, P) == d


# -- final turn ----------------------------------------------------------------------------


def test_final_turn_at_the_fig7_tip_is_scheduled_and_continuous() -> None:
    """Fig. 7 TIP (-33, 75, -93) m, W = -3.7 m/s: the turn takes -z/Vv - Tapp (eq. 10) less
    the 3 s exit lead; two updates at equal intervals; the command starts at the current
    heading less the eq. (33) lead Kturn Vh / R."""
    s = state(time_s=10.0, x_m=-33.0, y_m=75.0, z_m=-93.0, W_mps=-3.7)
    mem = final_turn.start(s, P, 7.5, 0.5)
    required = 93.0 / VV - 7.5
    assert mem.texit_s == pytest.approx(10.0 + required - 3.0, rel=1e-12)
    assert len(mem.update_times_s) == 2
    gaps = np.diff([mem.t0_s, *mem.update_times_s, mem.texit_s])
    np.testing.assert_allclose(gaps, gaps[0], rtol=1e-12)
    refs = final_turn.final_turn(s, P, mem, OFFSETS)
    lead = VH / P.turn_radius_m
    assert refs[0] < 0.0  # a left turn
    assert abs(refs[0] + lead) < 0.5  # starts near psi - lead (half a sample into the turn)
    assert not final_turn.exit_due(s, mem)
    later = dataclasses.replace(s, time_s=mem.update_times_s[0])
    assert final_turn.update_due(later, mem)
    assert len(final_turn.update(later, P, mem, 0.5).update_times_s) == 1


# -- final approach and the options --------------------------------------------------------


def test_final_approach_is_into_the_wind_with_a_bounded_offset() -> None:
    assert final_approach.final_approach(state(psi_rad=-math.pi + 0.1)) == pytest.approx(-math.pi)
    # 3 s time constant: y = 6 m asks Vh sin(delta) = 2 m/s
    assert final_approach.fa_offset_rad(state(y_m=6.0)) == pytest.approx(math.asin(2.0 / VH))
    assert final_approach.fa_offset_rad(state(y_m=100.0)) == pytest.approx(math.radians(45.0))


def test_backing_is_due_only_with_the_option_in_a_wind_above_the_airspeed() -> None:
    facing = state(x_m=-50.0, z_m=-60.0, psi_rad=-math.pi, W_mps=-8.0)
    on = dataclasses.replace(P, strong_wind_approach="backing")
    assert backing.backing_due(facing, on, past_tip=True)
    assert not backing.backing_due(facing, P, past_tip=True)  # option off: the paper
    assert not backing.backing_due(dataclasses.replace(facing, W_mps=-5.0), on, past_tip=True)
    assert not backing.backing_due(dataclasses.replace(facing, psi_rad=0.0), on, past_tip=True)
    # Holding from x = -50 m for 60 / 3.49 s at 8 - 6.63 m/s drifts 23.5 m: short of the
    # target by more than 10 m, so not yet due before the TIP.
    assert not backing.backing_due(facing, on, past_tip=False)
    assert backing.backing_due(dataclasses.replace(facing, x_m=-30.0), on, past_tip=False)


def test_backing_heading_sets_the_drift_that_ends_at_the_target() -> None:
    """Facing a 8 m/s wind 40 m short with 20 s to go, the drift needed is 2 m/s:
    -W - Vh cos(delta) = 2 gives cos(delta) = 6 / 6.63."""
    s = state(x_m=-40.0, z_m=-20.0 * VV, psi_rad=-math.pi, W_mps=-8.0)
    psi, side = backing.backing_approach(s, 1, 0.5)
    assert side == 1
    assert psi == pytest.approx(-math.pi + math.acos(6.0 / VH), rel=1e-12)


def test_reach_gap_in_calm_air() -> None:
    """Calm: the reachable disc is centred on the parafoil, radius Vh t_go."""
    s = state(x_m=-1000.0, y_m=0.0, z_m=-100.0)
    gap, heading, t_go = min_miss.reach_gap_m(s)
    assert t_go == pytest.approx(100.0 / VV)
    assert gap == pytest.approx(1000.0 - VH * t_go)
    assert heading == pytest.approx(0.0)


def test_min_miss_gives_up_only_after_the_confirmation_time() -> None:
    far = state(x_m=-2000.0, z_m=-100.0)
    up, mem = min_miss.give_up(far, min_miss.ReachMemory())
    assert not up and mem.unreachable_since_s == 0.0
    up, mem = min_miss.give_up(dataclasses.replace(far, time_s=4.5), mem)
    assert not up
    up, mem = min_miss.give_up(dataclasses.replace(far, time_s=5.0), mem)
    assert up
    near = state(x_m=-100.0, z_m=-100.0)
    up, mem = min_miss.give_up(near, mem)
    assert not up and mem.unreachable_since_s is None
    assert min_miss.within_reach_again(near)
    # out of reach: fly at the target (a heading change under 90 deg is not ramped)
    assert float(min_miss.min_miss(far, P.turn_radius_m, OFFSETS)) == pytest.approx(0.0)  # type: ignore[arg-type]


def test_turn_refs_never_pass_the_goal_heading() -> None:
    refs = turn_refs(state(psi_rad=0.0), -math.pi, -1, 37.5, np.arange(1, 41) * 0.5)
    assert refs.min() == pytest.approx(-math.pi) and np.all(np.diff(refs) <= 0.0)


def _estimate(t: float, wind: tuple[float, float], converged: bool) -> Estimate:
    return Estimate(
        time_s=t,
        position_ned_m=np.array([-500.0, 0.0, -600.0]),
        velocity_ned_mps=np.zeros(3),
        euler_rad=np.zeros(3),
        rate_body_radps=np.zeros(3),
        wind_ned_mps=np.array(wind),
        airspeed_h_mps=VH,
        sink_rate_mps=VV,
        wind_converged=converged,
    )


def test_estimated_wind_frame_low_passes_and_holds_before_convergence() -> None:
    mem = frame.FrameMemory(0.0)
    wind = (3.0 * math.cos(0.3), 3.0 * math.sin(0.3))
    held = frame.frame_heading(_estimate(0.0, wind, False), mem, estimated_wind=True, dt_s=0.5)
    assert held.heading_rad == 0.0
    assumed = frame.frame_heading(_estimate(0.0, wind, True), mem, estimated_wind=False, dt_s=0.5)
    assert assumed.heading_rad == 0.0
    mem = frame.frame_heading(_estimate(0.0, wind, True), mem, estimated_wind=True, dt_s=0.5)
    assert mem.heading_rad == pytest.approx(0.3)
    turned = (3.0, 0.0)  # the estimate swings to 0: a first-order low-pass, a = dt / 20 s
    for k in range(40):
        mem = frame.frame_heading(_estimate(k, turned, True), mem, estimated_wind=True, dt_s=0.5)
    decay = (1.0 - 0.5 / 20.0) ** 40
    expected = math.atan2(wind[1] * decay, 3.0 - (3.0 - wind[0]) * decay)
    assert mem.heading_rad == pytest.approx(expected, rel=1e-9)


# -- the state machine ---------------------------------------------------------------------


def test_transition_table_rows_are_phases_and_reachable() -> None:
    assert PHASES == tuple(p.value for p in Phase)
    targets = {row.target for row in TRANSITIONS}
    sources = {row.source for row in TRANSITIONS}
    # every phase but the first is entered by a row; UNGUIDED is the unguided law's only
    # phase, outside the pattern
    assert targets | {Phase.ENERGY_MANAGEMENT, Phase.UNGUIDED} == set(Phase)
    assert Phase.FINAL_APPROACH not in sources  # the final approach is flown to the ground
    for row in TRANSITIONS:
        assert row.source is not row.target


def test_a_tip_start_plans_the_turn_at_once_and_freezes_air_data() -> None:
    law = guidance_law("slegers2011")(
        GuidanceParams(), GuidanceContext(start="tip", horizon_steps=10, control_period_s=0.5)
    )
    assert isinstance(law, Slegers2011)
    est = Estimate(
        time_s=0.0,
        position_ned_m=np.array([-33.0, 75.0, -93.0]),
        velocity_ned_mps=np.array([VH - 3.7, 0.0, VV]),
        euler_rad=np.zeros(3),
        rate_body_radps=np.zeros(3),
        wind_ned_mps=np.array([3.7, 0.0]),
        airspeed_h_mps=VH,
        sink_rate_mps=VV,
        wind_converged=False,
    )
    out = law.update(est)
    assert isinstance(out, GuidanceOutput)
    assert out.phase is Phase.FINAL_TURN and [e.name for e in out.events] == ["tip"]
    assert out.plan is not None and out.plan.north_m.shape == (P.idvd.n_nodes,)
    assert out.freeze_air_data and out.heading_refs_rad.shape == (10,)
    again = law.update(est._replace(time_s=0.5))
    assert again.events == () and again.plan is None


def test_a_release_starts_in_energy_management_or_skips_it_when_low() -> None:
    ctx = GuidanceContext()
    est = _estimate(0.0, (4.75, 0.0), False)
    out = Slegers2011(GuidanceParams(), ctx).update(est)
    assert out.phase is Phase.ENERGY_MANAGEMENT and out.events == ()
    assert not out.freeze_air_data
    low = est._replace(position_ned_m=np.array([-300.0, 0.0, -50.0]))
    out = Slegers2011(GuidanceParams(), ctx).update(low)
    assert [e.name for e in out.events] == ["em_skipped"]
    assert out.phase is Phase.HOMING


def test_the_law_refuses_parameters_of_another_law() -> None:
    with pytest.raises(TypeError, match="params: expected GuidanceParams"):
        Slegers2011(object(), GuidanceContext())  # type: ignore[arg-type]


def test_records_built_without_init_equal_the_dataclass() -> None:
    """target_state and the pattern law's output skip the frozen dataclass __init__
    (base.frozen_record, for speed): the records must still be complete, equal to the ones
    __init__ builds, frozen, and replaceable; which holds only for dataclasses without
    __post_init__."""
    from dropsim.gnc.guidance.base import frozen_record, target_state

    for cls in (TargetFrameState, GuidanceOutput):
        assert not hasattr(cls, "__post_init__")
    est = Estimate(
        12.5,
        np.array([-300.0, 40.0, -500.0]),
        np.array([6.0, 1.0, 3.4]),
        np.array([0.05, 0.01, 2.9]),
        np.array([0.01, 0.0, 0.2]),
        np.array([4.0, -1.0]),
        6.6,
        3.5,
        True,
    )
    s = target_state(est, target_north_m=10.0, target_east_m=-5.0, chi_rad=0.3)
    names = {f.name for f in dataclasses.fields(TargetFrameState)}
    assert set(vars(s)) == names
    assert s == TargetFrameState(**{n: getattr(s, n) for n in names})  # type: ignore[arg-type]
    assert s.x_m == math.cos(0.3) * (-310.0) + math.sin(0.3) * 45.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.x_m = 0.0  # type: ignore[misc]
    assert dataclasses.replace(s, x_m=1.0).x_m == 1.0
    refs = np.zeros(3)
    out = frozen_record(
        GuidanceOutput,
        heading_refs_rad=refs,
        phase=Phase.HOMING,
        frame_heading_rad=0.3,
        events=(),
        plan=None,
        freeze_air_data=False,
        brake_command=None,
    )
    assert out == GuidanceOutput(heading_refs_rad=refs, phase=Phase.HOMING, frame_heading_rad=0.3)
    law = guidance_law("slegers2011")(P, GuidanceContext(target_north_m=0.0, target_east_m=0.0))
    got = law.update(est)
    assert set(vars(got)) == {f.name for f in dataclasses.fields(GuidanceOutput)}


def test_the_registry_checks_the_protocol_not_a_likeness() -> None:
    """A class that has ``Params`` and ``update`` but not the protocol's shape is refused:
    ``Params`` not a dataclass, or a constructor that does not take (params, context)."""
    from dropsim.gnc.guidance import registry

    class NotADataclass:
        pass

    class ParamsNotADataclass:
        Params = NotADataclass

        def __init__(self, params: object, context: object) -> None: ...

        def update(self, est: Estimate) -> None: ...

    class NoContext:
        Params = GuidanceParams

        def __init__(self, params: object) -> None: ...

        def update(self, est: Estimate) -> None: ...

    for cls in (ParamsNotADataclass, NoContext):
        with pytest.raises(ValueError, match="is not a guidance law") as caught:
            registry._check_law(cls, cls.__name__)
        assert caught.value.field == "law"  # type: ignore[attr-defined]
    assert registry._check_law(Slegers2011, "slegers2011") is Slegers2011


def test_a_law_is_resolved_once_per_scenario_not_per_drop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The drop's configuration carries its law: sampling drops (a dataclasses.replace each)
    and flying one look the name up no more (issue 22, item 4); a copy given another law's
    name resolves that name."""
    from pathlib import Path

    import dropsim
    from dropsim.gnc.guidance import SpiralParams, registry
    from dropsim.sim import DropConfig, simulate_drop

    fig7 = Path(__file__).resolve().parents[1] / "scenarios" / "slegers2011_fig7.yaml"
    scenario = dropsim.load_scenario(fig7)
    calls: list[str] = []
    lookup = registry.guidance_law
    monkeypatch.setattr(registry, "guidance_law", lambda name: calls.append(name) or lookup(name))
    drops = [scenario.sample(0, k) for k in range(3)]
    simulate_drop(drops[0].config, drops[0].rng)
    assert calls == []
    assert all(d.config.law.cls is Slegers2011 for d in drops)
    spiral = dataclasses.replace(drops[0].config, guidance_law="spiral", guidance=SpiralParams())
    assert calls == ["spiral"] and spiral.law.name == "spiral"
    assert isinstance(spiral, DropConfig)
