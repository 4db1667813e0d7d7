"""Release planning: the launch acceptability region (LAR) and the computed air release point.

For a scenario (its vehicle, target, forecast wind, sensors and dispersions), the LAR at a
required radius R and probability P is the set of release points, at the scenario's release
altitude, from which the drop lands within R of the target with probability at least P. Its
best point is the computed air release point (CARP). docs/guide/plan.md describes the method;
in short:

* Every release point is a campaign of M drops of the scenario with the nominal release moved
  there (the release's own dispersion kept as offsets), flown by
  :func:`dropsim.campaign.runner.run_campaign` in its own folder ``OUT/points/<key>/``, with
  the same root seed at every point: drop k of every point meets the same wind, release
  offsets and sensor errors (common random numbers), so the difference between two points is
  the geometry, not the luck of the draw.
* p(x) is the fraction of the M drops that landed within R (a drop that did not land counts as
  a miss); its interval is the Wilson score interval at :data:`CI_LEVEL`.
* The search starts from a kinematic estimate of the reach (:func:`kinematic_estimate`): a
  glide at trim for ``h / Vv`` seconds reaches ``Vh h / Vv`` about the point the mean wind
  carries the canopy to, less a maneuver margin (a half turn at the law's turn radius). From
  that region's centre, :data:`DEFAULT_RAYS` rays are searched, one after the other, for the
  range where p crosses P: the first probe just inside the previous ray's boundary (the
  kinematic radius for the first ray), then outward steps until a probe is outside, then
  bisection until the bracket is at most ``resolution_m`` wide (:func:`_search_ray`).
* The inside/outside rule accounts for the sampling error of M drops by smoothing p along each
  ray: the flown points of a ray (the centre included) are fitted by the non-increasing
  function of range closest to them in least squares weighted by the drops (isotonic
  regression, pool-adjacent-violators), and a point is inside when its smoothed p is at least
  P. One unlucky interior point is pooled with its neighbours instead of punching a hole; the
  bisection probes the bracket of the smoothed decision, so it goes on where a probe
  contradicts its neighbours.
* The LAR is the star-shaped polygon through each ray's boundary range (the middle of its last
  bracket); its area is the polygon's. The CARP is the flown point with the highest p, ties to
  the one farthest inside the polygon. An empty LAR (no ray has a smoothed p >= P anywhere) has
  no CARP; the best point flown is reported instead.

The same plan flown with the ``unguided`` law (no control: the canopy glides on its release
heading) gives the unguided footprint, from the release point whose straight glide lands on
the target.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.runner import CampaignError, run_campaign, shared_dask_scheduler
from dropsim.io import results as _results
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
#: Rays searched from the centre of the kinematic estimate.
DEFAULT_RAYS = 12
#: Width of a ray's last bracket [m].
DEFAULT_RESOLUTION_M = 50.0
#: Probes of one ray at most (the bracket's far end, its growth, the bisection).
MAX_PROBES_PER_RAY = 16
#: Most drops at one release point.
MAX_DROPS_PER_POINT = 100_000
#: Most points of a dense grid (``grid_step_m``).
MAX_GRID_POINTS = 10_000
#: Below this wind speed [m/s] "into the wind" has no direction: towards the target instead.
CALM_MPS = 0.1
#: The plan's own files in its folder.
TABLE = "plan.parquet"
SUMMARY = "plan.json"
SETTINGS = "plan_settings.json"
POINTS = "points"
ANCHOR = "anchor"
#: Version of the plan folder's layout.
PLAN_VERSION = 1


class PlanError(CampaignError):
    """A plan that cannot start (bad settings, a scenario it cannot plan, another plan in
    the folder); the message is one line."""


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
        Drops flown at each release point (M >= 1).
    heading : {"into_wind", "towards_target", "scenario"}
        Release heading: into the forecast wind at the release altitude (towards the target
        in calm air), towards the target, or the scenario's own release heading.
    rays : int
        Rays searched from the kinematic centre (>= 3).
    resolution_m : float
        Width of each ray's last bracket [m] (> 0).
    grid_step_m : float or None
        Instead of the rays, a dense square grid of this step over the kinematic estimate's
        box (a check of the refinement; costs many more drops).
    unguided : bool
        Also plan the unguided footprint.
    root_seed : int
        Root seed of every point's campaign (the same at every point).
    """

    radius_m: float = 50.0
    probability: float = 0.9
    drops_per_point: int = 50
    heading: str = "into_wind"
    rays: int = DEFAULT_RAYS
    resolution_m: float = DEFAULT_RESOLUTION_M
    grid_step_m: float | None = None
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
        n = self.rays
        if isinstance(n, bool) or not isinstance(n, int) or not 3 <= n <= 360:
            raise PlanError(f"rays: expected an integer from 3 to 360, got {n!r}")
        if not (math.isfinite(self.resolution_m) and 1.0 <= self.resolution_m <= 1e5):
            raise PlanError(f"resolution_m: expected 1 m to 100 km, got {self.resolution_m!r}")
        g = self.grid_step_m
        if g is not None and not (math.isfinite(g) and 1.0 <= g <= 1e5):
            raise PlanError(f"grid_step_m: expected 1 m to 100 km, got {g!r}")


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


