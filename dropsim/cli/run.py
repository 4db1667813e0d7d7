"""``dropsim run``: fly a scenario's Monte Carlo campaign and write its impacts table."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, TextIO

import typer

from dropsim.cli._common import (
    EXIT_INTERRUPTED,
    EXIT_OUTPUT_ERROR,
    MAX_DROPS,
    STRICT_HELP,
    BackendOption,
    PluginOption,
    SchedulerOption,
    check_address_space,
    check_parallel,
    fail,
    report_warnings,
    warn,
)

if TYPE_CHECKING:
    from dropsim.campaign.runner import CampaignSummary, Progress


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "--:--"
    s = round(seconds)
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m:02d}:{s:02d}"


class ProgressBar:
    """A rich progress bar on a terminal: drops done, failures, rate, time left.

    Parameters
    ----------
    stream : text file
        Where to draw (stderr). Nothing is drawn unless it is a terminal.
    force_terminal : bool or None
        Passed to :class:`rich.console.Console` (tests draw into a string).
    """

    def __init__(self, stream: TextIO, *, force_terminal: bool | None = None) -> None:
        from rich.console import Console

        self.console = Console(file=stream, force_terminal=force_terminal, highlight=False)
        self.enabled = self.console.is_terminal
        self._progress: Any = None
        self._task: Any = None

    def _start(self, total: int) -> None:
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn

        self._progress = Progress(
            BarColumn(bar_width=28),
            MofNCompleteColumn(),
            TextColumn("drops  {task.fields[failed]} failed  {task.fields[rate]}"),
            TextColumn("left {task.fields[left]}"),
            console=self.console,
            transient=False,
            auto_refresh=False,
        )
        self._progress.start()
        self._task = self._progress.add_task("drops", total=total, failed=0, rate="", left="")

    def __call__(self, p: Progress) -> None:
        if not self.enabled:
            return
        if self._progress is None:
            self._start(p.n_drops)
        rate = f"{p.rate_per_s:.1f} drops/s" if math.isfinite(p.rate_per_s) else "- drops/s"
        self._progress.update(
            self._task,
            completed=p.n_done,
            total=p.n_drops,
            failed=p.n_failed,
            rate=rate,
            left=_clock(p.remaining_s),
            refresh=True,
        )

    def close(self) -> None:
        """Stop drawing (the bar stays as the last line) so that what follows starts on its
        own line."""
        if self._progress is not None:
            self._progress.stop()
            self._progress = None


def compile_notice(stream: TextIO) -> None:
    """Say so when the compiled plant is not cached yet (the first run after installing or
    upgrading dropsim builds it, in every worker, before the first drop finishes)."""
    from dropsim.truth.dynamics import compiled_kernels_cached

    if not compiled_kernels_cached():
        print(
            "dropsim: building the compiled plant (first run after install or upgrade; "
            "about 20-60 s, cached afterwards)",
            file=stream,
            flush=True,
        )


def summary_lines(summary: CampaignSummary, scenario_name: str) -> list[str]:
    """The end-of-run summary: drops, failures, CEP with its interval, wall time, rate."""
    s = summary.stats
    on_disk = summary.n_drops - summary.n_run
    failed = ", ".join(f"{k} {n}" for k, n in s.failures) or "none"
    pct = f"{100 * s.ci_level:g} %"
    return [
        f"scenario: {scenario_name}  root seed: {summary.root_seed}  backend: {summary.backend}",
        f"drops: {summary.n_drops} (flown now {summary.n_run}, found on disk {on_disk})  "
        f"failures: {summary.n_failed} ({failed})",
        f"CEP about target: {s.cep_m:.2f} m ({pct} CI {s.cep_ci_low_m:.2f}-"
        f"{s.cep_ci_high_m:.2f} m) from {s.n_landed} landed drops; failed drops excluded",
        f"wall time: {summary.wall_time_s:.1f} s  ({summary.drops_per_s:.1f} drops/s)",
        f"impacts: {summary.impacts_path}",
    ]


def run(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file.", show_default=False)],
    drops: Annotated[
        int | None,
        typer.Option("--drops", help="Number of drops (default: the scenario's campaign.drops)."),
    ] = None,
    seed: Annotated[
        int | None,
        typer.Option("--seed", help="Root seed (default: the scenario's campaign.seed)."),
    ] = None,
    jobs: Annotated[
        int,
        typer.Option(
            "--jobs",
            "-j",
            help="Worker processes; -1 uses every core (one process below 150 drops).",
        ),
    ] = -1,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Output directory (default: results/<scenario name>/)."),
    ] = None,
    backend: BackendOption = "loky",
    scheduler: SchedulerOption = None,
    resume: Annotated[
        bool,
        typer.Option(
            "--resume",
            help="Continue the campaign in the output directory: an interrupted one, or a "
            "finished one extended to more --drops.",
        ),
    ] = False,
    force: Annotated[
        bool,
        typer.Option(
            "--force", help="Delete the campaign already in the output directory and start anew."
        ),
    ] = False,
    quiet: Annotated[
        bool,
        typer.Option("--quiet", "-q", help="No progress bar, notices or summary; errors only."),
    ] = False,
    strict: Annotated[bool, typer.Option("--strict", help=STRICT_HELP)] = False,
    plugin: PluginOption = None,
    release_at: Annotated[
        str | None,
        typer.Option(
            "--release-at",
            help="carp: release at the guided CARP of the plan in --plan (its point and "
            "heading; the release dispersion kept).",
        ),
    ] = None,
    plan_dir: Annotated[
        Path | None,
        typer.Option("--plan", help="The folder of a finished dropsim plan (with --release-at)."),
    ] = None,
) -> None:
    """Fly the scenario's Monte Carlo campaign and write OUT/impacts.parquet.

    Results do not depend on --jobs or --backend, and a campaign stopped by Ctrl-C (or a
    crash) continues with --resume, running exactly the drops that are missing.
    """
    if drops is not None and not 1 <= drops <= MAX_DROPS:
        fail(f"--drops: expected an integer 1 to {MAX_DROPS} (10^8), got {drops}")
    check_parallel(jobs, backend, scheduler)
    if force and resume:
        fail("--force and --resume: choose one (--force deletes what --resume would continue)")
    if release_at is not None and release_at != "carp":
        fail(f"--release-at: expected carp, got {release_at!r}")
    if (release_at is None) != (plan_dir is None):
        fail("--release-at carp and --plan DIR: give both (the CARP of that plan) or neither")

    from dropsim.campaign.runner import (
        CampaignError,
        CampaignInterrupted,
        CampaignOutputError,
        run_campaign,
    )
    from dropsim.io.results import OutputError, ResultsError, clear_campaign, lock_folder
    from dropsim.io.scenario_yaml import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario, plugins=plugin or ())
    except ScenarioError as exc:
        fail(str(exc))
    report_warnings(scenario, sc, strict=strict)
    check_address_space("run")
    if not quiet:
        for note in sc.notes:
            print(f"{sc.name}: {note}")
    n_drops = sc.campaign.n_drops if drops is None else drops
    root_seed = sc.campaign.root_seed if seed is None else seed
    out_dir = Path("results") / sc.name if out is None else out
    if plan_dir is not None:
        from dropsim.campaign.plan import PlanError, carp_scenario

        try:
            sc, carp_line = carp_scenario(sc, plan_dir)
        except PlanError as exc:
            fail(f"--plan: {exc}")
        out_dir = Path("results") / f"{sc.name}_carp" if out is None else out
        if not quiet:
            print(carp_line)
    if force:
        try:
            with lock_folder(out_dir):  # not under a running campaign's feet
                clear_campaign(out_dir)
        except ResultsError as exc:
            fail(str(exc), EXIT_OUTPUT_ERROR)
    bar = ProgressBar(sys.stderr)
    if quiet:
        bar.enabled = False
    elif bar.enabled:
        compile_notice(sys.stderr)
    try:
        try:
            summary = run_campaign(
                sc,
                n_drops=n_drops,
                root_seed=root_seed,
                jobs=jobs,
                out_dir=out_dir,
                backend=backend,
                scheduler=scheduler,
                resume=resume,
                progress=bar,
                on_warning=warn,
            )
        finally:
            bar.close()  # before any message, so it starts on a line of its own
    except (CampaignOutputError, OutputError) as exc:
        fail(str(exc), EXIT_OUTPUT_ERROR)
    except CampaignInterrupted as exc:
        print(f"dropsim: {exc}", file=sys.stderr)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except (CampaignError, ResultsError) as exc:
        fail(str(exc))
    if not quiet:
        for line in summary_lines(summary, sc.name):
            print(line)
        if plan_dir is not None:
            from dropsim.campaign.plan import carp_check_line

            print(carp_check_line(plan_dir, summary.impacts_path))
        if sc.bundles is not None:
            from dropsim.campaign.stick_stats import stick_lines_of_run

            for line in stick_lines_of_run(sc, summary.impacts_path, plan_dir):
                print(line)
