"""The ``spiral`` baseline: the simple strategy of fielded systems (Onyx, Screamer).

Section 1 of the paper: "homing takes the system to the target, energy management is a
spiral around the target ..., followed by terminal guidance as a straight path near the
ground. In theory, this simple strategy limits the error to the spiral radius", but it "is
limited to the case where wind speed is significantly less than airspeed".

Phases:

* **homing** (:data:`Phase.HOMING`): the air heading whose ground track points at the
  target (the wind triangle with the estimated wind), until within the spiral radius ``r``;
* **spiral** (:data:`Phase.ENERGY_MANAGEMENT`): a clockwise circle of radius ``r`` over the
  target, held over the ground: the ground course is the circle's tangent turned inwards by
  ``atan((d - r) / r)`` at distance ``d``, flown with the wind triangle; the references
  over the MPC's horizon turn at the circle's rate ``Vg / r``;
* **final approach** (:data:`Phase.FINAL_APPROACH`): from the approach altitude ``h_fa``
  down, the line from where it is to the target, followed with the cross-track law of the
  pattern's homing (docs/model/guidance-laws.md#spiral).

With the default ``h_fa = r Vv / Vh`` (still air: the glide from the circle to the target
ends at the ground) the miss in calm air is at most ``r`` plus the circle's tracking error
and the inward turn's shortfall. In a wind the final leg's ground speed is ``Vh -+ W``, so it
lands short or long by about ``W h_fa / Vv``, and once ``W`` nears ``Vh`` it cannot hold the
circle at all: the paper's point. It never freezes navigation's air data (the circle keeps
the wind fit well conditioned) and has no TIP; a ``start="tip"`` run is flown as a release
from that point.

Memory: the phase, the final line's direction and the spiral radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from dropsim.errors import ParameterError
from dropsim.frames import wrap_angle
from dropsim.gnc.guidance.base import (
    FloatArray,
    GuidanceContext,
    GuidanceEvent,
    GuidanceOutput,
    Phase,
    TargetFrameState,
    target_state,
)
from dropsim.gnc.guidance.common import RAMP_TURN_ABOVE_RAD, follow_line
from dropsim.gnc.navigation import Estimate


@dataclass(frozen=True, kw_only=True)
class SpiralParams:
    """Parameters of the ``spiral`` law.

    Attributes
    ----------
    spiral_radius_m : float or None
        ``r``, the radius of the circle over the target [m]. ``None`` (default): from the
        vehicle, ``2 Vh / max_turn_rate`` with the Vh navigation starts from: the smallest
        circle it can hold over the ground in a wind up to its airspeed (ground speed
        ``2 Vh`` on the downwind side); 38 m for the paper's system (Vh = 6.63 m/s,
        20 deg/s), the paper's R = 37.5 m.
    approach_altitude_m : float or None
        ``h_fa``, the altitude at which the straight final approach begins [m]. ``None``
        (default): ``r Vv / Vh`` from the current estimates, the still-air glide over one
        radius (20 m for the paper's system), so that in calm air the final reaches the
        target as it reaches the ground.
    max_turn_rate_radps : float
        The vehicle's usable turn rate [rad/s]: it sets the default radius and the rate of
        the ramped turns into the circle and onto the final (the paper's psidot_max,
        20 deg/s).
    """

    spiral_radius_m: float | None = None
    approach_altitude_m: float | None = None
    max_turn_rate_radps: float = math.radians(20.0)

    def __post_init__(self) -> None:
        for name in ("spiral_radius_m", "approach_altitude_m"):
            value = getattr(self, name)
            if value is not None and not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, f"expected a finite number > 0 or None, got {value!r}")
        rate = self.max_turn_rate_radps
        if not (math.isfinite(rate) and rate > 0.0):
            raise ParameterError(
                "max_turn_rate_radps", f"expected a finite number > 0, got {rate!r}"
            )


def course_heading(s: TargetFrameState, course_rad: float) -> float:
    """The air heading whose ground track is ``course_rad`` in the estimated wind (the wind
    triangle; a cross wind above the airspeed gets the largest crab, 90 deg) [rad]."""
    wx, wy = -s.W_mps, s.W_cross_mps  # the air's velocity in the target frame
    w_perp = -wx * math.sin(course_rad) + wy * math.cos(course_rad)
    sin_crab = -w_perp / max(s.Vh_mps, 0.1)
    return course_rad + math.asin(max(-1.0, min(1.0, sin_crab)))


def spiral_course_rad(s: TargetFrameState, radius_m: float) -> float:
    """Ground course of the clockwise circle of radius ``radius_m`` over the target: the
    tangent, turned inwards by ``atan((d - r) / r)`` [rad]."""
    d = math.hypot(s.x_m, s.y_m)
    bearing = math.atan2(s.y_m, s.x_m)  # of the parafoil, seen from the target
    return bearing + 0.5 * math.pi + math.atan((d - radius_m) / radius_m)


def ground_speed_mps(s: TargetFrameState, heading_rad: float) -> float:
    """Ground speed flying ``heading_rad`` in the estimated wind [m/s]."""
    return math.hypot(
        -s.W_mps + s.Vh_mps * math.cos(heading_rad),
        s.W_cross_mps + s.Vh_mps * math.sin(heading_rad),
    )


class Spiral:
    """Homing to the target, a spiral over it, a straight final (see the module)."""

    Params: ClassVar[type[SpiralParams]] = SpiralParams

    def __init__(self, params: SpiralParams, context: GuidanceContext) -> None:
        if not isinstance(params, SpiralParams):
            raise TypeError(f"params: expected SpiralParams, got {type(params).__name__}")
        self.params = params
        self.context = context
        self._chi = context.assumed_wind_towards_rad
        self._offsets = context.horizon_offsets_s
        self.phase = Phase.HOMING
        self._radius = params.spiral_radius_m
        self._fa_course = 0.0

    def _approach_altitude_m(self, s: TargetFrameState, radius_m: float) -> float:
        if self.params.approach_altitude_m is not None:
            return self.params.approach_altitude_m
        return radius_m * s.Vv_mps / max(s.Vh_mps, 0.1)

    def update(self, est: Estimate) -> GuidanceOutput:
        """Advance by one sample: homing, spiral, final approach."""
        ctx = self.context
        s = target_state(
            est,
            target_north_m=ctx.target_north_m,
            target_east_m=ctx.target_east_m,
            chi_rad=self._chi,
        )
        if self._radius is None:
            self._radius = 2.0 * max(s.Vh_mps, 0.1) / self.params.max_turn_rate_radps
        r = self._radius
        events: list[GuidanceEvent] = []
        if self.phase is Phase.HOMING and math.hypot(s.x_m, s.y_m) <= r:
            self.phase = Phase.ENERGY_MANAGEMENT
        if self.phase is not Phase.FINAL_APPROACH and -s.z_m <= self._approach_altitude_m(s, r):
            if self.phase is Phase.ENERGY_MANAGEMENT:
                events.append(GuidanceEvent("em_exit", s.time_s))
            events.append(GuidanceEvent("fa_start", s.time_s))
            self.phase = Phase.FINAL_APPROACH
            self._fa_course = math.atan2(-s.y_m, -s.x_m)  # the line to the target
        if self.phase is Phase.HOMING:
            psi = self._continued(s, course_heading(s, math.atan2(-s.y_m, -s.x_m)))
            refs = self._ramped(s, psi)
        elif self.phase is Phase.ENERGY_MANAGEMENT:
            psi = self._continued(s, course_heading(s, spiral_course_rad(s, r)))
            if abs(psi - s.psi_rad) > RAMP_TURN_ABOVE_RAD:
                refs = self._ramped(s, psi)
            else:  # the circle's own turn rate over the horizon, clockwise
                rate = ground_speed_mps(s, psi) / r
                refs = psi + rate * self._offsets
        else:
            refs = self._ramped(s, follow_line(s, self._fa_course, 0.0))
        return GuidanceOutput(
            heading_refs_rad=refs + self._chi,
            phase=self.phase,
            frame_heading_rad=self._chi,
            events=tuple(events),
        )

    @staticmethod
    def _continued(s: TargetFrameState, psi_rad: float) -> float:
        return s.psi_rad + float(wrap_angle(psi_rad - s.psi_rad))

    def _ramped(self, s: TargetFrameState, psi_rad: float) -> FloatArray:
        """References to ``psi_rad`` (continued from the current heading): a turn at the
        vehicle's usable rate when the change exceeds 90 deg, else held."""
        change = psi_rad - s.psi_rad
        if abs(change) <= RAMP_TURN_ABOVE_RAD:
            return np.full(self._offsets.shape, psi_rad)
        step = np.minimum(self.params.max_turn_rate_radps * self._offsets, abs(change))
        return s.psi_rad + math.copysign(1.0, change) * step
