"""CPU time of one whole terminal-phase run (TIP to impact) and of one complete drop.

Run:  python benchmarks/terminal.py
"""

from __future__ import annotations

import time

import numpy as np

from dropsim.sim import DropConfig, simulate_drop
from dropsim.truth.sensors import SensorErrors, draw_biases
from dropsim.truth.wind import RampWind


def _cpu_per_call(config: DropConfig, repeats: int) -> tuple[float, float]:
    simulate_drop(config, np.random.default_rng(0))  # compile, trim and MPC gain caches
    times = []
    miss = float("nan")
    for i in range(repeats):
        t0 = time.process_time()
        miss = simulate_drop(config, np.random.default_rng(i)).miss_m
        times.append(time.process_time() - t0)
    return float(np.median(times)), miss


def main() -> None:
    for wind, tip_x in ((3.7, -33.0), (7.7, -137.0)):
        cfg = DropConfig(
            release_north_m=tip_x,
            release_east_m=75.0,
            release_altitude_m=93.0,
            wind=RampWind(speed_mps=wind, towards_rad=0.0),
            sensors=SensorErrors.none(),
            start="tip",
            prior_wind_ned_mps=(wind, 0.0),
        )
        cpu, miss = _cpu_per_call(cfg, 50)
        label = f"terminal run TIP -> impact, W = -{wind} m/s"
        print(f"{label:43s}: {cpu * 1e3:6.1f} ms CPU (miss {miss:.2f} m)")
    errors = SensorErrors()
    full = DropConfig(
        wind=RampWind(speed_mps=4.75, towards_rad=0.0),
        sensors=errors,
        sensor_biases=draw_biases(errors, np.random.default_rng(1)),
    )
    cpu, miss = _cpu_per_call(full, 30)
    print(
        f"complete drop from 700 m, Table 1 sensors   : {cpu * 1e3:6.1f} ms CPU (miss {miss:.2f} m)"
    )


if __name__ == "__main__":
    main()
