"""The distributions a scenario disperses its uncertain inputs with, and their registry by
name (:data:`DISTRIBUTIONS`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from dropsim.errors import ParameterError

__all__ = [
    "DISTRIBUTIONS",
    "Distribution",
    "Fixed",
    "GaussMarkov",
    "Normal",
    "Uniform",
    "distribution_by_name",
]


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(name, f"expected a finite number, got {value!r}")
    return float(value)


@dataclass(frozen=True, kw_only=True)
class Normal:
    """Normal distribution N(mean, std^2), in the unit of the quantity it disperses.

    Attributes
    ----------
    mean : float
    std : float
        Standard deviation (>= 0; 0 gives ``mean`` on every draw).
    """

    mean: float
    std: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "mean", _finite("mean", self.mean))
        object.__setattr__(self, "std", _finite("std", self.std))
        if self.std < 0.0:
            raise ParameterError("std", f"expected a standard deviation >= 0, got {self.std!r}")

    def sample(self, rng: np.random.Generator) -> float:
        """One draw (one standard normal from ``rng``)."""
        return self.mean + self.std * float(rng.standard_normal())

    def scaled(self, factor: float) -> Normal:
        """The same distribution in another unit (every parameter times ``factor > 0``)."""
        return Normal(mean=self.mean * factor, std=self.std * factor)

    def shifted(self, offset: float) -> Normal:
        """The same distribution moved by ``offset``."""
        return Normal(mean=self.mean + offset, std=self.std)

    @property
    def expected_mean(self) -> float:
        """Mean of the distribution."""
        return self.mean

    @property
    def expected_std(self) -> float:
        """Standard deviation of the distribution."""
        return self.std

    @property
    def support(self) -> tuple[float, float]:
        """Smallest and largest value a draw can take."""
        if self.std == 0.0:
            return (self.mean, self.mean)
        return (-math.inf, math.inf)


@dataclass(frozen=True, kw_only=True)
class Uniform:
    """Uniform distribution on [low, high], in the unit of the quantity it disperses."""

    low: float
    high: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "low", _finite("low", self.low))
        object.__setattr__(self, "high", _finite("high", self.high))
        if not self.low <= self.high:
            raise ParameterError("high", f"expected high >= low = {self.low!r}, got {self.high!r}")

    def sample(self, rng: np.random.Generator) -> float:
        """One draw (one uniform from ``rng``)."""
        return self.low + (self.high - self.low) * float(rng.random())

    def scaled(self, factor: float) -> Uniform:
        """The same distribution in another unit (every parameter times ``factor > 0``)."""
        return Uniform(low=self.low * factor, high=self.high * factor)

    def shifted(self, offset: float) -> Uniform:
        """The same distribution moved by ``offset``."""
        return Uniform(low=self.low + offset, high=self.high + offset)

    @property
    def expected_mean(self) -> float:
        """Mean of the distribution."""
        return 0.5 * (self.low + self.high)

    @property
    def expected_std(self) -> float:
        """Standard deviation of the distribution, (high - low) / sqrt(12)."""
        return (self.high - self.low) / math.sqrt(12.0)

    @property
    def support(self) -> tuple[float, float]:
        """Smallest and largest value a draw can take."""
        return (self.low, self.high)


@dataclass(frozen=True, kw_only=True)
class Fixed:
    """A value without uncertainty; it draws nothing from the generator."""

    value: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", _finite("value", self.value))

    def sample(self, rng: np.random.Generator) -> float:
        """The value (``rng`` is not used)."""
        return self.value

    def scaled(self, factor: float) -> Fixed:
        """The same value in another unit."""
        return Fixed(value=self.value * factor)

    def shifted(self, offset: float) -> Fixed:
        """The value plus ``offset``."""
        return Fixed(value=self.value + offset)

    @property
    def expected_mean(self) -> float:
        """The value."""
        return self.value

    @property
    def expected_std(self) -> float:
        """Zero."""
        return 0.0

    @property
    def support(self) -> tuple[float, float]:
        """``(value, value)``."""
        return (self.value, self.value)


@dataclass(frozen=True, kw_only=True)
class GaussMarkov:
    """A random error profile in altitude: a first-order Gauss-Markov process.

    Each horizontal component (north, east) of the error is an independent stationary
    process of standard deviation ``std`` whose correlation between two altitudes ``dz``
    apart is ``exp(-|dz| / correlation_length_m)``; it is drawn on nodes
    ``altitude_step_m`` apart from the ground up (:meth:`realise`) and is linear between
    them. Not a scalar distribution: the quantity that uses it draws a whole profile from
    its own generator. See ``docs/model/atmosphere-and-site.md#forecast-uncertainty``.

    Attributes
    ----------
    std : float
        Standard deviation of each component [m/s] (>= 0).
    correlation_length_m : float
        Correlation length in altitude [m] (> 0).
    altitude_step_m : float
        Spacing of the nodes [m] (> 0, at most a quarter of the correlation length).
    """

    std: float
    correlation_length_m: float
    altitude_step_m: float = 10.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "std", _finite("std", self.std))
        for name in ("correlation_length_m", "altitude_step_m"):
            object.__setattr__(self, name, _finite(name, getattr(self, name)))
        if self.std < 0.0:
            raise ParameterError("std", f"expected a standard deviation >= 0, got {self.std!r}")
        if not self.correlation_length_m > 0.0:
            raise ParameterError(
                "correlation_length_m", f"expected > 0 m, got {self.correlation_length_m!r}"
            )
        if not 0.0 < self.altitude_step_m <= 0.25 * self.correlation_length_m:
            raise ParameterError(
                "altitude_step_m",
                "expected 0 < step <= a quarter of the correlation length "
                f"({0.25 * self.correlation_length_m:g} m), got {self.altitude_step_m!r}",
            )

    def sample(self, rng: np.random.Generator) -> float:
        """Not a scalar: raises (use :meth:`realise`)."""
        raise TypeError("a GaussMarkov error profile is drawn with realise(), not sample()")

    def realise(
        self, rng: np.random.Generator, top_altitude_m: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One realisation ``(altitude_m, north_mps, east_mps)`` from 0 to at least
        ``top_altitude_m``: two standard normals per node, node by node from the ground up
        (so the error at an altitude does not depend on how high the profile goes)."""
        n = max(1, math.ceil(max(top_altitude_m, 0.0) / self.altitude_step_m)) + 1
        alt = np.arange(n, dtype=np.float64) * self.altitude_step_m
        a = math.exp(-self.altitude_step_m / self.correlation_length_m)
        gain = math.sqrt(1.0 - a * a)
        xi = rng.standard_normal((n, 2))
        out = np.empty((n, 2))
        out[0] = xi[0]
        for k in range(1, n):
            out[k] = a * out[k - 1] + gain * xi[k]
        return alt, self.std * out[:, 0], self.std * out[:, 1]

    def scaled(self, factor: float) -> GaussMarkov:
        """The same process with its standard deviation in another unit."""
        return replace(self, std=self.std * factor)

    def shifted(self, offset: float) -> GaussMarkov:
        """Not defined for a zero-mean error profile."""
        raise TypeError("a GaussMarkov error profile has zero mean: it cannot be shifted")

    @property
    def expected_mean(self) -> float:
        """Zero (a zero-mean error)."""
        return 0.0

    @property
    def expected_std(self) -> float:
        """The standard deviation of each component [m/s]."""
        return self.std

    @property
    def support(self) -> tuple[float, float]:
        """Unbounded (a point when ``std`` is 0)."""
        return (0.0, 0.0) if self.std == 0.0 else (-math.inf, math.inf)


