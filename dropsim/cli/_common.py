"""Helpers shared by the commands: one-line errors and exit codes."""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING, Annotated, NoReturn

import typer

if TYPE_CHECKING:
    from dropsim.scenario import Scenario

#: Exit code for bad input (a malformed file, a bad argument).
EXIT_BAD_INPUT = 2
#: Exit code when an output cannot be written (full disk, file-size limit, read-only or
#: locked folder), with the finished drops saved.
EXIT_OUTPUT_ERROR = 3
#: Exit code after Ctrl-C (128 + SIGINT), SIGTERM or SIGHUP, with the finished drops saved.
EXIT_INTERRUPTED = 130


#: ``--plugin MODULE`` (repeatable): a module from which the scenario's ``guidance.law`` may
#: load a law outside dropsim (docs/model/guidance-laws.md#your-own-law).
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
    text = " ".join(str(message).split())
    print(f"dropsim: warning: {text}", file=sys.stderr)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> NoReturn:
    """Print ``dropsim: error: <message>`` on one line to stderr and exit."""
    text = " ".join(str(message).split())
    print(f"dropsim: error: {text}", file=sys.stderr)
    raise typer.Exit(code)


#: The ``--strict`` option of the commands that read a scenario.
STRICT_HELP = "Treat the scenario's plausibility warnings as errors (exit 2)."


def report_warnings(path: object, scenario: Scenario, *, strict: bool) -> None:
    """Print the scenario's plausibility warnings on stderr, one line each, naming the file
    and the key; with ``strict`` they are errors and the command exits with code 2."""
    from dropsim.io.plausibility import check_scenario

    found = check_scenario(scenario)
    level = "error" if strict else "warning"
    for w in found:
        text = " ".join(f"{path}: {w}".split())
        print(f"dropsim: {level}: {text}", file=sys.stderr)
    if strict and found:
        raise typer.Exit(EXIT_BAD_INPUT)
