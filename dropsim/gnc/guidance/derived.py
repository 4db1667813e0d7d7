"""The pattern's geometry derived from the vehicle and the forecast (docs/model/guidance.md).

When a scenario leaves the pattern's four values out, they follow from the kinematics of the
pattern (:func:`derive_pattern`):

* ``turn_radius_m``: one of the vehicle's steady turns at :data:`TURN_BRAKE_FRACTIONS` of
  full brake (:func:`choose_pattern`): in a wind below the TIP stronger than
  :data:`WINDY_TIP_SHARE` of Vh the tightest that turns at :data:`MAX_TURN_RATE_RADPS` or
  slower (the TIP-to-ground phase, flown on the wind estimated at the TIP, lasts in
  proportion to the radius); else the lightest that turns at :data:`MIN_TURN_RATE_RADPS` or
  faster and whose box exit is at most :data:`EXIT_SHARE_OF_RELEASE` of the release;
* ``cycle_distance_m``: :data:`CYCLE_TURN_RADII` turn radii (the paper's 125 m box for its
  37.5 m turn);
* ``away_distance_m``: the TIP's distance upwind of the target (eq. 5 in the forecast wind
  near the ground) plus the ground distance the way back covers in :data:`HOMING_TIME_S`
  plus one final-turn time, flown down the forecast profile: the shortest way back that
  turns out of the box and settles on the homing line;
* ``approach_time_s``: :data:`APPROACH_TURN_RADII` turn radii at Vh (the margin, the
  approach that must be left at the TIP) plus the delay the forecast profile's shear puts on
  the way back from the box's far side, which the exit test of eq. (9) cannot see (it plans
  the whole way back with the wind at the exit altitude).

Plain floats and arrays (SI, the target frame of :mod:`dropsim.frames`); the forecast
profile comes as the signed along-axis wind ``W`` of eq. (2) (negative: towards +x) and the
cross-axis wind, tabulated against the altitude above the ground.

References
----------
Slegers & Yakimenko (2011), section 2 and eq. (5)-(9).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from dropsim.errors import ParameterError
from dropsim.gnc import analytic
from dropsim.gnc.guidance.common import CROSS_TRACK_TIME_CONSTANT_S, MAX_TAILWIND_FRACTION
from dropsim.gnc.idvd import IdvdSettings

#: The pattern values a scenario may leave to the vehicle, in the order they are derived.
DERIVED_GUIDANCE = ("turn_radius_m", "approach_time_s", "away_distance_m", "cycle_distance_m")
#: Brake fractions of the steady turns whose radius may be the planned turn radius, lightest
#: first (the paper's 37.5 m is its system's turn at about 0.36 of full brake,
#: docs/reference/vehicle.md; 0.7 at most keeps brake to steer the turn with).
TURN_BRAKE_FRACTIONS = (0.36, 0.5, 0.7)
#: Largest planned turn rate Vh / R in a wind (:data:`WINDY_TIP_SHARE`): the optimal final
#: turn's limit (the IDVD's psidot_max, 20 deg/s), so the planned final turn ``pi R / Vh`` is
#: one the turn can fly [rad/s].
MAX_TURN_RATE_RADPS = IdvdSettings().psidot_max_radps
#: Least planned turn rate Vh / R in a light wind: half the optimal final turn's limit, so the
#: turn has as much rate to add as it plans; the paper's system turns at 10.1 deg/s at 0.36
#: of full brake [rad/s].
MIN_TURN_RATE_RADPS = 0.5 * IdvdSettings().psidot_max_radps
#: In a light wind the box fits the release when its exit lies at most this share of the
#: release altitude up: a third of the descent or more is left to energy management, which
#: absorbs the release's and the forecast's errors.
EXIT_SHARE_OF_RELEASE = 2.0 / 3.0
#: The wind below the TIP is strong when it carries the parafoil more than one turn radius
#: during the TIP-to-ground phase, ``|W0| (pi + 4/3) R / Vh > R``: ``|W0| / Vh`` above
#: ``1 / (pi + 4/3)`` (0.22). Then the tightest turn; else the lightest that fits.
WINDY_TIP_SHARE = 1.0 / (math.pi + 4.0 / 3.0)
#: The approach left at the TIP, in turn radii at Vh (the paper: 7.5 s x 6.6 m/s = 1.33 x
#: 37.5 m): the margin the exit altitude keeps after the way back.
APPROACH_TURN_RADII = 4.0 / 3.0
#: Length of the box's legs in turn radii (the paper: 125 m for 37.5 m).
CYCLE_TURN_RADII = 125.0 / 37.5
#: Time the homing law needs, after the turn out of the box, to settle on the homing line:
#: three of its cross-track time constants (5 % of the error left) [s].
HOMING_TIME_S = 3.0 * CROSS_TRACK_TIME_CONSTANT_S
# Largest crosswind share of Vh the way back is computed with (a crab beyond it is no way),
# and the least ground speed it is computed with, as a share of Vh (so that it ends).
_MAX_CROSS_FRACTION = 0.9
_MIN_GROUND_SPEED_FRACTION = 0.25
# Integration step of the way back down the forecast profile [s].
_STEP_S = 0.5


@dataclass(frozen=True, kw_only=True)
class DerivedPattern:
    """The pattern's four values and the numbers they were derived from.

    Attributes
    ----------
    turn_radius_m, cycle_distance_m, away_distance_m, approach_time_s : float
        The derived values of :class:`~dropsim.gnc.guidance.PatternParams` [m, m, m, s].
    margin_approach_s : float
        The approach left at the TIP when the forecast is flown, the margin [s].
    shear_delay_s : float
        How much longer than eq. (9) plans the way back from the box's far side takes down
        the forecast profile (>= 0; added to the margin to give ``approach_time_s``) [s].
    tip_upwind_m : float
        The TIP's distance upwind of the target, eq. (5) in the wind near the ground [m]
        (negative: downwind).
    tip_wind_mps : float
        ``W0``: the mean along-axis forecast below the TIP, eq. (2)'s sign [m/s].
    exit_altitude_m : float
        Altitude of eq. (9)'s exit from the box's near side, planned with the forecast wind
        at that altitude [m].
    tip_altitude_m : float
        Altitude at which the forecast's way back reaches the TIP from the box's far side,
        ``Vv (Tturn + margin)`` when the margin holds [m].
    em_flown : bool
        Whether the release is above the exit altitude (else energy management is skipped).
    turn_brake : float
        Brake fraction of the steady turn of radius ``turn_radius_m`` (nan: not known here).
    """

    turn_radius_m: float
    cycle_distance_m: float
    away_distance_m: float
    approach_time_s: float
    margin_approach_s: float
    shear_delay_s: float
    tip_upwind_m: float
    tip_wind_mps: float
    exit_altitude_m: float
    tip_altitude_m: float
    em_flown: bool
    turn_brake: float = math.nan

    def reason(self) -> str:
        """One line saying where the values come from."""
        em = "" if self.em_flown else "; the release is below it: no energy management"
        brake = "" if math.isnan(self.turn_brake) else f"turn at {self.turn_brake:g} brake; "
        return (
            f"{brake}box exit at {self.exit_altitude_m:.0f} m leaves the way back, the final "
            f"turn and a {self.margin_approach_s:.1f} s approach margin "
            f"(+{self.shear_delay_s:.1f} s for the forecast's shear); "
            f"TIP {self.tip_upwind_m:.0f} m upwind at {self.tip_altitude_m:.0f} m{em}"
        )


class _Profile:
    """The forecast along and across the target frame's x axis against altitude."""

    def __init__(self, altitude_m: ArrayLike, W_mps: ArrayLike, W_cross_mps: ArrayLike, Vh: float):
        self.alt = np.asarray(altitude_m, dtype=float)
        self.W = np.minimum(np.asarray(W_mps, dtype=float), MAX_TAILWIND_FRACTION * Vh)
        self.cross = np.asarray(W_cross_mps, dtype=float)
        if not (self.alt.ndim == 1 and self.alt.shape == self.W.shape == self.cross.shape):
            raise ValueError("altitude_m, W_mps, W_cross_mps: expected 1-D arrays of one length")
        if self.alt.size == 0 or np.any(np.diff(self.alt) <= 0.0):
            raise ParameterError("altitude_m", "expected increasing altitudes")
        if not (np.all(np.isfinite(self.W)) and np.all(np.isfinite(self.cross))):
            raise ValueError("W_mps, W_cross_mps: expected finite winds")
        self.Vh = Vh

    def W_at(self, h: float) -> float:
        return float(np.interp(h, self.alt, self.W))

    def mean_W_below(self, h: float) -> float:
        grid = np.linspace(0.0, max(h, 0.0), 21)
        return float(np.mean(np.interp(grid, self.alt, self.W)))

    def ground_speed(self, h: float) -> float:
        """Ground speed flying down the x axis at ``h``, crabbing into the crosswind [m/s]."""
        cross = min(abs(float(np.interp(h, self.alt, self.cross))), _MAX_CROSS_FRACTION * self.Vh)
        g = math.sqrt(self.Vh**2 - cross**2) - self.W_at(h)
        return max(g, _MIN_GROUND_SPEED_FRACTION * self.Vh)


