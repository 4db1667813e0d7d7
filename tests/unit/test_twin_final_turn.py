"""The compiled twin of the optimal final turn (dropsim/gnc/guidance/twins/final_turn.py and
dropsim/gnc/idvd_twin.py) against the Python (dropsim/gnc/guidance/final_turn.py,
dropsim/gnc/idvd.py), bit for bit.

The inputs are the calls the Python final turn receives on real drops of shipped scenarios
(recorded by wrapping ``final_turn.start``, ``update``, ``update_due``, ``exit_due`` and
``final_turn`` while ``simulate_drop`` flies them: the paper's campaign, the own 1500 m drop,
the paraglider, the heavy cargo system, a wind above the airspeed, the forecast drift, the
right and best sides, other IDVD settings) and random problems. Each call is replayed through
the Python and through the twin, and the plan (every FinalTurn array, tau_f, the cost,
feasible, converged, the evaluations), the schedule, the due tests and the headings must have
the same bits (compared as bytes: -0.0 is not 0.0, a NaN must be a NaN). Where the Python
raises, the twin must return its fail flag. The same replay runs in a subprocess with
``NUMBA_DISABLE_JIT=1``, the twin's source interpreted.
"""

from __future__ import annotations

import dataclasses
import math
import os
import pickle
import subprocess
import sys
from pathlib import Path
from typing import Any

import numba
import numpy as np
import pytest
from _support import ROOT, SCENARIOS

from dropsim.errors import ParameterError
from dropsim.gnc import idvd_twin
from dropsim.gnc.guidance import final_turn
from dropsim.gnc.guidance.base import TargetFrameState
from dropsim.gnc.guidance.common import planning_wind_mps
from dropsim.gnc.guidance.final_turn import TurnMemory
from dropsim.gnc.guidance.params import GuidanceParams
from dropsim.gnc.guidance.twins import final_turn as twin
from dropsim.gnc.guidance.twins.layout import TwinUnsupported
from dropsim.gnc.idvd import FinalTurn, IdvdSettings
from dropsim.io.scenario_reader import load_scenario, parse_scenario, read_scenario_data
from dropsim.sim import DropConfig, simulate_drop
from dropsim.truth.wind import RampWind

PAPER = SCENARIOS / "slegers2011_montecarlo.yaml"
OWN = SCENARIOS / "own_drop_1500m.yaml"
TOGLIA = SCENARIOS / "toglia2010_paraglider_montecarlo.yaml"
HEAVY = ROOT / "vehicles" / "heavy_cargo_1555kg.yaml"
#: What the Python raises where the twin returns its fail flag.
RAISES = (ParameterError, ValueError, ArithmeticError)


# -- bit-for-bit comparison --------------------------------------------------------------------


def _bits(v: Any) -> bytes:
    return np.asarray(v, dtype=np.float64).tobytes()


def _same(name: str, a: Any, b: Any) -> None:
    assert _bits(a) == _bits(b), f"{name}: python {a!r} != twin {b!r}"


def _state(values: tuple[float, ...]) -> TargetFrameState:
    return TargetFrameState(*values[:10], wind_converged=bool(values[10]))


def _array(s: TargetFrameState) -> np.ndarray:
    return np.array(
        [
            s.time_s, s.x_m, s.y_m, s.z_m, s.psi_rad, s.psidot_radps, s.W_mps,
            s.W_cross_mps, s.Vh_mps, s.Vv_mps, float(s.wind_converged),
        ]
    )  # fmt: skip


def _fields(s: TargetFrameState) -> tuple[float, ...]:
    return tuple(_array(s).tolist())


