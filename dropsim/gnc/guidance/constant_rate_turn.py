"""The ``constant_rate_turn`` baseline: the paper's pattern with a constant-rate final turn.

Energy management, homing and the final approach are those of the ``slegers2011`` law; the
final turn is flown at the constant rate ``Vh / R`` from the TIP heading to into-the-wind
(-pi, a left turn), which is the turn eq. (5)-(7) assume when they place the TIP, instead
of the optimal IDVD turn. It is the comparison of the paper's Fig. 5: in a constant wind,
with the estimates exact, it reaches the FA point of eq. (7) on time; it has no update, so
what the pattern did not foresee (a wind change, a late TIP) stays in the miss.

Memory: the time and heading of the TIP and the turn's duration.

References
----------
Slegers & Yakimenko (2011), eq. (3)-(7) and Fig. 5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dropsim import _fixed_order
from dropsim.gnc import idvd
from dropsim.gnc.guidance.base import FloatArray, GuidanceContext, TargetFrameState
from dropsim.gnc.guidance.params import PatternParams, _require_nonnegative
from dropsim.gnc.guidance.pattern import PatternLaw

# Nodes of the planned turn published for plots.
_PLAN_NODES = 25


@dataclass(frozen=True, kw_only=True)
class ConstantRateTurnParams(PatternParams):
    """The ``constant_rate_turn`` law: the pattern's parameters (the turn's radius is
    ``turn_radius_m``) and the turn-entry lead of eq. (33), which the paper applies to the
    yaw command of its turn to make up for the lag of the turn's entry; it is a tracking aid,
    not part of the IDVD optimisation, so the baseline keeps it and the comparison is between
    the turns themselves.

    Attributes
    ----------
    entry_lead_time_s : float
        tpre of eq. (33): how long after the TIP the yaw command is led [s].
    entry_lead_gain : float
        Kturn of eq. (33) [-].
    """

    entry_lead_time_s: float = 6.0
    entry_lead_gain: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _require_nonnegative(self, "entry_lead_time_s", "entry_lead_gain")


class ConstantRateTurn(PatternLaw):
    """The paper's pattern with the final turn at ``Vh / R`` (parameters:
    :class:`ConstantRateTurnParams`)."""

    Params: ClassVar[type[ConstantRateTurnParams]] = ConstantRateTurnParams

    def __init__(self, params: ConstantRateTurnParams, context: GuidanceContext) -> None:
        super().__init__(params, context)
        self.params: ConstantRateTurnParams = params
        self._t0 = 0.0
        self._psi0 = 0.0
        self._rate = 0.0
        self._duration = 0.0

    def start_final_turn(self, s: TargetFrameState) -> None:
        R = self.params.turn_radius_m
        self._t0 = s.time_s
        self._psi0 = s.psi_rad
        self._rate = max(s.Vh_mps, 1.0) / R  # eq. (3)
        turn = (s.psi_rad + math.pi) % (2.0 * math.pi)  # left, to -pi
        self._duration = turn / self._rate
        # The kinematic path of eq. (1)-(3) at the constant rate, for plots.
        t = np.linspace(0.0, self._duration, _PLAN_NODES)
        psi = self._psi0 - self._rate * t
        k = s.Vh_mps / self._rate
        sin_psi = _fixed_order.elementwise(math.sin, psi)  # the C library's, not numpy's
        cos_psi = _fixed_order.elementwise(math.cos, psi)
        x = s.x_m - s.W_mps * t - k * (sin_psi - math.sin(self._psi0))
        y = s.y_m + k * (cos_psi - math.cos(self._psi0))
        self.publish_plan(s, x, y)

    def final_turn_refs(self, s: TargetFrameState) -> FloatArray:
        elapsed = s.time_s + self._offsets - self._t0
        psi = self._psi0 - self._rate * np.minimum(elapsed, self._duration)
        p = self.params
        lead = idvd.turn_entry_lead_rad(s.Vh_mps, p.turn_radius_m, p.entry_lead_gain)
        psi = psi - np.where(elapsed < p.entry_lead_time_s, lead, 0.0)  # eq. (33)
        # keep the reference continuous with the current heading
        refs: FloatArray = psi + 2.0 * math.pi * round((s.psi_rad - psi[0]) / (2.0 * math.pi))
        return refs

    def final_turn_done(self, s: TargetFrameState) -> bool:
        return s.time_s - self._t0 >= self._duration
