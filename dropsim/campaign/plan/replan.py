"""A re-plan after a new wind: the old plan's region as the new search's prior."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.plan.bound import KinematicEstimate
from dropsim.campaign.plan.fly import Flyer
from dropsim.campaign.plan.lattice import Lattice, plan_lattice, points_in_ring
from dropsim.campaign.plan.points import POINTS, FloatArray, PlanError, PlanSettings, PointResult
from dropsim.campaign.plan.search import Prior, Search
from dropsim.scenario import Scenario, forecast_wind_ned_mps, mean_wind_below_ned_mps

#: Altitudes at which :func:`drift_change_bound_m` compares the two winds.
_BOUND_LEVELS = 301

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
    band_m : float
        The band about the moved old boundary whose coarse cells were flown first
        (:func:`drift_change_bound_m`, or one coarse cell without the old plan's points) [m].
    """

    old_carp: dict[str, Any] | None
    old_carp_now: PointResult | None
    distance_m: float
    band_m: float = math.nan


def prior_from_plan(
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


def array_prior(values: FloatArray) -> Prior:
    """A prior from its values on a lattice (``[i + half, j + half]``)."""
    half = (values.shape[0] - 1) // 2

    def prior(i: int, j: int) -> float:
        return float(values[i + half, j + half])

    return prior


def lattice_of(doc: dict[str, Any], path: Path) -> Lattice:
    try:
        return Lattice(
            **{k: doc[k] for k in ("origin_north_m", "origin_east_m", "step_m", "half", "coarse")}
        )
    except (KeyError, TypeError) as exc:
        raise PlanError(f"{path}: a region without its lattice ({exc})") from None


def drift_change_bound_m(old: Scenario, new: Scenario, descent_time_s: float) -> float:
    """The most a descent's drift can change beyond the bound's shift under a new wind [m].

    A descent at a constant sink rate spends the same time at every altitude, so its drift
    changes by ``T`` times the mean change of the forecast below the release: the shift of
    the bound's centre, which the re-plan's prior applies. A descent that turns or brakes
    weights the altitudes otherwise; its drift changes by at most ``T max_h |dw(h) - mean
    dw|`` more (``dw`` the new forecast minus the old; the extreme of a descent that lingers
    at the worst altitude, so a loose bound)."""
    h = old.nominal.release_altitude_m
    mn = np.subtract(
        mean_wind_below_ned_mps(new.nominal.wind, h), mean_wind_below_ned_mps(old.nominal.wind, h)
    )
    worst = 0.0
    for z in np.linspace(0.0, h, _BOUND_LEVELS):
        dn, de = np.subtract(
            forecast_wind_ned_mps(new.nominal.wind, float(z)),
            forecast_wind_ned_mps(old.nominal.wind, float(z)),
        )
        worst = max(worst, math.hypot(dn - mn[0], de - mn[1]))
    return descent_time_s * worst


def old_plan_scenario(from_dir: Path, region_doc: dict[str, Any]) -> Scenario | None:
    """The scenario an old plan's points flew (its old wind), read from the stored text of its
    CARP's campaign (or its best point's); None when the folder has no such point."""
    from dropsim.io.atomic import ResultsError
    from dropsim.io.fields import ScenarioError
    from dropsim.io.impacts_table import read_impacts
    from dropsim.io.scenario_identity import scenario_from_stored_text

    for what in ("carp", "best"):
        point = region_doc.get(what)
        if not isinstance(point, dict):
            continue
        table = Path(from_dir) / POINTS / str(point.get("point")) / "impacts.parquet"
        if not table.is_file():
            continue
        try:
            _, meta = read_impacts(table)
            return scenario_from_stored_text(meta.scenario_text, str(table))
        except (ResultsError, ScenarioError, OSError):
            continue
    return None


def near_boundary(prior: FloatArray, step_m: float, band_m: float) -> NDArray[np.bool_]:
    """The nodes within ``band_m`` (and one step) of a prior's boundary: of the nodes with the
    other decision, the nearest lies at most that far."""
    from scipy.ndimage import distance_transform_edt

    inside = prior >= 0.5
    if inside.all() or not inside.any():
        return np.zeros(prior.shape, dtype=bool)
    # the distance from each node to the nearest node of the other decision, in steps
    to_other = np.where(inside, distance_transform_edt(inside), distance_transform_edt(~inside))
    return np.asarray(to_other * step_m <= band_m + step_m, dtype=bool)


def replan_search(
    flyer: Flyer,
    mode: str,
    est: KinematicEstimate,
    old_region: dict[str, Any],
    from_dir: Path,
) -> tuple[Search, tuple[int, int] | None, float]:
    """A re-plan's search of one mode: on the old plan's lattice (grown to the new bound), its
    prior the old region moved by the bound's shift, its band the drift's further change
    (:func:`drift_change_bound_m`); returns the search (run), the old CARP's node and the band.
    """
    settings: PlanSettings = flyer.settings
    lattice = plan_lattice(est, settings, like=lattice_of(old_region["lattice"], from_dir))
    old_bound = old_region["bound"]
    values = prior_from_plan(
        old_region,
        lattice,
        est.centre_north_m - old_bound["centre_north_m"],
        est.centre_east_m - old_bound["centre_east_m"],
    )
    old = old_plan_scenario(from_dir, old_region)
    band = (
        lattice.coarse * lattice.step_m
        if old is None
        else drift_change_bound_m(old, flyer.scenario, float(old_bound["descent_time_s"]))
    )
    search = Search(
        flyer, mode, est, lattice, array_prior(values), near_boundary(values, lattice.step_m, band)
    )
    old_node = None
    carp = old_region.get("carp")
    if isinstance(carp, dict):
        old_node = (
            round((carp["north_m"] - lattice.origin_north_m) / lattice.step_m),
            round((carp["east_m"] - lattice.origin_east_m) / lattice.step_m),
        )
    return search, old_node, band
