"""The compiled drop: sensors, navigation, guidance, MPC, servo, plant and terrain in one
numba call per stretch of flight.

:func:`fly` is :func:`dropsim.sim.simulate_drop`'s loop (``_fly``) written over plain arrays,
operation for operation, with each part's compiled twin: the sensors' sum (``_measure``),
the navigator's step (:func:`dropsim.gnc.navigation._nav_step`, the same kernel the Python
navigator calls), the guidance law's twin
(:func:`dropsim.gnc.guidance.twins.dispatch.law_update`), the MPC's command, the servo, the
plant's RK4 steps (:func:`dropsim.truth.dynamics._propagate_kernel`) and the terrain's
contact test. Numba compiles without fast-math: IEEE arithmetic in the order written, the
C library's functions where Python's math module calls them, so a drop flown here has the
Python loop's bits (tests/integration/test_compiled_drop.py flies every shipped scenario both
ways).

The call returns to Python, which resumes it, only where the Python side has work:

- the block of sensor noise is used up (:data:`NEED_NOISE`; noise is drawn in Python from the
  drop's numpy ``Generator``, in blocks, as :class:`~dropsim.truth.sensors.SensorSampler`
  draws it);
- the guidance law reached its turn initiation point and the wind model follows it
  (:data:`NEED_TIP_WIND`: the wind table is rebuilt from the TIP's altitude);
- the flight ends (:data:`LANDED`, :data:`DIVERGED`, :data:`TIMEOUT`);
- anything the Python loop would turn into an error row (:data:`FALLBACK`): a twin found a
  condition where its Python source raises, or the path left the terrain's grid. The drop is
  then flown again by the Python loop from its start, which writes the row and its message.

Everything the loop carries between periods lives in the arrays passed in, so a resumed call
continues exactly where the last one stopped.
"""

from __future__ import annotations

import math
from pathlib import Path

import numba
import numpy as np
from numpy.typing import NDArray

from dropsim._cache_keys import key_on_sources
from dropsim.gnc.guidance.twins import layout as L
from dropsim.gnc.guidance.twins.dispatch import law_update
from dropsim.gnc.guidance.twins.pymath import py_hypot, py_remainder
from dropsim.gnc.mpc import _command_kernel
from dropsim.gnc.navigation import _nav_step
from dropsim.truth.dynamics import _propagate_kernel

FloatArray = NDArray[np.float64]

# -- what a call returns ------------------------------------------------------------------------
LANDED, DIVERGED, TIMEOUT, NEED_NOISE, NEED_TIP_WIND, FALLBACK = 0, 1, 2, 3, 4, 5

# -- the loop's scalars, float64[N_CTL] (in and out) ---------------------------------------------
C_T = 0  #: time of the current period's start [s]
C_PERIODS = 1  #: periods flown
C_NOISE_NEXT = 2  #: next row of the noise block
C_RESUME = 3  #: where a resumed call starts: 0.0 at a sample, 1.0 after its guidance events
C_BRAKE = 4  #: the command of the current sample (kept across a resume)
C_TIP_SEEN = 5  #: 1.0 once the wind table followed the TIP
C_TIP_ALT = 6  #: altitude at the TIP [m]
C_SERVO = 7  #: the servo's position
C_N_DONE = 8  #: rows of ``buf`` written in the last period
C_N_EVENTS = 9  #: rows of the events record written
N_CTL = 10

# -- the loop's settings, float64[N_SET] ---------------------------------------------------------
S_DT = 0  #: RK4 step [s]
S_PERIOD = 1  #: control period [s]
S_MAX_TIME = 2  #: timeout [s]
S_FOLLOWS_TIP = 3  #: 1.0 when the wind model follows the guidance's TIP
S_HAS_SERVO = 4
S_SERVO_GAIN = 5  #: 1 - exp(-dt / tau), or 1.0 without a lag
S_SERVO_MAX_STEP = 6  #: rate limit times dt, or inf
S_MIN_SINK = 7  #: the navigator's least sink rate [m/s]
S_CONVERGED_VAR = 8  #: the navigator's wind-converged variance [m^2/s^2]
S_MPC_G_SUM = 9
S_MPC_LIMIT = 10
S_HAS_TERRAIN = 11
S_TERRAIN_HIGHEST = 12  #: the terrain's highest height [m]
N_SET = 13

