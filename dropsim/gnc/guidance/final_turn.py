"""The optimal final turn (IDVD, eq. 10-33), planned at the TIP and updated in flight.

The turn runs from the estimated state to the FA point of eq. (34) (see
``GuidanceParams.fa_efficiency_reading``), with the approach time eq. (8) predicted last,
``Tapp_final``, which equals ``Tapp_des`` when homing ends on schedule and keeps the FA point
consistent with the time left, in the required time ``-z/Vv - Tapp_final`` (eq. 10); it is
re-solved ``n_updates`` times at equal intervals between ``t0`` and
``texit = t0 + tf - (t1 - texit)``; the command is led by ``Kturn Vh / R`` for the first
``tpre`` seconds (eq. 33). At ``texit`` the final approach begins.

Memory: :class:`TurnMemory` (the current plan and its schedule).

References
----------
Slegers & Yakimenko (2011), section 3-4, eq. (10)-(34).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dropsim.gnc import idvd
from dropsim.gnc.guidance.base import FloatArray, TargetFrameState
from dropsim.gnc.guidance.common import planning_wind_mps
from dropsim.gnc.guidance.drift import ForecastDrift
from dropsim.gnc.guidance.params import GuidanceParams
from dropsim.gnc.idvd import FinalTurn


@dataclass(frozen=True, kw_only=True)
class TurnMemory:
    """The final turn being flown.

    Attributes
    ----------
    turn : FinalTurn
        The current plan (target frame).
    solve_time_s : float
        When it was solved [s].
    t0_s, texit_s : float
        Time of the TIP and of the hand-over to the final approach [s].
    update_times_s : tuple of float
        Times of the updates still to come [s].
    tapp_final_s : float
        Tapp_final, the approach time planned for [s].
    """

    turn: FinalTurn
    solve_time_s: float
    t0_s: float
    texit_s: float
    update_times_s: tuple[float, ...]
    tapp_final_s: float


def solve(
    s: TargetFrameState,
    p: GuidanceParams,
    tapp_final_s: float,
    dt_s: float,
    drift: ForecastDrift | None = None,
) -> tuple[FinalTurn, float]:
    """Solve the IDVD turn from ``s``: (the plan, the time it was required to take [s]).

    With a ``drift`` (the ``forecast`` drift model) the turn is planned in the mean W of
    its altitude band, ``[Vv Tapp_final, -z]``, and the FA point of eq. (34) with the mean W
    of the approach's, ``[0, Vv Tapp_final]``; otherwise both are the estimate's W.
    """
    if drift is None:
        W = W_app = planning_wind_mps(s)
    else:
        h_fa = s.Vv_mps * tapp_final_s
        W = drift.band_wind_mps(h_fa, -s.z_m)
        W_app = drift.band_wind_mps(0.0, h_fa)
    required = idvd.remaining_turn_time_s(s.z_m, s.Vv_mps, tapp_final_s)
    required = max(required, 2.0 * dt_s)
    eta = p.fa_efficiency
    if p.fa_efficiency_reading == "airspeed":  # eq. (34), see GuidanceParams
        xf = (eta * s.Vh_mps + W_app) * tapp_final_s
    else:
        xf = idvd.fa_point_x_m(s.Vh_mps, W_app, tapp_final_s, eta)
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
    return turn, required


def start(
    s: TargetFrameState,
    p: GuidanceParams,
    tapp_final_s: float,
    dt_s: float,
    drift: ForecastDrift | None = None,
) -> TurnMemory:
    """Plan the turn at the TIP and schedule its updates."""
    return schedule(s, p, tapp_final_s, solve(s, p, tapp_final_s, dt_s, drift))


def schedule(
    s: TargetFrameState, p: GuidanceParams, tapp_final_s: float, solved: tuple[FinalTurn, float]
) -> TurnMemory:
    """The memory of a turn solved at the TIP (:func:`solve`'s result), its updates
    scheduled."""
    turn, tf = solved
    t_exit = max(tf - p.exit_lead_s, 0.0)
    return TurnMemory(
        turn=turn,
        solve_time_s=s.time_s,
        t0_s=s.time_s,
        texit_s=s.time_s + t_exit,
        update_times_s=tuple(
            s.time_s + k * t_exit / (p.n_updates + 1) for k in range(1, p.n_updates + 1)
        ),
        tapp_final_s=tapp_final_s,
    )


def exit_due(s: TargetFrameState, mem: TurnMemory) -> bool:
    """Time to hand over to the final approach (``t >= texit``)."""
    return s.time_s >= mem.texit_s


def update_due(s: TargetFrameState, mem: TurnMemory) -> bool:
    """An update of the plan is due."""
    return bool(mem.update_times_s) and s.time_s >= mem.update_times_s[0]


def update(
    s: TargetFrameState,
    p: GuidanceParams,
    mem: TurnMemory,
    dt_s: float,
    drift: ForecastDrift | None = None,
) -> TurnMemory:
    """Re-solve the turn from ``s`` (one of the ``n_updates``)."""
    turn, _ = solve(s, p, mem.tapp_final_s, dt_s, drift)
    return TurnMemory(
        turn=turn,
        solve_time_s=s.time_s,
        t0_s=mem.t0_s,
        texit_s=mem.texit_s,
        update_times_s=mem.update_times_s[1:],
        tapp_final_s=mem.tapp_final_s,
    )


def final_turn(
    s: TargetFrameState, p: GuidanceParams, mem: TurnMemory, offsets_s: FloatArray
) -> FloatArray:
    """Headings over the horizon along the planned turn, target frame [rad] (eq. 33 lead
    for the first ``tpre`` seconds), continuous with the current heading."""
    times = s.time_s + offsets_s
    psi = np.asarray(mem.turn.heading_command_rad(times - mem.solve_time_s), dtype=float)
    lead = idvd.turn_entry_lead_rad(s.Vh_mps, p.turn_radius_m, p.entry_lead_gain)
    psi = psi - np.where(times - mem.t0_s < p.entry_lead_time_s, lead, 0.0)  # eq. (33)
    # keep the reference continuous with the current heading
    refs: FloatArray = psi + 2.0 * math.pi * round((s.psi_rad - psi[0]) / (2.0 * math.pi))
    return refs
