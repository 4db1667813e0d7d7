"""A guidance law from outside dropsim's built-ins (no compiled twin): it holds the
estimated heading, the MPC tracking it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dropsim.gnc.guidance import GuidanceContext, GuidanceOutput
from dropsim.gnc.guidance.base import Phase
from dropsim.gnc.navigation import Estimate


@dataclass(frozen=True, kw_only=True)
class HoldHeadingParams:
    """No parameters."""


class HoldHeading:
    """Hold the estimated heading (a plug-in law for the engine tests)."""

    Params: ClassVar[type[HoldHeadingParams]] = HoldHeadingParams

    def __init__(self, params: HoldHeadingParams, context: GuidanceContext) -> None:
        self.context = context

    def update(self, est: Estimate) -> GuidanceOutput:
        """The current heading over the whole horizon."""
        refs = np.full(self.context.horizon_steps, float(est.euler_rad[2]))
        return GuidanceOutput(heading_refs_rad=refs, phase=Phase.HOMING, frame_heading_rad=0.0)