def _tip_upwind_m(Vh: float, W: float, R: float, T_app: float) -> float:
    """-Dswitch of eq. (5): the TIP's distance upwind of the target [m]."""
    return -(W * math.pi * R / Vh + (Vh + W) * T_app)


def _exit_altitude_m(prof: _Profile, Vh: float, Vv: float, R: float, L: float, T: float) -> float:
    """Eq. (9) for a parafoil ``L`` upwind, with the wind at the exit altitude (a fixed
    point: the guidance evaluates eq. (9) with its estimate where it is) [m]."""
    h = -analytic.zstart_m(Vh, Vv, prof.W_at(0.0), R, L, T)
    for _ in range(50):
        new = -analytic.zstart_m(Vh, Vv, prof.W_at(h), R, L, T)
        if abs(new - h) < 1e-6:
            break
        h = new
    return h


def _fly_back(prof: _Profile, Vv: float, h_m: float, distance_m: float) -> float:
    """Altitude after flying ``distance_m`` downwind from ``h_m`` down the profile [m]."""
    left, h = distance_m, h_m
    while left > 0.0:
        g = prof.ground_speed(h)
        if g * _STEP_S >= left:  # the last, partial step
            return h - Vv * left / g
        left -= g * _STEP_S
        h -= Vv * _STEP_S
    return h


