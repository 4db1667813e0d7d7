"""Compiled twin of the optimal final turn, :mod:`dropsim.gnc.guidance.final_turn`.

``solve``'s core (once its W and W_app are known), ``start``/``schedule``, ``update_due``,
``update``, ``exit_due`` and ``final_turn``'s horizon headings, operation for operation, with
the IDVD solved by :func:`dropsim.gnc.idvd_twin.solve_final_turn_twin`. The caller (the
pattern's twin) computes W and W_app as ``final_turn.solve`` does: both
``planning_wind_mps(s)`` without a drift; with the forecast drift
``band_wind_mps(h_fa, -z)`` and ``band_wind_mps(0, h_fa)``, ``h_fa = Vv tapp_final``.

Arrays:

* ``tp``, the turn's parameters, from :func:`pack_turn_params` (layout ``T_*``, then the
  packed :class:`~dropsim.gnc.idvd.IdvdSettings` of :mod:`dropsim.gnc.idvd_twin` from
  ``T_IDVD`` on);
* ``tm``, the turn's memory (``TurnMemory``), float64[:func:`turn_mem_size`] (layout ``M_*``:
  the solve time, t0, texit, Tapp_final, the index of the next update, the number of
  updates, the update times, then the plan of :mod:`dropsim.gnc.idvd_twin` from
  :func:`turn_plan_start` on);
* ``s``, the target-frame state, float64[N_S] (:mod:`.layout`).

A function returning an int returns 0, or 1 where the Python raises (the drop is then flown
in Python); ``tm`` is then undefined.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from dropsim.gnc.guidance.params import GuidanceParams
from dropsim.gnc.guidance.twins.layout import (
    S_PSI,
    S_PSIDOT,
    S_TIME,
    S_VH,
    S_VV,
    S_X,
    S_Y,
    S_Z,
    TwinUnsupported,
)
from dropsim.gnc.idvd_twin import (
    I_N_NODES,
    FloatArray,
    heading_command_twin,
    pack_idvd_settings,
    plan_nodes,
    plan_size,
    solve_final_turn_twin,
)

_TWO_PI = 2.0 * math.pi

# -- the turn's parameters, float64[T_IDVD + idvd_settings_size(N)] ----------------------------
T_EXIT_LEAD = 0  #: exit_lead_s
T_ENTRY_LEAD_TIME = 1  #: entry_lead_time_s (tpre)
T_ENTRY_LEAD_GAIN = 2  #: entry_lead_gain (Kturn)
T_TURN_RADIUS = 3  #: turn_radius_m
T_FA_EFFICIENCY = 4  #: fa_efficiency
T_FA_AIRSPEED = 5  #: fa_efficiency_reading: 1.0 "airspeed", 0.0 "ground_distance"
T_N_UPDATES = 6  #: n_updates (an integer as a float)
T_IDVD = 7  #: the packed IdvdSettings (dropsim.gnc.idvd_twin) from here on

# -- the turn's memory, float64[turn_mem_size(tp)] ---------------------------------------------
M_SOLVE_TIME = 0  #: solve_time_s
M_T0 = 1  #: t0_s
M_TEXIT = 2  #: texit_s
M_TAPP_FINAL = 3  #: tapp_final_s
M_NEXT_UPDATE = 4  #: index of the next update in the schedule (update_times_s is the rest)
M_N_UPDATES = 5  #: n_updates, the schedule's length
M_UPDATE_TIMES = 6  #: the n_updates update times [s], then the plan

#: Most updates a twin schedules (the Python has no bound; a schedule this long is a typo).
MAX_TWIN_UPDATES = 1_000_000


def pack_turn_params(p: GuidanceParams) -> FloatArray:
    """The final turn's parameters of ``p`` (with its IDVD settings), float64[:].

    Raises
    ------
    TwinUnsupported
        ``n_updates`` above :data:`MAX_TWIN_UPDATES`.
    """
    if p.n_updates > MAX_TWIN_UPDATES:
        raise TwinUnsupported(
            f"n_updates = {p.n_updates}: the compiled final turn schedules at most "
            f"{MAX_TWIN_UPDATES} updates"
        )
    head = np.empty(T_IDVD)
    head[T_EXIT_LEAD] = p.exit_lead_s
    head[T_ENTRY_LEAD_TIME] = p.entry_lead_time_s
    head[T_ENTRY_LEAD_GAIN] = p.entry_lead_gain
    head[T_TURN_RADIUS] = p.turn_radius_m
    head[T_FA_EFFICIENCY] = p.fa_efficiency
    head[T_FA_AIRSPEED] = 1.0 if p.fa_efficiency_reading == "airspeed" else 0.0
    head[T_N_UPDATES] = float(p.n_updates)
    return np.concatenate([head, pack_idvd_settings(p.idvd)])


@numba.njit(cache=True, fastmath=False)
def _n_nodes(tp: FloatArray) -> int:  # pragma: no cover - compiled
    return int(tp[T_IDVD + I_N_NODES])


@numba.njit(cache=True, fastmath=False)
def turn_plan_start(tp: FloatArray) -> int:  # pragma: no cover - compiled
    """Index in ``tm`` where the plan begins [-]."""
    return M_UPDATE_TIMES + int(tp[T_N_UPDATES])


@numba.njit(cache=True, fastmath=False)
def turn_mem_size(tp: FloatArray) -> int:  # pragma: no cover - compiled
    """Length of the turn's memory ``tm`` for the parameters ``tp`` [-]."""
    return turn_plan_start(tp) + plan_size(_n_nodes(tp))


