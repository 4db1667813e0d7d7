"""The registry of dispersed quantities (:data:`DISPERSED`), the :class:`Dispersions` of a
scenario, and the :class:`DropDraft` their draws are applied to while one drop is drawn.

Every quantity draws from its own grandchild stream (:mod:`dropsim.scenario.seeds`), so
that changing the distribution of one leaves the draws of every other unchanged.

References
----------
Slegers & Yakimenko (2011), section 6 (the Monte Carlo case).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from dropsim import _fixed_order
from dropsim.errors import ParameterError
from dropsim.frames import wrap_angle
from dropsim.scenario.distributions import Distribution, Fixed, GaussMarkov, Normal, Uniform
from dropsim.scenario.seeds import STREAMS, quantity_rng
from dropsim.sim import DropConfig
from dropsim.truth.parafoil import ParafoilParams, with_mass
from dropsim.truth.wind import ProfileWind, RampWind

__all__ = [
    "DISPERSED",
    "DISPERSED_BY_FIELD",
    "DISPERSION_GROUPS",
    "SCALAR_DISTRIBUTIONS",
    "UNDRAWN",
    "UNIT_FACTORS",
    "DispersedQuantity",
    "Dispersions",
    "DropDraft",
    "apply_dispersions",
]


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
            raise ParameterError("stream", f"unknown stream {self.stream!r}")
        if self.unit not in UNIT_FACTORS:
            raise ParameterError("unit", f"expected one of {', '.join(UNIT_FACTORS)}")
        if (self.apply is None) == (self.draw is None):
            raise ParameterError(self.field, "expected exactly one of apply or draw")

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
UNDRAWN: Mapping[str, float] = {"forecast_member": -1.0, "forecast_speed_scale": 1.0}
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
            raise ParameterError(
                unknown[0], f"unknown dispersed quantity (expected one of: {valid})"
            )
        values: dict[str, Distribution | None] = {}
        for q in DISPERSED:
            dist = distributions.get(q.field, q.default())
            if dist is None and q.offset:
                dist = q.default()
            if dist is not None and not isinstance(dist, q.accepts):
                names = " or ".join(t.__name__ for t in q.accepts)
                raise ParameterError(q.field, f"expected a {names} distribution")
            values[q.field] = dist
        object.__setattr__(self, "_values", values)

    def get(self, name: str) -> Distribution | None:
        """The distribution of a quantity by field name (``None``: not dispersed)."""
        try:
            return self._values[name]
        except KeyError:
            valid = ", ".join(DISPERSED_BY_FIELD)
            raise ParameterError(
                name, f"unknown dispersed quantity (expected one of: {valid})"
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


def apply_dispersions(
    d: Dispersions, draft: DropDraft, seed: int, index: int, *, group: str | None = None
) -> None:
    """Draw every quantity ``d`` sets (of one group, or all) from its own grandchild stream
    and apply it to the draft."""
    for q, dist in d.items():
        if dist is None or (group is not None and q.group != group):
            continue
        rng = quantity_rng(seed, index, q.stream, q.index)
        if q.draw is not None:
            q.draw(draft, dist, rng)
        else:
            assert q.apply is not None  # DispersedQuantity checks one of the two is set
            q.apply(draft, dist.sample(rng))