def isotonic_decreasing(values: Sequence[float], weights: Sequence[float]) -> list[float]:
    """The non-increasing sequence closest to ``values`` in weighted least squares
    (pool-adjacent-violators)."""
    blocks: list[list[float]] = []  # [weighted mean, weight, count]
    for v, w in zip(values, weights, strict=True):
        blocks.append([float(v), float(w), 1.0])
        while len(blocks) > 1 and blocks[-2][0] < blocks[-1][0]:
            v2, w2, n2 = blocks.pop()
            v1, w1, n1 = blocks.pop()
            wt = w1 + w2
            blocks.append([(v1 * w1 + v2 * w2) / wt if wt > 0 else 0.5 * (v1 + v2), wt, n1 + n2])
    out: list[float] = []
    for v, _, n in blocks:
        out.extend([v] * int(n))
    return out


@dataclass(frozen=True, kw_only=True)
class PointResult:
    """The drops of one release point.

    Attributes
    ----------
    mode : {"guided", "unguided"}
    key : str
        The point's folder name under ``OUT/points/``.
    ray : int
        Ray index (-1: the centre or a grid point).
    range_m : float
        Distance from the kinematic centre along the ray [m].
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
    ray: int
    range_m: float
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


# -- the kinematic estimate -------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class KinematicEstimate:
    """Where the search starts: a straight glide at trim in the mean wind.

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
        Drift of the mean wind below the release over the descent [m].
    centre_north_m, centre_east_m : float
        Guided: the release point whose still-air reach disc is centred on the target
        (``target - drift``); unguided: the release point whose straight glide on its release
        heading lands on the target.
    radius_m : float
        Guided: ``glide_reach_m - margin_m``; unguided: the required radius.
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
    """The straight-glide estimate of the region a plan searches (see the module's text).

    With a deployment the glide starts where the canopy has opened: ``altitude_loss_m``
    lower, thrown forward along the release heading and carried by the wind at the release
    (:class:`~dropsim.truth.deployment.Deployment`).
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
    glide = 0.0 if mode == "guided" else reach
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
    radius = max(reach - margin, settings.radius_m) if mode == "guided" else settings.radius_m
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
    df, _ = _results.read_impacts(summary.impacts_path)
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


# -- the plan ----------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Region:
    """The LAR of one mode.

    Attributes
    ----------
    mode : str
    estimate : KinematicEstimate
    boundary_north_m, boundary_east_m : tuple of float
        The LAR polygon's vertices, one a ray (empty: an empty LAR or a grid plan), NED [m].
    boundary_ranges_m : tuple of float
        Each ray's boundary range from the centre [m] (0: nothing inside on that ray).
    area_m2 : float
        Area of the LAR [m^2] (grid plan: inside cells times the cell area).
    carp : PointResult or None
        The CARP (``None``: empty LAR).
    best : PointResult
        The flown point with the highest p (the CARP when there is one).
    points : tuple of PointResult
        Every point flown, in flight order.
    inside : tuple of bool
        Each point's decision (smoothed p >= P along its ray; grid: p >= P).
    p_smoothed : tuple of float
        Each point's smoothed p (grid: p itself).
    extent : dict of str to float
        ``upwind_m``, ``downwind_m`` (signed positions along the forecast wind's direction
        relative to the target of the LAR's farthest upwind and downwind vertices; upwind is
        negative), ``crosswind_left_m``, ``crosswind_right_m`` (the same across it, right of
        the wind positive) [m]; NaN for an empty LAR.
    """

    mode: str
    estimate: KinematicEstimate
    boundary_north_m: tuple[float, ...]
    boundary_east_m: tuple[float, ...]
    boundary_ranges_m: tuple[float, ...]
    area_m2: float
    carp: PointResult | None
    best: PointResult
    points: tuple[PointResult, ...]
    inside: tuple[bool, ...]
    p_smoothed: tuple[float, ...]
    extent: dict[str, float] = field(default_factory=dict)

    @property
    def empty(self) -> bool:
        """True when no release point flown is inside."""
        return self.carp is None

    @property
    def n_drops(self) -> int:
        """Drops flown for this region."""
        return sum(p.drops for p in self.points)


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
    """

    settings: PlanSettings
    regions: dict[str, Region]
    wind_axis_rad: float
    n_drops: int
    n_flown: int
    out_dir: Path
    scenario: Scenario | None = None
    anchor: RampAnchor | None = None


