"""The ground under the vehicle: a terrain given on a regular grid in the drop's NED frame.

The drop's frame has its origin on the ground at the *site* (``DropConfig.ground_elevation_m``
above mean sea level); without a terrain the ground is the plane ``down = 0``. A
:class:`Terrain` replaces that plane by heights on a regular north/east grid, interpolated
bilinearly inside each cell. It holds plain arrays only: reading a file (a GeoTIFF, the plain
grid format) is the io layer's work (:mod:`dropsim.io.terrain`), so the truth layer never
sees a file format.

The closed loop (:mod:`dropsim.sim`) asks two things of it each control period:
:meth:`Terrain.first_contact`, the first RK4 state of the period at or below the ground
(or one that has left the grid, an error), and :meth:`Terrain.crossing`, where between the
last state above the ground and the first at or below it the path meets the ground. Both
reduce exactly (bit for bit) to the flat ground's test ``down >= 0`` and its interpolation
``f = -down0 / (down1 - down0)`` when every height is 0.

See ``docs/model/atmosphere-and-site.md#terrain``.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Most grid nodes a terrain may have (4 million, 32 MB of heights): a 60 km square at 30 m.
#: Every worker of a campaign receives the whole grid.
MAX_TERRAIN_NODES = 4_000_000
#: Heights a terrain may have above or below its datum [m] (the Earth's relief).
MAX_RELIEF_M = 9_000.0
#: A crossing is refined until the path is within this of the ground [m]: far below a
#: terrain file's own accuracy, far above the round-off of a plane (about 1e-12 m).
CROSSING_TOLERANCE_M = 1e-6
_MAX_CROSSING_ITERATIONS = 60

# State indices (those of dropsim.truth.dynamics, restated: truth components exchange
# plain arrays only, see the import contracts in pyproject.toml).
_IX_N, _IX_E, _IX_D = 0, 1, 2


class TerrainExtentError(ValueError):
    """The path left the terrain's grid: the ground there is unknown (a drop's error row)."""


def _axis(name: str, values: FloatArray) -> FloatArray:
    arr = np.ascontiguousarray(values, dtype=np.float64)
    if arr.ndim != 1 or arr.size < 2:
        raise ValueError(f"{name}: expected a 1-D array of at least 2 grid lines")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: expected finite values")
    if np.any(np.diff(arr) <= 0.0):
        raise ValueError(f"{name}: expected strictly increasing values")
    return arr


@dataclass(frozen=True, eq=False)
class Terrain:
    """Ground heights on a regular grid, bilinear in each cell.

    Parameters
    ----------
    north_m : ndarray, shape (n,)
        North coordinates of the grid lines, strictly increasing [m], NED about the site.
    east_m : ndarray, shape (m,)
        East coordinates of the grid lines, strictly increasing [m], NED about the site.
    height_m : ndarray, shape (n, m)
        Height of the ground above the site's ground (``-down``) at each node [m]:
        ``height_m[i, j]`` is at ``(north_m[i], east_m[j])``. The io layer subtracts the
        site's elevation from the file's elevations (a terrain at the site's elevation is
        0 everywhere).

    Notes
    -----
    Two terrains are equal when their arrays are (``__eq__`` and ``__hash__`` use the bytes),
    so a scenario holding one compares and hashes as before.
    """

    north_m: FloatArray
    east_m: FloatArray
    height_m: FloatArray
    #: The highest node above the site's ground [m] (computed).
    highest_m: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        north = _axis("north_m", self.north_m)
        east = _axis("east_m", self.east_m)
        height = np.ascontiguousarray(self.height_m, dtype=np.float64)
        if height.shape != (north.size, east.size):
            raise ValueError(
                f"height_m: expected shape ({north.size}, {east.size}) (north, east), "
                f"got {height.shape}"
            )
        if height.size > MAX_TERRAIN_NODES:
            raise ValueError(
                f"height_m: expected at most {MAX_TERRAIN_NODES} nodes, got {height.size}"
            )
        if not np.all(np.isfinite(height)):
            raise ValueError("height_m: expected finite heights (no missing-data nodes)")
        if np.any(np.abs(height) > MAX_RELIEF_M):
            raise ValueError(f"height_m: expected heights within {MAX_RELIEF_M:g} m of the datum")
        for name, arr in (("north_m", north), ("east_m", east), ("height_m", height)):
            arr.flags.writeable = False
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "highest_m", float(height.max()))

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Terrain):
            return NotImplemented
        return all(
            a.shape == b.shape and a.tobytes() == b.tobytes()
            for a, b in zip(self._arrays(), other._arrays(), strict=True)
        )

    def __hash__(self) -> int:
        return hash(self.digest())

    def _arrays(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        return self.north_m, self.east_m, self.height_m

    def digest(self) -> str:
        """SHA-256 of the grid (its shape and every value's bytes), hexadecimal."""
        h = hashlib.sha256()
        for arr in self._arrays():
            h.update(repr(arr.shape).encode())
            h.update(arr.tobytes())
        return h.hexdigest()

    @classmethod
    def flat(
        cls, height_m: float, north_m: tuple[float, float], east_m: tuple[float, float]
    ) -> Terrain:
        """A level ground ``height_m`` above the site's over a rectangle [m]."""
        return cls(
            north_m=np.array(north_m, dtype=np.float64),
            east_m=np.array(east_m, dtype=np.float64),
            height_m=np.full((2, 2), float(height_m)),
        )

    def extent_text(self) -> str:
        """The grid's extent, for messages."""
        n, e = self.north_m, self.east_m
        return f"north {n[0]:.6g} to {n[-1]:.6g} m, east {e[0]:.6g} to {e[-1]:.6g} m"

    def contains(self, north_m: FloatArray, east_m: FloatArray) -> NDArray[np.bool_]:
        """Whether each point lies within the grid (edges included)."""
        n, e = self.north_m, self.east_m
        inside = (north_m >= n[0]) & (north_m <= n[-1]) & (east_m >= e[0]) & (east_m <= e[-1])
        return np.asarray(inside, dtype=np.bool_)

    def heights(self, north_m: FloatArray, east_m: FloatArray) -> FloatArray:
        """Ground height above the site's ground at points inside the grid [m].

        Parameters
        ----------
        north_m, east_m : ndarray, shape (k,)
            Points, NED [m]; each must lie inside the grid (:meth:`contains`).

        Returns
        -------
        ndarray, shape (k,)
            The bilinear interpolation of the cell's four nodes. A plane is reproduced to
            round-off; a cell whose nodes are equal gives their value exactly.
        """
        north = np.asarray(north_m, dtype=np.float64)
        east = np.asarray(east_m, dtype=np.float64)
        i = np.clip(
            np.searchsorted(self.north_m, north, side="right") - 1, 0, self.north_m.size - 2
        )
        j = np.clip(np.searchsorted(self.east_m, east, side="right") - 1, 0, self.east_m.size - 2)
        n0, n1 = self.north_m[i], self.north_m[i + 1]
        e0, e1 = self.east_m[j], self.east_m[j + 1]
        t = (north - n0) / (n1 - n0)
        u = (east - e0) / (e1 - e0)
        h = self.height_m
        # as a + t (b - a): equal nodes give their value exactly (a level cell is level)
        south = h[i, j] + u * (h[i, j + 1] - h[i, j])
        north_side = h[i + 1, j] + u * (h[i + 1, j + 1] - h[i + 1, j])
        return np.asarray(south + t * (north_side - south), dtype=np.float64)

    def height_at(self, north_m: float, east_m: float) -> float:
        """Ground height above the site's ground at one point [m]; outside the grid a
        :class:`TerrainExtentError`."""
        pts_n, pts_e = np.array([north_m]), np.array([east_m])
        if not bool(self.contains(pts_n, pts_e)[0]):
            raise TerrainExtentError(
                f"terrain: the point north {north_m:.1f} m, east {east_m:.1f} m is outside "
                f"the terrain's extent ({self.extent_text()})"
            )
        return float(self.heights(pts_n, pts_e)[0])

    def first_contact(self, states: FloatArray, n_rows: int) -> int | None:
        """The first of ``states[1:n_rows + 1]`` at or below the ground (its row), or None.

        Parameters
        ----------
        states : ndarray, shape (>= n_rows + 1, 12)
            A control period's RK4 states, row 0 the period's start (above the ground).
        n_rows : int
            Rows written after row 0.

        Raises
        ------
        TerrainExtentError
            A state of the period outside the grid: the ground under it is unknown.
        """
        rows = states[1 : n_rows + 1]
        north, east = rows[:, _IX_N], rows[:, _IX_E]
        outside = ~self.contains(north, east)
        if outside.any():
            k = int(np.argmax(outside))
            raise TerrainExtentError(
                f"terrain: the path leaves the terrain's extent at north {north[k]:.1f} m, "
                f"east {east[k]:.1f} m ({self.extent_text()}); the ground there is unknown"
            )
        altitude = -rows[:, _IX_D]
        near = np.flatnonzero(altitude <= self.highest_m)
        if near.size == 0:
            return None
        below = altitude[near] <= self.heights(north[near], east[near])
        if not below.any():
            return None
        return int(near[np.argmax(below)]) + 1

    def crossing(self, prev: FloatArray, new: FloatArray) -> float:
        """Fraction ``f`` of the step from ``prev`` (above the ground) to ``new`` (at or below
        it) where the straight path between them meets the ground.

        The first estimate is the secant of the clearance (altitude minus ground height) at
        the two ends, exact on a plane; it is refined by regula falsi until the clearance is
        within :data:`CROSSING_TOLERANCE_M`. With every height 0 it is the flat ground's
        ``-down0 / (down1 - down0)``, to the bit.
        """
        g0 = self._clearance(prev)
        g1 = self._clearance(new)
        f = g0 / (g0 - g1) if g0 != g1 else 1.0
        lo, hi, side = 0.0, 1.0, 0
        for _ in range(_MAX_CROSSING_ITERATIONS):
            g = self._clearance(prev + f * (new - prev))
            if abs(g) <= CROSSING_TOLERANCE_M or hi - lo <= 1e-15:
                break
            # regula falsi, Illinois variant: an end kept twice has its clearance halved
            if g > 0.0:
                lo, g0 = f, g
                g1 = g1 / 2.0 if side == 1 else g1
                side = 1
            else:
                hi, g1 = f, g
                g0 = g0 / 2.0 if side == -1 else g0
                side = -1
            f = lo + (hi - lo) * (g0 / (g0 - g1))
        return f

    def minus(self, datum_m: float) -> Terrain:
        """The same grid with ``datum_m`` subtracted from every height (heights above
        another datum: a file's elevations above the frame's ground)."""
        return Terrain(north_m=self.north_m, east_m=self.east_m, height_m=self.height_m - datum_m)

    def clearance_m(self, state: FloatArray) -> float:
        """Height of a state above the ground under it [m]; outside the grid a
        :class:`TerrainExtentError`."""
        return float(-state[_IX_D]) - self.height_at(float(state[_IX_N]), float(state[_IX_E]))

    def _clearance(self, state: FloatArray) -> float:
        north, east = state[_IX_N : _IX_N + 1], state[_IX_E : _IX_E + 1]
        return float(-state[_IX_D] - self.heights(north, east)[0])
