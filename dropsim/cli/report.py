"""``dropsim report``: one self-contained HTML file of a campaign, readable offline."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dropsim.cli._common import fail

_ResultsArgument = Annotated[
    Path,
    typer.Argument(
        help="impacts.parquet written by 'dropsim run' (or its directory).",
        show_default=False,
    ),
]

_BudgetOption = Annotated[
    Path | None,
    typer.Option("--budget", help="An error budget's directory ('dropsim budget --out')."),
]

_AboutOption = Annotated[
    str,
    typer.Option("--about", help="Centre of the CEP drawn and listed first: target or mpi."),
]


def report(
    results: _ResultsArgument,
    out: Annotated[Path, typer.Option("--out", help="The HTML file to write.", show_default=False)],
    budget: _BudgetOption = None,
    about: _AboutOption = "target",
) -> None:
    """Write one HTML file (figures embedded, no external resource) with the resolved
    scenario, the statistics, the dispersion plot and histogram, the worst drops with their
    inputs, the failures, the error budget (--budget) and the run's metadata.
    """
    if about not in ("target", "mpi"):
        fail(f"--about: expected 'target' or 'mpi', got {about!r}")

    from dropsim.io.atomic import ResultsError, atomic_write
    from dropsim.report import ReportError, build_report

    try:
        text = build_report(results, about=about, budget_dir=budget)
    except (ReportError, ResultsError) as exc:
        fail(str(exc))
    try:
        atomic_write(out, lambda f: f.write(text.encode("utf-8")))
    except OSError as exc:
        fail(f"{out}: cannot write ({exc.strerror or exc})", code=3)
    print(f"report: {out} ({len(text) // 1024} KiB, self-contained)")
