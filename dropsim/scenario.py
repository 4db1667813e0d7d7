"""Scenarios: a nominal drop, its dispersions and the campaign settings, and the seeded
sampling of one deterministic :class:`~dropsim.sim.DropConfig` per drop.

A :class:`Scenario` is the "stochastic twin" of a drop: it holds the nominal configuration
and the distributions of the uncertain inputs, and :meth:`Scenario.sample` turns
``(root seed, drop index)`` into a plain :class:`~dropsim.sim.DropConfig` that the simulator
flies. A drop is a pure function of (scenario, root seed, drop index).

Seeding
-------
The drop's seed sequence is ``SeedSequence(root_seed, spawn_key=(drop_index,))``. Inside a
drop every named stream has its own child with a fixed stream index (:data:`STREAMS`)::

    SeedSequence(root_seed, spawn_key=(drop_index, k))

which is exactly the k-th child that ``SeedSequence(root_seed, spawn_key=(drop_index,))``
spawns. The scalar dispersions go one level further, one grandchild per quantity
(``spawn_key=(drop_index, k, j)``, ``stream`` and ``index`` of the registry :data:`DISPERSED`), so
that changing the distribution of one quantity (a ``Fixed`` that draws nothing becoming a
``Normal``) leaves the draws of every other quantity unchanged. Adding a stream or a quantity
at a new index never reshuffles the existing ones.

References
----------
Slegers & Yakimenko (2011), section 6 (the Monte Carlo case); Scientific Python SPEC 7
(``SeedSequence`` spawning).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from dropsim import _fixed_order
from dropsim.frames import Site, wrap_angle
from dropsim.gnc.guidance import guidance_law
from dropsim.sim import MAX_RELEASE_ALTITUDE_M, DropConfig
from dropsim.truth.aircraft import Bundles
from dropsim.truth.atmosphere import Atmosphere
from dropsim.truth.dynamics import trim
from dropsim.truth.parafoil import ParafoilParams, with_mass
from dropsim.truth.sensors import (
    MEASUREMENT_NAMES,
    SensorBiases,
    SensorErrors,
    draw_biases,
)
from dropsim.truth.wind import DrydenGusts, GustProfile, ProfileWind, RampWind

__all__ = [
    "DISPERSED",
    "DISPERSED_BY_FIELD",
    "DISPERSION_GROUPS",
    "DISTRIBUTIONS",
    "MAX_DROPS",
    "MAX_ROOT_SEED",
    "STREAMS",
    "CampaignSettings",
    "DispersedQuantity",
    "Dispersions",
    "Distribution",
    "Fixed",
    "FromFiles",
    "InputFile",
    "Normal",
    "SampledDrop",
    "Scenario",
    "distribution_by_name",
    "forecast_wind_ned_mps",
    "input_files_digest",
    "mean_wind_below_ned_mps",
    "seed_text",
    "stream_seed",
]

#: What a scenario name may be: a plain file name, since it names the default output folder.
_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")

#: Fixed stream index of every named per-drop random stream (the second spawn-key entry).
STREAMS: Mapping[str, int] = {
    "release": 0,
    "wind": 1,
    "sensor_biases": 2,
    "sensor_noise": 3,
    "gusts": 4,
    "vehicle": 5,
    "forecast": 6,
}
#: Most drops in one campaign (documented in docs/reference/exit-codes.md#input-limits).
MAX_DROPS = 10**8
#: Largest root seed accepted: seeds are stored in a signed 64-bit column of the results.
MAX_ROOT_SEED = 2**63 - 1
#: A dispersed release altitude must stay above ground at this many standard deviations.
RELEASE_ALTITUDE_SIGMAS = 6.0


# -- distributions ------------------------------------------------------------------------------


def _finite(name: str, value: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{name}: expected a finite number, got {value!r}")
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
            raise ValueError(f"std: expected a standard deviation >= 0, got {self.std!r}")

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
            raise ValueError(f"high: expected high >= low = {self.low!r}, got {self.high!r}")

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
            raise ValueError(f"std: expected a standard deviation >= 0, got {self.std!r}")
        if not self.correlation_length_m > 0.0:
            raise ValueError(
                f"correlation_length_m: expected > 0 m, got {self.correlation_length_m!r}"
            )
        if not 0.0 < self.altitude_step_m <= 0.25 * self.correlation_length_m:
            raise ValueError(
                "altitude_step_m: expected 0 < step <= a quarter of the correlation length "
                f"({0.25 * self.correlation_length_m:g} m), got {self.altitude_step_m!r}"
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
        raise ValueError(
            f"{unexpected[0]}: unknown parameter of a {name} distribution "
            f"(expected: {', '.join(names)})"
        )
    missing = [p for p in names if p not in parameters]
    if missing:
        raise ValueError(
            f"{missing[0]}: missing parameter of a {name} distribution "
            f"(expected: {', '.join(names)})"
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


# -- scenario -----------------------------------------------------------------------------------


@dataclass
class DropDraft:
    """The parts of a drop that dispersed quantities change, while one drop is drawn.

    Mutable on purpose and private to the sampler: each :class:`DispersedQuantity` applies
    its draw to it, then the sampler builds the frozen :class:`~dropsim.sim.DropConfig`.

    Attributes
    ----------
    release_north_m, release_east_m, release_altitude_m : float
        Release point [m].
    wind : RampWind or ProfileWind
        The true wind.
    truth_parafoil : ParafoilParams
        The vehicle the truth flies (the flight software keeps the nominal one).
    ensemble : tuple of ProfileWind
        The members of a forecast ensemble (empty without one).
    drawn : dict of str to float
        The value recorded for a quantity whose ``record`` is ``None``, by field.
    """

    release_north_m: float
    release_east_m: float
    release_altitude_m: float
    wind: RampWind | ProfileWind
    truth_parafoil: ParafoilParams
    ensemble: tuple[ProfileWind, ...] = ()
    drawn: dict[str, float] = dataclasses.field(default_factory=dict)


def _ramp(draft: DropDraft) -> RampWind:
    wind = draft.wind
    assert isinstance(wind, RampWind)  # Scenario checks the wind model of each quantity
    return wind


def _add_north(d: DropDraft, v: float) -> None:
    d.release_north_m = d.release_north_m + v


def _add_east(d: DropDraft, v: float) -> None:
    d.release_east_m = d.release_east_m + v


def _add_altitude(d: DropDraft, v: float) -> None:
    d.release_altitude_m = d.release_altitude_m + v


def _set_wind_speed(d: DropDraft, v: float) -> None:
    d.wind = replace(_ramp(d), speed_mps=max(0.0, v))


def _set_wind_towards(d: DropDraft, v: float) -> None:
    d.wind = replace(_ramp(d), towards_rad=float(wrap_angle(v)))


def _set_wind_increment(d: DropDraft, v: float) -> None:
    d.wind = replace(_ramp(d), ground_increment_mps=v)


def _set_parafoil_mass(d: DropDraft, v: float) -> None:
    # every part scaled alike: the inertia moves with the mass (docs/reference/vehicle.md#parts)
    d.truth_parafoil = with_mass(d.truth_parafoil, v)


def _profile(draft: DropDraft) -> ProfileWind:
    wind = draft.wind
    assert isinstance(wind, ProfileWind)  # Scenario checks the wind model of each quantity
    return wind


def _draw_member(d: DropDraft, dist: Distribution, rng: np.random.Generator) -> None:
    """An ensemble member, each with probability 1/n (a ``Fixed``: the forecast kept)."""
    if isinstance(dist, Fixed) or not d.ensemble:
        d.drawn["forecast_member"] = -1.0
        return
    n = len(d.ensemble)
    k = min(n - 1, int(rng.integers(n)))
    d.wind = d.ensemble[k]
    d.drawn["forecast_member"] = float(k)


def _draw_speed_scale(d: DropDraft, dist: Distribution, rng: np.random.Generator) -> None:
    v = max(0.0, dist.sample(rng))
    wind = _profile(d)
    d.wind = replace(wind, speed_mps=wind.speed_mps * v)
    d.drawn["forecast_speed_scale"] = v


def _draw_rotation(d: DropDraft, dist: Distribution, rng: np.random.Generator) -> None:
    v = dist.sample(rng)
    wind = _profile(d)
    d.wind = replace(wind, from_direction_rad=wind.from_direction_rad + v)
    d.drawn["forecast_rotation_rad"] = v


def _draw_error_profile(d: DropDraft, dist: Distribution, rng: np.random.Generator) -> None:
    """Add a Gauss-Markov error profile to the wind, in north/east components, on the
    union of the table's and the error's nodes (both linear between their nodes)."""
    if not isinstance(dist, GaussMarkov) or dist.std == 0.0:
        d.drawn["forecast_error_rms_mps"] = 0.0  # a Fixed (budget at its mean): no error
        return
    wind = _profile(d)
    top = max(float(wind.altitude_m[-1]), d.release_altitude_m)
    err_alt, err_n, err_e = dist.realise(rng, top)
    alt, north, east = wind.arrays(None)
    grid = np.union1d(alt, err_alt[err_alt >= alt[0]])
    n = np.interp(grid, alt, north) + np.interp(grid, err_alt, err_n)
    e = np.interp(grid, alt, east) + np.interp(grid, err_alt, err_e)
    d.wind = ProfileWind(
        altitude_m=grid,
        speed_mps=np.hypot(n, e),
        from_direction_rad=_fixed_order.elementwise(math.atan2, -e, -n),  # from = towards + pi
    )
    keep = err_alt <= d.release_altitude_m
    d.drawn["forecast_error_rms_mps"] = math.sqrt(
        _fixed_order.mean(err_n[keep] ** 2 + err_e[keep] ** 2)
    )


def _wind_summary(wind: RampWind | ProfileWind) -> tuple[float, float, float]:
    """(speed aloft, direction towards, ground increment) of a wind, for the inputs record.

    For a profile: the largest speed of the table (as ``speed_at_release_mps``), the
    direction towards which the top row blows, and the bottom-row minus top-row speed.
    """
    if isinstance(wind, RampWind):
        return wind.speed_mps, wind.towards_rad, wind.ground_increment_mps
    heading = float(wrap_angle(float(wind.from_direction_rad[-1]) + math.pi))
    increment = float(wind.speed_mps[0] - wind.speed_mps[-1])
    return wind.speed_at_release_mps(), heading, increment


#: Factor from the unit of a YAML key to the SI unit of its field.
UNIT_FACTORS: Mapping[str, float] = {
    "m": 1.0,
    "m/s": 1.0,
    "kg": 1.0,
    "deg": math.pi / 180.0,
    "1": 1.0,
}
#: The scalar distributions (a row's ``accepts`` by default).
SCALAR_DISTRIBUTIONS: tuple[type, ...] = (Normal, Uniform, Fixed)


@dataclass(frozen=True, kw_only=True)
class DispersedQuantity:
    """One row of the registry of dispersed quantities (:data:`DISPERSED`).

    Everything that reads, writes, draws, summarises or budgets a dispersion iterates the
    registry; adding a quantity is adding one row (see ``docs/reference/dispersions.md``).

    Attributes
    ----------
    field : str
        Name of the quantity in :class:`Dispersions` (SI unit in the name):
        ``release_north_m``.
    group, yaml_key : str
        Its key in a scenario file: ``dispersions.<group>.<yaml_key>``.
    unit : str
        Unit of the YAML key, one of :data:`UNIT_FACTORS`.
    stream : str
        The drop's named random stream it draws from (:data:`STREAMS`).
    index : int
        Its grandchild index in that stream: its draws come from
        ``SeedSequence(root_seed, spawn_key=(drop, STREAMS[stream], index))``. Never reuse
        or renumber an index: that would reshuffle the committed campaigns.
    column : str
        The impacts-table column recording the value flown.
    source : str
        The error source of the budget it belongs to (several quantities may share one).
    label : str
        Words for people (the resolved summary).
    offset : bool
        True: the draw is an offset added to the nominal, and an undispersed quantity is
        ``Fixed(0)``. False: the draw is the value itself, replacing the nominal; an
        undispersed quantity is ``None`` (the nominal is kept).
    apply : callable or None
        ``apply(draft, value)`` puts one draw (SI) into the :class:`DropDraft`.
    record : callable or None
        ``record(config)`` is the value written in ``column`` for a drop's configuration;
        ``None``: the value ``draw`` put in ``draft.drawn[field]``.
    draw : callable or None
        For a quantity that is more than one number (an error profile, an ensemble
        member): ``draw(draft, distribution, rng)`` gets the quantity's own generator and
        draws from it whatever it needs; used instead of ``apply``.
    accepts : tuple of type
        The distributions the quantity may be given (default the scalar ones).
    from_wind_section : bool
        True: set by the scenario's wind section (an ensemble), not under ``dispersions``.
    always_recorded : bool
        True: the column is in every impacts table; False: only when the scenario
        disperses the quantity (so that adding a row leaves older tables' columns alone).
    winds : tuple of type
        The wind models it applies to (empty: any).
    from_key : str
        For a wind direction given towards: the YAML key of the same quantity as a
        meteorological direction (the value differs by 180 deg); '' otherwise.
    refused_keys : tuple of str
        Former or ambiguous YAML keys refused with a hint naming ``yaml_key`` (and
        ``from_key``).
    truth_only : bool
        True for a property of the vehicle the flight software does not know.
    """

    field: str
    group: str
    yaml_key: str
    unit: str
    stream: str
    index: int
    column: str
    source: str
    label: str
    offset: bool
    apply: Callable[[DropDraft, float], None] | None = dataclasses.field(
        default=None, compare=False, repr=False
    )
    record: Callable[[DropConfig], float] | None = dataclasses.field(
        default=None, compare=False, repr=False
    )
    draw: Callable[[DropDraft, Distribution, np.random.Generator], None] | None = dataclasses.field(
        default=None, compare=False, repr=False
    )
    accepts: tuple[type, ...] = SCALAR_DISTRIBUTIONS
    from_wind_section: bool = False
    always_recorded: bool = True
    winds: tuple[type, ...] = ()
    from_key: str = ""
    refused_keys: tuple[str, ...] = ()
    truth_only: bool = False

    def __post_init__(self) -> None:
        if self.stream not in STREAMS:
            raise ValueError(f"stream: unknown stream {self.stream!r}")
        if self.unit not in UNIT_FACTORS:
            raise ValueError(f"unit: expected one of {', '.join(UNIT_FACTORS)}")
        if (self.apply is None) == (self.draw is None):
            raise ValueError(f"{self.field}: expected exactly one of apply or draw")

    @property
    def factor(self) -> float:
        """From the YAML key's unit to the field's SI unit."""
        return UNIT_FACTORS[self.unit]

    def default(self) -> Distribution | None:
        """The distribution of a quantity the scenario does not disperse."""
        return Fixed(value=0.0) if self.offset else None


#: The registry of dispersed quantities, in the order of the files, the table and the budget.
DISPERSED: tuple[DispersedQuantity, ...] = (
    DispersedQuantity(
        field="release_north_m", group="release", yaml_key="north_offset_m", unit="m",
        stream="release", index=0, column="release_north_m", source="release",
        label="release north offset", offset=True, apply=_add_north,
        record=lambda c: c.release_north_m,
    ),
    DispersedQuantity(
        field="release_east_m", group="release", yaml_key="east_offset_m", unit="m",
        stream="release", index=1, column="release_east_m", source="release",
        label="release east offset", offset=True, apply=_add_east,
        record=lambda c: c.release_east_m,
    ),
    DispersedQuantity(
        field="release_altitude_m", group="release", yaml_key="altitude_offset_m", unit="m",
        stream="release", index=2, column="release_altitude_m", source="release",
        label="release altitude offset", offset=True, apply=_add_altitude,
        record=lambda c: c.release_altitude_m,
    ),
    DispersedQuantity(
        field="wind_speed_mps", group="wind", yaml_key="speed_mps", unit="m/s",
        stream="wind", index=0, column="wind_speed_mps", source="wind_speed",
        label="wind speed", offset=False, apply=_set_wind_speed,
        record=lambda c: _wind_summary(c.wind)[0], winds=(RampWind,),
    ),
    DispersedQuantity(
        field="wind_towards_rad", group="wind", yaml_key="towards_deg", unit="deg",
        stream="wind", index=1, column="wind_towards_rad", source="wind_direction",
        label="wind direction (towards)", offset=False, apply=_set_wind_towards,
        record=lambda c: _wind_summary(c.wind)[1], winds=(RampWind,),
        from_key="from_deg", refused_keys=("heading_deg",),
    ),
    DispersedQuantity(
        field="wind_ground_increment_mps", group="wind", yaml_key="ground_increment_mps",
        unit="m/s", stream="wind", index=2, column="wind_ground_increment_mps",
        source="wind_increment", label="wind ground increment", offset=False,
        apply=_set_wind_increment, record=lambda c: _wind_summary(c.wind)[2],
        winds=(RampWind,),
    ),
    DispersedQuantity(
        field="parafoil_mass_kg", group="parafoil", yaml_key="mass_kg", unit="kg",
        stream="vehicle", index=0, column="parafoil_mass_kg", source="parafoil_mass",
        label="parafoil mass", offset=False, apply=_set_parafoil_mass,
        record=lambda c: c.flown_parafoil.mass_kg, always_recorded=False, truth_only=True,
    ),
    # Forecast uncertainty of a profile (a sounding), applied in this order to the forecast:
    # the ensemble member, the speed scale, the direction rotation, the error profile.
    DispersedQuantity(
        field="forecast_member", group="forecast", yaml_key="member", unit="1",
        stream="forecast", index=0, column="forecast_member", source="forecast_member",
        label="forecast ensemble member", offset=False, draw=_draw_member,
        always_recorded=False, winds=(ProfileWind,), from_wind_section=True,
    ),
    DispersedQuantity(
        field="forecast_speed_scale", group="forecast", yaml_key="speed_scale", unit="1",
        stream="forecast", index=1, column="forecast_speed_scale", source="forecast_speed",
        label="forecast speed scale", offset=False, draw=_draw_speed_scale,
        always_recorded=False, winds=(ProfileWind,),
    ),
    DispersedQuantity(
        field="forecast_rotation_rad", group="forecast", yaml_key="rotation_deg", unit="deg",
        stream="forecast", index=2, column="forecast_rotation_rad",
        source="forecast_direction", label="forecast direction rotation (clockwise)",
        offset=False, draw=_draw_rotation, always_recorded=False, winds=(ProfileWind,),
    ),
    DispersedQuantity(
        field="forecast_error_rms_mps", group="forecast", yaml_key="error_profile",
        unit="m/s", stream="forecast", index=3, column="forecast_error_rms_mps",
        source="forecast_error_profile", label="forecast error profile (Gauss-Markov)",
        offset=False, draw=_draw_error_profile, accepts=(GaussMarkov, Fixed),
        always_recorded=False, winds=(ProfileWind,),
    ),
)  # fmt: skip
#: The value recorded for a drawn quantity that a drop does not draw (the nominal drop).
_UNDRAWN: Mapping[str, float] = {"forecast_member": -1.0, "forecast_speed_scale": 1.0}
#: The registry by field name.
DISPERSED_BY_FIELD: Mapping[str, DispersedQuantity] = {q.field: q for q in DISPERSED}
#: The YAML groups under ``dispersions``, in file order.
DISPERSION_GROUPS: tuple[str, ...] = tuple(dict.fromkeys(q.group for q in DISPERSED))


def _dispersions_from(values: dict[str, Distribution | None]) -> Dispersions:
    return Dispersions(**values)


class Dispersions:
    """Distributions of the uncertain inputs of a drop (SI units), one per quantity of the
    registry :data:`DISPERSED`; immutable.

    Build it with keyword arguments named by the quantities' fields
    (``Dispersions(release_north_m=Normal(mean=0.0, std=50.0))``); read a quantity as an
    attribute (``d.release_north_m``) or with :meth:`get`. An offset quantity not given is
    ``Fixed(0)``; a value quantity not given is ``None`` (the nominal value is kept).
    Sensor biases are not listed here: their sigmas are the scenario's
    :class:`~dropsim.truth.sensors.SensorErrors`.

    The quantities today: ``release_north_m``, ``release_east_m``, ``release_altitude_m``
    (offsets of the release point [m]); ``wind_speed_mps`` (W, the ramp wind speed aloft
    [m/s]; a negative draw is clipped to 0), ``wind_towards_rad`` (the direction the ramp
    wind blows towards, clockwise from north [rad], wrapped to (-pi, pi]),
    ``wind_ground_increment_mps`` (WF [m/s]); ``parafoil_mass_kg`` (the mass of the vehicle
    flown [kg], truth only: the flight software keeps the nominal).

    References
    ----------
    Slegers & Yakimenko (2011), section 6.
    """

    __slots__ = ("_values",)
    _values: dict[str, Distribution | None]

    def __init__(self, **distributions: Distribution | None) -> None:
        unknown = sorted(set(distributions) - set(DISPERSED_BY_FIELD))
        if unknown:
            valid = ", ".join(DISPERSED_BY_FIELD)
            raise ValueError(f"{unknown[0]}: unknown dispersed quantity (expected one of: {valid})")
        values: dict[str, Distribution | None] = {}
        for q in DISPERSED:
            dist = distributions.get(q.field, q.default())
            if dist is None and q.offset:
                dist = q.default()
            if dist is not None and not isinstance(dist, q.accepts):
                names = " or ".join(t.__name__ for t in q.accepts)
                raise ValueError(f"{q.field}: expected a {names} distribution")
            values[q.field] = dist
        object.__setattr__(self, "_values", values)

    def get(self, name: str) -> Distribution | None:
        """The distribution of a quantity by field name (``None``: not dispersed)."""
        try:
            return self._values[name]
        except KeyError:
            valid = ", ".join(DISPERSED_BY_FIELD)
            raise ValueError(
                f"{name}: unknown dispersed quantity (expected one of: {valid})"
            ) from None

    def __getattr__(self, name: str) -> Distribution | None:
        if name.startswith("_"):
            raise AttributeError(name)
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f"Dispersions has no quantity {name!r}") from None

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError("Dispersions is immutable: use replace()")

    def __reduce__(
        self,
    ) -> tuple[Callable[..., Dispersions], tuple[dict[str, Distribution | None]]]:
        return (_dispersions_from, (dict(self._values),))  # for the worker processes

    def replace(self, **changes: Distribution | None) -> Dispersions:
        """A copy with some quantities changed."""
        return Dispersions(**{**self._values, **changes})

    def items(self) -> list[tuple[DispersedQuantity, Distribution | None]]:
        """Every quantity of the registry with its distribution, registry order."""
        return [(q, self._values[q.field]) for q in DISPERSED]

    def is_dispersed(self, name: str) -> bool:
        """Whether a quantity draws a random value (a distribution of non-zero width)."""
        dist = self.get(name)
        return dist is not None and dist.expected_std > 0.0

    @property
    def disperses_wind(self) -> bool:
        """Whether any wind quantity is set per drop (a value quantity not ``None``)."""
        return any(d is not None for q, d in self.items() if q.group == "wind")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Dispersions):
            return NotImplemented
        return self._values == other._values

    def __hash__(self) -> int:
        return hash(tuple(self._values.items()))

    def __repr__(self) -> str:
        shown = ", ".join(f"{k}={v!r}" for k, v in self._values.items() if v is not None)
        return f"Dispersions({shown})"


@dataclass(frozen=True, kw_only=True)
class CampaignSettings:
    """How many drops a campaign flies and from which root seed.

    Attributes
    ----------
    n_drops : int
        Number of drops, 1 to :data:`MAX_DROPS`. Paper, section 6: 100.
    root_seed : int
        Root entropy of every drop's ``SeedSequence``, 0 <= root_seed <= 2**63 - 1.
    """

    n_drops: int = 100
    root_seed: int = 0

    def __post_init__(self) -> None:
        n = self.n_drops
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 1 <= n <= MAX_DROPS:
            raise ValueError(
                f"n_drops: expected an integer 1 to {MAX_DROPS} (10^8), got {_short_int(n)}"
            )
        object.__setattr__(self, "n_drops", int(n))
        object.__setattr__(self, "root_seed", _check_root_seed(self.root_seed))


def _short_int(n: object) -> str:
    """An integer for a message: in full up to 20 digits, else its digit count."""
    if isinstance(n, int | np.integer) and not isinstance(n, bool) and abs(int(n)) >= 10**20:
        return f"an integer of about {int((int(n).bit_length() - 1) * math.log10(2)) + 1} digits"
    return repr(n)


def _check_root_seed(seed: int) -> int:
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer):
        raise ValueError(f"root_seed: expected an integer, got {seed!r}")
    if not 0 <= seed <= MAX_ROOT_SEED:
        raise ValueError(f"root_seed: expected 0 <= seed <= 2**63 - 1, got {_short_int(seed)}")
    return int(seed)


def _check_drop_index(drop_index: int) -> int:
    if isinstance(drop_index, bool) or not isinstance(drop_index, int | np.integer):
        raise ValueError(f"drop_index: expected an integer, got {drop_index!r}")
    if drop_index < 0:
        raise ValueError(f"drop_index: expected >= 0, got {_short_int(drop_index)}")
    return int(drop_index)


def stream_seed(root_seed: int, drop_index: int, stream: str) -> np.random.SeedSequence:
    """Seed sequence of one named stream of one drop.

    Parameters
    ----------
    root_seed : int
        Campaign root seed.
    drop_index : int
        Index of the drop (>= 0).
    stream : str
        A name of :data:`STREAMS`.

    Returns
    -------
    numpy.random.SeedSequence
        ``SeedSequence(root_seed, spawn_key=(drop_index, STREAMS[stream]))``, the same as the
        corresponding child spawned by the drop's ``SeedSequence(root_seed,
        spawn_key=(drop_index,))``.
    """
    try:
        k = STREAMS[stream]
    except KeyError:
        valid = ", ".join(STREAMS)
        raise ValueError(f"unknown stream {stream!r} (expected one of: {valid})") from None
    seed = _check_root_seed(root_seed)
    index = _check_drop_index(drop_index)
    return np.random.SeedSequence(seed, spawn_key=(index, k))


def seed_text(root_seed: int, drop_index: int) -> str:
    """The description of a drop's seed sequence written in its ``seed`` column."""
    return f"SeedSequence({root_seed}, spawn_key=({drop_index},))"