def compare_memory(mem: TurnMemory, tp: np.ndarray, tm: np.ndarray) -> None:
    """The twin's memory holds the Python's TurnMemory, bit for bit."""
    turn: FinalTurn = mem.turn
    plan = twin.turn_plan(tp, tm)
    n = turn.time_s.shape[0]
    for k, name in enumerate(("time_s", "x_m", "y_m", "psi_rad", "psidot_radps")):
        _same(name, getattr(turn, name), idvd_twin.plan_nodes(plan, n, k))
    _same("coeffs_x", turn.coeffs_x, plan[idvd_twin.P_COEFFS_X : idvd_twin.P_COEFFS_X + 6])
    _same("coeffs_y", turn.coeffs_y, plan[idvd_twin.P_COEFFS_Y : idvd_twin.P_COEFFS_Y + 6])
    for name, index in (
        ("tau_f_s", idvd_twin.P_TAU_F),
        ("total_time_s", idvd_twin.P_TOTAL),
        ("required_time_s", idvd_twin.P_REQUIRED),
        ("cost", idvd_twin.P_COST),
    ):
        _same(name, getattr(turn, name), plan[index])
    assert turn.feasible == (plan[idvd_twin.P_FEASIBLE] == 1.0)
    assert turn.converged == (plan[idvd_twin.P_CONVERGED] == 1.0)
    assert turn.n_evaluations == plan[idvd_twin.P_N_EVALUATIONS]
    for name, index in (
        ("solve_time_s", twin.M_SOLVE_TIME),
        ("t0_s", twin.M_T0),
        ("texit_s", twin.M_TEXIT),
        ("tapp_final_s", twin.M_TAPP_FINAL),
    ):
        _same(name, getattr(mem, name), tm[index])
    start = twin.M_UPDATE_TIMES + int(tm[twin.M_NEXT_UPDATE])
    _same(
        "update_times_s",
        mem.update_times_s,
        tm[start : twin.M_UPDATE_TIMES + int(tm[twin.M_N_UPDATES])],
    )
    _same("plan x", turn.x_m, twin.turn_plan_x(tp, tm))
    _same("plan y", turn.y_m, twin.turn_plan_y(tp, tm))


# -- recording the calls of real drops ---------------------------------------------------------


class _RecordingDrift:
    """A drift that records the band winds ``final_turn.solve`` asks it for."""

    def __init__(self, drift: Any) -> None:
        self.drift = drift
        self.calls: list[tuple[float, float, float]] = []

    def band_wind_mps(self, low_m: float, high_m: float) -> float:
        value: float = self.drift.band_wind_mps(low_m, high_m)
        self.calls.append((low_m, high_m, value))
        return value


class ReplayedDrift:
    """A drift that answers with recorded band winds, for the same questions in order."""

    def __init__(self, calls: list[tuple[float, float, float]]) -> None:
        self.calls = list(calls)

    def band_wind_mps(self, low_m: float, high_m: float) -> float:
        low, high, value = self.calls.pop(0)
        assert _bits((low, high)) == _bits((low_m, high_m)), "the replay asked another band"
        return value


def record(monkeypatch: pytest.MonkeyPatch, config: DropConfig, rng: Any) -> dict[str, Any]:
    """The drop's calls of the final turn, in order: (kind, state fields, arguments, the
    Python's result), with the GuidanceParams and the control period."""
    events: list[tuple[Any, ...]] = []
    seen: dict[str, Any] = {}
    start, update = final_turn.start, final_turn.update
    update_due, exit_due, refs = final_turn.update_due, final_turn.exit_due, final_turn.final_turn

    def rec_start(s, p, tapp, dt, drift=None):  # type: ignore[no-untyped-def]
        seen["p"] = p
        proxy = None if drift is None else _RecordingDrift(drift)
        mem = start(s, p, tapp, dt, proxy)
        events.append(("start", _fields(s), tapp, dt, None if proxy is None else proxy.calls, mem))
        return mem

    def rec_update(s, p, mem, dt, drift=None):  # type: ignore[no-untyped-def]
        assert p is seen["p"]
        proxy = None if drift is None else _RecordingDrift(drift)
        new = update(s, p, mem, dt, proxy)
        events.append(("update", _fields(s), dt, None if proxy is None else proxy.calls, new))
        return new

    def rec_update_due(s, mem):  # type: ignore[no-untyped-def]
        due = update_due(s, mem)
        events.append(("update_due", _fields(s), due))
        return due

    def rec_exit_due(s, mem):  # type: ignore[no-untyped-def]
        due = exit_due(s, mem)
        events.append(("exit_due", _fields(s), due))
        return due

    def rec_refs(s, p, mem, offsets):  # type: ignore[no-untyped-def]
        out = refs(s, p, mem, offsets)
        events.append(("refs", _fields(s), np.array(offsets), out))
        return out

    with monkeypatch.context() as m:
        m.setattr(final_turn, "start", rec_start)
        m.setattr(final_turn, "update", rec_update)
        m.setattr(final_turn, "update_due", rec_update_due)
        m.setattr(final_turn, "exit_due", rec_exit_due)
        m.setattr(final_turn, "final_turn", rec_refs)
        result = simulate_drop(config, rng, engine="python")  # the Python law records
    assert result.status == "landed", result.message
    return {"p": seen["p"], "events": events}