class _Flyer:
    """Flies release points as campaigns under ``out_dir/points/`` and remembers them."""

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
        self.cache: dict[str, PointResult] = {}

    def fly(
        self, mode: str, ray: int, range_m: float, north_m: float, east_m: float
    ) -> PointResult:
        key = point_key(mode, north_m, east_m)
        if key in self.cache:
            return replace(self.cache[key], ray=ray, range_m=range_m)
        s = self.settings
        heading = release_heading_rad(self.scenario, s.heading, north_m, east_m)
        sc = scenario_at(mode_scenario(self.scenario, mode), north_m, east_m, heading)
        folder = self.out_dir / POINTS / key
        summary = run_campaign(
            sc,
            n_drops=s.drops_per_point,
            root_seed=s.root_seed,
            out_dir=folder,
            resume=True,
            **self.run_kwargs,
        )
        self.n_flown += summary.n_run
        df, _ = _results.read_impacts(summary.impacts_path)
        status = df["status"].to_numpy(dtype=str)
        miss = df["miss_m"].to_numpy(dtype=float)
        landed = status == "landed"
        within = int(np.sum(landed & (miss <= s.radius_m)))
        result = PointResult(
            mode=mode,
            key=key,
            ray=ray,
            range_m=float(range_m),
            north_m=float(north_m),
            east_m=float(east_m),
            heading_rad=float(heading),
            drops=len(df),
            within=within,
            landed=int(np.sum(landed)),
            timeout=int(np.sum(status == "timeout")),
            diverged=int(np.sum(status == "diverged")),
            error=int(np.sum(status == "error")),
            median_miss_m=float(np.median(miss[landed])) if landed.any() else math.nan,
        )
        self.cache[key] = result
        if self.progress is not None:
            lo, hi = result.ci
            self.progress(
                f"{mode} point {len(self.cache)}: N {north_m:.0f} m E {east_m:.0f} m  "
                f"p = {result.p:.2f} ({lo:.2f}-{hi:.2f})  flown {summary.n_run}"
            )
        return result


def _snap(x_m: float) -> float:
    """A coordinate with the rounding error of a sine or cosine (below 1 nm) made 0, so that
    a point on an axis is written as 0 (a scenario file refuses magnitudes below 1e-12)."""
    return 0.0 if abs(x_m) < 1e-9 else float(x_m)


def _ray_unit(k: int, n: int, axis_rad: float) -> tuple[float, float]:
    """Unit vector of ray k of n, ray 0 pointing upwind of the wind axis."""
    angle = axis_rad + math.pi + 2.0 * math.pi * k / n
    return math.cos(angle), math.sin(angle)


