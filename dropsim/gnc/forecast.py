"""The forecast wind profile as the flight software is given it (plain arrays).

The flight software never sees the truth's wind; a scenario hands it the forecast (the
nominal wind of the scenario, before any dispersion) as a table of altitude and NED
components, which the ``forecast`` drift model of the guidance reads
(docs/model/guidance.md#drift-from-the-forecast).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dropsim import _fixed_order
from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class WindForecast:
    """A forecast wind profile, linear between its rows and constant beyond them.

    Attributes
    ----------
    altitude_m : ndarray, shape (n,)
        Altitudes above the target's ground, strictly increasing [m].
    north_mps, east_mps : ndarray, shape (n,)
        The wind's NED components at those altitudes (the direction the air moves
        towards) [m/s].
    """

    altitude_m: FloatArray
    north_mps: FloatArray
    east_mps: FloatArray

    def __post_init__(self) -> None:
        for name in ("altitude_m", "north_mps", "east_mps"):
            arr = np.array(getattr(self, name), dtype=np.float64)
            if arr.ndim != 1 or arr.size < 1 or not np.all(np.isfinite(arr)):
                raise ParameterError(name, f"expected a 1-D array of finite values, got {arr!r}")
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        n = self.altitude_m.shape
        if self.north_mps.shape != n or self.east_mps.shape != n:
            raise ValueError("north_mps, east_mps: expected the shape of altitude_m")
        if not np.all(np.diff(self.altitude_m) > 0.0):
            raise ParameterError("altitude_m", "expected strictly increasing altitudes [m]")

    def at_ned_mps(self, altitude_m: float) -> tuple[float, float]:
        """The forecast wind at an altitude, NED [m/s]."""
        alt = self.altitude_m
        return (
            float(np.interp(altitude_m, alt, self.north_mps)),
            float(np.interp(altitude_m, alt, self.east_mps)),
        )

    def mean_ned_mps(self, low_m: float, high_m: float) -> tuple[float, float]:
        """The altitude average of the forecast between two altitudes, NED [m/s] (exact for
        the piecewise-linear profile; the wind at ``low_m`` when the band has no width).

        The two may come in either order.
        """
        lo, hi = (low_m, high_m) if low_m <= high_m else (high_m, low_m)
        if not hi - lo > 1e-9 * max(1.0, abs(hi)):
            return self.at_ned_mps(lo)
        alt = self.altitude_m
        inside = alt[(alt > lo) & (alt < hi)]
        grid = np.concatenate(([lo], inside, [hi]))
        n = np.interp(grid, alt, self.north_mps)
        e = np.interp(grid, alt, self.east_mps)
        dz = np.diff(grid)
        width = hi - lo
        # fixed-order sums (no BLAS: the same bits on every machine)
        return (
            _fixed_order.dot((0.5 * (n[1:] + n[:-1])).tolist(), dz.tolist()) / width,
            _fixed_order.dot((0.5 * (e[1:] + e[:-1])).tolist(), dz.tolist()) / width,
        )
