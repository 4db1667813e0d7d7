"""Wind truth: the paper's section 6 ramp and measured (tabulated) profiles.

Each model returns plain arrays ``(altitude_m, north_mps, east_mps)``: a piecewise-linear
horizontal wind against altitude, the air velocity in NED (the direction the air moves
towards). The closed loop wraps them for the plant (``dynamics.WindTable``); this module does
not import the plant.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]
WindArrays = tuple[FloatArray, FloatArray, FloatArray]
#: Where the ramp wind's ground ramp starts (see :class:`RampWind`).
RampTop = Literal["altitude", "guidance_tip"]


@dataclass(frozen=True, kw_only=True)
class RampWind:
    """Section 6 wind: constant magnitude W down to the ramp's top, then linear to W + WF at
    the ground, along one fixed direction.

    Attributes
    ----------
    speed_mps : float
        W, the wind speed aloft [m/s] (>= 0).
    towards_rad : float
        Direction the air moves towards, clockwise from north [rad] (the meteorological
        "from" direction is this plus pi).
    ground_increment_mps : float
        WF, added linearly between the ramp top and the ground [m/s] (may be negative; the
        ground wind speed W + WF is clipped at zero).
    ramp_top_altitude_m : float or None
        Altitude where the ramp starts [m] (``ramp_top="altitude"``).
    ramp_top : {"altitude", "guidance_tip"} or None
        ``"altitude"``: the ramp starts at ``ramp_top_altitude_m``, a property of the
        scenario, so every guidance law meets the same wind. ``"guidance_tip"``: the paper's
        reading of section 6 ("magnitude W until the TIP"), kept for the reproduction: the
        ramp starts at the altitude where this drop's guidance reports its turn initiation
        point, known only in flight (see :meth:`arrays`), so the truth depends on the law
        (:attr:`follows_guidance_tip`). ``None`` (default): ``"altitude"`` when
        ``ramp_top_altitude_m`` is given, else ``"guidance_tip"``.

    References
    ----------
    Slegers & Yakimenko (2011), section 6.
    """

    speed_mps: float
    towards_rad: float
    ground_increment_mps: float = 0.0
    ramp_top_altitude_m: float | None = None
    ramp_top: RampTop | None = None

    def __post_init__(self) -> None:
        for name in ("speed_mps", "towards_rad", "ground_increment_mps"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(name, "expected a finite number")
        if self.speed_mps < 0.0:
            raise ParameterError("speed_mps", f"expected >= 0 m/s, got {self.speed_mps!r}")
        if self.ramp_top_altitude_m is not None and not self.ramp_top_altitude_m > 0.0:
            raise ParameterError(
                "ramp_top_altitude_m", f"expected > 0 m or None, got {self.ramp_top_altitude_m!r}"
            )
        if self.ramp_top is None:
            fixed = self.ramp_top_altitude_m is not None
            object.__setattr__(self, "ramp_top", "altitude" if fixed else "guidance_tip")
        elif self.ramp_top not in ("altitude", "guidance_tip"):
            raise ParameterError(
                "ramp_top", f"expected 'altitude' or 'guidance_tip', got {self.ramp_top!r}"
            )
        elif self.ramp_top == "altitude" and self.ramp_top_altitude_m is None:
            raise ParameterError(
                "ramp_top_altitude_m",
                "expected the altitude where the ramp starts [m] with ramp_top 'altitude'",
            )
        elif self.ramp_top == "guidance_tip" and self.ramp_top_altitude_m is not None:
            raise ParameterError(
                "ramp_top_altitude_m",
                "expected null with ramp_top 'guidance_tip' (the ramp "
                f"then starts at the guidance's TIP), got {self.ramp_top_altitude_m!r}",
            )

    @property
    def follows_guidance_tip(self) -> bool:
        """True when the ramp starts at the guidance's TIP: the truth then depends on the
        guidance law (``ramp_top="guidance_tip"``)."""
        return self.ramp_top == "guidance_tip"

    def arrays(self, tip_altitude_m: float | None) -> WindArrays:
        """Wind table for the current phase of flight.

        Parameters
        ----------
        tip_altitude_m : float or None
            Altitude at which the guidance reported its turn initiation point [m], or ``None``
            before it. Used only with ``ramp_top="guidance_tip"``.
        """
        top = self.ramp_top_altitude_m if self.ramp_top == "altitude" else tip_altitude_m
        c, s = math.cos(self.towards_rad), math.sin(self.towards_rad)
        w = self.speed_mps
        if top is None or top <= 0.0:
            return np.array([0.0]), np.array([w * c]), np.array([w * s])
        w_ground = max(0.0, w + self.ground_increment_mps)
        speeds = np.array([w_ground, w])
        return np.array([0.0, top]), speeds * c, speeds * s

    def speed_at_release_mps(self) -> float:
        """Wind speed aloft, the W of the wind-to-airspeed ratio [m/s]."""
        return self.speed_mps

    def surface_speed_mps(self) -> float:
        """Mean wind speed at the ground, W + WF clipped at zero [m/s] (the ramp reaches it at
        the ground; 20 ft up it is within 6 m / ramp height of WF of it)."""
        return max(0.0, self.speed_mps + self.ground_increment_mps)


@dataclass(frozen=True, eq=False, kw_only=True)
class ProfileWind:
    """A tabulated wind, e.g. a measured sounding.

    Attributes
    ----------
    altitude_m : ndarray, shape (n,)
        Strictly increasing altitudes above the ground [m].
    speed_mps : ndarray, shape (n,)
        Wind speed [m/s] (>= 0).
    from_direction_rad : ndarray, shape (n,)
        Meteorological direction the wind blows *from*, clockwise from north [rad].

    Interpolation is linear in the north and east components (not in speed and direction),
    so a veering wind passes smoothly through the change of direction.
    """

    altitude_m: FloatArray
    speed_mps: FloatArray
    from_direction_rad: FloatArray

    def __post_init__(self) -> None:
        for name in ("altitude_m", "speed_mps", "from_direction_rad"):
            arr = np.asarray(getattr(self, name), dtype=np.float64)
            if arr.ndim != 1 or arr.size == 0 or not np.all(np.isfinite(arr)):
                raise ParameterError(name, "expected a non-empty 1-D array of finite numbers")
            object.__setattr__(self, name, arr)
        if not (self.altitude_m.size == self.speed_mps.size == self.from_direction_rad.size):
            raise ValueError("altitude_m, speed_mps, from_direction_rad: expected equal lengths")
        if np.any(np.diff(self.altitude_m) <= 0.0):
            raise ParameterError("altitude_m", "expected strictly increasing altitudes")
        if np.any(self.speed_mps < 0.0):
            raise ParameterError("speed_mps", "expected >= 0 m/s")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ProfileWind):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, k), getattr(other, k))
            for k in ("altitude_m", "speed_mps", "from_direction_rad")
        )

    __hash__ = None  # type: ignore[assignment]  # arrays: mutable, not hashable

    #: A table does not depend on the guidance.
    follows_guidance_tip = False

    def arrays(self, tip_altitude_m: float | None) -> WindArrays:
        """Wind table (independent of the phase of flight)."""
        towards = self.from_direction_rad + math.pi
        return (
            self.altitude_m.copy(),
            self.speed_mps * _fixed_order.elementwise(math.cos, towards),
            self.speed_mps * _fixed_order.elementwise(math.sin, towards),
        )

    def speed_at_release_mps(self) -> float:
        """Largest wind speed of the table [m/s] (used for the wind-to-airspeed ratio)."""
        return float(np.max(self.speed_mps))

    def surface_speed_mps(self) -> float:
        """Mean wind speed at 20 ft (6.1 m), interpolated in components [m/s]."""
        alt, north, east = self.arrays(None)
        h = 20.0 * _FT
        return math.hypot(float(np.interp(h, alt, north)), float(np.interp(h, alt, east)))


WindModel = RampWind | ProfileWind


# -- continuous turbulence ---------------------------------------------------------------------

_FT = 0.3048
_KT = 1852.0 / 3600.0
#: Altitude band of the low-altitude Dryden model, 10 ft to 1000 ft [m].
DRYDEN_FLOOR_M = 10.0 * _FT
DRYDEN_CEILING_M = 1000.0 * _FT
#: Wind speed at 20 ft that MIL-F-8785C names light, moderate and severe turbulence
#: (15, 30 and 45 kt) [m/s].
DRYDEN_INTENSITIES_W20_MPS: dict[str, float] = {
    "light": 15.0 * _KT,
    "moderate": 30.0 * _KT,
    "severe": 45.0 * _KT,
}


#: Largest W20 accepted [m/s]: about twice the handbook's severe 45 kt, beyond any airdrop.
MAX_W20_MPS = 50.0
#: Smallest node spacing of a gust realisation [m]: a tenth of the default, where the linear
#: interpolation loses 0.02 % of sigma; a 30 km release is then 300 000 nodes.
MIN_GUST_STEP_M = 0.1


def _pow(base: FloatArray, exponent: float) -> FloatArray:
    """``base ** exponent`` element by element with the C library's ``pow`` (numpy's power
    on arrays may dispatch to other code on another CPU, dropsim/_fixed_order.py)."""
    return _per_value(lambda v: math.pow(v, exponent), base)


def _per_value(f: Callable[[float], float], values: FloatArray) -> FloatArray:
    """``_fixed_order.elementwise(f, values)``, ``f`` called once per distinct value: the
    nodes of a realisation above the model's ceiling (most of them, for a release above
    305 m) share one scale length and intensity. Not for signed zeros (collapsed)."""
    distinct, inverse = np.unique(values, return_inverse=True)
    return np.asarray(_fixed_order.elementwise(f, distinct)[inverse.reshape(np.shape(values))])


@dataclass(frozen=True, eq=False, kw_only=True)
class GustProfile:
    """One realisation of horizontal turbulence along the descent, added to the mean wind.

    Attributes
    ----------
    altitude_m : ndarray, shape (n,)
        Strictly increasing altitudes [m].
    north_mps, east_mps : ndarray, shape (n,)
        Gust velocity components, NED [m/s]; linear between the nodes.
    """

    altitude_m: FloatArray
    north_mps: FloatArray
    east_mps: FloatArray

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GustProfile):
            return NotImplemented
        return all(
            np.array_equal(getattr(self, k), getattr(other, k))
            for k in ("altitude_m", "north_mps", "east_mps")
        )

    __hash__ = None  # type: ignore[assignment]  # arrays: mutable, not hashable

    def rms_mps(self, up_to_m: float | None = None) -> float:
        """Root mean square of the horizontal gust speed over the nodes [m/s], those at or
        below ``up_to_m`` if given."""
        keep = slice(None) if up_to_m is None else self.altitude_m <= up_to_m
        return math.sqrt(_fixed_order.mean(self.north_mps[keep] ** 2 + self.east_mps[keep] ** 2))


@dataclass(frozen=True, kw_only=True)
class DrydenGusts:
    """Horizontal continuous turbulence of the low-altitude Dryden model, per drop.

    MIL-F-8785C / MIL-HDBK-1797 below 1000 ft (h in feet): ``sigma_w = 0.1 W20``,
    ``sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)**0.4`` and
    ``L_u = L_v = h / (0.177 + 0.000823 h)**1.2``, with W20 the wind speed at 20 ft. Only
    the horizontal components are modelled, because the plant's wind input is horizontal.

    How a realisation is made (the modelling choices, all stated):

    - The field is frozen in the air mass, which the parafoil crosses at its airspeed
      ``V = hypot(Vh, Vv)`` whatever the wind (it drifts with the air), so the gusts it meets
      have the Dryden time scale ``L_u / V``. While it descends at ``Vv`` that is a
      correlation length ``L_u Vv / V`` in altitude, and the realisation is drawn as a
      function of altitude: a unit-variance first-order Gauss-Markov sequence, scaled by
      ``sigma_u(h)``. The descent is monotone, so the parafoil meets every
      node once; turns change ``Vv`` by a few per cent, and the time scale with it.
    - Both horizontal components use the first-order (longitudinal) Dryden form. With
      ``sigma_u = sigma_v`` and ``L_u = L_v`` the horizontal gust is then isotropic and is
      drawn in north and east directly, whatever the mean wind's or the parafoil's heading.
      Dryden's lateral spectrum is second order: the same variance, but a correlation
      ``exp(-r/L) (1 - r/2L)`` of integral scale ``L/2``. The component across the flight
      path therefore has about twice Dryden's low-frequency power here, the part that
      drifts the parafoil: conservative.
    - Below 10 ft the 10-ft values hold; above 1000 ft the 1000-ft values hold, where the
      model is isotropic with ``sigma_u = sigma_w`` and ``L_u = 1000 ft``. The handbook's
      blend into its medium/high-altitude model (1000 to 2000 ft) is not modelled.

    Attributes
    ----------
    w20_mps : float or None
        Wind speed at 20 ft (6.1 m) that sets the intensity [m/s] (>= 0); MIL-F-8785C calls
        15 / 30 / 45 kt light / moderate / severe (:data:`DRYDEN_INTENSITIES_W20_MPS`).
        ``None``: each drop's own mean surface wind (``surface_speed_mps`` of its wind),
        which is what the handbook's W20 is; a realisation needs it set (a copy with the
        drop's value, ``dataclasses.replace``).
    altitude_step_m : float
        Spacing of the realisation's nodes [m]. The gust is linear between nodes, which
        loses variance midway: 2 % of sigma at the default 1 m against the shortest
        correlation length of the default parafoil (11 m in altitude, at 10 ft). A scenario
        refuses a step above a quarter of its parafoil's shortest correlation length
        (at least :data:`MIN_GUST_STEP_M`)
        (:meth:`max_step_m`; 6 % lost there).

    References
    ----------
    MIL-F-8785C (1980) and MIL-HDBK-1797 (1997), their atmospheric-disturbance models: the
    Dryden spectra and the low-altitude intensities and scale lengths. The paper's own Monte Carlo
    (Slegers & Yakimenko 2011, section 6) had no turbulence.
    """

    w20_mps: float | None
    altitude_step_m: float = 1.0

    def __post_init__(self) -> None:
        w20 = self.w20_mps
        if w20 is not None and not (math.isfinite(w20) and 0.0 <= w20 <= MAX_W20_MPS):
            raise ParameterError(
                "w20_mps", f"expected 0 to {MAX_W20_MPS:g} m/s (severe is 23.1), got {w20!r}"
            )
        step = self.altitude_step_m
        if not (math.isfinite(step) and MIN_GUST_STEP_M <= step <= 10.0):
            raise ParameterError(
                "altitude_step_m", f"expected {MIN_GUST_STEP_M:g} <= step <= 10 m, got {step!r}"
            )

    @staticmethod
    def _h_ft(altitude_m: FloatArray) -> FloatArray:
        """Altitude in feet, held inside the model's 10-1000 ft band."""
        h_m = np.clip(np.asarray(altitude_m, dtype=np.float64), DRYDEN_FLOOR_M, DRYDEN_CEILING_M)
        return np.asarray(h_m / _FT)

    @classmethod
    def max_step_m(cls, *, airspeed_mps: float, sink_rate_mps: float) -> float:
        """Largest node spacing for a parafoil: a quarter of its shortest correlation length
        in altitude, ``L_u(10 ft) Vv / V / 4`` [m]."""
        return float(cls.scale_length_m(0.0)) * sink_rate_mps / airspeed_mps / 4.0

    def sigma_mps(self, altitude_m: FloatArray | float) -> FloatArray:
        """Intensity of each horizontal component, sigma_u = sigma_v [m/s]."""
        if self.w20_mps is None:
            raise ParameterError("w20_mps", "not set (set the drop's surface wind in a copy first)")
        h_ft = self._h_ft(np.asarray(altitude_m))
        return np.asarray(0.1 * self.w20_mps / _pow(0.177 + 0.000823 * h_ft, 0.4))

    @classmethod
    def scale_length_m(cls, altitude_m: FloatArray | float) -> FloatArray:
        """Scale length of the horizontal components, L_u = L_v [m]."""
        h_ft = cls._h_ft(np.asarray(altitude_m))
        return np.asarray(h_ft / _pow(0.177 + 0.000823 * h_ft, 1.2) * _FT)

    def realise(
        self,
        rng: np.random.Generator,
        *,
        top_altitude_m: float,
        airspeed_mps: float,
        sink_rate_mps: float,
    ) -> GustProfile:
        """Draw the gusts one drop meets from ``top_altitude_m`` to the ground.

        Parameters
        ----------
        rng : numpy.random.Generator
            The drop's gust stream; two standard normals per node are drawn, node by node
            from the ground up.
        top_altitude_m : float
            Highest altitude needed [m] (> 0); above it the top node's gust holds. The
            gusts below do not depend on it.
        airspeed_mps, sink_rate_mps : float
            The parafoil's airspeed and sink rate [m/s] (> 0), which turn the Dryden scale
            length into a correlation length in altitude.
        """
        for name, value in (
            ("top_altitude_m", top_altitude_m),
            ("airspeed_mps", airspeed_mps),
            ("sink_rate_mps", sink_rate_mps),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(name, f"expected > 0, got {value!r}")
        n = math.ceil(top_altitude_m / self.altitude_step_m) + 1
        alt = np.arange(n, dtype=np.float64) * self.altitude_step_m
        ell = self.scale_length_m(alt) * sink_rate_mps / airspeed_mps
        # From the ground up, two normals per node in node order: the gust at an altitude
        # does not depend on how high the realisation goes (a drop released higher meets
        # the same gusts below). Node k is correlated with node k-1 by exp(-step / ell),
        # ell taken at the lower node (at the default 1 m step the upper node's would change
        # the correlation by 2 % at most, at 10 ft, and far less above).
        a = _per_value(math.exp, -self.altitude_step_m / ell[:-1])
        gain = np.sqrt(1.0 - np.square(a)).tolist()
        xi = rng.standard_normal((n, 2))
        g_n, g_e = float(xi[0, 0]), float(xi[0, 1])
        north, east = [g_n], [g_e]
        for a_k, gain_k, (x_n, x_e) in zip(a.tolist(), gain, xi[1:].tolist(), strict=True):
            g_n = a_k * g_n + gain_k * x_n  # sequential: plain floats
            g_e = a_k * g_e + gain_k * x_e
            north.append(g_n)
            east.append(g_e)
        sigma = self.sigma_mps(alt)
        return GustProfile(
            altitude_m=alt, north_mps=np.array(north) * sigma, east_mps=np.array(east) * sigma
        )


def with_gusts(mean: WindArrays, gusts: GustProfile | None) -> WindArrays:
    """The mean wind table plus a gust realisation, on the union of their nodes.

    Both are piecewise linear in altitude, so the sum on the union of the nodes is exact
    (each is evaluated at the other's nodes by linear interpolation).
    """
    if gusts is None:
        return mean
    alt_m, north_m, east_m = mean
    alt = np.union1d(alt_m, gusts.altitude_m)
    return (
        alt,
        np.interp(alt, alt_m, north_m) + np.interp(alt, gusts.altitude_m, gusts.north_mps),
        np.interp(alt, alt_m, east_m) + np.interp(alt, gusts.altitude_m, gusts.east_mps),
    )
