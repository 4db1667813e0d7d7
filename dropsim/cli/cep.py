"""``dropsim cep``: dispersion statistics of an impacts table, with plot and CSV export."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dropsim.cli._common import EXIT_OUTPUT_ERROR, fail

if TYPE_CHECKING:
    import pandas as pd

    from dropsim.plots.dispersion import TargetFrameZone
    from dropsim.summaries import DispersionStats

#: Format of a plot whose file name has no extension (written to exactly that name).
DEFAULT_PLOT_FORMAT = "png"


def histogram_path(plot: Path) -> Path:
    """Where the miss histogram goes beside a CEP plot: ``<stem>_hist<suffix>``."""
    return plot.with_name(f"{plot.stem}_hist{plot.suffix or '.png'}")


def plot_format(plot: Path) -> str:
    """The image format of a plot file: its extension, or PNG for a name without one."""
    return plot.suffix[1:].lower() or DEFAULT_PLOT_FORMAT


_ResultsArgument = Annotated[
    Path,
    typer.Argument(
        help="impacts.parquet written by 'dropsim run' (or its directory).",
        show_default=False,
    ),
]

_PlotOption = Annotated[
    Path | None,
    typer.Option(
        "--plot",
        help="Write the dispersion plot here (PNG, PDF, SVG); a miss histogram goes "
        "beside it as <name>_hist.<ext>.",
    ),
]

_AboutOption = Annotated[
    str,
    typer.Option("--about", help="Centre of the plotted CEP circle: target or mpi."),
]

_CsvOption = Annotated[
    Path | None,
    typer.Option("--csv", help="Also export the impacts table as CSV (angles in degrees)."),
]

_ColourByRatioOption = Annotated[
    bool,
    typer.Option("--colour-by-ratio", help="Colour the plotted impacts by wind-to-airspeed ratio."),
]


def cep(
    results: _ResultsArgument,
    plot: _PlotOption = None,
    about: _AboutOption = "target",
    csv: _CsvOption = None,
    colour_by_ratio: _ColourByRatioOption = False,
) -> None:
    """Print the CEP (with bootstrap interval), R90, R95, mean point of impact, ellipses,
    along/across-wind misses and CEP by wind-to-airspeed ratio of a campaign.

    Failed drops are excluded from every statistic and counted.
    """
    if about not in ("target", "mpi"):
        fail(f"--about: expected 'target' or 'mpi', got {about!r}")
    if plot is not None:
        _check_plot_format(plot)
    from dropsim.campaign.stats import campaign_stats

    table = _read(results)
    try:
        stats = campaign_stats(table.df, table.root_seed)
    except (KeyError, ValueError) as exc:
        fail(f"{results}: {exc}")
    print(table.heading)
    if table.partial:
        print(
            f"{table.partial}: statistics of the drops finished so far (the campaign is unfinished)"
        )
    zone_lines, zone = _drop_zone(table)
    for line in [*stats.lines(about=about), *zone_lines]:
        print(line)
    if plot is not None:
        _plot(table, stats, plot, about=about, colour_by_ratio=colour_by_ratio, zone=zone)
    if csv is not None:
        _write_csv(table.df, csv)


def _drop_zone(table: _Table) -> tuple[list[str], TargetFrameZone | None]:
    """The p lines of a campaign with a drop zone (``dz:``; none without) and its polygons in
    the table's target frame (for the plot), from its folder's copies of the polygon files;
    a stored scenario or copies that cannot be read fail with one line."""
    from dropsim.campaign.dz import drop_zone_summary, stored_zone_scenario, target_frame_zone
    from dropsim.io.atomic import ResultsError
    from dropsim.io.fields import ScenarioError

    try:
        sc = stored_zone_scenario(table.path, table.scenario_text)
    except (ScenarioError, ResultsError) as exc:
        fail(f"dz: {exc}")
    if sc is None or sc.drop_zone is None:
        return [], None
    nom = sc.nominal
    rings = target_frame_zone(
        sc.drop_zone, nom.target_north_m, nom.target_east_m, nom.assumed_wind_towards_rad
    )
    return drop_zone_summary(sc.drop_zone, table.df).lines(), rings


def _check_plot_format(plot: Path) -> None:
    """A one-line error (exit 2) for a plot file whose format matplotlib cannot write."""
    from matplotlib.figure import Figure

    formats = Figure().canvas.get_supported_filetypes()
    if plot_format(plot) not in formats:
        fail(
            f"--plot: unknown image format {plot.suffix!r} (expected one of: "
            f"{', '.join('.' + f for f in sorted(formats))}; no extension gives PNG)"
        )


@dataclass(frozen=True)
class _Table:
    """An impacts table (of a finished campaign or the drops so far of an unfinished one)."""

    path: Path
    df: pd.DataFrame
    root_seed: int
    scenario_text: str
    heading: str
    partial: str = ""  # "PARTIAL: n of N drops done" for an unfinished campaign


def _read(results: Path) -> _Table:
    """The impacts table at ``results`` and the line that introduces it."""
    from dropsim.io.atomic import ResultsError
    from dropsim.io.impacts_table import read_impacts
    from dropsim.io.parts import is_unfinished_campaign, read_partial

    try:
        if is_unfinished_campaign(results):
            df, part = read_partial(results)
            if not len(df):
                fail(f"{results}: no drop finished yet (0 of {part.n_drops}); try again later")
            partial = f"PARTIAL: {part.n_done} of {part.n_drops} drops done"
            heading = (
                f"impacts: {results}  ({partial}, root seed {part.root_seed}, dropsim "
                f"{part.dropsim_version})"
            )
            return _Table(results, df, part.root_seed, part.scenario_text, heading, partial)
        df, meta = read_impacts(results)
    except ResultsError as exc:
        fail(str(exc))
    heading = (
        f"impacts: {results}  ({meta.n_drops} drops, root seed {meta.root_seed}, "
        f"dropsim {meta.dropsim_version})"
    )
    return _Table(results, df, meta.root_seed, meta.scenario_text, heading)


def _plot(
    table: _Table,
    stats: DispersionStats,
    plot: Path,
    *,
    about: str,
    colour_by_ratio: bool,
    zone: TargetFrameZone | None,
) -> None:
    """The dispersion plot (with the drop zone, if any) and the miss histogram beside it."""
    from dropsim.io.scenario_identity import name_and_wind_heading
    from dropsim.plots import cep_plot, miss_histogram

    df = table.df
    name, wind_heading = name_and_wind_heading(table.scenario_text)
    if table.partial and name:
        name = f"{name} ({table.partial.lower()})"
    ratio_column = "wind_to_airspeed_ratio"
    if colour_by_ratio and ratio_column not in df.columns:
        fail(f"--colour-by-ratio: {table.path} has no {ratio_column} column")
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
            drop_zone=zone,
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


def _write_csv(df: pd.DataFrame, csv: Path) -> None:
    from dropsim.io.atomic import ResultsError
    from dropsim.io.impacts_table import write_csv

    try:
        write_csv(df, csv)
    except ResultsError as exc:
        fail(str(exc), EXIT_OUTPUT_ERROR)
    print(f"csv: {csv}")
