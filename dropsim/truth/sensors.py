"""Table 1 sensor model: a bias drawn once per drop plus white noise on every sample.

The true plant state arrives as a plain array (this module imports no other truth module):

    state       = [north_m, east_m, down_m, phi, theta, psi, u, v, w, p, q, r]
    measurement = [gps_north_m, gps_east_m, altitude_m, phi, theta, psi, u, v, w, p, q, r]

Positions are NED [m] and altitude is ``-down`` [m]. The Euler angles are 3-2-1 [rad], and
the measured psi is wrapped to (-pi, pi]. u, v, w are the inertial velocity in body axes
[m/s], as an INS would report it, and p, q, r are the body rates [rad/s].

Each channel is ``measured = true + bias + noise``. The bias ~ N(0, sigma_bias^2) is drawn
once per drop and held; the noise ~ N(0, sigma_noise^2) is drawn independently for every
channel and every sample. The paper gives only these one-sigma values (Table 1). It states no
sample rates, no correlation time of the bias and no cross-channel correlation, so none are
modelled.

All randomness comes from an explicit ``numpy.random.Generator``. Twelve normals are drawn
for the biases and twelve per measurement, whatever the sigmas, so a zero sigma does not shift
the random stream of the draws that follow.

References
----------
Slegers & Yakimenko (2011), section 6 and Table 1; ``docs/model/sensors.md#table-1``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]

#: Length of the state and of the measurement vector.
N_CHANNELS = 12
#: Measurement indices.
(
    IM_GPS_N,
    IM_GPS_E,
    IM_ALT,
    IM_PHI,
    IM_THETA,
    IM_PSI,
    IM_U,
    IM_V,
    IM_W,
    IM_P,
    IM_Q,
    IM_R,
) = range(N_CHANNELS)
#: Names of the measurement channels, with units.
MEASUREMENT_NAMES = (
    "gps_north_m",
    "gps_east_m",
    "altitude_m",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "u_mps",
    "v_mps",
    "w_mps",
    "p_radps",
    "q_radps",
    "r_radps",
)

_PI = math.pi
_TWO_PI = 2.0 * math.pi
#: Maps the true state to the measured quantity (altitude = -down).
_STATE_SIGN = np.array([1.0, 1.0, -1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0])
_STATE_SIGN.flags.writeable = False


def _readonly(array: ArrayLike) -> FloatArray:
    out = np.array(array, dtype=np.float64)
    out.flags.writeable = False
    return out


def _by_group(
    gps: float, alt: float, euler: float, vel: float, rate: float, yaw: float
) -> FloatArray:
    """One sigma per channel, in measurement order (``euler`` for roll and pitch)."""
    return _readonly([gps, gps, alt, euler, euler, yaw, vel, vel, vel, rate, rate, rate])


@dataclass(frozen=True, kw_only=True)
class SensorErrors:
    """One-sigma sensor biases and noises, and the sample period (Table 1 defaults).

    Parameters
    ----------
    gps_bias_m, gps_noise_m : float
        GPS horizontal position, each of north and east [m]. Table 1: 2.0 / 0.5 m.
    altitude_bias_m, altitude_noise_m : float
        Altitude above the ground [m]. Table 1: 2.0 / 0.5 m.
    euler_bias_rad, euler_noise_rad : float
        Each of roll, pitch and yaw [rad]. Table 1: 2.0 / 1.0 deg.
    heading_bias_rad, heading_noise_rad : float or None
        Yaw (the heading) alone [rad], when it differs from roll and pitch; ``None`` (the
        default, Table 1's single row for the three angles): ``euler_bias_rad`` /
        ``euler_noise_rad``. An error budget sets them to study the heading and the attitude
        (roll, pitch) apart.
    velocity_bias_mps, velocity_noise_mps : float
        Each of the body-axis velocities u, v, w [m/s]. Table 1: 0.1 / 0.2 m/s.
    rate_bias_radps, rate_noise_radps : float
        Each of the body rates p, q, r [rad/s]. Table 1: 1.0 / 1.0 deg/s.
    sample_period_s : float
        Period at which the closed loop samples every sensor [s]. Default 0.5 s: all sensors
        are read at the 2 Hz guidance and control rate, the sample time of the MPC model of
        eq. 35. The paper states no sensor rates. The noise sigmas are per sample, so changing
        the period changes the noise bandwidth, not the per-sample sigma.

    Notes
    -----
    All values must be finite and >= 0 (the period > 0). :meth:`bias_sigmas` and
    :meth:`noise_sigmas` give the per-channel vectors in measurement order.

    References
    ----------
    Slegers & Yakimenko (2011), Table 1.
    """

    gps_bias_m: float = 2.0
    gps_noise_m: float = 0.5
    altitude_bias_m: float = 2.0
    altitude_noise_m: float = 0.5
    euler_bias_rad: float = math.radians(2.0)
    euler_noise_rad: float = math.radians(1.0)
    velocity_bias_mps: float = 0.1
    velocity_noise_mps: float = 0.2
    rate_bias_radps: float = math.radians(1.0)
    rate_noise_radps: float = math.radians(1.0)
    heading_bias_rad: float | None = None
    heading_noise_rad: float | None = None
    sample_period_s: float = 0.5
    _bias: FloatArray = field(init=False, repr=False, compare=False)
    _noise: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for f in fields(self):
            if not f.init:
                continue
            value = getattr(self, f.name)
            unit = f.name.rsplit("_", 1)[-1]
            if value is None and f.name.startswith("heading_"):
                continue
            if not isinstance(value, int | float) or isinstance(value, bool):
                raise ParameterError(f.name, f"expected a number [{unit}], got {value!r}")
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(
                    f.name, f"expected a finite value >= 0 [{unit}], got {value!r}"
                )
            object.__setattr__(self, f.name, float(value))
        if not self.sample_period_s > 0.0:
            raise ParameterError(
                "sample_period_s", f"expected > 0 [s], got {self.sample_period_s!r}"
            )
        bias = _by_group(
            self.gps_bias_m,
            self.altitude_bias_m,
            self.euler_bias_rad,
            self.velocity_bias_mps,
            self.rate_bias_radps,
            self.yaw_bias_rad,
        )
        noise = _by_group(
            self.gps_noise_m,
            self.altitude_noise_m,
            self.euler_noise_rad,
            self.velocity_noise_mps,
            self.rate_noise_radps,
            self.yaw_noise_rad,
        )
        object.__setattr__(self, "_bias", bias)
        object.__setattr__(self, "_noise", noise)

    @classmethod
    def none(cls, sample_period_s: float = 0.5) -> SensorErrors:
        """Perfect sensors: every bias and noise sigma zero."""
        return cls(
            gps_bias_m=0.0,
            gps_noise_m=0.0,
            altitude_bias_m=0.0,
            altitude_noise_m=0.0,
            euler_bias_rad=0.0,
            euler_noise_rad=0.0,
            velocity_bias_mps=0.0,
            velocity_noise_mps=0.0,
            rate_bias_radps=0.0,
            rate_noise_radps=0.0,
            sample_period_s=sample_period_s,
        )

    @property
    def yaw_bias_rad(self) -> float:
        """One-sigma bias of the heading (yaw) channel [rad]."""
        return self.euler_bias_rad if self.heading_bias_rad is None else self.heading_bias_rad

    @property
    def yaw_noise_rad(self) -> float:
        """One-sigma noise of the heading (yaw) channel [rad]."""
        return self.euler_noise_rad if self.heading_noise_rad is None else self.heading_noise_rad

    def bias_sigmas(self) -> FloatArray:
        """One-sigma bias per channel, shape (12,), measurement order and units (read-only)."""
        return self._bias

    def noise_sigmas(self) -> FloatArray:
        """One-sigma noise per channel and sample, shape (12,), measurement order (read-only)."""
        return self._noise


@dataclass(frozen=True, eq=False)
class SensorBiases:
    """The biases of one drop, drawn once and held for the whole drop.

    Parameters
    ----------
    values : ndarray, shape (12,)
        Bias per channel in measurement order and units (m, m, m, rad x3, m/s x3, rad/s x3).
        Stored as a read-only float64 copy. Two instances are equal when their values are.
    """

    values: FloatArray

    def __post_init__(self) -> None:
        v = np.asarray(self.values, dtype=np.float64)
        if v.shape != (N_CHANNELS,):
            raise ParameterError("values", f"expected shape ({N_CHANNELS},), got {v.shape}")
        if not np.all(np.isfinite(v)):
            raise ParameterError("values", "expected finite biases")
        object.__setattr__(self, "values", _readonly(v))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SensorBiases):
            return NotImplemented
        return bool(np.array_equal(self.values, other.values))

    def __hash__(self) -> int:
        return hash(self.values.tobytes())

    @classmethod
    def zero(cls) -> SensorBiases:
        """No bias on any channel."""
        return cls(np.zeros(N_CHANNELS))


def draw_biases(errors: SensorErrors, rng: np.random.Generator) -> SensorBiases:
    """Draw the per-drop biases, each ~ N(0, sigma_bias^2), independent across channels.

    Parameters
    ----------
    errors : SensorErrors
        One-sigma biases per group.
    rng : numpy.random.Generator
        The drop's sensor stream; exactly 12 standard normals are drawn.

    Returns
    -------
    SensorBiases

    References
    ----------
    Slegers & Yakimenko (2011), Table 1 ("bias" column).
    """
    return SensorBiases(rng.standard_normal(N_CHANNELS) * errors.bias_sigmas())


def measure(
    state: FloatArray,
    biases: SensorBiases,
    errors: SensorErrors,
    rng: np.random.Generator,
) -> FloatArray:
    """One sample of every sensor: truth + bias + white noise.

    Parameters
    ----------
    state : ndarray, shape (12,)
        True plant state ``[north_m, east_m, down_m, phi, theta, psi, u, v, w, p, q, r]``
        (NED [m], 3-2-1 Euler [rad], body-axis inertial velocity [m/s], body rates [rad/s]).
        psi may be unwrapped.
    biases : SensorBiases
        This drop's biases (:func:`draw_biases`).
    errors : SensorErrors
        Noise sigmas (the bias sigmas are not used here).
    rng : numpy.random.Generator
        The drop's sensor stream; exactly 12 standard normals are drawn per call.

    Returns
    -------
    ndarray, shape (12,)
        ``[gps_north_m, gps_east_m, altitude_m, phi, theta, psi, u, v, w, p, q, r]``, a new
        array; psi in (-pi, pi]. With zero sigmas and zero biases it equals the true state
        exactly (altitude = -down), except that a psi outside (-pi, pi] is wrapped into it.

    References
    ----------
    Slegers & Yakimenko (2011), Table 1.
    """
    z = rng.standard_normal(N_CHANNELS)
    z *= errors._noise
    return _add_truth(z, state, biases)


def _add_truth(z: FloatArray, state: FloatArray, biases: SensorBiases) -> FloatArray:
    """``z`` (the scaled noise of one sample, changed in place) + bias + truth, psi wrapped."""
    z += biases.values
    return _add_state(z, state)


def _add_state(z: FloatArray, state: FloatArray) -> FloatArray:
    """``z`` (noise and bias, changed in place) + truth, psi wrapped."""
    z += state * _STATE_SIGN
    psi = float(z[IM_PSI])
    if not -_PI < psi <= _PI:
        # Same result as frames.wrap_angle to an ulp, at a twentieth of its cost: the IEEE
        # remainder is exact, and lands in [-pi, pi]; -pi is moved to +pi.
        psi = math.remainder(psi, _TWO_PI)
        z[IM_PSI] = _PI if psi <= -_PI else psi
    return z


class SensorSampler:
    """:func:`measure` for one drop, with the noise drawn from its stream in blocks.

    Sample ``k`` gets exactly the twelve normals that the ``k``-th call of :func:`measure`
    would draw from ``rng`` (a block of ``n`` samples is ``rng.standard_normal((n, 12))``,
    filled in the same order as ``n`` draws of 12), scaled and added in the same order, so the
    measurements are identical; drawing 64 samples at a time costs a tenth of drawing each.
    :meth:`close` leaves ``rng`` exactly where per-sample draws would have left it.

    Parameters
    ----------
    errors : SensorErrors
    biases : SensorBiases
        This drop's biases.
    rng : numpy.random.Generator
        The drop's sensor stream (nothing else may draw from it until :meth:`close`).
    block : int
        Samples drawn at a time.
    """

    def __init__(
        self,
        errors: SensorErrors,
        biases: SensorBiases,
        rng: np.random.Generator,
        *,
        block: int = 64,
    ) -> None:
        if block < 1:
            raise ParameterError("block", f"expected >= 1 samples, got {block!r}")
        self._errors = errors
        self._biases = biases
        self._rng = rng
        self._block = block
        self._rows: FloatArray = np.empty((0, N_CHANNELS))
        self._next = 0  # next row of the current block
        self._before: Mapping[str, Any] | None = None  # the stream before the current block

    def measure(self, state: FloatArray) -> FloatArray:
        """One sample of every sensor (as :func:`measure`), a new array."""
        if self._next == len(self._rows):
            self._draw()
        z = self._rows[self._next]
        self._next += 1
        return _add_state(z, state)  # the bias is in the block already

    def rows(self) -> FloatArray:
        """The noise and bias of the samples still to come in the current block, one row a
        sample (a view; a new block is drawn when this one is used up). A caller that adds
        the truth itself (the compiled drop) says how many it took with :meth:`advance`."""
        if self._next == len(self._rows):
            self._draw()
        return self._rows[self._next :]

    def _draw(self) -> None:
        """A new block, the stream's state before it kept for :meth:`close`."""
        self._before = self._rng.bit_generator.state
        self._rows = self._rng.standard_normal((self._block, N_CHANNELS))
        self._rows *= self._errors._noise
        self._rows += self._biases.values  # as _add_truth adds it, element by element
        self._next = 0

    def advance(self, n_samples: int) -> None:
        """Count ``n_samples`` rows of :meth:`rows` as taken."""
        self._next += n_samples

    def close(self) -> None:
        """Rewind the stream to just after the samples taken (drawn again, the same values)."""
        if self._before is not None and self._next < len(self._rows):
            self._rng.bit_generator.state = self._before
            self._rng.standard_normal((self._next, N_CHANNELS))
        self._before = None
        self._rows = np.empty((0, N_CHANNELS))
        self._next = 0
