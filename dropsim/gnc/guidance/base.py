"""What every guidance law shares: its phases, its view of the estimate, its output record
and the protocol a law meets (see docs/model/guidance-laws.md).

A guidance law sees only the navigation :class:`~dropsim.gnc.navigation.Estimate`, the
mission (:class:`GuidanceContext`: target, assumed wind heading, MPC horizon, sample time)
and its own parameters; never the truth. Once per control period :meth:`GuidanceLaw.update`
returns one :class:`GuidanceOutput`.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Protocol, TypeVar, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from dropsim.errors import ParameterError
from dropsim.frames import wrap_angle
from dropsim.gnc.forecast import WindForecast
from dropsim.gnc.navigation import Estimate

FloatArray = NDArray[np.float64]
_R = TypeVar("_R")

#: How a drop starts: from release (the whole strategy) or at the turn initiation point.
Start = Literal["release", "tip"]


class Phase(enum.Enum):
    """Phases of flight a guidance law reports; the value is the name written in tables.

    The order is the integer code of a recorded trajectory's ``phase`` channel.
    """

    ENERGY_MANAGEMENT = "energy_management"
    HOMING = "homing"
    FINAL_TURN = "final_turn"
    FINAL_APPROACH = "final_approach"
    BACKING_APPROACH = "backing_approach"
    MIN_MISS = "min_miss"
    UNGUIDED = "unguided"

    @property
    def code(self) -> int:
        """Integer code of the phase (its position in the enum)."""
        return _PHASE_CODES[self]


_PHASE_CODES = {phase: k for k, phase in enumerate(Phase)}

#: Phase names, in the order of their integer codes.
PHASES = tuple(phase.value for phase in Phase)


@dataclass(frozen=True, kw_only=True)
class GuidanceContext:
    """The mission a guidance law flies, the same for every law.

    Attributes
    ----------
    target_north_m, target_east_m : float
        Target, NED [m].
    assumed_wind_towards_rad : float
        Heading the prevailing wind is assumed to blow towards, clockwise from north [rad]
        (section 6: "assumed by the system to travel down range at a heading of zero
        degrees"); the x axis of the target frame.
    horizon_steps : int
        Number of future heading references the MPC needs (its Hp).
    control_period_s : float
        Sample time of guidance and control [s].
    start : {"release", "tip"}
        ``"tip"``: the drop begins at the turn initiation point (the paper's Fig. 7 and 8).
    forecast : WindForecast or None
        The forecast wind profile the flight software is given (a scenario's nominal wind,
        never a drop's true wind); read by the ``forecast`` drift model.
    wind_estimate_lag_s : float
        How far navigation's wind estimate lags a wind that changes as the parafoil sinks
        (:meth:`~dropsim.gnc.navigation.NavigationSettings.wind_lag_s`) [s]; the
        ``forecast`` drift model takes the estimate to be the wind that far above.
    """

    target_north_m: float = 0.0
    target_east_m: float = 0.0
    assumed_wind_towards_rad: float = 0.0
    horizon_steps: int = 10
    control_period_s: float = 0.5
    start: Start = "release"
    forecast: WindForecast | None = None
    wind_estimate_lag_s: float = 0.0

    def __post_init__(self) -> None:
        for name in ("target_north_m", "target_east_m", "assumed_wind_towards_rad"):
            if not math.isfinite(getattr(self, name)):
                raise ParameterError(name, "expected a finite number")
        if not isinstance(self.horizon_steps, int) or self.horizon_steps < 1:
            raise ParameterError(
                "horizon_steps", f"expected an integer >= 1, got {self.horizon_steps!r}"
            )
        if not (math.isfinite(self.control_period_s) and self.control_period_s > 0.0):
            raise ParameterError(
                "control_period_s", f"expected > 0 s, got {self.control_period_s!r}"
            )
        if self.start not in ("release", "tip"):
            raise ParameterError("start", f"expected 'release' or 'tip', got {self.start!r}")
        if not self.wind_estimate_lag_s >= 0.0:  # inf allowed: an estimate that never follows
            raise ParameterError(
                "wind_estimate_lag_s", f"expected >= 0 s, got {self.wind_estimate_lag_s!r}"
            )

    @property
    def horizon_offsets_s(self) -> FloatArray:
        """Times of the MPC's references after the current sample, ``k dt``, k = 1..Hp [s]."""
        offsets = np.arange(1, self.horizon_steps + 1) * self.control_period_s
        return np.asarray(offsets, dtype=np.float64)


@dataclass(frozen=True)
class TargetFrameState:
    """The estimate expressed in a target frame (x along a wind heading, y to its right).

    ``W`` follows the paper's sign: the air moves towards +x at ``-W`` (W < 0 downwind).
    Positions [m], heading [rad] in the frame (wrapped to (-pi, pi]), yaw rate [rad/s],
    speeds [m/s]; ``z_m`` is NED down (negative above the ground).
    """

    time_s: float
    x_m: float
    y_m: float
    z_m: float
    psi_rad: float
    psidot_radps: float
    W_mps: float
    W_cross_mps: float
    Vh_mps: float
    Vv_mps: float
    wind_converged: bool = False


def frozen_record(cls: type[_R], /, **fields: Any) -> _R:
    """An instance of the frozen dataclass ``cls`` from all of its fields, made without
    calling its generated ``__init__``.

    That ``__init__`` sets each field through ``object.__setattr__`` (the price of
    ``frozen=True``), six times the cost of filling the instance's ``__dict__`` at once; the
    loop builds two such records every control period. The result is the same object
    (equal, frozen, ``dataclasses.replace`` works). Only for dataclasses without
    ``__post_init__`` and with every field given (tests/test_guidance_laws.py checks both
    for the records built so).
    """
    obj = object.__new__(cls)
    obj.__dict__.update(fields)
    return obj


def mirrored(s: TargetFrameState) -> TargetFrameState:
    """The state mirrored about the target frame's x axis (the wind axis): ``y``, the
    heading, the yaw rate and the crosswind change sign. A law flown on the mirrored state,
    its headings negated, flies the mirror image of its pattern; mirroring twice gives the
    state back."""
    return frozen_record(
        TargetFrameState,
        time_s=s.time_s,
        x_m=s.x_m,
        y_m=-s.y_m,
        z_m=s.z_m,
        psi_rad=-s.psi_rad,
        psidot_radps=-s.psidot_radps,
        W_mps=s.W_mps,
        W_cross_mps=-s.W_cross_mps,
        Vh_mps=s.Vh_mps,
        Vv_mps=s.Vv_mps,
        wind_converged=s.wind_converged,
    )


def target_state(
    est: Estimate, *, target_north_m: float, target_east_m: float, chi_rad: float
) -> TargetFrameState:
    """Express a navigation estimate in the target frame of heading ``chi_rad`` [rad]."""
    # tolist: the arrays' elements as Python floats, one call per array
    north, east, down = est.position_ned_m.tolist()
    phi, theta, psi = est.euler_rad.tolist()
    _, q, r = est.rate_body_radps.tolist()
    wn, we = est.wind_ned_mps.tolist()
    dn = north - target_north_m
    de = east - target_east_m
    c, s = math.cos(chi_rad), math.sin(chi_rad)
    return frozen_record(
        TargetFrameState,
        time_s=est.time_s,
        x_m=c * dn + s * de,
        y_m=-s * dn + c * de,
        z_m=down,
        psi_rad=float(wrap_angle(psi - chi_rad)),
        psidot_radps=(q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta),
        W_mps=-(c * wn + s * we),
        W_cross_mps=-s * wn + c * we,
        Vh_mps=est.airspeed_h_mps,
        Vv_mps=est.sink_rate_mps,
        wind_converged=bool(est.wind_converged),
    )


@dataclass(frozen=True)
class GuidanceEvent:
    """A phase transition decided by the flight software: its name and time [s]."""

    name: str
    time_s: float


@dataclass(frozen=True)
class TurnPlan:
    """A path the guidance has planned (e.g. an optimal final turn), NED.

    Attributes
    ----------
    time_s : float
        When it was planned [s].
    north_m, east_m : ndarray, shape (N,)
        The planned path's points, NED [m].
    """

    time_s: float
    north_m: FloatArray
    east_m: FloatArray


@dataclass(frozen=True)
class GuidanceOutput:
    """What a guidance law returns every control period.

    Attributes
    ----------
    heading_refs_rad : ndarray, shape (horizon_steps,)
        NED headings [rad] for the samples k+1 ... k+Hp, continuous (unwrapped).
    phase : Phase
        The phase the law is in after this update.
    frame_heading_rad : float
        Heading of the target frame the law works in (x along it) [rad], for plots.
    events : tuple of GuidanceEvent
        Events decided at this update (usually none).
    plan : TurnPlan or None
        A path planned at this update, if any.
    freeze_air_data : bool
        True when the law wants navigation to hold its wind, Vh and Vv estimates from now on
        (the paper plans the final turn with "the last known wind").
    brake_command : float or None
        A brake command the flight software applies as it is, without the MPC (``None``:
        the MPC tracks ``heading_refs_rad``). The ``unguided`` law gives 0.
    """

    heading_refs_rad: FloatArray
    phase: Phase
    frame_heading_rad: float
    events: tuple[GuidanceEvent, ...] = ()
    plan: TurnPlan | None = None
    freeze_air_data: bool = False
    brake_command: float | None = None


@runtime_checkable
class GuidanceLaw(Protocol):
    """The protocol of a guidance law (docs/model/guidance-laws.md).

    A law is a class with a ``Params`` class attribute (a frozen, keyword-only dataclass of
    its parameters: the scenario's ``guidance`` keys other than ``law`` and
    ``assumed_wind_towards_deg`` / ``_from_deg``), constructed as ``Law(params, context)``, whose
    :meth:`update` is called once per control period with the navigation estimate.
    """

    Params: ClassVar[type[Any]]

    def __init__(self, params: Any, context: GuidanceContext) -> None: ...

    def update(self, est: Estimate) -> GuidanceOutput:
        """Advance the law by one sample and return its references and phase."""
        ...
