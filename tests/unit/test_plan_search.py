"""The plan's search on synthetic fields of p (no drop is flown): which features the coarse grid
is guaranteed to find, and what a re-plan after a moved region flies.

A stub flyer stands in for the campaigns: a node's p is 1 or 0 from a function of its
position (one "drop" a point), so the search's logic is checked exactly and in milliseconds.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np
import pytest
from _support import ROOT

from dropsim.campaign.plan import KinematicEstimate, Lattice, PlanSettings, PointResult
from dropsim.campaign.plan.lattice import plan_lattice, region_polygons
from dropsim.campaign.plan.region import node_field
from dropsim.campaign.plan.replan import (
    array_prior,
    drift_change_bound_m,
    near_boundary,
    prior_from_plan,
)
from dropsim.campaign.plan.search import Search

Field = Callable[[float, float], bool]


class FieldFlyer:
    """Flies a node by evaluating a field at its position (one drop: p is 0 or 1; with P = 0.8
    a miss is decided, its Wilson interval reaching 0.79)."""

    def __init__(self, field: Field, settings: PlanSettings) -> None:
        self.field = field
        self.settings = settings
        self.flown = 0

    def fly(
        self,
        mode: str,
        lattice: Lattice,
        nodes: Iterable[tuple[int, int]],
        known: dict[tuple[int, int], PointResult],
        level: int,
        spent: list[int],
    ) -> bool:
        for i, j in sorted(set(nodes)):
            if (i, j) in known:
                continue
            north, east = lattice.position(i, j)
            hit = int(self.field(north, east))
            known[(i, j)] = PointResult(
                mode=mode, key=f"{i},{j}", i=i, j=j, level=level, north_m=north, east_m=east,
                heading_rad=0.0, drops=1, within=hit, landed=1, timeout=0, diverged=0, error=0,
                median_miss_m=0.0,
            )  # fmt: skip
            self.flown += 1
            spent[0] += 1
        return True


SETTINGS = PlanSettings(drops_per_point=1, probability=0.8, resolution_m=50.0, unguided=False)


def bound(centre_north_m: float, centre_east_m: float, radius_m: float) -> KinematicEstimate:
    return KinematicEstimate(
        descent_time_s=100.0, glide_reach_m=radius_m, margin_m=0.0, drift_north_m=0.0,
        drift_east_m=0.0, centre_north_m=centre_north_m, centre_east_m=centre_east_m,
        radius_m=radius_m,
    )  # fmt: skip


def search(
    field: Field,
    est: KinematicEstimate,
    lattice: Lattice | None = None,
    prior: object = None,
    near: np.ndarray | None = None,
) -> tuple[Search, np.ndarray, FieldFlyer]:
    """Run the search; returns it, the decision at every node and the flyer."""
    flyer = FieldFlyer(field, SETTINGS)
    lat = plan_lattice(est, SETTINGS) if lattice is None else lattice
    s = Search(flyer, "guided", est, lat, prior, near)  # type: ignore[arg-type]
    leaves = s.run()
    inside = (node_field(s, leaves) >= SETTINGS.probability) & s.reach
    return s, inside, flyer


def test_an_island_holding_a_disc_of_the_coarse_cells_diagonal_is_always_found() -> None:
    """docs/validation/plan-search.md's bound: a feature of p >= P that holds a disc of diameter
    sqrt(2) C (C the coarse grid's spacing) holds a coarse node (no point is farther than
    C / sqrt(2) from one), so the cells about that node are split and the feature is found,
    wherever it lies (found: some of its nodes decided inside, none outside it; its edge is
    traced only where it crosses a split cell); a disc a third of that wide, placed between
    coarse nodes, is not (the limit is real)."""
    est = bound(0.0, 0.0, 2000.0)
    lat = plan_lattice(est, SETTINGS)
    spacing = lat.coarse * lat.step_m
    assert spacing == 800.0  # a 50 m lattice, 16 steps a coarse cell
    rng = np.random.default_rng(7)
    found: list[float] = []
    radius = spacing / math.sqrt(2.0) + 1e-6
    for _ in range(40):
        cn, ce = rng.uniform(-900.0, 900.0, size=2)

        def island(n: float, e: float, cn: float = cn, ce: float = ce) -> bool:
            return math.hypot(n - cn, e - ce) <= radius

        s, inside, _ = search(island, est, lat)
        north, east = lat.grids()
        truth = (np.hypot(north - cn, east - ce) <= radius) & s.reach
        assert inside.any()  # found
        assert not np.any(inside & ~truth)  # and nothing outside it taken for it
        found.append(inside.sum() / truth.sum())
    print(f"found share of the island's nodes: min {min(found):.2f}, median {np.median(found):.2f}")
    # a narrow island in the middle of a coarse cell: no coarse node in it, so it is missed
    cn, ce = lat.position(lat.coarse // 2, lat.coarse // 2)
    _, inside, _ = search(lambda n, e: math.hypot(n - cn, e - ce) <= radius / 3.0, est, lat)
    assert not inside.any()


@pytest.mark.parametrize("shift", [(0.0, 0.0), (430.0, -170.0)])
def test_a_re_plan_of_a_moved_region_flies_its_boundary_cells_and_keeps_the_rest(
    shift: tuple[float, float],
) -> None:
    """An elliptic region moved exactly with the bound (the drift's change, which a re-plan's
    prior applies): the re-plan flies the corners of the old boundary's coarse cells, finds
    them agreeing with the moved old region and keeps it, at under half the nodes of a fresh
    search, with the same region to the lattice's resampling (every differing node within one
    step of the true edge)."""
    dn, de = shift

    def region(cn: float, ce: float) -> Field:
        return lambda n, e: ((n - cn) / 900.0) ** 2 + ((e - ce) / 500.0) ** 2 <= 1.0

    old_est, new_est = bound(0.0, 0.0, 1500.0), bound(dn, de, 1500.0)
    old, old_inside, _ = search(region(0.0, 0.0), old_est)
    old_doc = {
        "polygons": region_polygons(old.lattice, old_inside),
        "bound": {"centre_north_m": 0.0, "centre_east_m": 0.0},
    }
    lat = plan_lattice(new_est, SETTINGS, like=old.lattice)
    values = prior_from_plan(old_doc, lat, dn, de)
    near = near_boundary(values, lat.step_m, 200.0)  # a band of 200 m about the old boundary
    new_field = region(dn, de)
    _, re_inside, re_flyer = search(new_field, new_est, lat, array_prior(values), near)
    _, _, fresh_flyer = search(new_field, new_est)
    north, east = lat.grids()
    truth = ((north - dn) / 900.0) ** 2 + ((east - de) / 500.0) ** 2 <= 1.0
    edge = np.abs(np.hypot((north - dn) / 900.0, (east - de) / 500.0) - 1.0) * 500.0
    assert not np.any((re_inside != truth) & (edge > 1.5 * lat.step_m))
    print(f"re-plan {re_flyer.flown} nodes, fresh {fresh_flyer.flown}")
    assert re_flyer.flown <= fresh_flyer.flown / 2


def test_the_drift_change_bound_is_zero_for_the_same_wind_and_below_the_whole_change() -> None:
    """drift_change_bound_m: no change, no bound; the own drop's sounding 1 m/s stronger and
    veered 20 deg changes more at the top than at the ground, so the bound is above 0 and at
    most T times the largest change of the wind at an altitude (less its mean)."""
    from dropsim.io.scenario_identity import scenario_with_wind
    from dropsim.io.scenario_reader import load_scenario
    from dropsim.scenario import forecast_wind_ned_mps

    path = ROOT / "scenarios" / "own_drop_1500m.yaml"
    old = load_scenario(path)
    new, _ = scenario_with_wind(
        path, ROOT / "scenarios/soundings/own_drop_1500m_plus1mps_rot20.csv"
    )
    assert drift_change_bound_m(old, old, 300.0) == 0.0
    bound = drift_change_bound_m(old, new, 300.0)
    largest = max(
        math.hypot(*np.subtract(forecast_wind_ned_mps(new.nominal.wind, z),
                                forecast_wind_ned_mps(old.nominal.wind, z)))
        for z in np.linspace(0.0, 1500.0, 31)
    )  # fmt: skip
    assert 0.0 < bound <= 2.0 * 300.0 * largest
