"""A plan's settings, its constants and the statistics of one release point (p, its Wilson
interval, the stages a point is flown in)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.runner import CampaignError

FloatArray = NDArray[np.float64]

#: Release-heading rules of a plan.
HEADING_RULES = ("into_wind", "towards_target", "scenario")
#: The modes a plan flies: the scenario's guidance law, and no guidance.
MODES = ("guided", "unguided")
#: Confidence level of the Wilson interval of p.
CI_LEVEL = 0.95
_Z = 1.959963984540054  # the standard normal quantile of (1 + CI_LEVEL) / 2
#: Lattice step, the size of the finest cells [m].
DEFAULT_RESOLUTION_M = 50.0
#: The coarse grid has about this many cells across the bound's diameter (at least).
COARSE_CELLS = 8
#: Drops of a point's first stage (then doubling up to M).
FIRST_STAGE_DROPS = 10
#: Drops a mode flies at most unless told (``max_drops``).
DEFAULT_MAX_DROPS = 20_000
#: Most drops at one release point.
MAX_DROPS_PER_POINT = 100_000
#: Most nodes of the plan's lattice (``resolution_m`` over the bound).
MAX_LATTICE_NODES = 250_000
#: Below this wind speed [m/s] "into the wind" has no direction: towards the target instead.
CALM_MPS = 0.1
#: The plan's own files in its folder.
TABLE = "plan.parquet"
SUMMARY = "plan.json"
SETTINGS = "plan_settings.json"
POINTS = "points"
ANCHOR = "anchor"
#: Version of the plan folder's layout this dropsim writes and reads. Version 1 (the ray
#: search, no bound, no digests) is refused in one line: plan again.
PLAN_VERSION = 2
#: Why a mode's search ended.
STOP_REASONS = ("complete", "max_drops")


class PlanError(CampaignError):
    """A plan that cannot start (bad settings, a scenario it cannot plan, another plan in
    the folder), or a plan folder that cannot be read; the message is one line."""


@dataclass(frozen=True, kw_only=True)
class PlanSettings:
    """What a plan asks for.

    Attributes
    ----------
    radius_m : float
        Required radius about the target [m] (> 0).
    probability : float
        Required probability of landing within it (0 < P < 1).
    drops_per_point : int
        Most drops flown at a release point (M >= 1); a point stops earlier once its interval
        is wholly above or below P (:func:`stages`).
    heading : {"into_wind", "towards_target", "scenario"}
        Release heading: into the forecast wind at the release altitude (towards the target
        in calm air), towards the target, or the scenario's own release heading.
    resolution_m : float
        Lattice step, the size of the finest cells [m] (> 0).
    grid_step_m : float or None
        Instead of the search, every node of a lattice of this step over the bound, each at M
        drops (a check of the search; costs many more drops).
    max_drops : int
        Drops a mode flies at most; the search stops there and says what it explored.
    unguided : bool
        Also plan the unguided footprint.
    root_seed : int
        Root seed of every point's campaign (the same at every point).
    criterion : {"radius", "dz"}
        What a drop must do: land within ``radius_m`` of the target, or inside the scenario's
        drop-zone boundary and clear of every hazard (:mod:`dropsim.campaign.dz`).
    """

    radius_m: float = 50.0
    probability: float = 0.9
    drops_per_point: int = 50
    heading: str = "into_wind"
    resolution_m: float = DEFAULT_RESOLUTION_M
    grid_step_m: float | None = None
    max_drops: int = DEFAULT_MAX_DROPS
    unguided: bool = True
    root_seed: int = 0
    criterion: str = "radius"

    def __post_init__(self) -> None:
        if self.criterion not in ("radius", "dz"):
            raise PlanError(f"criterion: expected 'radius' or 'dz', got {self.criterion!r}")
        if not (math.isfinite(self.radius_m) and self.radius_m > 0.0):
            raise PlanError(f"radius_m: expected a radius > 0 m, got {self.radius_m!r}")
        if not (math.isfinite(self.probability) and 0.0 < self.probability < 1.0):
            raise PlanError(f"probability: expected 0 < P < 1, got {self.probability!r}")
        m = self.drops_per_point
        if isinstance(m, bool) or not isinstance(m, int) or not 1 <= m <= MAX_DROPS_PER_POINT:
            raise PlanError(
                f"drops_per_point: expected an integer from 1 to {MAX_DROPS_PER_POINT}, got {m!r}"
            )
        if self.heading not in HEADING_RULES:
            raise PlanError(
                f"heading: expected one of {', '.join(HEADING_RULES)}, got {self.heading!r}"
            )
        if not (math.isfinite(self.resolution_m) and 1.0 <= self.resolution_m <= 1e5):
            raise PlanError(f"resolution_m: expected 1 m to 100 km, got {self.resolution_m!r}")
        g = self.grid_step_m
        if g is not None and not (math.isfinite(g) and 1.0 <= g <= 1e5):
            raise PlanError(f"grid_step_m: expected 1 m to 100 km, got {g!r}")
        n = self.max_drops
        if isinstance(n, bool) or not isinstance(n, int) or not m <= n <= 10**8:
            raise PlanError(
                f"max_drops: expected an integer from drops_per_point ({m}) to 10^8, got {n!r}"
            )

    @property
    def step_m(self) -> float:
        """The lattice step: the grid's, or the resolution [m]."""
        return self.resolution_m if self.grid_step_m is None else self.grid_step_m


