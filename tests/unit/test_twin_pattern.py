"""The compiled twins of the pattern laws (dropsim/gnc/guidance/twins/pattern.py and the
modules it calls) against the Python laws, bit for bit.

The twin contract (dropsim/gnc/guidance/twins/__init__.py): fed the estimates the Python law
was given, the twin returns the same heading references (the same bits), phase, frame
heading, freeze flag and events (names and times, in order) at every sample, and fails
exactly where the Python raises. The estimates are recorded from real drops of the shipped
scenarios and vehicles with every option of the pattern (tests/_support/twin_pattern_drops.py),
and random ones; the same comparison runs with numba's JIT off (the twins' source run by the
interpreter). No tolerance anywhere: the compiled drop must reproduce the Python loop's
tables exactly.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _support import ROOT
from _support.twin_pattern_drops import CASES, random_recording, replay, run

from dropsim.gnc import analytic
from dropsim.gnc.forecast import WindForecast
from dropsim.gnc.guidance import GuidanceParams
from dropsim.gnc.guidance.base import GuidanceContext
from dropsim.gnc.guidance.slegers2011 import Slegers2011
from dropsim.gnc.guidance.twins import analytic as analytic_twin
from dropsim.gnc.guidance.twins import drift as drift_twin
from dropsim.gnc.guidance.twins.dispatch import twin_for
from dropsim.gnc.guidance.twins.energy_management import EM_LEGS
from dropsim.gnc.guidance.twins.layout import TwinUnsupported

#: What each recorded case is there for: phases, events and sides it must fly (so that a
#: change of the scenarios that loses an option shows here, not as a test that tests less).
PURPOSE: dict[str, tuple[set[str], set[str], set[int]]] = {
    "paper_0": ({"energy_management", "homing", "final_turn", "final_approach"}, {"tip"}, {1}),
    "paper_1_right": ({"final_turn"}, {"tip"}, {-1}),
    "paper_18_best": ({"final_turn"}, {"tip"}, {1, -1}),
    "paper_3_best_estimate": ({"final_approach"}, {"fa_start"}, {1}),
    "paper_73_strong_wind": ({"final_turn"}, {"tip"}, {1}),
    "paper_73_backing": ({"backing_approach"}, {"em_exit", "fa_start"}, {1}),
    "constant_rate_turn_4": ({"final_turn", "final_approach"}, {"tip", "fa_start"}, {1}),
    "adaptive_0": ({"final_turn"}, {"tip"}, {1}),
    "adaptive_5_right": ({"final_turn"}, {"tip"}, {-1}),
    "own_drop_0": ({"final_turn"}, {"tip"}, {1}),
    "own_drop_1_forecast_best": ({"final_turn"}, {"tip"}, {1}),
    "own_drop_2_forecast_right_estimate": ({"final_turn"}, {"tip"}, {-1}),
    "fig7_tip_start": ({"final_turn", "final_approach"}, {"tip", "fa_start"}, {1}),
    "toglia": ({"energy_management", "final_turn"}, {"em_exit", "tip"}, {1}),
    "heavy_cargo": ({"homing", "final_turn"}, {"em_skipped", "tip"}, {1}),
    "min_miss_across": ({"min_miss"}, {"unreachable", "em_exit"}, {1}),
    "min_miss_resumed_best": ({"min_miss", "final_turn"}, {"unreachable", "tip"}, {1}),
    "min_miss_from_backing": ({"backing_approach", "min_miss"}, {"fa_start", "unreachable"}, {1}),
    "em_skipped_best": ({"homing", "final_turn"}, {"em_skipped", "tip"}, {-1}),
}

#: Random sequences (tests/_support/twin_pattern_drops.random_recording): two of each law.
N_RANDOM = 12


def test_every_case_has_its_purpose() -> None:
    assert set(PURPOSE) == set(CASES)


@pytest.mark.parametrize("name", sorted(CASES))
def test_the_twin_flies_the_recorded_drop_as_the_python(name: str, tmp_path: Path) -> None:
    """Every sample of the drop: the same references (bits), phase, frame heading, freeze
    flag and events; and the drop flies what the case is there for."""
    summary = run(name, tmp_path)
    assert summary["status"] == "landed"
    assert summary["samples"] > 40
    assert summary["mismatch"] is None
    phases, events, sides = PURPOSE[name]
    assert phases <= set(summary["phases"])
    assert events <= set(summary["events"])
    assert set(summary["sides"]) == sides


def test_the_twin_follows_random_estimates_and_fails_where_the_python_raises() -> None:
    """Random estimates (jumps, wind convergence lost and regained, now and then an airspeed
    or sink rate the pattern's equations refuse) for each law and option set: equal outputs
    up to the sample where the Python raises, and there the twin reports a failure."""
    summaries = [replay(random_recording(k)) for k in range(N_RANDOM)]
    assert [s["mismatch"] for s in summaries] == [None] * N_RANDOM
    assert any(s["status"].startswith("raised") for s in summaries)
    assert any(s["status"] == "ended" for s in summaries)
    seen = set().union(*(s["phases"] for s in summaries))
    assert {"energy_management", "homing", "final_turn", "final_approach", "min_miss"} <= seen


def test_the_interpreted_twin_is_the_compiled_one(tmp_path: Path) -> None:
    """The same replays with numba's JIT off (NUMBA_DISABLE_JIT=1: the twins' source run by
    the interpreter, and the drops flown by the Python loop with its own kernels
    interpreted): equal to the Python laws too, and the same summaries as compiled."""
    names = [*sorted(CASES), *(f"random_{k}" for k in range(N_RANDOM))]
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    done = subprocess.run(
        [sys.executable, "-m", "_support.twin_pattern_drops", str(tmp_path), *names],
        cwd=ROOT / "tests",
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    interpreted = json.loads(done.stdout)
    assert [interpreted[n]["mismatch"] for n in names] == [None] * len(names)
    compiled = {n: run(n, tmp_path) for n in sorted(CASES)}
    compiled |= {f"random_{k}": replay(random_recording(k)) for k in range(N_RANDOM)}
    assert interpreted == compiled


# -- the pieces, on random inputs ---------------------------------------------------------------


def _awkward(rng: np.random.Generator, n: int) -> np.ndarray:
    """Floats of every size and sign, with zeros, infinities and NaN."""
    x = rng.normal(0.0, 10.0, n)
    x[n // 4 : n // 2] *= 10.0 ** rng.integers(-320, 290, n // 2 - n // 4)
    x[:10] = [0.0, -0.0, math.inf, -math.inf, math.nan, 1e308, 1.3e154, 5e-324, 1e154, 2e154]
    x[10:20] = -x[:10]
    return x


def _same(a: object, b: object) -> bool:
    """The same float64 bits (NaN included)."""
    return np.asarray(a, dtype=np.float64).tobytes() == np.asarray(b, dtype=np.float64).tobytes()


def _squared(v: float) -> float | None:
    try:
        return v**2
    except OverflowError:
        return None


def test_py_pow_is_cpythons_square() -> None:
    """``x ** 2`` is the C library's pow, not ``x * x`` (they differ in ~0.1 % of inputs),
    and raises on overflow: the twin's py_pow matches both, on 200,000 values."""
    x = _awkward(np.random.default_rng(7), 200_000)
    differ = 0
    for v in x.tolist():
        got, over = analytic_twin.py_pow(v, 2.0)  # a run-time exponent
        want = _squared(v)
        assert over == (want is None)
        if want is not None:
            assert _same(got, want)
            differ += got != v * v
    assert differ > 0  # the case this helper exists for is in the sample


