"""``dropsim plan``: the launch acceptability region (LAR) and the computed air release point."""

from __future__ import annotations

import math
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from dropsim.cli._common import (
    EXIT_INTERRUPTED,
    EXIT_OUTPUT_ERROR,
    STRICT_HELP,
    BackendOption,
    PluginOption,
    SchedulerOption,
    check_address_space,
    check_parallel,
    fail,
    report_warnings,
    stops_between_campaigns,
)

if TYPE_CHECKING:
    from dropsim.campaign.plan import PlanResult, Region
    from dropsim.scenario import Scenario

#: The plot a plan writes in its folder.
PLOT = "lar.png"


def _deg(rad: float) -> float:
    return math.degrees(rad) % 360.0


def _along(x_m: float) -> str:
    return f"{abs(x_m):.0f} m {'upwind' if x_m < 0 else 'downwind'}"


def _across(y_m: float) -> str:
    return f"{abs(y_m):.0f} m {'left' if y_m < 0 else 'right'}"


def region_lines(region: Region, probability: float) -> list[str]:
    """What the command prints about one region."""
    mode = region.mode
    if region.empty:
        b = region.best
        lo, hi = b.ci
        return [
            f"{mode} LAR: empty: no release point flown has p >= {probability:g}; best point "
            f"N {b.north_m:.0f} m E {b.east_m:.0f} m, p = {b.p:.2f} (95 % CI {lo:.2f}-{hi:.2f}, "
            f"{b.drops} drops), median miss {b.median_miss_m:.1f} m"
        ]
    x = region.extent
    c = region.carp
    assert c is not None
    lo, hi = c.ci
    return [
        f"{mode} LAR: area {region.area_m2 / 1e6:.3f} km^2; along the wind from "
        f"{_along(x['upwind_m'])} to {_along(x['downwind_m'])} of the target; across it from "
        f"{_across(x['crosswind_left_m'])} to {_across(x['crosswind_right_m'])}",
        f"{mode} CARP: N {c.north_m:.0f} m E {c.east_m:.0f} m, heading {_deg(c.heading_rad):.0f} "
        f"deg; p = {c.p:.2f} (95 % CI {lo:.2f}-{hi:.2f}, {c.drops} drops), median miss "
        f"{c.median_miss_m:.1f} m",
    ]


def write_plot(result: PlanResult, scenario: Scenario, path: Path) -> None:
    """Draw the plan's map (see :func:`dropsim.plots.plan_plot`) and save it."""
    import numpy as np

    from dropsim.campaign.plan import plan_summary
    from dropsim.plots import plan_plot

    doc = plan_summary(result)
    points: dict[str, dict[str, Any]] = {}
    for mode, region in result.regions.items():
        seen: dict[str, Any] = {q.key: q for q in region.points}
        qs = list(seen.values())
        points[mode] = {
            "north_m": np.array([q.north_m for q in qs]),
            "east_m": np.array([q.east_m for q in qs]),
            "p": np.array([q.p for q in qs]),
        }
    nom = scenario.nominal
    alt, wn, we = nom.wind.arrays(None)
    s = result.settings
    fig = plan_plot(
        points,
        doc["regions"],
        target_north_m=nom.target_north_m,
        target_east_m=nom.target_east_m,
        radius_m=s.radius_m,
        probability=s.probability,
        drops_per_point=s.drops_per_point,
        wind_altitude_m=alt,
        wind_north_mps=wn,
        wind_east_mps=we,
        release_altitude_m=nom.release_altitude_m,
        title=f"{scenario.name}: release at {nom.release_altitude_m:.0f} m, "
        f"p(miss <= {s.radius_m:g} m) >= {s.probability:g}",
    )
    from dropsim.io.results import atomic_write

    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110, bbox_inches="tight"))


