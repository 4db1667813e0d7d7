"""Navigation: position, velocity, attitude, wind, airspeed and descent rate from measurements.

Flight software: the navigator sees only the 12-channel measurement vector of the sensor
model (``[gps_north_m, gps_east_m, altitude_m, phi, theta, psi, u, v, w, p, q, r]``, the
layout of ``dropsim.truth.sensors``), never the truth.

The estimator
-------------
The paper says only that wind, descent rate and horizontal airspeed are estimated all the
time during energy management and homing (section 2). This module uses four small filters,
each cheap enough for 2 Hz updates in every drop of a large Monte Carlo run.

**Wind and horizontal airspeed: a circle fit of the GPS ground velocity against heading.**
Between two GPS fixes the mean ground velocity is ``(p_k - p_{k-1}) / dt``. The kinematic
model of eq. 2 and 11 says that this velocity is the air velocity plus the wind:

    v_ground_ned = a [cos psi, sin psi] + (c + d r) [-sin psi, cos psi] + [W_n, W_e]

Here psi is the measured heading at the middle of the interval, and r the mean measured body
yaw rate over it (the mean of its two samples). ``a`` and ``c`` are the air velocity along and
across the measured heading in straight flight, so Vh = hypot(a, c). ``d r`` is the skid of a
turn (below), and ``W`` is the wind (the velocity the air moves towards, NED). The model is
linear in ``theta = [a, c, W_n, W_e, d]``.
A Kalman filter estimates theta, treating the five parameters as random walks. That is
recursive least squares whose forgetting is set in physical units (m/s per sqrt(s)) rather
than by a forgetting factor. When the heading stops changing, the covariance of the
unobserved combination grows only linearly, by the process noise. A plain forgetting factor
would inflate it exponentially there ("wind-up").

* The fit becomes observable as the heading changes. On a straight leg only the ground
  velocity is known. A turn or a change of leg separates the wind from the air velocity; after
  about 90 deg of heading change the wind is resolved. ``wind_converged`` says when the
  filter's own one-sigma wind error falls below ``NavigationSettings.wind_converged_sigma_mps``.
* ``c`` absorbs a constant angle between the measured heading and the air velocity: the yaw
  bias, and any sideslip of straight flight. The circle-fit wind is therefore not rotated
  by a yaw bias. Fitting only ``a`` would fold that angle into a wind error of about
  Vh x bias (0.24 m/s for the Table 1 bias of 2 deg).
* The skid term ``d r``. In a turn the parafoil's horizontal air velocity leans outwards of
  its heading. Two effects add up: the sideslip (-2.5, -5.2 and -13 deg at 7, 14 and 28 deg/s,
  docs/model/plant.md#steady-turns) and the bank, which tips part of the 3.5 m/s vertical airspeed
  into the
  horizontal plane, across the heading. On the 6-DoF plant the lateral air velocity is -0.48,
  -0.98 and -2.11 m/s at those rates: -3.9 to -4.3 m/s per rad/s. It is proportional to the
  yaw rate within 10 %, and the same for left and right turns. So ``d r`` is the first,
  odd-in-r term of the lateral air velocity of a symmetric canopy. Without it (the
  four-parameter fit of earlier versions), ``c`` had to chase the skid of every turn as far
  as its random walk let it, and the rest went into the wind and Vh. After an
  energy-management-like history, with perfect sensors, the wind error reached 0.17 m/s in
  a final-turn-like turn (10 deg/s for 18 s) and the 20 s after it, and 0.19 m/s for a
  full-brake turn. With the term these are 0.025 and 0.037 m/s (``benchmarks/nav_turns.py``).
  The bias in turns is what made ``FlightSoftware`` hold the air data from the turn
  initiation point on; with the term the final-turn updates can follow a changing wind
  without it.
* ``d`` is a property of the canopy, but the flight software is not told it: its prior is
  0 +- ``prior_skid_gain_sigma_m`` and the fit estimates it. It is observable once the flight
  has had legs and turns at different yaw rates. A single constant-rate turn sees only
  ``c + d r``, and the straight legs tell ``c`` from ``d``; the energy-management box provides
  both. A yaw-rate bias b only adds a constant ``d b`` (0.07 m/s for Table 1), which ``c``
  absorbs. The rate noise (1 deg/s) adds ``d x 0.7 deg/s = 0.05 m/s`` to the fit's velocity
  noise, which is negligible beside the 1.4 m/s of the GPS differences, so it is not modelled.
  It also biases ``d`` towards 0 by 0.5 % at 10 deg/s (noise variance over signal variance).
  ``prior_skid_gain_sigma_m = 0`` removes the term and gives the four-parameter fit, with
  identical results. The term costs about 0.6 us per update (5.3 to 5.9 us).
* What the skid term leaves: the skid lags the yaw rate by the lateral mode (tau = 1.3 s,
  docs/model/plant.md#modes; it overshoots by about 24 % at turn entry), and in hard turns the
  along-heading
  air velocity drops, roughly as r^2 (0.03 m/s at 10 deg/s, 0.28 m/s at full brake). With
  perfect sensors, these leave at most 0.05 m/s of wind error and 0.025 m/s of Vh error through
  a sequence of left and right turns up to full brake (``tests/test_navigation.py``). An
  along-heading term ``e r^2`` was tried; it gained less than 0.01 m/s, so it was left out.
* Vh = hypot(a, c) is the airspeed of straight flight: the constant Vh of the kinematic model,
  and the one the final approach flies. The plant's horizontal airspeed in a turn is at most
  0.06 m/s above it (6.68 m/s at full brake, docs/model/plant.md#steady-turns).
* The GPS bias cancels in the differences, and the attitude, body-velocity and rate sensors
  do not enter the fit except as regressors (psi, and r for the skid, whose bias ``c``
  absorbs). So no sensor bias of Table 1 biases the wind or Vh. GPS noise does enter: 0.5 m
  at 2 Hz gives a 1.4 m/s difference noise. Successive differences share a fix, so their
  errors telescope when averaged, and the real wind error is well below the filter's
  white-noise covariance, which is conservative.
* Along a constant-rate turn the mean velocity over an interval is the chord, not the arc:
  the airspeed regressor is multiplied by ``sinc(dpsi / 2)``, where dpsi is the heading change
  over the interval. This makes the fit exact on circles.
* Limits: the random walk discounts old data, so on perfect data the prior's error decays
  geometrically with each heading change rather than vanishing at once (2e-3 m/s left of a
  1.7 m/s prior error after three box cycles). A wind that changes with time is followed
  with a lag of roughly 20 s.

**Descent rate: a low-pass of the altimeter differences.** ``Vv`` is a first-order filter
(time constant ``sink_rate_time_constant_s``) of ``-(h_k - h_{k-1}) / dt``. The altimeter bias
cancels. The body-axis w with the pitch angle would be smoother, but the 2 deg pitch bias of
Table 1 would tip 2 deg of the 6.6 m/s forward speed into it: 0.23 m/s, 7 % of Vv.

**Position: GPS complementary-filtered with the inertial velocity.** The ground velocity
from the measured u, v, w rotated by the measured Euler angles (``velocity_ned_mps``)
propagates the position between fixes. The GPS pulls the result back with time constant
``position_time_constant_s`` (0 gives the raw fix). The GPS and altimeter biases pass straight
through: nothing on board can observe them. A yaw bias b rotates the inertial velocity by b.
This leaves a position offset of about tau x |v| x b (0.35 m at 10 m/s, b = 2 deg,
tau = 1 s), and a pitch bias leaves a similar altitude offset.

**Attitude and rates** are passed through as measured (psi in (-pi, pi]). Filtering them would
add lag in front of the MPC, whose model already assumes sampled measurements.

What the biases do, in short: a GPS or altimeter bias shifts the position and altitude one to
one and nothing else. The attitude and body-velocity biases rotate and shift
``velocity_ned_mps`` (a yaw bias b rotates it by b) and offset the complementary-filtered
position slightly. The yaw bias also sits in ``euler_rad``, so guidance flies headings offset
by b; ``c`` (``Navigator.crab_angle_rad``) reveals that offset, without separating it from
any sideslip of straight flight. A yaw-rate bias b shifts ``c`` by ``-d b`` and nothing else.

References
----------
Slegers & Yakimenko (2011), section 2 (what is estimated and when), eq. 2 and 11 (the
kinematic model fitted here), Table 1 (the sensor errors the defaults are matched to).
``docs/model/plant.md#steady-turns`` and ``#modes`` (the plant's steady turns and lateral mode,
which the
skid term is checked against).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]

#: Measurement layout (``dropsim.truth.sensors``; repeated here, gnc cannot import truth).
N_MEASUREMENTS = 12

_PI = math.pi
_TWO_PI = 2.0 * math.pi


@dataclass(frozen=True, kw_only=True)
class NavigationSettings:
    """Tuning of the navigator's filters.

    Parameters
    ----------
    gps_noise_m : float
        One-sigma GPS horizontal noise the wind fit assumes per fix [m]. It sets the
        ground-velocity noise of the fit to ``sqrt(2) gps_noise_m / dt``. Default 0.5 m,
        Table 1.
    heading_noise_rad : float
        One-sigma yaw noise [rad]. It adds ``Vh heading_noise_rad`` to the fit's velocity
        noise. Default 1 deg, Table 1.
    wind_random_walk_mps_per_rts : float
        Random-walk density of each wind component [m/s/sqrt(s)]. Default 0.05: about
        0.5 m/s of drift allowed over 100 s, so the fit remembers roughly the last one to
        two minutes. That spans a cycle of the energy-management box, yet follows wind
        that changes with altitude.
    airspeed_random_walk_mps_per_rts : float
        Random-walk density of ``a`` and ``c`` [m/s/sqrt(s)]. Default 0.02. Vh changes little:
        about 1 % between straight flight and half-brake turns (docs/model/plant.md#steady-turns).
    prior_wind_sigma_mps : float
        One-sigma error of the prior wind, per component [m/s]. Default 3.0: the dispersion of
        the paper's Monte Carlo wind (2 m/s in magnitude, 15 deg in direction) with margin.
    prior_airspeed_sigma_mps : float
        One-sigma error of the prior Vh [m/s]. Default 0.5 m/s: the quoted 6.82 m/s against
        the model's 6.62 m/s, with margin.
    prior_crab_sigma_mps : float
        One-sigma prior on ``c``, the air velocity across the measured heading [m/s]. Default
        0.5 m/s: a 4 deg angle at 6.6 m/s, twice the Table 1 yaw bias. It also keeps the fit
        well posed on the first straight leg.
    prior_skid_gain_sigma_m : float
        One-sigma prior on ``d``, the lateral air velocity per unit of measured yaw rate
        [m/s per rad/s = m]; its prior mean is 0 (the flight software does not know the
        canopy). Default 5 m: a crab of 20 deg at 6.6 m/s and 30 deg/s (about full brake) is
        4.3 m. 0 removes the term (``d`` held at 0, its random walk ignored); the fit is then
        the four-parameter one of earlier versions, with identical results.
    skid_gain_random_walk_m_per_rts : float
        Random-walk density of ``d`` [m/sqrt(s)]. Default 0.02: ``d`` is a property of the
        canopy, so it may drift only slowly (0.2 m, 5 %, over 100 s).
    wind_converged_sigma_mps : float
        ``wind_converged`` is set once the filter's one-sigma error of both wind components
        is below this [m/s]. Default 0.5.
    sink_rate_time_constant_s : float
        Time constant of the descent-rate low-pass [s]. Default 10 s. With the Table 1
        altimeter noise that leaves about 0.05 m/s of noise, and it follows the sink-rate
        change of a turn (a few tenths of a m/s, docs/model/plant.md#steady-turns) within a turn.
    position_time_constant_s : float
        Time constant of the GPS complementary filter [s]; 0 uses the raw fixes. Default 1 s.
    min_sink_rate_mps : float
        Floor on the reported descent rate, which guidance divides by [m/s]. Default 0.1.

    References
    ----------
    Slegers & Yakimenko (2011), section 2 and Table 1.
    """

    gps_noise_m: float = 0.5
    heading_noise_rad: float = math.radians(1.0)
    wind_random_walk_mps_per_rts: float = 0.05
    airspeed_random_walk_mps_per_rts: float = 0.02
    prior_wind_sigma_mps: float = 3.0
    prior_airspeed_sigma_mps: float = 0.5
    prior_crab_sigma_mps: float = 0.5
    prior_skid_gain_sigma_m: float = 5.0
    skid_gain_random_walk_m_per_rts: float = 0.02
    wind_converged_sigma_mps: float = 0.5
    sink_rate_time_constant_s: float = 10.0
    position_time_constant_s: float = 1.0
    min_sink_rate_mps: float = 0.1

    def __post_init__(self) -> None:
        strictly_positive = {
            "gps_noise_m",
            "prior_wind_sigma_mps",
            "prior_airspeed_sigma_mps",
            "prior_crab_sigma_mps",
            "wind_converged_sigma_mps",
            "sink_rate_time_constant_s",
            "min_sink_rate_mps",
        }
        for f in fields(self):
            value = getattr(self, f.name)
            unit = f.name.rsplit("_", 1)[-1]
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ParameterError(f.name, f"expected a number [{unit}], got {value!r}")
            if not math.isfinite(value):
                raise ParameterError(f.name, f"expected a finite value [{unit}], got {value!r}")
            if f.name in strictly_positive and not value > 0.0:
                raise ParameterError(f.name, f"expected a value > 0 [{unit}], got {value!r}")
            if value < 0.0:
                raise ParameterError(f.name, f"expected a value >= 0 [{unit}], got {value!r}")
            object.__setattr__(self, f.name, float(value))

    def wind_lag_s(self, dt_s: float, airspeed_h_mps: float) -> float:
        """How far the wind estimate lags a steadily changing wind [s].

        Each wind component is a random walk of density ``q`` observed once per ``dt``
        through the ground velocity, of noise variance ``R = 2 gps_noise_m^2 / dt^2 +
        (Vh heading_noise_rad)^2``. The steady-state Kalman filter of that scalar problem
        (prior variance ``M = (Q + sqrt(Q^2 + 4 Q R)) / 2`` with ``Q = q^2 dt``, gain
        ``K = M / (M + R)``) is a first-order low-pass, and follows a ramp ``K`` behind by
        ``dt (1 - K) / K``: 19.8 s with the defaults at 0.5 s and 6.6 m/s (the "roughly
        20 s" above). A random walk of 0 never follows: ``inf``.

        Parameters
        ----------
        dt_s : float
            Sample period of the fit [s].
        airspeed_h_mps : float
            Horizontal airspeed, for the heading-noise term [m/s].
        """
        Q = self.wind_random_walk_mps_per_rts**2 * dt_s
        if not Q > 0.0:
            return math.inf
        R = 2.0 * self.gps_noise_m**2 / dt_s**2 + (airspeed_h_mps * self.heading_noise_rad) ** 2
        M = 0.5 * (Q + math.sqrt(Q * Q + 4.0 * Q * R))
        K = M / (M + R)
        return dt_s * (1.0 - K) / K


# -- the compiled step ---------------------------------------------------------------------------
#
# The navigator's state is one float64 array (layout below) advanced by ``_nav_step``, a
# transcription of the update as plain float arithmetic in the same order, compiled without
# fast-math (no reassociation, no fused multiply-add) and with the same libm sin, cos and expm1
# as Python's math module, so its results are those of the same code run by the interpreter to
# the last bit (tests/test_navigation.py keeps a Python reference and compares them).

_X_THETA = 0  # a, c, W_n, W_e, d
_X_P = 5  # the 15 upper-triangle elements of the fit's covariance, row by row
_X_POS = 20  # north, east, down estimate [m]
_X_PREV = 23  # previous sample: gps north, gps east, altitude, psi, r
_X_PREV_VEL = 28  # previous inertial velocity, NED
_X_SINK = 31  # descent-rate estimate [m/s]
_X_T = 32  # time of the previous sample [s]
_X_FIT_T = 33  # time of the last fit step [s]
_X_HAS_T = 34  # 1.0 once a sample has been processed
_X_HAS_FIT_T = 35  # 1.0 once the fit has stepped
_X_FROZEN = 36  # 1.0 while the air data are held
_N_X = 37
# Constants: q_airspeed, q_wind, q_skid, gps variance, psi variance, position and sink-rate
# time constants.
_N_C = 7
# Output: position (3), velocity (3), euler (3), rates (3), wind (2), a, c, raw sink rate,
# the wind variances p22 and p33.
_N_OUT = 19
_OK, _NOT_FINITE, _NOT_INCREASING = 0, 1, 2


@numba.njit(cache=True, fastmath=False)
def _nav_step(
    x: FloatArray, c: FloatArray, t: float, m: FloatArray, out: FloatArray
) -> int:  # pragma: no cover - compiled
    """One navigator update on state ``x`` with constants ``c``; writes ``out``; returns a
    status (``_OK``, ``_NOT_FINITE``, ``_NOT_INCREASING``). Arithmetic of Navigator.update."""
    gn = m[0]
    ge = m[1]
    alt = m[2]
    phi = m[3]
    theta = m[4]
    psi = m[5]
    u = m[6]
    v = m[7]
    w = m[8]
    p = m[9]
    q = m[10]
    r = m[11]
    finite = math.isfinite(gn + ge + alt + phi + theta + psi + u + v + w + p + q + r)
    if not (math.isfinite(t) and finite):
        return _NOT_FINITE

    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    sfst, cfst = sf * st, cf * st
    vn = ct * cp * u + (sfst * cp - cf * sp) * v + (cfst * cp + sf * sp) * w
    ve = ct * sp * u + (sfst * sp + cf * cp) * v + (cfst * sp - sf * cp) * w
    vd = -st * u + sf * ct * v + cf * ct * w

    if x[_X_HAS_T] == 0.0:
        x[_X_POS] = gn
        x[_X_POS + 1] = ge
        x[_X_POS + 2] = -alt
    else:
        dt = t - x[_X_T]
        if not dt > 0.0:
            return _NOT_INCREASING
        pn = x[_X_POS] + 0.5 * (x[_X_PREV_VEL] + vn) * dt
        pe = x[_X_POS + 1] + 0.5 * (x[_X_PREV_VEL + 1] + ve) * dt
        pd = x[_X_POS + 2] + 0.5 * (x[_X_PREV_VEL + 2] + vd) * dt
        tau = c[5]
        k = 1.0 if tau == 0.0 else -math.expm1(-dt / tau)
        x[_X_POS] = pn + k * (gn - pn)
        x[_X_POS + 1] = pe + k * (ge - pe)
        x[_X_POS + 2] = pd + k * (-alt - pd)
        if x[_X_FROZEN] == 0.0:
            _fit_step(x, c, t, dt, gn, ge, psi, 0.5 * (x[_X_PREV + 4] + r))
            kv = -math.expm1(-dt / c[6])
            x[_X_SINK] += kv * ((x[_X_PREV + 2] - alt) / dt - x[_X_SINK])

    x[_X_T] = t
    x[_X_HAS_T] = 1.0
    x[_X_PREV] = gn
    x[_X_PREV + 1] = ge
    x[_X_PREV + 2] = alt
    x[_X_PREV + 3] = psi
    x[_X_PREV + 4] = r
    x[_X_PREV_VEL] = vn
    x[_X_PREV_VEL + 1] = ve
    x[_X_PREV_VEL + 2] = vd

    out[0] = x[_X_POS]
    out[1] = x[_X_POS + 1]
    out[2] = x[_X_POS + 2]
    out[3] = vn
    out[4] = ve
    out[5] = vd
    out[6] = phi
    out[7] = theta
    out[8] = psi
    out[9] = p
    out[10] = q
    out[11] = r
    out[12] = x[_X_THETA + 2]
    out[13] = x[_X_THETA + 3]
    out[14] = x[_X_THETA]
    out[15] = x[_X_THETA + 1]
    out[16] = x[_X_SINK]
    out[17] = x[_X_P + 9]
    out[18] = x[_X_P + 12]
    return _OK


@numba.njit(cache=True, fastmath=False)
def _fit_step(
    x: FloatArray,
    c: FloatArray,
    t: float,
    dt: float,
    gn: float,
    ge: float,
    psi: float,
    r_mean: float,
) -> None:  # pragma: no cover - compiled
    """One Kalman step of the circle fit (Navigator's module docstring), in place on ``x``."""
    dpsi = psi - x[_X_PREV + 3]
    if not -_PI < dpsi <= _PI:
        dpsi -= _TWO_PI * math.ceil((dpsi - _PI) / _TWO_PI)
    psi_mid = x[_X_PREV + 3] + 0.5 * dpsi
    half = 0.5 * dpsi
    chord = 1.0 if half == 0.0 else math.sin(half) / half
    cm = chord * math.cos(psi_mid)
    sm = chord * math.sin(psi_mid)
    y0 = (gn - x[_X_PREV]) / dt
    y1 = (ge - x[_X_PREV + 1]) / dt

    elapsed = dt if x[_X_HAS_FIT_T] == 0.0 else t - x[_X_FIT_T]
    x[_X_FIT_T] = t
    x[_X_HAS_FIT_T] = 1.0
    b = _X_P
    p00, p01, p02, p03, p04 = x[b], x[b + 1], x[b + 2], x[b + 3], x[b + 4]
    p11, p12, p13, p14 = x[b + 5], x[b + 6], x[b + 7], x[b + 8]
    p22, p23, p24 = x[b + 9], x[b + 10], x[b + 11]
    p33, p34 = x[b + 12], x[b + 13]
    p44 = x[b + 14]
    qa = c[0] * elapsed
    qw = c[1] * elapsed
    p00 += qa
    p11 += qa
    p22 += qw
    p33 += qw
    p44 += c[2] * elapsed

    a, cc, wn, we, d = x[0], x[1], x[2], x[3], x[4]
    rm = r_mean
    lateral = cc + d * rm
    r_meas = 2.0 * c[3] / (dt * dt) + (a * a + lateral * lateral) * c[4]
    u0 = p01 + p04 * rm
    u1 = p11 + p14 * rm
    u2 = p12 + p24 * rm
    u3 = p13 + p34 * rm
    u4 = p14 + p44 * rm
    f0 = p00 * cm - u0 * sm + p02
    f1 = p01 * cm - u1 * sm + p12
    f2 = p02 * cm - u2 * sm + p22
    f3 = p03 * cm - u3 * sm + p23
    f4 = p04 * cm - u4 * sm + p24
    g0 = p00 * sm + u0 * cm + p03
    g1 = p01 * sm + u1 * cm + p13
    g2 = p02 * sm + u2 * cm + p23
    g3 = p03 * sm + u3 * cm + p33
    g4 = p04 * sm + u4 * cm + p34
    fl = f1 + rm * f4
    gl = g1 + rm * g4
    s00 = cm * f0 - sm * fl + f2 + r_meas
    s01 = sm * f0 + cm * fl + f3
    s11 = sm * g0 + cm * gl + g3 + r_meas
    det = s00 * s11 - s01 * s01
    i00 = s11 / det
    i01 = -s01 / det
    i11 = s00 / det
    k0 = f0 * i00 + g0 * i01
    k1 = f1 * i00 + g1 * i01
    k2 = f2 * i00 + g2 * i01
    k3 = f3 * i00 + g3 * i01
    k4 = f4 * i00 + g4 * i01
    l0 = f0 * i01 + g0 * i11
    l1 = f1 * i01 + g1 * i11
    l2 = f2 * i01 + g2 * i11
    l3 = f3 * i01 + g3 * i11
    l4 = f4 * i01 + g4 * i11
    e0 = y0 - (cm * a - sm * lateral + wn)
    e1 = y1 - (sm * a + cm * lateral + we)
    x[0] = a + k0 * e0 + l0 * e1
    x[1] = cc + k1 * e0 + l1 * e1
    x[2] = wn + k2 * e0 + l2 * e1
    x[3] = we + k3 * e0 + l3 * e1
    x[4] = d + k4 * e0 + l4 * e1
    x[b] = p00 - k0 * f0 - l0 * g0
    x[b + 1] = p01 - k0 * f1 - l0 * g1
    x[b + 2] = p02 - k0 * f2 - l0 * g2
    x[b + 3] = p03 - k0 * f3 - l0 * g3
    x[b + 4] = p04 - k0 * f4 - l0 * g4
    x[b + 5] = p11 - k1 * f1 - l1 * g1
    x[b + 6] = p12 - k1 * f2 - l1 * g2
    x[b + 7] = p13 - k1 * f3 - l1 * g3
    x[b + 8] = p14 - k1 * f4 - l1 * g4
    x[b + 9] = p22 - k2 * f2 - l2 * g2
    x[b + 10] = p23 - k2 * f3 - l2 * g3
    x[b + 11] = p24 - k2 * f4 - l2 * g4
    x[b + 12] = p33 - k3 * f3 - l3 * g3
    x[b + 13] = p34 - k3 * f4 - l3 * g4
    x[b + 14] = p44 - k4 * f4 - l4 * g4


class Estimate(NamedTuple):
    """The navigator's output at one sample (its arrays are views of a buffer made for this
    sample alone, safe to keep).

    Attributes
    ----------
    time_s : float
        Time of the measurement [s].
    position_ned_m : ndarray, shape (3,)
        North, east, down of the mass centre [m]; down = -altitude above the ground.
    velocity_ned_mps : ndarray, shape (3,)
        Ground (inertial) velocity, NED [m/s], from the measured body velocities rotated by
        the measured Euler angles.
    euler_rad : ndarray, shape (3,)
        Roll, pitch, yaw (3-2-1) [rad] as measured; yaw in (-pi, pi].
    rate_body_radps : ndarray, shape (3,)
        Body rates p, q, r [rad/s] as measured.
    wind_ned_mps : ndarray, shape (2,)
        Horizontal wind, north and east: the velocity the air moves towards [m/s].
    airspeed_h_mps : float
        Horizontal airspeed Vh [m/s].
    sink_rate_mps : float
        Descent rate Vv [m/s], > 0.
    wind_converged : bool
        True once the wind fit's one-sigma error is below the configured bound.
    """

    time_s: float
    position_ned_m: FloatArray
    velocity_ned_mps: FloatArray
    euler_rad: FloatArray
    rate_body_radps: FloatArray
    wind_ned_mps: FloatArray
    airspeed_h_mps: float
    sink_rate_mps: float
    wind_converged: bool


class Navigator:
    """Sequential estimator of position, velocity, wind, airspeed and descent rate.

    Parameters
    ----------
    settings : NavigationSettings
        Filter tuning.
    prior_wind_ned_mps : array_like, shape (2,)
        Wind assumed before any data, north and east, the velocity the air moves towards
        [m/s]. The paper's system assumes the prevailing wind down range.
    prior_airspeed_h_mps : float
        Vh assumed before any data [m/s] (the paper quotes 6.82 m/s).
    prior_sink_rate_mps : float
        Vv assumed before any data [m/s] (the paper quotes 3.05 m/s).

    Notes
    -----
    Call :meth:`update` once per sample with strictly increasing times. :meth:`freeze_air_data`
    holds the wind, Vh and Vv estimates (for example from the turn initiation point on), and
    :meth:`unfreeze_air_data` resumes them. While frozen the filters are not stepped at all.
    On resuming, the first step adds the process noise of the whole frozen interval, so the fit
    re-opens to new data in proportion to the time it was blind.

    References
    ----------
    Slegers & Yakimenko (2011), section 2; see the module docstring for the method.
    """

    def __init__(
        self,
        settings: NavigationSettings,
        *,
        prior_wind_ned_mps: FloatArray | tuple[float, float],
        prior_airspeed_h_mps: float,
        prior_sink_rate_mps: float,
    ) -> None:
        wind = np.asarray(prior_wind_ned_mps, dtype=np.float64)
        if wind.shape != (2,) or not np.all(np.isfinite(wind)):
            raise ParameterError(
                "prior_wind_ned_mps", f"expected 2 finite values [m/s], got {wind!r}"
            )
        if not (math.isfinite(prior_airspeed_h_mps) and prior_airspeed_h_mps > 0.0):
            raise ParameterError(
                "prior_airspeed_h_mps",
                f"expected a finite value > 0 [m/s], got {prior_airspeed_h_mps!r}",
            )
        if not (math.isfinite(prior_sink_rate_mps) and prior_sink_rate_mps > 0.0):
            raise ParameterError(
                "prior_sink_rate_mps",
                f"expected a finite value > 0 [m/s], got {prior_sink_rate_mps!r}",
            )
        s = settings
        self._settings = s
        # The whole filter state is one array advanced by the compiled _nav_step (its layout
        # above): the wind fit theta = [a, c, W_n, W_e, d] and its covariance (the symmetric
        # 5 x 5 as its upper triangle, row by row: p00 p01 p02 p03 p04 p11 p12 p13 p14 p22 p23
        # p24 p33 p34 p44), the position, the previous sample and the descent rate.
        x = np.zeros(_N_X)
        x[_X_THETA : _X_THETA + 5] = (float(prior_airspeed_h_mps), 0.0, wind[0], wind[1], 0.0)
        x[_X_P + 0] = s.prior_airspeed_sigma_mps**2
        x[_X_P + 5] = s.prior_crab_sigma_mps**2
        x[_X_P + 9] = s.prior_wind_sigma_mps**2
        x[_X_P + 12] = s.prior_wind_sigma_mps**2
        x[_X_P + 14] = s.prior_skid_gain_sigma_m**2
        x[_X_SINK] = float(prior_sink_rate_mps)
        self._x = x
        # A zero prior sigma removes the skid term: d stays exactly 0 with zero variance.
        q_skid = s.skid_gain_random_walk_m_per_rts**2 if s.prior_skid_gain_sigma_m else 0.0
        self._c = np.array(
            [
                s.airspeed_random_walk_mps_per_rts**2,
                s.wind_random_walk_mps_per_rts**2,
                q_skid,
                s.gps_noise_m**2,
                s.heading_noise_rad**2,
                s.position_time_constant_s,
                s.sink_rate_time_constant_s,
            ]
        )
        self._converged_var = s.wind_converged_sigma_mps**2
        self._min_sink = s.min_sink_rate_mps

    @property
    def _theta(self) -> list[float]:
        theta: list[float] = self._x[_X_THETA : _X_THETA + 5].tolist()
        return theta

    @property
    def _p(self) -> list[float]:
        p: list[float] = self._x[_X_P : _X_P + 15].tolist()
        return p

    # -- control of the air-data estimation --------------------------------------------------

    def freeze_air_data(self) -> None:
        """Hold the wind, Vh and Vv estimates at their current values."""
        self._x[_X_FROZEN] = 1.0

    def unfreeze_air_data(self) -> None:
        """Resume estimating wind, Vh and Vv."""
        self._x[_X_FROZEN] = 0.0

    @property
    def air_data_frozen(self) -> bool:
        """True while the wind, Vh and Vv estimates are held."""
        return bool(self._x[_X_FROZEN])

    @property
    def settings(self) -> NavigationSettings:
        """The filter tuning."""
        return self._settings

    @property
    def crab_angle_rad(self) -> float:
        """Angle from the measured heading to the estimated air velocity in straight flight,
        atan2(c, a) [rad].

        The yaw bias (with the opposite sign) plus any sideslip of straight flight; the
        yaw-rate-proportional part of turns is in :attr:`skid_gain_m`.
        """
        return math.atan2(self._theta[1], self._theta[0])

    @property
    def skid_gain_m(self) -> float:
        """Estimated lateral air velocity per unit of measured yaw rate, ``d`` [m/s per rad/s].

        Negative for a canopy that skids outwards (the air velocity lies on the outside of
        the heading in a turn). 0 when the term is disabled.
        """
        return self._theta[4]

    @property
    def skid_gain_sigma_m(self) -> float:
        """The fit's one-sigma error of :attr:`skid_gain_m` [m/s per rad/s]."""
        return math.sqrt(max(self._p[14], 0.0))

    @property
    def wind_covariance(self) -> FloatArray:
        """Covariance of the wind estimate (north, east), shape (2, 2) [m^2/s^2]."""
        p = self._p
        return np.array([[p[9], p[10]], [p[10], p[12]]])

    @property
    def fit_covariance(self) -> FloatArray:
        """Covariance of the circle fit's ``[a, c, W_n, W_e]``, shape (4, 4) [m^2/s^2].

        The skid gain ``d`` is left out (its variance: :attr:`skid_gain_sigma_m`).
        """
        p00, p01, p02, p03, _, p11, p12, p13, _, p22, p23, _, p33, _, _ = self._p
        return np.array(
            [
                [p00, p01, p02, p03],
                [p01, p11, p12, p13],
                [p02, p12, p22, p23],
                [p03, p13, p23, p33],
            ]
        )

    # -- the update ----------------------------------------------------------------------------

    def update(self, time_s: float, measurement: FloatArray) -> Estimate:
        """Process one measurement and return the estimate at its time.

        Parameters
        ----------
        time_s : float
            Time of the sample [s], strictly greater than that of the previous call.
        measurement : ndarray, shape (12,)
            ``[gps_north_m, gps_east_m, altitude_m, phi, theta, psi, u, v, w, p, q, r]`` [m, m,
            m, rad, rad, rad, m/s, m/s, m/s, rad/s, rad/s, rad/s].

        Returns
        -------
        Estimate
        """
        if len(measurement) != N_MEASUREMENTS:
            raise ParameterError(
                "measurement", f"expected shape ({N_MEASUREMENTS},), got {np.shape(measurement)}"
            )
        t = float(time_s)
        m = np.asarray(measurement, dtype=np.float64)
        out = np.empty(_N_OUT)
        status = _nav_step(self._x, self._c, t, m, out)
        if status != _OK:
            if status == _NOT_FINITE:
                raise ValueError("update: non-finite time or measurement")
            raise ParameterError(
                "time_s", f"expected > previous time {self._x[_X_T]!r} s, got {t!r}"
            )
        a, c, sink, var_n, var_e = out[14:].tolist()
        return Estimate(
            t,
            out[0:3],
            out[3:6],
            out[6:9],
            out[9:12],
            out[12:14],
            math.hypot(a, c),
            max(sink, self._min_sink),
            max(var_n, var_e) < self._converged_var,
        )