def _ray_decisions(
    centre: PointResult, probes: list[PointResult], P: float
) -> tuple[list[PointResult], list[float]]:
    """A ray's points by range (the centre first) and their smoothed p."""
    pts = [centre, *sorted(probes, key=lambda q: q.range_m)]
    smooth = isotonic_decreasing([q.p for q in pts], [q.drops for q in pts])
    return pts, smooth


def _search_ray(
    flyer: _Flyer,
    mode: str,
    k: int,
    centre: PointResult,
    est: KinematicEstimate,
    axis_rad: float,
    guess_m: float,
) -> tuple[float, list[PointResult]]:
    """Search one ray for the range where the smoothed p crosses P; returns the boundary
    range (0: nothing inside) and the ray's probes.

    The first probe is one step (``2 resolution_m``) inside the guess (the previous ray's
    boundary, or the kinematic radius); then a probe one step farther out than the farthest
    inside (the step doubling each time), or the middle of the bracket between the last
    point inside and the first outside, until that bracket is at most ``resolution_m`` wide.
    """
    s = flyer.settings
    P = s.probability
    un, ue = _ray_unit(k, s.rays, axis_rad)
    probes: list[PointResult] = []

    def probe(r: float) -> None:
        probes.append(
            flyer.fly(
                mode, k, r, _snap(est.centre_north_m + r * un), _snap(est.centre_east_m + r * ue)
            )
        )

    step = 2.0 * s.resolution_m
    probe(max(guess_m - step, 0.5 * guess_m))
    while len(probes) < MAX_PROBES_PER_RAY:
        pts, smooth = _ray_decisions(centre, probes, P)
        inside = [i for i, v in enumerate(smooth) if v >= P]
        if not inside:
            return 0.0, probes
        last = inside[-1]
        if last == len(pts) - 1:  # the farthest point is inside: look farther
            probe(pts[-1].range_m + step)
            step *= 2.0
            continue
        r_in, r_out = pts[last].range_m, pts[last + 1].range_m
        if r_out - r_in <= s.resolution_m:
            return 0.5 * (r_in + r_out), probes
        probe(0.5 * (r_in + r_out))
    pts, smooth = _ray_decisions(centre, probes, P)
    inside = [i for i, v in enumerate(smooth) if v >= P]
    if not inside:
        return 0.0, probes
    last = inside[-1]
    r_out = pts[last + 1].range_m if last + 1 < len(pts) else pts[last].range_m
    return 0.5 * (pts[last].range_m + r_out), probes


def _polygon_area(north: Sequence[float], east: Sequence[float]) -> float:
    x, y = np.asarray(east, float), np.asarray(north, float)
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def _distance_inside(n: float, e: float, bn: Sequence[float], be: Sequence[float]) -> float:
    """Distance from a point to the polygon's nearest edge [m]."""
    best = math.inf
    m = len(bn)
    for i in range(m):
        an, ae, cn, ce = bn[i], be[i], bn[(i + 1) % m], be[(i + 1) % m]
        dn, de = cn - an, ce - ae
        L2 = dn * dn + de * de
        t = 0.0 if L2 == 0.0 else max(0.0, min(1.0, ((n - an) * dn + (e - ae) * de) / L2))
        best = min(best, math.hypot(n - (an + t * dn), e - (ae + t * de)))
    return best


def _extent(
    scenario: Scenario, bn: Sequence[float], be: Sequence[float], axis_rad: float
) -> dict[str, float]:
    if not bn:
        nan = math.nan
        return dict.fromkeys(
            ("upwind_m", "downwind_m", "crosswind_left_m", "crosswind_right_m"), nan
        )
    tn, te = scenario.nominal.target_north_m, scenario.nominal.target_east_m
    c, s = math.cos(axis_rad), math.sin(axis_rad)
    along = [c * (n - tn) + s * (e - te) for n, e in zip(bn, be, strict=True)]
    across = [-s * (n - tn) + c * (e - te) for n, e in zip(bn, be, strict=True)]
    return {
        "upwind_m": min(along),
        "downwind_m": max(along),
        "crosswind_left_m": min(across),
        "crosswind_right_m": max(across),
    }


