"""Cost of continuous turbulence: drawing one drop's Dryden gusts, and a whole drop with and
without them (the paper's Monte Carlo scenario and its gusty twin).

Run:  python benchmarks/gusts.py
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import Scenario
from dropsim.sim import simulate_drop
from dropsim.truth.wind import DRYDEN_INTENSITIES_W20_MPS, DrydenGusts

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
N_DROPS = 40


def _drop_cpu_ms(scenario: Scenario) -> tuple[float, float]:
    """Median CPU per drop, sampling included, over N_DROPS drops [ms]; and the sampling alone."""
    seed = scenario.campaign.root_seed
    first = scenario.sample(seed, 0)
    simulate_drop(first.config, first.rng)  # compile and fill the caches
    whole, sampling = [], []
    for i in range(N_DROPS):
        t0 = time.process_time()
        drop = scenario.sample(seed, i)
        t1 = time.process_time()
        simulate_drop(drop.config, drop.rng)
        t2 = time.process_time()
        whole.append(t2 - t0)
        sampling.append(t1 - t0)
    return 1e3 * float(np.median(whole)), 1e3 * float(np.median(sampling))


def main() -> None:
    gusts = DrydenGusts(w20_mps=DRYDEN_INTENSITIES_W20_MPS["light"])
    rng = np.random.default_rng(0)
    times = []
    for _ in range(200):
        t0 = time.process_time()
        gusts.realise(
            rng,
            top_altitude_m=800.0,
            airspeed_mps=math.hypot(6.625, 3.489),
            sink_rate_mps=3.489,
        )
        times.append(time.process_time() - t0)
    print(f"gust realisation, ground to 800 m at 1 m: {1e3 * float(np.median(times)):.3f} ms")
    for name in ("slegers2011_montecarlo", "slegers2011_montecarlo_gusts"):
        whole, sampling = _drop_cpu_ms(load_scenario(SCENARIOS / f"{name}.yaml"))
        print(
            f"{name}: {whole:.1f} ms CPU per drop (sampling {sampling:.2f} ms), median of {N_DROPS}"
        )


if __name__ == "__main__":
    main()