# -- the replay --------------------------------------------------------------------------------


def _twin_winds(
    s: TargetFrameState, calls: list[tuple[float, float, float]] | None
) -> tuple[float, float]:
    """W and W_app as final_turn.solve computes them (what the pattern's twin passes)."""
    if calls is None:
        w = planning_wind_mps(s)
        return w, w
    return calls[0][2], calls[1][2]


def _python(call: Any, *args: Any) -> Any:
    """The Python's result, or None where it raises what the twin must flag (numpy's
    warnings of an invalid operation on the way, errors under pytest, ignored as in a
    campaign)."""
    try:
        with np.errstate(all="ignore"):
            return call(*args)
    except RAISES:
        return None


def replay(p: GuidanceParams, events: list[tuple[Any, ...]], recorded: bool) -> dict[str, int]:
    """Replay a drop's calls through the Python final turn and the twin, comparing every
    result bit for bit (and, with ``recorded``, the Python's with the one recorded in
    flight). Where the Python raises, the twin must fail, and the replay ends there (a drop
    is then flown again in Python). Returns counts: the calls compared, ``fail`` (1 if it
    ended so), the feasible and the converged plans."""
    tp = twin.pack_turn_params(p)
    tm = np.full(twin.turn_mem_size(tp), np.nan)
    mem: TurnMemory | None = None
    counts = {"calls": 0, "fail": 0, "feasible": 0, "converged": 0, "plans": 0}
    for ev in events:
        kind, fields = ev[0], ev[1]
        s = _state(fields)
        arr = np.array(fields)
        counts["calls"] += 1
        if kind in ("start", "update"):
            if kind == "start":
                _, _, tapp, dt, calls, expected = ev
                drift = None if calls is None else ReplayedDrift(calls)
                mem = _python(final_turn.start, s, p, tapp, dt, drift)
                w, w_app = _twin_winds(s, calls)
                fail = twin.turn_solve_start(arr, tp, tapp, dt, w, w_app, tm)
            else:
                _, _, dt, calls, expected = ev
                assert mem is not None
                drift = None if calls is None else ReplayedDrift(calls)
                mem = _python(final_turn.update, s, p, mem, dt, drift)
                w, w_app = _twin_winds(s, calls)
                fail = twin.turn_update(arr, tp, dt, w, w_app, tm)
            assert fail == (1 if mem is None else 0), (kind, fields)
            if mem is None:
                counts["fail"] = 1
                return counts
            compare_memory(mem, tp, tm)
            if recorded:
                compare_memory(expected, tp, tm)
            counts["plans"] += 1
            counts["feasible"] += mem.turn.feasible
            counts["converged"] += mem.turn.converged
        elif kind in ("update_due", "exit_due"):
            assert mem is not None
            py = getattr(final_turn, kind)(s, mem)
            tw = (twin.turn_update_due if kind == "update_due" else twin.turn_exit_due)(arr, tm)
            assert py == bool(tw), kind
            if recorded:
                assert py == ev[2]
        else:
            _, _, offsets, expected = ev
            assert mem is not None
            py_refs = _python(final_turn.final_turn, s, p, mem, offsets)
            out = np.full(offsets.shape, np.nan)
            fail = twin.turn_refs(arr, tp, tm, offsets, out)
            assert fail == (1 if py_refs is None else 0), (kind, fields)
            if py_refs is None:
                counts["fail"] = 1
                return counts
            _same("refs", py_refs, out)
            if recorded:
                _same("recorded refs", expected, py_refs)
    return counts


