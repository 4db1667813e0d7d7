"""Run a dropsim command in this process, as the shell would (helper of the example scripts)."""

from __future__ import annotations

import contextlib
import io
import sys

from dropsim.cli import app


def dropsim(*args: str) -> str:
    """Run ``dropsim ARGS``; return what it printed. A non-zero exit ends the script."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = app(args=list(args), standalone_mode=False)
    if code not in (None, 0):
        sys.stderr.write(out.getvalue())
        sys.exit(f"dropsim {' '.join(args)}: exit code {code}")
    return out.getvalue()