def _quantity_rng(
    root_seed: int, drop_index: int, stream: str, quantity: int
) -> np.random.Generator:
    ss = np.random.SeedSequence(root_seed, spawn_key=(drop_index, STREAMS[stream], quantity))
    return np.random.default_rng(ss)


def _apply(
    d: Dispersions, draft: DropDraft, seed: int, index: int, *, group: str | None = None
) -> None:
    """Draw every quantity ``d`` sets (of one group, or all) from its own grandchild stream
    and apply it to the draft."""
    for q, dist in d.items():
        if dist is None or (group is not None and q.group != group):
            continue
        rng = _quantity_rng(seed, index, q.stream, q.index)
        if q.draw is not None:
            q.draw(draft, dist, rng)
        else:
            assert q.apply is not None  # DispersedQuantity checks one of the two is set
            q.apply(draft, dist.sample(rng))


@dataclass(frozen=True, kw_only=True)
class SampledDrop:
    """One drop of a campaign, ready for :func:`dropsim.sim.simulate_drop`.

    Attributes
    ----------
    config : DropConfig
        The deterministic configuration of the drop.
    rng : numpy.random.Generator
        The drop's ``sensor_noise`` stream, to pass to ``simulate_drop``.
    inputs : dict of str to float, int or str
        Every sampled input, flat, SI units: the ``column`` of every quantity of
        :data:`DISPERSED` (``release_north_m``, ``release_east_m``, ``release_altitude_m``,
        ``wind_speed_mps``, ``wind_towards_rad``, ``wind_ground_increment_mps``; and those
        recorded only when dispersed, e.g. ``parafoil_mass_kg``), ``gust_rms_mps`` (with
        gusts only: the RMS horizontal gust speed from the ground to the nominal release
        altitude, so that it does not depend on the release dispersion; 0 for the nominal drop),
        ``sensor_bias_<channel>`` for the twelve measurement
        channels (``dropsim.truth.sensors.MEASUREMENT_NAMES``), ``wind_to_airspeed_ratio``,
        ``root_seed``, ``drop_index`` and ``seed`` (a text description of the drop's seed
        sequence).
    """

    config: DropConfig
    rng: np.random.Generator = field(compare=False, repr=False)
    inputs: dict[str, float | int | str]


