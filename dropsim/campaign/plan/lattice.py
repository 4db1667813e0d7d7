"""The lattice a plan searches, and the region on it: its outline, polygons and holes."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.plan.bound import KinematicEstimate
from dropsim.campaign.plan.points import (
    COARSE_CELLS,
    MAX_LATTICE_NODES,
    FloatArray,
    PlanError,
    PlanSettings,
)

# -- the lattice and the region on it ----------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Lattice:
    """The nodes a search may fly: ``(i, j)`` for ``-half <= i, j <= half`` at
    ``north = origin_north_m + i step_m``, ``east = origin_east_m + j step_m``; the coarse
    grid is every ``coarse``-th node (a power of two; 1 for a dense grid)."""

    origin_north_m: float
    origin_east_m: float
    step_m: float
    half: int
    coarse: int

    def position(self, i: int, j: int) -> tuple[float, float]:
        """The release point of node ``(i, j)``, NED [m]."""
        return (
            snap(self.origin_north_m + i * self.step_m),
            snap(self.origin_east_m + j * self.step_m),
        )

    def grids(self) -> tuple[FloatArray, FloatArray]:
        """North and east of every node, arrays of shape ``(2 half + 1, 2 half + 1)`` indexed
        ``[i + half, j + half]`` [m]."""
        k = np.arange(-self.half, self.half + 1, dtype=float) * self.step_m
        north, east = np.meshgrid(self.origin_north_m + k, self.origin_east_m + k, indexing="ij")
        return north, east


def plan_lattice(
    est: KinematicEstimate, settings: PlanSettings, *, like: Lattice | None = None
) -> Lattice:
    """The lattice over a bound: centred on it, its step the resolution (or the grid's), its
    coarse grid about :data:`COARSE_CELLS` cells across; ``like`` keeps another plan's origin,
    step and coarse grid and only grows to cover this bound (a re-plan).

    Raises
    ------
    PlanError
        More than :data:`MAX_LATTICE_NODES` nodes (a coarser ``resolution_m``).
    """
    if like is not None:
        step, coarse = like.step_m, like.coarse
        on, oe = like.origin_north_m, like.origin_east_m
        reach = math.hypot(est.centre_north_m - on, est.centre_east_m - oe) + est.radius_m
    else:
        step = settings.step_m
        on, oe = est.centre_north_m, est.centre_east_m
        reach = est.radius_m
        coarse = 1
        if settings.grid_step_m is None:
            cells = 2.0 * reach / step / COARSE_CELLS
            coarse = 2 ** max(0, math.ceil(math.log2(cells))) if cells > 1.0 else 1
    half = coarse * math.ceil(reach / step / coarse)
    if (2 * half + 1) ** 2 > MAX_LATTICE_NODES:
        what = "grid_step_m" if settings.grid_step_m is not None else "resolution_m"
        raise PlanError(
            f"{what}: a {step:g} m lattice over the {2 * reach:.0f} m wide bound has "
            f"{(2 * half + 1) ** 2} nodes; expected at most {MAX_LATTICE_NODES} (a coarser step)"
        )
    return Lattice(origin_north_m=on, origin_east_m=oe, step_m=step, half=half, coarse=coarse)


def reachable_mask(lattice: Lattice, est: KinematicEstimate) -> NDArray[np.bool_]:
    """The lattice's nodes inside the bound's disc (``[i + half, j + half]``)."""
    north, east = lattice.grids()
    return np.hypot(north - est.centre_north_m, east - est.centre_east_m) <= est.radius_m


def outline_rings(inside: NDArray[np.bool_]) -> list[list[tuple[int, int]]]:
    """The outline of the union of the unit squares about the ``True`` cells of a mask.

    Returns closed rings (first vertex not repeated) of vertices ``(2 i + 1, 2 j + 1)``-style
    doubled lattice coordinates ``(row, column)``: a square about cell ``(i, j)`` has corners
    ``(2 i - 1 .. 2 i + 1, 2 j - 1 .. 2 j + 1)``. Outer rings run counter-clockwise in
    (column, row) = (east, north), holes clockwise; squares touching at a corner only are
    separate rings (each region is 4-connected).
    """
    rows, cols = inside.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = inside
    edges: dict[tuple[int, int], list[tuple[int, int]]] = {}

    def add(a: tuple[int, int], b: tuple[int, int]) -> None:
        edges.setdefault(a, []).append(b)

    for i, j in zip(*np.nonzero(inside), strict=True):
        r, c = 2 * int(i), 2 * int(j)
        if not pad[i, j + 1]:  # the row below (south): west to east
            add((r - 1, c - 1), (r - 1, c + 1))
        if not pad[i + 1, j + 2]:  # east side: south to north
            add((r - 1, c + 1), (r + 1, c + 1))
        if not pad[i + 2, j + 1]:  # north side: east to west
            add((r + 1, c + 1), (r + 1, c - 1))
        if not pad[i + 1, j]:  # west side: north to south
            add((r + 1, c - 1), (r - 1, c - 1))
    rings: list[list[tuple[int, int]]] = []
    while edges:
        start = min(edges)
        ring = [start]
        prev, here = start, edges[start].pop()
        if not edges[start]:
            del edges[start]
        while here != start:
            ring.append(here)
            outs = edges[here]
            d_in = (here[0] - prev[0], here[1] - prev[1])

            def turn(
                b: tuple[int, int], d_in: tuple[int, int] = d_in, at: tuple[int, int] = here
            ) -> int:
                d = (b[0] - at[0], b[1] - at[1])
                # cross product in (east, north): > 0 a left turn (kept: the same region)
                return d_in[1] * d[0] - d_in[0] * d[1]

            nxt = max(outs, key=turn)
            outs.remove(nxt)
            if not outs:
                del edges[here]
            prev, here = here, nxt
        # drop the vertices in the middle of a straight run
        m = len(ring)
        kept = [
            ring[k]
            for k in range(m)
            if (ring[k][0] - ring[k - 1][0]) * (ring[(k + 1) % m][1] - ring[k][1])
            != (ring[k][1] - ring[k - 1][1]) * (ring[(k + 1) % m][0] - ring[k][0])
        ]
        rings.append(kept)
    return rings


def _signed_area(north: Sequence[float], east: Sequence[float]) -> float:
    """Shoelace area in (east, north): > 0 counter-clockwise."""
    x, y = np.asarray(east, float), np.asarray(north, float)
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def points_in_ring(
    north: FloatArray, east: FloatArray, ring_north: Sequence[float], ring_east: Sequence[float]
) -> NDArray[np.bool_]:
    """Which points lie inside a closed ring (even-odd rule; arrays of any one shape)."""
    inside = np.zeros(np.shape(north), dtype=bool)
    rn, re_ = np.asarray(ring_north, float), np.asarray(ring_east, float)
    for k in range(len(rn)):
        n1, e1, n2, e2 = rn[k - 1], re_[k - 1], rn[k], re_[k]
        if n1 == n2:
            continue
        crosses = (n1 > north) != (n2 > north)
        e_cross = e1 + (north - n1) * (e2 - e1) / (n2 - n1)
        inside ^= crosses & (east < e_cross)
    return inside


def region_polygons(lattice: Lattice, inside: NDArray[np.bool_]) -> list[dict[str, Any]]:
    """The region's polygons: ``north_m``, ``east_m`` (outer ring, counter-clockwise) and
    ``holes`` (rings, clockwise) [m], one a 4-connected region, largest first."""
    h, s = lattice.half, lattice.step_m
    outers: list[dict[str, Any]] = []
    holes: list[tuple[list[float], list[float]]] = []
    for ring in outline_rings(inside):
        north = [snap(lattice.origin_north_m + (r / 2.0 - h) * s) for r, _ in ring]
        east = [snap(lattice.origin_east_m + (c / 2.0 - h) * s) for _, c in ring]
        if _signed_area(north, east) > 0.0:
            outers.append({"north_m": north, "east_m": east, "holes": []})
        else:
            holes.append((north, east))
    for hn, he in holes:
        owners = [
            o
            for o in outers
            if points_in_ring(np.array(hn[:1]), np.array(he[:1]), o["north_m"], o["east_m"])[0]
        ]
        if owners:
            owner = min(owners, key=lambda o: _signed_area(o["north_m"], o["east_m"]))
            owner["holes"].append({"north_m": hn, "east_m": he})
    outers.sort(key=lambda o: -_signed_area(o["north_m"], o["east_m"]))
    return outers


def snap(x_m: float) -> float:
    """A coordinate with the rounding error of the lattice's arithmetic (below 1 nm) made 0, so
    that a point on an axis is written as 0 (a scenario file refuses magnitudes below 1e-12)."""
    return 0.0 if abs(x_m) < 1e-9 else float(x_m)
