"""Flying a plan's release points: each a campaign under ``OUT/points/<key>/`` flown by
:func:`dropsim.campaign.runner.run_campaign` stage by stage within the drop budget, and the
anchor campaign of a ramp the scenario starts at each drop's TIP."""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from dropsim.campaign.plan.bound import (
    mode_scenario,
    point_key,
    release_heading_rad,
    scenario_at,
)
from dropsim.campaign.plan.lattice import Lattice
from dropsim.campaign.plan.points import (
    ANCHOR,
    POINTS,
    PlanError,
    PlanSettings,
    PointResult,
    decided,
    stages,
)
from dropsim.campaign.runner import run_campaign
from dropsim.io.impacts_table import read_impacts
from dropsim.scenario import Scenario
from dropsim.truth.wind import RampWind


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


def fly_point(
    scenario: Scenario,
    folder: Path,
    n_drops: int,
    root_seed: int,
    criterion: tuple[str, float],
    run_kwargs: dict[str, Any],
) -> tuple[tuple[int, int, int, int, int, int, float], int]:
    """The first ``n_drops`` drops of a point's campaign (flown now, or read from its table
    when it holds as many): ``(drops, within, landed, timeout, diverged, error, median miss)``
    and the drops flown now; ``within`` counts the drops that meet ``criterion`` (its name
    and the radius, :func:`dropsim.campaign.dz.successes`). A campaign's first n drops are
    the campaign of n drops."""
    from dropsim.campaign.dz import successes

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
        successes(scenario.drop_zone, df, *criterion),
        int(np.sum(landed)),
        int(np.sum(status == "timeout")),
        int(np.sum(status == "diverged")),
        int(np.sum(status == "error")),
        float(np.median(miss[landed])) if landed.any() else math.nan,
    )
    return counts, n_run


class Flyer:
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
        todo = sorted({n for n in nodes if n not in known})
        if not todo:
            return True
        fresh: dict[tuple[int, int], PointResult] = {}
        ok = True
        for n_stage in self.stages:
            batch = [n for n in todo if n not in fresh or self._goes_on(fresh[n], n_stage)]
            fitted, ok = self._fit(batch, fresh, n_stage, spent)
            if not fitted:
                break
            fresh.update(self._fly_stage(mode, lattice, fitted, n_stage, level))
            if not ok:
                break
        for n in todo:
            if n in fresh:
                known[n] = fresh[n]
                self._report(fresh[n], len(known), level)
        return ok

    def _goes_on(self, q: PointResult, n_stage: int) -> bool:
        """Whether a point flown to an earlier stage flies this one (its interval straddles P)."""
        return q.drops < n_stage and not decided(q.within, q.drops, self.settings.probability)

    def _fit(
        self,
        batch: list[tuple[int, int]],
        fresh: dict[tuple[int, int], PointResult],
        n_stage: int,
        spent: list[int],
    ) -> tuple[list[tuple[int, int]], bool]:
        """The nodes of a stage's batch that fit in the budget (in order; ``spent`` counts
        them), and False when one did not."""
        fitted: list[tuple[int, int]] = []
        for n in batch:
            extra = n_stage - (fresh[n].drops if n in fresh else 0)
            if spent[0] + extra > self.settings.max_drops:
                return fitted, False
            spent[0] += extra
            fitted.append(n)
        return fitted, True

    def _fly_stage(
        self,
        mode: str,
        lattice: Lattice,
        nodes: list[tuple[int, int]],
        n_stage: int,
        level: int,
    ) -> dict[tuple[int, int], PointResult]:
        """The first ``n_stage`` drops at each node (side by side with loky and several jobs)."""
        s = self.settings
        sc_mode = mode_scenario(self.scenario, mode)
        tasks = []
        for i, j in nodes:
            north, east = lattice.position(i, j)
            heading = release_heading_rad(self.scenario, s.heading, north, east)
            tasks.append((point_key(mode, north, east), i, j, north, east, heading))
        args = [
            (
                scenario_at(sc_mode, north, east, heading),
                self.out_dir / POINTS / key,
                n_stage,
                s.root_seed,
                (s.criterion, s.radius_m),
            )
            for key, _, _, north, east, heading in tasks
        ]
        n_par = self._parallel(len(tasks))
        if n_par:
            from joblib import Parallel, delayed

            outs = Parallel(n_jobs=n_par, backend="loky")(
                delayed(fly_point)(*a, {"jobs": 1, "engine": self.run_kwargs.get("engine", "auto")})
                for a in args
            )
        else:
            outs = [fly_point(*a, self.run_kwargs) for a in args]
        out: dict[tuple[int, int], PointResult] = {}
        for (key, i, j, north, east, heading), (counts, n_run) in zip(tasks, outs, strict=True):
            self.n_flown += n_run
            drops, within, landed, timeout, diverged, error, median = counts
            out[(i, j)] = PointResult(
                mode=mode, key=key, i=i, j=j, level=level, north_m=north, east_m=east,
                heading_rad=float(heading), drops=drops, within=within, landed=landed,
                timeout=timeout, diverged=diverged, error=error, median_miss_m=median,
            )  # fmt: skip
        return out

    def _report(self, q: PointResult, n_known: int, level: int) -> None:
        if self.progress is not None:
            lo, hi = q.ci
            self.progress(
                f"{q.mode} point {n_known} (stage {level}): N {q.north_m:.0f} m "
                f"E {q.east_m:.0f} m  p = {q.p:.2f} ({lo:.2f}-{hi:.2f}, {q.drops} drops)"
            )
