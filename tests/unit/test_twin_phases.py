"""The compiled twins of the pattern's optional phases, the constant-rate final turn, the
shared helpers, the target frame and the ``spiral`` and ``unguided`` laws
(dropsim/gnc/guidance/twins/: common, frame_state, phases, spiral, unguided) give the
Python's floats bit for bit (the twin contract of issue 29: no tolerance).

Inputs: what the Python functions and laws saw on real drops (recorded while flying drops
sampled from shipped scenarios: the paper's Monte Carlo, the own 1500 m drop, the heavy-cargo
and paraglider vehicles, winds above the airspeed so that the backing approach and min-miss
engage; laws slegers2011, constant_rate_turn, spiral, unguided), plus random states and
estimates over wide ranges and edge values (sink rate 0, headings at +-pi, NaN). The same
twins run by the interpreter (``NUMBA_DISABLE_JIT=1``, in a subprocess) must give the same
bits as compiled.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numba
import numpy as np
import pytest
from _support import ROOT, SUPPORT
from _support import twin_phases as tp

from dropsim.errors import ParameterError
from dropsim.frames import wrap_angle
from dropsim.gnc.guidance import (
    GuidanceParams,
    backing,
    common,
    final_approach,
    min_miss,
    pattern,
)
from dropsim.gnc.guidance import spiral as spiral_law
from dropsim.gnc.guidance.base import Phase, TargetFrameState, mirrored, target_state
from dropsim.gnc.guidance.constant_rate_turn import ConstantRateTurn
from dropsim.gnc.guidance.frame import FrameMemory
from dropsim.gnc.guidance.spiral import Spiral
from dropsim.gnc.guidance.twins import common as tcommon
from dropsim.gnc.guidance.twins import phases as tphases
from dropsim.gnc.guidance.twins.frame_state import estimate_array, state_array
from dropsim.gnc.guidance.twins.layout import (
    EVENT_CODES,
    MAX_EVENTS,
    N_EST,
    N_OUT,
    N_S,
    O_BRAKE,
    O_FAIL,
    O_FRAME,
    O_FREEZE,
    O_N_EVENTS,
    O_PHASE,
)
from dropsim.gnc.guidance.unguided import Unguided
from dropsim.gnc.navigation import Estimate
from dropsim.io.scenario_reader import load_scenario, parse_scenario, read_scenario_data
from dropsim.scenario import Scenario
from dropsim.sim import DropConfig, simulate_drop
from dropsim.truth.wind import RampWind

SCENARIOS = ROOT / "scenarios"
PAPER = SCENARIOS / "slegers2011_montecarlo.yaml"
OWN = SCENARIOS / "own_drop_1500m.yaml"
TOGLIA = SCENARIOS / "toglia2010_paraglider_montecarlo.yaml"
HEAVY = "../vehicles/heavy_cargo_1555kg.yaml"  # relative to scenarios/
OPTIONS = {"strong_wind_approach": "backing", "unreachable_target": "min_miss"}
# Every state function is checked on at most this many recorded states (evenly spaced in
# the recording), and on this many random ones.
N_RECORDED_STATES = 2500
N_RANDOM_STATES = 1500


# -- bits ---------------------------------------------------------------------------------------


def _bits(a: Any) -> np.ndarray:
    """The float64 bit patterns of ``a``, every NaN as the one quiet NaN (a NaN's payload is
    not a result of the flight software)."""
    x = np.array(a, dtype=np.float64)
    x[np.isnan(x)] = np.nan
    return x.view(np.int64)


def assert_same_bits(name: str, got: Any, want: Any) -> None:
    g, w = _bits(got), _bits(want)
    assert g.shape == w.shape, f"{name}: shape {g.shape} != {w.shape}"
    bad = np.argwhere(g != w)
    assert bad.size == 0, (
        f"{name}: {len(bad)} of {g.size} differ; first at {tuple(bad[0])}: "
        f"twin {np.asarray(got, dtype=float)[tuple(bad[0])]!r}, "
        f"Python {np.asarray(want, dtype=float)[tuple(bad[0])]!r}"
    )


# -- recording what the Python sees on real drops ------------------------------------------------


@dataclasses.dataclass
class Records:
    states: list[TargetFrameState] = dataclasses.field(default_factory=list)
    give_up: list[tuple[TargetFrameState, float | None]] = dataclasses.field(default_factory=list)
    crt: list[tuple[TargetFrameState, tuple[float, ...], tuple[float, ...], np.ndarray]] = (
        dataclasses.field(default_factory=list)
    )
    crt_start: list[tuple[TargetFrameState, float]] = dataclasses.field(default_factory=list)
    est: list[tuple[Estimate, float, float, float]] = dataclasses.field(default_factory=list)
    laws: dict[str, list[tuple[Any, Any, list[Estimate]]]] = dataclasses.field(
        default_factory=lambda: {"spiral": [], "unguided": []}
    )
    phases_seen: set[str] = dataclasses.field(default_factory=set)
    wind_over_airspeed: list[float] = dataclasses.field(default_factory=list)

    def phase_law(self, law: pattern.PatternLaw, s: TargetFrameState) -> None:
        self.states.append(s)
        self.phases_seen.add(law.phase.value)
        self.wind_over_airspeed.append(-s.W_mps / s.Vh_mps)

    def turn(self, law: ConstantRateTurn, s: TargetFrameState) -> None:
        p = law.params
        memory = (law._t0, law._psi0, law._rate, law._duration)
        params = (p.turn_radius_m, p.entry_lead_time_s, p.entry_lead_gain)
        self.crt.append((s, memory, params, law._offsets))

    def turn_start(self, law: ConstantRateTurn, s: TargetFrameState) -> None:
        self.crt_start.append((s, law.params.turn_radius_m))

    def frame(
        self, est: Estimate, *, target_north_m: float, target_east_m: float, chi_rad: float
    ) -> None:
        self.est.append((est, target_north_m, target_east_m, chi_rad))

    def law_update(self, name: str, law: Any, est: Estimate) -> None:
        """One update of a law: a new run when the law object is another one."""
        runs = self.laws[name]
        if not runs or runs[-1][1] is not law:
            runs.append((law.params, law, []))
        runs[-1][2].append(est)


def _variant(path: Path, *, wind_scale: float = 1.0, parafoil: str | None = None) -> Scenario:
    """A shipped scenario with its winds (nominal, prior, dispersed speeds) scaled and,
    optionally, another vehicle."""
    data, text = read_scenario_data(path)
    wind = data["wind"]
    if wind["model"] == "ramp":
        wind["speed_mps"] *= wind_scale
        speed = data.get("dispersions", {}).get("wind", {}).get("speed_mps")
        if speed is not None:
            speed["mean"] *= wind_scale
        if data.get("prior", {}).get("wind") is not None:
            data["prior"]["wind"]["speed_mps"] *= wind_scale
    else:
        for row in wind["table"]:
            row["speed_mps"] *= wind_scale
    if parafoil is not None:
        data["parafoil"] = parafoil
    return parse_scenario(data, path=path, text=text)


def _with_law(sc: Scenario, law: str) -> Scenario:
    return sc if law == "slegers2011" else sc.with_guidance_law(law)


def _config(sc: Scenario, index: int, law: str, options: bool) -> tuple[DropConfig, Any]:
    drop = _with_law(sc, law).sample(sc.campaign.root_seed, index)
    cfg = drop.config
    if options:
        cfg = dataclasses.replace(cfg, guidance=dataclasses.replace(cfg.guidance, **OPTIONS))
    return cfg, drop.rng


def _min_miss_config() -> DropConfig:
    """tests/integration/test_drop.py's out-of-reach drop: 10 m/s (1.5 Vh) from 700 m, 500 m
    upwind, the prior wind the true one, with both options."""
    return DropConfig(
        release_altitude_m=700.0,
        release_north_m=-500.0,
        wind=RampWind(speed_mps=10.0, towards_rad=0.0),
        prior_wind_ned_mps=(10.0, 0.0),
        guidance=GuidanceParams(**OPTIONS),
    )


def _drops() -> Iterator[tuple[DropConfig, np.random.Generator]]:
    paper = load_scenario(PAPER)
    strong_paper = _variant(PAPER, wind_scale=1.7)  # W about 8 m/s, 1.2 Vh
    own_strong = _variant(OWN, wind_scale=1.4)  # 12.6 m/s aloft
    heavy = _variant(OWN, wind_scale=2.2, parafoil=HEAVY)
    toglia_strong = _variant(TOGLIA, wind_scale=2.5)
    for law in ("slegers2011", "constant_rate_turn"):
        yield _config(paper, 73, law, True)  # W = 1.2 Vh: the TIP behind, backing
        yield _config(paper, 0, law, False)
        yield _config(strong_paper, 4, law, True)
        yield _config(own_strong, 1, law, True)
        yield _config(heavy, 2, law, True)
        yield _config(toglia_strong, 3, law, True)
    yield _config(load_scenario(OWN), 0, "constant_rate_turn", False)
    yield _config(load_scenario(TOGLIA), 0, "constant_rate_turn", False)
    yield _min_miss_config(), np.random.default_rng(0)
    for sc in (paper, strong_paper, load_scenario(OWN), own_strong, heavy, toglia_strong):
        yield _config(sc, 5, "spiral", False)
    yield _config(paper, 73, "spiral", False)
    yield _config(toglia_strong, 6, "unguided", False)
    yield _config(paper, 7, "unguided", False)


def _wrap(mp: pytest.MonkeyPatch, owner: Any, name: str, before: Callable[..., None]) -> None:
    """Make ``owner.name`` call ``before`` with its arguments first."""
    original = getattr(owner, name)

    def wrapper(*args: Any, **kwargs: Any) -> Any:
        before(*args, **kwargs)
        return original(*args, **kwargs)

    mp.setattr(owner, name, wrapper)


def _record_drops(mp: pytest.MonkeyPatch) -> Records:
    rec = Records()
    _wrap(mp, pattern.PatternLaw, "_phase_law", rec.phase_law)
    _wrap(mp, min_miss, "give_up", lambda s, mem: rec.give_up.append((s, mem.unreachable_since_s)))
    _wrap(mp, backing, "backing_due", lambda s, p, past_tip: rec.states.append(s))
    _wrap(mp, backing, "backing_approach", lambda s, side, dt: rec.states.append(s))
    _wrap(mp, ConstantRateTurn, "final_turn_refs", rec.turn)
    _wrap(mp, ConstantRateTurn, "final_turn_done", rec.turn)
    _wrap(mp, ConstantRateTurn, "start_final_turn", rec.turn_start)
    _wrap(mp, pattern, "target_state", rec.frame)
    _wrap(mp, spiral_law, "target_state", rec.frame)
    _wrap(mp, Spiral, "update", functools.partial(rec.law_update, "spiral"))
    _wrap(mp, Unguided, "update", functools.partial(rec.law_update, "unguided"))
    for cfg, rng in _drops():
        result = simulate_drop(cfg, rng)
        assert result.status == "landed", result.message
    # the law object is kept only to tell drops apart: keep its context instead
    for runs in rec.laws.values():
        runs[:] = [(params, law.context, ests) for params, law, ests in runs]
    return rec


@pytest.fixture(scope="module")
def records() -> Records:
    with pytest.MonkeyPatch.context() as mp:
        return _record_drops(mp)


# -- the inputs ---------------------------------------------------------------------------------

_EDGE_STATES = (
    {"Vv_mps": 0.0},  # backing's ZeroDivisionError
    {"Vv_mps": -0.0},
    {"psi_rad": math.pi},
    {"psi_rad": -math.pi},
    {"z_m": 0.0},
    {"Vh_mps": 0.0},
    {"x_m": 0.0, "y_m": 0.0},
    {"W_mps": math.nan},
    {"psi_rad": math.nan},
    {"Vh_mps": math.inf},
)


def _random_states(rng: np.random.Generator, n: int) -> np.ndarray:
    s = np.empty((n, N_S))
    s[:, 0] = rng.uniform(0.0, 400.0, n)
    s[:, 1] = rng.normal(0.0, 600.0, n)
    s[:, 2] = rng.normal(0.0, 300.0, n)
    s[:, 3] = -rng.uniform(0.0, 1600.0, n)
    s[:, 4] = wrap_angle(rng.uniform(-4.0, 4.0, n))
    s[:, 5] = rng.normal(0.0, 0.3, n)
    s[:, 6] = rng.uniform(-20.0, 8.0, n)
    s[:, 7] = rng.normal(0.0, 4.0, n)
    s[:, 8] = rng.uniform(0.0, 20.0, n)
    s[:, 9] = rng.uniform(0.3, 7.0, n)
    s[:, 10] = rng.integers(0, 2, n)
    # some facing the wind (the backing approach's condition), some in the tiny and huge
    s[: n // 4, 4] = np.where(s[: n // 4, 4] > 0, 1.0, -1.0) * rng.uniform(2.3, math.pi, n // 4)
    s[n // 4 : n // 3, 1:4] *= 10.0 ** rng.uniform(-12.0, 6.0, (n // 3 - n // 4, 1))
    fields = [f.name for f in dataclasses.fields(TargetFrameState)]
    for k, edge in enumerate(_EDGE_STATES):
        for name, value in edge.items():
            s[n - 1 - k, fields.index(name)] = value
    return s


def _random_estimates(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    e = np.empty((n, N_EST))
    e[:, 0] = rng.uniform(0.0, 400.0, n)
    e[:, 1:4] = rng.normal(0.0, 800.0, (n, 3))
    e[:, 4:7] = rng.normal(0.0, 8.0, (n, 3))
    e[:, 7:9] = rng.normal(0.0, 0.4, (n, 2))
    e[:, 9] = rng.uniform(-4.0, 4.0, n)
    e[:, 10:13] = rng.normal(0.0, 0.3, (n, 3))
    e[:, 13:15] = rng.normal(0.0, 8.0, (n, 2))
    e[:, 15] = rng.uniform(0.0, 20.0, n)
    e[:, 16] = rng.uniform(0.0, 7.0, n)
    e[:, 17] = rng.integers(0, 2, n)
    e[-1, 7] = math.inf  # math.sin(inf): the Python raises
    e[-2, 8] = -math.inf
    e[-3, 8] = math.nan
    frame = np.column_stack(
        [rng.normal(0.0, 100.0, n), rng.normal(0.0, 100.0, n), rng.uniform(-4.0, 4.0, n)]
    )
    return e, frame


def _state(row: np.ndarray) -> TargetFrameState:
    v = row.tolist()
    return TargetFrameState(*v[:10], wind_converged=bool(v[10]))


def _estimate(row: np.ndarray) -> Estimate:
    return Estimate(
        time_s=float(row[0]),
        position_ned_m=row[1:4].copy(),
        velocity_ned_mps=row[4:7].copy(),
        euler_rad=row[7:10].copy(),
        rate_body_radps=row[10:13].copy(),
        wind_ned_mps=row[13:15].copy(),
        airspeed_h_mps=float(row[15]),
        sink_rate_mps=float(row[16]),
        wind_converged=bool(row[17]),
    )


def _inputs(rec: Records) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(29)
    recorded = np.array([state_array(s) for s in rec.states])
    pick = np.unique(np.linspace(0, len(recorded) - 1, N_RECORDED_STATES).astype(int))
    inputs = {"states": np.vstack([recorded[pick], _random_states(rng, N_RANDOM_STATES)])}
    # give_up: the recorded calls, and random states with random memories
    gu = np.array([state_array(s) for s, _ in rec.give_up])
    gu_mem = np.array([[0.0, 0.0] if t is None else [1.0, t] for _, t in rec.give_up])
    rs = _random_states(rng, 500)
    rs[:, 3] = -rng.uniform(0.0, 300.0, 500)  # low: t_go short, so gaps are positive too
    rm = np.column_stack([rng.integers(0, 2, 500), rs[:, 0] - rng.uniform(0.0, 8.0, 500)])
    inputs["gu_states"] = np.vstack([gu, rs])
    inputs["gu_mem"] = np.vstack([gu_mem, rm]).astype(float)
    # the constant-rate turn: the recorded calls, and random ones after a random start
    hmax = max(len(off) for *_, off in rec.crt)
    n_crt = len(rec.crt) + 300
    offsets = np.zeros((n_crt, hmax))
    crt_h = np.zeros(n_crt)
    for i, (*_, off) in enumerate(rec.crt):
        offsets[i, : len(off)] = off
        crt_h[i] = len(off)
    offsets[len(rec.crt) :, :10] = tp.OFFSETS_S
    crt_h[len(rec.crt) :] = 10
    rs = _random_states(rng, 300)
    mem = np.column_stack(
        [
            rs[:, 0] - rng.uniform(0.0, 30.0, 300),
            wrap_angle(rng.uniform(-4.0, 4.0, 300)),
            rng.uniform(0.02, 0.5, 300),
            rng.uniform(0.0, 20.0, 300),
        ]
    )
    params = np.column_stack(
        [rng.uniform(10.0, 200.0, 300), rng.uniform(0.0, 10.0, 300), rng.uniform(0.0, 2.0, 300)]
    )
    inputs["crt_states"] = np.vstack([[state_array(s) for s, *_ in rec.crt], rs])
    inputs["crt_mem"] = np.vstack([[m for _, m, _, _ in rec.crt], mem])
    inputs["crt_params"] = np.vstack([[p for _, _, p, _ in rec.crt], params])
    inputs["crt_offsets"] = offsets
    inputs["crt_h"] = crt_h
    starts = [state_array(s) for s, _ in rec.crt_start]
    inputs["crt_start_states"] = np.vstack([starts, _random_states(rng, 300)])
    inputs["crt_start_r"] = np.concatenate(
        [[r for _, r in rec.crt_start], rng.uniform(10.0, 200.0, 300)]
    )
    # target_state: recorded calls (every 7th), random estimates
    est = [(estimate_array(e), (tn, te, chi)) for e, tn, te, chi in rec.est[::7]]
    re, rf = _random_estimates(rng, 1000)
    inputs["est"] = np.vstack([[e for e, _ in est], re])
    inputs["est_frame"] = np.vstack([[f for _, f in est], rf])
    # the laws, replayed over the estimates of each recorded drop
    for name, module in tp.LAWS:
        for d, (params, context, ests) in enumerate(rec.laws[name]):
            lp, lm = module.pack(params, context)  # type: ignore[attr-defined]
            inputs[f"{name}_lp_{d}"] = lp
            inputs[f"{name}_lm_{d}"] = lm
            inputs[f"{name}_est_{d}"] = np.array([estimate_array(e) for e in ests])
            inputs[f"{name}_h_{d}"] = np.array(context.horizon_steps, dtype=float)
    return inputs


# -- the Python reference, in evaluate's layout ---------------------------------------------------

_RAISES = (ArithmeticError, ValueError, ParameterError)


def _or_fail(call: Callable[[], Any], failed: Any) -> Any:
    """``call()``, or ``failed`` where the Python raises (the twin's fail flag)."""
    try:
        return call()
    except _RAISES:
        return failed


def _reference_states(states: np.ndarray) -> dict[str, np.ndarray]:
    n, h = states.shape[0], tp.OFFSETS_S.shape[0]
    objs = [_state(row) for row in states]
    backing_on = (
        GuidanceParams(strong_wind_approach="backing"),
        GuidanceParams(strong_wind_approach="paper"),
    )
    res: dict[str, np.ndarray] = {
        "planning_wind": np.array([common.planning_wind_mps(s) for s in objs]),
        "fa_offset": np.array([final_approach.fa_offset_rad(s) for s in objs]),
        "final_approach": np.array([final_approach.final_approach(s) for s in objs]),
        "line_heading": np.array(
            [[common.line_heading(s, d, o) for d, o in tp.LINES] for s in objs]
        ),
        "follow_line": np.array([[common.follow_line(s, d, o) for d, o in tp.LINES] for s in objs]),
        "reach_gap": np.array([min_miss.reach_gap_m(s) for s in objs]),
        "within_reach_again": np.array([min_miss.within_reach_again(s) for s in objs], float),
        "turn_refs": np.zeros(
            (n, len(tp.TURN_CHANGES_RAD), len(tp.SIDES), len(tp.TURN_RADII_M), h)
        ),
        "backing_due": np.zeros((n, 2, 2)),
        "backing_approach": np.zeros((n, len(tp.SIDES), len(tp.BACKING_DT_S), 3)),
        "min_miss": np.zeros((n, len(tp.TURN_RADII_M), 2 + h)),
    }
    for i, s in enumerate(objs):
        for (a, change), (b, direction), (c, radius) in itertools.product(
            enumerate(tp.TURN_CHANGES_RAD), enumerate(tp.SIDES), enumerate(tp.TURN_RADII_M)
        ):
            psi = s.psi_rad + change
            res["turn_refs"][i, a, b, c] = common.turn_refs(s, psi, direction, radius, tp.OFFSETS_S)
        for (a, p), (b, past) in itertools.product(enumerate(backing_on), enumerate((True, False))):
            due = functools.partial(backing.backing_due, s, p, past_tip=past)
            res["backing_due"][i, a, b] = _or_fail(lambda due=due: float(due()), -1.0)
        for (a, side), (b, dt) in itertools.product(
            enumerate(tp.SIDES), enumerate(tp.BACKING_DT_S)
        ):
            approach = functools.partial(backing.backing_approach, s, side, dt)
            res["backing_approach"][i, a, b] = _or_fail(
                lambda approach=approach: (*approach(), 0), (math.nan, side, 1)
            )
        for a, radius in enumerate(tp.TURN_RADII_M):
            psi = min_miss.min_miss(s, radius, tp.OFFSETS_S)
            if isinstance(psi, float):
                res["min_miss"][i, a, 1] = psi
            else:
                res["min_miss"][i, a, 0] = 1.0
                res["min_miss"][i, a, 2:] = psi
    return res


def _reference_give_up(inputs: dict[str, np.ndarray]) -> np.ndarray:
    out = np.zeros((inputs["gu_states"].shape[0], 3))
    for i, (row, (has, since)) in enumerate(
        zip(inputs["gu_states"], inputs["gu_mem"], strict=True)
    ):
        mem = min_miss.ReachMemory(float(since) if has else None)
        gave_up, new = min_miss.give_up(_state(row), mem)
        t = new.unreachable_since_s
        out[i] = (float(gave_up), 0.0 if t is None else 1.0, 0.0 if t is None else t)
    return out


class _Turn(ConstantRateTurn):
    """The Python turn with its memory set from the inputs (no pattern around it)."""

    def __init__(self, radius: float, lead_time: float, gain: float, offsets: np.ndarray) -> None:
        self.params = dataclasses.replace(
            ConstantRateTurn.Params(),
            turn_radius_m=radius,
            entry_lead_time_s=lead_time,
            entry_lead_gain=gain,
        )
        self._offsets = offsets
        self._plan = None
        self._side = 1
        self._tn = self._te = 0.0
        self._frame = FrameMemory(0.0)


def _reference_turn(inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    k, hmax = inputs["crt_states"].shape[0], inputs["crt_offsets"].shape[1]
    refs = np.zeros((k, hmax + 2))
    for i in range(k):
        offsets = inputs["crt_offsets"][i, : int(inputs["crt_h"][i])].copy()
        law = _Turn(*inputs["crt_params"][i].tolist(), offsets)
        law._t0, law._psi0, law._rate, law._duration = inputs["crt_mem"][i].tolist()
        s = _state(inputs["crt_states"][i])
        try:
            refs[i, 2 : 2 + len(offsets)] = law.final_turn_refs(s)
        except _RAISES:
            refs[i, 0] = 1.0
        refs[i, 1] = float(law.final_turn_done(s))
    starts = inputs["crt_start_states"]
    mem = np.zeros((starts.shape[0], tphases.CRT_MEM_SIZE))
    for i, row in enumerate(starts):
        law = _Turn(float(inputs["crt_start_r"][i]), 6.0, 1.0, tp.OFFSETS_S)
        with np.errstate(all="ignore"):  # the plot's path of an infinite airspeed
            law.start_final_turn(_state(row))
        mem[i] = (law._t0, law._psi0, law._rate, law._duration)
    return {"crt_refs": refs, "crt_start": mem}


def _reference_frames(inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    est = inputs["est"]
    out = np.zeros((est.shape[0], N_S + 1))
    mirror = np.zeros((est.shape[0], N_S))
    for i, (row, (tn, te, chi)) in enumerate(zip(est, inputs["est_frame"], strict=True)):
        try:
            s = target_state(
                _estimate(row),
                target_north_m=float(tn),
                target_east_m=float(te),
                chi_rad=float(chi),
            )
            out[i, :N_S] = state_array(s)
        except _RAISES:
            out[i, N_S] = 1.0
            s = _state(out[i, :N_S])
        mirror[i] = state_array(mirrored(s))
    return {"target_state": out, "mirrored": mirror}


def _reference_laws(rec: Records) -> dict[str, np.ndarray]:
    res: dict[str, np.ndarray] = {}
    for name, _ in tp.LAWS:
        for d, (params, context, ests) in enumerate(rec.laws[name]):
            law = (Spiral if name == "spiral" else Unguided)(params, context)
            refs = np.zeros((len(ests), context.horizon_steps))
            outs = np.zeros((len(ests), N_OUT))
            events = np.zeros((len(ests), MAX_EVENTS, 2))
            for t, est in enumerate(ests):
                try:
                    g = law.update(est)
                except _RAISES:
                    outs[t, O_FAIL] = 1.0
                    break
                refs[t] = g.heading_refs_rad
                outs[t, O_PHASE] = g.phase.code
                outs[t, O_FRAME] = g.frame_heading_rad
                outs[t, O_FREEZE] = float(g.freeze_air_data)
                outs[t, O_BRAKE] = math.nan if g.brake_command is None else g.brake_command
                outs[t, O_N_EVENTS] = len(g.events)
                for k, ev in enumerate(g.events):
                    events[t, k] = (EVENT_CODES.index(ev.name), ev.time_s)
            res[f"{name}_refs_{d}"] = refs
            res[f"{name}_out_{d}"] = outs
            res[f"{name}_events_{d}"] = events
    return res


def _reference(rec: Records, inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    res = _reference_states(inputs["states"])
    res["give_up"] = _reference_give_up(inputs)
    res.update(_reference_turn(inputs))
    res.update(_reference_frames(inputs))
    res.update(_reference_laws(rec))
    return res


def _comparable(res: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """What is compared: a failed turn's references are unspecified (the Python raised)."""
    out = dict(res)
    refs = res["crt_refs"].copy()
    refs[refs[:, 0] != 0.0, 2:] = 0.0
    out["crt_refs"] = refs
    return out


@pytest.fixture(scope="module")
def inputs(records: Records) -> dict[str, np.ndarray]:
    return _inputs(records)


@pytest.fixture(scope="module")
def compiled(inputs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    return tp.evaluate(inputs)


# -- the tests -----------------------------------------------------------------------------------


def test_the_recorded_drops_reach_the_phases_the_twins_cover(records: Records) -> None:
    """The recording is worth its name: the drops flew the backing approach and min-miss,
    with winds above the airspeed, through constant-rate final turns, and the spiral law
    through all three of its phases."""
    assert {"backing_approach", "min_miss", "final_turn", "final_approach"} <= records.phases_seen
    assert max(records.wind_over_airspeed) > 1.2
    assert any(since is not None for _, since in records.give_up)
    assert len(records.crt) > 100 and len(records.crt_start) >= 5
    assert len(records.laws["spiral"]) == 7 and len(records.laws["unguided"]) == 2


def test_the_twins_give_the_pythons_bits(
    records: Records, inputs: dict[str, np.ndarray], compiled: dict[str, np.ndarray]
) -> None:
    """Every twin, compiled, against its Python source on the recorded and random inputs."""
    want = _comparable(_reference(records, inputs))
    got = _comparable(compiled)
    assert sorted(got) == sorted(want)
    for key in sorted(want):
        assert_same_bits(key, got[key], want[key])


def test_the_spiral_replays_fly_all_its_phases_and_fail_nowhere(
    compiled: dict[str, np.ndarray],
) -> None:
    """The spiral replays (compared above) reached the spiral and the final approach, with
    their events, and no twin update reported a failure."""
    outs = [v for k, v in compiled.items() if k.startswith("spiral_out_")]
    codes = {int(c) for o in outs for c in o[:, O_PHASE]}
    assert {Phase.HOMING.code, Phase.ENERGY_MANAGEMENT.code, Phase.FINAL_APPROACH.code} <= codes
    assert all(not o[:, O_FAIL].any() for o in outs)
    assert sum(int(o[:, O_N_EVENTS].sum()) for o in outs) >= 2 * len(outs) - 1
    unguided = [v for k, v in compiled.items() if k.startswith("unguided_out_")]
    assert all((o[:, O_BRAKE] == 0.0).all() for o in unguided)


def test_the_interpreted_twins_give_the_compiled_bits(
    tmp_path: Path, inputs: dict[str, np.ndarray], compiled: dict[str, np.ndarray]
) -> None:
    """The same twins run by the interpreter (NUMBA_DISABLE_JIT=1, the same source) give the
    compiled floats bit for bit: numba compiles the arithmetic as written."""
    src, dst = tmp_path / "inputs.npz", tmp_path / "outputs.npz"
    np.savez(src, **inputs)
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    subprocess.run(
        [sys.executable, str(SUPPORT / "twin_phases.py"), str(src), str(dst)],
        env=env,
        check=True,
        capture_output=True,
        text=True,
    )
    with np.load(dst) as data:
        interpreted = {key: data[key] for key in data.files}
    assert sorted(interpreted) == sorted(compiled)
    for key in sorted(compiled):
        assert_same_bits(key, interpreted[key], compiled[key])


# -- the builtins the twins replace ----------------------------------------------------------------


@numba.njit(cache=True)
def _scalars(a: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    for i in range(a.shape[0]):
        out[i, 0] = tcommon.wrap_angle(a[i, 0])
        out[i, 1] = tcommon.py_min(a[i, 0], a[i, 1])
        out[i, 2] = tcommon.py_max(a[i, 0], a[i, 1])
        out[i, 3] = math.atan2(a[i, 0], a[i, 1])
        out[i, 4] = tcommon.py_round(a[i, 0]) if math.isfinite(a[i, 0]) else a[i, 0]
        out[i, 5] = tcommon.np_minimum(a[i, 0], a[i, 1])


def test_the_scalar_builtins_are_pythons() -> None:
    """wrap_angle (Python's float %), min / max of two floats with NaN, atan2 (CPython's
    special cases), round() (ties to even, no -0) and np.minimum, compiled, against
    Python on 2e5 pairs incl. halves, signed zeros, infinities and NaN."""
    rng = np.random.default_rng(4)
    n = 200_000
    a = rng.normal(0.0, 10.0, (n, 2)) * 10.0 ** rng.integers(-3, 4, (n, 2))
    a[: n // 10] = np.round(a[: n // 10] * 2.0) / 2.0  # halves: round()'s ties
    special = [0.0, -0.0, 0.5, -0.5, 2.5, 0.49999999999999994, math.inf, -math.inf, math.nan]
    a[-5000:] = rng.choice(special, (5000, 2))
    out = np.empty((n, 6))
    _scalars(a, out)
    want = np.empty((n, 6))
    for i, (x, y) in enumerate(a.tolist()):
        want[i, 0] = wrap_angle(x)
        want[i, 1] = min(x, y)
        want[i, 2] = max(x, y)
        want[i, 3] = math.atan2(x, y)
        want[i, 4] = round(x) if math.isfinite(x) else x
        want[i, 5] = np.minimum(x, y)
    for k, name in enumerate(("wrap_angle", "min", "max", "atan2", "round", "np.minimum")):
        assert_same_bits(name, out[:, k], want[:, k])
