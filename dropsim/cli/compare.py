"""``dropsim compare``: campaign B against campaign A, paired drop by drop when possible."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dropsim.cli._common import EXIT_OUTPUT_ERROR, fail

if TYPE_CHECKING:
    import pandas as pd

    from dropsim.io.impacts_table import ImpactsMetadata
    from dropsim.summaries import Comparison

    _Table = tuple[pd.DataFrame, ImpactsMetadata]


def _by_design(meta_a: ImpactsMetadata, meta_b: ImpactsMetadata) -> tuple[str, ...]:
    """The input columns that differ by design between two tables' scenarios: only for
    tables of the same dropsim (the same stream layout), and none when a stored scenario
    cannot be read back (the comparison then checks every input as before)."""
    from dropsim.campaign.compare import design_columns
    from dropsim.io.fields import ScenarioError
    from dropsim.io.scenario_identity import scenario_from_stored_text

    if (meta_a.dropsim_version, meta_a.schema_version) != (
        meta_b.dropsim_version,
        meta_b.schema_version,
    ):
        return ()
    try:
        sa = scenario_from_stored_text(meta_a.scenario_text, "A")
        sb = scenario_from_stored_text(meta_b.scenario_text, "B")
    except (ScenarioError, ValueError):
        return ()
    return design_columns(sa, sb)


_AArgument = Annotated[
    Path,
    typer.Argument(help="Campaign A: impacts.parquet (or its directory).", show_default=False),
]

_BArgument = Annotated[
    Path,
    typer.Argument(help="Campaign B: impacts.parquet (or its directory).", show_default=False),
]

_PlotOption = Annotated[
    Path | None,
    typer.Option("--plot", help="Write the overlaid dispersion plot here (PNG, PDF, SVG)."),
]


def compare(
    a: _AArgument,
    b: _BArgument,
    plot: _PlotOption = None,
) -> None:
    """Compare campaign B with campaign A (differences are B - A).

    Paired tables (same root seed, identical sampled inputs per drop id, or inputs that
    differ only because a distribution differs, drawn from the same seed streams) get paired
    statistics of the drops landed in both: the mean and median miss difference, the share
    of drops closer in B, the CEP difference, each with a bootstrap interval, and the drops
    that change most. Other tables are compared as distributions (each CEP, Mann-Whitney U).
    """
    from dropsim.campaign.compare import compare_tables
    from dropsim.io.atomic import ResultsError
    from dropsim.io.impacts_table import read_impacts

    try:
        df_a, meta_a = read_impacts(a)
        df_b, meta_b = read_impacts(b)
    except ResultsError as exc:
        fail(str(exc))
    try:
        result = compare_tables(
            df_a,
            meta_a.root_seed,
            df_b,
            meta_b.root_seed,
            name_a=str(a),
            name_b=str(b),
            by_design=_by_design(meta_a, meta_b),
        )
    except ValueError as exc:
        fail(str(exc))
    print(f"A: {a}  (root seed {meta_a.root_seed}, {meta_a.n_drops} drops)")
    print(f"B: {b}  (root seed {meta_b.root_seed}, {meta_b.n_drops} drops)")
    for line in result.lines():
        print(line)
    if plot is not None:
        _plot(plot, (df_a, meta_a), (df_b, meta_b), result)


def _plot(plot: Path, a: _Table, b: _Table, result: Comparison) -> None:
    """The two dispersions on one plot, B's impacts in A's assumed-wind frame."""
    import math

    import numpy as np

    from dropsim.campaign.compare import compared_rows
    from dropsim.io.scenario_identity import name_and_wind_heading
    from dropsim.plots import comparison_plot

    (df_a, meta_a), (df_b, meta_b) = a, b
    name_a, heading_a = name_and_wind_heading(meta_a.scenario_text)
    name_b, heading_b = name_and_wind_heading(meta_b.scenario_text)
    name_a, name_b = name_a or "A", name_b or "B"
    if name_a == name_b:
        name_a, name_b = f"A ({name_a})", f"B ({name_b})"
    rows_a, rows_b = compared_rows(df_a, df_b, paired=result.paired)
    what = "drops landed in both" if result.paired else "landed drops, unpaired"
    xb = df_b["miss_downwind_m"].to_numpy(dtype=float)[rows_b]
    yb = df_b["miss_crosswind_m"].to_numpy(dtype=float)[rows_b]
    if heading_a is not None and heading_b is not None and heading_a != heading_b:
        # Each table's misses are in its own assumed-wind frame: draw B in A's.
        from dropsim.frames import ned_to_target, target_to_ned

        north, east = target_to_ned(xb, yb, 0.0, 0.0, heading_b)
        xb, yb = (np.asarray(v) for v in ned_to_target(north, east, 0.0, 0.0, heading_a))
        print(
            f"plot: B's impacts redrawn in A's frame (assumed wind towards "
            f"{math.degrees(heading_a):g} deg, B's towards {math.degrees(heading_b):g} deg)"
        )
    fig = comparison_plot(
        df_a["miss_downwind_m"].to_numpy(dtype=float)[rows_a],
        df_a["miss_crosswind_m"].to_numpy(dtype=float)[rows_a],
        xb,
        yb,
        cep_a_m=result.cep_a_m,
        cep_b_m=result.cep_b_m,
        label_a=name_a,
        label_b=name_b,
        title=f"impact dispersion ({what})",
    )
    try:
        fig.savefig(plot, dpi=150)
    except (OSError, ValueError) as exc:
        fail(f"{plot}: cannot write the plot ({exc})", code=EXIT_OUTPUT_ERROR)
    print(f"plot: {plot}")
