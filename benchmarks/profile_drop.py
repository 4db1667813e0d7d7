"""Where the CPU time of one closed-loop paper drop goes in the Python engine, component by
component.

Flies the first drops of ``scenarios/slegers2011_montecarlo.yaml`` (or ``--scenario``) in
this process with the Python loop (``simulate_drop(..., engine="python")`` where the tree has
other engines) and prints:

- CPU milliseconds per drop (``time.process_time`` over the drops, sampling excluded), and
  the control steps, RK4 steps and IDVD solves per drop;
- where ``simulate_drop``'s default engine is not the Python loop (``"auto"``: the compiled
  drop where every part has a twin), its CPU milliseconds per drop too, and how many of the
  drops it handed to the Python loop;
- the share of each component: the plant (compiled RK4 with the wind and density tables),
  the sensors, navigation, guidance (of which: the target-frame state and the IDVD solves),
  the MPC, and the loop's own bookkeeping (the rest).

The shares come from a second pass in which each component is wrapped in a timer
(``time.perf_counter``); the wrappers' own cost, measured on an empty function, is taken
off each call, and the shares are scaled to the first pass's CPU time. On a shared machine
the absolute figures move with the load (other processes contend for the caches and the
cores); the shares and the counts do not.

Run:  python benchmarks/profile_drop.py            (100 drops, about 2 s on an idle core)
      python benchmarks/profile_drop.py --drops 300 --scenario scenarios/slegers2011_sweep.yaml
"""

from __future__ import annotations

import argparse
import inspect
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from dropsim import sim as sim_module
from dropsim.gnc import idvd, mpc, navigation
from dropsim.gnc.guidance import pattern
from dropsim.io.scenario_reader import load_scenario
from dropsim.sim import simulate_drop
from dropsim.truth import dynamics, sensors

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"

#: (label, owner, attribute, parent label or ""): the wrapped components. Guidance's
#: children are inside its time; the others are disjoint. The plant's is the step function
#: that ``Plant.stepper`` makes for the loop (its calls are timed, not the factory).
COMPONENTS = (
    ("plant (compiled RK4, wind/density tables)", dynamics.Plant, "stepper", ""),
    ("sensors", sensors.SensorSampler, "measure", ""),
    ("navigation", navigation.Navigator, "update", ""),
    ("guidance", pattern.PatternLaw, "update", ""),
    ("  target-frame state", pattern, "target_state", "guidance"),
    ("  IDVD solves", idvd, "solve_final_turn", "guidance"),
    ("MPC", mpc.MpcController, "brake_command", ""),
)


class _Timer:
    def __init__(self) -> None:
        self.seconds = 0.0
        self.calls = 0


@contextmanager
def _timed(timers: dict[str, _Timer], overhead_s: float) -> Iterator[None]:
    """Wrap every component in a timer for the duration."""
    saved: list[tuple[Any, str, Any]] = []
    for label, owner, name, _ in COMPONENTS:
        real = getattr(owner, name)
        timer = timers.setdefault(label, _Timer())
        saved.append((owner, name, real))
        if name == "stepper":
            setattr(owner, name, _wrap_factory(real, timer, overhead_s))
        else:
            setattr(owner, name, _wrap(real, timer, overhead_s))
    try:
        yield
    finally:
        for owner, name, real in saved:
            setattr(owner, name, real)


def _wrap(real: Callable[..., Any], timer: _Timer, overhead_s: float) -> Callable[..., Any]:
    clock = time.perf_counter

    def timed(*args: Any, **kwargs: Any) -> Any:
        t0 = clock()
        try:
            return real(*args, **kwargs)
        finally:
            timer.seconds += clock() - t0 - overhead_s
            timer.calls += 1

    return timed


def _wrap_factory(
    factory: Callable[..., Any], timer: _Timer, overhead_s: float
) -> Callable[..., Any]:
    """A factory whose products are timed."""

    def make(*args: Any, **kwargs: Any) -> Any:
        return _wrap(factory(*args, **kwargs), timer, overhead_s)

    return make


def _wrapper_overhead_s() -> float:
    """The cost a wrapper adds to one call, measured on an empty function [s]."""

    def empty() -> None:
        return None

    timer = _Timer()
    wrapped = _wrap(empty, timer, 0.0)
    n = 200_000
    t0 = time.perf_counter()
    for _ in range(n):
        empty()
    bare = time.perf_counter() - t0
    t0 = time.perf_counter()
    for _ in range(n):
        wrapped()
    return max(0.0, (time.perf_counter() - t0 - bare) / n)


def _engines() -> tuple[dict[str, Any], str | None]:
    """The keywords that make ``simulate_drop`` fly the Python loop, and its default engine
    (None where that is the Python loop, or where this tree has no other)."""
    param = inspect.signature(simulate_drop).parameters.get("engine")
    if param is None:
        return {}, None
    return {"engine": "python"}, None if param.default == "python" else str(param.default)