# -- the drops ---------------------------------------------------------------------------------


def _with_guidance(config: DropConfig, **kw: Any) -> DropConfig:
    return dataclasses.replace(config, guidance=dataclasses.replace(config.guidance, **kw))


def _drops() -> dict[str, tuple[DropConfig, Any]]:
    paper = load_scenario(PAPER)
    own = load_scenario(OWN)
    data, text = read_scenario_data(OWN)
    data = dict(data, parafoil=os.path.relpath(HEAVY, OWN.parent))
    heavy = parse_scenario(data, path=OWN, text=text)
    drops: dict[str, tuple[DropConfig, Any]] = {}

    def put(name: str, drop: Any, **kw: Any) -> None:
        config = _with_guidance(drop.config, **kw) if kw else drop.config
        drops[name] = (config, drop.rng)

    put("paper nominal", paper.nominal_drop(sensor_errors=True))
    put("paper drop 3", paper.sample(paper.campaign.root_seed, 3))
    put(
        "paper, other idvd settings",
        paper.sample(paper.campaign.root_seed, 5),
        n_updates=4,
        exit_lead_s=2.0,
        fa_efficiency_reading="ground_distance",
        idvd=IdvdSettings(n_nodes=40, max_iterations=9, xtol_s=1e-4, psidot_max_radps=0.3),
    )
    strong = paper.nominal_drop(sensor_errors=True)
    strong_cfg = dataclasses.replace(
        strong.config, wind=RampWind(speed_mps=8.0, towards_rad=0.0), prior_wind_ned_mps=(8.0, 0.0)
    )
    drops["paper, W/Vh = 1.2, right turn"] = (
        _with_guidance(strong_cfg, final_turn_side="right"),
        strong.rng,
    )
    put("own 1500 m", own.nominal_drop(sensor_errors=True))
    put("own 1500 m, forecast, best side", own.sample(own.campaign.root_seed, 1),
        drift_model="forecast", final_turn_side="best")  # fmt: skip
    put("toglia paraglider", load_scenario(TOGLIA).nominal_drop(sensor_errors=True))
    put("heavy cargo, forecast", heavy.nominal_drop(sensor_errors=True), drift_model="forecast")
    return drops


@pytest.fixture(scope="module")
def recordings() -> dict[str, dict[str, Any]]:
    mp = pytest.MonkeyPatch()
    try:
        return {name: record(mp, cfg, rng) for name, (cfg, rng) in _drops().items()}
    finally:
        mp.undo()


@pytest.mark.slow
def test_the_twin_flies_the_recorded_final_turns_of_real_drops(
    recordings: dict[str, dict[str, Any]],
) -> None:
    """Every call of the final turn on eight drops (paper nominal and dispersed, other IDVD
    settings, W/Vh = 1.2 with a right turn, the own 1500 m drop with the forecast drift and
    the best side, the paraglider, the heavy cargo system): plan, schedule, due tests and
    headings equal bit for bit."""
    for name, rec in recordings.items():
        kinds = [ev[0] for ev in rec["events"]]
        assert kinds.count("start") == 1, name
        assert kinds.count("update") == rec["p"].n_updates, name
        assert kinds.count("refs") > 5, name
        solves = [ev for ev in rec["events"] if ev[0] in ("start", "update")]
        with_drift = [ev for ev in solves if ev[-2] is not None]
        assert len(with_drift) == (len(solves) if "forecast" in name else 0), name
        counts = replay(rec["p"], rec["events"], recorded=True)
        assert counts["fail"] == 0 and counts["plans"] == len(solves), name


