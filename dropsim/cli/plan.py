"""``dropsim plan``: the launch acceptability region (LAR) and the computed air release point."""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from dropsim.cli._common import (
    EXIT_NO_ANSWER,
    EXIT_OUTPUT_ERROR,
    MAX_ROOT_SEED,
    BackendOption,
    EngineOption,
    PluginOption,
    SchedulerOption,
    check_address_space,
    fail,
    report_warnings,
    stops_between_campaigns,
)
from dropsim.cli._options import (
    CampaignOptions,
    Display,
    JobsOption,
    ScenarioArgument,
    StrictOption,
    exit_codes,
    out_dir_of,
    out_option,
    resume_option,
    root_seed_of,
    seed_option,
)

if TYPE_CHECKING:
    from dropsim.campaign.plan import (
        PlanResult,
        PlanSettings,
        PointResult,
        Region,
        WindUpdate,
    )
    from dropsim.campaign.release_window import ReleaseWindow
    from dropsim.scenario import Scenario

#: The plot a plan writes in its folder.
PLOT = "lar.png"


def _deg(rad: float) -> float:
    return math.degrees(rad) % 360.0


def _along(x_m: float) -> str:
    return f"{abs(x_m):.0f} m {'upwind' if x_m < 0 else 'downwind'}"


def _across(y_m: float) -> str:
    return f"{abs(y_m):.0f} m {'left' if y_m < 0 else 'right'}"


def _point(q: PointResult) -> str:
    lo, hi = q.ci
    return (
        f"N {q.north_m:.0f} m E {q.east_m:.0f} m, p = {q.p:.2f} (95 % CI {lo:.2f}-{hi:.2f}, "
        f"{q.drops} drops), median miss {q.median_miss_m:.1f} m"
    )


def explored_text(region: Region) -> str:
    """How much of the bound a region's answer rests on."""
    est = region.estimate
    text = (
        f"{100.0 * region.explored_fraction:.0f} % of the reachable region explored (a "
        f"{est.radius_m:.0f} m disc)"
    )
    if region.carried_fraction > 0.0:
        text += f", {100.0 * region.carried_fraction:.0f} % carried from the old plan"
    return text


def region_lines(region: Region, probability: float, max_drops: int) -> list[str]:
    """What the command prints about one region."""
    mode = region.mode
    where = explored_text(region)
    if region.empty:
        best = f"best point {_point(region.best)}"
        if region.stop_reason == "max_drops":
            head = f"{mode} LAR: not found within {max_drops} drops, {where}"
        elif region.shown_empty:
            head = (
                f"{mode} LAR: empty: every cell of the reachable region flown and no point's "
                f"95 % interval reaches p >= {probability:g}; {where}"
            )
        else:
            head = (
                f"{mode} LAR: none found: no point flown has p >= {probability:g}, but "
                f"{sum(q.ci[1] >= probability for q in region.points)} points' 95 % intervals "
                f"reach it (not shown empty: more drops a point would decide them); {where}"
            )
        return [f"{head}; {best}"]
    x = region.extent
    c = region.carp
    assert c is not None
    n = len(region.polygons)
    stop = (
        ""
        if region.stop_reason == "complete"
        else f"; the search stopped at {max_drops} drops: the region may be larger"
    )
    return [
        f"{mode} LAR: area {region.area_m2 / 1e6:.3f} km^2 in {n} region{'s' if n > 1 else ''}; "
        f"along the wind from {_along(x['upwind_m'])} to {_along(x['downwind_m'])} of the "
        f"target; across it from {_across(x['crosswind_left_m'])} to "
        f"{_across(x['crosswind_right_m'])}; {where}{stop}",
        f"{mode} CARP: N {c.north_m:.0f} m E {c.east_m:.0f} m, heading {_deg(c.heading_rad):.0f} "
        f"deg; p = {c.p:.2f} (95 % CI {c.ci[0]:.2f}-{c.ci[1]:.2f}, {c.drops} drops), median "
        f"miss {c.median_miss_m:.1f} m",
    ]


def spend_line(region: Region) -> str:
    """Where a region's drops went."""
    names = {-1: "the old CARP and boundary cells", 0: "coarse grid"}
    parts = []
    for level, drops in region.drops_by_level.items():
        n = sum(q.level == level for q in region.points)
        name = names.get(level, f"refinement {level}")
        parts.append(f"{name}: {drops} at {n}")
    return (
        f"{region.mode} drops: {region.n_drops} at {len(region.points)} points ("
        + ", ".join(parts)
        + f"); {region.boundary_drops} of them at points on the region's edge, "
        f"{region.n_undecided} points undecided (interval straddles P); lattice "
        f"{region.lattice.step_m:g} m, coarse grid "
        f"{region.lattice.coarse * region.lattice.step_m:g} m"
    )


