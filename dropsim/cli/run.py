"""``dropsim run``: fly a scenario's Monte Carlo campaign and write its impacts table."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dropsim.cli._common import (
    EXIT_OUTPUT_ERROR,
    MAX_DROPS,
    BackendOption,
    EngineOption,
    PluginOption,
    SchedulerOption,
    check_address_space,
    fail,
    report_warnings,
    warn,
)
from dropsim.cli._options import (
    CampaignOptions,
    Display,
    ScenarioArgument,
    StrictOption,
    exit_codes,
    out_dir_of,
    out_option,
    root_seed_of,
)

if TYPE_CHECKING:
    from dropsim.scenario import Scenario


_DropsOption = Annotated[
    int | None,
    typer.Option("--drops", help="Number of drops (default: the scenario's campaign.drops)."),
]

_SeedOption = Annotated[
    int | None,
    typer.Option("--seed", help="Root seed (default: the scenario's campaign.seed)."),
]

_JobsOption = Annotated[
    int,
    typer.Option(
        "--jobs",
        "-j",
        help="Worker processes; -1 uses every core (one process below 150 drops).",
    ),
]

_OutOption = Annotated[Path | None, out_option("<scenario name>")]

_ResumeOption = Annotated[
    bool,
    typer.Option(
        "--resume",
        help="Continue the campaign in the output directory: an interrupted one, or a "
        "finished one extended to more --drops.",
    ),
]

_ForceOption = Annotated[
    bool,
    typer.Option(
        "--force", help="Delete the campaign already in the output directory and start anew."
    ),
]

_QuietOption = Annotated[
    bool,
    typer.Option("--quiet", "-q", help="No progress bar, notices or summary; errors only."),
]

_ReleaseAtOption = Annotated[
    str | None,
    typer.Option(
        "--release-at",
        help="carp: release at the guided CARP of the plan in --plan (its point and "
        "heading; the release dispersion kept).",
    ),
]

_PlanDirOption = Annotated[
    Path | None,
    typer.Option("--plan", help="The folder of a finished dropsim plan (with --release-at)."),
]


def run(
    scenario: ScenarioArgument,
    drops: _DropsOption = None,
    seed: _SeedOption = None,
    jobs: _JobsOption = -1,
    out: _OutOption = None,
    backend: BackendOption = "loky",
    scheduler: SchedulerOption = None,
    engine: EngineOption = "auto",
    resume: _ResumeOption = False,
    force: _ForceOption = False,
    quiet: _QuietOption = False,
    strict: StrictOption = False,
    plugin: PluginOption = None,
    release_at: _ReleaseAtOption = None,
    plan_dir: _PlanDirOption = None,
) -> None:
    """Fly the scenario's Monte Carlo campaign and write OUT/impacts.parquet.

    Results do not depend on --jobs or --backend, and a campaign stopped by Ctrl-C (or a
    crash) continues with --resume, running exactly the drops that are missing.
    """
    options = CampaignOptions(
        jobs=jobs, backend=backend, scheduler=scheduler, resume=resume, quiet=quiet, engine=engine
    )
    _check_flags(drops, force, resume, release_at, plan_dir)
    from dropsim.campaign.runner import run_campaign
    from dropsim.io.scenario_reader import load_scenario

    show = Display(quiet)
    with exit_codes():
        sc = load_scenario(scenario, plugins=plugin or ())
    report_warnings(scenario, sc, strict=strict)
    check_address_space("run")
    show.notes(sc.name, sc.notes)
    out_dir = out_dir_of(out, sc.name)
    if plan_dir is not None:
        sc, out_dir = _at_the_carp(sc, plan_dir, out, show)
    if force:
        _clear(out_dir)
    with exit_codes(), show.bar() as bar:
        summary = run_campaign(
            sc,
            n_drops=sc.campaign.n_drops if drops is None else drops,
            root_seed=root_seed_of(seed, sc.campaign.root_seed),
            out_dir=out_dir,
            progress=bar,
            on_warning=warn,
            **options.keywords(),
        )
    show.lines(summary.lines(sc.name))
    if plan_dir is not None:
        from dropsim.campaign.plan import carp_check_line

        show.line(carp_check_line(plan_dir, summary.impacts_path))
    if sc.bundles is not None:
        from dropsim.campaign.stick_stats import stick_lines_of_run

        show.lines(stick_lines_of_run(sc, summary.impacts_path, plan_dir))


def _check_flags(
    drops: int | None, force: bool, resume: bool, release_at: str | None, plan_dir: Path | None
) -> None:
    """One-line errors (exit 2) for --drops, --force with --resume and --release-at with
    --plan."""
    if drops is not None and not 1 <= drops <= MAX_DROPS:
        fail(f"--drops: expected an integer 1 to {MAX_DROPS} (10^8), got {drops}")
    if force and resume:
        fail("--force and --resume: choose one (--force deletes what --resume would continue)")
    if release_at is not None and release_at != "carp":
        fail(f"--release-at: expected carp, got {release_at!r}")
    if (release_at is None) != (plan_dir is None):
        fail("--release-at carp and --plan DIR: give both (the CARP of that plan) or neither")


def _at_the_carp(
    sc: Scenario, plan_dir: Path, out: Path | None, show: Display
) -> tuple[Scenario, Path]:
    """The scenario released at the guided CARP of the plan in ``plan_dir``, and its folder."""
    from dropsim.campaign.plan import carp_scenario

    with exit_codes(prefix="--plan: "):
        sc, carp_line = carp_scenario(sc, plan_dir)
    show.line(carp_line)
    return sc, out_dir_of(out, f"{sc.name}_carp")


def _clear(out_dir: Path) -> None:
    """``--force``: delete the campaign in ``out_dir`` (under its lock: not under a running
    campaign's feet)."""
    from dropsim.io.atomic import ResultsError, lock_folder
    from dropsim.io.parts import clear_campaign

    try:
        with lock_folder(out_dir):
            clear_campaign(out_dir)
    except ResultsError as exc:
        fail(str(exc), EXIT_OUTPUT_ERROR)
