"""Final approach: into the wind along ``y = 0`` towards the target.

The cross-track law ``y_dot = -Vh sin(delta) + W_cross = -y / tau`` with a 3 s time constant
sets the offset ``delta`` of the heading ``psi = -pi + delta`` from into-the-wind, with
``|delta| <= 45 deg``; it works flying backwards (a wind above the airspeed, Fig. 8).
Memoryless.

References
----------
Slegers & Yakimenko (2011), section 2 (final approach into the wind).
"""

from __future__ import annotations

import math

from dropsim.frames import wrap_angle
from dropsim.gnc.guidance.base import TargetFrameState

_FA_CROSS_TRACK_TIME_CONSTANT_S = 3.0
_FA_MAX_OFFSET_RAD = math.radians(45.0)


def fa_offset_rad(s: TargetFrameState) -> float:
    """Offset delta of the final approach's heading ``psi = -pi + delta`` [rad]."""
    sin_delta = (s.y_m / _FA_CROSS_TRACK_TIME_CONSTANT_S + s.W_cross_mps) / max(s.Vh_mps, 0.1)
    lim = math.sin(_FA_MAX_OFFSET_RAD)
    return math.asin(max(-lim, min(lim, sin_delta)))


def final_approach(s: TargetFrameState) -> float:
    """Heading of the final approach, target frame, continued from the current one [rad]."""
    psi = -math.pi + fa_offset_rad(s)
    return s.psi_rad + float(wrap_angle(psi - s.psi_rad))
