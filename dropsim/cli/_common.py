"""Helpers shared by the commands: one-line errors and exit codes."""

from __future__ import annotations

import sys
from typing import NoReturn

import typer

#: Exit code for bad input (a malformed file, a bad argument).
EXIT_BAD_INPUT = 2
#: Exit code when an output cannot be written (full disk, file-size limit, read-only or
#: locked folder), with the finished drops saved.
EXIT_OUTPUT_ERROR = 3
#: Exit code after Ctrl-C (128 + SIGINT), SIGTERM or SIGHUP, with the finished drops saved.
EXIT_INTERRUPTED = 130


def warn(message: str) -> None:
    """Print ``dropsim: warning: <message>`` on one line to stderr."""
    text = " ".join(str(message).split())
    print(f"dropsim: warning: {text}", file=sys.stderr)


def fail(message: str, code: int = EXIT_BAD_INPUT) -> NoReturn:
    """Print ``dropsim: error: <message>`` on one line to stderr and exit."""
    text = " ".join(str(message).split())
    print(f"dropsim: error: {text}", file=sys.stderr)
    raise typer.Exit(code)
