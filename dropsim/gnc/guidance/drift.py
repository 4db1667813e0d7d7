"""The ``forecast`` drift model: along-wind W predicted for an altitude band.

The paper evaluates eq. (7), (8), the IDVD turn and the FA point (34) with one wind, the
last estimate, as if it blew unchanged down to the ground. In a sheared or veering sounding
that wind is the one at the parafoil's altitude, not the one it will meet. The ``forecast``
drift model (``GuidanceParams.drift_model``) takes the shape of the forecast profile the
flight software is given and maps it onto the estimate: the complex ratio
``q = w_est / w_fc(h_est)`` of the estimated to the forecast wind (NED, as complex numbers
``north + i east``) at the altitude ``h_est`` the estimate belongs to scales and rotates the
whole profile, ``w(h) = q w_fc(h)``, so that a forecast wrong by a speed factor and a
rotation (the ``forecast.speed_scale`` and ``forecast.rotation_deg`` dispersions) is
corrected exactly. Below :data:`MIN_SCALED_FORECAST_MPS` of forecast speed at ``h_est`` the
ratio means nothing and the profile is shifted instead, ``w(h) = w_fc(h) + w_est -
w_fc(h_est)``. A leg flown at the sink rate ``Vv`` from ``h_a`` to ``h_b`` meets the mean of
``w`` over that band (time and altitude are proportional); its along-axis part, in the
paper's sign, is the W of that leg. In a uniform profile every band's W is the estimate's.

See docs/model/guidance.md#drift-from-the-forecast for the derivation of the switch
distance and the approach time from these band winds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dropsim.gnc.forecast import WindForecast
from dropsim.gnc.guidance.base import TargetFrameState
from dropsim.gnc.guidance.common import MAX_TAILWIND_FRACTION

#: Forecast speed at the estimate's altitude below which the profile is shifted onto the
#: estimate rather than scaled and rotated [m/s].
MIN_SCALED_FORECAST_MPS = 1.0


@dataclass(frozen=True)
class ForecastDrift:
    """The forecast mapped onto one estimate (see the module's docstring).

    Attributes
    ----------
    forecast : WindForecast
    axis_north, axis_east : float
        The target frame's x axis, NED unit vector [-].
    ratio : complex
        ``q``, applied to the forecast (1 when the profile is shifted) [-].
    shift_ned : complex
        The shift added to the forecast, ``north + i east`` [m/s] (``0`` when scaled).
    Vh_mps : float
        The estimated airspeed, for the tailwind limit [m/s].
    """

    forecast: WindForecast
    axis_north: float
    axis_east: float
    ratio: complex
    shift_ned: complex
    Vh_mps: float

    def band_wind_mps(self, low_m: float, high_m: float) -> float:
        """W of a leg flown between two altitudes (paper's sign, the tailwind limited as
        :func:`~dropsim.gnc.guidance.common.planning_wind_mps` limits it) [m/s]."""
        n, e = self.forecast.mean_ned_mps(low_m, high_m)
        w = self.ratio * complex(n, e) + self.shift_ned
        W = -(self.axis_north * w.real + self.axis_east * w.imag)
        return min(W, MAX_TAILWIND_FRACTION * self.Vh_mps)


def forecast_drift(
    forecast: WindForecast,
    s: TargetFrameState,
    *,
    chi_rad: float,
    side: int,
    estimate_altitude_m: float,
) -> ForecastDrift:
    """The forecast mapped onto the wind estimate of ``s``.

    Parameters
    ----------
    forecast : WindForecast
    s : TargetFrameState
        The estimate as the pattern sees it (mirrored when ``side`` is -1).
    chi_rad : float
        Heading of the target frame's x axis, clockwise from north [rad].
    side : {1, -1}
        The pattern's side (-1: ``s`` is mirrored about the x axis).
    estimate_altitude_m : float
        Altitude the wind estimate belongs to: the current one, or where navigation's air
        data were frozen [m].
    """
    c, sn = math.cos(chi_rad), math.sin(chi_rad)
    along, cross = -s.W_mps, side * s.W_cross_mps  # the estimate, unmirrored frame
    est = complex(c * along - sn * cross, sn * along + c * cross)
    fn, fe = forecast.at_ned_mps(estimate_altitude_m)
    fc = complex(fn, fe)
    if abs(fc) >= MIN_SCALED_FORECAST_MPS:
        ratio, shift = est / fc, 0j
    else:
        ratio, shift = 1.0 + 0j, est - fc
    return ForecastDrift(
        forecast=forecast,
        axis_north=c,
        axis_east=sn,
        ratio=ratio,
        shift_ned=shift,
        Vh_mps=s.Vh_mps,
    )
