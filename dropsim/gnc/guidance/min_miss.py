"""The unreachable-target option ``unreachable_target="min_miss"`` (beyond the paper).

The points the parafoil can still land on form a disc of radius ``Vh t_go`` about where the
wind alone would carry it, ``p + W t_go`` (``t_go = h / Vv``). When, by the converged wind
estimate, the target has lain outside it for ``REACH_CONFIRM_S`` by more than a margin,
``max(REACH_MARGIN_M, REACH_WIND_ERROR_MPS t_go)`` (so that an error in the wind estimate
does not make it give up on a target it can reach), the law flies the air heading towards
``D = target - p - W t_go``, which in a constant wind lands at the point of the disc closest
to the target, ``|D| - Vh t_go`` short (the gap stays constant while it does so). If the
target comes within reach again by ``REACH_MARGIN_M`` (a changing wind) the pattern resumes.
Between the disc's edge and that, it burns off the excess reach, turning off the direct
heading by up to 90 deg over ``_REACH_BURN_SCALE_M`` of it.

Memory: :class:`ReachMemory`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from dropsim.frames import wrap_angle
from dropsim.gnc.guidance.base import FloatArray, TargetFrameState
from dropsim.gnc.guidance.common import RAMP_TURN_ABOVE_RAD, turn_refs

# 0.15 m/s is what an error of that size in the wind estimate moves the disc by: a freshly
# converged or gust-disturbed estimate must not make the law give up on a target it can
# reach; it was chosen among 0, 0.1, 0.15 and 0.3 on 1,000 adaptive drops of root seed 1,
# calm and gusty, not on the CI seed.
REACH_CONFIRM_S = 5.0
REACH_MARGIN_M = 30.0
REACH_WIND_ERROR_MPS = 0.15
_REACH_BURN_SCALE_M = 10.0


@dataclass(frozen=True)
class ReachMemory:
    """Since when the target has been out of reach [s] (``None``: it is within reach)."""

    unreachable_since_s: float | None = None


def reach_gap_m(s: TargetFrameState) -> tuple[float, float, float]:
    """(|D| - Vh t_go [m], heading of D in the target frame [rad], t_go [s]): how far
    outside the reachable disc the target is (negative: inside), the air heading that closes
    on it and the time to the ground."""
    t_go = max(-s.z_m / max(s.Vv_mps, 0.1), 0.0)
    dx = -s.x_m + s.W_mps * t_go  # the wind along +x is -W
    dy = -s.y_m - s.W_cross_mps * t_go
    return math.hypot(dx, dy) - s.Vh_mps * t_go, math.atan2(dy, dx), t_go


def give_up(s: TargetFrameState, mem: ReachMemory) -> tuple[bool, ReachMemory]:
    """While flying the pattern: (the target has stayed out of reach long enough, new
    memory)."""
    gap, _, t_go = reach_gap_m(s)
    if gap <= max(REACH_MARGIN_M, REACH_WIND_ERROR_MPS * t_go):
        return False, ReachMemory(None)
    since = s.time_s if mem.unreachable_since_s is None else mem.unreachable_since_s
    return s.time_s - since >= REACH_CONFIRM_S - 1e-9, ReachMemory(since)


def within_reach_again(s: TargetFrameState) -> bool:
    """While flying min-miss: the target is back inside the disc by ``REACH_MARGIN_M``."""
    return reach_gap_m(s)[0] < -REACH_MARGIN_M


def min_miss(
    s: TargetFrameState, turn_radius_m: float, offsets_s: FloatArray
) -> float | FloatArray:
    """Heading(s) of the min-miss flight, target frame [rad]."""
    gap, psi_d, _ = reach_gap_m(s)
    if gap < 0.0:
        # Inside the disc by less than the resume margin: flying straight at D would
        # overshoot by -gap. Turning off D by delta shrinks the reach faster than D,
        # by Vh (1 - cos delta); delta goes to 0 as the gap closes.
        side = 1.0 if float(wrap_angle(s.psi_rad - psi_d)) >= 0.0 else -1.0
        psi_d += side * 0.5 * math.pi * min(1.0, -gap / _REACH_BURN_SCALE_M)
    change = float(wrap_angle(psi_d - s.psi_rad))
    if abs(change) > RAMP_TURN_ABOVE_RAD:
        direction: Literal[1, -1] = 1 if change > 0.0 else -1
        return turn_refs(s, psi_d, direction, turn_radius_m, offsets_s)
    return s.psi_rad + change