@numba.njit(cache=True, fastmath=False)
def turn_plan(tp: FloatArray, tm: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """The current plan (a view of ``tm``, layout ``P_*`` of :mod:`dropsim.gnc.idvd_twin`)."""
    return tm[turn_plan_start(tp) : turn_mem_size(tp)]


@numba.njit(cache=True, fastmath=False)
def turn_plan_x(tp: FloatArray, tm: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """``FinalTurn.x_m`` of the current plan, target frame [m] (a view)."""
    return plan_nodes(turn_plan(tp, tm), _n_nodes(tp), 1)


@numba.njit(cache=True, fastmath=False)
def turn_plan_y(tp: FloatArray, tm: FloatArray) -> FloatArray:  # pragma: no cover - compiled
    """``FinalTurn.y_m`` of the current plan, target frame [m] (a view)."""
    return plan_nodes(turn_plan(tp, tm), _n_nodes(tp), 2)


@numba.njit(cache=True, fastmath=False)
def _finite(v: float) -> bool:  # pragma: no cover - compiled
    return not (math.isinf(v) or math.isnan(v))


@numba.njit(cache=True, fastmath=False)
def _solve(
    s: FloatArray,
    tp: FloatArray,
    tapp_final: float,
    dt: float,
    W: float,
    W_app: float,
    plan: FloatArray,
) -> tuple[int, float]:  # pragma: no cover - compiled
    """``final_turn.solve`` after its winds: (fail, the required time [s]); the plan into
    ``plan``."""
    z, Vv, Vh = s[S_Z], s[S_VV], s[S_VH]
    # idvd.remaining_turn_time_s, eq. (10)
    if not (_finite(z) and _finite(Vv) and Vv > 0.0 and _finite(tapp_final)):
        return 1, 0.0
    required = -z / Vv - tapp_final
    floor = 2.0 * dt
    if floor > required:  # max(required, 2 dt)
        required = floor
    eta = tp[T_FA_EFFICIENCY]
    if tp[T_FA_AIRSPEED] == 1.0:  # eq. (34), see GuidanceParams
        xf = (eta * Vh + W_app) * tapp_final
    else:  # idvd.fa_point_x_m and analytic.fa_start_x_m, with their checks
        if not (tapp_final >= 0.0 and _finite(eta) and eta > 0.0):
            return 1, 0.0
        if not (_finite(Vh) and Vh > 0.0 and _finite(W_app)):
            return 1, 0.0
        xf = (Vh + W_app) * tapp_final * eta
    fail = solve_final_turn_twin(
        s[S_X], s[S_Y], s[S_PSI], s[S_PSIDOT], W, Vh, xf, required, tp[T_IDVD:], plan
    )
    return fail, required


@numba.njit(cache=True, fastmath=False)
def turn_solve_start(
    s: FloatArray,
    tp: FloatArray,
    tapp_final: float,
    dt: float,
    W: float,
    W_app: float,
    tm: FloatArray,
) -> int:  # pragma: no cover - compiled
    """``final_turn.start``: plan the turn at the TIP and schedule its updates."""
    fail, tf = _solve(s, tp, tapp_final, dt, W, W_app, turn_plan(tp, tm))
    if fail:
        return 1
    t_exit = tf - tp[T_EXIT_LEAD]
    if 0.0 > t_exit:  # max(tf - exit_lead, 0.0)
        t_exit = 0.0
    t = s[S_TIME]
    n_updates = int(tp[T_N_UPDATES])
    tm[M_SOLVE_TIME] = t
    tm[M_T0] = t
    tm[M_TEXIT] = t + t_exit
    tm[M_TAPP_FINAL] = tapp_final
    tm[M_NEXT_UPDATE] = 0.0
    tm[M_N_UPDATES] = float(n_updates)
    for k in range(1, n_updates + 1):
        tm[M_UPDATE_TIMES + k - 1] = t + k * t_exit / (n_updates + 1)
    return 0


@numba.njit(cache=True, fastmath=False)
def turn_update_due(s: FloatArray, tm: FloatArray) -> bool:  # pragma: no cover - compiled
    """``final_turn.update_due``: an update of the plan is due."""
    k = int(tm[M_NEXT_UPDATE])
    return k < int(tm[M_N_UPDATES]) and s[S_TIME] >= tm[M_UPDATE_TIMES + k]


@numba.njit(cache=True, fastmath=False)
def turn_update(
    s: FloatArray, tp: FloatArray, dt: float, W: float, W_app: float, tm: FloatArray
) -> int:  # pragma: no cover - compiled
    """``final_turn.update``: re-solve the turn from ``s`` (with the Tapp_final of ``tm``)
    and drop the update from the schedule."""
    fail, _ = _solve(s, tp, tm[M_TAPP_FINAL], dt, W, W_app, turn_plan(tp, tm))
    if fail:
        return 1
    tm[M_SOLVE_TIME] = s[S_TIME]
    tm[M_NEXT_UPDATE] += 1.0
    return 0


@numba.njit(cache=True, fastmath=False)
def turn_exit_due(s: FloatArray, tm: FloatArray) -> bool:  # pragma: no cover - compiled
    """``final_turn.exit_due``: time to hand over to the final approach."""
    return bool(s[S_TIME] >= tm[M_TEXIT])


@numba.njit(cache=True, fastmath=False)
def turn_refs(
    s: FloatArray, tp: FloatArray, tm: FloatArray, offsets: FloatArray, psi_out: FloatArray
) -> int:  # pragma: no cover - compiled
    """``final_turn.final_turn``: the headings at ``s[S_TIME] + offsets`` along the plan,
    target frame, into ``psi_out`` [rad] (eq. 33 lead for the first ``tpre`` seconds),
    continuous with the current heading."""
    n = _n_nodes(tp)
    plan = turn_plan(tp, tm)
    h = offsets.shape[0]
    if h == 0:  # psi[0] of an empty horizon
        return 1
    Vh = s[S_VH]
    R, gain = tp[T_TURN_RADIUS], tp[T_ENTRY_LEAD_GAIN]
    # idvd.turn_entry_lead_rad, with its checks
    if not (_finite(Vh) and Vh > 0.0 and _finite(R) and R > 0.0 and _finite(gain)):
        return 1
    if not gain >= 0.0:
        return 1
    lead = gain * Vh / R * 1.0
    t_now, solve_time, t0 = s[S_TIME], tm[M_SOLVE_TIME], tm[M_T0]
    tpre = tp[T_ENTRY_LEAD_TIME]
    for i in range(h):
        t = t_now + offsets[i]
        psi = heading_command_twin(plan, n, t - solve_time)
        psi_out[i] = psi - (lead if t - t0 < tpre else 0.0)  # eq. (33)
    # 2 pi round((psi_s - psi[0]) / 2 pi): round() half to even, an int (so +0, never -0)
    q = (s[S_PSI] - psi_out[0]) / (2.0 * math.pi)
    if not _finite(q):  # round() of NaN or inf raises
        return 1
    shift = _TWO_PI * (np.rint(q) + 0.0)
    for i in range(h):
        psi_out[i] = psi_out[i] + shift
    return 0