def derive_pattern(
    *,
    Vh_mps: float,
    Vv_mps: float,
    turn_radius_m: float,
    release_altitude_m: float,
    altitude_m: ArrayLike,
    W_mps: ArrayLike,
    W_cross_mps: ArrayLike,
) -> DerivedPattern:
    """Box, approach and turn of the pattern from the vehicle and the forecast profile.

    Parameters
    ----------
    Vh_mps, Vv_mps : float
        The vehicle's trim airspeed and sink rate [m/s].
    turn_radius_m : float
        R, one of the vehicle's steady turns (:data:`TURN_BRAKE_FRACTIONS`,
        :func:`choose_pattern`) [m].
    release_altitude_m : float
        Release above the ground [m].
    altitude_m : array_like, shape (n,)
        Altitudes of the forecast above the ground, increasing [m] (constant beyond them).
    W_mps : array_like, shape (n,)
        Signed along-axis wind of eq. (2) at those altitudes, negative towards +x [m/s];
        a tailwind (positive) is limited to half of Vh as the guidance limits it.
    W_cross_mps : array_like, shape (n,)
        Wind across the axis (either sign) [m/s].

    Returns
    -------
    DerivedPattern

    Notes
    -----
    With ``Tturn = pi R / Vh`` and the margin ``Tm = APPROACH_TURN_RADII R / Vh``:

    * the TIP lies ``Ltip = -(W0 Tturn + (Vh + W0) Tm)`` upwind (eq. 5), ``W0`` the mean
      forecast below the TIP altitude ``Vv (Tturn + Tm)``;
    * ``away = Ltip + D`` (at least R), with ``D`` the ground distance flown downwind in
      ``Tturn + HOMING_TIME_S`` from the TIP altitude upwards, at ``sqrt(Vh^2 - Wc^2) - W(h)``;
    * ``cycle = CYCLE_TURN_RADII R``;
    * ``approach_time_s = Tm + d``: eq. (9) with it puts the exit from the box's far side
      (``L = away + cycle``) at the altitude from which the way back down the profile reaches
      the TIP at ``Vv (Tturn + Tm)``; ``d >= 0`` is the profile's delay.

    Raises
    ------
    ValueError
        If an argument is out of range.
    """
    for name, value in (("Vh_mps", Vh_mps), ("Vv_mps", Vv_mps), ("turn_radius_m", turn_radius_m)):
        if not (math.isfinite(value) and value > 0.0):
            raise ParameterError(name, f"expected a finite number > 0, got {value!r}")
    if not (math.isfinite(release_altitude_m) and release_altitude_m > 0.0):
        raise ParameterError(
            "release_altitude_m", f"expected a finite number > 0, got {release_altitude_m!r}"
        )
    Vh, Vv, R = Vh_mps, Vv_mps, turn_radius_m
    prof = _Profile(altitude_m, W_mps, W_cross_mps, Vh)
    t_turn = math.pi * R / Vh
    margin = APPROACH_TURN_RADII * R / Vh
    h_tip = Vv * (t_turn + margin)
    W0 = prof.mean_W_below(h_tip)
    tip_upwind = _tip_upwind_m(Vh, W0, R, margin)
    # the way back: from the TIP upwards, the ground distance of Tturn + HOMING_TIME_S
    distance, h, left = 0.0, h_tip, t_turn + HOMING_TIME_S
    while left > 0.0:
        dt = min(_STEP_S, left)
        distance += prof.ground_speed(h) * dt
        h += Vv * dt
        left -= dt
    away = max(tip_upwind + distance, R)
    cycle = CYCLE_TURN_RADII * R
    # the approach time whose eq. (9) exit from the far side lands the TIP at h_tip
    far = away + cycle
    T = margin
    for _ in range(60):
        h_exit = _exit_altitude_m(prof, Vh, Vv, R, far, T)
        arrival = _fly_back(prof, Vv, h_exit, far - tip_upwind)
        # eq. (9)'s exit rises by Vv 2 Vh / (Vh - W) per second of approach
        gain = Vv * 2.0 * Vh / (Vh - prof.W_at(h_exit))
        step = (h_tip - arrival) / gain
        T = max(T + step, margin)
        if abs(step) < 1e-3:
            break
    h_near = _exit_altitude_m(prof, Vh, Vv, R, away, T)
    h_far = _exit_altitude_m(prof, Vh, Vv, R, far, T)
    return DerivedPattern(
        turn_radius_m=R,
        cycle_distance_m=cycle,
        away_distance_m=away,
        approach_time_s=T,
        margin_approach_s=margin,
        shear_delay_s=T - margin,
        tip_upwind_m=tip_upwind,
        tip_wind_mps=W0,
        exit_altitude_m=h_near,
        tip_altitude_m=_fly_back(prof, Vv, h_far, far - tip_upwind),
        em_flown=release_altitude_m > h_near,
    )