def write_plot(
    result: PlanResult, scenario: Scenario, path: Path, window: ReleaseWindow | None = None
) -> None:
    """Draw the plan's map (see :func:`dropsim.plots.plan_plot`), with the run-in's track
    and release window when there is one (:func:`dropsim.brief.add_run_in`), and save it."""
    import numpy as np

    from dropsim.campaign.plan import plan_summary
    from dropsim.plots import plan_plot

    doc = plan_summary(result)
    s = result.settings
    points: dict[str, dict[str, Any]] = {}
    for mode, region in result.regions.items():
        qs = region.points
        points[mode] = {
            "north_m": np.array([q.north_m for q in qs]),
            "east_m": np.array([q.east_m for q in qs]),
            "p": np.array([q.p for q in qs]),
            "outcome": np.array([q.outcome(s.probability) for q in qs]),
        }
    nom = scenario.nominal
    alt, wn, we = nom.wind.arrays(None)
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
        + (
            f"p(miss <= {s.radius_m:g} m) >= {s.probability:g}"
            if s.criterion == "radius"
            else f"p(inside the DZ, clear of hazards) >= {s.probability:g}"
        ),
        success="" if s.criterion == "radius" else "inside the DZ, clear",
    )
    if window is not None:
        from dropsim.brief import add_run_in

        add_run_in(fig, window, float(doc["regions"]["guided"]["bound"]["radius_m"]))
    from dropsim.io.atomic import atomic_write

    atomic_write(path, lambda f: fig.savefig(f, format="png", dpi=110, bbox_inches="tight"))


_RadiusMOption = Annotated[
    float, typer.Option("--radius-m", help="Required radius about the target, in metres.")
]

_ProbabilityOption = Annotated[
    float, typer.Option("--probability", help="Required probability of landing within it.")
]

_CriterionOption = Annotated[
    str,
    typer.Option(
        "--criterion",
        help="What a drop must do: radius (land within --radius-m of the target) or dz "
        "(inside the scenario's dz.boundary and clear of every dz.hazards).",
    ),
]

_DropsPerPointOption = Annotated[
    int,
    typer.Option(
        "--drops-per-point",
        help="Most drops flown at a release point (M); a point stops after 10, 20, 40, ... "
        "once its 95 % interval is wholly above or below --probability.",
    ),
]

_HeadingOption = Annotated[
    str,
    typer.Option(
        "--heading",
        help="Release heading: into_wind (the forecast at the release altitude), "
        "towards_target, or scenario (its release heading).",
    ),
]

_RaysOption = Annotated[
    int | None, typer.Option("--rays", hidden=True, help="Removed (plan version 2).")
]

_ResolutionMOption = Annotated[
    float,
    typer.Option(
        "--resolution-m", help="Size of the search's finest cells (its lattice), in metres."
    ),
]

_GridOption = Annotated[
    float | None,
    typer.Option(
        "--grid",
        help="Fly every node of a square grid of this step, in metres, over the reachable "
        "region at --drops-per-point each, instead of the search (a check; many more drops).",
    ),
]

_MaxDropsOption = Annotated[
    int,
    typer.Option(
        "--max-drops",
        help="Drops a mode flies at most; the search then stops, says how much of the "
        "reachable region it explored, and exits 4.",
    ),
]

_UnguidedOption = Annotated[
    bool,
    typer.Option("--unguided/--no-unguided", help="Also plan the unguided footprint."),
]

_UpdateWindOption = Annotated[
    Path | None,
    typer.Option(
        "--update-wind",
        help="Re-plan --from a finished plan under a new wind: a sounding CSV, or a YAML "
        "file with a wind section.",
    ),
]

_FromDirOption = Annotated[
    Path | None,
    typer.Option("--from", help="The finished plan --update-wind re-plans."),
]

_SeedOption = Annotated[int | None, seed_option("every point")]

_OutOption = Annotated[Path | None, out_option("<scenario name>_plan")]

_ResumeOption = Annotated[bool, resume_option("plan")]

_QuietOption = Annotated[
    bool, typer.Option("--quiet", "-q", help="No progress lines; the summary only.")
]


