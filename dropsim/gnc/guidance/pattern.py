"""The paper's pattern as an explicit state machine (Slegers & Yakimenko 2011, section 2).

Energy management around a box upwind of the target, homing to the turn initiation point,
the final turn and the final approach into the wind; with the strong-wind backing approach
and the min-miss flight as options. Each phase's law is a pure function in its own module
(:mod:`~dropsim.gnc.guidance.energy_management`, :mod:`~dropsim.gnc.guidance.homing`,
:mod:`~dropsim.gnc.guidance.final_turn`, :mod:`~dropsim.gnc.guidance.final_approach`,
:mod:`~dropsim.gnc.guidance.backing`, :mod:`~dropsim.gnc.guidance.min_miss`); this module
holds their memory and the one transition table, :data:`TRANSITIONS`.

:class:`PatternLaw` leaves the final turn to a subclass: the optimal IDVD turn of the
``slegers2011`` law, or the constant-rate turn of the ``constant_rate_turn`` baseline.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from dropsim.errors import ParameterError
from dropsim.frames import target_to_ned
from dropsim.gnc.guidance import backing, energy_management, final_approach, homing, min_miss
from dropsim.gnc.guidance.base import (
    FloatArray,
    GuidanceContext,
    GuidanceEvent,
    GuidanceOutput,
    Phase,
    TargetFrameState,
    TurnPlan,
    frozen_record,
    mirrored,
    target_state,
)
from dropsim.gnc.guidance.drift import ForecastDrift, forecast_drift
from dropsim.gnc.guidance.energy_management import EmLeg
from dropsim.gnc.guidance.frame import FrameMemory, frame_heading
from dropsim.gnc.guidance.params import PatternParams
from dropsim.gnc.navigation import Estimate

EM = Phase.ENERGY_MANAGEMENT
HOMING = Phase.HOMING
FINAL_TURN = Phase.FINAL_TURN
FINAL_APPROACH = Phase.FINAL_APPROACH
BACKING = Phase.BACKING_APPROACH
MIN_MISS = Phase.MIN_MISS

# The phases in which navigation's air data are frozen when air_data_after_tip="freeze".
_AFTER_TIP = frozenset({FINAL_TURN, FINAL_APPROACH, BACKING})
# The forecast drift model takes the wind estimate to be the wind at most this far above the
# parafoil (an estimate that never follows a change belongs to no altitude in particular).
_MAX_ESTIMATE_LAG_M = 500.0
# The phases in which the min-miss option watches the reach.
_WATCH_REACH = frozenset({EM, HOMING, BACKING})


@dataclass(frozen=True)
class Transition:
    """One row of the transition table: from ``source`` to ``target`` when ``guard`` holds,
    emitting ``events`` (``em_exit`` only at the first exit from energy management)."""

    source: Phase
    target: Phase
    guard: Callable[[PatternLaw, TargetFrameState], bool]
    events: tuple[str, ...] = ()


def _below_zstart(law: PatternLaw, s: TargetFrameState) -> bool:
    return energy_management.below_zstart(s, law.params, law.drift(s))


def _gave_up(law: PatternLaw, s: TargetFrameState) -> bool:
    return law.gave_up


def _reach_again_above_zstart(law: PatternLaw, s: TargetFrameState) -> bool:
    # Above the exit altitude resuming means energy management, wherever the parafoil is
    # (homing from up there would start the final turn at once, high, with nothing to lose
    # the height on).
    return (
        law.reach_watched
        and not law.min_miss_from_backing
        and min_miss.within_reach_again(s)
        and not energy_management.below_zstart(s, law.params, law.drift(s))
    )


def _reach_again(law: PatternLaw, s: TargetFrameState) -> bool:
    return law.reach_watched and not law.min_miss_from_backing and min_miss.within_reach_again(s)


def _reach_again_backing(law: PatternLaw, s: TargetFrameState) -> bool:
    return law.reach_watched and law.min_miss_from_backing and min_miss.within_reach_again(s)


def _backing_due_early(law: PatternLaw, s: TargetFrameState) -> bool:
    return backing.backing_due(s, law.params, past_tip=False)


def _tip_backing(law: PatternLaw, s: TargetFrameState) -> bool:
    return homing.tip_reached(s, law.params, law.drift(s)) and backing.backing_due(
        s, law.params, past_tip=True
    )


def _tip(law: PatternLaw, s: TargetFrameState) -> bool:
    return homing.tip_reached(s, law.params, law.drift(s))


def _turn_done(law: PatternLaw, s: TargetFrameState) -> bool:
    return law.final_turn_done(s)


#: The transition table. Rows are tried in this order once per update; a row fires when
#: the law is in its source phase and its guard holds, so one sample may pass through
#: several phases (energy-management exit, then the TIP). The first update also applies the
#: entry rule of :meth:`PatternLaw.update` (``em_skipped``, or the TIP of a ``start="tip"``
#: run). The guards read the state, the parameters and the law's memory; the min-miss
#: watch (``gave_up``) is updated before the table in the phases it watches.
TRANSITIONS: tuple[Transition, ...] = (
    Transition(EM, HOMING, _below_zstart, ("em_exit",)),
    Transition(EM, MIN_MISS, _gave_up, ("unreachable", "em_exit")),
    Transition(HOMING, MIN_MISS, _gave_up, ("unreachable",)),
    Transition(BACKING, MIN_MISS, _gave_up, ("unreachable",)),
    Transition(MIN_MISS, EM, _reach_again_above_zstart),
    Transition(MIN_MISS, HOMING, _reach_again),
    Transition(MIN_MISS, BACKING, _reach_again_backing),
    Transition(EM, BACKING, _backing_due_early, ("em_exit", "fa_start")),
    Transition(HOMING, BACKING, _tip_backing, ("fa_start",)),
    Transition(HOMING, FINAL_TURN, _tip, ("tip",)),
    Transition(FINAL_TURN, FINAL_APPROACH, _turn_done, ("fa_start",)),
)


class PatternLaw:
    """The pattern's state machine; a subclass supplies the final turn.

    Parameters
    ----------
    params : PatternParams
    context : GuidanceContext

    Subclasses implement :meth:`start_final_turn`, :meth:`final_turn_refs` and
    :meth:`final_turn_done`, and set ``Params``.
    """

    Params: ClassVar[type[Any]] = PatternParams

    def __init__(self, params: PatternParams, context: GuidanceContext) -> None:
        if not isinstance(params, self.Params):
            raise TypeError(f"params: expected {self.Params.__name__}, got {type(params).__name__}")
        self.params = params
        self.context = context
        self._tn = context.target_north_m
        self._te = context.target_east_m
        self._hp = context.horizon_steps
        self._dt = context.control_period_s
        self._offsets = context.horizon_offsets_s
        self._estimated_frame = params.frame == "estimated_wind"
        self._freeze = params.air_data_after_tip == "freeze"
        self._watch_reach = params.unreachable_target == "min_miss"
        # The side of the final turn: +1 the paper's left turn, -1 the pattern mirrored about
        # the wind axis (a right turn). Only the slegers2011 law has the choice.
        side = getattr(params, "final_turn_side", "left")
        self._side = -1 if side == "right" else 1
        self._best_side = side == "best"
        # The drift model (only the slegers2011 law has the choice).
        self._forecast = None
        if getattr(params, "drift_model", "constant") == "forecast":
            if context.forecast is None:
                raise ParameterError(
                    "drift_model",
                    "'forecast' needs the forecast wind profile the flight "
                    "software is given (GuidanceContext.forecast), and there is none",
                )
            self._forecast = context.forecast
        self._estimate_altitude_m = 0.0  # the altitude navigation's air data belong to
        # memory
        self.phase = FINAL_TURN if context.start == "tip" else EM
        self._first = True
        self._frame = FrameMemory(context.assumed_wind_towards_rad)
        self.em_leg: EmLeg = ""
        self._em_exited = False
        self._reach = min_miss.ReachMemory()
        self.gave_up = False
        self.reach_watched = False
        self.min_miss_from_backing = False
        self._backing_side = 1
        self._events: list[GuidanceEvent] = []
        self._plan: TurnPlan | None = None

    # -- the final turn, supplied by a subclass ---------------------------------------------

    def start_final_turn(self, s: TargetFrameState) -> None:
        """Plan the final turn at the TIP (may call :meth:`publish_plan`)."""
        raise NotImplementedError

    def final_turn_refs(self, s: TargetFrameState) -> float | FloatArray:
        """Heading(s) of the final turn, target frame [rad] (may re-plan)."""
        raise NotImplementedError

    def final_turn_done(self, s: TargetFrameState) -> bool:
        """The final turn hands over to the final approach."""
        raise NotImplementedError

    # -- helpers for subclasses -------------------------------------------------------------

    @property
    def side(self) -> int:
        """The side the pattern is flown on: +1 the paper's (a left final turn), -1 mirrored
        about the wind axis (a right final turn)."""
        return self._side

    def drift(self, s: TargetFrameState) -> ForecastDrift | None:
        """The ``forecast`` drift model mapped onto the estimate of ``s`` (``None``: the
        paper's constant wind)."""
        if self._forecast is None:
            return None
        return forecast_drift(
            self._forecast,
            s,
            chi_rad=self._frame.heading_rad,
            side=self._side,
            estimate_altitude_m=self._estimate_altitude_m,
        )

    def view(self, s: TargetFrameState) -> TargetFrameState:
        """The target-frame state as the pattern on the current side sees it."""
        return s if self._side == 1 else mirrored(s)

    @property
    def frame_heading_rad(self) -> float:
        """Heading of the target frame the law works in now (x along it) [rad]."""
        return self._frame.heading_rad

    def publish_plan(self, s: TargetFrameState, x_m: FloatArray, y_m: FloatArray) -> None:
        """Report a path planned now in the target frame as the current side sees it
        (converted to NED)."""
        y = np.asarray(y_m) if self._side == 1 else -np.asarray(y_m)
        north, east = target_to_ned(np.asarray(x_m), y, self._tn, self._te, self._frame.heading_rad)
        self._plan = TurnPlan(s.time_s, np.asarray(north), np.asarray(east))

    # -- the update --------------------------------------------------------------------------

    def update(self, est: Estimate) -> GuidanceOutput:
        """Advance the state machine by one sample and return its output record."""
        self._events = []
        self._plan = None
        if self.phase is EM:
            self._frame = frame_heading(
                est, self._frame, estimated_wind=self._estimated_frame, dt_s=self._dt
            )
        s_frame = target_state(
            est, target_north_m=self._tn, target_east_m=self._te, chi_rad=self._frame.heading_rad
        )
        if not (self._freeze and self._after_tip()):  # the air data are still estimated
            lag_m = s_frame.Vv_mps * self.context.wind_estimate_lag_s
            self._estimate_altitude_m = -s_frame.z_m + min(lag_m, _MAX_ESTIMATE_LAG_M)
        side = self._side
        s = self.view(s_frame)
        if self._first:
            self._first = False
            self._start(s)
            if self._side != side:  # the side was chosen: the rest sees its view
                side = self._side
                s = self.view(s_frame)
        self.gave_up = False
        self.reach_watched = self._watch_reach and s.wind_converged
        if self.reach_watched and self.phase in _WATCH_REACH:
            self.gave_up, self._reach = min_miss.give_up(s, self._reach)
        for row in TRANSITIONS:
            if row.source is self.phase and row.guard(self, s):
                self._transition(row, s)
                if self._side != side:  # the side was chosen: the rest sees its view
                    side = self._side
                    s = self.view(s_frame)
        psi = self._phase_law(s)
        chi = self._frame.heading_rad
        refs = self._references(psi, chi)
        return frozen_record(
            GuidanceOutput,
            heading_refs_rad=refs,
            phase=self.phase,
            frame_heading_rad=chi,
            events=tuple(self._events),
            plan=self._plan,
            freeze_air_data=self._freeze and self._after_tip(),
            brake_command=None,
        )

    def _start(self, s: TargetFrameState) -> None:
        """The first sample: a drop begun at the TIP starts its final turn; any other its
        first energy-management leg, or homing when it starts below zstart already."""
        if self.phase is FINAL_TURN:
            self._event("tip", s.time_s)
            self.start_final_turn(s)
            return
        self.em_leg = energy_management.first_leg(s, self.params)
        if energy_management.below_zstart(s, self.params, self.drift(s)):
            self._event("em_skipped", s.time_s)
            self.phase = HOMING
            self._choose_homing_side(s)

    def _references(self, psi: float | FloatArray, chi: float) -> FloatArray:
        """The horizon's heading references in NED [rad] from the phase law's headings
        ``psi`` in the current side's view of the target frame of heading ``chi``."""
        if isinstance(psi, float):
            refs = np.empty(self._hp)
            refs.fill(self._side * psi + chi)
            return refs
        if self._side == 1:
            return psi + chi
        return chi - psi

    def _after_tip(self) -> bool:
        return self.phase in _AFTER_TIP or (self.phase is MIN_MISS and self.min_miss_from_backing)

    def _event(self, name: str, t: float) -> None:
        self._events.append(GuidanceEvent(name, t))

    def _transition(self, row: Transition, s: TargetFrameState) -> None:
        for name in row.events:
            if name == "em_exit":
                if self._em_exited:
                    continue
                self._em_exited = True
            self._event(name, s.time_s)
        source, target = row.source, row.target
        self.phase = target
        if target is MIN_MISS:
            self.em_leg = ""  # no end turn to carry on out of
            self.min_miss_from_backing = source is BACKING
        if source is MIN_MISS:
            self._reach = min_miss.ReachMemory()
            if target is EM:
                self.em_leg = energy_management.first_leg(s, self.params)
        if target is HOMING:
            self._choose_homing_side(s)
        if target is FINAL_TURN:
            self.start_final_turn(s)

    def _choose_homing_side(self, s: TargetFrameState) -> None:
        """``best`` side: home on the line on the parafoil's side of the wind axis."""
        if not self._best_side:
            return
        y = self._side * s.y_m  # in the paper's (unmirrored) target frame
        side = 1 if y >= 0.0 else -1
        if side != self._side:
            self._side = side
            self.em_leg = ""  # a clockwise end turn is anticlockwise in the mirrored view

    def _phase_law(self, s: TargetFrameState) -> float | FloatArray:
        p = self.params
        phase = self.phase
        if phase is EM:
            psi, self.em_leg = energy_management.energy_management(s, p, self.em_leg, self._offsets)
            return psi
        if phase is HOMING:
            in_end_turn = self.em_leg.startswith("turn_to_")
            return homing.homing(s, p, self._offsets, in_end_turn=in_end_turn)
        if phase is FINAL_TURN:
            return self.final_turn_refs(s)
        if phase is MIN_MISS:
            return min_miss.min_miss(s, p.turn_radius_m, self._offsets)
        if phase is BACKING:
            psi_b, self._backing_side = backing.backing_approach(s, self._backing_side, self._dt)
            return psi_b
        return final_approach.final_approach(s)
