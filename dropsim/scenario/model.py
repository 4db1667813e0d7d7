"""Scenarios: a nominal drop, its dispersions and the campaign settings, and the seeded
sampling of one deterministic :class:`~dropsim.sim.DropConfig` per drop.

A :class:`Scenario` is the "stochastic twin" of a drop: it holds the nominal configuration
and the distributions of the uncertain inputs, and :meth:`Scenario.sample` turns
``(root seed, drop index)`` into a plain :class:`~dropsim.sim.DropConfig` that the simulator
flies. A drop is a pure function of (scenario, root seed, drop index).

Seeding is described in :mod:`dropsim.scenario.seeds`.

References
----------
Slegers & Yakimenko (2011), section 6 (the Monte Carlo case); Scientific Python SPEC 7
(``SeedSequence`` spawning).
"""

from __future__ import annotations

import dataclasses
import math
import re
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from dropsim.errors import ParameterError
from dropsim.frames import Site
from dropsim.gnc.guidance import ResolvedLaw, resolve_law
from dropsim.scenario.dispersions import (
    UNDRAWN,
    Dispersions,
    DropDraft,
    apply_dispersions,
)
from dropsim.scenario.distributions import Distribution, Fixed, Normal, Uniform
from dropsim.scenario.inputs import FromFiles, InputFile
from dropsim.scenario.seeds import (
    check_drop_index,
    check_n_drops,
    check_root_seed,
    seed_text,
    stream_seed,
)
from dropsim.scenario.winds import wind_at_ned_mps
from dropsim.sim import MAX_RELEASE_ALTITUDE_M, DropConfig
from dropsim.truth.aircraft import Bundles
from dropsim.truth.sensors import (
    MEASUREMENT_NAMES,
    SensorBiases,
    SensorErrors,
    draw_biases,
)
from dropsim.truth.trim import trim
from dropsim.truth.wind import DrydenGusts, GustProfile, ProfileWind, RampWind

if TYPE_CHECKING:  # the drop zone is the io layer's (shapely); no drop depends on it
    from dropsim.io.dz_polygons import DropZone

__all__ = [
    "CampaignSettings",
    "SampledDrop",
    "Scenario",
]

#: What a scenario name may be: a plain file name, since it names the default output folder.
_SAFE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")
#: A dispersed release altitude must stay above ground at this many standard deviations.
RELEASE_ALTITUDE_SIGMAS = 6.0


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