def test_complex_division_is_cpythons() -> None:
    """Smith's division as CPython does it, on 200,000 random quotients."""
    rng = np.random.default_rng(8)
    a = rng.normal(0.0, 5.0, (200_000, 2)) * 10.0 ** rng.integers(-5, 5, (200_000, 1))
    b = rng.normal(0.0, 5.0, (200_000, 2)) * 10.0 ** rng.integers(-5, 5, (200_000, 1))
    for (ar, ai), (br, bi) in zip(a.tolist(), b.tolist(), strict=True):
        q = complex(ar, ai) / complex(br, bi)
        assert drift_twin._c_quot(ar, ai, br, bi) == (q.real, q.imag)


def test_forecast_lookups_are_the_python_ones() -> None:
    """``np.interp`` (and the band means) of random profiles of 1 to 6 rows at random
    altitudes: below, above, on the rows, NaN, bands of no width or reversed."""
    rng = np.random.default_rng(9)
    for _ in range(300):
        n = int(rng.integers(1, 7))
        fc = WindForecast(
            altitude_m=np.cumsum(rng.uniform(1.0, 400.0, n)) - 50.0,
            north_mps=rng.normal(0.0, 6.0, n),
            east_mps=rng.normal(0.0, 6.0, n),
        )
        packed = drift_twin.pack_forecast(fc)
        probes = [*rng.uniform(-200.0, 2000.0, 6).tolist(), *fc.altitude_m.tolist(), math.nan]
        for h in probes:
            assert _same(drift_twin.at_ned_mps(packed, h), fc.at_ned_mps(h))
        for lo, hi in [(probes[0], probes[1]), (probes[2], probes[2]), (probes[-2], probes[3])]:
            assert _same(drift_twin.mean_ned_mps(packed, lo, hi), fc.mean_ned_mps(lo, hi))


