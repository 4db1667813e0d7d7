"""The ``unguided`` law: no guidance and no control, the canopy as released.

The flight software commands zero asymmetric brake at every sample
(:attr:`~dropsim.gnc.guidance.base.GuidanceOutput.brake_command`), so the MPC is not used:
the parafoil glides at trim on its release heading and drifts with the wind. It is the
comparison of ``dropsim plan``'s unguided footprint (docs/guide/plan.md#the-unguided-footprint):
the release points from which a canopy without a guidance unit lands within the radius.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dropsim.gnc.guidance.base import GuidanceContext, GuidanceOutput, Phase
from dropsim.gnc.navigation import Estimate


@dataclass(frozen=True, kw_only=True)
class UnguidedParams:
    """The ``unguided`` law has no parameters."""


class Unguided:
    """Zero brake at every sample (parameters: :class:`UnguidedParams`)."""

    Params: ClassVar[type[UnguidedParams]] = UnguidedParams

    def __init__(self, params: UnguidedParams, context: GuidanceContext) -> None:
        self.params = params
        self.context = context

    def update(self, est: Estimate) -> GuidanceOutput:
        """Hold the estimated heading as the (unused) reference and command no brake."""
        psi = float(est.euler_rad[2])
        refs = np.full(self.context.horizon_steps, psi)
        return GuidanceOutput(
            heading_refs_rad=refs,
            phase=Phase.UNGUIDED,
            frame_heading_rad=self.context.assumed_wind_towards_rad,
            brake_command=0.0,
        )
