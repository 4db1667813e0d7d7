"""``dropsim sweep``: a campaign per grid point and law, common random numbers, one table."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from dropsim.cli._common import (
    EXIT_INTERRUPTED,
    EXIT_OUTPUT_ERROR,
    STRICT_HELP,
    BackendOption,
    PluginOption,
    SchedulerOption,
    check_address_space,
    check_parallel,
    fail,
    report_warnings,
    stops_between_campaigns,
    warn,
)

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

_SeedOption = Annotated[
    int | None,
    typer.Option("--seed", help="Root seed of every campaign (default: campaign.seed)."),
]

_JobsOption = Annotated[
    int, typer.Option("--jobs", "-j", help="Worker processes; -1 uses every core.")
]

_OutOption = Annotated[
    Path | None,
    typer.Option("--out", help="Output directory (default: results/<scenario name>_sweep/)."),
]

_ResumeOption = Annotated[
    bool, typer.Option("--resume", help="Continue the sweep in the output directory.")
]

_PlotOption = Annotated[
    Path | None,
    typer.Option("--plot", help="Where to write the CEP plot (default: OUT/cep_sweep.png)."),
]

_QuietOption = Annotated[
    bool, typer.Option("--quiet", "-q", help="No notices, progress or table; errors only.")
]


def sweep(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file.", show_default=False)],
    vary: _VaryOption = None,
    vary_mean: _VaryMeanOption = None,
    law: _LawOption = None,
    drops: _DropsOption = None,
    seed: _SeedOption = None,
    jobs: _JobsOption = -1,
    out: _OutOption = None,
    backend: BackendOption = "loky",
    scheduler: SchedulerOption = None,
    resume: _ResumeOption = False,
    plot: _PlotOption = None,
    quiet: _QuietOption = False,
    strict: Annotated[bool, typer.Option("--strict", help=STRICT_HELP)] = False,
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
    check_parallel(jobs, backend, scheduler)

    from dropsim.campaign.runner import (
        CampaignError,
        CampaignInterrupted,
        CampaignOutputError,
        CampaignSummary,
    )
    from dropsim.campaign.sweep import (
        SweepCampaign,
        run_sweep,
        summary_lines,
        x_label,
    )
    from dropsim.io.results import OutputError, ResultsError
    from dropsim.io.scenario_yaml import ScenarioError
    from dropsim.io.sweep_yaml import SweepError, load_sweep, parse_axis

    try:
        axes = [parse_axis(v) for v in vary or ()]
        axes += [parse_axis(v, mean_only=True) for v in vary_mean or ()]
        laws = [s.strip() for s in law.split(",")] if law is not None else []
        if any(not s for s in laws):
            fail(f"--law: expected comma-separated names, got {law!r}")
        design = load_sweep(scenario, axes=axes, laws=laws, plugins=plugin or ())
        report_warnings(scenario, design.base, strict=strict)
    except (SweepError, ScenarioError) as exc:
        fail(str(exc))
    check_address_space("sweep")
    base = design.base
    n_drops = drops or design.n_drops or base.campaign.n_drops
    root_seed = base.campaign.root_seed if seed is None else seed
    out_dir = Path("results") / f"{base.name}_sweep" if out is None else out
    n_campaigns = len(design.points) * len(design.laws)
    if not quiet:
        for note in design.notes:
            if note.startswith("warning: "):
                warn(f"{scenario}: {note.removeprefix('warning: ')}")
            else:
                print(f"{base.name}: {note}")
        print(
            f"sweep: {len(design.points)} points x {len(design.laws)} laws "
            f"({', '.join(v.label for v in design.laws)}) x {n_drops} drops = "
            f"{n_campaigns * n_drops} drops, root seed {root_seed}, into {out_dir}"
        )

    def done(c: SweepCampaign, s: CampaignSummary) -> None:
        if quiet:
            return
        st = s.stats
        print(
            f"[{c.index + 1:>{len(str(n_campaigns))}}/{n_campaigns}] {c.point.label()} "
            f"{c.law.label}: CEP {st.cep_m:.2f} m ({st.cep_ci_low_m:.2f}-{st.cep_ci_high_m:.2f}), "
            f"failed {st.n_failed}, flown now {s.n_run} in {s.wall_time_s:.1f} s",
            flush=True,
        )

    try:
        with stops_between_campaigns("sweep", out_dir):
            result = run_sweep(
                design,
                n_drops=n_drops,
                root_seed=root_seed,
                jobs=jobs,
                out_dir=out_dir,
                backend=backend,
                scheduler=scheduler,
                resume=resume,
                on_campaign=done,
                on_warning=warn,
            )
    except SweepError as exc:
        fail(str(exc))
    except (CampaignOutputError, OutputError) as exc:
        fail(str(exc), EXIT_OUTPUT_ERROR)
    except CampaignInterrupted as exc:
        print(
            f"dropsim: sweep stopped in {exc.out_dir}: {exc}; the finished campaigns are kept",
            file=sys.stderr,
        )
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except (CampaignError, ResultsError) as exc:
        fail(str(exc))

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
        title=f"{base.name}: {n_drops} drops per point and law, common random numbers",
    )
    plot_path = out_dir / "cep_sweep.png" if plot is None else plot
    try:
        fig.savefig(plot_path, dpi=150)
    except (OSError, ValueError) as exc:
        fail(f"{plot_path}: cannot write the plot ({exc})", EXIT_OUTPUT_ERROR)
    if not quiet:
        for line in summary_lines(s, design):
            print(line)
        print(
            f"drops flown now: {result.n_run} of {result.n_campaigns * result.n_drops}; "
            f"wall time {result.wall_time_s:.1f} s"
        )
        print(f"table: {result.table_path}  summary: {result.summary_path}  plot: {plot_path}")