# -- random problems ---------------------------------------------------------------------------


def _random_params(rng: np.random.Generator) -> GuidanceParams:
    return GuidanceParams(
        n_updates=int(rng.integers(0, 5)),
        exit_lead_s=float(rng.choice([0.0, 3.0, rng.uniform(0.0, 20.0)])),
        entry_lead_time_s=float(rng.uniform(0.0, 10.0)),
        entry_lead_gain=float(rng.uniform(0.0, 2.0)),
        turn_radius_m=float(rng.uniform(10.0, 200.0)),
        fa_efficiency=float(rng.uniform(0.7, 1.1)),
        fa_efficiency_reading=str(rng.choice(["airspeed", "ground_distance"])),  # type: ignore[arg-type]
        idvd=IdvdSettings(
            n_nodes=int(rng.choice([3, 4, 5, 25, int(rng.integers(3, 80))])),
            psidot_max_radps=float(rng.uniform(0.1, 0.6)),
            k_psi=float(rng.choice([0.0, 400.0, rng.uniform(0.0, 2000.0)])),
            bracket_lo=float(rng.uniform(0.2, 0.9)),
            bracket_hi=float(rng.uniform(1.1, 3.0)),
            xtol_s=float(10.0 ** rng.uniform(-6, 0)),
            max_iterations=int(rng.choice([1, 2, 5, 100])),
            psidot_margin_radps=float(rng.uniform(0.0, 0.05)),
            time_tol_s=float(rng.uniform(0.01, 1.0)),
        ),
    )


def _random_state(rng: np.random.Generator, t: float) -> TargetFrameState:
    vh = rng.uniform(3.0, 25.0)
    return TargetFrameState(
        time_s=t,
        x_m=rng.uniform(-400.0, 300.0),
        y_m=rng.uniform(-200.0, 200.0),
        z_m=-rng.uniform(5.0, 600.0),
        psi_rad=rng.uniform(-math.pi, math.pi),
        psidot_radps=rng.normal(0.0, 0.2),
        W_mps=rng.uniform(-2.0, 0.5) * vh,
        W_cross_mps=rng.normal(0.0, 1.0),
        Vh_mps=vh,
        Vv_mps=rng.uniform(1.0, 8.0),
        wind_converged=bool(rng.integers(0, 2)),
    )


def random_problems(seed: int, count: int) -> list[tuple[GuidanceParams, list[tuple[Any, ...]]]]:
    """Random final turns as call sequences (start, then due tests, updates and headings at
    later states) in the form of :func:`record`'s events, without the recorded results."""
    rng = np.random.default_rng(seed)
    problems = []
    for _ in range(count):
        p = _random_params(rng)
        t = rng.uniform(0.0, 300.0)
        s = _random_state(rng, t)
        dt = float(rng.choice([0.05, 0.1, 0.25]))
        tapp = float(rng.uniform(-2.0, 15.0))
        calls = None
        if rng.random() < 0.3:  # a forecast drift: other winds for the turn and the approach
            h_fa = s.Vv_mps * tapp
            calls = [(h_fa, -s.z_m, rng.uniform(-12.0, 2.0)), (0.0, h_fa, rng.uniform(-12.0, 2.0))]
        events: list[tuple[Any, ...]] = [("start", _fields(s), tapp, dt, calls, None)]
        horizon = np.arange(1, int(rng.integers(1, 40)) + 1) * dt
        for step in range(int(rng.integers(2, 12))):
            t += rng.uniform(0.0, 6.0)
            s = dataclasses.replace(_random_state(rng, t), psi_rad=rng.uniform(-12.0, 12.0))
            events.append(("update_due", _fields(s), None))
            events.append(("exit_due", _fields(s), None))
            if step % 3 == 1:
                if calls is not None:
                    h_fa = s.Vv_mps * tapp
                    calls = [
                        (h_fa, -s.z_m, rng.uniform(-12.0, 2.0)),
                        (0.0, h_fa, rng.uniform(-12.0, 2.0)),
                    ]
                events.append(("update", _fields(s), dt, calls, None))
            events.append(("refs", _fields(s), horizon, None))
        problems.append((p, events))
    return problems


