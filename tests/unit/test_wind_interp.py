"""The plant's wind and density lookups give the floats of ``np.interp`` bit for bit; a
drop's gust realisation is the same as before.

``dynamics._propagate_kernel`` looks the tables up inline, each search started from the
previous stage's segment, one search for the wind's north and east. The results must be
exactly those of the plant before (a binary search per value, ``_reference_interp`` below,
numba's ``np.interp`` branch for branch), because the committed campaigns are compared bit
for bit: equality here, no tolerance. The old kernel is kept below as the reference.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numba
import numpy as np
import pytest
from _support import ROOT
from _support.plant_cases import brake_steps, release_state, tables

from dropsim import _fixed_order
from dropsim.truth import dynamics
from dropsim.truth.dynamics import N_STATES, Plant
from dropsim.truth.parafoil import parafoil_by_name
from dropsim.truth.wind import DRYDEN_CEILING_M, DRYDEN_FLOOR_M, DrydenGusts


@numba.njit(cache=False)
def _reference_interp(x: float, xp: np.ndarray, fp: np.ndarray) -> float:
    """The plant's lookup before (dropsim 50606a9): numba's np.interp for one point."""
    n = xp.shape[0]
    if n == 1:
        return float(fp[0])
    if math.isnan(x):
        return x
    if x > xp[n - 1]:
        return float(fp[n - 1])
    if x < xp[0]:
        return float(fp[0])
    lo = 0
    hi = n
    while lo < hi:
        mid = lo + ((hi - lo) >> 1)
        if x >= xp[mid]:
            lo = mid + 1
        else:
            hi = mid
    j = lo - 1
    if j == n - 1 or xp[j] == x:
        return float(fp[j])
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    res: float = slope * (x - xp[j]) + fp[j]
    if math.isnan(res):
        res = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(res) and fp[j] == fp[j + 1]:
            res = fp[j]
    return res


@numba.njit(cache=False)
def _numba_np_interp(x: float, xp: np.ndarray, fp: np.ndarray) -> float:
    return np.interp(x, xp, fp)


@numba.njit(cache=False)
def _reference_stage(x, da, ds, alt, wnt, wet, ralt, rhot, P, out):
    h = -x[2]
    rho = _reference_interp(h, ralt, rhot)
    wn, we = _reference_interp(h, alt, wnt), _reference_interp(h, alt, wet)
    dynamics._rhs_kernel(x, da, ds, wn, we, rho, P, out)


@numba.njit(cache=False)
def _reference_propagate(x0, da_steps, ds, n_steps, dt, alt, wnt, wet, ralt, rhot, P, out):
    """The plant's RK4 loop before (dropsim 50606a9), operation for operation."""
    n = x0.shape[0]
    k1, k2, k3, k4, xs = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    x = x0.copy()
    out[0, :] = x
    for step in range(n_steps):
        da = da_steps[step]
        _reference_stage(x, da, ds, alt, wnt, wet, ralt, rhot, P, k1)
        for i in range(n):
            xs[i] = x[i] + 0.5 * dt * k1[i]
        _reference_stage(xs, da, ds, alt, wnt, wet, ralt, rhot, P, k2)
        for i in range(n):
            xs[i] = x[i] + 0.5 * dt * k2[i]
        _reference_stage(xs, da, ds, alt, wnt, wet, ralt, rhot, P, k3)
        for i in range(n):
            xs[i] = x[i] + dt * k3[i]
        _reference_stage(xs, da, ds, alt, wnt, wet, ralt, rhot, P, k4)
        for i in range(n):
            x[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        out[step + 1, :] = x
        if x[2] >= 0.0:
            return step + 1
    return n_steps


def _bits(v: float) -> str:
    """A float's identity: its hex form (so -0.0 is not 0.0), any NaN as 'nan'."""
    return "nan" if math.isnan(v) else float(v).hex()


def _edge_tables() -> list[tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(20110336)
    big = 1e308
    return [
        (np.array([0.0]), np.array([4.75])),
        (np.array([0.0, 212.5]), np.array([6.1, 4.75])),
        (np.array([-3.0, 0.0, 1.0, 2.5, 7.0]), np.array([1.0, -2.0, 0.3, 0.3, -0.0])),
        (np.array([0.0, 1.0, 2.0, 3.0]), np.array([1.0, 1.0, 1.0, 1.0])),
        (np.cumsum(rng.uniform(0.1, 30.0, 700)), rng.normal(0.0, 3.0, 700)),
        (np.arange(3001.0), rng.normal(0.0, 2.0, 3001)),  # a gust table's 1 m nodes
        # overflows, where the value from the left is NaN and the retry from the right decides
        (np.array([-big, big]), np.array([big, big])),
        (np.array([-big, big]), np.array([-big, big])),
        (np.array([0.0, 1e-300, 1.0]), np.array([-big, big, 0.0])),
    ]


def _points(xp: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Nodes, their float neighbours, midpoints, beyond both ends, +-0, +-inf, random."""
    mids = xp[:-1] + np.diff(xp) / 3.0 if xp.size > 1 else xp  # (inf where the gap overflows)
    special = [0.0, -0.0, math.inf, -math.inf, -1e3, 1e6, xp[0] - 1.0, xp[-1] + 1.0]
    lo, hi = max(xp[0], -1e300), min(xp[-1], 1e300)
    return np.concatenate(
        [
            xp,
            np.nextafter(xp, -math.inf),
            np.nextafter(xp, math.inf),
            mids,
            special,
            rng.uniform(lo - 5.0, hi + 5.0, 500) if hi - lo < 1e300 else rng.normal(0, 1e307, 50),
        ]
    )


def test_the_lookup_is_np_interp_and_the_old_binary_search_bit_for_bit() -> None:
    """``_interp`` (the lookup the RK4 loop makes inline) equals the plant's old binary
    search, numba's np.interp and NumPy's on every point: nodes and their neighbours,
    midpoints, holds outside, +-0, +-inf, random points; tables of one to 3,001 nodes, the
    ones a drop makes (gusts, ISA, ramps) and ones whose slope overflows (where the NaN
    retry decides)."""
    rng = np.random.default_rng(5)
    cases = _edge_tables()
    for wind, density in tables().values():
        cases += [(wind.altitude_m, wind.north_mps), (wind.altitude_m, wind.east_mps)]
        cases += [(density.altitude_m, density.density_kgpm3)]
    n_checked = 0
    for xp, fp in cases:
        with np.errstate(over="ignore", invalid="ignore"):
            xs = _points(xp, rng)
            from_numpy = np.interp(xs, xp, fp)
        for x, v_numpy in zip(xs.tolist(), from_numpy.tolist(), strict=True):
            got = _bits(dynamics._interp(x, xp, fp))
            assert got == _bits(_reference_interp(x, xp, fp)), (x, xp[:3], fp[:3])
            assert got == _bits(_numba_np_interp(x, xp, fp)) == _bits(v_numpy), (x, xp[:3])
            n_checked += 1
        # a NaN altitude: NaN from a table, a one-node table's value
        want_nan = "nan" if xp.size > 1 else _bits(fp[0])
        assert _bits(dynamics._interp(math.nan, xp, fp)) == want_nan
    assert n_checked > 20_000


@pytest.mark.parametrize("hint_kind", ["node", "far", "random"])
def test_a_search_from_any_segment_finds_the_one_segment(hint_kind: str) -> None:
    """``_locate`` started from any segment (the previous stage's, or one far away after
    a table changes) returns what it returns from segment 0, for every point above; so the
    values do not depend on where a search starts."""
    rng = np.random.default_rng(11)
    for xp, _ in _edge_tables()[:6]:
        n = xp.size
        for x in _points(xp, rng):
            want = dynamics._locate(float(x), xp, 0)
            if hint_kind == "node":
                hints = range(n) if n < 40 else range(0, n, max(1, n // 40))
            elif hint_kind == "far":
                hints = [n - 1, n // 2]
            else:
                hints = rng.integers(0, n, 5)
            for j in hints:
                got = dynamics._locate(float(x), xp, int(j))
                assert got[1] == want[1]
                if want[1] != dynamics._NAN:  # a NaN keeps the hint it was given
                    assert got[0] == want[0]


def _fly(kernel, wind, density, x0, chunk):
    """Descend to the ground with ``kernel`` in calls of ``chunk`` steps (the loop's control
    period) or in one call; the states written."""
    packed = Plant(parafoil_by_name("slegers2011"))._packed
    n_total = 9000
    da = brake_steps(n_total)
    rows = [x0[None, :]]
    x = x0.copy()
    for start in range(0, n_total, chunk):
        n = min(chunk, n_total - start)
        out = np.empty((n + 1, N_STATES))
        tabs = (wind.altitude_m, wind.north_mps, wind.east_mps)
        rho = (density.altitude_m, density.density_kgpm3)
        n_done = kernel(x, da[start : start + n], 0.1, n, 0.05, *tabs, *rho, packed, out)
        rows.append(out[1 : n_done + 1].copy())
        x = out[n_done].copy()
        if n_done < n or not np.all(np.isfinite(x)):
            break
    return np.concatenate(rows)


@pytest.mark.parametrize("name", list(tables()))
def test_a_descent_flies_as_through_the_old_kernel(name: str) -> None:
    """A descent from 1,500 m to the ground, in control periods of 10 steps and in one
    call, through each table (the own drop's sounding with Dryden gusts and the ISA above a
    420 m site, the paper's, a short one the release is above): every state equals the old
    kernel's, bit for bit."""
    wind, density = tables()[name]
    x0 = release_state()
    for chunk in (10, 9000):
        got = _fly(dynamics._propagate_kernel, wind, density, x0, chunk)
        want = _fly(_reference_propagate, wind, density, x0, chunk)
        assert got.shape == want.shape
        assert got[-1, 2] >= 0.0  # the ground was reached
        np.testing.assert_array_equal(got, want)


def test_a_nan_altitude_flies_as_through_the_old_kernel() -> None:
    """A NaN state (a diverged flight) gives the same NaN rows as before, not a crash."""
    wind, density = tables()["sounding + gusts, ISA"]
    x0 = release_state()
    x0[2] = math.nan
    got = _fly(dynamics._propagate_kernel, wind, density, x0, 10)
    want = _fly(_reference_propagate, wind, density, x0, 10)
    np.testing.assert_array_equal(got, want)
    assert np.isnan(got[1:]).all()


_REPLAY = """
import json, math, sys
import numpy as np
from _support.plant_cases import brake_steps, release_state, tables
from dropsim import _fixed_order
from dropsim.truth import dynamics
from dropsim.truth.dynamics import N_STATES, Plant
from dropsim.truth.parafoil import parafoil_by_name
from dropsim.truth.wind import DRYDEN_CEILING_M, DRYDEN_FLOOR_M, DrydenGusts

def bits(v):
    return "nan" if math.isnan(v) else float(v).hex()

out = {}
packed = Plant(parafoil_by_name("slegers2011"))._packed
da = brake_steps(200)
for name, (wind, density) in tables().items():
    xp, fp = wind.altitude_m, wind.north_mps
    xs = np.concatenate([xp[::7], xp[:-1] + np.diff(xp) / 3.0 if xp.size > 1 else xp,
                         [-1.0, 1e5, -0.0, math.nan]])
    out[name + " interp"] = [bits(dynamics._interp(float(x), xp, fp)) for x in xs]
    # 200 steps from three altitudes: the top (held), mid-table, near the ground
    for alt in (1500.0, 610.3, 30.0):
        x0 = release_state()
        x0[2] = -alt
        buf = np.empty((201, N_STATES))
        n = dynamics._propagate_kernel(x0, da, 0.1, 200, 0.05, wind.altitude_m,
            wind.north_mps, wind.east_mps, density.altitude_m, density.density_kgpm3,
            packed, buf)
        out[f"{name} {alt}"] = [bits(v) for v in buf[: n + 1].ravel()]
print(json.dumps(out))
"""


def test_the_compiled_lookups_are_the_interpreted_source(tmp_path) -> None:
    """Compiled (numba, no fast-math) and run by the interpreter (NUMBA_DISABLE_JIT=1, the
    same source), the lookups and 200-step flights through each table give the same floats
    bit for bit."""
    script = tmp_path / "replay.py"
    script.write_text(_REPLAY)

    def run(jit: bool) -> dict[str, list[str]]:
        env = dict(os.environ)
        env["PYTHONPATH"] = os.pathsep.join(
            [str(ROOT), str(ROOT / "tests"), env.get("PYTHONPATH", "")]
        )
        if not jit:
            env["NUMBA_DISABLE_JIT"] = "1"
        done = subprocess.run(
            [sys.executable, str(script)], env=env, capture_output=True, text=True, check=True
        )
        result: dict[str, list[str]] = json.loads(done.stdout)
        return result

    compiled, interpreted = run(True), run(False)
    assert len(compiled) == 4 * len(tables())
    assert all(len(v) > 0 for v in compiled.values())
    assert compiled == interpreted


def _reference_realise(
    gusts: DrydenGusts, seed: int, top_m: float, airspeed_mps: float, sink_mps: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """DrydenGusts.realise before (dropsim 50606a9): each node's pow and exp, its loop."""

    def pow_(base: np.ndarray, e: float) -> np.ndarray:
        return _fixed_order.elementwise(lambda v: math.pow(v, e), base)

    step = gusts.altitude_step_m
    n = math.ceil(top_m / step) + 1
    alt = np.arange(n, dtype=np.float64) * step
    h_ft = np.clip(alt, DRYDEN_FLOOR_M, DRYDEN_CEILING_M) / 0.3048
    ell = h_ft / pow_(0.177 + 0.000823 * h_ft, 1.2) * 0.3048 * sink_mps / airspeed_mps
    a = _fixed_order.elementwise(math.exp, -step / ell[:-1]).tolist()
    gain = np.sqrt(1.0 - np.square(a)).tolist()
    xi = np.random.default_rng(seed).standard_normal((n, 2))
    north, east = [float(xi[0, 0])], [float(xi[0, 1])]
    for k, (x_n, x_e) in enumerate(xi[1:].tolist()):
        north.append(a[k] * north[-1] + gain[k] * x_n)
        east.append(a[k] * east[-1] + gain[k] * x_e)
    assert gusts.w20_mps is not None
    sigma = 0.1 * gusts.w20_mps / pow_(0.177 + 0.000823 * h_ft, 0.4)
    return alt, np.array(north) * sigma, np.array(east) * sigma


@pytest.mark.parametrize(
    ("w20", "step", "top", "airspeed", "sink"),
    [
        (7.7, 1.0, 800.0, 7.9, 4.6),  # the paper's canopy, moderate, a 700 m release
        (3.0, 1.0, 1600.0, 7.9, 4.6),  # the own drop
        (23.1, 0.1, 310.0, 12.0, 6.0),  # severe, the finest step, across the ceiling
        (0.0, 3.7, 3000.0, 20.0, 9.5),  # no wind at 20 ft; heavy cargo's speeds
        (15.4, 10.0, 12.5, 7.9, 4.6),  # below the model's floor to above it in two nodes
    ],
)
def test_a_gust_realisation_is_the_one_before(
    w20: float, step: float, top: float, airspeed: float, sink: float
) -> None:
    """DrydenGusts.realise computes each distinct altitude's pow and exp once (those above
    1000 ft share one) and runs its recursion on local floats: the realisation is the one
    of before, bit for bit, from the same stream."""
    gusts = DrydenGusts(w20_mps=w20, altitude_step_m=step)
    for seed in (0, 20110336):
        got = gusts.realise(
            np.random.default_rng(seed), top_altitude_m=top, airspeed_mps=airspeed,
            sink_rate_mps=sink,
        )  # fmt: skip
        want = _reference_realise(gusts, seed, top, airspeed, sink)
        for g, w in zip((got.altitude_m, got.north_mps, got.east_mps), want, strict=True):
            assert g.dtype == np.float64
            assert [v.hex() for v in g.tolist()] == [v.hex() for v in w.tolist()]
