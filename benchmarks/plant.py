"""Benchmark of the 6-DoF plant: one derivative and one 700 m open-loop descent.

Prints the compiled cost (first call, which includes numba's compile or cache load, reported
separately) and, for contrast, the cost of the plain-numpy reference right-hand side; then
the same descent (about a drop's RK4 steps) in one call through the tables a drop gives the
plant: a uniform wind, a sheared sounding with Dryden gusts (1 m nodes), and that with the
ISA density, which the plant interpolates at every RK4 stage.

Run:  python benchmarks/plant.py
"""

from __future__ import annotations

import time

import numpy as np

from dropsim.truth.atmosphere import Atmosphere
from dropsim.truth.dynamics import N_STATES, DensityTable, Plant, WindTable, rhs_reference
from dropsim.truth.parafoil import ParafoilParams
from dropsim.truth.trim import trim
from dropsim.truth.wind import DrydenGusts, ProfileWind, with_gusts


def main() -> None:
    params = ParafoilParams()
    x0 = trim(params).state.copy()
    x0[2] = -700.0
    wind_arr = np.array([4.75, 0.0, 0.0])
    wind = WindTable.uniform(4.75, 0.0)
    n_steps = 6000  # more than enough: the descent stops at the ground (~4,000 steps)

    t0 = time.perf_counter()
    plant = Plant(params)
    plant.rhs(x0, 0.1, wind_arr)
    _, n_done = plant.propagate(x0, 0.1, n_steps, 0.05, wind)
    first = time.perf_counter() - t0
    print(f"first call (compile or cache load) : {first * 1e3:9.1f} ms")

    reps = 200_000
    out = np.empty(N_STATES)
    t0 = time.perf_counter()
    for _ in range(reps):
        plant.rhs(x0, 0.1, wind_arr)
    per_wrapped = (time.perf_counter() - t0) / reps
    from dropsim.truth import dynamics

    t0 = time.perf_counter()
    for _ in range(reps):
        # brake 0.1, no symmetric brake, wind 4.75 m/s north, sea-level density
        dynamics._rhs_kernel(x0, 0.1, 0.0, 4.75, 0.0, 1.225, plant._packed, out)
    per_kernel = (time.perf_counter() - t0) / reps
    buf = np.empty((n_steps + 1, N_STATES))
    times = []
    for _ in range(30):
        t0 = time.perf_counter()
        _, n_done = plant.propagate(x0, 0.1, n_steps, 0.05, wind, out=buf)
        times.append(time.perf_counter() - t0)
    per_descent = float(np.median(times))
    per_step_rhs = per_descent / (4 * n_done)

    reps_np = 2000
    t0 = time.perf_counter()
    for _ in range(reps_np):
        rhs_reference(x0, 0.1, wind_arr, params)
    per_numpy = (time.perf_counter() - t0) / reps_np

    print(f"derivative, compiled kernel        : {per_kernel * 1e6:9.3f} us (called from Python)")
    print(f"derivative, Plant.rhs wrapper      : {per_wrapped * 1e6:9.3f} us")
    print(f"derivative inside RK4 loop         : {per_step_rhs * 1e6:9.3f} us")
    print(
        f"700 m descent, brake 0.1, W 4.75   : {per_descent * 1e3:9.2f} ms "
        f"({n_done} RK4 steps at 0.05 s, {n_done * 0.05:.0f} s of flight)"
    )
    print(f"derivative, plain numpy reference  : {per_numpy * 1e6:9.1f} us")
    print(
        f"700 m descent at numpy cost (est.) : {per_numpy * 4 * n_done:9.2f} s "
        f"(4 x {n_done} derivatives)"
    )

    # CPU time, the least of 30 runs: on a shared machine the one least disturbed by others
    print("the same descent in one call, by the tables interpolated at each RK4 stage")
    print("(CPU time, the least of 30 calls):")
    for label, table, density in _atmospheres():
        times = []
        for _ in range(30):
            t0 = time.process_time()
            _, n_done = plant.propagate(x0, 0.1, n_steps, 0.05, table, out=buf, density=density)
            times.append(time.process_time() - t0)
        t = min(times)
        print(
            f"  {label:34s}: {t * 1e3:7.2f} ms  ({n_done} RK4 steps, "
            f"{t / (4 * n_done) * 1e9:5.0f} ns a stage, {table.altitude_m.size} wind nodes)"
        )


def _atmospheres() -> list[tuple[str, WindTable, DensityTable | None]]:
    """(label, wind, density): the paper's uniform wind; own_drop_1500m.yaml's sounding
    (250-290 deg, 3-9 m/s) with moderate Dryden gusts at 1 m nodes; that with the ISA
    density above a 420 m site (nodes every 10 m)."""
    sounding = ProfileWind(
        altitude_m=np.array([0.0, 300.0, 600.0, 900.0, 1200.0, 1500.0]),
        speed_mps=np.array([3.0, 4.5, 6.0, 7.0, 8.0, 9.0]),
        from_direction_rad=np.radians([250.0, 260.0, 270.0, 275.0, 285.0, 290.0]),
    )
    gusts = DrydenGusts(w20_mps=15.4).realise(
        np.random.default_rng(20110336), top_altitude_m=800.0, airspeed_mps=7.9, sink_rate_mps=4.6
    )
    gusty = WindTable(*with_gusts(sounding.arrays(None), gusts))
    isa = DensityTable(
        *Atmosphere(model="isa").table(ground_elevation_m=420.0, top_altitude_m=800.0)
    )
    return [
        ("uniform wind, constant density", WindTable.uniform(4.75, 0.0), None),
        ("sounding + gusts, constant density", gusty, None),
        ("sounding + gusts, ISA density", gusty, isa),
    ]


if __name__ == "__main__":
    main()
