"""The search of one mode over its lattice: the coarse grid, then the cells where p crosses P
split down to the lattice step (a re-plan: the old plan's decisions as its prior)."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.plan.bound import KinematicEstimate
from dropsim.campaign.plan.fly import Flyer
from dropsim.campaign.plan.lattice import Lattice, reachable_mask
from dropsim.campaign.plan.points import PointResult

Prior = Callable[[int, int], float]


class Search:
    """The search of one mode over its lattice (see the module's text)."""

    def __init__(
        self,
        flyer: Flyer,
        mode: str,
        est: KinematicEstimate,
        lattice: Lattice,
        prior: Prior | None,
        near: NDArray[np.bool_] | None = None,
    ) -> None:
        self.flyer = flyer
        self.near = near
        self.mode = mode
        self.est = est
        self.lattice = lattice
        self.prior = prior
        self.reach = reachable_mask(lattice, est)
        self.known: dict[tuple[int, int], PointResult] = {}
        self.spent = [0]
        self.P = flyer.settings.probability
        self.complete = True

    def reachable(self, i: int, j: int) -> bool:
        h = self.lattice.half
        return bool(-h <= i <= h and -h <= j <= h and self.reach[i + h, j + h])

    def value(self, i: int, j: int) -> float | None:
        """p at a node: flown, 0 outside the bound, the prior's, or None (not known)."""
        q = self.known.get((i, j))
        if q is not None:
            return q.p
        if not self.reachable(i, j):
            return 0.0
        if self.prior is not None:
            return self.prior(i, j)
        return None

    def fly(self, nodes: Iterable[tuple[int, int]], level: int) -> bool:
        nodes = [n for n in nodes if self.reachable(*n)]
        ok = self.flyer.fly(self.mode, self.lattice, nodes, self.known, level, self.spent)
        self.complete = self.complete and ok
        return ok

    @staticmethod
    def corners(cell: tuple[int, int, int]) -> list[tuple[int, int]]:
        i, j, s = cell
        return [(i, j), (i + s, j), (i, j + s), (i + s, j + s)]

    def classify(self, cell: tuple[int, int, int]) -> str:
        """``inside``, ``outside`` (settled), ``split`` (corners disagree, or all fail and
        one's interval reaches P), ``carried`` (a re-plan's cell whose flown corners all agree
        with the old plan and that holds some of its boundary: the old plan's decisions inside
        it are kept) or ``unknown`` (a corner not known)."""
        values = [self.value(*c) for c in self.corners(cell)]
        if any(v is None for v in values):
            return "unknown"
        inside = [v is not None and v >= self.P for v in values]
        if self.prior is not None and self._agrees(cell):
            # a re-plan refines only where a decision changed: a cell whose flown corners all
            # agree with the old plan keeps the old plan's decisions, its boundary included
            # (the old plan split it as far as it needed, under the old wind)
            if self.holds_old_boundary(cell):
                return "carried"
            return "inside" if all(inside) else "outside"
        if all(inside):
            return "inside"
        could = any(
            (q := self.known.get(c)) is not None and q.ci[1] >= self.P for c in self.corners(cell)
        )
        if not any(inside) and not could:
            return "outside"
        return "split"

    def _agrees(self, cell: tuple[int, int, int]) -> bool:
        """Whether every flown corner of a cell has the old plan's decision."""
        assert self.prior is not None
        prior = self.prior
        return all(
            (self.known[c].p >= self.P) == (prior(*c) >= self.P)
            for c in self.corners(cell)
            if c in self.known
        )

    def holds_old_boundary(self, cell: tuple[int, int, int]) -> bool:
        """Whether the old plan's decisions (moved with the bound) differ among a cell's
        lattice nodes, its edges included: the cell holds some of the old region's boundary."""
        assert self.prior is not None
        i, j, s = cell
        states = {
            self.value(i + di, j + dj) >= self.P  # type: ignore[operator]
            for di in range(s + 1)
            for dj in range(s + 1)
        }
        return len(states) > 1

    def _near(self, cell: tuple[int, int, int]) -> bool:
        """Whether a cell has a node within a re-plan's band about the old boundary."""
        if self.near is None:
            return False
        h = self.lattice.half
        i, j, s = cell
        return bool(self.near[i + h : i + h + s + 1, j + h : j + h + s + 1].any())

    def coarse_cells(self) -> list[tuple[int, int, int]]:
        h, c = self.lattice.half, self.lattice.coarse
        cells = []
        for i in range(-h, h, c):
            for j in range(-h, h, c):
                if self.reach[i + h : i + h + c + 1, j + h : j + h + c + 1].any():
                    cells.append((i, j, c))
        return cells

    def run(self, seeds: Sequence[tuple[int, int]] = ()) -> list[tuple[tuple[int, int, int], str]]:
        """Search; returns the leaves with their state (``inside``, ``outside``, ``split``:
        a cell of the finest size whose corners disagree, ``pending``: not reached)."""
        cells = self.coarse_cells()
        if self.prior is None:
            self.fly(sorted({n for cell in cells for n in self.corners(cell)}), 0)
        else:
            self._update_flood(cells, seeds)
        leaves: list[tuple[tuple[int, int, int], str]] = []
        level = 0
        while cells:
            if not self.complete:
                leaves.extend((cell, "pending") for cell in cells)
                break
            to_split = []
            for cell in cells:
                state = self.classify(cell)
                if state == "unknown":
                    state = "pending"
                if state == "split" and cell[2] > 1:
                    to_split.append(cell)
                else:
                    leaves.append((cell, state))
            children = [
                (i + di, j + dj, s // 2)
                for i, j, s in to_split
                for di in (0, s // 2)
                for dj in (0, s // 2)
            ]
            level += 1
            if children:
                self.fly(sorted({n for cell in children for n in self.corners(cell)}), level)
                if not self.complete:  # the budget ran out: the cells to split are not done
                    leaves.extend((cell, "pending") for cell in to_split)
                    break
            cells = children
        return leaves

    def _update_flood(
        self, cells: list[tuple[int, int, int]], seeds: Sequence[tuple[int, int]]
    ) -> None:
        """A re-plan's first points and its search for changed decisions on the coarse grid:
        the seeds (the old CARP) and the corners of the cells that hold some of the old
        region's boundary (:meth:`holds_old_boundary`) or come within the band ``near`` of it,
        then, while a node flown disagrees
        with the old plan, the coarse nodes about it, and the corners of every cell to split."""
        assert self.prior is not None
        prior = self.prior
        c = self.lattice.coarse
        first = set(seeds)
        for cell in cells:
            if self.holds_old_boundary(cell) or self._near(cell):
                first.update(self.corners(cell))
        if not self.fly(sorted(first), -1):
            return
        while True:
            want: set[tuple[int, int]] = set()
            for (i, j), q in self.known.items():
                if (q.p >= self.P) == (prior(i, j) >= self.P):
                    continue
                bi, bj = c * math.floor(i / c), c * math.floor(j / c)
                for di in range(-c, 2 * c + 1, c):
                    for dj in range(-c, 2 * c + 1, c):
                        want.add((bi + di, bj + dj))
            for cell in cells:
                if self.classify(cell) == "split":
                    want.update(self.corners(cell))
            want = {n for n in want if n not in self.known and self.reachable(*n)}
            if not want or not self.fly(sorted(want), 0):
                return
