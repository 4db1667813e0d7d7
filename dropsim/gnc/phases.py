"""Guidance phases of the precision-placement strategy (Slegers & Yakimenko 2011, section 2).

Energy management around a box upwind of the target, homing to the turn initiation point,
the optimal final turn and the final approach into the wind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dropsim.frames import wrap_angle
from dropsim.gnc import analytic, idvd
from dropsim.gnc.idvd import FinalTurn, IdvdSettings
from dropsim.gnc.navigation import Estimate

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class GuidanceParams:
    """Guidance geometry and parameters; defaults are the paper's section 6 values.

    Attributes
    ----------
    away_distance_m : float
        Distance of the energy-management box's far side upwind of the target [m].
    cycle_distance_m : float
        Length of the box's legs along the wind [m].
    turn_radius_m : float
        R, the final-turn radius; the box is 2R wide [m].
    approach_time_s : float
        Tapp_des, desired final-approach time [s].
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
    assumed_wind_heading_rad : float
        Heading the prevailing wind is assumed to blow towards, clockwise from north [rad];
        it orients the target frame and the energy-management box.
    fa_efficiency_reading : {"airspeed", "ground_distance"}
        How eta_final of eq. (34) enters the FA point. The paper prints
        ``xf = Vh Tapp eta_final``, which is the air-distance term of eq. (17)'s
        ``xf = (Vh + W) Tapp`` with the efficiency applied. ``"airspeed"`` (default) reads it
        so: ``xf = (eta Vh + W) Tapp``, an approach that penetrates the wind with only a
        fraction eta of Vh. ``"ground_distance"`` is the other reading
        (docs/model/idvd.md#fa-point),
        ``xf = (Vh + W) Tapp eta``. The two agree in light wind; when the wind exceeds the
        airspeed (Vh + W < 0) the second moves the FA point *downwind* for a less efficient
        approach, the opposite of the compensation eta is meant to make.
    frame : {"estimated_wind", "assumed"}
        Orientation of the target frame in which the box, the exit test, homing, the final
        turn and the final approach are laid out (eq. 7-34 assume the wind along its x axis).
        ``"assumed"`` (default, the paper's section 6: "prevailing wind is assumed by the
        system to travel down range at a heading of zero degrees while the true wind heading
        varies") keeps the prior heading throughout, so a true wind 15 deg off blows across
        the final turn, about 1.5 m/s for 18 s, unmodelled. ``"estimated_wind"`` follows the
        direction of the navigation's wind estimate (low-passed, 20 s) once it has converged
        (before that, and below 1 m/s, the assumed heading) during energy management, and
        holds it from the exit on.
    air_data_after_tip : {"estimate", "freeze"}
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
        without a turn: facing the wind it sets its drift, the ground speed
        ``-W - Vh cos(delta)``, with a heading offset ``delta`` of at most 90 deg so that the
        drift ends at the target when it reaches the ground, weaving to the side the final
        approach's cross-track law asks for.
    unreachable_target : {"paper", "min_miss"}
        What to do in energy management, homing or the backing approach when, by the
        converged wind estimate, the target has been out of reach for ``_REACH_CONFIRM_S``:
        the points the parafoil can still land on form a disc of radius ``Vh t_go`` about
        where the wind alone would carry it, ``p + W t_go`` (``t_go = h / Vv``), and the
        target lies outside it. ``"paper"`` (default) flies the
        pattern regardless. ``"min_miss"`` (beyond the paper) then flies the air heading
        towards ``D = target - p - W t_go``, which in a constant wind lands at the point of
        the disc closest to the target, ``|D| - Vh t_go`` short (the gap stays constant while
        it does so). "Out of reach" has a margin, ``max(_REACH_MARGIN_M,
        _REACH_WIND_ERROR_MPS t_go)``, so that an error in the wind estimate does not make
        it give up on a target it can reach. If the target comes within reach again by
        ``_REACH_MARGIN_M`` (a changing wind) the pattern resumes: energy management
        above its exit altitude, else homing (or the backing approach). The
        event is ``unreachable``; ``em_exit`` marks only the first exit.
    idvd : IdvdSettings
        Settings of the optimal-turn solver (N, psidot_max, k_psi).
    """

    away_distance_m: float = 450.0
    cycle_distance_m: float = 125.0
    turn_radius_m: float = 37.5
    approach_time_s: float = 7.5
    fa_efficiency: float = 0.95
    exit_lead_s: float = 3.0
    entry_lead_time_s: float = 6.0
    entry_lead_gain: float = 1.0
    n_updates: int = 2
    assumed_wind_heading_rad: float = 0.0
    fa_efficiency_reading: str = "airspeed"
    frame: str = "assumed"
    air_data_after_tip: str = "freeze"
    strong_wind_approach: str = "paper"
    unreachable_target: str = "paper"
    idvd: IdvdSettings = field(default_factory=IdvdSettings)

    def __post_init__(self) -> None:
        for name in (
            "away_distance_m",
            "cycle_distance_m",
            "turn_radius_m",
            "approach_time_s",
            "fa_efficiency",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: expected a finite number > 0, got {value!r}")
        for name in ("exit_lead_s", "entry_lead_time_s", "entry_lead_gain"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}: expected a finite number >= 0, got {value!r}")
        if not isinstance(self.n_updates, int) or self.n_updates < 0:
            raise ValueError(f"n_updates: expected an integer >= 0, got {self.n_updates!r}")
        if self.fa_efficiency_reading not in ("airspeed", "ground_distance"):
            raise ValueError(
                "fa_efficiency_reading: expected 'airspeed' or 'ground_distance', "
                f"got {self.fa_efficiency_reading!r}"
            )
        if self.air_data_after_tip not in ("estimate", "freeze"):
            raise ValueError(
                "air_data_after_tip: expected 'estimate' or 'freeze', "
                f"got {self.air_data_after_tip!r}"
            )
        if self.strong_wind_approach not in ("paper", "backing"):
            raise ValueError(
                "strong_wind_approach: expected 'paper' or 'backing', "
                f"got {self.strong_wind_approach!r}"
            )
        if self.unreachable_target not in ("paper", "min_miss"):
            raise ValueError(
                "unreachable_target: expected 'paper' or 'min_miss', "
                f"got {self.unreachable_target!r}"
            )
        if self.frame not in ("estimated_wind", "assumed"):
            raise ValueError(f"frame: expected 'estimated_wind' or 'assumed', got {self.frame!r}")
        if not math.isfinite(self.assumed_wind_heading_rad):
            raise ValueError("assumed_wind_heading_rad: expected a finite number")


# ---------------------------------------------------------------------------------------------
# The guidance state machine
# ---------------------------------------------------------------------------------------------

#: Phase names, in flight order.
PHASES = ("energy_management", "homing", "final_turn", "final_approach")

# Path following: the ground velocity across the line is driven to -e / tau.
_CROSS_TRACK_TIME_CONSTANT_S = 6.0
# Largest intercept angle of a line (the heading offset from the line's direction).
_MAX_INTERCEPT_RAD = math.radians(60.0)
# Final approach: a faster lateral law, with a smaller heading offset from into-the-wind.
_FA_CROSS_TRACK_TIME_CONSTANT_S = 3.0
_FA_MAX_OFFSET_RAD = math.radians(45.0)
# Guidance never plans with a tailwind along the assumed wind axis (W > 0 in the paper's
# sign) beyond this fraction of Vh, where eq. (7)-(9) lose meaning (Vh - W -> 0).
_MAX_TAILWIND_FRACTION = 0.5
# An energy-management end turn ends when the heading is this close to the next leg's.
_EM_TURN_DONE_RAD = math.radians(25.0)
# Below this estimated wind speed its direction is too uncertain to orient the terminal frame.
_MIN_WIND_FOR_FRAME_MPS = 1.0
# Time constant of the low-pass of the wind estimate that orients the frame in energy
# management [s].
_FRAME_TIME_CONSTANT_S = 20.0
# Backing approach (strong_wind_approach="backing"): only while facing the wind (within
# _BACKING_HEADING_RAD of psi = -pi); from energy management when holding would land within
# _BACKING_MARGIN_M of the target or beyond [m]; heading offset up to _BACKING_MAX_OFFSET_RAD;
# the weave changes side past _BACKING_SIDE_SWITCH_RAD.
_BACKING_HEADING_RAD = math.radians(45.0)
_BACKING_MARGIN_M = 10.0
_BACKING_MAX_OFFSET_RAD = math.radians(90.0)
_BACKING_SIDE_SWITCH_RAD = math.radians(10.0)
# unreachable_target="min_miss": the parafoil gives up on the target when it has stayed
# outside the reachable disc for _REACH_CONFIRM_S by more than _REACH_MARGIN_M and more than
# _REACH_WIND_ERROR_MPS x t_go (what an error of that size in the wind estimate moves the
# disc by: a freshly converged or gust-disturbed estimate must not make it give up on a
# target it can reach; 0.15 m/s was chosen among 0, 0.1, 0.15 and 0.3 on 1,000 adaptive
# drops of root seed 1, calm and gusty, not on the CI seed). It resumes the pattern once the
# target is _REACH_MARGIN_M inside.
# Between the disc's edge and that, it burns off the excess reach, turning off the direct
# heading by up to 90 deg over _REACH_BURN_SCALE_M of it.
_REACH_CONFIRM_S = 5.0
_REACH_MARGIN_M = 30.0
_REACH_WIND_ERROR_MPS = 0.15
_REACH_BURN_SCALE_M = 10.0
# The final turn plans for at least this much final approach, even when homing arrives late
# (eq. 8 then predicts less, or a negative time, and eq. 7 has moved the TIP upwind).
_MIN_APPROACH_TIME_S = 2.0
# A heading change larger than this is flown as a turn at Vh / R (a ramped reference) in a
# chosen direction, rather than left to the MPC's shortest-way wrap.
_RAMP_TURN_ABOVE_RAD = math.radians(90.0)
# Within this of a reversal the shorter way is ambiguous and the homing line's side decides.
_AMBIGUOUS_TURN_RAD = math.radians(20.0)


@dataclass(frozen=True)
class TargetFrameState:
    """The estimate expressed in the target frame (x along the assumed wind, y right).

    ``W`` follows the paper's sign: the air moves towards +x at ``-W`` (W < 0 downwind).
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


@dataclass(frozen=True)
class GuidanceEvent:
    """A phase transition decided by the flight software."""

    name: str
    time_s: float


class Guidance:
    """Energy management, homing, optimal final turn and final approach (section 2-4).

    Every control period :meth:`update` takes the navigation estimate and returns the heading
    references the MPC tracks over its horizon (NED headings [rad], continuous).

    Path following (energy management and homing, left open by the paper) is a cross-track
    velocity law: to follow a line of direction ``chi`` with signed cross-track error ``e``,
    the heading is ``chi + delta`` with ``Vh sin(delta) + W_perp = -e / tau``, ``|delta|``
    limited to 60 deg. It uses the estimated wind, so it crabs correctly and still points
    upwind when the wind exceeds the airspeed (the parafoil then holds into the wind and
    drifts back slowly, which the away distance allows for).

    Energy management: the box lies upwind of the target between ``x = -away`` and
    ``x = -(away + cycle)``, its legs ``2R`` apart on ``y = +R`` (flown upwind) and
    ``y = -R`` (flown downwind), joined by right (clockwise) turns at ``Vh / R``. A downwind
    leg ends at ``x >= -away`` less the downwind drift of the coming end turn,
    ``-W pi R / Vh`` (without it, a 8 m/s wind carries the parafoil 140 m past the box during
    that turn, and it can no longer lose its height before drifting past the TIP), or as
    soon as holding into the wind from there would already drift past ``x = -away`` before
    the exit altitude (winds above the airspeed); an upwind leg ends at
    ``x <= -(away + cycle)``, unless holding on would itself drift past ``x = -away``: in a
    wind above the airspeed holding into the wind is the slowest the parafoil can drift, and
    a turn downwind would cost it ``-W pi R / Vh`` of its position. The phase ends
    when the altitude falls to ``-zstart`` of eq. (9) for the current estimates, with
    ``L = -x``; a release below it goes straight to homing (event ``em_skipped``).

    Homing follows the line ``y = +2R`` downwind and initiates the final turn when
    ``x >= Dswitch`` of eq. (7) for the current estimates (a late arrival moves Dswitch
    upwind by itself, eq. 5). A heading change of more than 90 deg is flown as a turn at
    ``Vh / R``: the shorter way, except that a turn begun in energy management carries on
    clockwise unless that is more than 200 deg, and near a reversal (within 20 deg) towards
    the side of the homing line.
    The target frame puts the TIP at ``y = +2R`` so that the left final turn (psi from 0 to
    -pi, eq. 3) ends on ``y = 0``, as in Fig. 7 and 8.

    Final turn: the IDVD turn (eq. 10-32) from the estimated state to the FA point of eq. (34)
    (see ``GuidanceParams.fa_efficiency_reading``), with the approach time eq. (8) predicted
    last, ``Tapp_final``, which equals ``Tapp_des`` when homing ends on schedule and keeps the
    FA point consistent with the time left, in the required time ``-z/Vv - Tapp_final``
    (eq. 10); re-solved ``n_updates`` times at equal intervals between ``t0`` and
    ``texit = t0 + tf - (t1 - texit)``; the command led by ``Kturn Vh / R`` for the first
    ``tpre`` seconds (eq. 33). At ``texit`` the final approach begins.

    Final approach: into the wind along ``y = 0`` towards the target, with the cross-track law
    of a 3 s time constant and at most 45 deg of heading offset; it works flying backwards.

    Parameters
    ----------
    params : GuidanceParams
    target_north_m, target_east_m : float
        Target, NED [m].
    horizon_steps : int
        Number of future references the MPC needs (its Hp).
    control_period_s : float
        Sample time of guidance and control [s].
    start : {"release", "tip"}
        ``"tip"`` begins with the final turn at the first update (Fig. 7 and 8 runs).
    """

    def __init__(
        self,
        params: GuidanceParams,
        *,
        target_north_m: float,
        target_east_m: float,
        horizon_steps: int,
        control_period_s: float,
        start: str = "release",
    ) -> None:
        if start not in ("release", "tip"):
            raise ValueError(f"start: expected 'release' or 'tip', got {start!r}")
        self.params = params
        self._tn = target_north_m
        self._te = target_east_m
        self._chi = params.assumed_wind_heading_rad
        self._wind_lp: list[float] | None = None
        self._hp = horizon_steps
        self._dt = control_period_s
        self._offsets = np.arange(1, horizon_steps + 1) * control_period_s
        self.phase = "final_turn" if start == "tip" else "energy_management"
        self._first = True
        self.events: list[GuidanceEvent] = []
        self._em_leg = ""
        self._tapp_final = params.approach_time_s
        self._turn: FinalTurn | None = None
        self._turn_solve_t = 0.0
        self._t0 = 0.0
        self._texit = 0.0
        self._update_times: list[float] = []
        self.solves: list[tuple[float, FinalTurn]] = []
        self.last_dswitch_m = math.nan
        self._backing = False
        self._backing_side = 1
        self._min_miss = False
        self._unreachable_since: float | None = None

    # -- frames -------------------------------------------------------------------------

    @property
    def frame_heading_rad(self) -> float:
        """Heading of the target frame guidance works in now (x along it) [rad]."""
        return self._chi

    @property
    def target_north_m(self) -> float:
        """Target north coordinate [m]."""
        return self._tn

    @property
    def target_east_m(self) -> float:
        """Target east coordinate [m]."""
        return self._te

    def target_state(self, est: Estimate, chi_rad: float | None = None) -> TargetFrameState:
        """Express a navigation estimate in a target frame of heading ``chi_rad``
        (default: the frame guidance currently works in)."""
        chi = self._chi if chi_rad is None else chi_rad
        dn = float(est.position_ned_m[0]) - self._tn
        de = float(est.position_ned_m[1]) - self._te
        c, s = math.cos(chi), math.sin(chi)
        wn, we = float(est.wind_ned_mps[0]), float(est.wind_ned_mps[1])
        phi, theta = float(est.euler_rad[0]), float(est.euler_rad[1])
        q, r = float(est.rate_body_radps[1]), float(est.rate_body_radps[2])
        return TargetFrameState(
            time_s=est.time_s,
            x_m=c * dn + s * de,
            y_m=-s * dn + c * de,
            z_m=float(est.position_ned_m[2]),
            psi_rad=float(wrap_angle(float(est.euler_rad[2]) - chi)),
            psidot_radps=(q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta),
            W_mps=-(c * wn + s * we),
            W_cross_mps=-s * wn + c * we,
            Vh_mps=est.airspeed_h_mps,
            Vv_mps=est.sink_rate_mps,
        )

    def _W_for_planning(self, s: TargetFrameState) -> float:
        return min(s.W_mps, _MAX_TAILWIND_FRACTION * s.Vh_mps)

    def _event(self, name: str, t: float) -> None:
        self.events.append(GuidanceEvent(name, t))

    # -- the update ---------------------------------------------------------------------

    def update(self, est: Estimate) -> FloatArray:
        """Advance the state machine and return the MPC's heading references.

        Returns
        -------
        ndarray, shape (horizon_steps,)
            NED headings [rad] for the samples k+1 ... k+Hp, continuous (unwrapped).
        """
        if self.phase == "energy_management":
            self._chi = self._terminal_frame_heading(est)
        s = self.target_state(est)
        if self._first:
            self._first = False
            if self.phase == "final_turn":
                self._tapp_final = max(self._approach_time(s), _MIN_APPROACH_TIME_S)
                self._start_turn(s)
            else:
                self._em_leg = self._first_em_leg(s)
                if self._below_zstart(s):
                    self._event("em_skipped", s.time_s)
                    self.phase = "homing"
        if self.phase == "energy_management" and self._below_zstart(s):
            self._leave_energy_management(s.time_s)
        if est.wind_converged and (self.phase in ("energy_management", "homing") or self._backing):
            self._check_reach(s)
        if self.phase == "energy_management" and self._backing_due(s, past_tip=False):
            self._leave_energy_management(s.time_s)
            self._start_backing(s)
        if self.phase == "homing" and self._min_miss:
            return self._min_miss_refs(s)
        if self.phase == "homing":
            self._tapp_final = max(self._approach_time(s), _MIN_APPROACH_TIME_S)
            W = self._W_for_planning(s)
            self.last_dswitch_m = analytic.dswitch_m(
                s.Vh_mps, s.Vv_mps, W, self.params.turn_radius_m, -s.x_m, s.z_m
            )
            if s.x_m >= self.last_dswitch_m:
                if self._backing_due(s, past_tip=True):
                    self._start_backing(s)
                else:
                    self._start_turn(s)  # the terminal frame is held from here on
        if self.phase == "final_turn" and s.time_s >= self._texit:
            self._event("fa_start", s.time_s)
            self.phase = "final_approach"
        if self.phase == "final_turn" and self._update_times and s.time_s >= self._update_times[0]:
            self._update_times.pop(0)
            self._solve(s)

        if self.phase == "energy_management":
            return self._energy_management(s)
        if self.phase == "homing":
            return self._homing(s)
        if self.phase == "final_turn":
            return self._final_turn_refs(s)
        if self._backing and self._min_miss:
            return self._min_miss_refs(s)
        if self._backing:
            return self._to_ned(self._backing_approach(s))
        return self._to_ned(self._final_approach(s))

    def _reach_gap_m(self, s: TargetFrameState) -> tuple[float, float, float]:
        """(|D| - Vh t_go, heading of D in the target frame, t_go): how far outside the
        reachable disc the target is (negative: inside), the air heading that closes on it
        and the time to the ground."""
        t_go = max(-s.z_m / max(s.Vv_mps, 0.1), 0.0)
        dx = -s.x_m + s.W_mps * t_go  # the wind along +x is -W
        dy = -s.y_m - s.W_cross_mps * t_go
        return math.hypot(dx, dy) - s.Vh_mps * t_go, math.atan2(dy, dx), t_go

    def _check_reach(self, s: TargetFrameState) -> None:
        """Enter or leave the min-miss flight of ``unreachable_target="min_miss"``."""
        if self.params.unreachable_target != "min_miss":
            return
        gap, _, t_go = self._reach_gap_m(s)
        if not self._min_miss:
            if gap <= max(_REACH_MARGIN_M, _REACH_WIND_ERROR_MPS * t_go):
                self._unreachable_since = None
                return
            if self._unreachable_since is None:
                self._unreachable_since = s.time_s
            if s.time_s - self._unreachable_since < _REACH_CONFIRM_S - 1e-9:
                return
            self._min_miss = True
            self._event("unreachable", s.time_s)
            if self.phase == "energy_management":
                self._leave_energy_management(s.time_s)
            self._em_leg = ""  # no end turn to carry on out of
        elif gap < -_REACH_MARGIN_M:
            # Within reach again (the wind has weakened): resume the pattern. Above the exit
            # altitude that is energy management, wherever the parafoil is (homing from up
            # there would start the final turn at once, high, with nothing to lose the
            # height on); below it, homing (or the backing approach it was flying).
            self._min_miss = False
            self._unreachable_since = None
            if not self._backing and not self._below_zstart(s):
                self.phase = "energy_management"
                self._em_leg = self._first_em_leg(s)

    def _first_em_leg(self, s: TargetFrameState) -> str:
        """The leg energy management starts on from here: downwind to the box from beyond
        its far side, else upwind."""
        return "downwind" if s.x_m < -self.params.away_distance_m else "upwind"

    def _leave_energy_management(self, t: float) -> None:
        """To homing; the ``em_exit`` event marks the first time only."""
        if not any(e.name == "em_exit" for e in self.events):
            self._event("em_exit", t)
        self.phase = "homing"

    def _min_miss_refs(self, s: TargetFrameState) -> FloatArray:
        gap, psi_d, _ = self._reach_gap_m(s)
        if gap < 0.0:
            # Inside the disc by less than the resume margin: flying straight at D would
            # overshoot by -gap. Turning off D by delta shrinks the reach faster than D,
            # by Vh (1 - cos delta); delta goes to 0 as the gap closes.
            side = 1.0 if float(wrap_angle(s.psi_rad - psi_d)) >= 0.0 else -1.0
            psi_d += side * 0.5 * math.pi * min(1.0, -gap / _REACH_BURN_SCALE_M)
        change = float(wrap_angle(psi_d - s.psi_rad))
        if abs(change) > _RAMP_TURN_ABOVE_RAD:
            return self._turn_refs(s, psi_d, 1 if change > 0.0 else -1)
        return self._to_ned(s.psi_rad + change)

    def _backing_due(self, s: TargetFrameState, *, past_tip: bool) -> bool:
        """The strong-wind backing approach is due (``strong_wind_approach="backing"``):
        the wind exceeds the airspeed, the parafoil faces it, and either its TIP is already
        at or behind it (``past_tip``) or holding straight into the wind to the ground would
        carry it to within ``_BACKING_MARGIN_M`` of the target or beyond."""
        if self.params.strong_wind_approach != "backing":
            return False
        back_mps = -s.W_mps - s.Vh_mps  # drift towards +x while facing the wind
        if back_mps <= 0.0 or abs(s.psi_rad) < math.pi - _BACKING_HEADING_RAD:
            return False
        if past_tip:
            return True
        return s.x_m + back_mps * (-s.z_m / s.Vv_mps) >= -_BACKING_MARGIN_M

    def _start_backing(self, s: TargetFrameState) -> None:
        self._event("fa_start", s.time_s)
        self.phase = "final_approach"
        self._backing = True

    def _backing_approach(self, s: TargetFrameState) -> float:
        """Heading (target frame) of the strong-wind backing approach."""
        t_left = max(-s.z_m / s.Vv_mps, self._dt)
        need_mps = -s.x_m / t_left  # the drift towards +x that ends at the target
        cos_along = (-s.W_mps - need_mps) / max(s.Vh_mps, 0.1)
        along = math.acos(max(math.cos(_BACKING_MAX_OFFSET_RAD), min(1.0, cos_along)))
        # The final approach's cross-track law gives the lateral offset it wants; the drift
        # needs |delta| >= along on one side or the other. The side changes only when the
        # lateral law asks for the other one by more than _BACKING_SIDE_SWITCH_RAD, so the
        # parafoil weaves gently instead of flipping its heading every sample.
        d_lat = self._fa_offset_rad(s)
        if d_lat * self._backing_side < -_BACKING_SIDE_SWITCH_RAD:
            self._backing_side = -self._backing_side
        if d_lat * self._backing_side >= 0.0:
            delta = self._backing_side * max(along, abs(d_lat))
        else:
            delta = self._backing_side * along
        return s.psi_rad + float(wrap_angle(-math.pi + delta - s.psi_rad))

    def _terminal_frame_heading(self, est: Estimate) -> float:
        """Heading of the guidance frame: the direction of the low-passed wind estimate once
        the estimate has converged, else the assumed one (see ``GuidanceParams.frame``).

        The low-pass matters: the box lies ~500 m from the target, so a frame rotation of
        1 deg moves its legs by ~9 m, and the sample-to-sample noise of the estimated
        direction would otherwise reach the heading command through the cross-track law.
        """
        if self.params.frame == "assumed" or not est.wind_converged:
            return self._chi
        wn, we = float(est.wind_ned_mps[0]), float(est.wind_ned_mps[1])
        if self._wind_lp is None:
            self._wind_lp = [wn, we]
        else:
            a = min(1.0, self._dt / _FRAME_TIME_CONSTANT_S)
            self._wind_lp[0] += a * (wn - self._wind_lp[0])
            self._wind_lp[1] += a * (we - self._wind_lp[1])
        if math.hypot(*self._wind_lp) < _MIN_WIND_FOR_FRAME_MPS:
            return self._chi
        return math.atan2(self._wind_lp[1], self._wind_lp[0])

    # -- phase laws ---------------------------------------------------------------------

    def _approach_time(self, s: TargetFrameState) -> float:
        return analytic.approach_time_s(
            s.Vh_mps, s.Vv_mps, self._W_for_planning(s), self.params.turn_radius_m, -s.x_m, s.z_m
        )

    def _below_zstart(self, s: TargetFrameState) -> bool:
        """Eq. (9) exit test, anticipating the turn onto the homing heading.

        Eq. (9) assumes the parafoil flies downwind from where it leaves energy management.
        Heading elsewhere, it first turns (at Vh / R) for ``T = |dpsi| R / Vh``, sinking
        ``Vv T`` and drifting ``-W T`` downwind, so the test is applied to that predicted
        state: exit when ``z + Vv T >= zstart(L + W T)``.
        """
        rate = max(s.Vh_mps, 1.0) / self.params.turn_radius_m
        t_turn = abs(float(wrap_angle(0.0 - s.psi_rad))) / rate
        W = self._W_for_planning(s)
        zs = analytic.zstart_m(
            s.Vh_mps,
            s.Vv_mps,
            W,
            self.params.turn_radius_m,
            -s.x_m + W * t_turn,
            self.params.approach_time_s,
        )
        return s.z_m + s.Vv_mps * t_turn >= zs

    def _to_ned(self, psi_target_rad: float) -> FloatArray:
        return np.full(self._hp, psi_target_rad + self._chi)

    def _line_heading(self, s: TargetFrameState, direction_rad: float, offset_m: float) -> float:
        """Heading (target frame) that follows the line through y = offset along x in
        ``direction_rad`` (0 downwind or pi upwind)."""
        c, sn = math.cos(direction_rad), math.sin(direction_rad)
        # cross-track error, positive to the right of the direction of travel
        e = -s.x_m * sn + (s.y_m - offset_m) * c
        w_par_x, w_par_y = -s.W_mps, s.W_cross_mps
        w_perp = -w_par_x * sn + w_par_y * c
        sin_delta = (-e / _CROSS_TRACK_TIME_CONSTANT_S - w_perp) / max(s.Vh_mps, 0.1)
        lim = math.sin(_MAX_INTERCEPT_RAD)
        return direction_rad + math.asin(max(-lim, min(lim, sin_delta)))

    def _follow_line(self, s: TargetFrameState, direction_rad: float, offset_m: float) -> float:
        psi = self._line_heading(s, direction_rad, offset_m)
        return s.psi_rad + float(wrap_angle(psi - s.psi_rad))

    def _turn_refs(self, s: TargetFrameState, heading_rad: float, direction: int) -> FloatArray:
        """References turning at Vh / R in ``direction`` (+1 right, -1 left) from the current
        heading, never past ``heading_rad`` (target frame), as NED headings."""
        rate = max(s.Vh_mps, 1.0) / self.params.turn_radius_m
        remaining = (direction * (heading_rad - s.psi_rad)) % (2.0 * math.pi)
        ramp = np.minimum(rate * self._offsets, remaining)
        return s.psi_rad + direction * ramp + self._chi

    def _energy_management(self, s: TargetFrameState) -> FloatArray:
        p = self.params
        R = p.turn_radius_m
        x_up = -(p.away_distance_m + p.cycle_distance_m)
        # The end turn onto the upwind leg drifts -W pi R / Vh downwind: begin it that much
        # early, so the upwind leg starts at the box whatever the wind.
        W = self._W_for_planning(s)
        Vh = max(s.Vh_mps, 1.0)
        drift = max(-W * math.pi * R / Vh, 0.0)
        x_down = -p.away_distance_m - drift
        if self._em_leg == "downwind" and (
            s.x_m >= x_down or self._hold_reaches_box(s, turn_first=True)
        ):
            self._em_leg = "turn_to_upwind"
        elif (
            self._em_leg == "upwind"
            and s.x_m <= x_up
            and not self._hold_reaches_box(s, turn_first=False)
        ):
            self._em_leg = "turn_to_downwind"
        if self._em_leg.startswith("turn_to_"):
            heading = math.pi if self._em_leg == "turn_to_upwind" else 0.0
            if abs(float(wrap_angle(heading - s.psi_rad))) < _EM_TURN_DONE_RAD:
                self._em_leg = self._em_leg.removeprefix("turn_to_")
            else:  # clockwise end turns
                return self._turn_refs(s, heading, +1)
        if self._em_leg == "upwind":
            return self._to_ned(self._follow_line(s, math.pi, R))
        return self._to_ned(self._follow_line(s, 0.0, -R))

    def _hold_reaches_box(self, s: TargetFrameState, *, turn_first: bool) -> bool:
        """True when holding into the wind from here (after an end turn if ``turn_first``)
        would drift past the box's downwind side before energy management ends: in a wind
        near or above the airspeed, flying downwind only wastes the upwind position the away
        distance bought, so the parafoil holds instead."""
        W = self._W_for_planning(s)
        Vh = max(s.Vh_mps, 1.0)
        back_mps = -W - Vh  # ground speed towards +x while heading upwind
        if back_mps <= 0.0:
            return False
        t_turn = math.pi * self.params.turn_radius_m / Vh if turn_first else 0.0
        zs = analytic.zstart_m(
            Vh, s.Vv_mps, W, self.params.turn_radius_m, -s.x_m, self.params.approach_time_s
        )
        t_hold = max((zs - s.z_m) / s.Vv_mps - t_turn, 0.0)
        x_after = s.x_m - W * t_turn + back_mps * t_hold
        return x_after >= -self.params.away_distance_m

    def _homing(self, s: TargetFrameState) -> FloatArray:
        y_line = 2.0 * self.params.turn_radius_m
        psi_d = self._follow_line(s, 0.0, y_line)
        change = psi_d - s.psi_rad  # the shorter way, |change| <= pi
        if abs(change) > _RAMP_TURN_ABOVE_RAD:
            clockwise = (psi_d - s.psi_rad) % (2.0 * math.pi)
            if self._em_leg.startswith("turn_to_") and clockwise <= math.pi + _AMBIGUOUS_TURN_RAD:
                # energy management ended in a (clockwise) end turn: carry on unless that is
                # clearly the long way round
                direction = +1
            elif abs(change) > math.pi - _AMBIGUOUS_TURN_RAD:
                # about to reverse: turn towards the side of the homing line
                side = (y_line - s.y_m) * math.cos(s.psi_rad)
                direction = -1 if side < 0.0 else +1
            else:
                direction = 1 if change > 0.0 else -1
            return self._turn_refs(s, psi_d, direction)
        return self._to_ned(psi_d)

    def _start_turn(self, s: TargetFrameState) -> None:
        p = self.params
        self._event("tip", s.time_s)
        self.phase = "final_turn"
        self._t0 = s.time_s
        tf = self._solve(s)
        t_exit = max(tf - p.exit_lead_s, 0.0)
        self._texit = self._t0 + t_exit
        self._update_times = [
            self._t0 + k * t_exit / (p.n_updates + 1) for k in range(1, p.n_updates + 1)
        ]

    def _solve(self, s: TargetFrameState) -> float:
        p = self.params
        W = self._W_for_planning(s)
        required = idvd.remaining_turn_time_s(s.z_m, s.Vv_mps, self._tapp_final)
        required = max(required, 2.0 * self._dt)
        eta = p.fa_efficiency
        if p.fa_efficiency_reading == "airspeed":  # eq. (34), see GuidanceParams
            xf = (eta * s.Vh_mps + W) * self._tapp_final
        else:
            xf = idvd.fa_point_x_m(s.Vh_mps, W, self._tapp_final, eta)
        turn = idvd.solve_final_turn(
            x0_m=s.x_m,
            y0_m=s.y_m,
            psi0_rad=s.psi_rad,
            psidot0_radps=s.psidot_radps,
            W_mps=W,
            Vh_mps=s.Vh_mps,
            xf_m=xf,
            required_time_s=required,
            settings=p.idvd,
        )
        self._turn = turn
        self._turn_solve_t = s.time_s
        self.solves.append((s.time_s, turn))
        return required

    def _final_turn_refs(self, s: TargetFrameState) -> FloatArray:
        assert self._turn is not None
        p = self.params
        times = s.time_s + self._offsets
        psi = np.asarray(self._turn.heading_command_rad(times - self._turn_solve_t), dtype=float)
        lead = idvd.turn_entry_lead_rad(s.Vh_mps, p.turn_radius_m, p.entry_lead_gain)
        psi = psi - np.where(times - self._t0 < p.entry_lead_time_s, lead, 0.0)  # eq. (33)
        # keep the reference continuous with the current heading
        psi = psi + 2.0 * math.pi * round((s.psi_rad - psi[0]) / (2.0 * math.pi))
        return psi + self._chi

    def _fa_offset_rad(self, s: TargetFrameState) -> float:
        """Offset delta of the final approach's heading psi = -pi + delta: the cross-track law
        ``y_dot = -Vh sin(delta) + W_cross = -y / tau``, with |delta| <= 45 deg."""
        sin_delta = (s.y_m / _FA_CROSS_TRACK_TIME_CONSTANT_S + s.W_cross_mps) / max(s.Vh_mps, 0.1)
        lim = math.sin(_FA_MAX_OFFSET_RAD)
        return math.asin(max(-lim, min(lim, sin_delta)))

    def _final_approach(self, s: TargetFrameState) -> float:
        psi = -math.pi + self._fa_offset_rad(s)
        return s.psi_rad + float(wrap_angle(psi - s.psi_rad))
