"""``dropsim run``: fly a scenario's Monte Carlo campaign and write its impacts table."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, TextIO

import typer

from dropsim.cli._common import EXIT_INTERRUPTED, MAX_DROPS, fail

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
    """One self-overwriting line on a terminal: drops done, failures, rate, time left.

    Parameters
    ----------
    stream : text file
        Where to draw (stderr). Nothing is drawn unless it is a terminal.
    width : int
        Characters of the bar itself.
    """

    def __init__(self, stream: TextIO, width: int = 28) -> None:
        self.stream = stream
        self.width = width
        self.enabled = bool(getattr(stream, "isatty", lambda: False)())
        self._drawn = False

    def __call__(self, p: Progress) -> None:
        if not self.enabled:
            return
        frac = p.n_done / p.n_drops if p.n_drops else 1.0
        filled = round(frac * self.width)
        rate = f"{p.rate_per_s:.1f} drops/s" if math.isfinite(p.rate_per_s) else "- drops/s"
        line = (
            f"[{'#' * filled}{'-' * (self.width - filled)}] {p.n_done}/{p.n_drops} drops  "
            f"{p.n_failed} failed  {rate}  left {_clock(p.remaining_s)}"
        )
        self.stream.write("\r" + line + "\x1b[K")
        self.stream.flush()
        self._drawn = True

    def close(self) -> None:
        """End the line so that what follows starts on its own."""
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
            self._drawn = False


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
        int, typer.Option("--jobs", "-j", help="Worker processes; -1 uses every core.")
    ] = -1,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Output directory (default: results/<scenario name>/)."),
    ] = None,
    backend: Annotated[
        str, typer.Option("--backend", help="Parallel backend: loky (local) or dask.")
    ] = "loky",
    scheduler: Annotated[
        str | None,
        typer.Option(
            "--scheduler",
            help="Dask scheduler address (tcp://host:8786); without it, a local cluster.",
        ),
    ] = None,
    resume: Annotated[
        bool,
        typer.Option("--resume", help="Continue an interrupted campaign in the output directory."),
    ] = False,
) -> None:
    """Fly the scenario's Monte Carlo campaign and write OUT/impacts.parquet.

    Results do not depend on --jobs or --backend, and a campaign stopped by Ctrl-C (or a
    crash) continues with --resume, running exactly the drops that are missing.
    """
    if drops is not None and not 1 <= drops <= MAX_DROPS:
        fail(f"--drops: expected an integer 1 to {MAX_DROPS} (10^8), got {drops}")
    if jobs == 0:
        fail("--jobs: expected a non-zero integer (-1: every core)")
    if backend not in ("loky", "dask"):
        fail(f"--backend: expected 'loky' or 'dask', got {backend!r}")
    if scheduler is not None and backend != "dask":
        fail("--scheduler: only used with --backend dask")

    from dropsim.campaign.runner import CampaignError, CampaignInterrupted, run_campaign
    from dropsim.io.results import ResultsError
    from dropsim.io.scenario_yaml import ScenarioError, load_scenario

    try:
        sc = load_scenario(scenario)
    except ScenarioError as exc:
        fail(str(exc))
    n_drops = sc.campaign.n_drops if drops is None else drops
    root_seed = sc.campaign.root_seed if seed is None else seed
    out_dir = Path("results") / sc.name if out is None else out
    bar = ProgressBar(sys.stderr)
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
            )
        finally:
            bar.close()  # before any message, so it starts on a line of its own
    except CampaignInterrupted as exc:
        print(f"dropsim: {exc}", file=sys.stderr)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except (CampaignError, ResultsError) as exc:
        fail(str(exc))
    for line in summary_lines(summary, sc.name):
        print(line)
