"""Release planning: the launch acceptability region (LAR) and the computed air release point.

For a scenario (its vehicle, target, forecast wind, sensors and dispersions), the LAR at a
required radius R and probability P is the set of release points, at the scenario's release
altitude, from which the drop lands within R of the target with probability at least P. Its
best point is the computed air release point (CARP). docs/guide/plan.md describes the method;
in short:

* Every release point is a campaign of up to M drops of the scenario with the nominal release
  moved there (the release's own dispersion kept as offsets), flown by
  :func:`dropsim.campaign.runner.run_campaign` in its own folder ``OUT/points/<key>/``, with
  the same root seed at every point: drop k of every point meets the same wind, release
  offsets and sensor errors (common random numbers).
* p(x) is the fraction of a point's drops that landed within R (a drop that did not land counts
  as a miss); its interval is the Wilson score interval at :data:`CI_LEVEL`. A point is flown
  in stages of :func:`stages` drops and stops as soon as its interval lies wholly above or
  below P (sequential testing): a point where p is clearly 0 costs the first stage only.
* The search covers everything reachable (:func:`kinematic_estimate`): a disc about the
  release point whose still-air glide is centred on the target after the forecast's drift,
  its radius the still-air glide reach plus a maneuver margin plus R. A lattice of step
  ``resolution_m`` covers the disc; its coarse grid (every ``2^k``-th node, about
  :data:`COARSE_CELLS` cells across the disc) is flown first, then every cell whose corners
  disagree (p >= P at some, not at others), or whose corners all fail but one's interval
  reaches P, is split in four, down to cells of ``resolution_m`` (:class:`_Search`). Regions
  wider than one coarse cell are found, however many.
* Each lattice node's decision is its p (flown) or the bilinear interpolation of its cell's
  corners (a cell not split: its corners agree); the LAR is the union of the lattice squares
  of the nodes with p >= P, its area their number times ``resolution_m^2``, its boundary the
  outline of those squares (:func:`outline_rings`). The CARP is the flown point with the
  highest p, ties to the one farthest inside.
* A plan stops at ``max_drops`` drops a mode: it then says how much of the bound it explored
  and gives no "empty" answer (:attr:`Region.stop_reason`).

The same plan flown with the ``unguided`` law (no control: the canopy glides on its release
heading) gives the unguided footprint. :func:`plan_release` with ``update`` re-plans a finished
plan after a new wind (:class:`WindUpdate`): it flies the old CARP and the old region's
boundary cells first and searches only where the decisions changed.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.runner import CampaignError, run_campaign, shared_dask_scheduler
from dropsim.io.atomic import OutputError, atomic_write, file_sha256, json_safe, lock_folder
from dropsim.io.campaign_folder import scenario_sha256
from dropsim.io.impacts_table import read_impacts
from dropsim.scenario import Scenario, forecast_wind_ned_mps, mean_wind_below_ned_mps
from dropsim.truth.wind import RampWind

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

    def __post_init__(self) -> None:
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


# -- the bound of the search ------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class KinematicEstimate:
    """The outer bound of a search: every release point from which the target is reachable.

    Attributes
    ----------
    descent_time_s : float
        ``h / Vv`` [s], ``h`` the altitude guided flight starts at.
    glide_reach_m : float
        Still-air reach ``Vh h / Vv`` [m].
    margin_m : float
        Maneuver margin: a half turn, ``pi r``, at the law's turn radius (the vehicle's
        smallest at full brake when the law has none) [m].
    drift_north_m, drift_east_m : float
        Drift of the forecast profile over the descent (its altitude mean times ``h / Vv``) [m].
    centre_north_m, centre_east_m : float
        Guided (and unguided with ``towards_target``): the release point whose still-air reach
        disc, carried by the drift, is centred on the target; unguided: the release point whose
        straight glide on its release heading lands on the target.
    radius_m : float
        Radius of the bound about the centre: ``glide_reach_m + margin_m + R`` (guided), or
        ``margin_m + R`` (unguided on a heading that does not depend on the point).
    """

    descent_time_s: float
    glide_reach_m: float
    margin_m: float
    drift_north_m: float
    drift_east_m: float
    centre_north_m: float
    centre_east_m: float
    radius_m: float


def release_heading_rad(scenario: Scenario, rule: str, north_m: float, east_m: float) -> float:
    """The release heading at a release point under a heading rule [rad].

    ``into_wind``: against the forecast wind at the release altitude (the aircraft's run-in
    into the wind); in calm air (< :data:`CALM_MPS`) towards the target. ``towards_target``:
    towards the target (the scenario's heading at the target itself). ``scenario``: the
    scenario's release heading.
    """
    nom = scenario.nominal
    if rule == "scenario":
        return nom.release_heading_rad
    if rule == "into_wind":
        wn, we = forecast_wind_ned_mps(nom.wind, nom.release_altitude_m)
        if math.hypot(wn, we) >= CALM_MPS:
            return math.atan2(-we, -wn)
    dn, de = nom.target_north_m - north_m, nom.target_east_m - east_m
    if math.hypot(dn, de) < 1e-9:
        return nom.release_heading_rad
    return math.atan2(de, dn)


def maneuver_margin_m(scenario: Scenario) -> float:
    """A half turn at the guidance law's ``turn_radius_m``, or at the vehicle's smallest turn
    radius at full brake for a law without one [m]."""
    radius = getattr(scenario.nominal.guidance, "turn_radius_m", None)
    if not isinstance(radius, float):
        from dropsim.truth.dynamics import steady_turn

        nom = scenario.nominal
        radius = float(steady_turn(nom.parafoil, nom.control.brake_limit).radius_m)
    return math.pi * radius


def kinematic_estimate(scenario: Scenario, settings: PlanSettings, mode: str) -> KinematicEstimate:
    """The outer bound of the region a plan searches (see the module's text).

    A glide at trim from the altitude ``h`` guided flight starts at lasts ``T = h / Vv`` and
    reaches at most ``Vh T`` in still air; the air carries the canopy by the forecast
    profile's mean below ``h`` times ``T``. With a deployment the glide starts where the canopy
    has opened: ``altitude_loss_m`` lower, thrown forward along the release heading and carried
    by the wind at the release (:class:`~dropsim.truth.deployment.Deployment`). The margin is
    added, so the bound holds every release point a drop can reach the target from.
    """
    nom = scenario.nominal
    deployment = nom.deployment
    h = nom.release_altitude_m - (deployment.altitude_loss_m if deployment is not None else 0.0)
    if not h > 0.0:
        raise PlanError(
            f"deployment.altitude_loss_m: the canopy opens at or below the ground "
            f"({nom.release_altitude_m:g} m release)"
        )
    vh, vv = scenario.trim_Vh_mps, scenario.trim_Vv_mps
    t = h / vv
    wn, we = mean_wind_below_ned_mps(nom.wind, h)
    dn, de = wn * t, we * t
    reach = vh * t
    margin = maneuver_margin_m(scenario)
    tn, te = nom.target_north_m, nom.target_east_m
    fn, fe = forecast_wind_ned_mps(nom.wind, nom.release_altitude_m)
    # a straight glide (unguided) on a heading that is the same everywhere lands on a
    # translate of the release point: its bound is a small disc; towards_target is not
    fixed_heading = mode == "unguided" and settings.heading != "towards_target"
    glide = reach if fixed_heading else 0.0
    # the release x whose opening and glide land on the target:
    # x + opening(heading(x)) + drift + glide u(heading(x)) = target (fixed point in x)
    cn, ce = tn - dn, te - de
    for _ in range(100):
        psi = release_heading_rad(scenario, settings.heading, cn, ce)
        on, oe = 0.0, 0.0
        if deployment is not None:
            on, oe, _ = deployment.displacement(psi, fn, fe, vh)
        new_n = tn - dn - on - glide * math.cos(psi)
        new_e = te - de - oe - glide * math.sin(psi)
        done = math.hypot(new_n - cn, new_e - ce) < 1e-6
        cn, ce = new_n, new_e
        if done:
            break
    radius = margin + settings.radius_m + (0.0 if fixed_heading else reach)
    return KinematicEstimate(
        descent_time_s=t,
        glide_reach_m=reach,
        margin_m=margin,
        drift_north_m=dn,
        drift_east_m=de,
        centre_north_m=cn,
        centre_east_m=ce,
        radius_m=radius,
    )


# -- scenarios the planner flies --------------------------------------------------------------


def check_plannable(scenario: Scenario) -> None:
    """Refuse a scenario a plan cannot move: a drop that starts at the turn initiation point.

    A truth that depends on the guidance law (the paper's ``wind.ramp_top: guidance_tip``) is
    not refused but anchored first (:func:`anchor_ramp`)."""
    if scenario.nominal.start != "release":
        raise PlanError("start: a plan moves the release; expected start: release, got tip")


@dataclass(frozen=True, kw_only=True)
class RampAnchor:
    """Where a plan starts a ground-wind ramp that the scenario starts at each drop's TIP.

    Attributes
    ----------
    altitude_m : float
        The ramp's top for every point and mode of the plan: the median TIP altitude of the
        scenario's own drops at its own release [m AGL], to 0.1 m.
    drops : int
        Drops of that campaign (``OUT/anchor/``), the plan's M with its root seed.
    tips : int
        Those of them that reported a TIP.
    """

    altitude_m: float
    drops: int
    tips: int

    def line(self) -> str:
        """One line saying what the plan did with the scenario's ramp."""
        return (
            f"wind.ramp_top: guidance_tip starts the ground-wind ramp at each drop's own TIP; "
            f"the plan starts it at {self.altitude_m:.1f} m for every point and mode, the "
            f"median TIP of {self.tips} of {self.drops} drops at the scenario's own release "
            f"({ANCHOR}/; set wind.ramp_top_altitude_m to choose it)"
        )


def anchor_ramp(
    scenario: Scenario,
    settings: PlanSettings,
    out_dir: Path,
    run_kwargs: dict[str, Any],
) -> tuple[Scenario, RampAnchor | None]:
    """The scenario a plan flies, with a truth that does not depend on the guidance.

    When the scenario starts its ground-wind ramp at each drop's own TIP (the paper's
    reading, :meth:`Scenario.truth_law_dependence`), moving the release, or flying unguided,
    would change the wind itself. The plan then fixes the ramp's top at one altitude for every
    point and mode: the median TIP altitude of M drops of the scenario as written (its own
    release, its law, the plan's root seed), flown through the campaign runner into
    ``out_dir/anchor/`` (so a resumed plan reads them). Any other scenario is returned as is,
    with ``None``.

    Raises
    ------
    PlanError
        None of those drops reported a TIP.
    """
    if not scenario.truth_law_dependence():
        return scenario, None
    summary = run_campaign(
        scenario,
        n_drops=settings.drops_per_point,
        root_seed=settings.root_seed,
        out_dir=out_dir / ANCHOR,
        resume=True,
        **run_kwargs,
    )
    df, _ = read_impacts(summary.impacts_path)
    tips = df["tip_altitude_m"].to_numpy(dtype=float)
    tips = tips[np.isfinite(tips)]
    if tips.size == 0:
        raise PlanError(
            f"wind.ramp_top: guidance_tip: none of {len(df)} drops at the scenario's own "
            "release reported a TIP, so the plan has no altitude to start the ramp at; set "
            "wind.ramp_top: altitude with wind.ramp_top_altitude_m"
        )
    altitude = round(float(np.median(tips)), 1)
    nominal = scenario.nominal
    assert isinstance(nominal.wind, RampWind)  # truth_law_dependence: only a ramp depends
    wind = replace(nominal.wind, ramp_top="altitude", ramp_top_altitude_m=altitude)
    anchored = replace(scenario, nominal=replace(nominal, wind=wind))
    return anchored, RampAnchor(altitude_m=altitude, drops=len(df), tips=int(tips.size))


def mode_scenario(scenario: Scenario, mode: str) -> Scenario:
    """The scenario a mode flies: as given (guided), or with the ``unguided`` law."""
    if mode == "guided":
        return scenario
    return scenario.with_guidance_law("unguided")


def scenario_at(scenario: Scenario, north_m: float, east_m: float, heading_rad: float) -> Scenario:
    """The scenario with its nominal release moved to a point and heading (the release
    dispersion, an offset, is kept)."""
    nominal = replace(
        scenario.nominal,
        release_north_m=float(north_m),
        release_east_m=float(east_m),
        release_heading_rad=float(heading_rad),
    )
    return replace(scenario, nominal=nominal)


def point_key(mode: str, north_m: float, east_m: float) -> str:
    """Folder name of a release point (to the centimetre)."""
    return f"{mode}_n{north_m:+.2f}_e{east_m:+.2f}"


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
            _snap(self.origin_north_m + i * self.step_m),
            _snap(self.origin_east_m + j * self.step_m),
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
        north = [_snap(lattice.origin_north_m + (r / 2.0 - h) * s) for r, _ in ring]
        east = [_snap(lattice.origin_east_m + (c / 2.0 - h) * s) for _, c in ring]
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


def _fly_point(
    scenario: Scenario,
    folder: Path,
    n_drops: int,
    root_seed: int,
    radius_m: float,
    run_kwargs: dict[str, Any],
) -> tuple[tuple[int, int, int, int, int, int, float], int]:
    """The first ``n_drops`` drops of a point's campaign (flown now, or read from its table
    when it holds as many): ``(drops, within, landed, timeout, diverged, error, median miss)``
    and the drops flown now. A campaign's first n drops are the campaign of n drops."""
    table = folder / "impacts.parquet"
    n_run = 0
    df = None
    if table.is_file():
        df, _ = read_impacts(table)
        if len(df) < n_drops:
            df = None
    if df is None:
        summary = run_campaign(
            scenario,
            n_drops=n_drops,
            root_seed=root_seed,
            out_dir=folder,
            resume=True,
            **run_kwargs,
        )
        n_run = summary.n_run
        df, _ = read_impacts(summary.impacts_path)
    df = df.iloc[:n_drops]
    status = df["status"].to_numpy(dtype=str)
    miss = df["miss_m"].to_numpy(dtype=float)
    landed = status == "landed"
    counts = (
        len(df),
        int(np.sum(landed & (miss <= radius_m))),
        int(np.sum(landed)),
        int(np.sum(status == "timeout")),
        int(np.sum(status == "diverged")),
        int(np.sum(status == "error")),
        float(np.median(miss[landed])) if landed.any() else math.nan,
    )
    return counts, n_run


class _Flyer:
    """Flies a mode's lattice nodes as campaigns under ``out_dir/points/``, stage by stage,
    within the mode's drop budget."""

    def __init__(
        self,
        scenario: Scenario,
        settings: PlanSettings,
        out_dir: Path,
        run_kwargs: dict[str, Any],
        progress: Callable[[str], None] | None,
    ) -> None:
        self.scenario = scenario
        self.settings = settings
        self.out_dir = out_dir
        self.run_kwargs = run_kwargs
        self.progress = progress
        self.n_flown = 0
        # a dense grid is a check: every node at M drops
        self.stages = (
            (settings.drops_per_point,)
            if settings.grid_step_m is not None
            else stages(settings.drops_per_point)
        )

    def _parallel(self, n_tasks: int) -> int:
        """Worker processes for a batch of points (each then flies its drops in its worker),
        or 0: one point after the other, each on the plan's workers."""
        jobs = self.run_kwargs.get("jobs", 1)
        if self.run_kwargs.get("backend") != "loky" or jobs == 1 or n_tasks < 2:
            return 0
        return min(jobs if jobs > 0 else os.cpu_count() or 1, n_tasks)

    def fly(
        self,
        mode: str,
        lattice: Lattice,
        nodes: Iterable[tuple[int, int]],
        known: dict[tuple[int, int], PointResult],
        level: int,
        spent: list[int],
    ) -> bool:
        """Fly the nodes not yet in ``known`` (in sorted order), adding them to it; False when
        the budget (``spent[0]`` of ``max_drops``) stopped it."""
        s = self.settings
        todo = sorted({n for n in nodes if n not in known})
        if not todo:
            return True
        sc_mode = mode_scenario(self.scenario, mode)
        fresh: dict[tuple[int, int], PointResult] = {}
        ok = True
        for n_stage in self.stages:
            batch = [
                n
                for n in todo
                if n not in fresh
                or (
                    fresh[n].drops < n_stage
                    and not decided(fresh[n].within, fresh[n].drops, s.probability)
                )
            ]
            fitted = []
            for n in batch:
                extra = n_stage - (fresh[n].drops if n in fresh else 0)
                if spent[0] + extra > s.max_drops:
                    ok = False
                    break
                spent[0] += extra
                fitted.append(n)
            if not fitted:
                break
            tasks = []
            for i, j in fitted:
                north, east = lattice.position(i, j)
                heading = release_heading_rad(self.scenario, s.heading, north, east)
                key = point_key(mode, north, east)
                tasks.append((key, i, j, north, east, heading))
            n_par = self._parallel(len(tasks))
            args = [
                (
                    scenario_at(sc_mode, north, east, heading),
                    self.out_dir / POINTS / key,
                    n_stage,
                    s.root_seed,
                    s.radius_m,
                )
                for key, _, _, north, east, heading in tasks
            ]
            if n_par:
                from joblib import Parallel, delayed

                outs = Parallel(n_jobs=n_par, backend="loky")(
                    delayed(_fly_point)(*a, {"jobs": 1}) for a in args
                )
            else:
                outs = [_fly_point(*a, self.run_kwargs) for a in args]
            for (key, i, j, north, east, heading), (counts, n_run) in zip(tasks, outs, strict=True):
                self.n_flown += n_run
                drops, within, landed, timeout, diverged, error, median = counts
                q = PointResult(
                    mode=mode, key=key, i=i, j=j, level=level, north_m=north, east_m=east,
                    heading_rad=float(heading), drops=drops, within=within, landed=landed,
                    timeout=timeout, diverged=diverged, error=error, median_miss_m=median,
                )  # fmt: skip
                fresh[(i, j)] = q
            if not ok:
                break
        for n in todo:
            if n in fresh:
                q = fresh[n]
                known[n] = q
                if self.progress is not None:
                    lo, hi = q.ci
                    self.progress(
                        f"{mode} point {len(known)} (stage {level}): N {q.north_m:.0f} m "
                        f"E {q.east_m:.0f} m  p = {q.p:.2f} ({lo:.2f}-{hi:.2f}, {q.drops} drops)"
                    )
        return ok


def _snap(x_m: float) -> float:
    """A coordinate with the rounding error of the lattice's arithmetic (below 1 nm) made 0, so
    that a point on an axis is written as 0 (a scenario file refuses magnitudes below 1e-12)."""
    return 0.0 if abs(x_m) < 1e-9 else float(x_m)


Prior = Callable[[int, int], float]


class _Search:
    """The search of one mode over its lattice (see the module's text)."""

    def __init__(
        self,
        flyer: _Flyer,
        mode: str,
        est: KinematicEstimate,
        lattice: Lattice,
        prior: Prior | None,
    ) -> None:
        self.flyer = flyer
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
        one's interval reaches P), ``carried`` (a re-plan's cell below the coarse grid whose
        corners disagree as the old plan's did) or ``unknown`` (a corner not known)."""
        values = [self.value(*c) for c in self.corners(cell)]
        if any(v is None for v in values):
            return "unknown"
        inside = [v is not None and v >= self.P for v in values]
        if all(inside):
            return "inside"
        could = any(
            (q := self.known.get(c)) is not None and q.ci[1] >= self.P for c in self.corners(cell)
        )
        if not any(inside) and not could:
            return "outside"
        if self.prior is not None and cell[2] < self.lattice.coarse:
            # a re-plan refines only where a decision changed: a cell whose flown corners all
            # agree with the old plan keeps the old plan's boundary inside it
            prior = self.prior
            if all(
                (self.known[c].p >= self.P) == (prior(*c) >= self.P)
                for c in self.corners(cell)
                if c in self.known
            ) and not (could and not any(inside)):
                return "carried"
        return "split"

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
        the seeds (the old CARP) and the corners of the cells whose old decisions disagree (the
        old region's boundary cells), then, while a node flown disagrees with the old plan,
        the coarse nodes about it, and the corners of every cell whose decisions disagree."""
        assert self.prior is not None
        prior = self.prior
        c = self.lattice.coarse
        first = set(seeds)
        for cell in cells:
            states = {prior(*n) >= self.P for n in self.corners(cell) if self.reachable(*n)}
            if len(states) > 1:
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


def _field(search: _Search, leaves: list[tuple[tuple[int, int, int], str]]) -> FloatArray:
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
        v = [search.value(*n) for n in _Search.corners((i, j, s))]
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


def _explored(
    search: _Search, leaves: list[tuple[tuple[int, int, int], str]]
) -> tuple[float, float]:
    """Fractions of the bound's nodes decided by flown points and by a re-plan's prior."""
    h = search.lattice.half
    flown = np.zeros_like(search.reach)
    for (i, j, s), state in leaves:
        if state in ("pending", "carried"):
            continue
        corners = [n for n in _Search.corners((i, j, s)) if search.reachable(*n)]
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


def _region(
    search: _Search,
    leaves: list[tuple[tuple[int, int, int], str]],
    scenario: Scenario,
    axis_rad: float,
) -> Region:
    lat = search.lattice
    P = search.P
    p_field = _field(search, leaves)
    inside = (p_field >= P) & search.reach
    points = sorted(search.known.values(), key=lambda q: (q.level, q.i, q.j))
    cands = [q for q in points if q.p >= P]
    carp = None
    if cands:
        top = max(q.p for q in cands)
        tied = [q for q in cands if q.p == top]
        carp = max(tied, key=lambda q: (_distance_to_outside(q, lat, inside), -q.i, -q.j))
    best = carp if carp is not None else max(points, key=lambda q: q.p)
    explored, carried = _explored(search, leaves)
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


# -- a re-plan after a new wind ----------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class WindUpdate:
    """A re-plan: the old plan's folder, and the file of the new wind (named in the new plan).

    The scenario given to :func:`plan_release` is the one with the new wind
    (:func:`dropsim.io.scenario_identity.scenario_with_wind`); the old plan must be of the same
    scenario with its old wind (the command checks it) and of the same resolution."""

    from_dir: Path
    wind_file: Path


@dataclass(frozen=True, kw_only=True)
class UpdateReport:
    """What a re-plan says about the guided CARP.

    Attributes
    ----------
    old_carp : dict or None
        The old plan's guided CARP (its ``plan.json`` entry), None if its LAR was empty.
    old_carp_now : PointResult or None
        That point flown under the new wind.
    distance_m : float
        From the old CARP to the new one [m] (NaN when either is missing).
    """

    old_carp: dict[str, Any] | None
    old_carp_now: PointResult | None
    distance_m: float


def _prior_from_plan(
    region_doc: dict[str, Any], lattice: Lattice, shift_north_m: float, shift_east_m: float
) -> FloatArray:
    """1 at the lattice nodes inside an old plan's region moved by a shift [m], 0 elsewhere."""
    north, east = lattice.grids()
    north, east = north - shift_north_m, east - shift_east_m
    out = np.zeros(north.shape, dtype=bool)
    for poly in region_doc.get("polygons") or []:
        part = points_in_ring(north, east, poly["north_m"], poly["east_m"])
        for hole in poly.get("holes") or []:
            part &= ~points_in_ring(north, east, hole["north_m"], hole["east_m"])
        out |= part
    return out.astype(float)


def _array_prior(values: FloatArray) -> Prior:
    """A prior from its values on a lattice (``[i + half, j + half]``)."""
    half = (values.shape[0] - 1) // 2

    def prior(i: int, j: int) -> float:
        return float(values[i + half, j + half])

    return prior


def _lattice_of(doc: dict[str, Any], path: Path) -> Lattice:
    try:
        return Lattice(
            **{k: doc[k] for k in ("origin_north_m", "origin_east_m", "step_m", "half", "coarse")}
        )
    except (KeyError, TypeError) as exc:
        raise PlanError(f"{path}: a region without its lattice ({exc})") from None


# -- the plan ----------------------------------------------------------------------------------


def _settings_doc(
    scenario: Scenario, settings: PlanSettings, update: WindUpdate | None
) -> dict[str, Any]:
    from dropsim.io.scenario_identity import drop_identity_text

    doc: dict[str, Any] = {
        "plan_version": PLAN_VERSION,
        "settings": asdict(settings),
        "scenario_sha256": scenario_sha256(drop_identity_text(scenario)),
        "update": None,
    }
    if update is not None:
        doc["update"] = {
            "from_plan_sha256": file_sha256(Path(update.from_dir) / SUMMARY),
            "wind_sha256": file_sha256(Path(update.wind_file)),
        }
    return doc


def _check_folder(out_dir: Path, doc: dict[str, Any], *, resume: bool) -> None:
    path = out_dir / SETTINGS
    if not path.exists():
        if out_dir.exists() and any(p for p in out_dir.iterdir() if not p.name.startswith(".")):
            if (out_dir / POINTS).exists() or (out_dir / TABLE).exists():
                raise PlanError(f"{out_dir}: holds a damaged plan (no {SETTINGS}); remove it")
        return
    if not resume:
        raise PlanError(
            f"{out_dir}: already holds a plan; --resume continues it (or choose another --out)"
        )
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PlanError(f"{path}: cannot read the plan's settings ({exc})") from None
    if old.get("plan_version") != PLAN_VERSION:
        raise PlanError(
            f"{out_dir}: holds a plan of version {old.get('plan_version')!r}; this dropsim "
            f"resumes version {PLAN_VERSION} only (plan again into another folder)"
        )
    if old.get("scenario_sha256") != doc["scenario_sha256"]:
        raise PlanError(f"{out_dir}: holds a plan of another scenario; cannot resume it")
    if old.get("update") != doc["update"]:
        raise PlanError(f"{out_dir}: holds a plan of another wind update; cannot resume it")
    for key, value in doc["settings"].items():
        # a budget changes where the search stops, not its path: a larger one continues it
        if key != "max_drops" and old.get("settings", {}).get(key) != value:
            raise PlanError(
                f"{out_dir}: holds a plan with {key} = {old.get('settings', {}).get(key)!r}, "
                f"not {value!r}; cannot resume it with other settings"
            )


def plan_release(
    scenario: Scenario,
    settings: PlanSettings,
    *,
    out_dir: Path,
    jobs: int = -1,
    backend: str = "loky",
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[str], None] | None = None,
    update: WindUpdate | None = None,
) -> PlanResult:
    """Plan the release: the LAR, its CARP and the unguided footprint; write the table.

    Parameters
    ----------
    scenario : Scenario
        A scenario whose truth does not depend on the guidance law (:func:`check_plannable`).
    settings : PlanSettings
    out_dir : Path
        The plan's folder: ``points/`` (one campaign folder per release point),
        ``plan.parquet`` (one row per point, :func:`plan_rows`), ``plan.json``
        (the regions, :func:`plan_summary`).
    jobs, backend, scheduler
        As for :func:`dropsim.campaign.runner.run_campaign`. With loky and more than one
        job, the points of a stage are flown side by side, one a worker.
    resume : bool
        Continue the plan in ``out_dir`` (same scenario and settings); points on disk are
        read, not flown again, and the search takes the same path.
    progress : callable or None
        Called with a one-line message after each point.
    update : WindUpdate or None
        Re-plan the finished plan in ``update.from_dir`` under the scenario's (new) wind:
        the same lattice, its old CARP and old boundary cells flown first, then only where
        the decisions changed (:class:`_Search`).

    Raises
    ------
    PlanError
        A scenario it cannot plan, a folder holding another plan, an old plan it cannot read.
    CampaignInterrupted, CampaignOutputError, ...
        As raised by the campaign of a point (its drops are saved; ``resume`` continues).
    """
    check_plannable(scenario)
    out_dir = Path(out_dir)
    old_doc = None
    if update is not None:
        old_doc = read_plan(update.from_dir)
        old_res = old_doc["settings"].get("resolution_m")
        if old_doc["settings"].get("grid_step_m") is not None or old_res != settings.resolution_m:
            raise PlanError(
                f"{update.from_dir}: a plan of resolution {old_res!r} m"
                f"{' (a dense grid)' if old_doc['settings'].get('grid_step_m') else ''}; a "
                f"re-plan keeps its lattice: give --resolution-m {old_res!r}"
            )
        if settings.grid_step_m is not None:
            raise PlanError("grid_step_m: a re-plan searches; it does not fly a dense grid")
    doc = _settings_doc(scenario, settings, update)
    _check_folder(out_dir, doc, resume=resume)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        text = json.dumps(doc, indent=1, sort_keys=True) + "\n"
        atomic_write(out_dir / SETTINGS, lambda f: f.write(text.encode()))
    except OSError as exc:
        raise OutputError(f"{out_dir / SETTINGS}: cannot write ({exc})") from None
    if backend == "loky" and jobs == -1:
        jobs = os.cpu_count() or 1
    regions: dict[str, Region] = {}
    modes = MODES if settings.unguided else ("guided",)
    report = None
    with (
        lock_folder(out_dir),
        shared_dask_scheduler(backend, scheduler, jobs) as shared,
    ):
        run_kwargs = {"jobs": jobs, "backend": backend, "scheduler": shared}
        scenario, anchor = anchor_ramp(scenario, settings, out_dir, run_kwargs)
        if anchor is not None and progress is not None:
            progress(anchor.line())
        flyer = _Flyer(scenario, settings, out_dir, run_kwargs, progress)
        axis = wind_axis_rad(scenario)
        for mode in modes:
            est = kinematic_estimate(scenario, settings, mode)
            old_region = None if old_doc is None else old_doc["regions"].get(mode)
            if old_region is None or not old_region.get("polygons"):  # nothing to start from
                lattice = plan_lattice(est, settings)
                search = _Search(flyer, mode, est, lattice, None)
                leaves = search.run()
                old_node = None
            else:
                lattice = plan_lattice(
                    est,
                    settings,
                    like=_lattice_of(old_region["lattice"], update.from_dir),  # type: ignore[union-attr]
                )
                search = _Search(
                    flyer,
                    mode,
                    est,
                    lattice,
                    _array_prior(
                        _prior_from_plan(
                            old_region,
                            lattice,
                            est.centre_north_m - old_region["bound"]["centre_north_m"],
                            est.centre_east_m - old_region["bound"]["centre_east_m"],
                        )
                    ),
                )
                seeds = []
                old_node = None
                carp = old_region.get("carp")
                if isinstance(carp, dict):
                    old_node = (
                        round((carp["north_m"] - lattice.origin_north_m) / lattice.step_m),
                        round((carp["east_m"] - lattice.origin_east_m) / lattice.step_m),
                    )
                    seeds.append(old_node)
                leaves = search.run(seeds)
            regions[mode] = _region(search, leaves, scenario, axis)
            if mode == "guided" and old_doc is not None:
                old_carp = (old_doc["regions"].get("guided") or {}).get("carp")
                now = None if old_node is None else search.known.get(old_node)
                new = regions[mode].carp
                dist = math.nan
                if isinstance(old_carp, dict) and new is not None:
                    dist = math.hypot(
                        new.north_m - old_carp["north_m"], new.east_m - old_carp["east_m"]
                    )
                report = UpdateReport(old_carp=old_carp, old_carp_now=now, distance_m=dist)
        result = PlanResult(
            settings=settings,
            regions=regions,
            wind_axis_rad=axis,
            n_drops=sum(r.n_drops for r in regions.values()),
            n_flown=flyer.n_flown,
            out_dir=out_dir,
            scenario=scenario,
            anchor=anchor,
            update=report,
        )
        write_plan(result, scenario, update)
    return result


# -- outputs -----------------------------------------------------------------------------------


def plan_rows(result: PlanResult, scenario: Scenario) -> list[dict[str, Any]]:
    """One row per release point flown (by mode, then search stage and lattice node)."""
    rows: list[dict[str, Any]] = []
    site = scenario.site
    P = result.settings.probability
    for region in result.regions.values():
        carp_key = region.carp.key if region.carp is not None else ""
        for q in region.points:
            lo, hi = q.ci
            row: dict[str, Any] = {
                "mode": q.mode,
                "point": q.key,
                "i": q.i,
                "j": q.j,
                "level": q.level,
                "release_north_m": q.north_m,
                "release_east_m": q.east_m,
                "release_heading_rad": q.heading_rad,
                "release_altitude_m": scenario.nominal.release_altitude_m,
                "drops": q.drops,
                "within": q.within,
                "p": q.p,
                "p_ci_low": lo,
                "p_ci_high": hi,
                "outcome": q.outcome(P),
                "inside": bool(q.p >= P),
                "carp": q.key == carp_key,
                "median_miss_m": q.median_miss_m,
                "n_landed": q.landed,
                "n_timeout": q.timeout,
                "n_diverged": q.diverged,
                "n_error": q.error,
            }
            if site is not None:
                from dropsim.io.geodesy import ned_to_geodetic

                lat, lon, _ = ned_to_geodetic(q.north_m, q.east_m, 0.0, site)
                row["release_latitude_deg"] = math.degrees(float(lat))
                row["release_longitude_deg"] = math.degrees(float(lon))
            rows.append(row)
    return rows


def _point_doc(q: PointResult | None) -> dict[str, Any] | None:
    if q is None:
        return None
    lo, hi = q.ci
    return {
        "north_m": q.north_m,
        "east_m": q.east_m,
        "i": q.i,
        "j": q.j,
        "heading_rad": q.heading_rad,
        "p": q.p,
        "p_ci_low": lo,
        "p_ci_high": hi,
        "drops": q.drops,
        "median_miss_m": q.median_miss_m,
        "point": q.key,
    }


def plan_summary(result: PlanResult, update: WindUpdate | None = None) -> dict[str, Any]:
    """The plan's regions as plain data (``plan.json`` without its ``digests``)."""
    s = result.settings
    regions: dict[str, Any] = {}
    for mode, r in result.regions.items():
        regions[mode] = {
            "bound": asdict(r.estimate),
            "lattice": asdict(r.lattice),
            "polygons": [dict(p) for p in r.polygons],
            "n_regions": len(r.polygons),
            "area_m2": r.area_m2,
            "extent": r.extent,
            "carp": _point_doc(r.carp),
            "best": _point_doc(r.best),
            "n_points": len(r.points),
            "n_drops": r.n_drops,
            "n_undecided": r.n_undecided,
            "explored_fraction": r.explored_fraction,
            "carried_fraction": r.carried_fraction,
            "stop_reason": r.stop_reason,
            "shown_empty": r.shown_empty,
            "drops_by_level": {str(k): v for k, v in r.drops_by_level.items()},
            "boundary_drops": r.boundary_drops,
        }
    upd = None
    if update is not None and result.update is not None:
        u = result.update
        upd = {
            "from": str(update.from_dir),
            "wind_file": str(update.wind_file),
            "wind_sha256": file_sha256(update.wind_file),
            "old_carp": u.old_carp,
            "old_carp_now": _point_doc(u.old_carp_now),
            "distance_m": u.distance_m,
        }
    return {
        "plan_version": PLAN_VERSION,
        "settings": asdict(s),
        "stages": list(stages(s.drops_per_point)) if s.grid_step_m is None else [s.drops_per_point],
        "ci_level": CI_LEVEL,
        "wind_axis_rad": result.wind_axis_rad,
        "n_drops": result.n_drops,
        "ramp_anchor": None if result.anchor is None else asdict(result.anchor),
        "update": upd,
        "regions": regions,
    }


def points_digest(out_dir: Path, keys: Iterable[str]) -> str:
    """SHA-256 over the impacts tables of a plan's points (by key), or ``""`` when a table is
    missing."""
    import hashlib

    digest = hashlib.sha256()
    for key in sorted(set(keys)):
        path = Path(out_dir) / POINTS / key / "impacts.parquet"
        if not path.is_file():
            return ""
        digest.update(f"{key} {file_sha256(path)}\n".encode())
    return digest.hexdigest()


def write_plan(result: PlanResult, scenario: Scenario, update: WindUpdate | None = None) -> None:
    """Write ``plan.parquet`` and ``plan.json`` (strict JSON: NaN as null), each atomically.

    The table's metadata holds the summary; ``plan.json`` holds the summary and the digests of
    the table and of the points' tables (:func:`read_plan` checks both)."""
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    out = result.out_dir
    rows = plan_rows(result, scenario)
    table = pa.Table.from_pylist(rows)
    summary = json_safe(plan_summary(result, update))
    meta = {b"dropsim_plan": json.dumps(summary, sort_keys=True, allow_nan=False).encode()}
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    buffer = io.BytesIO()
    pq.write_table(table, buffer)
    data = buffer.getvalue()
    import hashlib

    summary["digests"] = {
        TABLE: hashlib.sha256(data).hexdigest(),
        POINTS: points_digest(out, [r["point"] for r in rows]),
    }
    text = json.dumps(summary, indent=1, sort_keys=True, allow_nan=False) + "\n"
    for path, write in (
        (out / TABLE, lambda f: f.write(data)),
        (out / SUMMARY, lambda f: f.write(text.encode())),
    ):
        try:
            atomic_write(path, write)
        except OSError as exc:
            raise OutputError(f"{path}: cannot write ({exc})") from None


def read_plan(out_dir: Path) -> dict[str, Any]:
    """The summary of a finished plan (``plan.json``), checked against its table.

    ``plan.json`` must be of :data:`PLAN_VERSION`, equal the summary the table
    ``plan.parquet`` holds, and name that table's digest; where ``points/`` exists, the
    digest of the points' tables too.

    Raises
    ------
    PlanError
        No finished plan in the folder, an unreadable or older summary, or one that does not
        match its table or its points (one line).
    """
    out_dir = Path(out_dir)
    path = out_dir / SUMMARY
    if not path.is_file():
        raise PlanError(f"{path}: no finished plan here (run dropsim plan first)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PlanError(f"{path}: cannot read the plan ({exc})") from None
    if not isinstance(doc, dict) or doc.get("plan_version") != PLAN_VERSION:
        version = doc.get("plan_version") if isinstance(doc, dict) else None
        raise PlanError(
            f"{path}: a plan of version {version!r}; this dropsim reads plan version "
            f"{PLAN_VERSION} only (plan again)"
        )
    digests = doc.pop("digests", None)
    table = out_dir / TABLE
    if not isinstance(digests, dict) or not table.is_file():
        raise PlanError(f"{path}: no digests or no {TABLE}: not a complete plan (plan again)")
    if file_sha256(table) != digests.get(TABLE):
        raise PlanError(f"{table}: does not match the digest in {SUMMARY} (edited or damaged)")
    import pyarrow.parquet as pq

    try:
        meta = pq.read_schema(table).metadata or {}
        stored = json.loads(meta[b"dropsim_plan"].decode())
    except (OSError, KeyError, ValueError) as exc:
        raise PlanError(f"{table}: cannot read the plan's table ({exc})") from None
    if stored != doc:
        raise PlanError(f"{path}: does not match the summary in {TABLE} (edited or damaged)")
    if (out_dir / POINTS).is_dir():
        keys = pq.read_table(table, columns=["point"]).column("point").to_pylist()
        if points_digest(out_dir, keys) != digests.get(POINTS):
            raise PlanError(
                f"{out_dir / POINTS}: its tables do not match the digest in {SUMMARY} "
                "(edited, damaged or incomplete)"
            )
    return doc


def read_plan_of(scenario: Scenario, plan_dir: Path) -> dict[str, Any]:
    """The summary of a finished plan of ``scenario`` (:func:`read_plan`).

    Raises
    ------
    PlanError
        No finished plan in ``plan_dir``, or a plan of another scenario.
    """
    plan_dir = Path(plan_dir)
    doc = read_plan(plan_dir)
    try:
        settings_doc = json.loads((plan_dir / SETTINGS).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PlanError(f"{plan_dir / SETTINGS}: cannot read the plan's settings ({exc})") from None
    from dropsim.io.scenario_identity import drop_identity_text

    if settings_doc.get("scenario_sha256") != scenario_sha256(drop_identity_text(scenario)):
        what = (
            " (a re-plan after a new wind: give the scenario with that wind)"
            if doc.get("update")
            else " (or of another version of it)"
        )
        raise PlanError(f"{plan_dir}: is the plan of another scenario{what}")
    return doc


def carp_scenario(scenario: Scenario, plan_dir: Path) -> tuple[Scenario, str]:
    """The scenario released at the guided CARP of a finished plan, and a line saying where.

    Raises
    ------
    PlanError
        No finished plan in ``plan_dir``, a plan of another scenario, or an empty LAR.
    """
    plan_dir = Path(plan_dir)
    doc = read_plan_of(scenario, plan_dir)
    carp = doc.get("regions", {}).get("guided", {}).get("carp")
    if not isinstance(carp, dict):
        raise PlanError(f"{plan_dir}: the plan's guided LAR is empty: it has no CARP")
    moved = scenario_at(scenario, carp["north_m"], carp["east_m"], carp["heading_rad"])
    line = (
        f"release at the CARP of {plan_dir}: N {carp['north_m']:.1f} m E {carp['east_m']:.1f} m, "
        f"heading {math.degrees(carp['heading_rad']) % 360.0:.0f} deg (plan: p = {carp['p']:.2f}, "
        f"95 % CI {carp['p_ci_low']:.2f}-{carp['p_ci_high']:.2f} from {carp['drops']} drops)"
    )
    anchor = doc.get("ramp_anchor")
    if isinstance(anchor, dict):
        line += (
            f"; the plan started the ground-wind ramp at {anchor['altitude_m']:.1f} m, this "
            "campaign starts it at each drop's TIP, as the scenario says"
        )
    return moved, line


def carp_check_line(plan_dir: Path, impacts_path: Path) -> str:
    """The campaign flown from a plan's CARP against the plan: p(miss <= R) with its
    Wilson interval from the campaign's drops, beside the plan's p there (one line)."""
    doc = read_plan(plan_dir)
    radius = float(doc["settings"]["radius_m"])
    carp = doc["regions"]["guided"]["carp"]
    df, _ = read_impacts(impacts_path)
    landed = (df["status"] == "landed").to_numpy()
    within = int(np.sum(landed & (df["miss_m"].to_numpy(dtype=float) <= radius)))
    n = len(df)
    lo, hi = wilson_interval(within, n)
    return (
        f"p(miss <= {radius:g} m) at the CARP: {within / n:.2f} (95 % CI {lo:.2f}-{hi:.2f}, "
        f"{within} of {n} drops); the plan: {carp['p']:.2f} "
        f"({carp['p_ci_low']:.2f}-{carp['p_ci_high']:.2f}, {carp['drops']} drops)"
    )