def plan(
    scenario: ScenarioArgument,
    radius_m: _RadiusMOption = 50.0,
    probability: _ProbabilityOption = 0.9,
    criterion: _CriterionOption = "radius",
    drops_per_point: _DropsPerPointOption = 50,
    heading: _HeadingOption = "into_wind",
    rays: _RaysOption = None,
    resolution_m: _ResolutionMOption = 50.0,
    grid: _GridOption = None,
    max_drops: _MaxDropsOption = 20_000,
    unguided: _UnguidedOption = True,
    update_wind: _UpdateWindOption = None,
    from_dir: _FromDirOption = None,
    seed: _SeedOption = None,
    out: _OutOption = None,
    jobs: JobsOption = -1,
    backend: BackendOption = "loky",
    scheduler: SchedulerOption = None,
    engine: EngineOption = "auto",
    resume: _ResumeOption = False,
    quiet: _QuietOption = False,
    strict: StrictOption = False,
    plugin: PluginOption = None,
) -> None:
    """Plan the release: the region from which the drop lands within --radius-m of the target
    with --probability (the LAR), its best point (the CARP) and the unguided footprint.

    Searches every release point from which the target is reachable (a disc about the drift
    of the forecast): a coarse grid, then finer cells where p crosses --probability. Writes
    OUT/plan.parquet (one row per release point), OUT/plan.json (the regions) and OUT/lar.png;
    each point is a campaign in OUT/points/, so --resume continues a stopped plan. Exits 4 when
    a mode's search stopped at --max-drops.
    """
    options = CampaignOptions(
        jobs=jobs, backend=backend, scheduler=scheduler, resume=resume, quiet=quiet, engine=engine
    )
    _check_arguments(rays, update_wind, from_dir)
    settings = _settings(
        radius_m, probability, drops_per_point, heading, resolution_m, grid, max_drops, unguided,
        seed, criterion,
    )  # fmt: skip
    from dropsim.campaign.release_window import window_report
    from dropsim.io.scenario_reader import load_scenario

    with exit_codes():
        sc = load_scenario(scenario, plugins=plugin or ())
    report_warnings(scenario, sc, strict=strict)
    sc, update = _wind_update(sc, scenario, update_wind, from_dir, plugin)
    check_address_space("plan")
    settings = replace(settings, root_seed=root_seed_of(seed, sc.campaign.root_seed))
    out_dir = out_dir_of(out, f"{sc.name}_plan")
    t0 = time.perf_counter()
    result = _fly(sc, settings, scenario, out_dir, from_dir, update, options)
    window, window_lines = window_report(sc, out_dir)  # the run-in's window, if it has one
    _write_plot(result, result.scenario or sc, out_dir / PLOT, window)
    for line in plan_lines(result, settings, sc.name, out_dir, from_dir, t0, window_lines):
        print(line)
    if result.stopped:
        raise typer.Exit(EXIT_NO_ANSWER)


def _check_arguments(rays: int | None, update_wind: Path | None, from_dir: Path | None) -> None:
    """One-line errors (exit 2) for the removed --rays and for --update-wind without --from."""
    if rays is not None:
        fail(
            "--rays: removed: the plan now searches the whole reachable region on a lattice "
            "(docs/guide/plan.md); --resolution-m sets its finest cells"
        )
    if (update_wind is None) != (from_dir is None):
        fail("--update-wind and --from: give both (the new wind and the plan it re-plans)")


def _settings(
    radius_m: float,
    probability: float,
    drops_per_point: int,
    heading: str,
    resolution_m: float,
    grid: float | None,
    max_drops: int,
    unguided: bool,
    seed: int | None,
    criterion: str = "radius",
) -> PlanSettings:
    """The plan's settings; an error names the option (``--grid`` for ``grid_step_m``).
    Then the one-line error (exit 2) for --seed."""
    from dropsim.campaign.plan import PlanError, PlanSettings

    try:
        settings = PlanSettings(
            radius_m=radius_m,
            probability=probability,
            drops_per_point=drops_per_point,
            heading=heading,
            resolution_m=resolution_m,
            grid_step_m=grid,
            max_drops=max_drops,
            unguided=unguided,
            criterion=criterion,
        )
    except PlanError as exc:
        option, _, rest = str(exc).partition(":")
        fail(f"--{option.replace('_', '-')}:{rest}".replace("--grid-step-m", "--grid"))
    if seed is not None and not 0 <= seed <= MAX_ROOT_SEED:
        fail(f"--seed: expected 0 <= seed <= 2**63 - 1, got {seed}")
    return settings