#: Columns of the events record: code (layout.EVENT_CODES), time [s], north, east [m],
#: altitude [m].
N_EVENT_COLUMNS = 5
#: Rows of the events record: far more than a pattern's transitions (a min-miss flight that
#: keeps giving up and resuming stops adding rows here and is re-flown in Python).
MAX_DROP_EVENTS = 64

_MAX_ATTITUDE_RAD = math.radians(80.0)
_PI = math.pi
_TWO_PI = 2.0 * math.pi
_TIP_CODE = float(L.EVENT_CODES.index("tip"))
# The sensors' sign of each state component (altitude = -down).
_IX_MEAS_D, _IX_MEAS_PSI = 2, 5


@numba.njit(cache=True, fastmath=False)
def _measure(z: FloatArray, state: FloatArray, meas: FloatArray) -> bool:  # pragma: no cover
    """``sensors._add_state``: the noise and bias ``z`` plus the truth, psi wrapped; False
    where Python's ``math.remainder`` raises (an infinite psi)."""
    for i in range(12):
        sign = -1.0 if i == _IX_MEAS_D else 1.0
        meas[i] = z[i] + state[i] * sign
    psi = meas[_IX_MEAS_PSI]
    if not -_PI < psi <= _PI:
        if math.isinf(psi):
            return False
        if not math.isnan(psi):
            psi = py_remainder(psi, _TWO_PI)
        meas[_IX_MEAS_PSI] = _PI if psi <= -_PI else psi
    return True


@numba.njit(cache=True, fastmath=False)
def _state_ok(x: FloatArray) -> bool:  # pragma: no cover - compiled
    """``sim._state_ok``: every component finite, roll and pitch within 80 deg."""
    for i in range(12):
        if not math.isfinite(x[i]):
            return False
    return bool(abs(x[3]) <= _MAX_ATTITUDE_RAD and abs(x[4]) <= _MAX_ATTITUDE_RAD)


@numba.njit(cache=True, fastmath=False)
def _estimate(nav_out: FloatArray, t: float, s: FloatArray, est: FloatArray) -> None:
    """``Navigator.update``'s Estimate from the step's output, in the layout's order."""
    est[L.E_TIME] = t
    for i in range(12):  # position, velocity, euler, rates: the same order in both
        est[L.E_N + i] = nav_out[i]
    est[L.E_WN] = nav_out[12]
    est[L.E_WE] = nav_out[13]
    est[L.E_VH] = py_hypot(nav_out[14], nav_out[15])
    sink = nav_out[16]
    min_sink = s[S_MIN_SINK]
    est[L.E_VV] = min_sink if min_sink > sink else sink  # max(sink, min_sink)
    var_n = nav_out[17]
    var_e = nav_out[18]
    top = var_e if var_e > var_n else var_n  # max(var_n, var_e)
    est[L.E_CONV] = 1.0 if top < s[S_CONVERGED_VAR] else 0.0


@numba.njit(cache=True, fastmath=False)
def _mpc_command(
    g: FloatArray, h: FloatArray, refs: FloatArray, x4: FloatArray, s: FloatArray
) -> float:  # pragma: no cover - compiled
    """``MpcController.brake_command``; NaN where it raises (a non-finite command)."""
    u = _command_kernel(g, refs, h, x4)
    if not math.isfinite(u):
        return math.nan
    psi_est = x4[1]
    d = refs[0] - psi_est
    if not -_PI < d <= _PI:
        u -= s[S_MPC_G_SUM] * (_TWO_PI * math.ceil((d - _PI) / _TWO_PI))
    lim = float(s[S_MPC_LIMIT])
    if u > lim:
        return lim
    if u < -lim:
        return -lim
    return u


@numba.njit(cache=True, fastmath=False)
def _servo(command: float, out: FloatArray, s: FloatArray, ctl: FloatArray) -> None:
    """``Servo.deliver``: the brake of each step of the period, the position carried on."""
    gain = s[S_SERVO_GAIN]
    max_step = s[S_SERVO_MAX_STEP]
    y = ctl[C_SERVO]
    for k in range(out.shape[0]):
        change = (command - y) * gain
        if gain == 1.0 and abs(change) <= max_step:
            y = command
        else:
            lower = -max_step
            clipped = change if change > lower else lower  # max(-max_step, change)
            y += clipped if clipped < max_step else max_step  # min(max_step, ...)
        out[k] = y
    ctl[C_SERVO] = y


