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
(``spawn_key=(drop_index, k, j)``, :data:`RELEASE_QUANTITIES`, :data:`WIND_QUANTITIES`), so
that changing the distribution of one quantity (a ``Fixed`` that draws nothing becoming a
``Normal``) leaves the draws of every other quantity unchanged. Adding a stream or a quantity
at a new index never reshuffles the existing ones.

References
----------
Slegers & Yakimenko (2011), section 6 (the Monte Carlo case); Scientific Python SPEC 7
(``SeedSequence`` spawning).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from dropsim.frames import wrap_angle
from dropsim.sim import MAX_RELEASE_ALTITUDE_M, DropConfig
from dropsim.truth.dynamics import trim
from dropsim.truth.sensors import (
    MEASUREMENT_NAMES,
    SensorBiases,
    SensorErrors,
    draw_biases,
)
from dropsim.truth.wind import DrydenGusts, GustProfile, ProfileWind, RampWind

__all__ = [
    "DISTRIBUTIONS",
    "MAX_DROPS",
    "MAX_ROOT_SEED",
    "RELEASE_QUANTITIES",
    "STREAMS",
    "WIND_QUANTITIES",
    "CampaignSettings",
    "Dispersions",
    "Distribution",
    "Fixed",
    "Normal",
    "SampledDrop",
    "Scenario",
    "distribution_by_name",
    "seed_text",
    "stream_seed",
]

#: Fixed stream index of every named per-drop random stream (the second spawn-key entry).
STREAMS: Mapping[str, int] = {
    "release": 0,
    "wind": 1,
    "sensor_biases": 2,
    "sensor_noise": 3,
    "gusts": 4,
}
#: Quantities of the ``release`` stream, in grandchild order (third spawn-key entry).
RELEASE_QUANTITIES = ("north", "east", "altitude")
#: Quantities of the ``wind`` stream, in grandchild order (third spawn-key entry).
WIND_QUANTITIES = ("speed", "heading", "ground_increment")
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


Distribution = Normal | Uniform | Fixed

