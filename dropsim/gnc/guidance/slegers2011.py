"""The ``slegers2011`` law: the paper's pattern with the optimal (IDVD) final turn.

Energy management, homing, the IDVD final turn of eq. (10)-(33) (planned at the TIP,
re-solved ``n_updates`` times) and the final approach (Slegers & Yakimenko 2011, sections
2-4); the state machine is :class:`~dropsim.gnc.guidance.pattern.PatternLaw`, the turn is
:mod:`~dropsim.gnc.guidance.final_turn`.
"""

from __future__ import annotations

from typing import ClassVar

from dropsim.gnc.guidance import final_turn, homing
from dropsim.gnc.guidance.base import FloatArray, GuidanceContext, TargetFrameState
from dropsim.gnc.guidance.final_turn import TurnMemory
from dropsim.gnc.guidance.params import GuidanceParams
from dropsim.gnc.guidance.pattern import PatternLaw


class Slegers2011(PatternLaw):
    """The paper's guidance law (parameters: :class:`GuidanceParams`)."""

    Params: ClassVar[type[GuidanceParams]] = GuidanceParams

    def __init__(self, params: GuidanceParams, context: GuidanceContext) -> None:
        super().__init__(params, context)
        self.params: GuidanceParams = params
        self._turn: TurnMemory | None = None

    def start_final_turn(self, s: TargetFrameState) -> None:
        drift = self.drift(s)
        tapp_final = homing.approach_time_s(s, self.params, drift)
        self._turn = final_turn.start(s, self.params, tapp_final, self._dt, drift)
        self.publish_plan(s, self._turn.turn.x_m, self._turn.turn.y_m)

    def final_turn_refs(self, s: TargetFrameState) -> FloatArray:
        assert self._turn is not None
        if final_turn.update_due(s, self._turn):
            self._turn = final_turn.update(s, self.params, self._turn, self._dt, self.drift(s))
            self.publish_plan(s, self._turn.turn.x_m, self._turn.turn.y_m)
        return final_turn.final_turn(s, self.params, self._turn, self._offsets)

    def final_turn_done(self, s: TargetFrameState) -> bool:
        assert self._turn is not None
        return final_turn.exit_due(s, self._turn)