def _wind_at_ned_mps(wind: RampWind | ProfileWind, altitude_m: float) -> tuple[float, float]:
    """Wind at an altitude before the turn initiation point, NED [m/s]."""
    alt, north, east = wind.arrays(None)
    return float(np.interp(altitude_m, alt, north)), float(np.interp(altitude_m, alt, east))


def _highest(dist: Distribution, base: float) -> float:
    """Highest value of ``base + draw``, counting RELEASE_ALTITUDE_SIGMAS sigma for a normal."""
    if isinstance(dist, Normal):
        return base + (dist.mean + RELEASE_ALTITUDE_SIGMAS * dist.std)
    return base + dist.support[1]


def _lowest(dist: Distribution, base: float) -> float:
    """Lowest value of ``base + draw``, counting RELEASE_ALTITUDE_SIGMAS sigma for a normal."""
    if isinstance(dist, Normal):
        return base + (dist.mean - RELEASE_ALTITUDE_SIGMAS * dist.std)
    return base + dist.support[0]


def forecast_wind_ned_mps(wind: RampWind | ProfileWind, altitude_m: float) -> tuple[float, float]:
    """The forecast a flight software starts from: the wind at the release altitude, NED [m/s].

    For the section 6 ramp that is its W along its direction (the ramp starts below, at the
    turn initiation point); for a profile, the table interpolated in components at the
    release. (A scenario file's default prior wind and assumed wind direction are the mean
    wind below the release, :func:`mean_wind_below_ned_mps`.)
    """
    return _wind_at_ned_mps(wind, altitude_m)