def test_the_twin_solves_random_final_turns_as_the_python() -> None:
    """300 random turns (airspeeds 3-25 m/s, winds to twice the airspeed, any heading and
    rate, 3 to 79 nodes, budgets down to one evaluation, both readings of eq. 34, forecast
    winds) with updates and headings at later states: equal bit for bit, or both fail. The
    draws exercise feasible and infeasible, converged and unconverged plans, and failures
    (a negative Tapp_final with the ground_distance reading)."""
    total = {"calls": 0, "fail": 0, "feasible": 0, "converged": 0, "plans": 0}
    for p, events in random_problems(29, 300):
        for key, value in replay(p, events, recorded=False).items():
            total[key] += value
    assert total["calls"] > 3000
    assert 0 < total["feasible"] < total["plans"]
    assert 0 < total["converged"] < total["plans"]
    assert 0 < total["fail"] < 150


_BASE = TargetFrameState(
    time_s=120.0, x_m=-33.0, y_m=75.0, z_m=-93.0, psi_rad=0.05, psidot_radps=0.01,
    W_mps=-3.7, W_cross_mps=0.4, Vh_mps=6.63, Vv_mps=3.49, wind_converged=True,
)  # fmt: skip
_BAD = (math.nan, math.inf, -math.inf, 0.0, -1.0, 1e200, -1e308, 1e-300)


@pytest.mark.parametrize("reading", ["airspeed", "ground_distance"])
def test_the_twin_fails_where_the_python_raises(reading: str) -> None:
    """Each input of the turn in turn non-finite, zero, negative, huge or tiny (state fields,
    Tapp_final, the control period, W, W_app), at the start and at an update, and the
    headings from such states: the twin fails exactly where the Python raises, and otherwise
    agrees bit for bit (a huge airspeed makes the march NaN, which FinalTurn rejects)."""
    p = GuidanceParams(fa_efficiency_reading=reading)  # type: ignore[arg-type]
    base = _fields(_BASE)
    horizon = np.arange(1, 31) * 0.1
    outcomes = set()
    for i in range(1, 10):  # every field but the time and the convergence flag
        for bad in _BAD:
            fields = tuple(bad if k == i else v for k, v in enumerate(base))
            later = tuple(v + 2.0 if k == 0 else v for k, v in enumerate(fields))
            events: list[tuple[Any, ...]] = [
                ("start", fields, 7.5, 0.1, None, None),
                ("refs", fields, horizon, None),
            ]
            c = replay(p, events, recorded=False)
            ok = [("start", base, 7.5, 0.1, None, None), ("update", later, 0.1, None, None),
                  ("refs", later, horizon, None)]  # fmt: skip
            d = replay(p, ok, recorded=False)
            outcomes.update({c["fail"], d["fail"]})
    for tapp, dt in ((math.nan, 0.1), (-1.0, 0.1), (7.5, math.nan), (7.5, 1e3), (math.inf, 0.1)):
        c = replay(p, [("start", base, tapp, dt, None, None)], recorded=False)
        outcomes.add(c["fail"])
    for w, w_app in ((math.nan, -3.0), (-3.0, math.nan), (math.inf, 0.0), (1e300, -1e300)):
        h = base[9] * 7.5
        calls = [(h, -base[3], w), (0.0, h, w_app)]
        c = replay(p, [("start", base, 7.5, 0.1, calls, None)], recorded=False)
        outcomes.add(c["fail"])
    assert outcomes == {0, 1}


