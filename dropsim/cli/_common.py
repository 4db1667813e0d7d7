"""Helpers shared by the commands: one-line errors, warnings and the exit codes.

The exit codes (docs/reference/exit-codes.md):

====  ==========================================================================
0     done (a drop that failed is a row of the results, not a failed command)
1     internal error: a bug in dropsim (the traceback, and a line asking for a report)
2     bad input: a malformed file or argument, including the parser's own errors
3     output error: a result cannot be written
130   interrupted (Ctrl-C), with what was finished saved
====  ==========================================================================
"""

from __future__ import annotations

import sys
import traceback
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING, Annotated, Any, NoReturn

import typer
from typer.core import TyperGroup

if TYPE_CHECKING:
    from dropsim.scenario import Scenario
    from dropsim.sim import DropResult

#: Exit code when the command did what was asked (failed drops are rows of the results).
EXIT_OK = 0
#: Exit code for an internal error: a bug in dropsim.
EXIT_INTERNAL = 1
#: Exit code for bad input (a malformed file, a bad argument).
EXIT_BAD_INPUT = 2
#: Exit code when an output cannot be written (full disk, file-size limit, read-only or
#: locked folder), with the finished drops saved.
EXIT_OUTPUT_ERROR = 3
#: Exit code when a search ended at its budget without an answer (``plan --max-drops``).
EXIT_NO_ANSWER = 4
#: Exit code after Ctrl-C (128 + SIGINT), SIGTERM or SIGHUP, with the finished drops saved.
EXIT_INTERRUPTED = 130


def _parser_error_types() -> tuple[type[Exception], ...]:
    """The exception classes of the command-line parser: typer's own (it carries a copy of
    click from 0.25 on) and click's, for the typer versions that use click itself."""
    found: list[type[Exception]] = []
    own = getattr(typer, "TyperException", None)
    if isinstance(own, type) and issubclass(own, Exception):
        found.append(own)
    try:
        import click
    except ImportError:  # pragma: no cover - typer without click
        pass
    else:
        found.append(click.ClickException)
    return tuple(found)


_PARSER_ERRORS = _parser_error_types()
#: Most drops of a campaign (dropsim.scenario.MAX_DROPS, repeated here so that the parser's
#: checks need not import the numerical core; tests/integration/test_input_limits.py checks
#: they agree).
MAX_DROPS = 10**8
#: Largest root seed (dropsim.scenario.MAX_ROOT_SEED, a signed 64-bit column of the results;
#: repeated for the same reason, checked by the same test).
MAX_ROOT_SEED = 2**63 - 1
#: Longest message printed [characters]; anything longer is cut (values are cut before).
_MAX_MESSAGE = 2000


def _one_line(message: object) -> str:
    text = " ".join(str(message).split())
    return text if len(text) <= _MAX_MESSAGE else text[: _MAX_MESSAGE - 3] + "..."


#: ``--plugin MODULE`` (repeatable): a module from which the scenario's ``guidance.law`` may
#: load a law outside dropsim (docs/model/guidance-laws.md#your-own-law).
#: ``--backend`` and ``--scheduler`` of the commands that fly campaigns (run, plan, sweep).
BackendOption = Annotated[
    str, typer.Option("--backend", help="Parallel backend: loky (local) or dask.")
]
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        help="Dask scheduler address (tcp://host:8786); without it, a local cluster.",
    ),
]


def check_parallel(jobs: int, backend: str = "loky", scheduler: str | None = None) -> None:
    """One-line errors (exit 2) for ``--jobs``, ``--backend`` and ``--scheduler``."""
    if jobs == 0:
        fail("--jobs: expected a non-zero integer (-1: every core)")
    if backend not in ("loky", "dask"):
        fail(f"--backend: expected 'loky' or 'dask', got {backend!r}")
    if scheduler is not None and backend != "dask":
        fail("--scheduler: only used with --backend dask")


PluginOption = Annotated[
    list[str] | None,
    typer.Option(
        "--plugin",
        help="Allow the scenario's guidance.law to load a law from this module (repeatable).",
        show_default=False,
    ),
]


def warn(message: str) -> None:
    """Print ``dropsim: warning: <message>`` on one line to stderr."""
    print(f"dropsim: warning: {_one_line(message)}", file=sys.stderr)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> NoReturn:
    """Print ``dropsim: error: <message>`` on one line to stderr and exit."""
    print(f"dropsim: error: {_one_line(message)}", file=sys.stderr)
    raise typer.Exit(code)


def _format_warning(
    message: Warning | str,
    category: type[Warning],
    filename: str,
    lineno: int,
    line: str | None = None,
) -> str:
    """Every warning as one line ``dropsim: warning: ...`` (a NumPy floating-point warning
    says what it is, without the source line and file of the library that raised it)."""
    text = _one_line(message)
    if issubclass(category, RuntimeWarning) and "encountered" in text:
        text = f"numerical: {text} (in {filename.rsplit('/', 1)[-1]}:{lineno})"
    return f"dropsim: warning: {text}\n"


