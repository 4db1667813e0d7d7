"""Guidance: the laws that turn the navigation estimate into heading references.

The protocol every law meets is :class:`GuidanceLaw` (docs/model/guidance-laws.md); laws are
chosen by name through :func:`guidance_law`. The paper's law is :class:`Slegers2011`, an
explicit state machine (:mod:`~dropsim.gnc.guidance.pattern`) over pure phase laws, one
module each.
"""

from dropsim.gnc.guidance.base import (
    PHASES,
    GuidanceContext,
    GuidanceEvent,
    GuidanceLaw,
    GuidanceOutput,
    Phase,
    TargetFrameState,
    TurnPlan,
    target_state,
)
from dropsim.gnc.guidance.constant_rate_turn import ConstantRateTurn, ConstantRateTurnParams
from dropsim.gnc.guidance.params import GuidanceParams, PatternParams
from dropsim.gnc.guidance.pattern import TRANSITIONS, PatternLaw, Transition
from dropsim.gnc.guidance.registry import (
    ENTRY_POINT_GROUP,
    GUIDANCE_LAWS,
    ResolvedLaw,
    entry_point_laws,
    guidance_law,
    resolve_law,
)
from dropsim.gnc.guidance.slegers2011 import Slegers2011
from dropsim.gnc.guidance.spiral import Spiral, SpiralParams

__all__ = [
    "ENTRY_POINT_GROUP",
    "GUIDANCE_LAWS",
    "PHASES",
    "TRANSITIONS",
    "ConstantRateTurn",
    "ConstantRateTurnParams",
    "GuidanceContext",
    "GuidanceEvent",
    "GuidanceLaw",
    "GuidanceOutput",
    "GuidanceParams",
    "PatternLaw",
    "PatternParams",
    "Phase",
    "ResolvedLaw",
    "Slegers2011",
    "Spiral",
    "SpiralParams",
    "TargetFrameState",
    "Transition",
    "TurnPlan",
    "entry_point_laws",
    "guidance_law",
    "resolve_law",
    "target_state",
]