def test_an_empty_horizon_fails() -> None:
    """``final_turn.final_turn`` on an empty horizon raises IndexError (psi[0]); the twin
    fails."""
    p = GuidanceParams()
    mem = final_turn.start(_BASE, p, 7.5, 0.1)
    with pytest.raises(IndexError):
        final_turn.final_turn(_BASE, p, mem, np.empty(0))
    tp = twin.pack_turn_params(p)
    tm = np.zeros(twin.turn_mem_size(tp))
    arr = _array(_BASE)
    assert twin.turn_solve_start(arr, tp, 7.5, 0.1, -3.7, -3.7, tm) == 0
    assert twin.turn_refs(arr, tp, tm, np.empty(0), np.empty(0)) == 1


def test_heading_command_is_numpys_interp() -> None:
    """``heading_command_twin`` against ``np.interp`` (FinalTurn.heading_command_rad) at
    200,000 times: inside, at and between the nodes, outside both ends, +-inf and NaN, on
    node tables of 2 to 60 nodes with steep and flat stretches."""
    rng = np.random.default_rng(33)
    for trial in range(400):
        n = int(rng.integers(2, 61))
        times = np.cumsum(np.concatenate([[0.0], 10.0 ** rng.uniform(-9, 2, n - 1)]))
        psi = np.cumsum(rng.normal(0.0, 1.0, n) * (rng.random(n) < 0.8))
        if trial % 7 == 0:
            psi[rng.integers(0, n)] = 1e300
        plan = np.zeros(idvd_twin.plan_size(n))
        plan[idvd_twin.P_NODES : idvd_twin.P_NODES + n] = times
        plan[idvd_twin.P_NODES + 3 * n : idvd_twin.P_NODES + 4 * n] = psi
        t = np.concatenate(
            [
                rng.uniform(-1.0, times[-1] + 1.0, 400),
                times,
                times[:-1] + np.diff(times) * rng.random(n - 1),
                [-math.inf, math.inf, math.nan, -0.0],
            ]
        )
        expected = np.interp(t, times, psi)
        got = np.array([idvd_twin.heading_command_twin(plan, n, v) for v in t])
        assert _bits(expected) == _bits(got), trial


def test_numbas_hypot_on_floats_is_numpys() -> None:
    """The twin's march takes ``np.hypot`` of two floats, as the Python's ``np.hypot`` on the
    node arrays: equal on 10^6 pairs from 1e-310 to 1e308, with signs, zeros, inf and NaN."""
    rng = np.random.default_rng(35)
    x = rng.choice([-1.0, 1.0], 10**6) * 10.0 ** rng.uniform(-310, 307, 10**6)
    y = rng.choice([-1.0, 1.0], 10**6) * 10.0 ** rng.uniform(-310, 307, 10**6)
    y[::3] = x[::3] * rng.uniform(0.5, 2.0, x[::3].shape)  # comparable magnitudes
    x[:8] = [0.0, -0.0, math.inf, -math.inf, math.nan, 3.0, math.nan, math.inf]
    y[:8] = [-0.0, 0.0, math.nan, 1.0, math.inf, 4.0, 1.0, math.nan]
    assert _bits(np.hypot(x, y)) == _bits(_hypot_of_floats(x, y))


@numba.njit(fastmath=False)
def _hypot_of_floats(x: np.ndarray, y: np.ndarray) -> np.ndarray:  # pragma: no cover
    out = np.empty(x.shape[0])
    for i in range(x.shape[0]):
        out[i] = np.hypot(x[i], y[i])
    return out


def test_pack_turn_params_refuses_a_schedule_too_long() -> None:
    with pytest.raises(TwinUnsupported, match="n_updates"):
        twin.pack_turn_params(GuidanceParams(n_updates=twin.MAX_TWIN_UPDATES + 1))


# -- the twin's source interpreted -------------------------------------------------------------

_CHILD = """
import pickle, sys
sys.path[:0] = [{tests!r}, {unit!r}]
import test_twin_final_turn as t
cases = pickle.load(open({path!r}, "rb"))
total = {{"calls": 0, "fail": 0, "feasible": 0, "converged": 0, "plans": 0}}
for p, events, recorded in cases:
    for k, v in t.replay(p, events, recorded).items():
        total[k] += v
print(total)
"""