def _choose_carp(
    points: Sequence[PointResult],
    inside: Sequence[bool],
    bn: Sequence[float],
    be: Sequence[float],
) -> PointResult | None:
    cands = [q for q, ok in zip(points, inside, strict=True) if ok]
    if not cands:
        return None
    top = max(q.p for q in cands)
    tied = [q for q in cands if q.p == top]
    if len(bn) >= 3:
        return max(tied, key=lambda q: _distance_inside(q.north_m, q.east_m, bn, be))
    return tied[0]


def _plan_rays(
    flyer: _Flyer, scenario: Scenario, mode: str, est: KinematicEstimate, axis_rad: float
) -> Region:
    s = flyer.settings
    centre = flyer.fly(mode, -1, 0.0, _snap(est.centre_north_m), _snap(est.centre_east_m))
    points: list[PointResult] = [centre]
    inside: list[bool] = [False]
    smoothed: list[float] = [centre.p]
    ranges: list[float] = []
    centre_inside = False
    guess = est.radius_m
    for k in range(s.rays):
        boundary, probes = _search_ray(flyer, mode, k, centre, est, axis_rad, guess)
        ranges.append(boundary)
        if boundary > 0.0:
            guess = boundary
        pts, smooth = _ray_decisions(centre, probes, s.probability)
        centre_inside = centre_inside or smooth[0] >= s.probability
        for q, v in zip(pts[1:], smooth[1:], strict=True):
            points.append(q)
            inside.append(v >= s.probability)
            smoothed.append(v)
    inside[0] = centre_inside
    if any(r > 0.0 for r in ranges):
        bn, be = [], []
        for k, r in enumerate(ranges):
            un, ue = _ray_unit(k, s.rays, axis_rad)
            bn.append(_snap(est.centre_north_m + r * un))
            be.append(_snap(est.centre_east_m + r * ue))
        area = _polygon_area(bn, be)
    else:
        bn, be, area = [], [], 0.0
    carp = _choose_carp(points, inside, bn, be)
    best = carp if carp is not None else max(points, key=lambda q: q.p)
    return Region(
        mode=mode,
        estimate=est,
        boundary_north_m=tuple(bn),
        boundary_east_m=tuple(be),
        boundary_ranges_m=tuple(ranges),
        area_m2=area,
        carp=carp,
        best=best,
        points=tuple(points),
        inside=tuple(inside),
        p_smoothed=tuple(smoothed),
        extent=_extent(scenario, bn, be, axis_rad),
    )


def _plan_grid(
    flyer: _Flyer, scenario: Scenario, mode: str, est: KinematicEstimate, axis_rad: float
) -> Region:
    s = flyer.settings
    step = s.grid_step_m
    assert step is not None
    half = 1.5 * est.radius_m + s.radius_m
    n = math.ceil(half / step)
    if (2 * n + 1) ** 2 > MAX_GRID_POINTS:
        raise PlanError(
            f"grid_step_m: a {step:g} m grid over the {2 * half:.0f} m box has "
            f"{(2 * n + 1) ** 2} points; expected at most {MAX_GRID_POINTS} (a coarser step)"
        )
    offsets = np.arange(-n, n + 1) * step
    points: list[PointResult] = []
    for dn in offsets:
        for de in offsets:
            points.append(
                flyer.fly(
                    mode,
                    -1,
                    math.hypot(dn, de),
                    _snap(est.centre_north_m + float(dn)),
                    _snap(est.centre_east_m + float(de)),
                )
            )
    inside = [q.p >= s.probability for q in points]
    carp = _choose_carp(points, inside, [], [])
    best = carp if carp is not None else max(points, key=lambda q: q.p)
    return Region(
        mode=mode,
        estimate=est,
        boundary_north_m=(),
        boundary_east_m=(),
        boundary_ranges_m=(),
        area_m2=float(sum(inside)) * step * step,
        carp=carp,
        best=best,
        points=tuple(points),
        inside=tuple(inside),
        p_smoothed=tuple(q.p for q in points),
        extent=_extent(
            scenario,
            [q.north_m for q, ok in zip(points, inside, strict=True) if ok],
            [q.east_m for q, ok in zip(points, inside, strict=True) if ok],
            axis_rad,
        ),
    )