# -- statistics of one point ------------------------------------------------------------------


def settings_dict(settings: PlanSettings) -> dict[str, Any]:
    """The settings as a plan's files record them; the default criterion (``radius``) is
    left out, so that a plan made before there were criteria records the same settings."""
    out = asdict(settings)
    if settings.criterion == "radius":
        del out["criterion"]
    return out


def wilson_interval(successes: int, n: int, z: float = _Z) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (``CI_LEVEL`` for the default ``z``).

    Returns ``(0, 1)`` for ``n = 0``.
    """
    if n <= 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def stages(drops_per_point: int) -> tuple[int, ...]:
    """The drops after each stage of a point: :data:`FIRST_STAGE_DROPS`, then doubling, the
    last M (``(10, 20, 40, 50)`` for M = 50; ``(M,)`` for M <= 10)."""
    out = [min(drops_per_point, FIRST_STAGE_DROPS)]
    while out[-1] < drops_per_point:
        out.append(min(drops_per_point, 2 * out[-1]))
    return tuple(out)


def decided(within: int, drops: int, probability: float) -> bool:
    """True when the Wilson interval of ``within`` of ``drops`` lies wholly on one side of P
    (its low end at or above, or its high end below)."""
    lo, hi = wilson_interval(within, drops)
    return lo >= probability or hi < probability


@dataclass(frozen=True, kw_only=True)
class PointResult:
    """The drops of one release point.

    Attributes
    ----------
    mode : {"guided", "unguided"}
    key : str
        The point's folder name under ``OUT/points/``.
    i, j : int
        The point's lattice node: ``north = origin_north + i step``, ``east = origin_east +
        j step``.
    level : int
        The search stage that flew it: 0 the coarse grid, k the k-th refinement
        (-1: flown first by a re-plan, its old CARP or boundary cells).
    north_m, east_m : float
        Release point (its nominal, before the release dispersion), NED [m].
    heading_rad : float
        Release heading [rad].
    drops, within, landed, timeout, diverged, error : int
        Drops flown, those within the radius, and the counts by status.
    median_miss_m : float
        Median miss of the landed drops [m] (NaN if none landed).
    """

    mode: str
    key: str
    i: int
    j: int
    level: int
    north_m: float
    east_m: float
    heading_rad: float
    drops: int
    within: int
    landed: int
    timeout: int
    diverged: int
    error: int
    median_miss_m: float

    @property
    def p(self) -> float:
        """Fraction of the drops that landed within the radius."""
        return self.within / self.drops if self.drops else math.nan

    @property
    def ci(self) -> tuple[float, float]:
        """Wilson interval of :attr:`p` at :data:`CI_LEVEL`."""
        return wilson_interval(self.within, self.drops)

    def outcome(self, probability: float) -> str:
        """``succeeded`` (interval wholly at or above P), ``failed`` (wholly below) or
        ``undecided``."""
        lo, hi = self.ci
        return "succeeded" if lo >= probability else "failed" if hi < probability else "undecided"