def _default_engine_cpu_s(scenario: Any, seed: int, n_drops: int) -> tuple[float, str]:
    """CPU time per drop of ``simulate_drop`` with its default engine [s], and how many drops
    the Python loop flew (calls of ``sim._fly``, the loop: drops without a compiled twin, or
    re-flown by the loop), as text."""
    warm = scenario.sample(seed, 0)  # the compiled drop's numba cache
    simulate_drop(warm.config, warm.rng)
    samples = [scenario.sample(seed, i) for i in range(n_drops)]
    loop = getattr(sim_module, "_fly", None)
    in_python = 0

    def counted(*args: Any, **kwargs: Any) -> Any:
        nonlocal in_python
        in_python += 1
        assert loop is not None
        return loop(*args, **kwargs)

    if loop is not None:
        sim_module._fly = counted
    try:
        c0 = time.process_time()
        for s in samples:
            simulate_drop(s.config, s.rng)
        cpu_s = (time.process_time() - c0) / n_drops
    finally:
        if loop is not None:
            sim_module._fly = loop
    if loop is None:
        return cpu_s, "drops flown by the Python loop: unknown (no sim._fly)"
    return cpu_s, f"{in_python} of {n_drops} drops flown by the Python loop"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drops", type=int, default=100, help="drops to fly (default 100)")
    parser.add_argument("--scenario", type=Path, default=SCENARIO, help="scenario YAML")
    args = parser.parse_args()
    scenario = load_scenario(args.scenario)
    seed = scenario.campaign.root_seed

    python_engine, default_engine = _engines()

    warm = scenario.sample(seed, 0)  # numba's cache, the trim and the MPC gains
    simulate_drop(warm.config, warm.rng, **python_engine)

    samples = [scenario.sample(seed, i) for i in range(args.drops)]
    c0 = time.process_time()
    results = [simulate_drop(s.config, s.rng, **python_engine) for s in samples]
    cpu_s = (time.process_time() - c0) / args.drops
    landed = sum(r.status == "landed" for r in results)

    overhead_s = _wrapper_overhead_s()
    timers: dict[str, _Timer] = {}
    samples = [scenario.sample(seed, i) for i in range(args.drops)]
    t0 = time.perf_counter()
    with _timed(timers, overhead_s):
        for s in samples:
            simulate_drop(s.config, s.rng, **python_engine)
    if timers[COMPONENTS[0][0]].calls == 0:
        raise SystemExit("the drops were not flown by the Python loop: nothing to profile")
    # the wrappers' cost is taken off the components and off the total alike
    total_s = time.perf_counter() - t0 - overhead_s * sum(t.calls for t in timers.values())
    scale = cpu_s * args.drops / total_s  # wall inside this process -> its CPU time

    steps = timers[COMPONENTS[0][0]].calls / args.drops
    print(f"scenario: {args.scenario.name}   drops: {args.drops} ({landed} landed)")
    print(
        f"CPU per drop, Python engine: {1e3 * cpu_s:.2f} ms   "
        "(time.process_time, sampling excluded)"
    )
    if default_engine is not None:
        default_s, in_python = _default_engine_cpu_s(scenario, seed, args.drops)
        print(
            f"CPU per drop, default engine ({default_engine!r}): {1e3 * default_s:.2f} ms "
            f"= {default_s / cpu_s:.2f} x the Python engine's   "
            f"({in_python})"
        )
    print(
        f"per drop: {steps:.0f} control steps, about {10 * steps:.0f} RK4 steps, "
        f"{timers['  IDVD solves'].calls / args.drops:.1f} IDVD solves   "
        f"(timer overhead {1e9 * overhead_s:.0f} ns a call, taken off)"
    )
    print(f"\n{'component':45s} {'ms/drop':>8s} {'share':>7s} {'us/call':>8s}")
    accounted = 0.0
    for label, _, _, parent in COMPONENTS:
        t = timers[label]
        ms = 1e3 * t.seconds * scale / args.drops
        if not parent:
            accounted += ms
        per_call = 1e6 * t.seconds * scale / max(1, t.calls)
        print(f"{label:45s} {ms:8.2f} {ms / (1e3 * cpu_s):7.1%} {per_call:8.1f}")
    rest = 1e3 * cpu_s - accounted
    print(f"{'loop bookkeeping (the rest)':45s} {rest:8.2f} {rest / (1e3 * cpu_s):7.1%}")

    # The compiled floor: the same descent's RK4 steps in one call of the compiled kernel
    # (brake held at 0), against one call per control period as the loop makes them.
    config = samples[0].config
    plant = sim_module._plant(config.flown_parafoil)
    wind = dynamics.WindTable(*config.wind.arrays(None))
    x0 = sim_module.release_state(config, *wind.at(config.release_altitude_m))
    n_sub = round(config.sim.control_period_s / config.sim.dt_s)
    reps = 20
    c0 = time.process_time()
    for _ in range(reps):
        _, n_one = plant.propagate(x0, 0.0, 100_000, config.sim.dt_s, wind)
    one_call_ms = 1e3 * (time.process_time() - c0) / reps
    buf = np.empty((n_sub + 1, dynamics.N_STATES))
    c0 = time.process_time()
    for _ in range(reps):
        x = x0
        while True:
            states, n_done = plant.propagate(x, 0.0, n_sub, config.sim.dt_s, wind, out=buf)
            if n_done < n_sub or states[n_done, dynamics.IX_D] >= 0.0:
                break
            x = states[n_done].copy()
    per_period_ms = 1e3 * (time.process_time() - c0) / reps
    print(
        f"\nplant alone, open loop ({n_one} RK4 steps): {one_call_ms:.2f} ms in one call, "
        f"{per_period_ms:.2f} ms in calls of {n_sub} steps"
    )


if __name__ == "__main__":
    main()
