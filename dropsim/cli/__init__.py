"""The ``dropsim`` command line.

Each command lives in its own module, parses its arguments, calls one library function,
prints a short summary and sets the exit code. Heavy imports happen inside the commands so
that ``dropsim --help`` stays instant. Library errors about user input become one-line
messages on stderr with exit code 2, never tracebacks; the exit codes of every outcome are
in :mod:`dropsim.cli._common` (docs/reference/exit-codes.md).
"""

from __future__ import annotations

import gc
from typing import Annotated

import typer

from dropsim.cli import _commands
from dropsim.cli._common import DropsimGroup

app = typer.Typer(
    name="dropsim",
    cls=DropsimGroup,
    help="Monte Carlo dispersion analysis of autonomous guided parafoil airdrops.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _print_version(value: bool) -> None:
    if value:
        from dropsim._version import __version__

        print(f"dropsim {__version__}")
        raise typer.Exit(0)


@app.callback()
def _root(
    version: Annotated[
        bool,
        typer.Option(
            "--version",
            help="Print dropsim's version and exit.",
            callback=_print_version,
            is_eager=True,
        ),
    ] = False,
) -> None:
    """Monte Carlo dispersion analysis of autonomous guided parafoil airdrops."""


_commands.register(app)


def main() -> None:
    """Console-script entry point."""
    try:
        app()
    finally:
        # The interpreter's last collection at exit walks every object numpy, numba and
        # pyarrow made (a third of a second of CPU after `dropsim run --drops 1`): the
        # command is done and its files are closed, so those objects are left out of it.
        gc.freeze()