@numba.njit(cache=True, fastmath=False)
def _terrain_height(
    tn: FloatArray, te: FloatArray, th: FloatArray, north: float, east: float
) -> float:  # pragma: no cover - compiled
    """``Terrain.heights`` at one point inside the grid."""
    i = int(np.searchsorted(tn, north, side="right")) - 1
    i = min(max(i, 0), tn.shape[0] - 2)
    j = int(np.searchsorted(te, east, side="right")) - 1
    j = min(max(j, 0), te.shape[0] - 2)
    t = (north - tn[i]) / (tn[i + 1] - tn[i])
    u = (east - te[j]) / (te[j + 1] - te[j])
    south = th[i, j] + u * (th[i, j + 1] - th[i, j])
    north_side = th[i + 1, j] + u * (th[i + 1, j + 1] - th[i + 1, j])
    return float(south + t * (north_side - south))


@numba.njit(cache=True, fastmath=False)
def _first_contact(
    buf: FloatArray,
    first: int,
    last: int,
    tn: FloatArray,
    te: FloatArray,
    th: FloatArray,
    highest: float,
) -> int:  # pragma: no cover - compiled
    """``Terrain.first_contact`` over rows ``first..last`` of ``buf``: the row, 0 for none,
    -1 when a row lies outside the grid (Python raises there)."""  # fmt: skip
    for k in range(first, last + 1):
        north = buf[k, 0]
        east = buf[k, 1]
        if not (north >= tn[0] and north <= tn[-1] and east >= te[0] and east <= te[-1]):
            return -1
    for k in range(first, last + 1):
        altitude = -buf[k, 2]
        if altitude <= highest and altitude <= _terrain_height(tn, te, th, buf[k, 0], buf[k, 1]):
            return k
    return 0