@pytest.mark.parametrize("name", ["dswitch_m", "approach_time_s", "zstart_m"])
def test_the_analytic_equations_and_their_refusals(name: str) -> None:
    """Eq. (7), (8), (9) on random arguments, a fifth of them out of range (Vh - W <= 0,
    zero or negative speeds, NaN, infinity): the same value where the Python returns, a
    failure exactly where it raises."""
    rng = np.random.default_rng(10)
    python, twin = getattr(analytic, name), getattr(analytic_twin, name)
    for _ in range(20_000):
        args = [
            rng.normal(6.6, 2.0),
            rng.normal(3.5, 1.0),
            rng.normal(-3.0, 6.0),
            rng.uniform(10.0, 60.0),
            rng.normal(-200.0, 400.0),
            rng.normal(-300.0, 300.0) if name != "zstart_m" else rng.normal(7.0, 5.0),
        ]
        if rng.random() < 0.2:
            args[int(rng.integers(6))] = rng.choice([0.0, -1.0, math.nan, math.inf, 1e300])
        args = [float(a) for a in args]  # the law's are Python floats (numpy's ** differs)
        value, fail = twin(*args)
        try:
            want = python(*args)
        except (ValueError, ArithmeticError):
            assert fail
            continue
        assert not fail
        assert _same(value, want)


# -- what has no twin ---------------------------------------------------------------------------


def test_plug_in_laws_and_refused_options_have_no_twin() -> None:
    """A subclass of a built-in law is a plug-in law (its overrides are not in the twin); a
    forecast drift model without a forecast is refused by the law itself."""

    class Tweaked(Slegers2011):
        pass

    context = GuidanceContext()
    with pytest.raises(TwinUnsupported):
        twin_for(Tweaked, GuidanceParams(), context)
    with pytest.raises(TwinUnsupported):
        twin_for(Slegers2011, GuidanceParams(drift_model="forecast"), context)
    code, lp, lm = twin_for(Slegers2011, GuidanceParams(), context)
    assert lp.dtype == lm.dtype == np.float64
    with_forecast = dataclasses.replace(
        context,
        forecast=WindForecast(np.array([0.0, 100.0]), np.array([1.0, 2.0]), np.zeros(2)),
    )
    assert twin_for(Slegers2011, GuidanceParams(drift_model="forecast"), with_forecast)[0] == code


def test_em_legs_are_the_pythons() -> None:
    from typing import get_args

    from dropsim.gnc.guidance.energy_management import EmLeg

    assert set(EM_LEGS) == set(get_args(EmLeg))