Distribution = Normal | Uniform | Fixed | GaussMarkov

#: Registry of the distributions by name, with their parameter names in order.
DISTRIBUTIONS: Mapping[str, tuple[type[Distribution], tuple[str, ...]]] = {
    "fixed": (Fixed, ("value",)),
    "gauss_markov": (GaussMarkov, ("std", "correlation_length_m")),
    "normal": (Normal, ("mean", "std")),
    "uniform": (Uniform, ("low", "high")),
}


def distribution_by_name(name: str, parameters: Mapping[str, float]) -> Distribution:
    """Build a registered distribution from its name and parameters.

    Parameters
    ----------
    name : str
        One of :data:`DISTRIBUTIONS` (``fixed``, ``normal``, ``uniform``).
    parameters : mapping of str to float
        Exactly the distribution's parameters (``value``; ``mean``, ``std``; ``low``,
        ``high``), in the unit of the dispersed quantity.

    Raises
    ------
    ValueError
        For an unknown name (the message lists the valid ones), missing or unexpected
        parameters, or invalid values (a negative standard deviation, high < low).
    """
    try:
        cls, names = DISTRIBUTIONS[name]
    except KeyError:
        valid = ", ".join(sorted(DISTRIBUTIONS))
        raise ValueError(f"unknown distribution {name!r} (expected one of: {valid})") from None
    unexpected = sorted(set(parameters) - set(names))
    if unexpected:
        raise ParameterError(
            unexpected[0],
            f"unknown parameter of a {name} distribution (expected: {', '.join(names)})",
        )
    missing = [p for p in names if p not in parameters]
    if missing:
        raise ParameterError(
            missing[0], f"missing parameter of a {name} distribution (expected: {', '.join(names)})"
        )
    if cls is Normal:
        return Normal(mean=parameters["mean"], std=parameters["std"])
    if cls is Uniform:
        return Uniform(low=parameters["low"], high=parameters["high"])
    if cls is GaussMarkov:
        return GaussMarkov(
            std=parameters["std"], correlation_length_m=parameters["correlation_length_m"]
        )
    return Fixed(value=parameters["value"])