@pytest.mark.slow
def test_the_interpreted_twin_is_the_python_too(
    tmp_path: Path, recordings: dict[str, dict[str, Any]]
) -> None:
    """With ``NUMBA_DISABLE_JIT=1`` (the twin's source run by the interpreter, and the
    Python's compiled search too), the recorded calls of the eight drops and 100 random
    problems replay equal bit for bit."""
    cases = [(rec["p"], rec["events"], False) for rec in recordings.values()]
    cases += [(p, ev, False) for p, ev in random_problems(30, 100)]
    path = tmp_path / "cases.pickle"
    path.write_bytes(pickle.dumps(cases))
    script = tmp_path / "child.py"
    tests = Path(__file__).resolve().parents[1]
    script.write_text(_CHILD.format(tests=str(tests), unit=str(tests / "unit"), path=str(path)))
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    done = subprocess.run(
        [sys.executable, str(script)], env=env, capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr[-3000:]
    total = eval(done.stdout.strip().splitlines()[-1])
    assert total["plans"] > 100 and total["calls"] > 2000


@numba.njit(fastmath=False)
def _fly_turn_in_slices(
    states: np.ndarray, lp: np.ndarray, lm: np.ndarray, offsets: np.ndarray, refs: np.ndarray
) -> int:  # pragma: no cover - compiled
    """The turn flown from compiled code as the pattern's twin flies it: its parameters and
    memory slices of larger arrays, a start, then per state the due tests, the update and
    the headings."""
    tp = lp[3:]
    tm = lm[2 : 2 + twin.turn_mem_size(tp)]
    w = states[0, 6]  # W < 0 here, so planning_wind_mps(s) is W
    if twin.turn_solve_start(states[0], tp, 7.5, 0.1, w, w, tm):
        return -1
    for k in range(1, states.shape[0]):
        s = states[k]
        if twin.turn_exit_due(s, tm):
            return k
        if twin.turn_update_due(s, tm) and twin.turn_update(s, tp, 0.1, s[6], s[6], tm):
            return -1
        if twin.turn_refs(s, tp, tm, offsets, refs[k]):
            return -1
    return states.shape[0]


def test_the_twin_runs_inside_compiled_code_on_slices() -> None:
    """Called from another compiled function with ``tp`` and ``tm`` slices of larger arrays
    (as the pattern's twin will), the turn flies as the Python along a straight glide from
    the TIP: the same headings at every step and the same handover step."""
    p = GuidanceParams(n_updates=3)
    tp = twin.pack_turn_params(p)
    lp = np.concatenate([np.full(3, np.nan), tp])
    lm = np.full(2 + twin.turn_mem_size(tp) + 4, np.nan)
    offsets = np.arange(1, 21) * 0.1
    states = []
    s = _BASE
    for _ in range(400):
        states.append(_array(s))
        s = dataclasses.replace(
            s,
            time_s=s.time_s + 0.1,
            x_m=s.x_m + 0.1 * (s.Vh_mps * math.cos(s.psi_rad) - s.W_mps),
            y_m=s.y_m + 0.1 * s.Vh_mps * math.sin(s.psi_rad),
            z_m=s.z_m + 0.1 * s.Vv_mps,
            psi_rad=s.psi_rad - 0.01,
            W_mps=s.W_mps - 0.003,
        )
    refs = np.full((len(states), offsets.size), np.nan)
    done = _fly_turn_in_slices(np.array(states), lp, lm, offsets, refs)
    mem = final_turn.start(_state(tuple(states[0])), p, 7.5, 0.1)
    k = 1
    while not final_turn.exit_due(st := _state(tuple(states[k])), mem):
        if final_turn.update_due(st, mem):
            mem = final_turn.update(st, p, mem, 0.1)
        _same(f"refs at step {k}", final_turn.final_turn(st, p, mem, offsets), refs[k])
        k += 1
    assert done == k > 100
    compare_memory(mem, tp, lm[2 : 2 + twin.turn_mem_size(tp)])
    assert not mem.update_times_s  # all three updates flown
