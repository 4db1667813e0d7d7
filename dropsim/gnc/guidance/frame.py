"""Orientation of the target frame (``frame`` option of the pattern).

``"assumed"`` keeps the assumed wind heading; ``"estimated_wind"`` follows the direction of
the low-passed wind estimate once the estimate has converged (before that, and below
``_MIN_WIND_FOR_FRAME_MPS``, the assumed heading; an estimate that loses its convergence, or
a low-passed wind that drops below it, holds the frame where it was). The caller updates it
only during energy management and holds it from the exit on.

The low-pass matters: the box lies ~500 m from the target, so a frame rotation of 1 deg moves
its legs by ~9 m, and the sample-to-sample noise of the estimated direction would otherwise
reach the heading command through the cross-track law.

Memory: :class:`FrameMemory`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dropsim.gnc.navigation import Estimate

# Below this estimated wind speed its direction is too uncertain to orient the frame [m/s].
_MIN_WIND_FOR_FRAME_MPS = 1.0
# Time constant of the low-pass of the wind estimate that orients the frame [s].
_FRAME_TIME_CONSTANT_S = 20.0


@dataclass(frozen=True)
class FrameMemory:
    """The frame heading [rad] and the low-passed wind estimate (north, east) [m/s]
    (``None`` until the estimate has converged)."""

    heading_rad: float
    wind_lp_ned_mps: tuple[float, float] | None = None


def frame_heading(
    est: Estimate, mem: FrameMemory, *, estimated_wind: bool, dt_s: float
) -> FrameMemory:
    """The frame after this sample (``estimated_wind``: the option is on; the memory starts
    at the assumed heading)."""
    if not estimated_wind or not est.wind_converged:  # hold the frame as it is
        return mem
    wn, we = float(est.wind_ned_mps[0]), float(est.wind_ned_mps[1])
    if mem.wind_lp_ned_mps is None:
        lp = (wn, we)
    else:
        a = min(1.0, dt_s / _FRAME_TIME_CONSTANT_S)
        n0, e0 = mem.wind_lp_ned_mps
        lp = (n0 + a * (wn - n0), e0 + a * (we - e0))
    if math.hypot(*lp) < _MIN_WIND_FOR_FRAME_MPS:
        return FrameMemory(mem.heading_rad, lp)
    return FrameMemory(math.atan2(lp[1], lp[0]), lp)
