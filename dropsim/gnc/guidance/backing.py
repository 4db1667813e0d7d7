"""The strong-wind option ``strong_wind_approach="backing"`` (beyond the paper).

When the wind exceeds the airspeed and the parafoil, facing it, is already at or past its
TIP when homing would begin, or would drift past the target even holding straight into the
wind, it lands backwards from where it is, without a turn: facing the wind it sets its
drift, the ground speed ``-W - Vh cos(delta)``, with a heading offset ``delta`` of at most
90 deg so that the drift ends at the target when it reaches the ground, weaving to the side
the final approach's cross-track law asks for.

Memory: the side of the weave (+1 or -1).
"""

from __future__ import annotations

import math

from dropsim.frames import wrap_angle
from dropsim.gnc.guidance.base import TargetFrameState
from dropsim.gnc.guidance.final_approach import fa_offset_rad
from dropsim.gnc.guidance.params import PatternParams

# Only while facing the wind (within _BACKING_HEADING_RAD of psi = -pi); from energy
# management when holding would land within _BACKING_MARGIN_M of the target or beyond [m];
# heading offset up to _BACKING_MAX_OFFSET_RAD; the weave changes side past
# _BACKING_SIDE_SWITCH_RAD.
_BACKING_HEADING_RAD = math.radians(45.0)
_BACKING_MARGIN_M = 10.0
_BACKING_MAX_OFFSET_RAD = math.radians(90.0)
_BACKING_SIDE_SWITCH_RAD = math.radians(10.0)


def backing_due(s: TargetFrameState, p: PatternParams, *, past_tip: bool) -> bool:
    """The backing approach is due: the option is on, the wind exceeds the airspeed, the
    parafoil faces it, and either its TIP is already at or behind it (``past_tip``) or
    holding straight into the wind to the ground would carry it to within
    ``_BACKING_MARGIN_M`` of the target or beyond."""
    if p.strong_wind_approach != "backing":
        return False
    back_mps = -s.W_mps - s.Vh_mps  # drift towards +x while facing the wind
    if back_mps <= 0.0 or abs(s.psi_rad) < math.pi - _BACKING_HEADING_RAD:
        return False
    if past_tip:
        return True
    return s.x_m + back_mps * (-s.z_m / s.Vv_mps) >= -_BACKING_MARGIN_M


def backing_approach(s: TargetFrameState, side: int, dt_s: float) -> tuple[float, int]:
    """(heading of the backing approach, target frame [rad]; the new weave side)."""
    t_left = max(-s.z_m / s.Vv_mps, dt_s)
    need_mps = -s.x_m / t_left  # the drift towards +x that ends at the target
    cos_along = (-s.W_mps - need_mps) / max(s.Vh_mps, 0.1)
    along = math.acos(max(math.cos(_BACKING_MAX_OFFSET_RAD), min(1.0, cos_along)))
    # The final approach's cross-track law gives the lateral offset it wants; the drift
    # needs |delta| >= along on one side or the other. The side changes only when the
    # lateral law asks for the other one by more than _BACKING_SIDE_SWITCH_RAD, so the
    # parafoil weaves gently instead of flipping its heading every sample.
    d_lat = fa_offset_rad(s)
    if d_lat * side < -_BACKING_SIDE_SWITCH_RAD:
        side = -side
    if d_lat * side >= 0.0:
        delta = side * max(along, abs(d_lat))
    else:
        delta = side * along
    return s.psi_rad + float(wrap_angle(-math.pi + delta - s.psi_rad)), side
