"""The parafoil's computer: navigation, guidance and control behind one call per sample.

It sees measurements and returns a brake command; it never sees the truth.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.base import GuidanceLaw, GuidanceOutput
from dropsim.gnc.mpc import MpcController
from dropsim.gnc.navigation import Estimate, Navigator

FloatArray = NDArray[np.float64]


class FlightSoftware:
    """Navigation -> guidance -> MPC, run once per control period.

    Parameters
    ----------
    navigator : Navigator
    guidance : GuidanceLaw
        Any law meeting the guidance protocol (docs/model/guidance-laws.md).
    controller : MpcController
        Its horizon must equal the guidance context's ``horizon_steps``.

    The wind, Vh and Vv estimates are held from the first sample at which the law's output
    asks for it (``GuidanceOutput.freeze_air_data``) on.
    """

    def __init__(
        self,
        navigator: Navigator,
        guidance: GuidanceLaw,
        controller: MpcController,
    ) -> None:
        self.navigator = navigator
        self.guidance = guidance
        self.controller = controller
        self._x4 = np.zeros(4)
        self.last_estimate: Estimate | None = None
        self.last_output: GuidanceOutput | None = None

    def step(self, time_s: float, measurement: FloatArray) -> float:
        """One sample: returns the brake command delta_a / d in [-1, 1]."""
        est = self.navigator.update(time_s, measurement)
        out = self.guidance.update(est)
        if out.freeze_air_data and not self.navigator.air_data_frozen:
            self.navigator.freeze_air_data()
        x4 = self._x4
        x4[0] = est.euler_rad[0]
        x4[1] = est.euler_rad[2]
        x4[2] = est.rate_body_radps[0]
        x4[3] = est.rate_body_radps[2]
        self.last_estimate = est
        self.last_output = out
        return self.controller.brake_command(x4, out.heading_refs_rad)