def _wind_update(
    sc: Scenario,
    scenario: Path,
    update_wind: Path | None,
    from_dir: Path | None,
    plugin: list[str] | None,
) -> tuple[Scenario, WindUpdate | None]:
    """The scenario under ``--update-wind`` and the re-plan of ``--from`` (or no update)."""
    if update_wind is None or from_dir is None:
        return sc, None
    from dropsim.campaign.plan import WindUpdate, read_plan_of
    from dropsim.io.scenario_identity import scenario_with_wind

    with exit_codes(prefix="--from: "):
        read_plan_of(sc, from_dir)
    with exit_codes(prefix="--update-wind: "):
        sc, notes = scenario_with_wind(scenario, update_wind, plugins=plugin or ())
    for note in notes:
        print(f"dropsim: warning: {note}", file=sys.stderr)
    return sc, WindUpdate(from_dir=from_dir, wind_file=update_wind)


def _fly(
    sc: Scenario,
    settings: PlanSettings,
    scenario: Path,
    out_dir: Path,
    from_dir: Path | None,
    update: WindUpdate | None,
    options: CampaignOptions,
) -> PlanResult:
    """Fly the plan (its progress on stderr); a plan's error names its folder or the
    scenario file."""
    from dropsim.campaign.plan import PlanError, plan_release

    show = Display(options.quiet)
    with exit_codes(interrupted="plan {exc}"), stops_between_campaigns("plan", out_dir):
        try:
            result = plan_release(
                sc,
                settings,
                out_dir=out_dir,
                progress=show.progress_stderr,
                update=update,
                **options.keywords(),
            )
        except PlanError as exc:
            # a folder's problem names the folder; a scenario's, the scenario file
            text = str(exc)
            folders = [str(out_dir)] + ([] if from_dir is None else [str(from_dir)])
            fail(text if any(text.startswith(f) for f in folders) else f"{scenario}: {text}")
    return result


def _write_plot(
    result: PlanResult, scenario: Scenario, path: Path, window: ReleaseWindow | None
) -> None:
    """:func:`write_plot`, exit 3 when it cannot be written."""
    try:
        write_plot(result, scenario, path, window)
    except OSError as exc:
        fail(f"{path}: cannot write ({exc})", EXIT_OUTPUT_ERROR)


def plan_lines(
    result: PlanResult,
    s: PlanSettings,
    name: str,
    out_dir: Path,
    from_dir: Path | None,
    t0: float,
    window_lines: Sequence[str] = (),
) -> list[str]:
    """What the command prints once the plan is flown (``t0``: its start, perf_counter;
    ``window_lines``: the run-in's window, after the regions)."""
    wall_s = time.perf_counter() - t0
    wanted = f"R = {s.radius_m:g} m" if s.criterion == "radius" else "inside the DZ, clear"
    lines = [
        f"plan: {name}  {wanted}  P = {s.probability:g}  M = {s.drops_per_point} "
        f"drops a point at most  heading {s.heading}  root seed {s.root_seed}"
    ]
    if result.anchor is not None:
        a = result.anchor
        lines.append(
            f"wind ramp from {a.altitude_m:.1f} m at every point (the scenario starts it at each "
            f"drop's TIP): the median TIP of {a.tips} of {a.drops} drops at its own release, "
            f"{out_dir / 'anchor'}/"
        )
    for region in result.regions.values():
        lines += region_lines(region, s.probability, s.max_drops)
    lines += window_lines
    lines += [spend_line(region) for region in result.regions.values()]
    if result.update is not None:
        lines += update_lines(result, from_dir)
    n_points = sum(len(r.points) for r in result.regions.values())
    return [
        *lines,
        f"drops: {result.n_drops} at {n_points} release points (flown now {result.n_flown}, "
        f"found on disk {result.n_drops - result.n_flown}); wall time {wall_s:.1f} s",
        f"table: {out_dir / 'plan.parquet'}  plot: {out_dir / PLOT}",
    ]


def update_lines(result: PlanResult, from_dir: Path | None) -> list[str]:
    """A re-plan's old and new CARP, their distance, and p at the old CARP under the new wind."""
    u = result.update
    assert u is not None
    new = result.regions["guided"].carp
    old = u.old_carp
    lines = []
    if old is None:
        lines.append(f"old CARP: none (the guided LAR of {from_dir} was empty)")
    else:
        lines.append(
            f"old CARP: N {old['north_m']:.0f} m E {old['east_m']:.0f} m (p = {old['p']:.2f} "
            f"under the old wind, {old['drops']} drops)"
        )
    lines.append(
        "new CARP: none (the guided LAR is empty under the new wind)"
        if new is None
        else f"new CARP: N {new.north_m:.0f} m E {new.east_m:.0f} m, {u.distance_m:.0f} m from "
        "the old one"
    )
    if u.old_carp_now is not None:
        lines.append(f"at the old CARP under the new wind: {_point(u.old_carp_now)}")
    return lines
