"""``dropsim cep``: dispersion statistics of an impacts table, with plot and CSV export."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dropsim.cli._common import fail


def histogram_path(plot: Path) -> Path:
    """Where the miss histogram goes beside a CEP plot: ``<stem>_hist<suffix>``."""
    return plot.with_name(f"{plot.stem}_hist{plot.suffix or '.png'}")


def cep(
    results: Annotated[
        Path,
        typer.Argument(
            help="impacts.parquet written by 'dropsim run' (or its directory).",
            show_default=False,
        ),
    ],
    plot: Annotated[
        Path | None,
        typer.Option(
            "--plot",
            help="Write the dispersion plot here (PNG, PDF, SVG); a miss histogram goes "
            "beside it as <name>_hist.<ext>.",
        ),
    ] = None,
    about: Annotated[
        str,
        typer.Option("--about", help="Centre of the plotted CEP circle: target or mpi."),
    ] = "target",
    csv: Annotated[
        Path | None, typer.Option("--csv", help="Also export the impacts table as CSV.")
    ] = None,
) -> None:
    """Print the CEP (with bootstrap interval), R90, R95, mean point of impact, ellipses,
    along/across-wind misses and CEP by wind-to-airspeed ratio of a campaign.

    Failed drops are excluded from every statistic and counted.
    """
    if about not in ("target", "mpi"):
        fail(f"--about: expected 'target' or 'mpi', got {about!r}")

    from dropsim.campaign.stats import campaign_stats
    from dropsim.io.results import (
        ResultsError,
        is_unfinished_campaign,
        read_impacts,
        read_partial,
        write_csv,
    )

    partial = ""
    try:
        if is_unfinished_campaign(results):
            df, part = read_partial(results)
            if not len(df):
                fail(f"{results}: no drop finished yet (0 of {part.n_drops}); try again later")
            root_seed, version = part.root_seed, part.dropsim_version
            partial = f"PARTIAL: {part.n_done} of {part.n_drops} drops done"
            heading = f"impacts: {results}  ({partial}, root seed {root_seed}, dropsim {version})"
        else:
            df, meta = read_impacts(results)
            root_seed = meta.root_seed
            heading = (
                f"impacts: {results}  ({meta.n_drops} drops, root seed {meta.root_seed}, "
                f"dropsim {meta.dropsim_version})"
            )
    except ResultsError as exc:
        fail(str(exc))
    try:
        stats = campaign_stats(df, root_seed)
    except (KeyError, ValueError) as exc:
        fail(f"{results}: {exc}")
    print(heading)
    if partial:
        print(f"{partial}: statistics of the drops finished so far (the campaign is unfinished)")
    for line in stats.lines(about=about):
        print(line)
    if plot is not None:
        from dropsim.plots import cep_plot, miss_histogram

        hist = histogram_path(plot)
        try:
            cep_plot(
                df["miss_downwind_m"].to_numpy(),
                df["miss_crosswind_m"].to_numpy(),
                stats,
                about=about,
            ).savefig(plot, dpi=150)
            landed = df["status"].to_numpy() == "landed"
            miss_histogram(df["miss_m"].to_numpy()[landed], stats).savefig(hist, dpi=150)
        except (OSError, ValueError) as exc:
            fail(f"{plot}: cannot write the plot ({exc})")
        print(f"plot: {plot}  histogram: {hist}")
    if csv is not None:
        try:
            write_csv(df, csv)
        except ResultsError as exc:
            fail(str(exc))
        print(f"csv: {csv}")