def plan(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file.", show_default=False)],
    radius_m: Annotated[
        float, typer.Option("--radius-m", help="Required radius about the target, in metres.")
    ] = 50.0,
    probability: Annotated[
        float, typer.Option("--probability", help="Required probability of landing within it.")
    ] = 0.9,
    drops_per_point: Annotated[
        int, typer.Option("--drops-per-point", help="Drops flown at each release point (M).")
    ] = 50,
    heading: Annotated[
        str,
        typer.Option(
            "--heading",
            help="Release heading: into_wind (the forecast at the release altitude), "
            "towards_target, or scenario (its release heading).",
        ),
    ] = "into_wind",
    rays: Annotated[
        int, typer.Option("--rays", help="Rays searched from the kinematic centre.")
    ] = 12,
    resolution_m: Annotated[
        float, typer.Option("--resolution-m", help="Width of each ray's last bracket, in metres.")
    ] = 50.0,
    grid: Annotated[
        float | None,
        typer.Option(
            "--grid",
            help="Fly a dense square grid of this step, in metres, instead of the rays (a check; "
            "many more drops).",
        ),
    ] = None,
    unguided: Annotated[
        bool,
        typer.Option("--unguided/--no-unguided", help="Also plan the unguided footprint."),
    ] = True,
    seed: Annotated[
        int | None,
        typer.Option("--seed", help="Root seed of every point (default: campaign.seed)."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Output directory (default: results/<scenario name>_plan/)."),
    ] = None,
    jobs: Annotated[
        int, typer.Option("--jobs", "-j", help="Worker processes; -1 uses every core.")
    ] = -1,
    backend: BackendOption = "loky",
    scheduler: SchedulerOption = None,
    resume: Annotated[
        bool, typer.Option("--resume", help="Continue the plan in the output directory.")
    ] = False,
    quiet: Annotated[
        bool, typer.Option("--quiet", "-q", help="No progress lines; the summary only.")
    ] = False,
    strict: Annotated[bool, typer.Option("--strict", help=STRICT_HELP)] = False,
    plugin: PluginOption = None,
) -> None:
    """Plan the release: the region from which the drop lands within --radius-m of the target
    with --probability (the LAR), its best point (the CARP) and the unguided footprint.

    Writes OUT/plan.parquet (one row per release point), OUT/plan.json (the regions) and
    OUT/lar.png; each point is a campaign in OUT/points/, so --resume continues a stopped plan.
    """
    check_parallel(jobs, backend, scheduler)

    from dropsim.campaign.plan import PlanError, PlanSettings, plan_release
    from dropsim.campaign.runner import CampaignError, CampaignInterrupted, CampaignOutputError
    from dropsim.io.results import OutputError, ResultsError
    from dropsim.io.scenario_yaml import ScenarioError, load_scenario

    try:
        settings = PlanSettings(
            radius_m=radius_m,
            probability=probability,
            drops_per_point=drops_per_point,
            heading=heading,
            rays=rays,
            resolution_m=resolution_m,
            grid_step_m=grid,
            unguided=unguided,
        )
    except PlanError as exc:
        option, _, rest = str(exc).partition(":")
        fail(f"--{option.replace('_', '-')}:{rest}".replace("--grid-step-m", "--grid"))
    if seed is not None and not 0 <= seed <= 2**63 - 1:
        fail(f"--seed: expected 0 <= seed <= 2**63 - 1, got {seed}")
    try:
        sc = load_scenario(scenario, plugins=plugin or ())
    except ScenarioError as exc:
        fail(str(exc))
    report_warnings(scenario, sc, strict=strict)
    check_address_space("plan")
    settings = replace(settings, root_seed=sc.campaign.root_seed if seed is None else seed)
    out_dir = Path("results") / f"{sc.name}_plan" if out is None else out
    t0 = time.perf_counter()

    def progress(line: str) -> None:
        if not quiet:
            print(line, file=sys.stderr, flush=True)

    try:
        with stops_between_campaigns("plan", out_dir):
            result = plan_release(
                sc,
                settings,
                out_dir=out_dir,
                jobs=jobs,
                backend=backend,
                scheduler=scheduler,
                resume=resume,
                progress=progress,
            )
    except PlanError as exc:
        # a folder's problem names the folder; a scenario's, the scenario file
        text = str(exc)
        fail(text if text.startswith(str(out_dir)) else f"{scenario}: {text}")
    except (CampaignOutputError, OutputError) as exc:
        fail(str(exc), EXIT_OUTPUT_ERROR)
    except CampaignInterrupted as exc:
        print(f"dropsim: plan {exc}", file=sys.stderr)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except (CampaignError, ResultsError) as exc:
        fail(str(exc))
    try:
        write_plot(result, result.scenario or sc, out_dir / PLOT)
    except OSError as exc:
        fail(f"{out_dir / PLOT}: cannot write ({exc})", EXIT_OUTPUT_ERROR)
    wall = time.perf_counter() - t0
    s = settings
    print(
        f"plan: {sc.name}  R = {s.radius_m:g} m  P = {s.probability:g}  M = {s.drops_per_point} "
        f"drops a point  heading {s.heading}  root seed {s.root_seed}"
    )
    if result.anchor is not None:
        a = result.anchor
        print(
            f"wind ramp from {a.altitude_m:.1f} m at every point (the scenario starts it at each "
            f"drop's TIP): the median TIP of {a.tips} of {a.drops} drops at its own release, "
            f"{out_dir / 'anchor'}/"
        )
    for region in result.regions.values():
        for line in region_lines(region, s.probability):
            print(line)
    n_points = sum(len({q.key for q in r.points}) for r in result.regions.values())
    print(
        f"drops: {result.n_drops} at {n_points} release points (flown now {result.n_flown}, "
        f"found on disk {result.n_drops - result.n_flown}); wall time {wall:.1f} s"
    )
    print(f"table: {out_dir / 'plan.parquet'}  plot: {out_dir / PLOT}")
