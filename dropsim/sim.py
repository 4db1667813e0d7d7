"""The closed loop: truth (plant, wind, sensors) and flight software (navigation, guidance,
control) wired together for one drop.

This is the one module where the two sides meet. :func:`simulate_drop` is a pure function of
its :class:`DropConfig` and the sensor-noise generator it is given.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError
from dropsim.frames import dcm_ned_to_body, ned_to_target, wrap_angle
from dropsim.gnc.flight_software import FlightSoftware
from dropsim.gnc.forecast import WindForecast
from dropsim.gnc.guidance import (
    GuidanceContext,
    GuidanceLaw,
    GuidanceOutput,
    GuidanceParams,
    ResolvedLaw,
    resolve_law,
)
from dropsim.gnc.mpc import MpcController, MpcSettings, RollYawModel
from dropsim.gnc.navigation import NavigationSettings, Navigator
from dropsim.trajectory import Trajectory, TrajectoryRecorder
from dropsim.truth import dynamics
from dropsim.truth import trim as trim_analysis
from dropsim.truth.actuator import Servo, ServoSettings
from dropsim.truth.atmosphere import Atmosphere
from dropsim.truth.deployment import Deployment
from dropsim.truth.parafoil import ParafoilParams
from dropsim.truth.sensors import SensorBiases, SensorErrors, SensorSampler
from dropsim.truth.terrain import Terrain, TerrainExtentError
from dropsim.truth.wind import GustProfile, ProfileWind, RampWind, with_gusts

FloatArray = NDArray[np.float64]

#: Names of the drop outcomes written in the ``status`` column.
STATUSES = ("landed", "timeout", "diverged", "error")
#: Names of the guidance events, in flight order; ``unreachable`` (guidance option
#: ``unreachable_target="min_miss"``) may come anywhere before the impact.
EVENT_NAMES = ("release", "em_skipped", "unreachable", "em_exit", "tip", "fa_start", "impact")
#: Smallest RK4 step [s]: a fiftieth of the paper's 0.05 s and far below the plant's fastest
#: time constant (the roll mode, about 0.3 s); a 1200 s drop is then 1.2 million steps.
MIN_DT_S = 1e-3
#: Longest control period [s]: twenty times the paper's 0.5 s MPC sample time. The plant
#: integrates a whole period in one buffer of ``control_period_s / dt_s`` states.
MAX_CONTROL_PERIOD_S = 10.0
#: Longest simulated flight [s]: a day, far beyond any descent (30 km at 1 m/s is 8.3 h).
MAX_TIME_S = 86_400.0
#: Highest release [m above the target's ground]: above any parafoil deployment (HALO drops
#: open below 10 km); it bounds every altitude grid of a drop (gusts, wind tables).
MAX_RELEASE_ALTITUDE_M = 30_000.0


@dataclass(frozen=True, kw_only=True)
class SimSettings:
    """Numerical settings of the closed loop.

    Attributes
    ----------
    dt_s : float
        RK4 step of the plant [s] (paper: 0.05 s), :data:`MIN_DT_S` to 0.1 s.
    control_period_s : float
        Guidance, navigation and control period [s] (paper: 0.5 s, the MPC sample time): a
        whole multiple of ``dt_s``, at most :data:`MAX_CONTROL_PERIOD_S`.
    max_time_s : float
        A drop still airborne after this long ends with status ``timeout`` [s], at most
        :data:`MAX_TIME_S`.
    """

    dt_s: float = 0.05
    control_period_s: float = 0.5
    max_time_s: float = 1200.0

    def __post_init__(self) -> None:
        # Range checks first, so that the ratio below is computed from bounded values only.
        if not (math.isfinite(self.dt_s) and MIN_DT_S <= self.dt_s <= 0.1):
            raise ParameterError(
                "dt_s",
                f"expected {MIN_DT_S:g} <= dt <= 0.1 s (the lower bound keeps a drop's "
                f"cost bounded, the upper one RK4 stable), got {self.dt_s!r}",
            )
        if not (
            math.isfinite(self.control_period_s)
            and self.dt_s <= self.control_period_s <= MAX_CONTROL_PERIOD_S
        ):
            raise ParameterError(
                "control_period_s",
                f"expected dt_s = {self.dt_s} s to "
                f"{MAX_CONTROL_PERIOD_S:g} s, got {self.control_period_s!r}",
            )
        ratio = self.control_period_s / self.dt_s
        if abs(ratio - round(ratio)) > 1e-9:
            raise ParameterError(
                "control_period_s",
                f"expected a whole multiple of dt_s = {self.dt_s} s, got {self.control_period_s!r}",
            )
        if not (math.isfinite(self.max_time_s) and 0.0 < self.max_time_s <= MAX_TIME_S):
            raise ParameterError(
                "max_time_s", f"expected 0 < max_time <= {MAX_TIME_S:g} s, got {self.max_time_s!r}"
            )


#: The default law of a drop, resolved once.
_DEFAULT_LAW = resolve_law("slegers2011")


@dataclass(frozen=True, kw_only=True)
class DropConfig:
    """Everything one drop needs, as plain deterministic values (no distributions).

    Attributes
    ----------
    parafoil : ParafoilParams
        The vehicle as the flight software knows it (its MPC model, its prior glide), and the
        vehicle flown unless ``truth_parafoil`` is given.
    truth_parafoil : ParafoilParams or None
        The vehicle the truth flies when it differs from the one the flight software knows
        (a dispersed mass); ``None``: ``parafoil``.
    target_north_m, target_east_m : float
        Target position on the ground, NED [m].
    release_north_m, release_east_m, release_altitude_m : float
        Release point [m]; altitude above the target's ground level.
    release_heading_rad : float
        Heading at release [rad].
    wind : RampWind or ProfileWind
        The true wind.
    forecast_wind : RampWind or ProfileWind or None
        The forecast the flight software is given (a scenario's nominal wind; the
        ``forecast`` drift model reads it, as it is before any turn initiation point);
        ``None``: none. Never the drop's true wind, unless the two are the same.
    guidance_law : str
        Name of the guidance law (``"slegers2011"``, another built-in law, or a law outside
        dropsim, see :func:`dropsim.gnc.guidance.guidance_law`).
    law : ResolvedLaw
        That law resolved (:func:`dropsim.gnc.guidance.resolve_law`), which the simulator
        flies. A reader that resolved the name passes it; one that does not pass it, or
        whose name differs from ``guidance_law`` (a copy with another law), is resolved here
        from ``guidance_law``, once: copies made with :func:`dataclasses.replace` carry it
        along. Not compared (the name is).
    guidance : object
        The law's parameters: an instance of its ``Params`` dataclass (for ``slegers2011``,
        :class:`~dropsim.gnc.guidance.GuidanceParams`).
    assumed_wind_towards_rad : float
        Heading the prevailing wind is assumed to blow towards, clockwise from north [rad]:
        the guidance's down-range axis, and that of the miss columns.
    control : MpcSettings
    control_model : {"plant", "paper_eq35"}
        The MPC's discrete roll/yaw model: linearised from this parafoil's own plant at the
        control period (default), or the paper's eq. (35) A with B / 0.221
        (docs/model/mpc.md#roll-yaw-model).
    navigation : NavigationSettings
    sensors : SensorErrors
    sensor_biases : SensorBiases
        The biases drawn for this drop.
    start : {"release", "tip"}
        ``"release"`` flies the whole strategy; ``"tip"`` starts the terminal phase at the
        release point, taken as the turn initiation point (the paper's Fig. 7 and 8 runs).
    prior_wind_ned_mps : tuple of float or None
        Wind the flight software believes before it has estimated one [m/s], NED. ``None``:
        calm. For ``start="tip"`` runs this stands for the estimate made in energy management.
    prior_airspeed_h_mps, prior_sink_rate_mps : float or None
        Vh and Vv the flight software starts from [m/s]. ``None``: the parafoil's own trim
        glide, standing for a calibration from earlier flights; navigation refines them.
    gusts : GustProfile or None
        Turbulence realisation added to ``wind`` (``None``: the mean wind only).
    atmosphere : Atmosphere or None
        The air density the truth flies in, read by the plant at every RK4 stage (``None``:
        the truth vehicle's constant ``air_density_kgpm3``, the paper's 1.225 kg/m^3).
    ground_elevation_m : float
        Elevation of the ground (the target's) above mean sea level [m]: the ISA is taken at
        ``ground_elevation_m + altitude``. See ``docs/model/atmosphere-and-site.md``.
    sim : SimSettings
    actuator : ServoSettings or None
        The brake servo between the flight software's command and the canopy (truth side;
        ``None``: the command is applied at once).
    deployment : Deployment or None
        The canopy's opening between the aircraft's release (the ``release_*`` point) and
        guided flight (truth side; ``None``: guided flight starts at the release point, at
        trim, as the paper's runs do).
    terrain : Terrain or None
        The ground under the vehicle, heights above the site's ground (``ground_elevation_m``)
        on a grid (``None``: the flat ground ``down = 0``). The drop ends where its path
        meets it; a path that leaves the grid is an error. Guidance, wind and air density
        keep the site's ground as their altitude origin
        (``docs/model/atmosphere-and-site.md#terrain``).
    """

    parafoil: ParafoilParams = field(default_factory=ParafoilParams)
    truth_parafoil: ParafoilParams | None = None
    target_north_m: float = 0.0
    target_east_m: float = 0.0
    release_north_m: float = -760.0
    release_east_m: float = 0.0
    release_altitude_m: float = 700.0
    release_heading_rad: float = 0.0
    wind: RampWind | ProfileWind = field(
        default_factory=lambda: RampWind(speed_mps=4.75, towards_rad=0.0)
    )
    forecast_wind: RampWind | ProfileWind | None = None
    guidance_law: str = "slegers2011"
    guidance: Any = field(default_factory=GuidanceParams)
    law: ResolvedLaw = field(default_factory=lambda: _DEFAULT_LAW, compare=False, repr=False)
    assumed_wind_towards_rad: float = 0.0
    control: MpcSettings = field(default_factory=MpcSettings)
    control_model: Literal["plant", "paper_eq35"] = "plant"
    navigation: NavigationSettings = field(default_factory=NavigationSettings)
    sensors: SensorErrors = field(default_factory=SensorErrors)
    sensor_biases: SensorBiases | None = None
    start: Literal["release", "tip"] = "release"
    prior_wind_ned_mps: tuple[float, float] | None = None
    prior_airspeed_h_mps: float | None = None
    prior_sink_rate_mps: float | None = None
    gusts: GustProfile | None = None
    atmosphere: Atmosphere | None = None
    ground_elevation_m: float = 0.0
    sim: SimSettings = field(default_factory=SimSettings)
    actuator: ServoSettings | None = None
    deployment: Deployment | None = None
    terrain: Terrain | None = None

    def __post_init__(self) -> None:
        if not (
            math.isfinite(self.release_altitude_m)
            and 0.0 < self.release_altitude_m <= MAX_RELEASE_ALTITUDE_M
        ):
            raise ParameterError(
                "release_altitude_m",
                f"expected 0 < altitude <= {MAX_RELEASE_ALTITUDE_M:g} m "
                f"above ground, got {self.release_altitude_m!r}",
            )
        if self.law.name != self.guidance_law:
            object.__setattr__(self, "law", resolve_law(self.guidance_law))
        law = self.law.cls
        if not isinstance(self.guidance, law.Params):
            raise ParameterError(
                "guidance",
                f"expected the parameters of the {self.guidance_law!r} law "
                f"({law.Params.__name__}), got {type(self.guidance).__name__}",
            )
        if not (
            math.isfinite(self.ground_elevation_m) and -500.0 <= self.ground_elevation_m <= 9000.0
        ):
            raise ParameterError(
                "ground_elevation_m", f"expected -500 to 9000 m, got {self.ground_elevation_m!r}"
            )
        if not math.isfinite(self.assumed_wind_towards_rad):
            raise ParameterError("assumed_wind_towards_rad", "expected a finite number")
        if self.control_model not in ("plant", "paper_eq35"):
            raise ParameterError(
                "control_model", f"expected 'plant' or 'paper_eq35', got {self.control_model!r}"
            )
        if self.start not in ("release", "tip"):
            raise ParameterError("start", f"expected 'release' or 'tip', got {self.start!r}")
        if self.control_model == "paper_eq35":
            eq35_period_s = RollYawModel.paper_eq35().sample_time_s
            if abs(self.sim.control_period_s - eq35_period_s) > 1e-12:
                raise ParameterError(
                    "control_model",
                    f"'paper_eq35' is the paper's model sampled at "
                    f"{eq35_period_s} s; the control period is {self.sim.control_period_s} s "
                    "(use 'plant')",
                )
        if abs(self.sensors.sample_period_s - self.sim.control_period_s) > 1e-12:
            raise ParameterError(
                "sensors.sample_period_s",
                f"expected {self.sim.control_period_s} s, the "
                "control period (simulation.control_period_s): the sensors are sampled once "
                f"per control period; got {self.sensors.sample_period_s} s",
            )

    @property
    def flown_parafoil(self) -> ParafoilParams:
        """The vehicle the truth flies: ``truth_parafoil``, else ``parafoil``."""
        return self.truth_parafoil if self.truth_parafoil is not None else self.parafoil


@dataclass(frozen=True)
class PhaseEvent:
    """A guidance transition: its name, time since release and true position.

    Attributes
    ----------
    name : str
        One of ``dropsim.sim.EVENT_NAMES``.
    time_s : float
        Time since release [s].
    north_m, east_m : float
        True position, NED [m].
    altitude_m : float
        True altitude above the target's ground level [m].
    """

    name: str
    time_s: float
    north_m: float
    east_m: float
    altitude_m: float


@dataclass(frozen=True)
class DropResult:
    """Outcome of one drop.

    Attributes
    ----------
    status : str
        One of ``dropsim.sim.STATUSES``.
    message : str
        Human-readable reason for a failure ('' when landed).
    impact_north_m, impact_east_m : float
        Impact point, NED [m] (NaN when not landed).
    impact_time_s : float
        Time of impact since release [s].
    miss_m : float
        Horizontal distance from impact to target [m].
    miss_downwind_m, miss_crosswind_m : float
        The miss in the assumed-wind target frame (x downwind, y to its right) [m].
    impact_ground_speed_mps, impact_track_rad, impact_heading_rad : float
        Ground speed, ground-track direction and heading at impact.
    events : tuple of PhaseEvent
    trajectory : Trajectory or None
        Time histories (``record=True`` and landed only).
    """

    status: str
    message: str
    impact_north_m: float
    impact_east_m: float
    impact_time_s: float
    miss_m: float
    miss_downwind_m: float
    miss_crosswind_m: float
    impact_ground_speed_mps: float
    impact_track_rad: float
    impact_heading_rad: float
    events: tuple[PhaseEvent, ...]
    trajectory: Trajectory | None = None

    def event(self, name: str) -> PhaseEvent | None:
        """The first event of that name, or None."""
        for ev in self.events:
            if ev.name == name:
                return ev
        return None

    def as_row(self) -> dict[str, float | str]:
        """Flat record for the impacts table (no trajectory). Missing events are NaN."""
        row: dict[str, float | str] = {
            "status": self.status,
            "message": self.message,
            "impact_north_m": self.impact_north_m,
            "impact_east_m": self.impact_east_m,
            "impact_time_s": self.impact_time_s,
            "miss_m": self.miss_m,
            "miss_downwind_m": self.miss_downwind_m,
            "miss_crosswind_m": self.miss_crosswind_m,
            "impact_ground_speed_mps": self.impact_ground_speed_mps,
            "impact_track_rad": self.impact_track_rad,
            "impact_heading_rad": self.impact_heading_rad,
        }
        for name in ("em_exit", "tip", "fa_start"):
            ev = self.event(name)
            nan = math.nan
            row[f"{name}_time_s"] = ev.time_s if ev else nan
            row[f"{name}_north_m"] = ev.north_m if ev else nan
            row[f"{name}_east_m"] = ev.east_m if ev else nan
            row[f"{name}_altitude_m"] = ev.altitude_m if ev else nan
        return row

    @classmethod
    def failure(cls, status: str, message: str) -> DropResult:
        """A result for a drop that did not land."""
        nan = math.nan
        return cls(status, message, nan, nan, nan, nan, nan, nan, nan, nan, nan, ())


def density_table(config: DropConfig) -> dynamics.DensityTable | None:
    """The plant's density against altitude for a drop (``None``: the vehicle's constant),
    up to 100 m above its release (held constant above)."""
    if config.atmosphere is None:
        return None
    return dynamics.DensityTable(
        *config.atmosphere.table(
            ground_elevation_m=config.ground_elevation_m,
            top_altitude_m=config.release_altitude_m + 100.0,
        )
    )


@dataclass(frozen=True)
class FlightSetup:
    """What a process computes once per vehicle before its first drop: the trim glides and
    the MPC's gains, made in one process and installed in others.

    A campaign's workers get the nominal vehicle's set-up from the campaign's process
    (:func:`flight_setup`, :func:`install_flight_setup`), so they do not solve the trim or
    linearise the plant themselves, nor import ``scipy.optimize`` to do it
    (docs/validation/performance.md#worker-start-up). The values are those the worker
    would compute (same code, same inputs; pickling keeps every bit).
    """

    trims: tuple[tuple[ParafoilParams, trim_analysis.Trim], ...]
    controllers: tuple[tuple[tuple[Any, ...], MpcController], ...]


_INSTALLED_TRIMS: dict[ParafoilParams, trim_analysis.Trim] = {}
_INSTALLED_CONTROLLERS: dict[tuple[Any, ...], MpcController] = {}


def flight_setup(config: DropConfig) -> FlightSetup:
    """The set-up of a drop's vehicles (computed here, or taken from this process's caches)."""
    key = _controller_key(config)
    vehicles = dict.fromkeys((config.parafoil, config.flown_parafoil))
    return FlightSetup(
        trims=tuple((p, _trim(p)) for p in vehicles),
        controllers=((key, _controller(*key)),),
    )


def install_flight_setup(setup: FlightSetup) -> None:
    """Use ``setup``'s trims and gains in this process from now on (see :class:`FlightSetup`)."""
    _INSTALLED_TRIMS.update(setup.trims)
    _INSTALLED_CONTROLLERS.update(setup.controllers)


def _trim(params: ParafoilParams) -> trim_analysis.Trim:
    installed = _INSTALLED_TRIMS.get(params)
    return installed if installed is not None else _solve_trim(params)


@functools.lru_cache(maxsize=32)
def _solve_trim(params: ParafoilParams) -> trim_analysis.Trim:
    return trim_analysis.trim(params)


@functools.lru_cache(maxsize=32)
def _plant(params: ParafoilParams) -> dynamics.Plant:
    return dynamics.Plant(params)


def _controller_key(cfg: DropConfig) -> tuple[Any, ...]:
    return (cfg.parafoil, cfg.control_model, cfg.sim.control_period_s, cfg.control)


def _controller(
    params: ParafoilParams, model_name: str, sample_time_s: float, settings: MpcSettings
) -> MpcController:
    """The MPC with its constant gain, computed once per parafoil, model and settings."""
    installed = _INSTALLED_CONTROLLERS.get((params, model_name, sample_time_s, settings))
    if installed is not None:
        return installed
    return _make_controller(params, model_name, sample_time_s, settings)


@functools.lru_cache(maxsize=32)
def _make_controller(
    params: ParafoilParams, model_name: str, sample_time_s: float, settings: MpcSettings
) -> MpcController:
    if model_name == "paper_eq35":  # its sample time is checked by DropConfig
        model = RollYawModel.paper_eq35()
    else:
        ad, bd = trim_analysis.linearize_roll_yaw(params, sample_time_s)
        model = RollYawModel(Ad=ad, Bd=bd, sample_time_s=sample_time_s)
    return MpcController(model, settings)


def release_state(config: DropConfig, wind_north_mps: float, wind_east_mps: float) -> FloatArray:
    """Plant state at release: the trim glide (air-relative) at the release point and heading,
    carried by the local wind; with a deployment, at the point where the canopy has opened
    (:meth:`~dropsim.truth.deployment.Deployment.displacement`, with the wind given)."""
    x = _trim(config.flown_parafoil).state.copy()
    north, east, altitude = config.release_north_m, config.release_east_m, config.release_altitude_m
    if config.deployment is not None:  # guided flight starts where the canopy has opened
        vh = _trim(config.flown_parafoil).Vh_mps
        dn, de, dh = config.deployment.displacement(
            config.release_heading_rad, wind_north_mps, wind_east_mps, vh
        )
        north, east, altitude = north + dn, east + de, altitude - dh
        if not altitude > 0.0:
            raise ParameterError(
                "deployment",
                f"the canopy opens {dh:g} m below a release at "
                f"{config.release_altitude_m:g} m, at or below the ground",
            )
    x[dynamics.IX_N] = north
    x[dynamics.IX_E] = east
    x[dynamics.IX_D] = -altitude
    x[dynamics.IX_PSI] = config.release_heading_rad
    t_ib = dcm_ned_to_body(x[dynamics.IX_PHI], x[dynamics.IX_THETA], x[dynamics.IX_PSI])
    x[dynamics.IX_U : dynamics.IX_W + 1] += _fixed_order.matvec(
        t_ib, [wind_north_mps, wind_east_mps, 0.0]
    )
    return x


_MAX_ATTITUDE_RAD = math.radians(80.0)


def _state_ok(x: list[float]) -> bool:
    """Every component finite and roll and pitch within 80 deg (else the drop diverged).

    On a list of floats (``ndarray.tolist``): a twentieth of the cost of
    ``np.all(np.isfinite(...))`` once per control period.
    """
    return (
        all(map(math.isfinite, x))
        and abs(x[dynamics.IX_PHI]) <= _MAX_ATTITUDE_RAD
        and abs(x[dynamics.IX_THETA]) <= _MAX_ATTITUDE_RAD
    )


#: How a drop is flown: ``"python"``, the loop of this module (any law, and the only one that
#: records a trajectory); ``"compiled"``, one numba call (:mod:`dropsim.drop_kernel`) for the
#: built-in laws; ``"auto"``, compiled where every part has a twin, else Python. The tables
#: are the same either way (tests/integration/test_compiled_drop.py).
ENGINES = ("python", "compiled", "auto")


def simulate_drop(
    config: DropConfig,
    rng: np.random.Generator,
    *,
    record: bool = False,
    engine: Literal["python", "compiled", "auto"] = "auto",
) -> DropResult:
    """Fly one drop from release (or from the TIP) to impact.

    Parameters
    ----------
    config : DropConfig
    rng : numpy.random.Generator
        Source of the per-sample sensor noise (the drop's ``sensors`` stream).
    record : bool
        Keep time histories (at the control period) in ``DropResult.trajectory``, a
        :class:`~dropsim.trajectory.Trajectory` (always flown by the Python loop).
    engine : {"auto", "python", "compiled"}
        Which loop flies the drop (:data:`ENGINES`); the result is the same. ``"compiled"``
        raises a :class:`~dropsim.errors.ParameterError` for a law without a compiled twin.

    Returns
    -------
    DropResult
        Never raises for a flight that goes wrong: divergence (a non-finite state, roll or
        pitch beyond 80 deg), a timeout, or an exception inside the flight software become a
        status with its message.
    """
    biases = config.sensor_biases if config.sensor_biases is not None else SensorBiases.zero()
    if engine != "python" and not record:
        if engine not in ENGINES:
            raise ParameterError("engine", f"expected one of {', '.join(ENGINES)}, got {engine!r}")
        compiled = _compiled_drop(config, biases, rng, required=engine == "compiled")
        if compiled is not None:
            return compiled
    sampler = SensorSampler(config.sensors, biases, rng)
    try:
        return _fly(config, sampler, record)
    finally:
        sampler.close()  # the stream ends where one draw per sample would leave it


class _DropStart(NamedTuple):
    """What both loops build before a drop's first sample (:func:`_drop_start`)."""

    plant: dynamics.Plant
    controller: MpcController
    wind_table: dynamics.WindTable
    density: dynamics.DensityTable | None
    state: FloatArray
    navigator: Navigator
    context: GuidanceContext
    law: GuidanceLaw


def _drop_start(cfg: DropConfig) -> _DropStart:
    """The plant, MPC, wind table, release state, navigator and law of a drop, made (and
    checked, raising on the same inputs) in the same order for either loop."""
    plant = _plant(cfg.flown_parafoil)
    trim = _trim(cfg.parafoil)  # the flight software's calibration: the vehicle it knows
    controller = _controller(*_controller_key(cfg))
    wind_table = dynamics.WindTable(*with_gusts(cfg.wind.arrays(None), cfg.gusts))
    density = density_table(cfg)
    w0n, w0e = wind_table.at(cfg.release_altitude_m)
    state = release_state(cfg, w0n, w0e)
    _check_release_over_terrain(cfg.terrain, state)
    navigator = Navigator(
        cfg.navigation,
        prior_wind_ned_mps=cfg.prior_wind_ned_mps or (0.0, 0.0),
        prior_airspeed_h_mps=cfg.prior_airspeed_h_mps or trim.Vh_mps,
        prior_sink_rate_mps=cfg.prior_sink_rate_mps or trim.Vv_mps,
    )
    context = _guidance_context(cfg, controller.horizon_steps, trim)
    law = cfg.law.cls(cfg.guidance, context)
    return _DropStart(plant, controller, wind_table, density, state, navigator, context, law)


def _fly(cfg: DropConfig, sampler: SensorSampler, record: bool) -> DropResult:
    """The loop of :func:`simulate_drop`."""
    st = cfg.sim
    plant, controller, wind_table, density, state, navigator, _, law = _drop_start(cfg)
    terrain = cfg.terrain
    fsw = FlightSoftware(navigator, law, controller)
    servo = None if cfg.actuator is None else Servo(cfg.actuator)
    n_sub = round(st.control_period_s / st.dt_s)
    buf = np.empty((n_sub + 1, dynamics.N_STATES))
    step = plant.stepper(n_sub, st.dt_s, buf, density=density)
    one = np.empty((2, dynamics.N_STATES))  # a single step, below the site's ground
    step_one = plant.stepper(1, st.dt_s, one, density=density)
    held = np.empty(n_sub)  # the brake held over the period, one value per RK4 step
    events: list[PhaseEvent] = [_event("release", 0.0, state)]
    tip_seen = False
    rec = TrajectoryRecorder()
    t = 0.0
    n_periods = 0
    while True:
        try:
            meas = sampler.measure(state)
            brake = fsw.step(t, meas)
        except (ValueError, ArithmeticError, RuntimeError) as exc:
            return _failed("error", f"flight software at t = {t:.1f} s: {exc}", events)
        out = fsw.last_output
        assert out is not None
        for ev in out.events:
            events.append(_event(ev.name, ev.time_s, state))
            if ev.name == "tip" and not tip_seen and cfg.wind.follows_guidance_tip:
                tip_seen = True
                tip_alt = -float(state[dynamics.IX_D])
                wind_table = dynamics.WindTable(*with_gusts(cfg.wind.arrays(tip_alt), cfg.gusts))
        if record:
            _record(rec, t, state, fsw, brake, out, wind_table)
        if servo is None:
            held.fill(brake)
            applied = held
        else:
            applied = servo.deliver(brake, n_sub, st.dt_s)
        n_done = step(state, applied, wind_table)
        n_done, where = _period_end(terrain, buf, n_done, applied, (step_one, one, wind_table))
        new = buf[n_done]
        if not _state_ok(new.tolist()):
            return _failed("diverged", f"plant state diverged at t = {t:.1f} s", events)
        if where == _GROUND:  # the step that reached the ground is the last written
            prev = buf[n_done - 1]
            return _impact(
                cfg, prev, new, t + (n_done - 1) * st.dt_s, st.dt_s, events, rec if record else None
            )
        if where != _AIR:  # the path left the terrain's grid
            return _failed("error", f"t = {t:.1f} s: {where}", events)
        state = new.copy()
        n_periods += 1
        t = n_periods * st.control_period_s
        if t > st.max_time_s:
            return _failed(
                "timeout",
                f"still airborne at {-state[dynamics.IX_D]:.0f} m after {st.max_time_s:.0f} s",
                events,
            )


_GROUND, _AIR = "ground", "air"


def _check_release_over_terrain(terrain: Terrain | None, state: FloatArray) -> None:
    """Guided flight must start inside the terrain's grid and above its ground (a
    ``ValueError`` otherwise, the drop's error row)."""
    if terrain is None:
        return
    try:
        clearance_m = terrain.clearance_m(state)
    except TerrainExtentError as exc:
        raise TerrainExtentError(f"at release: {exc}") from None
    if not clearance_m > 0.0:
        raise ValueError(
            f"terrain: guided flight starts {-clearance_m:.1f} m below the ground under it "
            "(expected a release above the terrain)"
        )


def _period_end(
    terrain: Terrain | None,
    buf: FloatArray,
    n_done: int,
    applied: FloatArray,
    single_step: tuple[Callable[[FloatArray, FloatArray, dynamics.WindTable], int], FloatArray,
                       dynamics.WindTable],
) -> tuple[int, str]:  # fmt: skip
    """The period's last row in ``buf`` and where it is: ``"ground"``, ``"air"``, or why the
    path cannot go on (it left the terrain's grid). Without a terrain, the plant's own test
    ``down >= 0`` on its last step."""
    if terrain is None or not _state_ok(buf[n_done].tolist()):
        return n_done, _GROUND if buf[n_done, dynamics.IX_D] >= 0.0 else _AIR
    try:
        n, grounded = _over_terrain(terrain, buf, n_done, applied, *single_step)
    except TerrainExtentError as exc:
        return n_done, str(exc)
    return n, _GROUND if grounded else _AIR


def _over_terrain(
    terrain: Terrain,
    buf: FloatArray,
    n_done: int,
    applied: FloatArray,
    step_one: Callable[[FloatArray, FloatArray, dynamics.WindTable], int],
    one: FloatArray,
    wind_table: dynamics.WindTable,
) -> tuple[int, bool]:
    """The period's last row and whether it is on the terrain, from the plant's steps in
    ``buf`` (rows 0 to ``n_done`` written).

    The plant stops at the site's ground (``down >= 0``); where the terrain lies below it the
    period goes on one step at a time (``step_one`` writes its step in ``one[1]``), with the
    brake each step had, until the terrain or the period's end. Each step is the same
    arithmetic as in the plant's own loop.
    """
    contact = terrain.first_contact(buf, n_done)
    if contact is not None:
        return contact, True
    n_sub = applied.shape[0]
    k = n_done
    while k < n_sub:
        step_one(buf[k], applied[k : k + 1], wind_table)
        buf[k + 1] = one[1]
        k += 1
        if terrain.first_contact(buf[k - 1 :], 1) is not None:
            return k, True
    return k, False


def _event(name: str, time_s: float, state: FloatArray) -> PhaseEvent:
    return PhaseEvent(
        name,
        float(time_s),
        float(state[dynamics.IX_N]),
        float(state[dynamics.IX_E]),
        float(-state[dynamics.IX_D]),
    )


def _failed(status: str, message: str, events: list[PhaseEvent]) -> DropResult:
    base = DropResult.failure(status, message)
    return dataclasses.replace(base, events=tuple(events))


def _impact(
    cfg: DropConfig,
    prev: FloatArray,
    new: FloatArray,
    t_prev: float,
    dt: float,
    events: list[PhaseEvent],
    rec: TrajectoryRecorder | None,
) -> DropResult:
    if cfg.terrain is None:
        z0, z1 = prev[dynamics.IX_D], new[dynamics.IX_D]
        f = -z0 / (z1 - z0) if z1 != z0 else 1.0
    else:
        f = cfg.terrain.crossing(prev, new)
    point = prev + f * (new - prev)
    t_imp = t_prev + f * dt
    vn = (new[dynamics.IX_N] - prev[dynamics.IX_N]) / dt
    ve = (new[dynamics.IX_E] - prev[dynamics.IX_E]) / dt
    dn = float(point[dynamics.IX_N] - cfg.target_north_m)
    de = float(point[dynamics.IX_E] - cfg.target_east_m)
    along, across = ned_to_target(
        float(point[dynamics.IX_N]),
        float(point[dynamics.IX_E]),
        cfg.target_north_m,
        cfg.target_east_m,
        cfg.assumed_wind_towards_rad,
    )
    events = [*events, _event("impact", t_imp, point)]
    trajectory = rec.result() if rec is not None else None
    return DropResult(
        status="landed",
        message="",
        impact_north_m=float(point[dynamics.IX_N]),
        impact_east_m=float(point[dynamics.IX_E]),
        impact_time_s=float(t_imp),
        miss_m=math.hypot(dn, de),
        miss_downwind_m=float(along),
        miss_crosswind_m=float(across),
        impact_ground_speed_mps=math.hypot(vn, ve),
        impact_track_rad=math.atan2(ve, vn),
        impact_heading_rad=float(wrap_angle(float(point[dynamics.IX_PSI]))),
        events=tuple(events),
        trajectory=trajectory,
    )


def _record(
    rec: TrajectoryRecorder,
    t: float,
    state: FloatArray,
    fsw: FlightSoftware,
    brake: float,
    out: GuidanceOutput,
    wind_table: dynamics.WindTable,
) -> None:
    """One sample of the trajectory; a new signal is one keyword here (and its meaning in
    ``dropsim.trajectory.SIGNALS``)."""
    est = fsw.last_estimate
    assert est is not None
    wn, we = wind_table.at(-float(state[dynamics.IX_D]))
    pos, euler, wind_est = est.position_ned_m, est.euler_rad, est.wind_ned_mps
    rec.add(
        t,
        state,
        out.phase.value,
        est_north_m=pos[0],
        est_east_m=pos[1],
        est_down_m=pos[2],
        est_phi_rad=euler[0],
        est_theta_rad=euler[1],
        est_psi_rad=euler[2],
        est_wind_north_mps=wind_est[0],
        est_wind_east_mps=wind_est[1],
        est_airspeed_h_mps=est.airspeed_h_mps,
        est_sink_rate_mps=est.sink_rate_mps,
        wind_north_mps=wn,
        wind_east_mps=we,
        brake=brake,
        heading_ref_rad=float(out.heading_refs_rad[0]),
        frame_heading_rad=out.frame_heading_rad,
    )
    if out.plan is not None:  # a final turn planned at this sample, NED
        rec.add_plan(out.plan.time_s, out.plan.north_m, out.plan.east_m)


#: Sensor samples drawn at a time for the compiled drop (a paper drop takes about 400).
_NOISE_BLOCK = 128


def _read_only(a: FloatArray) -> FloatArray:
    """``a`` as a read-only, contiguous float64 array (a view where it can be): numba
    compiles a kernel once per argument type, and a writeable array is another type."""
    a = np.ascontiguousarray(a, dtype=np.float64)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a


#: The terrain's arrays of a drop without one (not read by the kernel), typed as a
#: terrain's are.
_NO_TERRAIN = (_read_only(np.zeros(2)), _read_only(np.zeros(2)), _read_only(np.zeros((2, 2))))


def _compiled_drop(
    cfg: DropConfig, biases: SensorBiases, rng: np.random.Generator, *, required: bool
) -> DropResult | None:
    """The drop flown by :func:`dropsim.drop_kernel.fly`, or ``None`` where it must be flown
    by the Python loop (a law without a twin under ``"auto"``; a condition the Python loop
    turns into an error row, in which case ``rng`` is set back to where it was)."""
    from dropsim import drop_kernel as K
    from dropsim.gnc.guidance.twins.dispatch import twin_for
    from dropsim.gnc.guidance.twins.layout import TwinUnsupported

    start = _drop_start(cfg)
    try:
        law_code, lp, lm = twin_for(cfg.law.cls, cfg.guidance, start.context)
    except TwinUnsupported as exc:
        if required:
            raise ParameterError("engine", f"'compiled' cannot fly this drop: {exc}") from None
        return None
    stream = rng.bit_generator.state
    result = _fly_kernel(
        cfg, K, start, law_code, lp, lm, SensorSampler(cfg.sensors, biases, rng, block=_NOISE_BLOCK)
    )
    if result is None:  # re-flown by the Python loop from the same stream
        rng.bit_generator.state = stream
    return result


def _guidance_context(
    cfg: DropConfig, horizon_steps: int, trim: trim_analysis.Trim
) -> GuidanceContext:
    """The mission the law flies (as ``_fly`` builds it)."""
    st = cfg.sim
    return GuidanceContext(
        target_north_m=cfg.target_north_m,
        target_east_m=cfg.target_east_m,
        assumed_wind_towards_rad=cfg.assumed_wind_towards_rad,
        horizon_steps=horizon_steps,
        control_period_s=st.control_period_s,
        start=cfg.start,
        forecast=None
        if cfg.forecast_wind is None
        else WindForecast(*cfg.forecast_wind.arrays(None)),
        wind_estimate_lag_s=cfg.navigation.wind_lag_s(st.control_period_s, trim.Vh_mps),
    )


def _fly_kernel(
    cfg: DropConfig,
    K: types.ModuleType,
    start: _DropStart,
    law_code: int,
    lp: FloatArray,
    lm: FloatArray,
    sampler: SensorSampler,
) -> DropResult | None:
    """The loop of :func:`_compiled_drop`: the kernel's calls and what Python does between
    them (noise blocks, the wind table at the TIP), then the result as ``_fly`` makes it."""
    st = cfg.sim
    plant, controller, wind_table, density, state, navigator = start[:6]
    density = density or plant._density
    terrain = cfg.terrain
    s = np.zeros(K.N_SET)
    s[K.S_DT] = st.dt_s
    s[K.S_PERIOD] = st.control_period_s
    s[K.S_MAX_TIME] = st.max_time_s
    s[K.S_FOLLOWS_TIP] = float(bool(cfg.wind.follows_guidance_tip))
    if cfg.actuator is not None:
        s[K.S_HAS_SERVO] = 1.0
        s[K.S_SERVO_GAIN], s[K.S_SERVO_MAX_STEP] = cfg.actuator.step_response(st.dt_s)
    s[K.S_MIN_SINK] = navigator._min_sink
    s[K.S_CONVERGED_VAR] = navigator._converged_var
    s[K.S_MPC_G_SUM] = controller._g_sum
    s[K.S_MPC_LIMIT] = controller._limit
    tn, te, th = _NO_TERRAIN
    if terrain is not None:
        s[K.S_HAS_TERRAIN] = 1.0
        s[K.S_TERRAIN_HIGHEST] = terrain.highest_m
        tn, te, th = (_read_only(a) for a in (terrain.north_m, terrain.east_m, terrain.height_m))
    ctl = np.zeros(K.N_CTL)
    n_sub = round(st.control_period_s / st.dt_s)
    buf = np.empty((n_sub + 1, dynamics.N_STATES))
    one = np.empty((2, dynamics.N_STATES))
    held = np.empty(n_sub)
    drop_events = np.empty((K.MAX_DROP_EVENTS, K.N_EVENT_COLUMNS))
    events: list[PhaseEvent] = [_event("release", 0.0, state)]
    noise = sampler.rows()
    while True:
        code = K.fly(
            state, ctl, s, noise, plant._packed, wind_table.altitude_m, wind_table.north_mps,
            wind_table.east_mps, density.altitude_m, density.density_kgpm3, tn, te, th,
            navigator._x, navigator._c, law_code, lp, lm, controller._g, controller._h, buf,
            one, held, drop_events,
        )  # fmt: skip
        if code == K.NEED_NOISE:
            sampler.advance(len(noise))
            noise = sampler.rows()
            ctl[K.C_NOISE_NEXT] = 0.0
            continue
        if code == K.NEED_TIP_WIND:
            tip_alt = float(ctl[K.C_TIP_ALT])
            wind_table = dynamics.WindTable(*with_gusts(cfg.wind.arrays(tip_alt), cfg.gusts))
            continue
        break
    if code == K.FALLBACK:
        return None
    sampler.advance(int(ctl[K.C_NOISE_NEXT]))
    sampler.close()  # the stream just after the samples taken
    for row in drop_events[: int(ctl[K.C_N_EVENTS])]:
        name = EVENT_NAMES[int(row[0])]
        events.append(PhaseEvent(name, float(row[1]), float(row[2]), float(row[3]), float(row[4])))
    t = float(ctl[K.C_T])
    if code == K.DIVERGED:
        return _failed("diverged", f"plant state diverged at t = {t:.1f} s", events)
    if code == K.TIMEOUT:
        return _failed(
            "timeout",
            f"still airborne at {-state[dynamics.IX_D]:.0f} m after {st.max_time_s:.0f} s",
            events,
        )
    n_done = int(ctl[K.C_N_DONE])
    return _impact(
        cfg, buf[n_done - 1], buf[n_done], t + (n_done - 1) * st.dt_s, st.dt_s, events, None
    )
