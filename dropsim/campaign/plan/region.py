"""The LAR of one mode as far as the search got (:class:`Region`), built from the search's
leaves, and the outcome of a plan (:class:`PlanResult`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.plan.bound import KinematicEstimate
from dropsim.campaign.plan.lattice import Lattice, region_polygons
from dropsim.campaign.plan.points import CALM_MPS, FloatArray, PlanSettings, PointResult
from dropsim.campaign.plan.search import Search
from dropsim.scenario import Scenario, mean_wind_below_ned_mps

if TYPE_CHECKING:
    from dropsim.campaign.plan.fly import RampAnchor
    from dropsim.campaign.plan.replan import UpdateReport


@dataclass(frozen=True, kw_only=True)
class Region:
    """The LAR of one mode, as far as the search got.

    Attributes
    ----------
    mode : str
    estimate : KinematicEstimate
        The bound searched.
    lattice : Lattice
    polygons : tuple of dict
        The region's polygons (:func:`region_polygons`); empty for an empty region.
    area_m2 : float
        Area of the region: its lattice nodes times ``step_m^2`` [m^2].
    carp : PointResult or None
        The CARP (``None``: no point flown has p >= P).
    best : PointResult
        The flown point with the highest p (the CARP when there is one).
    points : tuple of PointResult
        Every point flown, in flight order.
    explored_fraction : float
        Fraction of the bound's lattice nodes whose decision rests on points flown (the
        rest: cells the search did not reach before ``max_drops``, or a re-plan's cells
        carried from the old plan).
    carried_fraction : float
        Fraction of the bound's nodes decided by a re-plan's old plan (0 for a plan).
    stop_reason : {"complete", "max_drops"}
    drops_by_level : dict of int to int
        Drops spent at each search stage (0 the coarse grid, -1 a re-plan's first points).
    boundary_drops : int
        Drops at points within one lattice step of a node of the other decision.
    inside : ndarray of bool
        The decision at every lattice node (``[i + half, j + half]``): p, flown or
        interpolated, at least P, within the bound.
    extent : dict of str to float
        ``upwind_m``, ``downwind_m`` (signed positions along the forecast wind's direction
        relative to the target of the region's farthest upwind and downwind edges; upwind is
        negative), ``crosswind_left_m``, ``crosswind_right_m`` (the same across it, right of
        the wind positive) [m]; NaN for an empty region.
    """

    mode: str
    estimate: KinematicEstimate
    lattice: Lattice
    polygons: tuple[dict[str, Any], ...]
    area_m2: float
    carp: PointResult | None
    best: PointResult
    points: tuple[PointResult, ...]
    probability: float
    explored_fraction: float
    carried_fraction: float
    stop_reason: str
    drops_by_level: dict[int, int]
    boundary_drops: int
    inside: NDArray[np.bool_]
    extent: dict[str, float] = field(default_factory=dict)

    @property
    def n_drops(self) -> int:
        """Drops flown for this region."""
        return sum(p.drops for p in self.points)

    @property
    def n_undecided(self) -> int:
        """Points whose interval straddles P."""
        return sum(q.outcome(self.probability) == "undecided" for q in self.points)

    @property
    def empty(self) -> bool:
        """True when no release point flown has p >= P."""
        return self.carp is None

    @property
    def shown_empty(self) -> bool:
        """True only when the region is empty, every cell of the bound was flown and no
        point's interval reaches P."""
        return (
            self.empty
            and self.stop_reason == "complete"
            and self.explored_fraction >= 1.0
            and all(q.ci[1] < self.probability for q in self.points)
        )


@dataclass(frozen=True, kw_only=True)
class PlanResult:
    """Outcome of :func:`plan_release`.

    Attributes
    ----------
    settings : PlanSettings
    regions : dict of str to Region
        ``"guided"`` and, unless switched off, ``"unguided"``.
    wind_axis_rad : float
        Direction the forecast mean wind below the release blows towards [rad] (the axis of
        the extents).
    n_drops : int
        Drops of every point of the plan.
    n_flown : int
        Drops flown by this invocation at the plan's points (the rest were on disk).
    out_dir : Path
    scenario : Scenario or None
        The scenario the points flew: the one given, or with its ramp anchored.
    anchor : RampAnchor or None
        Where the plan started a ramp the scenario starts at each drop's TIP
        (:func:`anchor_ramp`); None when the scenario's truth does not depend on the law.
    update : UpdateReport or None
        A re-plan's old and new CARP (:func:`plan_release` with ``update``).
    """

    settings: PlanSettings
    regions: dict[str, Region]
    wind_axis_rad: float
    n_drops: int
    n_flown: int
    out_dir: Path
    scenario: Scenario | None = None
    anchor: RampAnchor | None = None
    update: UpdateReport | None = None

    @property
    def stopped(self) -> bool:
        """True when a mode's search stopped at ``max_drops``."""
        return any(r.stop_reason == "max_drops" for r in self.regions.values())


def node_field(search: Search, leaves: list[tuple[tuple[int, int, int], str]]) -> FloatArray:
    """p at every lattice node: flown, or the bilinear interpolation of its leaf's corners
    (0 outside the bound)."""
    lat = search.lattice
    h = lat.half
    out = np.zeros((2 * h + 1, 2 * h + 1))
    for (i, j, s), state in leaves:
        if state == "carried" and search.prior is not None:
            prior = search.prior
            for di in range(s + 1):
                for dj in range(s + 1):
                    out[i + di + h, j + dj + h] = prior(i + di, j + dj)
            continue
        v = [search.value(*n) for n in Search.corners((i, j, s))]
        v00, v10, v01, v11 = (0.0 if x is None else x for x in v)
        t = np.linspace(0.0, 1.0, s + 1)
        a, b = np.meshgrid(t, t, indexing="ij")
        out[i + h : i + h + s + 1, j + h : j + h + s + 1] = (
            (1 - a) * (1 - b) * v00 + a * (1 - b) * v10 + (1 - a) * b * v01 + a * b * v11
        )
    for (i, j), q in search.known.items():
        out[i + h, j + h] = q.p
    out[~search.reach] = 0.0
    return out


def explored_fractions(
    search: Search, leaves: list[tuple[tuple[int, int, int], str]]
) -> tuple[float, float]:
    """Fractions of the bound's nodes decided by flown points and by a re-plan's prior."""
    h = search.lattice.half
    flown = np.zeros_like(search.reach)
    for (i, j, s), state in leaves:
        if state in ("pending", "carried"):
            continue
        corners = [n for n in Search.corners((i, j, s)) if search.reachable(*n)]
        if all(n in search.known for n in corners):
            flown[i + h : i + h + s + 1, j + h : j + h + s + 1] = True
    for i, j in search.known:
        flown[i + h, j + h] = True
    total = int(search.reach.sum())
    if total == 0:
        return 1.0, 0.0
    explored = float(np.sum(flown & search.reach)) / total
    carried = 0.0
    if search.prior is not None and search.complete:
        carried = 1.0 - explored
    return explored, carried


def _distance_to_outside(q: PointResult, lattice: Lattice, inside: NDArray[np.bool_]) -> float:
    """Distance from a point to the nearest node not in the region [m]."""
    north, east = lattice.grids()
    outside = ~inside
    if not outside.any():
        return math.inf
    return float(np.min(np.hypot(north[outside] - q.north_m, east[outside] - q.east_m)))


def _extent(
    scenario: Scenario, lattice: Lattice, inside: NDArray[np.bool_], axis_rad: float
) -> dict[str, float]:
    keys = ("upwind_m", "downwind_m", "crosswind_left_m", "crosswind_right_m")
    if not inside.any():
        return dict.fromkeys(keys, math.nan)
    north, east = lattice.grids()
    half = 0.5 * lattice.step_m
    tn, te = scenario.nominal.target_north_m, scenario.nominal.target_east_m
    c, s = math.cos(axis_rad), math.sin(axis_rad)
    # the corners of the region's squares
    n = np.concatenate([north[inside] + dn for dn in (-half, half) for _ in (0, 1)])
    e = np.concatenate([east[inside] + de for _ in (0, 1) for de in (-half, half)])
    along = c * (n - tn) + s * (e - te)
    across = -s * (n - tn) + c * (e - te)
    return dict(
        zip(
            keys,
            (float(along.min()), float(along.max()), float(across.min()), float(across.max())),
            strict=True,
        )
    )


def region_of(
    search: Search,
    leaves: list[tuple[tuple[int, int, int], str]],
    scenario: Scenario,
    axis_rad: float,
) -> Region:
    lat = search.lattice
    P = search.P
    p_field = node_field(search, leaves)
    inside = (p_field >= P) & search.reach
    points = sorted(search.known.values(), key=lambda q: (q.level, q.i, q.j))
    cands = [q for q in points if q.p >= P]
    carp = None
    if cands:
        top = max(q.p for q in cands)
        tied = [q for q in cands if q.p == top]
        carp = max(tied, key=lambda q: (_distance_to_outside(q, lat, inside), -q.i, -q.j))
    best = carp if carp is not None else max(points, key=lambda q: q.p)
    explored, carried = explored_fractions(search, leaves)
    by_level: dict[int, int] = {}
    for q in points:
        by_level[q.level] = by_level.get(q.level, 0) + q.drops
    h = lat.half
    pad = np.pad(inside, 1, mode="edge")
    edge = np.zeros_like(inside)
    for di, dj in ((0, 1), (2, 1), (1, 0), (1, 2)):
        edge |= pad[di : di + inside.shape[0], dj : dj + inside.shape[1]] != inside
    boundary_drops = sum(q.drops for q in points if edge[q.i + h, q.j + h])
    return Region(
        mode=search.mode,
        estimate=search.est,
        lattice=lat,
        polygons=tuple(region_polygons(lat, inside)),
        area_m2=float(inside.sum()) * lat.step_m**2,
        carp=carp,
        best=best,
        points=tuple(points),
        probability=P,
        explored_fraction=explored,
        carried_fraction=carried,
        stop_reason="complete" if search.complete else "max_drops",
        drops_by_level=dict(sorted(by_level.items())),
        boundary_drops=boundary_drops,
        inside=inside,
        extent=_extent(scenario, lat, inside, axis_rad),
    )


def wind_axis_rad(scenario: Scenario) -> float:
    """Direction the mean forecast wind below the release blows towards [rad] (the assumed
    wind's direction in calm air)."""
    nom = scenario.nominal
    wn, we = mean_wind_below_ned_mps(nom.wind, nom.release_altitude_m)
    if math.hypot(wn, we) < CALM_MPS:
        return nom.assumed_wind_towards_rad
    return math.atan2(we, wn)
