"""Benchmark of a re-plan after a new wind (``dropsim plan --update-wind``) against a fresh plan.

The own drop, ``scenarios/own_drop_1500m.yaml`` (1500 m above the ground, 3 km upwind, a
sheared 250-290 deg / 3-9 m/s sounding, a 2.99 kg canopy, its guidance values derived), is
planned under its forecast; then its sounding is made 1 m/s stronger and veered 20 deg
(``scenarios/soundings/own_drop_1500m_plus1mps_rot20.csv``) and the plan is (a) re-planned
from the old one and (b) planned afresh under the new wind, with the same settings. Prints the
drops and the wall time of each, their ratio, and the old and new CARP, their distance and p at
the old CARP under the new wind. The guided mode only (the unguided bound is a small disc).

The settings default to a coarse, cheap plan (M = 10 drops a point, 250 m lattice, at most
2,000 drops a mode) so that the three plans take minutes on two shared cores; the derived
guidance values are those of this checkout.

Run:  python benchmarks/replan.py [--jobs 2] [--old PLAN_DIR] [--keep DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "own_drop_1500m.yaml"
NEW_WIND = ROOT / "scenarios" / "soundings" / "own_drop_1500m_plus1mps_rot20.csv"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--drops-per-point", type=int, default=10)
    parser.add_argument("--resolution-m", type=float, default=250.0)
    parser.add_argument("--max-drops", type=int, default=2000)
    parser.add_argument(
        "--old", type=Path, default=None, help="an old plan made with these settings"
    )
    parser.add_argument("--keep", type=Path, default=None, help="keep the plans here")
    args = parser.parse_args(argv)

    from dropsim.campaign.plan import PlanSettings, WindUpdate, plan_release
    from dropsim.io.scenario_identity import scenario_with_wind
    from dropsim.io.scenario_reader import load_scenario

    scenario = load_scenario(SCENARIO)
    settings = PlanSettings(
        drops_per_point=args.drops_per_point,
        resolution_m=args.resolution_m,
        max_drops=args.max_drops,
        unguided=False,
        root_seed=scenario.campaign.root_seed,
    )
    new_scenario, _ = scenario_with_wind(SCENARIO, NEW_WIND)
    with tempfile.TemporaryDirectory() as tmp:
        base = args.keep if args.keep is not None else Path(tmp)
        old = args.old
        if old is None:
            old = base / "old"
            t0 = time.perf_counter()
            first = plan_release(scenario, settings, out_dir=old, jobs=args.jobs)
            print(f"old wind, fresh plan: {first.n_drops} drops, {time.perf_counter() - t0:.1f} s")
        t0 = time.perf_counter()
        replan = plan_release(
            new_scenario,
            settings,
            out_dir=base / "replan",
            jobs=args.jobs,
            update=WindUpdate(from_dir=old, wind_file=NEW_WIND),
        )
        t_replan = time.perf_counter() - t0
        t0 = time.perf_counter()
        fresh = plan_release(new_scenario, settings, out_dir=base / "fresh", jobs=args.jobs)
        t_fresh = time.perf_counter() - t0
    print(f"scenario: {SCENARIO.relative_to(ROOT)}  new wind: {NEW_WIND.relative_to(ROOT)}")
    print(
        f"settings: M = {settings.drops_per_point}, lattice {settings.resolution_m:g} m, "
        f"at most {settings.max_drops} drops, jobs {args.jobs}"
    )
    for name, result, wall in (("re-plan", replan, t_replan), ("fresh plan", fresh, t_fresh)):
        g = result.regions["guided"]
        carp = g.carp
        where = "none" if carp is None else f"N {carp.north_m:.0f} m E {carp.east_m:.0f} m"
        print(
            f"{name}: {g.n_drops} drops at {len(g.points)} points, wall {wall:.1f} s; LAR "
            f"{g.area_m2 / 1e6:.2f} km^2 in {len(g.polygons)} regions, "
            f"{100 * g.explored_fraction:.0f} % flown ({100 * g.carried_fraction:.0f} % carried), "
            f"stop {g.stop_reason}; CARP {where}"
        )
    ratio = replan.regions["guided"].n_drops / max(fresh.regions["guided"].n_drops, 1)
    print(
        f"re-plan / fresh: {ratio:.2f} of the drops, "
        f"{t_replan / max(t_fresh, 1e-9):.2f} of the wall time"
    )
    u = replan.update
    if u is not None and u.old_carp is not None:
        print(
            f"old CARP N {u.old_carp['north_m']:.0f} m E {u.old_carp['east_m']:.0f} m; "
            f"new CARP {math.nan if math.isnan(u.distance_m) else round(u.distance_m)} m away"
        )
        if u.old_carp_now is not None:
            q = u.old_carp_now
            lo, hi = q.ci
            print(
                f"p at the old CARP under the new wind: {q.p:.2f} ({lo:.2f}-{hi:.2f}, "
                f"{q.drops} drops)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