#: Altitude step of the descent-time weights of :func:`mean_wind_below_ned_mps` [m].
DESCENT_WEIGHT_STEP_M = 10.0


def mean_wind_below_ned_mps(
    wind: RampWind | ProfileWind,
    altitude_m: float,
    *,
    atmosphere: Atmosphere | None = None,
    ground_elevation_m: float = 0.0,
) -> tuple[float, float]:
    """Mean wind between the ground and ``altitude_m``, NED [m/s].

    Without ``atmosphere``, the altitude average of the table (linear between its rows,
    constant beyond them): the mean wind a parafoil descending at a steady sink rate meets.
    With it, the average weighted by the time the descent spends at each altitude: a
    steady glide sinks at ``Vv ~ rho^(-1/2)``, so the weight is ``sqrt(rho(h))`` (the
    trapezoid rule on a :data:`DESCENT_WEIGHT_STEP_M` grid through the table's rows; in
    constant density the two agree). A wind that is the same at every altitude below the
    release is returned as it is. A ramp is taken before its turn initiation point
    (constant W), since that altitude is known only in flight.

    Parameters
    ----------
    wind : RampWind or ProfileWind
    altitude_m : float
        Top of the band, above the ground [m].
    atmosphere : Atmosphere or None
        The air the descent is flown in (``None``: the altitude average).
    ground_elevation_m : float
        Elevation of the ground [m], where ``atmosphere`` is read.
    """
    alt, north, east = wind.arrays(None)
    if not altitude_m > 0.0:
        return _wind_at_ned_mps(wind, 0.0)
    inside = alt[(alt > 0.0) & (alt < altitude_m)]
    grid = np.concatenate(([0.0], inside, [altitude_m]))
    n = np.interp(grid, alt, north)
    e = np.interp(grid, alt, east)
    if np.all(n == n[0]) and np.all(e == e[0]):
        return float(n[0]), float(e[0])
    if atmosphere is not None:
        steps = np.arange(DESCENT_WEIGHT_STEP_M, altitude_m, DESCENT_WEIGHT_STEP_M)
        fine = np.union1d(grid, steps)
        rho = np.array(
            [
                atmosphere.density_at_kgpm3(
                    ground_elevation_m + h, ground_elevation_m=ground_elevation_m
                )
                for h in fine
            ]
        )
        # In air of one density every altitude weighs the same: the plain average below,
        # on the table's own grid, so that such a scenario resolves as one without air.
        if not np.all(rho == rho[0]):
            n = np.interp(fine, alt, north)
            e = np.interp(fine, alt, east)
            weight = np.array([math.sqrt(r / rho[0]) for r in rho.tolist()])
            wn, we = n * weight, e * weight
            dz = np.diff(fine)
            total = _fixed_order.pairwise_sum(0.5 * (weight[1:] + weight[:-1]) * dz)
            mean_n = _fixed_order.pairwise_sum(0.5 * (wn[1:] + wn[:-1]) * dz) / total
            mean_e = _fixed_order.pairwise_sum(0.5 * (we[1:] + we[:-1]) * dz) / total
            return mean_n, mean_e
    dz = np.diff(grid)
    mean_n = _fixed_order.pairwise_sum(0.5 * (n[1:] + n[:-1]) * dz) / altitude_m
    mean_e = _fixed_order.pairwise_sum(0.5 * (e[1:] + e[:-1]) * dz) / altitude_m
    return mean_n, mean_e


