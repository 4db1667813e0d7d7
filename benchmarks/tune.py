"""Benchmark of ``dropsim tune`` on the own drop at tune's default settings.

Tunes ``scenarios/own_drop_1500m.yaml`` (1500 m above the ground, 3 km upwind, a sheared
sounding, a 2.99 kg canopy, no ``guidance`` section: every guidance value derived) with the
command's defaults: the four pattern keys (away_distance_m, cycle_distance_m, turn_radius_m,
approach_time_s) within the bounds of their rule, the CEP objective, 40 trials of 100 drops
(root seed: the scenario's campaign.seed), TPE sampler seed 0, and 1,000 paired fresh-seed drops
each for the defaults and the tuned values. Prints the tuned values, the fresh-seed comparison,
the drops flown, the wall time and the CPU time of the tuning process and of its workers (the
workers' is counted once they have exited, ``RUSAGE_CHILDREN``, so the loky executor is shut
down before reporting). The issue's target: at most 10 minutes on two cores.

Run:  python benchmarks/tune.py [--jobs 2] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "own_drop_1500m.yaml"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", type=Path, default=None, help="keep the search here")
    args = parser.parse_args(argv)

    from joblib.externals.loky import get_reusable_executor

    from dropsim.campaign import tune as _tune

    design = _tune.load_tune(SCENARIO)
    root_seed = design.base.campaign.root_seed
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out if args.out is not None else Path(tmp) / "tune"
        before = os.times()
        t0 = time.perf_counter()
        result = _tune.run_tune(design, root_seed=root_seed, jobs=args.jobs, out_dir=out)
        wall = time.perf_counter() - t0
        get_reusable_executor().shutdown(wait=True)
        after = os.times()
    parent = (after.user - before.user) + (after.system - before.system)
    workers = (after.children_user - before.children_user) + (
        after.children_system - before.children_system
    )
    best, f = result.best, result.fresh
    print(f"scenario: {SCENARIO.relative_to(ROOT)}  jobs: {args.jobs}  cores: {os.cpu_count()}")
    print(
        f"settings: {_tune.DEFAULT_TRIALS} trials x {_tune.DEFAULT_DROPS} drops, root seed "
        f"{root_seed}, sampler seed {_tune.DEFAULT_SAMPLER_SEED}, "
        f"{_tune.DEFAULT_FRESH_DROPS} fresh drops"
    )
    for p in design.params:
        print(f"  {p.key}: {p.low:g} to {p.high:g}; derived default {p.default:.4g}")
    print(
        f"best: trial {best.trial}, CEP {best.objective:.2f} m "
        f"({best.objective_ci_low:.2f}-{best.objective_ci_high:.2f}) on the tuning drops; "
        f"defaults there {result.trials[0].objective:.2f} m"
    )
    print(result.section, end="")
    print(
        f"fresh (seed {f.root_seed}, {f.n_drops} drops paired): CEP defaults {f.defaults:.2f} m "
        f"({f.defaults_ci[0]:.2f}-{f.defaults_ci[1]:.2f}), tuned {f.tuned:.2f} m "
        f"({f.tuned_ci[0]:.2f}-{f.tuned_ci[1]:.2f}); tuned - defaults {f.difference:+.2f} m "
        f"({f.difference_ci[0]:+.2f} to {f.difference_ci[1]:+.2f}); CEP(defaults) / CEP(tuned) "
        f"{f.ratio:.3f} ({f.ratio_ci[0]:.3f}-{f.ratio_ci[1]:.3f})"
    )
    flown = max(result.n_run, 1)
    print(f"drops flown: {result.n_run}; wall time {wall:.1f} s")
    print(
        f"CPU: workers {workers:.1f} s ({1000 * workers / flown:.1f} ms a drop), tuning process "
        f"{parent:.1f} s ({1000 * parent / flown:.1f} ms a drop); total {workers + parent:.1f} s"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
