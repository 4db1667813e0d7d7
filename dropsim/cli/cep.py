"""``dropsim cep``: dispersion statistics of an impacts table, with plot and CSV export."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dropsim.cli._common import EXIT_OUTPUT_ERROR, fail

if TYPE_CHECKING:
    import pandas as pd

#: Format of a plot whose file name has no extension (written to exactly that name).
DEFAULT_PLOT_FORMAT = "png"


def histogram_path(plot: Path) -> Path:
    """Where the miss histogram goes beside a CEP plot: ``<stem>_hist<suffix>``."""
    return plot.with_name(f"{plot.stem}_hist{plot.suffix or '.png'}")


def plot_format(plot: Path) -> str:
    """The image format of a plot file: its extension, or PNG for a name without one."""
    return plot.suffix[1:].lower() or DEFAULT_PLOT_FORMAT


def drop_zone_lines(results: Path, scenario_text: str, df: pd.DataFrame) -> list[str]:
    """The p lines of a campaign with a drop zone (``dz:``; none without), from its folder's
    copies of the polygon files; a stored scenario or copies that cannot be read fail with
    one line."""
    from dropsim.campaign.dz import drop_zone_summary, stored_drop_zone
    from dropsim.io.results import ResultsError
    from dropsim.io.scenario_yaml import ScenarioError

    try:
        zone = stored_drop_zone(results, scenario_text)
    except (ScenarioError, ResultsError) as exc:
        fail(f"dz: {exc}")
    return [] if zone is None else drop_zone_summary(zone, df).lines()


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
        Path | None,
        typer.Option("--csv", help="Also export the impacts table as CSV (angles in degrees)."),
    ] = None,
    colour_by_ratio: Annotated[
        bool,
        typer.Option(
            "--colour-by-ratio", help="Colour the plotted impacts by wind-to-airspeed ratio."
        ),
    ] = False,
) -> None:
    """Print the CEP (with bootstrap interval), R90, R95, mean point of impact, ellipses,
    along/across-wind misses and CEP by wind-to-airspeed ratio of a campaign.

    Failed drops are excluded from every statistic and counted.
    """
    if about not in ("target", "mpi"):
        fail(f"--about: expected 'target' or 'mpi', got {about!r}")
    if plot is not None:
        from matplotlib.figure import Figure

        formats = Figure().canvas.get_supported_filetypes()
        if plot_format(plot) not in formats:
            fail(
                f"--plot: unknown image format {plot.suffix!r} (expected one of: "
                f"{', '.join('.' + f for f in sorted(formats))}; no extension gives PNG)"
            )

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
            scenario_text = part.scenario_text
            partial = f"PARTIAL: {part.n_done} of {part.n_drops} drops done"
            heading = f"impacts: {results}  ({partial}, root seed {root_seed}, dropsim {version})"
        else:
            df, meta = read_impacts(results)
            root_seed = meta.root_seed
            scenario_text = meta.scenario_text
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
    for line in [*stats.lines(about=about), *drop_zone_lines(results, scenario_text, df)]:
        print(line)
    if plot is not None:
        from dropsim.io.scenario_yaml import name_and_wind_heading
        from dropsim.plots import cep_plot, miss_histogram

        name, wind_heading = name_and_wind_heading(scenario_text)
        if partial and name:
            name = f"{name} ({partial.lower()})"
        ratio_column = "wind_to_airspeed_ratio"
        if colour_by_ratio and ratio_column not in df.columns:
            fail(f"--colour-by-ratio: {results} has no {ratio_column} column")
        hist = histogram_path(plot)
        fmt = plot_format(plot)  # explicit: a name without extension is written as it is
        x = df["miss_downwind_m"].to_numpy(dtype=float)
        y = df["miss_crosswind_m"].to_numpy(dtype=float)
        try:
            cep_plot(
                x,
                y,
                stats,
                about=about,
                scenario_name=name,
                wind_towards_rad=wind_heading,
                colour_by=df[ratio_column].to_numpy(dtype=float) if colour_by_ratio else None,
            ).savefig(plot, dpi=150, format=fmt)
            landed = df["status"].to_numpy() == "landed"
            miss_histogram(
                df["miss_m"].to_numpy()[landed],
                stats,
                about=about,
                downrange_m=x[landed],
                crossrange_m=y[landed],
            ).savefig(hist, dpi=150, format=fmt)
        except OSError as exc:
            fail(f"{plot}: cannot write the plot ({exc.strerror or exc})", EXIT_OUTPUT_ERROR)
        print(f"plot: {plot}  histogram: {hist}")
    if csv is not None:
        try:
            write_csv(df, csv)
        except ResultsError as exc:
            fail(str(exc), EXIT_OUTPUT_ERROR)
        print(f"csv: {csv}")