def choose_pattern(
    candidates: Sequence[DerivedPattern], Vh_mps: float, release_altitude_m: float
) -> DerivedPattern:
    """The pattern among ``candidates`` (lightest turn first) whose turn the kinematics favour.

    * The wind below the TIP strong (``|W0| / Vh`` above :data:`WINDY_TIP_SHARE` for the
      lightest): the last (tightest) that turns at :data:`MAX_TURN_RATE_RADPS` or slower, the
      first when none does. The TIP-to-ground phase (the final turn and the approach,
      ``(pi + 4/3) R / Vh``) is flown on the wind estimated at the TIP; what the wind changes
      below it moves the landing in proportion to that time (in a shear, to its square).
    * Else: the first that turns at :data:`MIN_TURN_RATE_RADPS` or faster and whose box exit
      is at most :data:`EXIT_SHARE_OF_RELEASE` of ``release_altitude_m`` up (the last when
      none does): the turn with the most rate to correct with.
    """
    if abs(candidates[0].tip_wind_mps) > WINDY_TIP_SHARE * Vh_mps:
        for c in reversed(candidates):
            if Vh_mps / c.turn_radius_m <= MAX_TURN_RATE_RADPS:
                return c
        return candidates[0]
    for c in candidates:
        fast = Vh_mps / c.turn_radius_m >= MIN_TURN_RATE_RADPS
        if fast and c.exit_altitude_m <= EXIT_SHARE_OF_RELEASE * release_altitude_m:
            return c
    return candidates[-1]
