"""What the commands that fly campaigns share: their options, one handler from the library's
errors to the exit codes, and one display of notes, progress and summaries.

A command collects its campaign keywords in a :class:`CampaignOptions` (checked once, passed
on with :meth:`CampaignOptions.keywords`), runs the library under :func:`exit_codes`, and
prints through a :class:`Display` the lines the library wrote.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, NoReturn, TextIO

import typer

from dropsim.cli._common import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_OUTPUT_ERROR,
    STRICT_HELP,
    check_parallel,
    fail,
)

if TYPE_CHECKING:
    from dropsim.campaign.runner import Progress

# -- the options --------------------------------------------------------------------------------

#: The scenario argument of every command that reads one.
ScenarioArgument = Annotated[Path, typer.Argument(help="Scenario YAML file.", show_default=False)]
#: ``--jobs`` of plan, sweep and tune.
JobsOption = Annotated[
    int, typer.Option("--jobs", "-j", help="Worker processes; -1 uses every core.")
]
#: ``--strict`` of the commands that read a scenario.
StrictOption = Annotated[bool, typer.Option("--strict", help=STRICT_HELP)]


def out_option(folder: str) -> Any:
    """``--out`` of a command whose output goes to ``results/<folder>/`` by default."""
    return typer.Option("--out", help=f"Output directory (default: results/{folder}/).")


def seed_option(of: str) -> Any:
    """``--seed``: the root seed of ``of`` (the campaigns of a command)."""
    return typer.Option("--seed", help=f"Root seed of {of} (default: campaign.seed).")


def resume_option(what: str) -> Any:
    """``--resume``: continue the ``what`` (a sweep, a plan, ...) in the output directory."""
    return typer.Option("--resume", help=f"Continue the {what} in the output directory.")


@dataclass(frozen=True, kw_only=True)
class CampaignOptions:
    """The keywords every command that flies campaigns passes to the library.

    Attributes
    ----------
    jobs : int
        Worker processes (joblib's convention, -1: every core).
    backend : {"loky", "dask"}
    scheduler : str or None
        A dask scheduler's address.
    resume : bool
        Continue what the output folder holds.
    quiet : bool
        No notices, progress or summary.
    engine : {"auto", "python", "compiled"}
        The drop loop (:data:`dropsim.sim.ENGINES`); not part of any result.
    """

    jobs: int
    backend: str = "loky"
    scheduler: str | None = None
    resume: bool = False
    quiet: bool = False
    engine: str = "auto"

    def __post_init__(self) -> None:
        check_parallel(self.jobs, self.backend, self.scheduler, self.engine)

    def keywords(self) -> dict[str, Any]:
        """``jobs``, ``backend``, ``scheduler``, ``resume`` and ``engine`` as the library
        takes them."""
        return {
            "jobs": self.jobs,
            "backend": self.backend,
            "scheduler": self.scheduler,
            "resume": self.resume,
            "engine": self.engine,
        }


def out_dir_of(out: Path | None, default_name: str) -> Path:
    """``--out``, or ``results/<default_name>``."""
    return Path("results") / default_name if out is None else out


def root_seed_of(seed: int | None, scenario_seed: int) -> int:
    """``--seed``, or the scenario's ``campaign.seed``."""
    return scenario_seed if seed is None else seed


# -- errors -> exit codes -----------------------------------------------------------------------


def _bad_input_types() -> tuple[type[BaseException], ...]:
    """The library's errors about its input (imported only when something went wrong)."""
    from dropsim.campaign.parallel import CampaignError
    from dropsim.campaign.tune import TuneError
    from dropsim.io.atomic import ResultsError
    from dropsim.io.fields import ScenarioError
    from dropsim.io.sweep_yaml import SweepError

    return (ScenarioError, SweepError, TuneError, CampaignError, ResultsError)


def _exit_for(exc: Exception, *, interrupted: str, prefix: str) -> NoReturn:
    """Exit with the code and the one line of a library error (re-raise anything else)."""
    from dropsim.campaign.runner import CampaignInterrupted, CampaignOutputError
    from dropsim.io.atomic import OutputError

    if isinstance(exc, CampaignOutputError | OutputError):
        fail(f"{prefix}{exc}", EXIT_OUTPUT_ERROR)
    if isinstance(exc, CampaignInterrupted):
        print(f"dropsim: {interrupted.format(exc=exc)}", file=sys.stderr)
        raise typer.Exit(EXIT_INTERRUPTED) from None
    if isinstance(exc, _bad_input_types()):
        fail(f"{prefix}{exc}", EXIT_BAD_INPUT)
    raise exc


@contextmanager
def exit_codes(*, interrupted: str = "{exc}", prefix: str = "") -> Iterator[None]:
    """The one handler from the library's errors to the exit codes
    (docs/reference/exit-codes.md): an output that cannot be written exits 3, a stopped
    campaign 130 (its line is ``dropsim: `` and ``interrupted`` formatted with ``exc``), bad
    input 2 (``dropsim: error: <prefix><message>``); anything else is a bug and goes on up.
    """
    try:
        yield
    except typer.Exit:
        raise
    except Exception as exc:
        _exit_for(exc, interrupted=interrupted, prefix=prefix)


# -- the display --------------------------------------------------------------------------------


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
        from rich.progress import BarColumn, MofNCompleteColumn, TextColumn
        from rich.progress import Progress as RichProgress

        self._progress = RichProgress(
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


@dataclass(frozen=True)
class Display:
    """What a command prints: notes and summaries on stdout, progress on stdout or stderr,
    nothing but errors when ``quiet``."""

    quiet: bool = False

    def lines(self, lines: Iterable[str]) -> None:
        """Print each line on stdout (unless quiet)."""
        if not self.quiet:
            for line in lines:
                print(line)

    def line(self, line: str) -> None:
        """Print one line on stdout (unless quiet)."""
        self.lines((line,))

    def progress(self, line: str) -> None:
        """One line of progress on stdout, flushed (unless quiet)."""
        if not self.quiet:
            print(line, flush=True)

    def progress_stderr(self, line: str) -> None:
        """One line of progress on stderr, flushed (unless quiet)."""
        if not self.quiet:
            print(line, file=sys.stderr, flush=True)

    def notes(self, name: str, notes: Iterable[str]) -> None:
        """The scenario's notes, ``<name>: <note>`` (unless quiet)."""
        self.lines(f"{name}: {note}" for note in notes)

    @contextmanager
    def bar(self) -> Iterator[Callable[[Progress], None]]:
        """A progress bar on stderr when it is a terminal (and not quiet), announcing a build
        of the compiled plant first; closed on leaving, so that what follows starts on a
        line of its own."""
        bar = ProgressBar(sys.stderr)
        if self.quiet:
            bar.enabled = False
        elif bar.enabled:
            compile_notice(sys.stderr)
        try:
            yield bar
        finally:
            bar.close()


def compile_notice(stream: TextIO) -> None:
    """Say so when the compiled plant is not cached yet (the first run after installing or
    upgrading dropsim builds it, in every worker, before the first drop finishes)."""
    from dropsim.drop_kernel import kernel_cached
    from dropsim.truth.dynamics import compiled_kernels_cached

    if not (compiled_kernels_cached() and kernel_cached()):
        print(
            "dropsim: building the compiled drop (first run after install or upgrade; "
            "about 20-60 s, cached afterwards)",
            file=stream,
            flush=True,
        )
