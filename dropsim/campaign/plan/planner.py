"""The plan: :func:`plan_release` searches each mode and writes the plan's folder."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dropsim.campaign.drops import check_engine
from dropsim.campaign.parallel import shared_dask_scheduler
from dropsim.campaign.plan.bound import (
    KinematicEstimate,
    check_criterion,
    check_plannable,
    kinematic_estimate,
)
from dropsim.campaign.plan.files import check_folder, read_plan, settings_doc, write_plan
from dropsim.campaign.plan.fly import Flyer, anchor_ramp
from dropsim.campaign.plan.lattice import plan_lattice
from dropsim.campaign.plan.points import MODES, SETTINGS, PlanError, PlanSettings
from dropsim.campaign.plan.region import PlanResult, Region, region_of, wind_axis_rad
from dropsim.campaign.plan.replan import UpdateReport, WindUpdate, replan_search
from dropsim.campaign.plan.search import Search
from dropsim.io.atomic import OutputError, atomic_write, lock_folder
from dropsim.scenario import Scenario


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
    engine: str = "auto",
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
        the decisions changed (:func:`~dropsim.campaign.plan.replan.replan_search`).
    engine : str
        The loop that flies the drops, as for :func:`dropsim.campaign.runner.run_campaign`.

    Raises
    ------
    dropsim.errors.ParameterError
        ``engine`` is not one of :data:`dropsim.campaign.drops.ENGINES`.
    PlanError
        A scenario it cannot plan, a folder holding another plan, an old plan it cannot read.
    CampaignInterrupted, CampaignOutputError, ...
        As raised by the campaign of a point (its drops are saved; ``resume`` continues).
    """
    check_engine(engine)
    check_plannable(scenario)
    check_criterion(scenario, settings)
    out_dir = Path(out_dir)
    old_doc = None if update is None else _old_plan(update, settings)
    doc = settings_doc(scenario, settings, update)
    check_folder(out_dir, doc, resume=resume)
    _write_settings(out_dir, doc)
    if backend == "loky" and jobs == -1:
        jobs = os.cpu_count() or 1
    regions: dict[str, Region] = {}
    modes = MODES if settings.unguided else ("guided",)
    report = None
    with (
        lock_folder(out_dir),
        shared_dask_scheduler(backend, scheduler, jobs) as shared,
    ):
        run_kwargs = {"jobs": jobs, "backend": backend, "scheduler": shared, "engine": engine}
        scenario, anchor = anchor_ramp(scenario, settings, out_dir, run_kwargs)
        if anchor is not None and progress is not None:
            progress(anchor.line())
        flyer = Flyer(scenario, settings, out_dir, run_kwargs, progress)
        axis = wind_axis_rad(scenario)
        for mode in modes:
            est = kinematic_estimate(scenario, settings, mode)
            old_region = None if old_doc is None else old_doc["regions"].get(mode)
            search, leaves, old_node, band = _search_mode(
                flyer, mode, est, settings, old_region, update
            )
            regions[mode] = region_of(search, leaves, scenario, axis)
            if mode == "guided" and old_doc is not None:
                report = _update_report(old_doc, search, old_node, regions[mode], band)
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


def _search_mode(
    flyer: Flyer,
    mode: str,
    est: KinematicEstimate,
    settings: PlanSettings,
    old_region: dict[str, Any] | None,
    update: WindUpdate | None,
) -> tuple[Search, list[tuple[tuple[int, int, int], str]], tuple[int, int] | None, float]:
    """One mode's search: a plan, or a re-plan from the old region when there is one.

    Returns the search, its leaves, the old CARP's node (re-plan only) and the
    drift-change band [m] (NaN for a plan)."""
    if update is None or old_region is None or not old_region.get("polygons"):
        # nothing to start from: a plan
        search = Search(flyer, mode, est, plan_lattice(est, settings), None)
        return search, search.run(), None, math.nan
    search, old_node, band = replan_search(flyer, mode, est, old_region, update.from_dir)
    return search, search.run([] if old_node is None else [old_node]), old_node, band


def _old_plan(update: WindUpdate, settings: PlanSettings) -> dict[str, Any]:
    """The plan a re-plan starts from; refused when its lattice is not this one's."""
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
    return old_doc


def _write_settings(out_dir: Path, doc: dict[str, Any]) -> None:
    """The plan's settings file, written before the first drop (what resume checks)."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        text = json.dumps(doc, indent=1, sort_keys=True) + "\n"
        atomic_write(out_dir / SETTINGS, lambda f: f.write(text.encode()))
    except OSError as exc:
        raise OutputError(f"{out_dir / SETTINGS}: cannot write ({exc})") from None


def _update_report(
    old_doc: dict[str, Any],
    search: Search,
    old_node: tuple[int, int] | None,
    region: Region,
    band_m: float,
) -> UpdateReport:
    """A re-plan's old and new guided CARP, p at the old one now, their distance."""
    old_carp = (old_doc["regions"].get("guided") or {}).get("carp")
    now = None if old_node is None else search.known.get(old_node)
    new = region.carp
    dist = math.nan
    if isinstance(old_carp, dict) and new is not None:
        dist = math.hypot(new.north_m - old_carp["north_m"], new.east_m - old_carp["east_m"])
    return UpdateReport(old_carp=old_carp, old_carp_now=now, distance_m=dist, band_m=band_m)
