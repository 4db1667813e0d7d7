"""The deployment: from the aircraft's release to a flying canopy.

A CARP is where the aircraft releases, not where guided flight begins. Between the two the
system decelerates from the aircraft's airspeed to the canopy's glide while the canopy opens,
drifts with the wind and loses height. The model is deliberately simple and parameterised
(docs/guide/plan.md#release-and-deployment): over the opening time the horizontal airspeed
falls linearly from the aircraft's to the canopy's trim ``Vh``, along the release heading (the
aircraft's), so the forward throw is their mean times the opening time; the air moves the
system by the wind at the release altitude times the opening time; the altitude lost is a
given number. Guided flight (and the drop's clock) starts at the end of the opening, at trim,
on the release heading. It is part of the truth: the flight software starts from what its
sensors then say.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dropsim.errors import ParameterError


@dataclass(frozen=True, kw_only=True)
class Deployment:
    """The opening of the canopy after release (scenario section ``deployment``).

    Attributes
    ----------
    aircraft_speed_mps : float
        The aircraft's true airspeed at release [m/s], along the release heading.
    opening_time_s : float
        From release to a flying canopy [s].
    altitude_loss_m : float
        Height lost during the opening [m].
    """

    aircraft_speed_mps: float = 40.0
    opening_time_s: float = 3.0
    altitude_loss_m: float = 30.0

    def __post_init__(self) -> None:
        for name, top in (
            ("aircraft_speed_mps", 200.0),
            ("opening_time_s", 60.0),
            ("altitude_loss_m", 1000.0),
        ):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ParameterError(name, f"expected a number, got {v!r}")
            if not (math.isfinite(v) and 0.0 <= v <= top):
                raise ParameterError(name, f"expected 0 to {top:g}, got {v!r}")

    def displacement(
        self, heading_rad: float, wind_north_mps: float, wind_east_mps: float, trim_vh_mps: float
    ) -> tuple[float, float, float]:
        """Where the canopy flies from, relative to the release: north, east [m] and the
        altitude lost [m].

        Parameters
        ----------
        heading_rad : float
            Release heading (the aircraft's) [rad].
        wind_north_mps, wind_east_mps : float
            Wind at the release altitude, NED [m/s].
        trim_vh_mps : float
            The canopy's horizontal airspeed at trim [m/s].
        """
        t = self.opening_time_s
        throw = 0.5 * (self.aircraft_speed_mps + trim_vh_mps) * t
        north = throw * math.cos(heading_rad) + wind_north_mps * t
        east = throw * math.sin(heading_rad) + wind_east_mps * t
        return north, east, self.altitude_loss_m