class DropsimGroup(TyperGroup):
    """The command group with dropsim's exit codes for every outcome.

    Parser errors (a bad option value, a missing argument, an unknown option) are one line
    ``dropsim: error: ...`` with exit code 2 instead of a framed box; Ctrl-C is 130; an
    unexpected exception is a bug: its traceback, one line asking for a report, exit 1.
    """

    def main(  # type: ignore[override]
        self,
        args: Sequence[str] | None = None,
        prog_name: str | None = None,
        complete_var: str | None = None,
        standalone_mode: bool = True,
        **extra: Any,
    ) -> Any:
        if not standalone_mode:  # a caller that handles click's exceptions itself
            return super().main(args, prog_name, complete_var, standalone_mode, **extra)
        code = self._run(args, prog_name, complete_var, **extra)
        sys.exit(code)

    def _run(
        self,
        args: Sequence[str] | None,
        prog_name: str | None,
        complete_var: str | None,
        **extra: Any,
    ) -> int:
        previous_format = warnings.formatwarning
        warnings.formatwarning = _format_warning  # shown where Python shows warnings
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except _PARSER_ERRORS as exc:  # the parser's errors: bad input
            if type(exc).__name__ == "NoArgsIsHelpError":  # bare `dropsim`: the help
                print(_message_of(exc), file=sys.stderr)
            else:
                print(f"dropsim: error: {_one_line(_usage_message(exc))}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except (typer.Abort, KeyboardInterrupt):
            print("dropsim: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except BrokenPipeError:  # the reader of our output went away (`| head`)
            return EXIT_OUTPUT_ERROR
        except MemoryError:
            print(f"dropsim: error: {out_of_memory_message()}", file=sys.stderr)
            return EXIT_OUTPUT_ERROR
        except Exception:
            traceback.print_exc()
            print(
                "dropsim: internal error: this is a bug in dropsim; please report it with "
                "the command, its input files and the traceback above",
                file=sys.stderr,
            )
            return EXIT_INTERNAL
        finally:
            warnings.formatwarning = previous_format
        return int(rv) if isinstance(rv, int) else EXIT_OK


#: Address space a command that flies campaigns needs [bytes]: numpy, numba, pyarrow and
#: matplotlib map about 2.2 GB of it before the first drop (VmPeak of `dropsim run`, `plan`
#: and `sweep` of a few drops, measured); under a lower `ulimit -v` an allocation fails at a
#: random place, some of them (a thread's local storage) abort the process.
MIN_ADDRESS_SPACE_BYTES = 5 * 2**29


def out_of_memory_message() -> str:
    """One line for a command that ran out of memory, naming the limit when there is one."""
    from dropsim.campaign.parallel import out_of_memory_text

    return (
        f"{out_of_memory_text()}; what was finished is saved: with more memory, run the same "
        "command again (with --resume for a campaign, plan, sweep or budget)"
    )


@contextmanager
def stops_between_campaigns(what: str, out_dir: object) -> Iterator[None]:
    """For a command that flies several campaigns: Ctrl-C, SIGTERM or SIGHUP between two of
    them ends as during one (exit 130, one line, --resume), not with the signal's default
    (SIGTERM killed the process with no word)."""
    from dropsim.campaign.parallel import stop_signals

    stop = stop_signals()
    try:
        with stop:
            yield
    except KeyboardInterrupt:
        how = (
            "interrupted"
            if stop.signal_name in ("", "SIGINT")
            else f"stopped by {stop.signal_name}"
        )
        print(
            f"dropsim: {what} {how} between campaigns; the finished campaigns are kept in "
            f"{out_dir}; run the same command with --resume to finish",
            file=sys.stderr,
        )
        raise typer.Exit(EXIT_INTERRUPTED) from None


def check_address_space(command: str) -> None:
    """Refuse to fly campaigns under too low a ``ulimit -v`` (called by run, plan, sweep and
    budget once their input is read, before anything is flown or written)."""
    from dropsim.campaign.parallel import address_space_limit_bytes

    limit = address_space_limit_bytes()
    if limit is not None and limit < MIN_ADDRESS_SPACE_BYTES:
        fail(
            f"the address-space limit (ulimit -v) is {limit // 1024} KiB; dropsim {command} "
            f"needs at least {MIN_ADDRESS_SPACE_BYTES // 1024} KiB (numpy, numba and pyarrow "
            "map about 2.2 GB before the first drop): raise it (ulimit -v unlimited)",
            EXIT_OUTPUT_ERROR,
        )


def _message_of(exc: Exception) -> str:
    format_message = getattr(exc, "format_message", None)
    return str(format_message() if callable(format_message) else exc)


def _usage_message(exc: Exception) -> str:
    """The parser's message, with the command that failed and where to look for help."""
    message = _message_of(exc)
    path = getattr(getattr(exc, "ctx", None), "command_path", None)
    return f"{message.rstrip('.')} (see '{path} --help')" if path else message


#: The ``--strict`` option of the commands that read a scenario.
STRICT_HELP = "Treat the scenario's plausibility warnings as errors (exit 2)."


def report_warnings(path: object, scenario: Scenario, *, strict: bool) -> None:
    """Print the scenario's plausibility warnings on stderr, one line each, naming the file
    and the key; with ``strict`` they are errors and the command exits with code 2."""
    from dropsim.io.plausibility import check_scenario

    _report(path, check_scenario(scenario), strict=strict)


def report_nominal_warnings(
    path: object, scenario: Scenario, *, strict: bool, result: DropResult | None = None
) -> None:
    """The warnings of the scenario's nominal drop (flown unless ``result`` is it), as
    :func:`report_warnings` prints them."""
    from dropsim.io.plausibility import nominal_drop_warnings

    _report(path, nominal_drop_warnings(scenario, result), strict=strict)


def _report(path: object, found: Sequence[object], *, strict: bool) -> None:
    level = "error" if strict else "warning"
    for w in found:
        text = " ".join(f"{path}: {w}".split())
        print(f"dropsim: {level}: {text}", file=sys.stderr)
    if strict and found:
        raise typer.Exit(EXIT_BAD_INPUT)
