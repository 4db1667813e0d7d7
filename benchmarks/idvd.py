"""Benchmark of one optimal-final-turn solve (IDVD, Slegers & Yakimenko 2011, section 4).

Times :func:`dropsim.gnc.idvd.solve_final_turn` with N = 25 on the two cases of
docs/model/idvd.md#fig-5-case
section 4 (the Fig. 5 case, W = -3.4 m/s, and the W = -7.7 m/s case), from the TIP at
y = 2R with psi0 = 0, psidot0 = 0 and the required time Tturn = pi R / Vh. Prints the median
wall time over many repeats (and the 10th/90th percentiles), the number of cost evaluations of
Brent's method and the solution. The target is 0.5 ms per solve; the paper quotes 0.07 s for
ten iterations on a 16-bit 80 MHz microprocessor.

Run:  python benchmarks/idvd.py
"""

from __future__ import annotations

import math
import time

import numpy as np

from dropsim.gnc.idvd import FinalTurn, IdvdSettings, solve_final_turn

VH = 6.82  # [m/s]
R = 37.5  # [m]
CASES = {
    "Fig. 5, W = -3.4 m/s": {"W_mps": -3.4, "x0_m": -33.08, "xf_m": 25.65},
    "W = -7.7 m/s": {"W_mps": -7.7, "x0_m": -139.61, "xf_m": -6.60},
}


def main(repeats: int = 3000) -> None:
    settings = IdvdSettings()
    required = math.pi * R / VH
    print(f"IDVD final turn, N = {settings.n_nodes}, required time {required:.2f} s")
    for name, case in CASES.items():

        def run(case: dict[str, float] = case) -> FinalTurn:
            return solve_final_turn(
                x0_m=case["x0_m"],
                y0_m=2.0 * R,
                psi0_rad=0.0,
                psidot0_radps=0.0,
                W_mps=case["W_mps"],
                Vh_mps=VH,
                xf_m=case["xf_m"],
                required_time_s=required,
                settings=settings,
            )

        for _ in range(50):  # warm-up
            run()
        times = np.empty(repeats)
        for i in range(repeats):
            t0 = time.perf_counter()
            run()
            times[i] = time.perf_counter() - t0
        turn = run()
        p10, p50, p90 = np.percentile(times, [10, 50, 90]) * 1e3
        print(f"\n{name}")
        print(
            f"  time per solve   : median {p50:.3f} ms  (p10 {p10:.3f}, p90 {p90:.3f}; "
            f"{repeats} repeats)"
        )
        print(
            f"  cost evaluations : {turn.n_evaluations} (Brent: one per iteration, plus the "
            f"first); {p50 / turn.n_evaluations * 1e3:.1f} us per evaluation incl. overhead"
        )
        print(
            f"  solution         : tau_f = {turn.tau_f_s:.2f} s, total {turn.total_time_s:.2f} s, "
            f"peak |psidot| {math.degrees(turn.peak_psidot_radps):.2f} deg/s, "
            f"feasible = {turn.feasible}"
        )


if __name__ == "__main__":
    main()