def wind_axis_rad(scenario: Scenario) -> float:
    """Direction the mean forecast wind below the release blows towards [rad] (the assumed
    wind's direction in calm air)."""
    nom = scenario.nominal
    wn, we = mean_wind_below_ned_mps(nom.wind, nom.release_altitude_m)
    if math.hypot(wn, we) < CALM_MPS:
        return nom.assumed_wind_towards_rad
    return math.atan2(we, wn)


def _settings_doc(scenario: Scenario, settings: PlanSettings) -> dict[str, Any]:
    from dropsim.io.scenario_yaml import drop_identity_text

    return {
        "plan_version": PLAN_VERSION,
        "settings": asdict(settings),
        "scenario_sha256": _results.scenario_sha256(drop_identity_text(scenario)),
    }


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
    if old.get("scenario_sha256") != doc["scenario_sha256"]:
        raise PlanError(f"{out_dir}: holds a plan of another scenario; cannot resume it")
    for key, value in doc["settings"].items():
        if old.get("settings", {}).get(key) != value:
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
) -> PlanResult:
    """Plan the release: the LAR, its CARP and the unguided footprint; write the table.

    Parameters
    ----------
    scenario : Scenario
        A scenario whose truth does not depend on the guidance law (:func:`check_plannable`).
    settings : PlanSettings
    out_dir : Path
        The plan's folder: ``points/`` (one campaign folder per release point),
        ``plan.parquet`` (one row per point, :func:`plan_table`), ``plan.json``
        (the regions, :func:`plan_summary`).
    jobs, backend, scheduler
        As for :func:`dropsim.campaign.runner.run_campaign`.
    resume : bool
        Continue the plan in ``out_dir`` (same scenario and settings); points on disk are
        read, not flown again, and the search takes the same path.
    progress : callable or None
        Called with a one-line message after each point.

    Raises
    ------
    PlanError
        A scenario it cannot plan, or a folder holding another plan.
    CampaignInterrupted, CampaignOutputError, ...
        As raised by the campaign of a point (its drops are saved; ``resume`` continues).
    """
    check_plannable(scenario)
    out_dir = Path(out_dir)
    doc = _settings_doc(scenario, settings)
    _check_folder(out_dir, doc, resume=resume)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        text = json.dumps(doc, indent=1, sort_keys=True) + "\n"
        _results.atomic_write(out_dir / SETTINGS, lambda f: f.write(text.encode()))
    except OSError as exc:
        raise _results.OutputError(f"{out_dir / SETTINGS}: cannot write ({exc})") from None
    if backend == "loky" and jobs == -1:
        # every core: a plan's points are small campaigns (the runner would fly each in this
        # process), but together thousands of drops, and the workers start once for all
        jobs = os.cpu_count() or 1
    regions: dict[str, Region] = {}
    modes = MODES if settings.unguided else ("guided",)
    with (
        _results.lock_folder(out_dir),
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
            plan = _plan_grid if settings.grid_step_m is not None else _plan_rays
            regions[mode] = plan(flyer, scenario, mode, est, axis)
        result = PlanResult(
            settings=settings,
            regions=regions,
            wind_axis_rad=axis,
            n_drops=sum(r.n_drops for r in regions.values()),
            n_flown=flyer.n_flown,
            out_dir=out_dir,
            scenario=scenario,
            anchor=anchor,
        )
        write_plan(result, scenario)
    return result


# -- outputs -----------------------------------------------------------------------------------


def plan_rows(result: PlanResult, scenario: Scenario) -> list[dict[str, Any]]:
    """One row per release point flown (each point once, in flight order)."""
    rows: list[dict[str, Any]] = []
    site = scenario.site
    for region in result.regions.values():
        seen: set[str] = set()
        carp_key = region.carp.key if region.carp is not None else ""
        for q, ok, ps in zip(region.points, region.inside, region.p_smoothed, strict=True):
            if q.key in seen:
                continue
            seen.add(q.key)
            lo, hi = q.ci
            row: dict[str, Any] = {
                "mode": q.mode,
                "point": q.key,
                "ray": q.ray,
                "range_m": q.range_m,
                "release_north_m": q.north_m,
                "release_east_m": q.east_m,
                "release_heading_rad": q.heading_rad,
                "release_altitude_m": scenario.nominal.release_altitude_m,
                "drops": q.drops,
                "within": q.within,
                "p": q.p,
                "p_ci_low": lo,
                "p_ci_high": hi,
                "p_smoothed": ps,
                "inside": bool(ok),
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


def plan_summary(result: PlanResult) -> dict[str, Any]:
    """The plan's regions as plain data (written to ``plan.json``)."""
    s = result.settings
    regions: dict[str, Any] = {}
    for mode, r in result.regions.items():

        def point(q: PointResult | None) -> dict[str, Any] | None:
            if q is None:
                return None
            lo, hi = q.ci
            return {
                "north_m": q.north_m,
                "east_m": q.east_m,
                "heading_rad": q.heading_rad,
                "p": q.p,
                "p_ci_low": lo,
                "p_ci_high": hi,
                "drops": q.drops,
                "median_miss_m": q.median_miss_m,
                "point": q.key,
            }

        regions[mode] = {
            "estimate": asdict(r.estimate),
            "boundary_north_m": list(r.boundary_north_m),
            "boundary_east_m": list(r.boundary_east_m),
            "boundary_ranges_m": list(r.boundary_ranges_m),
            "area_m2": r.area_m2,
            "extent": r.extent,
            "carp": point(r.carp),
            "best": point(r.best),
            "n_points": len({q.key for q in r.points}),
            "n_drops": r.n_drops,
        }
    return {
        "plan_version": PLAN_VERSION,
        "settings": asdict(s),
        "ci_level": CI_LEVEL,
        "wind_axis_rad": result.wind_axis_rad,
        "n_drops": result.n_drops,
        "ramp_anchor": None if result.anchor is None else asdict(result.anchor),
        "regions": regions,
    }


def write_plan(result: PlanResult, scenario: Scenario) -> None:
    """Write ``plan.parquet`` and ``plan.json`` atomically (strict JSON: NaN as null)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = result.out_dir
    table = pa.Table.from_pylist(plan_rows(result, scenario))
    summary = _results.json_safe(plan_summary(result))
    meta = {b"dropsim_plan": json.dumps(summary, sort_keys=True, allow_nan=False).encode()}
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    text = json.dumps(summary, indent=1, sort_keys=True, allow_nan=False) + "\n"
    for path, write in (
        (out / TABLE, lambda f: pq.write_table(table, f)),
        (out / SUMMARY, lambda f: f.write(text.encode())),
    ):
        try:
            _results.atomic_write(path, write)
        except OSError as exc:
            raise _results.OutputError(f"{path}: cannot write ({exc})") from None


def read_plan(out_dir: Path) -> dict[str, Any]:
    """The summary of a finished plan (``plan.json``).

    Raises
    ------
    PlanError
        No finished plan in the folder, or an unreadable summary.
    """
    path = Path(out_dir) / SUMMARY
    if not path.is_file():
        raise PlanError(f"{path}: no finished plan here (run dropsim plan first)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PlanError(f"{path}: cannot read the plan ({exc})") from None
    if not isinstance(doc, dict) or doc.get("plan_version") != PLAN_VERSION:
        raise PlanError(f"{path}: not a plan of this dropsim (plan_version {PLAN_VERSION})")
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
    from dropsim.io.scenario_yaml import drop_identity_text

    if settings_doc.get("scenario_sha256") != _results.scenario_sha256(
        drop_identity_text(scenario)
    ):
        raise PlanError(
            f"{plan_dir}: is the plan of another scenario (or of another version of it)"
        )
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
    df, _ = _results.read_impacts(impacts_path)
    landed = (df["status"] == "landed").to_numpy()
    within = int(np.sum(landed & (df["miss_m"].to_numpy(dtype=float) <= radius)))
    n = len(df)
    lo, hi = wilson_interval(within, n)
    return (
        f"p(miss <= {radius:g} m) at the CARP: {within / n:.2f} (95 % CI {lo:.2f}-{hi:.2f}, "
        f"{within} of {n} drops); the plan: {carp['p']:.2f} "
        f"({carp['p_ci_low']:.2f}-{carp['p_ci_high']:.2f}, {carp['drops']} drops)"
    )
