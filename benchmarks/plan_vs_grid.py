"""The paper's plan against a denser grid at fewer drops a point (docs/validation/plan-search.md).

Flies ``dropsim plan scenarios/slegers2011_montecarlo.yaml --grid STEP --drops-per-point M``
(every node of a STEP lattice over the bound, M drops each) and compares its guided region
with the committed plan's (the search, ``results/slegers2011_montecarlo_plan``): the areas,
the nodes the two decide differently and how far those lie from the search's boundary, and
the drops. With ``--points PLAN_DIR/points`` (the search's points, kept by
``dropsim plan ... --out PLAN_DIR``), the nodes the search flew are read from there (the first
M drops of a point's campaign are the campaign of M drops), so only the others are flown.

Run:  python benchmarks/plan_vs_grid.py --points /tmp/paperplan/points [--step-m 200] [--m 10]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
PLAN = ROOT / "results" / "slegers2011_montecarlo_plan"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--step-m", type=float, default=200.0)
    parser.add_argument("--m", type=int, default=10, help="drops a grid point")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--points", type=Path, default=None)
    args = parser.parse_args(argv)

    from dropsim.campaign.plan import (
        PlanSettings,
        _settings_doc,
        plan_lattice,
        plan_release,
        points_in_ring,
        read_plan,
    )
    from dropsim.io.scenario_reader import load_scenario

    scenario = load_scenario(SCENARIO)
    plan = read_plan(PLAN)
    settings = PlanSettings(
        grid_step_m=args.step_m,
        drops_per_point=args.m,
        root_seed=scenario.campaign.root_seed,
        unguided=False,
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "grid"
        out.mkdir()
        if args.points is not None:
            shutil.copytree(args.points, out / "points")
        doc = _settings_doc(scenario, settings, None)
        (out / "plan_settings.json").write_text(json.dumps(doc))
        t0 = time.perf_counter()
        result = plan_release(scenario, settings, out_dir=out, jobs=args.jobs, resume=True)
        wall = time.perf_counter() - t0
    grid = result.regions["guided"]
    search = plan["regions"]["guided"]
    lattice = plan_lattice(grid.estimate, settings)
    north, east = lattice.grids()
    in_search = np.zeros(north.shape, dtype=bool)
    for poly in search["polygons"]:
        part = points_in_ring(north, east, poly["north_m"], poly["east_m"])
        for hole in poly["holes"]:
            part &= ~points_in_ring(north, east, hole["north_m"], hole["east_m"])
        in_search |= part
    differ = grid.inside != in_search
    print(f"grid: {args.step_m:g} m, {args.m} drops a point: {grid.n_drops} drops at "
          f"{len(grid.points)} points (flown now {result.n_flown}), wall {wall:.1f} s")  # fmt: skip
    print(f"grid LAR {grid.area_m2 / 1e6:.3f} km^2; the search's {search['area_m2'] / 1e6:.3f} "
          f"km^2 ({search['n_drops']} drops at {search['n_points']} points)")  # fmt: skip
    carp = grid.carp
    if carp is not None:
        print(f"grid best point N {carp.north_m:.0f} E {carp.east_m:.0f}: p = {carp.p:.2f}")
    print(f"nodes decided differently: {int(differ.sum())} of {int(grid.inside.sum())} inside "
          f"the grid's region and {int(in_search.sum())} inside the search's")  # fmt: skip
    for q in grid.points:
        i, j = q.i + lattice.half, q.j + lattice.half
        if differ[i, j]:
            lo, hi = q.ci
            print(f"  N {q.north_m:.0f} E {q.east_m:.0f}: grid p = {q.p:.2f} ({lo:.2f}-{hi:.2f}), "
                  f"search {'inside' if in_search[i, j] else 'outside'}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
