"""Benchmark of ``dropsim plan`` on the paper's scenario: the guided and unguided LAR together.

Plans ``scenarios/slegers2011_montecarlo.yaml`` (the paper's section 6 scenario; its ground-wind
ramp, which starts at each drop's TIP, is anchored at the median TIP of 50 drops at the paper's
release, docs/guide/plan.md#the-papers-case) as the committed plan is made, R = 50 m,
P = 0.9, at most M = 50 drops a point, a 100 m lattice (``--resolution-m``), and prints the
drops flown, the points, where the search spent them, the wall time, and the CPU time split
between the planning process (the plan's search, each point's campaign bookkeeping: its
resolved-scenario identity, parts, manifest and table) and its workers (the drops and, with
more than one job, the bookkeeping of the points flown side by side), which says what
dominated. The workers' CPU time is counted once
they have exited (``RUSAGE_CHILDREN``), so the loky executor is shut down before reporting.

Run:  python benchmarks/plan.py [--jobs 2] [--drops-per-point 50]   (a few minutes on two cores)
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--drops-per-point", type=int, default=50)
    parser.add_argument("--resolution-m", type=float, default=100.0)
    parser.add_argument("--out", type=Path, default=None, help="keep the plan here")
    args = parser.parse_args(argv)

    from joblib.externals.loky import get_reusable_executor

    from dropsim.campaign.plan import PlanSettings, plan_release
    from dropsim.cli.plan import spend_line
    from dropsim.io.scenario_reader import load_scenario

    scenario = load_scenario(SCENARIO)
    settings = PlanSettings(
        drops_per_point=args.drops_per_point,
        resolution_m=args.resolution_m,
        root_seed=scenario.campaign.root_seed,
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = args.out if args.out is not None else Path(tmp) / "plan"
        before = os.times()
        t0 = time.perf_counter()
        result = plan_release(scenario, settings, out_dir=out, jobs=args.jobs)
        wall = time.perf_counter() - t0
        get_reusable_executor().shutdown(wait=True)
        after = os.times()
    parent = (after.user - before.user) + (after.system - before.system)
    workers = (after.children_user - before.children_user) + (
        after.children_system - before.children_system
    )
    print(f"scenario: {SCENARIO.relative_to(ROOT)}  jobs: {args.jobs}  cores: {os.cpu_count()}")
    for mode, region in result.regions.items():
        best = region.carp or region.best
        lo, hi = best.ci
        what = "CARP" if region.carp is not None else "best point (empty LAR)"
        print(
            f"{mode}: {region.n_drops} drops at {len(region.points)} points; LAR area "
            f"{region.area_m2 / 1e6:.3f} km^2; {what} p = {best.p:.2f} ({lo:.2f}-{hi:.2f}); "
            f"{100 * region.explored_fraction:.0f} % explored, {region.stop_reason}"
        )
        print(f"  {spend_line(region)}")
    anchor = result.anchor
    extra = 0 if anchor is None else anchor.drops
    if anchor is not None:
        print(f"wind ramp anchored at {anchor.altitude_m:.1f} m by {anchor.drops} drops")
    print(
        f"drops flown: {result.n_flown + extra} ({result.n_flown} at the plan's points); "
        f"wall time {wall:.1f} s"
    )
    flown = max(result.n_flown + extra, 1)
    print(
        f"CPU: workers {workers:.1f} s ({1000 * workers / flown:.1f} ms a drop), planning "
        f"process {parent:.1f} s ({1000 * parent / flown:.1f} ms a drop)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
