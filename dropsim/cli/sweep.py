"""``dropsim sweep``: a campaign per grid point and law, common random numbers, one table."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dropsim.cli._common import (
    EXIT_OUTPUT_ERROR,
    BackendOption,
    EngineOption,
    PluginOption,
    SchedulerOption,
    check_address_space,
    fail,
    report_warnings,
    stops_between_campaigns,
    warn,
)
from dropsim.cli._options import (
    CampaignOptions,
    Display,
    JobsOption,
    ScenarioArgument,
    StrictOption,
    exit_codes,
    out_dir_of,
    out_option,
    resume_option,
    root_seed_of,
    seed_option,
)

if TYPE_CHECKING:
    from dropsim.campaign.sweep import SweepResult
    from dropsim.io.sweep_yaml import SweepDesign

_VaryOption = Annotated[
    list[str] | None,
    typer.Option(
        "--vary",
        help="KEY=START:STOP:N (or KEY=V1,V2,...): fix the scenario key at each value, "
        "removing its dispersion; repeatable (a grid). wind_to_airspeed_ratio is "
        "wind.speed_mps in units of the trim Vh.",
        show_default=False,
    ),
]

_VaryMeanOption = Annotated[
    list[str] | None,
    typer.Option(
        "--vary-mean",
        help="KEY=START:STOP:N: move the mean of a dispersed quantity, keeping its spread.",
        show_default=False,
    ),
]

_LawOption = Annotated[
    str | None,
    typer.Option(
        "--law",
        help="Comma-separated laws: labels of the file's sweep.laws or guidance law names "
        "(default: sweep.laws, else the scenario's law).",
    ),
]

_DropsOption = Annotated[
    int | None,
    typer.Option(
        "--drops", help="Drops per point and law (default: sweep.drops, else campaign.drops)."
    ),
]

_SeedOption = Annotated[int | None, seed_option("every campaign")]

_OutOption = Annotated[Path | None, out_option("<scenario name>_sweep")]

_ResumeOption = Annotated[bool, resume_option("sweep")]

_PlotOption = Annotated[
    Path | None,
    typer.Option("--plot", help="Where to write the CEP plot (default: OUT/cep_sweep.png)."),
]

_QuietOption = Annotated[
    bool, typer.Option("--quiet", "-q", help="No notices, progress or table; errors only.")
]


def sweep(
    scenario: ScenarioArgument,
    vary: _VaryOption = None,
    vary_mean: _VaryMeanOption = None,
    law: _LawOption = None,
    drops: _DropsOption = None,
    seed: _SeedOption = None,
    jobs: JobsOption = -1,
    out: _OutOption = None,
    backend: BackendOption = "loky",
    scheduler: SchedulerOption = None,
    engine: EngineOption = "auto",
    resume: _ResumeOption = False,
    plot: _PlotOption = None,
    quiet: _QuietOption = False,
    strict: StrictOption = False,
    plugin: PluginOption = None,
) -> None:
    """Fly a campaign per grid point and law and write OUT/sweep.parquet, OUT/summary.parquet
    and a plot of CEP against the swept value.

    Every campaign has the same root seed and drop ids, so drop i meets the same release,
    wind and sensor errors at every point and with every law, except for the swept key
    (common random numbers: differences are paired). A stopped sweep continues with
    --resume. The scenario's truth must not depend on the law (wind.ramp_top: altitude).
    """
    if drops is not None and drops < 1:
        fail(f"--drops: expected an integer >= 1, got {drops}")
    options = CampaignOptions(
        jobs=jobs, backend=backend, scheduler=scheduler, resume=resume, quiet=quiet, engine=engine
    )
    from dropsim.campaign import sweep as _sweep

    with exit_codes():
        design = _design(scenario, vary, vary_mean, law, plugin)
        report_warnings(scenario, design.base, strict=strict)
    check_address_space("sweep")
    base, show = design.base, Display(quiet)
    n_drops = drops or design.n_drops or base.campaign.n_drops
    root_seed = root_seed_of(seed, base.campaign.root_seed)
    out_dir = out_dir_of(out, f"{base.name}_sweep")
    _show_notes(show, scenario, base.name, design.notes)
    show.line(_sweep.design_line(design, n_drops=n_drops, root_seed=root_seed, out_dir=out_dir))
    n_campaigns = len(design.points) * len(design.laws)
    stopped = "sweep stopped in {exc.out_dir}: {exc}; the finished campaigns are kept"
    with exit_codes(interrupted=stopped), stops_between_campaigns("sweep", out_dir):
        result = _sweep.run_sweep(
            design,
            n_drops=n_drops,
            root_seed=root_seed,
            out_dir=out_dir,
            on_campaign=lambda c, s: show.progress(_sweep.campaign_line(c, s, n_campaigns)),
            on_warning=warn,
            **options.keywords(),
        )
    plot_path = out_dir / "cep_sweep.png" if plot is None else plot
    _write_plot(result, design, f"{base.name}: {n_drops} drops per point and law", plot_path)
    show.lines(_sweep.result_lines(result, design, plot_path))


def _design(
    scenario: Path,
    vary: list[str] | None,
    vary_mean: list[str] | None,
    law: str | None,
    plugin: list[str] | None,
) -> SweepDesign:
    """The sweep the arguments and the scenario's sweep section describe."""
    from dropsim.io.sweep_yaml import load_sweep, parse_axis

    axes = [parse_axis(v) for v in vary or ()]
    axes += [parse_axis(v, mean_only=True) for v in vary_mean or ()]
    laws = [s.strip() for s in law.split(",")] if law is not None else []
    if any(not s for s in laws):
        fail(f"--law: expected comma-separated names, got {law!r}")
    return load_sweep(scenario, axes=axes, laws=laws, plugins=plugin or ())


def _show_notes(show: Display, scenario: Path, name: str, notes: Sequence[str]) -> None:
    """The design's notes: its warnings as warnings, the rest as ``<name>: <note>``."""
    if show.quiet:
        return
    for note in notes:
        if note.startswith("warning: "):
            warn(f"{scenario}: {note.removeprefix('warning: ')}")
        else:
            print(f"{name}: {note}")


def _write_plot(result: SweepResult, design: SweepDesign, title: str, path: Path) -> None:
    """The plot of CEP against the swept value (exit 3 when it cannot be written)."""
    from dropsim.campaign.sweep import x_label
    from dropsim.plots import sweep_plot

    s = result.summary
    fig = sweep_plot(
        s["x"].to_numpy(),
        s["cep_m"].to_numpy(),
        s["cep_ci_low_m"].to_numpy(),
        s["cep_ci_high_m"].to_numpy(),
        list(s["law"]),
        x_label=x_label(design),
        failed_share=(1.0 - s["landed"] / s["drops"]).to_numpy(),
        title=f"{title}, common random numbers",
    )
    try:
        fig.savefig(path, dpi=150)
    except (OSError, ValueError) as exc:
        fail(f"{path}: cannot write the plot ({exc})", EXIT_OUTPUT_ERROR)
