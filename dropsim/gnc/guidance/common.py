"""Path-following pieces the phase laws share (target frame, headings in [rad]).

Path following (energy management and homing, left open by the paper) is a cross-track
velocity law: to follow a line of direction ``chi`` with signed cross-track error ``e``, the
heading is ``chi + delta`` with ``Vh sin(delta) + W_perp = -e / tau``, ``|delta|`` limited
to 60 deg. It uses the estimated wind, so it crabs correctly and still points upwind when the
wind exceeds the airspeed (the parafoil then holds into the wind and drifts back slowly).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dropsim.frames import wrap_angle
from dropsim.gnc.guidance.base import TargetFrameState

FloatArray = NDArray[np.float64]

# Path following: the ground velocity across the line is driven to -e / tau.
CROSS_TRACK_TIME_CONSTANT_S = 6.0
# Largest intercept angle of a line (the heading offset from the line's direction).
MAX_INTERCEPT_RAD = math.radians(60.0)
# Guidance never plans with a tailwind along the assumed wind axis (W > 0 in the paper's
# sign) beyond this fraction of Vh, where eq. (7)-(9) lose meaning (Vh - W -> 0).
MAX_TAILWIND_FRACTION = 0.5
# A heading change larger than this is flown as a turn at Vh / R (a ramped reference) in a
# chosen direction, rather than left to the MPC's shortest-way wrap.
RAMP_TURN_ABOVE_RAD = math.radians(90.0)


def planning_wind_mps(s: TargetFrameState) -> float:
    """The along-axis wind W the pattern's equations are evaluated with [m/s]: the estimate,
    with a tailwind limited to ``MAX_TAILWIND_FRACTION Vh``."""
    return min(s.W_mps, MAX_TAILWIND_FRACTION * s.Vh_mps)


def line_heading(s: TargetFrameState, direction_rad: float, offset_m: float) -> float:
    """Heading (target frame) that follows the line through ``y = offset_m`` along x in
    ``direction_rad`` (0 downwind or pi upwind) [rad]."""
    c, sn = math.cos(direction_rad), math.sin(direction_rad)
    # cross-track error, positive to the right of the direction of travel
    e = -s.x_m * sn + (s.y_m - offset_m) * c
    w_par_x, w_par_y = -s.W_mps, s.W_cross_mps
    w_perp = -w_par_x * sn + w_par_y * c
    sin_delta = (-e / CROSS_TRACK_TIME_CONSTANT_S - w_perp) / max(s.Vh_mps, 0.1)
    lim = math.sin(MAX_INTERCEPT_RAD)
    return direction_rad + math.asin(max(-lim, min(lim, sin_delta)))


def follow_line(s: TargetFrameState, direction_rad: float, offset_m: float) -> float:
    """:func:`line_heading`, continued from the current heading (unwrapped) [rad]."""
    psi = line_heading(s, direction_rad, offset_m)
    return s.psi_rad + float(wrap_angle(psi - s.psi_rad))


def turn_refs(
    s: TargetFrameState,
    heading_rad: float,
    direction: int,
    turn_radius_m: float,
    offsets_s: FloatArray,
) -> FloatArray:
    """Headings turning at ``Vh / R`` in ``direction`` (+1 right, -1 left) from the current
    heading, never past ``heading_rad`` (target frame), at the times ``offsets_s`` after
    now [rad]."""
    rate = max(s.Vh_mps, 1.0) / turn_radius_m
    remaining = (direction * (heading_rad - s.psi_rad)) % (2.0 * math.pi)
    ramp = np.minimum(rate * offsets_s, remaining)
    return s.psi_rad + direction * ramp