@dataclass(frozen=True, kw_only=True)
class InputFile:
    """A file a scenario names (a sounding, an ensemble member, a vehicle file), as read.

    Attributes
    ----------
    key : str
        The scenario key that names it (``wind.file``, ``wind.members``, ``parafoil``; a
        file named inside another is ``parafoil:base``).
    name : str
        What the key resolves to: the file's name relative to the scenario file's folder
        ('/'-separated, normalised), or its absolute path where the scenario gives one.
    sha256 : str
        SHA-256 of the file's bytes (hex).
    size_bytes : int
        The file's size.
    path : str
        Where it was read: the file itself, or a campaign folder's copy of it.
    """

    key: str
    name: str
    sha256: str
    size_bytes: int
    path: str = field(default="", compare=False)


def input_files_digest(files: Sequence[InputFile]) -> str:
    """SHA-256 (hex) of a scenario's input files: of their keys, names and digests, in the
    order the scenario names them (the one digest its resolved text records)."""
    listing = [[f.key, f.name, f.sha256] for f in files]
    canonical = json.dumps(listing, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


@dataclass(frozen=True, kw_only=True)
class FromFiles:
    """A value of a scenario read from input files, and the keys that named them.

    A resolved scenario writes ``keys`` (as the scenario wrote them, e.g.
    ``{"file": "soundings/site.csv"}``) in ``section`` instead of the value's data, as long
    as the scenario still holds this very value (compared by identity: a value replaced in
    code, a budget's calm wind say, is written out in full).

    Attributes
    ----------
    section : str
        The scenario section (``wind``, ``atmosphere``).
    keys : mapping
        The keys of that section that name the files, with their values as written.
    value : object
        The value they were read into (a ``ProfileWind``, the ensemble's members, an
        ``Atmosphere``).
    """

    section: str
    keys: Mapping[str, Any]
    value: object = field(compare=False)


@dataclass(frozen=True, kw_only=True)
class Scenario:
    """A nominal drop, the dispersions around it and the campaign settings.

    Attributes
    ----------
    name : str
        Short identifier (a YAML file's stem by default).
    nominal : DropConfig
        The drop without dispersion. Its ``sensor_biases`` are ignored: each drop draws its
        own from ``nominal.sensors``.
    dispersions : Dispersions
    campaign : CampaignSettings
    prior_wind_from_truth : bool
        When true each drop's ``prior_wind_ned_mps`` is its own true wind at the release
        altitude (single terminal-guidance runs from the TIP, Fig. 7 and 8, where the wind
        estimate of energy management is taken as exact); otherwise the nominal's prior.
    source_text : str
        Text of the file the scenario was read from ('' when built in code); not compared.
    input_files : tuple of InputFile
        Every file the scenario file names, as read (none when built in code); a campaign
        keeps a copy of each and its identity holds their digest; not compared.
    from_files : tuple of FromFiles
        The values read from those files and the keys that named them, which the resolved
        scenario writes instead of the data; not compared.
    notes : tuple of str
        What the reader derived rather than read (e.g. guidance values from the vehicle),
        one line each, for the commands to print; not compared.
    vehicle_warnings : tuple of str
        The vehicle file's own warnings (legal but probably wrong, e.g. a mass changed from
        its base's with the base's inertia kept), one line each, named by the file's key;
        reported with the plausibility warnings; not compared.
    gusts : DrydenGusts or None
        Continuous turbulence added to each drop's wind, one realisation per drop from its
        ``gusts`` stream (``None``: the mean wind only). With ``w20_mps=None`` its intensity
        is set by the drop's own (dispersed) surface wind. The nominal drop has none: it is
        the drop without dispersion, and turbulence is a zero-mean dispersion of the wind.
    site : Site or None
        The geodetic position of the NED origin (``None``: a drop zone placed nowhere); with
        it the impacts table gains the impact latitude and longitude.
    wind_ensemble : tuple of ProfileWind
        A forecast ensemble: each drop's true wind (before the other forecast quantities)
        is one member, drawn by the ``forecast_member`` quantity (set automatically); the
        nominal wind, the forecast the flight software is told, is then their mean.
    bundles : Bundles or None
        A stick a pass (scenario section ``bundles``; ``dropsim.campaign.bundles``):
        each drop of a campaign is then a pass of ``count`` bundles (``None``: one).
    gust_intensity_dispersions : Dispersions or None
        The dispersions whose wind sets a surface-wind gust intensity (``None``: this
        scenario's own). An error budget's variants keep the full scenario's here, so that
        fixing the wind at its mean leaves each drop's gusts as they were.
    trim_Vh_mps : float
        Horizontal airspeed of the parafoil's trim glide [m/s]: the Vh of the
        wind-to-airspeed ratio. Computed once, at construction.
    trim_Vv_mps : float
        Sink rate of the trim glide [m/s]; with ``trim_Vh_mps`` it sets the gusts'
        correlation length in altitude.

    References
    ----------
    Slegers & Yakimenko (2011), sections 6 and 7.
    """

    name: str
    nominal: DropConfig
    dispersions: Dispersions = field(default_factory=Dispersions)
    campaign: CampaignSettings = field(default_factory=CampaignSettings)
    prior_wind_from_truth: bool = False
    gusts: DrydenGusts | None = None
    gust_intensity_dispersions: Dispersions | None = None
    site: Site | None = None
    wind_ensemble: tuple[ProfileWind, ...] = ()
    bundles: Bundles | None = None
    source_text: str = field(default="", compare=False, repr=False)
    input_files: tuple[InputFile, ...] = field(default=(), compare=False, repr=False)
    from_files: tuple[FromFiles, ...] = field(default=(), compare=False, repr=False)
    notes: tuple[str, ...] = field(default=(), compare=False, repr=False)
    vehicle_warnings: tuple[str, ...] = field(default=(), compare=False, repr=False)
    trim_Vh_mps: float = field(init=False, compare=False)
    trim_Vv_mps: float = field(init=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name: expected a non-empty string, got {self.name!r}")
        if not _SAFE_NAME.fullmatch(self.name):
            # the name is the default output folder results/<name>/: never a path
            raise ValueError(
                "name: expected a safe file name (letters, digits and '_', then also '-' and '.'; "
                f"at most 100 characters; it names the folder results/<name>/), got "
                f"{self.name[:60]!r}"
            )
        d = self.dispersions
        if self.wind_ensemble:
            if not isinstance(self.nominal.wind, ProfileWind):
                raise ValueError("wind_ensemble: expected a profile nominal wind (their mean)")
            if d.forecast_member is None:
                d = d.replace(forecast_member=Uniform(low=0.0, high=len(self.wind_ensemble)))
                object.__setattr__(self, "dispersions", d)
        elif isinstance(d.forecast_member, Uniform):
            raise ValueError("forecast_member: dispersed without a forecast ensemble")
        for q, dist in d.items():
            if dist is not None and q.winds and not isinstance(self.nominal.wind, q.winds):
                words = {RampWind: "the ramp wind", ProfileWind: "a profile table"}
                models = " or ".join(words.get(w, w.__name__) for w in q.winds)
                raise ValueError(
                    f"{q.field}: this dispersion applies to {models} only, not to "
                    f"{words.get(type(self.nominal.wind), type(self.nominal.wind).__name__)}"
                )
        alt = d.release_altitude_m
        assert alt is not None  # an offset quantity: Fixed(0) when not dispersed
        ceiling = _highest(alt, self.nominal.release_altitude_m)
        if not ceiling <= MAX_RELEASE_ALTITUDE_M:
            raise ValueError(
                "release_altitude_m: the dispersed release can rise above "
                f"{MAX_RELEASE_ALTITUDE_M:g} m (highest release {ceiling:.6g} m, counting "
                f"{RELEASE_ALTITUDE_SIGMAS:g} sigma for a normal)"
            )
        if not _lowest(alt, self.nominal.release_altitude_m) > 0.0:
            raise ValueError(
                "release_altitude_m: the dispersed release can fall below ground (lowest "
                f"release {_lowest(alt, self.nominal.release_altitude_m):.6g} m, counting "
                f"{RELEASE_ALTITUDE_SIGMAS:g} sigma for a normal); expected it to stay above 0 m"
            )
        mass = d.parafoil_mass_kg
        if mass is not None and not _lowest(mass, 0.0) > 0.0:
            raise ValueError(
                "parafoil_mass_kg: the dispersed mass can be zero or negative (lowest "
                f"{_lowest(mass, 0.0):.6g} kg, counting {RELEASE_ALTITUDE_SIGMAS:g} sigma for a "
                "normal); expected it to stay above 0 kg"
            )
        glide = trim(self.nominal.parafoil)
        object.__setattr__(self, "trim_Vh_mps", float(glide.Vh_mps))
        object.__setattr__(self, "trim_Vv_mps", float(glide.Vv_mps))
        if self.gusts is not None:
            step = DrydenGusts.max_step_m(
                airspeed_mps=self.trim_airspeed_mps, sink_rate_mps=self.trim_Vv_mps
            )
            if self.gusts.altitude_step_m > step:
                raise ValueError(
                    f"altitude_step_m: expected <= {step:.3g} m for this parafoil (a quarter "
                    "of its shortest gust correlation length in altitude), got "
                    f"{self.gusts.altitude_step_m!r}"
                )

    def with_guidance_law(self, law: str, params: Any | None = None) -> Scenario:
        """The same scenario flown by another guidance law (every drop keeps its sampled
        inputs: the law draws no random numbers).

        Parameters
        ----------
        law : str
            A law's name (see :func:`dropsim.gnc.guidance.guidance_law`).
        params : object or None
            Its parameters (an instance of its ``Params``). ``None``: the law's defaults,
            except that fields it shares by name with the current law's parameters (the
            pattern's box, turn radius, options, ...) keep their current values.
        """
        cls = guidance_law(law)
        if params is None:
            current = self.nominal.guidance
            shared = {
                f.name: getattr(current, f.name)
                for f in dataclasses.fields(cls.Params)
                if f.init and hasattr(current, f.name)
            }
            params = cls.Params(**shared)
        return replace(self, nominal=replace(self.nominal, guidance_law=law, guidance=params))

    def truth_law_dependence(self) -> str:
        """Why the truth of this scenario's drops depends on the guidance law ('' when it
        does not): a comparison of laws, a sweep or a plan must refuse such a scenario."""
        wind = self.nominal.wind
        wf = self.dispersions.wind_ground_increment_mps
        ramp = isinstance(wind, RampWind) and (
            wind.ground_increment_mps != 0.0
            or (wf is not None and not (isinstance(wf, Fixed) and wf.value == 0.0))
        )
        if ramp and wind.follows_guidance_tip:
            return (
                "wind.ramp_top: guidance_tip (the paper's reading) starts the ground-wind "
                "ramp where each drop's guidance reports its TIP, so two laws would meet "
                "different winds; set wind.ramp_top_altitude_m instead (as in "
                "scenarios/slegers2011_sweep.yaml)"
            )
        return ""

    @property
    def truth_depends_on_law(self) -> bool:
        """True when the drops' truth depends on the guidance law (see
        :meth:`truth_law_dependence`)."""
        return bool(self.truth_law_dependence())

    @property
    def trim_airspeed_mps(self) -> float:
        """Airspeed of the trim glide, hypot(Vh, Vv) [m/s]: the speed at which the parafoil
        crosses the frozen gust field."""
        return math.hypot(self.trim_Vh_mps, self.trim_Vv_mps)

    # -- sampling -------------------------------------------------------------------------------

    def sample(self, root_seed: int, drop_index: int) -> SampledDrop:
        """Draw the configuration of one drop.

        Parameters
        ----------
        root_seed : int
            Campaign root seed (usually ``self.campaign.root_seed``), 0 <= seed < 2**63.
        drop_index : int
            Index of the drop in the campaign (>= 0).

        Returns
        -------
        SampledDrop
            A pure function of (scenario, root_seed, drop_index): drawing drop 7 alone gives
            the same result as drawing it after drops 0-6.
        """
        seed = _check_root_seed(root_seed)
        index = _check_drop_index(drop_index)
        nom = self.nominal
        draft = self._draft()
        _apply(self.dispersions, draft, seed, index)
        bias_rng = np.random.default_rng(stream_seed(seed, index, "sensor_biases"))
        biases = draw_biases(nom.sensors, bias_rng)
        gusts = None
        if self.gusts is not None:
            model = self.gusts
            if model.w20_mps is None:
                surface = draft.wind  # the full scenario's wind, drawn again for a budget variant
                if self.gust_intensity_dispersions is not None:
                    reference = self._draft()
                    _apply(self.gust_intensity_dispersions, reference, seed, index, group="wind")
                    surface = reference.wind
                model = replace(model, w20_mps=surface.surface_speed_mps())
            gusts = model.realise(
                np.random.default_rng(stream_seed(seed, index, "gusts")),
                top_altitude_m=max(draft.release_altitude_m, nom.release_altitude_m),
                airspeed_mps=self.trim_airspeed_mps,
                sink_rate_mps=self.trim_Vv_mps,
            )
        return self._assemble(seed, index, draft, nom.sensors, biases, gusts=gusts)

    def _draft(self) -> DropDraft:
        nom = self.nominal
        return DropDraft(
            release_north_m=nom.release_north_m,
            release_east_m=nom.release_east_m,
            release_altitude_m=nom.release_altitude_m,
            wind=nom.wind,
            truth_parafoil=nom.flown_parafoil,
            ensemble=self.wind_ensemble,
        )

    def nominal_drop(
        self, *, sensor_errors: bool = True, root_seed: int | None = None
    ) -> SampledDrop:
        """The nominal drop: no dispersion of release or wind.

        Parameters
        ----------
        sensor_errors : bool
            True: the scenario's sensor errors, with the biases and noise stream of drop 0 of
            ``root_seed``. False: perfect sensors (zero sigmas, zero biases).
        root_seed : int or None
            Seed of the sensor streams; ``None`` uses ``self.campaign.root_seed``.

        Returns
        -------
        SampledDrop
            With ``drop_index`` 0 in its inputs.
        """
        seed = _check_root_seed(self.campaign.root_seed if root_seed is None else root_seed)
        nom = self.nominal
        if sensor_errors:
            sensors = nom.sensors
            bias_rng = np.random.default_rng(stream_seed(seed, 0, "sensor_biases"))
            biases = draw_biases(sensors, bias_rng)
        else:
            sensors = SensorErrors.none(sample_period_s=nom.sensors.sample_period_s)
            biases = SensorBiases.zero()
        return self._assemble(seed, 0, self._draft(), sensors, biases)

    def _assemble(
        self,
        seed: int,
        index: int,
        draft: DropDraft,
        sensors: SensorErrors,
        biases: SensorBiases,
        *,
        gusts: GustProfile | None = None,
    ) -> SampledDrop:
        prior = self.nominal.prior_wind_ned_mps
        nom_forecast = self.nominal.forecast_wind
        if self.prior_wind_from_truth:
            prior = _wind_at_ned_mps(draft.wind, draft.release_altitude_m)
        truth_parafoil = draft.truth_parafoil
        config = replace(
            self.nominal,
            release_north_m=draft.release_north_m,
            release_east_m=draft.release_east_m,
            release_altitude_m=draft.release_altitude_m,
            wind=draft.wind,
            truth_parafoil=None if truth_parafoil == self.nominal.parafoil else truth_parafoil,
            sensors=sensors,
            sensor_biases=biases,
            prior_wind_ned_mps=prior,
            gusts=gusts,
            forecast_wind=self.nominal.wind if nom_forecast is None else nom_forecast,
        )
        inputs: dict[str, float | int | str] = {
            q.column: (
                q.record(config)
                if q.record is not None
                else draft.drawn.get(q.field, _UNDRAWN.get(q.field, 0.0))
            )
            for q, dist in self.dispersions.items()
            if q.always_recorded or dist is not None
        }
        if self.gusts is not None:
            up_to = self.nominal.release_altitude_m
            inputs["gust_rms_mps"] = 0.0 if gusts is None else gusts.rms_mps(up_to)
        for name, value in zip(MEASUREMENT_NAMES, biases.values, strict=True):
            inputs[f"sensor_bias_{name}"] = float(value)
        inputs["wind_to_airspeed_ratio"] = draft.wind.speed_at_release_mps() / self.trim_Vh_mps
        inputs["root_seed"] = seed
        inputs["drop_index"] = index
        inputs["seed"] = seed_text(seed, index)
        noise_rng = np.random.default_rng(stream_seed(seed, index, "sensor_noise"))
        return SampledDrop(config=config, rng=noise_rng, inputs=inputs)
