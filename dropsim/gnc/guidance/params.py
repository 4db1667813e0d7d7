"""Parameters of the paper's pattern (energy management, homing, final turn, approach).

:class:`PatternParams` holds what every law flying the paper's pattern needs (the
``constant_rate_turn`` baseline uses it as it is); :class:`GuidanceParams` adds the optimal
final turn's parameters (the ``slegers2011`` law).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from dropsim.errors import ParameterError
from dropsim.gnc.idvd import IdvdSettings

#: Orientation of the target frame (see :class:`PatternParams`).
FrameMode = Literal["assumed", "estimated_wind"]
#: Navigation's air data after the TIP (see :class:`PatternParams`).
AirDataMode = Literal["freeze", "estimate"]
#: Strong-wind option (see :class:`PatternParams`).
StrongWindMode = Literal["paper", "backing"]
#: Unreachable-target option (see :class:`PatternParams`).
UnreachableMode = Literal["paper", "min_miss"]
#: Reading of eq. (34) (see :class:`GuidanceParams`).
FaEfficiencyReading = Literal["airspeed", "ground_distance"]
#: Side of the final turn (see :class:`GuidanceParams`).
FinalTurnSide = Literal["left", "right", "best"]
#: How the pattern's predictions model the drift (see :class:`GuidanceParams`).
DriftModel = Literal["constant", "forecast"]


def _require_positive(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (math.isfinite(value) and value > 0.0):
            raise ParameterError(name, f"expected a finite number > 0, got {value!r}")


def _require_nonnegative(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (math.isfinite(value) and value >= 0.0):
            raise ParameterError(name, f"expected a finite number >= 0, got {value!r}")


def _require_choice(obj: object, name: str, options: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in options:
        expected = " or ".join(repr(o) for o in options)
        raise ParameterError(name, f"expected {expected}, got {value!r}")


@dataclass(frozen=True, kw_only=True)
class PatternParams:
    """The paper's pattern: box, homing line, final-turn radius and approach; defaults are
    the paper's section 6 values.

    Attributes
    ----------
    away_distance_m : float
        Distance upwind of the target of the energy-management box's near (downwind) side [m].
    cycle_distance_m : float
        Length of the box's legs along the wind [m].
    turn_radius_m : float
        R, the final-turn radius; the box is 2R wide [m].
    approach_time_s : float
        Tapp_des, desired final-approach time [s].
    frame : {"assumed", "estimated_wind"}
        Orientation of the target frame in which the box, the exit test, homing, the final
        turn and the final approach are laid out (eq. 7-34 assume the wind along its x axis).
        ``"assumed"`` (default, the paper's section 6: "prevailing wind is assumed by the
        system to travel down range at a heading of zero degrees while the true wind heading
        varies") keeps the assumed heading throughout, so a true wind 15 deg off blows across
        the final turn, about 1.5 m/s for 18 s, unmodelled. ``"estimated_wind"`` follows the
        direction of the navigation's wind estimate (low-passed, 20 s) once it has converged
        (before that, and below 1 m/s, the assumed heading) during energy management, and
        holds it from the exit on.
    air_data_after_tip : {"freeze", "estimate"}
        Whether navigation goes on estimating wind, Vh and Vv during the final turn and
        approach. The paper estimates them "during energy management and homing" and plans
        with "the last known wind", but credits the turn updates with "robustness to changing
        winds", which needs a fresh estimate under the section 6 ramp (W at the TIP to
        W + WF at the ground). ``"freeze"`` (default) is the paper's reading; ``"estimate"``
        keeps the fit running: over 1,000 paper drops it lowered the mean miss by 0.8 m
        (better in 78 % of drops) at a cost of about 1 m in the noise-free, constant-wind
        Fig. 7/8 runs, where the prior is exact.
    strong_wind_approach : {"paper", "backing"}
        What to do when the wind exceeds the airspeed and the parafoil, holding into it, is
        already at or past its TIP when homing would begin, or would drift past the target
        even holding straight into the wind. ``"paper"`` (default) flies the paper's
        pattern regardless: the final turn then starts facing the wind, which it was not
        designed for. ``"backing"`` (beyond the paper) lands it backwards from where it is,
        without a turn (:mod:`dropsim.gnc.guidance.backing`).
    unreachable_target : {"paper", "min_miss"}
        What to do in energy management, homing or the backing approach when, by the
        converged wind estimate, the target is out of reach. ``"paper"`` (default) flies the
        pattern regardless. ``"min_miss"`` (beyond the paper) flies the heading that lands
        closest to it (:mod:`dropsim.gnc.guidance.min_miss`).
    """

    away_distance_m: float = 450.0
    cycle_distance_m: float = 125.0
    turn_radius_m: float = 37.5
    approach_time_s: float = 7.5
    frame: FrameMode = "assumed"
    air_data_after_tip: AirDataMode = "freeze"
    strong_wind_approach: StrongWindMode = "paper"
    unreachable_target: UnreachableMode = "paper"

    def __post_init__(self) -> None:
        _require_positive(
            self, "away_distance_m", "cycle_distance_m", "turn_radius_m", "approach_time_s"
        )
        _require_choice(self, "air_data_after_tip", ("estimate", "freeze"))
        _require_choice(self, "strong_wind_approach", ("paper", "backing"))
        _require_choice(self, "unreachable_target", ("paper", "min_miss"))
        _require_choice(self, "frame", ("estimated_wind", "assumed"))


@dataclass(frozen=True, kw_only=True)
class GuidanceParams(PatternParams):
    """The ``slegers2011`` law: the pattern with the optimal (IDVD) final turn.

    Attributes
    ----------
    fa_efficiency : float
        eta_final of eq. (34) [-].
    exit_lead_s : float
        t1 - texit, time before the planned end of the final turn at which tracking of the
        turn hands over to the final approach [s].
    entry_lead_time_s : float
        tpre of eq. (33): how long after the TIP the yaw command is led [s].
    entry_lead_gain : float
        Kturn of eq. (33) [-].
    n_updates : int
        Number of re-solutions of the final turn between t0 and texit.
    fa_efficiency_reading : {"airspeed", "ground_distance"}
        How eta_final of eq. (34) enters the FA point. The paper prints
        ``xf = Vh Tapp eta_final``, which is the air-distance term of eq. (17)'s
        ``xf = (Vh + W) Tapp`` with the efficiency applied. ``"airspeed"`` (default) reads it
        so: ``xf = (eta Vh + W) Tapp``, an approach that penetrates the wind with only a
        fraction eta of Vh. ``"ground_distance"`` reads it ``xf = (Vh + W) Tapp eta``. The
        two agree in light wind; when the wind exceeds the airspeed (Vh + W < 0) the second
        moves the FA point *downwind* for a less efficient approach, the opposite of the
        compensation eta is meant to make.
    idvd : IdvdSettings
        Settings of the optimal-turn solver (N, psidot_max, k_psi).
    final_turn_side : {"left", "right", "best"}
        Which way the final turn goes (docs/model/idvd.md#side-of-the-final-turn). ``"left"``
        (default) is the paper's pattern: homing on ``y = +2R``, a left turn onto the final
        approach. ``"right"`` flies the whole pattern mirrored about the wind axis (the box's
        end turns anticlockwise, homing on ``y = -2R``, a right final turn). ``"best"``
        (beyond the paper) homes on the line on the parafoil's side of the wind axis when
        homing begins, and turns towards the axis from there. (The IDVD cannot choose: its
        problem and its cost (31)-(32) are the same for a state and its mirror image, so
        for both sides from one state it gives one cost; see the page.)
    drift_model : {"constant", "forecast"}
        The wind the switch distance (7), the approach time (8), the final turn and the FA
        point (34) are predicted with (docs/model/guidance.md#drift-from-the-forecast).
        ``"constant"`` (default, the paper's) takes the navigation's wind estimate as the
        wind down to the ground. ``"forecast"`` (beyond the paper) takes the forecast
        profile the flight software is given, scaled and rotated so that it equals the
        estimate at the altitude the estimate was made, and averages it over the altitude
        band of each leg (homing, turn, approach) at the estimated sink rate.

    The pattern's own parameters are those of :class:`PatternParams`.
    """

    fa_efficiency: float = 0.95
    exit_lead_s: float = 3.0
    entry_lead_time_s: float = 6.0
    entry_lead_gain: float = 1.0
    n_updates: int = 2
    fa_efficiency_reading: FaEfficiencyReading = "airspeed"
    idvd: IdvdSettings = field(default_factory=IdvdSettings)
    final_turn_side: FinalTurnSide = "left"
    drift_model: DriftModel = "constant"

    def __post_init__(self) -> None:
        _require_positive(self, "fa_efficiency")
        super().__post_init__()
        _require_nonnegative(self, "exit_lead_s", "entry_lead_time_s", "entry_lead_gain")
        if not isinstance(self.n_updates, int) or self.n_updates < 0:
            raise ParameterError("n_updates", f"expected an integer >= 0, got {self.n_updates!r}")
        _require_choice(self, "fa_efficiency_reading", ("airspeed", "ground_distance"))
        _require_choice(self, "final_turn_side", ("left", "right", "best"))
        _require_choice(self, "drift_model", ("constant", "forecast"))