@numba.njit(cache=True, fastmath=False)
def fly(  # noqa: C901 - the loop of sim._fly, kept whole to read against it
    state: FloatArray,
    ctl: FloatArray,
    s: FloatArray,
    noise: FloatArray,
    plant_p: FloatArray,
    walt: FloatArray,
    wn: FloatArray,
    we: FloatArray,
    ralt: FloatArray,
    rhot: FloatArray,
    tn: FloatArray,
    te: FloatArray,
    th: FloatArray,
    nav_x: FloatArray,
    nav_c: FloatArray,
    law_code: int,
    lp: FloatArray,
    lm: FloatArray,
    mpc_g: FloatArray,
    mpc_h: FloatArray,
    buf: FloatArray,
    one: FloatArray,
    held: FloatArray,
    drop_events: FloatArray,
) -> int:  # pragma: no cover - compiled
    """Fly from ``ctl``'s point on until the drop ends or Python has work (see the module's
    docstring); returns one of the codes above. ``state`` is the plant state at the current
    period's start, changed in place; ``buf`` holds the last period's RK4 states."""
    dt = s[S_DT]
    period = s[S_PERIOD]
    n_sub = held.shape[0]
    hp = mpc_g.shape[0]
    meas = np.empty(12)
    nav_out = np.empty(19)
    est = np.empty(L.N_EST)
    refs = np.empty(hp)
    out = np.empty(L.N_OUT)
    law_events = np.empty((L.MAX_EVENTS, 2))
    x4 = np.empty(4)
    while True:
        t = ctl[C_T]
        if ctl[C_RESUME] == 0.0:
            k = int(ctl[C_NOISE_NEXT])
            if k == noise.shape[0]:
                return NEED_NOISE
            ctl[C_NOISE_NEXT] = k + 1
            if not _measure(noise[k], state, meas):
                return FALLBACK
            # FlightSoftware.step
            if _nav_step(nav_x, nav_c, t, meas, nav_out) != 0:
                return FALLBACK
            _estimate(nav_out, t, s, est)
            law_update(law_code, lp, lm, est, refs, out, law_events)
            if out[L.O_FAIL] != 0.0:
                return FALLBACK
            if out[L.O_FREEZE] != 0.0 and nav_x[36] == 0.0:  # navigation._X_FROZEN
                nav_x[36] = 1.0
            brake = out[L.O_BRAKE]
            if math.isnan(brake):  # the MPC tracks the references
                x4[0] = est[L.E_PHI]
                x4[1] = est[L.E_PSI]
                x4[2] = est[L.E_P]
                x4[3] = est[L.E_R]
                brake = _mpc_command(mpc_g, mpc_h, refs, x4, s)
                if math.isnan(brake):
                    return FALLBACK
            ctl[C_BRAKE] = brake
            tip_now = False
            for e in range(int(out[L.O_N_EVENTS])):
                n = int(ctl[C_N_EVENTS])
                if n == drop_events.shape[0]:
                    return FALLBACK
                drop_events[n, 0] = law_events[e, 0]
                drop_events[n, 1] = law_events[e, 1]
                drop_events[n, 2] = state[0]
                drop_events[n, 3] = state[1]
                drop_events[n, 4] = -state[2]
                ctl[C_N_EVENTS] = n + 1
                code = law_events[e, 0]
                if code == _TIP_CODE and ctl[C_TIP_SEEN] == 0.0 and s[S_FOLLOWS_TIP] != 0.0:
                    ctl[C_TIP_SEEN] = 1.0
                    ctl[C_TIP_ALT] = -state[2]
                    tip_now = True
            if tip_now:
                ctl[C_RESUME] = 1.0
                return NEED_TIP_WIND
        ctl[C_RESUME] = 0.0
        brake = ctl[C_BRAKE]
        if s[S_HAS_SERVO] == 0.0:
            held[:] = brake
        else:
            _servo(brake, held, s, ctl)
        n_done = _propagate_kernel(
            state, held, 0.0, n_sub, dt, walt, wn, we, ralt, rhot, plant_p, buf
        )
        grounded = False
        if s[S_HAS_TERRAIN] == 0.0 or not _state_ok(buf[n_done]):
            grounded = buf[n_done, 2] >= 0.0
        else:  # sim._over_terrain
            contact = _first_contact(buf, 1, n_done, tn, te, th, s[S_TERRAIN_HIGHEST])
            if contact < 0:
                return FALLBACK
            if contact > 0:
                n_done = contact
                grounded = True
            else:
                k = n_done
                while k < n_sub:
                    _propagate_kernel(
                        buf[k], held[k : k + 1], 0.0, 1, dt, walt, wn, we, ralt, rhot,
                        plant_p, one,
                    )  # fmt: skip
                    buf[k + 1] = one[1]
                    k += 1
                    contact = _first_contact(buf, k, k, tn, te, th, s[S_TERRAIN_HIGHEST])
                    if contact < 0:
                        return FALLBACK
                    if contact > 0:
                        grounded = True
                        break
                n_done = k
        ctl[C_N_DONE] = n_done
        if not _state_ok(buf[n_done]):
            return DIVERGED
        if grounded:
            return LANDED
        state[:] = buf[n_done]
        periods = ctl[C_PERIODS] + 1.0
        ctl[C_PERIODS] = periods
        ctl[C_T] = periods * period
        if ctl[C_T] > s[S_MAX_TIME]:
            return TIMEOUT


def _kernel_sources() -> list[Path]:
    """Every file whose compiled code :func:`fly` runs."""
    root = Path(__file__).resolve().parent
    twins = sorted((root / "gnc" / "guidance" / "twins").glob("*.py"))
    named = [
        "gnc/navigation.py", "gnc/mpc.py", "gnc/idvd.py", "gnc/idvd_twin.py", "gnc/idvd_search.py",
        "truth/dynamics.py",
    ]  # fmt: skip
    return [*twins, *(root / n for n in named)]


key_on_sources(fly, _kernel_sources())


def kernel_cached() -> bool:
    """Whether numba's on-disk cache holds a current build of :func:`fly` (False: the next
    compiled drop builds it, some tens of seconds once per install or upgrade). Reads
    numba's cache index (not a public API): anything unexpected counts as cached."""
    try:
        return bool(fly._cache._cache_file._load_index())  # type: ignore[attr-defined]
    except Exception:
        return True