@dataclass(frozen=True, kw_only=True)
class CampaignSettings:
    """How many drops a campaign flies and from which root seed.

    Attributes
    ----------
    n_drops : int
        Number of drops, 1 to :data:`~dropsim.scenario.seeds.MAX_DROPS`. Paper, section 6: 100.
    root_seed : int
        Root entropy of every drop's ``SeedSequence``, 0 <= root_seed <= 2**63 - 1.
    """

    n_drops: int = 100
    root_seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "n_drops", check_n_drops(self.n_drops))
        object.__setattr__(self, "root_seed", check_root_seed(self.root_seed))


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
    drop_zone : DropZone or None
        The drop zone's boundary and hazards (``dz:``), for the statistics, the report, the
        maps and ``dropsim plan --criterion dz``; no drop depends on it. Not compared: its
        files enter the scenario's identity as input files.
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
    drop_zone: DropZone | None = field(default=None, compare=False, repr=False)
    bundles: Bundles | None = None
    source_text: str = field(default="", compare=False, repr=False)
    input_files: tuple[InputFile, ...] = field(default=(), compare=False, repr=False)
    from_files: tuple[FromFiles, ...] = field(default=(), compare=False, repr=False)
    notes: tuple[str, ...] = field(default=(), compare=False, repr=False)
    vehicle_warnings: tuple[str, ...] = field(default=(), compare=False, repr=False)
    trim_Vh_mps: float = field(init=False, compare=False)
    trim_Vv_mps: float = field(init=False, compare=False)

    def __post_init__(self) -> None:
        self._check_name()
        self._check_forecast_dispersions()
        self._check_dispersed_release_and_mass()
        glide = trim(self.nominal.parafoil, store=True)  # stored: every process trims it
        object.__setattr__(self, "trim_Vh_mps", float(glide.Vh_mps))
        object.__setattr__(self, "trim_Vv_mps", float(glide.Vv_mps))
        self._check_gust_step()

    def _check_name(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise ParameterError("name", f"expected a non-empty string, got {self.name!r}")
        if not _SAFE_NAME.fullmatch(self.name):
            # the name is the default output folder results/<name>/: never a path
            raise ParameterError(
                "name",
                "expected a safe file name (letters, digits and '_', then also '-' and '.'; "
                f"at most 100 characters; it names the folder results/<name>/), got "
                f"{self.name[:60]!r}",
            )

    def _check_forecast_dispersions(self) -> None:
        """An ensemble draws its member (set here when not given) and needs a profile; every
        quantity applies to the nominal's wind model."""
        d = self.dispersions
        if self.wind_ensemble:
            if not isinstance(self.nominal.wind, ProfileWind):
                raise ParameterError(
                    "wind_ensemble", "expected a profile nominal wind (their mean)"
                )
            if d.forecast_member is None:
                d = d.replace(forecast_member=Uniform(low=0.0, high=len(self.wind_ensemble)))
                object.__setattr__(self, "dispersions", d)
        elif isinstance(d.forecast_member, Uniform):
            raise ParameterError("forecast_member", "dispersed without a forecast ensemble")
        for q, dist in d.items():
            if dist is not None and q.winds and not isinstance(self.nominal.wind, q.winds):
                words = {RampWind: "the ramp wind", ProfileWind: "a profile table"}
                models = " or ".join(words.get(w, w.__name__) for w in q.winds)
                raise ParameterError(
                    q.field,
                    f"this dispersion applies to {models} only, not to "
                    f"{words.get(type(self.nominal.wind), type(self.nominal.wind).__name__)}",
                )

    def _check_dispersed_release_and_mass(self) -> None:
        """The dispersed release stays between the ground and the highest release, the
        dispersed mass above zero (counting RELEASE_ALTITUDE_SIGMAS sigma for a normal)."""
        d = self.dispersions
        alt = d.release_altitude_m
        assert alt is not None  # an offset quantity: Fixed(0) when not dispersed
        ceiling = _highest(alt, self.nominal.release_altitude_m)
        if not ceiling <= MAX_RELEASE_ALTITUDE_M:
            raise ParameterError(
                "release_altitude_m",
                "the dispersed release can rise above "
                f"{MAX_RELEASE_ALTITUDE_M:g} m (highest release {ceiling:.6g} m, counting "
                f"{RELEASE_ALTITUDE_SIGMAS:g} sigma for a normal)",
            )
        if not _lowest(alt, self.nominal.release_altitude_m) > 0.0:
            raise ParameterError(
                "release_altitude_m",
                "the dispersed release can fall below ground (lowest "
                f"release {_lowest(alt, self.nominal.release_altitude_m):.6g} m, counting "
                f"{RELEASE_ALTITUDE_SIGMAS:g} sigma for a normal); expected it to stay above 0 m",
            )
        mass = d.parafoil_mass_kg
        if mass is not None and not _lowest(mass, 0.0) > 0.0:
            raise ParameterError(
                "parafoil_mass_kg",
                "the dispersed mass can be zero or negative (lowest "
                f"{_lowest(mass, 0.0):.6g} kg, counting {RELEASE_ALTITUDE_SIGMAS:g} sigma for a "
                "normal); expected it to stay above 0 kg",
            )

    def _check_gust_step(self) -> None:
        """The gusts' altitude step resolves this parafoil's shortest correlation length."""
        if self.gusts is not None:
            step = DrydenGusts.max_step_m(
                airspeed_mps=self.trim_airspeed_mps, sink_rate_mps=self.trim_Vv_mps
            )
            if self.gusts.altitude_step_m > step:
                raise ParameterError(
                    "altitude_step_m",
                    f"expected <= {step:.3g} m for this parafoil (a quarter "
                    "of its shortest gust correlation length in altitude), got "
                    f"{self.gusts.altitude_step_m!r}",
                )

    def with_guidance_law(self, law: str | ResolvedLaw, params: Any | None = None) -> Scenario:
        """The same scenario flown by another guidance law (every drop keeps its sampled
        inputs: the law draws no random numbers).

        Parameters
        ----------
        law : str or ResolvedLaw
            A law's name (see :func:`dropsim.gnc.guidance.guidance_law`), or the law resolved.
        params : object or None
            Its parameters (an instance of its ``Params``). ``None``: the law's defaults,
            except that fields it shares by name with the current law's parameters (the
            pattern's box, turn radius, options, ...) keep their current values.
        """
        resolved = resolve_law(law) if isinstance(law, str) else law
        cls = resolved.cls
        if params is None:
            current = self.nominal.guidance
            shared = {
                f.name: getattr(current, f.name)
                for f in dataclasses.fields(cls.Params)
                if f.init and hasattr(current, f.name)
            }
            params = cls.Params(**shared)
        nominal = replace(self.nominal, guidance_law=resolved.name, law=resolved, guidance=params)
        return replace(self, nominal=nominal)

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
        seed = check_root_seed(root_seed)
        index = check_drop_index(drop_index)
        nom = self.nominal
        draft = self._draft()
        apply_dispersions(self.dispersions, draft, seed, index)
        bias_rng = np.random.default_rng(stream_seed(seed, index, "sensor_biases"))
        biases = draw_biases(nom.sensors, bias_rng)
        gusts = None
        if self.gusts is not None:
            model = self.gusts
            if model.w20_mps is None:
                surface = draft.wind  # the full scenario's wind, drawn again for a budget variant
                if self.gust_intensity_dispersions is not None:
                    reference = self._draft()
                    apply_dispersions(
                        self.gust_intensity_dispersions, reference, seed, index, group="wind"
                    )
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
        seed = check_root_seed(self.campaign.root_seed if root_seed is None else root_seed)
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
            prior = wind_at_ned_mps(draft.wind, draft.release_altitude_m)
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
                else draft.drawn.get(q.field, UNDRAWN.get(q.field, 0.0))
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
