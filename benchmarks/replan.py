"""Benchmark of a re-plan after a new wind (``dropsim plan --update-wind``) against a fresh plan.

The own drop, ``scenarios/own_drop_1500m.yaml`` (1500 m above the ground, 3 km upwind, a
sheared 250-290 deg / 3-9 m/s sounding, a 2.99 kg canopy, its guidance values derived), is
planned under its forecast; then its sounding is made 1 m/s stronger and veered 20 deg
(``scenarios/soundings/own_drop_1500m_plus1mps_rot20.csv``) and the plan is (a) re-planned
from the old one and (b) planned afresh under the new wind, with the same settings. Prints the
drops and the wall time of each, their ratio, and the old and new CARP, their distance and p at
the old CARP under the new wind. The guided mode only (the unguided bound is a small disc).

The settings default to a coarse, cheap plan (M = 10 drops a point, 250 m lattice, at most
10,000 drops a mode: the own drop's plan needs about 2,600) so that the three plans take
tens of minutes on two shared cores; the derived guidance values are those of this checkout.
It also compares the two regions (area, and how far each outline lies from the other) and
prints the bound on the drift's change the re-plan's band uses.

Run:  python benchmarks/replan.py [--jobs 2] [--old PLAN_DIR] [--fresh PLAN_DIR] [--keep DIR]
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from dropsim.campaign.plan import Region

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "own_drop_1500m.yaml"
NEW_WIND = ROOT / "scenarios" / "soundings" / "own_drop_1500m_plus1mps_rot20.csv"


def _segments(region: Region) -> np.ndarray[Any, np.dtype[np.float64]]:
    """Every edge of a region's outline (outer rings and holes): rows (n1, e1, n2, e2) [m]."""
    rows = []
    for poly in region.polygons:
        rings = [(poly["north_m"], poly["east_m"])]
        rings += [(h["north_m"], h["east_m"]) for h in poly["holes"]]
        for north, east in rings:
            for k in range(len(north)):
                rows.append((north[k - 1], east[k - 1], north[k], east[k]))
    return np.array(rows, dtype=float).reshape(-1, 4)


def _farthest_m(a: Region, b: Region) -> float:
    """The farthest any point of a's outline lies from b's outline [m] (a's edges sampled at a
    quarter of a step)."""
    sa, sb = _segments(a), _segments(b)
    if len(sa) == 0 or len(sb) == 0:
        return math.inf if len(sa) != len(sb) else 0.0
    step = a.lattice.step_m / 4.0
    pts = []
    for n1, e1, n2, e2 in sa:
        k = max(1, math.ceil(math.hypot(n2 - n1, e2 - e1) / step))
        t = np.arange(k) / k
        pts.append(np.column_stack([n1 + t * (n2 - n1), e1 + t * (e2 - e1)]))
    p = np.concatenate(pts)
    d = sb[:, 2:] - sb[:, :2]
    rel = p[:, None, :] - sb[None, :, :2]
    t = np.clip((rel * d).sum(-1) / np.maximum((d * d).sum(-1), 1e-12), 0.0, 1.0)
    gap = rel - t[..., None] * d
    return float(np.sqrt((gap * gap).sum(-1)).min(axis=1).max())


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--drops-per-point", type=int, default=10)
    parser.add_argument("--resolution-m", type=float, default=250.0)
    parser.add_argument("--max-drops", type=int, default=10_000)
    parser.add_argument(
        "--old", type=Path, default=None, help="an old plan made with these settings"
    )
    parser.add_argument(
        "--fresh",
        type=Path,
        default=None,
        help="a fresh plan of the new wind made with these settings (read, not flown: its wall "
        "time is then the reading time)",
    )
    parser.add_argument("--keep", type=Path, default=None, help="keep the plans here")
    args = parser.parse_args(argv)

    from dropsim.campaign.plan import PlanSettings, WindUpdate, kinematic_estimate, plan_release
    from dropsim.campaign.plan.replan import drift_change_bound_m
    from dropsim.cli.plan import spend_line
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
        fresh = plan_release(
            new_scenario,
            settings,
            out_dir=base / "fresh" if args.fresh is None else args.fresh,
            jobs=args.jobs,
            resume=args.fresh is not None,
        )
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
        print(f"  {spend_line(g)}")
    r, f = replan.regions["guided"], fresh.regions["guided"]
    print(
        f"re-plan against the fresh plan: area {r.area_m2 / 1e6:.3f} against "
        f"{f.area_m2 / 1e6:.3f} km^2 ({100 * (r.area_m2 / max(f.area_m2, 1.0) - 1):+.1f} %); "
        f"outlines at most {_farthest_m(r, f):.0f} m (re-plan's from the fresh plan's) and "
        f"{_farthest_m(f, r):.0f} m (fresh from re-plan) apart; lattice step "
        f"{settings.resolution_m:g} m"
    )
    shift = math.hypot(
        f.estimate.centre_north_m - r.lattice.origin_north_m,
        f.estimate.centre_east_m - r.lattice.origin_east_m,
    )
    bound = drift_change_bound_m(
        scenario, new_scenario, kinematic_estimate(scenario, settings, "guided").descent_time_s
    )
    print(
        f"the bound moved {shift:.0f} m with the new wind; a descent's drift can change by at "
        f"most {bound:.0f} m more (T max|dw(h) - mean dw|)"
    )
    ratio = r.n_drops / max(f.n_drops, 1)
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