#: Registry of the distributions by name, with their parameter names in order.
DISTRIBUTIONS: Mapping[str, tuple[type[Normal] | type[Uniform] | type[Fixed], tuple[str, ...]]] = {
    "fixed": (Fixed, ("value",)),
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
    return Fixed(value=parameters["value"])


# -- scenario -----------------------------------------------------------------------------------


def _zero() -> Distribution:
    return Fixed(value=0.0)


@dataclass(frozen=True, kw_only=True)
class Dispersions:
    """Distributions of the uncertain inputs of a drop (SI units).

    The release dispersions are *offsets* added to the nominal release point. The wind
    dispersions are the *values* of the true wind of each drop (the section 6 ramp), and
    replace the nominal wind's; ``None`` keeps the nominal value. Sensor biases are not listed
    here: their sigmas are the scenario's :class:`~dropsim.truth.sensors.SensorErrors`.

    Attributes
    ----------
    release_north_m, release_east_m : Distribution
        Offsets of the release point from the nominal, NED [m]. Default: none.
    release_altitude_m : Distribution
        Offset of the release altitude from the nominal [m]. Default: none.
    wind_speed_mps : Distribution or None
        W, the wind speed aloft [m/s]. A negative draw is clipped to 0 (a normal W of
        4.75 +- 2.0 m/s is negative in about 1 % of drops; the paper is silent). The inputs
        record the value flown.
    wind_heading_rad : Distribution or None
        Heading the true wind blows towards, clockwise from north [rad]; wrapped to (-pi, pi].
    wind_ground_increment_mps : Distribution or None
        WF, the change of wind speed from the ramp top to the ground [m/s].

    References
    ----------
    Slegers & Yakimenko (2011), section 6.
    """

    release_north_m: Distribution = field(default_factory=_zero)
    release_east_m: Distribution = field(default_factory=_zero)
    release_altitude_m: Distribution = field(default_factory=_zero)
    wind_speed_mps: Distribution | None = None
    wind_heading_rad: Distribution | None = None
    wind_ground_increment_mps: Distribution | None = None

    def __post_init__(self) -> None:
        for name in ("release_north_m", "release_east_m", "release_altitude_m"):
            if not isinstance(getattr(self, name), Normal | Uniform | Fixed):
                raise ValueError(f"{name}: expected a Normal, Uniform or Fixed distribution")
        for name in ("wind_speed_mps", "wind_heading_rad", "wind_ground_increment_mps"):
            value = getattr(self, name)
            if value is not None and not isinstance(value, Normal | Uniform | Fixed):
                raise ValueError(f"{name}: expected a Normal, Uniform or Fixed distribution")

    @property
    def disperses_wind(self) -> bool:
        """Whether any wind quantity is drawn per drop."""
        return any(
            d is not None
            for d in (self.wind_speed_mps, self.wind_heading_rad, self.wind_ground_increment_mps)
        )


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
        return f"an integer of about {int(int(n).bit_length() * math.log10(2)) + 1} digits"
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
        Every sampled input, flat, SI units: ``release_north_m``, ``release_east_m``,
        ``release_altitude_m``, ``wind_speed_mps``, ``wind_heading_rad``,
        ``wind_ground_increment_mps``, ``gust_rms_mps`` (with gusts only: the RMS
        horizontal gust speed from the ground to the nominal release altitude, so that it
        does not depend on the release dispersion; 0 for the nominal drop),
        ``sensor_bias_<channel>`` for the twelve measurement
        channels (``dropsim.truth.sensors.MEASUREMENT_NAMES``), ``wind_to_airspeed_ratio``,
        ``root_seed``, ``drop_index`` and ``seed`` (a text description of the drop's seed
        sequence).
    """

    config: DropConfig
    rng: np.random.Generator = field(compare=False, repr=False)
    inputs: dict[str, float | int | str]


def _wind_summary(wind: RampWind | ProfileWind) -> tuple[float, float, float]:
    """(speed aloft, heading towards, ground increment) of a wind, for the inputs record.

    For a profile: the largest speed of the table (as ``speed_at_release_mps``), the
    heading towards which the top row blows, and the bottom-row minus top-row speed.
    """
    if isinstance(wind, RampWind):
        return wind.speed_mps, wind.heading_rad, wind.ground_increment_mps
    heading = float(wrap_angle(float(wind.from_direction_rad[-1]) + math.pi))
    increment = float(wind.speed_mps[0] - wind.speed_mps[-1])
    return wind.speed_at_release_mps(), heading, increment


def _wind_at_ned_mps(wind: RampWind | ProfileWind, altitude_m: float) -> tuple[float, float]:
    """Wind at an altitude before the turn initiation point, NED [m/s]."""
    alt, north, east = wind.arrays(None)
    return float(np.interp(altitude_m, alt, north)), float(np.interp(altitude_m, alt, east))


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
    gusts : DrydenGusts or None
        Continuous turbulence added to each drop's wind, one realisation per drop from its
        ``gusts`` stream (``None``: the mean wind only). With ``w20_mps=None`` its intensity
        is set by the drop's own (dispersed) surface wind. The nominal drop has none: it is
        the drop without dispersion, and turbulence is a zero-mean dispersion of the wind.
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
    source_text: str = field(default="", compare=False, repr=False)
    trim_Vh_mps: float = field(init=False, compare=False)
    trim_Vv_mps: float = field(init=False, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"name: expected a non-empty string, got {self.name!r}")
        d = self.dispersions
        if d.disperses_wind and not isinstance(self.nominal.wind, RampWind):
            raise ValueError(
                "wind_speed_mps: wind dispersions apply to the ramp wind only, "
                "not to a profile table"
            )
        low, _ = d.release_altitude_m.support
        floor = self.nominal.release_altitude_m + low
        if isinstance(d.release_altitude_m, Normal):
            floor = self.nominal.release_altitude_m + (
                d.release_altitude_m.mean - RELEASE_ALTITUDE_SIGMAS * d.release_altitude_m.std
            )
        high = d.release_altitude_m.support[1]
        if isinstance(d.release_altitude_m, Normal):
            high = d.release_altitude_m.mean + RELEASE_ALTITUDE_SIGMAS * d.release_altitude_m.std
        ceiling = self.nominal.release_altitude_m + high
        if not ceiling <= MAX_RELEASE_ALTITUDE_M:
            raise ValueError(
                "release_altitude_m: the dispersed release can rise above "
                f"{MAX_RELEASE_ALTITUDE_M:g} m (highest release {ceiling:.6g} m, counting "
                f"{RELEASE_ALTITUDE_SIGMAS:g} sigma for a normal)"
            )
        if not floor > 0.0:
            raise ValueError(
                "release_altitude_m: the dispersed release can fall below ground (lowest "
                f"release {floor:.6g} m, counting {RELEASE_ALTITUDE_SIGMAS:g} sigma for a "
                "normal); expected it to stay above 0 m"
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
        d = self.dispersions
        nom = self.nominal

        def draw(dist: Distribution, stream: str, quantity: str, names: tuple[str, ...]) -> float:
            return dist.sample(_quantity_rng(seed, index, stream, names.index(quantity)))

        north = nom.release_north_m + draw(
            d.release_north_m, "release", "north", RELEASE_QUANTITIES
        )
        east = nom.release_east_m + draw(d.release_east_m, "release", "east", RELEASE_QUANTITIES)
        alt = nom.release_altitude_m + draw(
            d.release_altitude_m, "release", "altitude", RELEASE_QUANTITIES
        )
        wind = self._draw_wind(d, seed, index)
        bias_rng = np.random.default_rng(stream_seed(seed, index, "sensor_biases"))
        biases = draw_biases(nom.sensors, bias_rng)
        gusts = None
        if self.gusts is not None:
            model = self.gusts
            if model.w20_mps is None:
                surface = wind  # the full scenario's wind, drawn again only for a budget variant
                if self.gust_intensity_dispersions is not None:
                    surface = self._draw_wind(self.gust_intensity_dispersions, seed, index)
                model = replace(model, w20_mps=surface.surface_speed_mps())
            gusts = model.realise(
                np.random.default_rng(stream_seed(seed, index, "gusts")),
                top_altitude_m=max(alt, nom.release_altitude_m),
                airspeed_mps=self.trim_airspeed_mps,
                sink_rate_mps=self.trim_Vv_mps,
            )
        return self._assemble(seed, index, north, east, alt, wind, nom.sensors, biases, gusts=gusts)

    def _draw_wind(self, d: Dispersions, seed: int, index: int) -> RampWind | ProfileWind:
        """The true wind of drop ``index`` under the dispersions ``d`` (its ``wind`` stream)."""
        wind = self.nominal.wind
        if not (d.disperses_wind and isinstance(wind, RampWind)):
            return wind

        def draw(dist: Distribution, quantity: str) -> float:
            k = WIND_QUANTITIES.index(quantity)
            return dist.sample(_quantity_rng(seed, index, "wind", k))

        speed = wind.speed_mps
        heading = wind.heading_rad
        increment = wind.ground_increment_mps
        if d.wind_speed_mps is not None:
            speed = max(0.0, draw(d.wind_speed_mps, "speed"))
        if d.wind_heading_rad is not None:
            heading = float(wrap_angle(draw(d.wind_heading_rad, "heading")))
        if d.wind_ground_increment_mps is not None:
            increment = draw(d.wind_ground_increment_mps, "ground_increment")
        return replace(wind, speed_mps=speed, heading_rad=heading, ground_increment_mps=increment)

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
        return self._assemble(
            seed,
            0,
            nom.release_north_m,
            nom.release_east_m,
            nom.release_altitude_m,
            nom.wind,
            sensors,
            biases,
        )

    def _assemble(
        self,
        seed: int,
        index: int,
        north: float,
        east: float,
        alt: float,
        wind: RampWind | ProfileWind,
        sensors: SensorErrors,
        biases: SensorBiases,
        *,
        gusts: GustProfile | None = None,
    ) -> SampledDrop:
        prior = self.nominal.prior_wind_ned_mps
        if self.prior_wind_from_truth:
            prior = _wind_at_ned_mps(wind, alt)
        config = replace(
            self.nominal,
            release_north_m=north,
            release_east_m=east,
            release_altitude_m=alt,
            wind=wind,
            sensors=sensors,
            sensor_biases=biases,
            prior_wind_ned_mps=prior,
            gusts=gusts,
        )
        speed, heading, increment = _wind_summary(wind)
        inputs: dict[str, float | int | str] = {
            "release_north_m": north,
            "release_east_m": east,
            "release_altitude_m": alt,
            "wind_speed_mps": speed,
            "wind_heading_rad": heading,
            "wind_ground_increment_mps": increment,
        }
        if self.gusts is not None:
            up_to = self.nominal.release_altitude_m
            inputs["gust_rms_mps"] = 0.0 if gusts is None else gusts.rms_mps(up_to)
        for name, value in zip(MEASUREMENT_NAMES, biases.values, strict=True):
            inputs[f"sensor_bias_{name}"] = float(value)
        inputs["wind_to_airspeed_ratio"] = wind.speed_at_release_mps() / self.trim_Vh_mps
        inputs["root_seed"] = seed
        inputs["drop_index"] = index
        inputs["seed"] = seed_text(seed, index)
        noise_rng = np.random.default_rng(stream_seed(seed, index, "sensor_noise"))
        return SampledDrop(config=config, rng=noise_rng, inputs=inputs)
