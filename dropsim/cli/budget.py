"""``dropsim budget``: which error source dominates a scenario's CEP."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dropsim.cli._common import (
    MAX_DROPS,
    MAX_ROOT_SEED,
    EngineOption,
    PluginOption,
    check_address_space,
    fail,
    report_warnings,
    stops_between_campaigns,
)
from dropsim.cli._options import (
    CampaignOptions,
    JobsOption,
    ScenarioArgument,
    StrictOption,
    exit_codes,
    root_seed_of,
    seed_option,
)

if TYPE_CHECKING:
    from dropsim.summaries import BudgetRow


def _report_variant(done: int, total: int, row: BudgetRow) -> None:
    print(
        f"[{done}/{total}] {row.label}: CEP {row.cep_m:.2f} m, {row.n_failed} failed "
        f"({row.wall_time_s:.1f} s)",
        file=sys.stderr,
        flush=True,
    )


_DropsOption = Annotated[
    int | None,
    typer.Option("--drops", help="Drops of each variant (default: the scenario's campaign.drops)."),
]

_SeedOption = Annotated[int | None, seed_option("every variant")]

_OutOption = Annotated[
    Path | None,
    typer.Option(
        "--out",
        help="Parent of the variants' directories (default: results/<scenario>/budget/).",
    ),
]

_ResumeOption = Annotated[
    bool, typer.Option("--resume", help="Continue an interrupted budget in the directory.")
]


def budget(
    scenario: ScenarioArgument,
    drops: _DropsOption = None,
    seed: _SeedOption = None,
    jobs: JobsOption = -1,
    engine: EngineOption = "auto",
    out: _OutOption = None,
    resume: _ResumeOption = False,
    strict: StrictOption = False,
    plugin: PluginOption = None,
) -> None:
    """Error budget: the guidance residual (no error), each source alone, each removed, all.

    Only the sources the scenario disperses are varied: the release, the wind magnitude W,
    its direction, the ground-wind increment WF, the parafoil mass, each part of the Table 1
    sensor errors (GPS bias, GPS noise, altimeter, heading, attitude, velocity, body rates)
    and the gusts. Each source is reported as its CEP alone and as the increment over the
    residual. Every variant flies the same drops (same root seed): a source's draws are the
    same wherever it is on. A source that is off has its dispersion fixed at its mean (or
    zero sensor errors).
    """
    if drops is not None and not 1 <= drops <= MAX_DROPS:
        fail(f"--drops: expected an integer 1 to {MAX_DROPS} (10^8), got {drops}")
    if seed is not None and not 0 <= seed <= MAX_ROOT_SEED:
        fail(f"--seed: expected 0 <= seed <= 2**63 - 1, got {seed}")
    options = CampaignOptions(jobs=jobs, resume=resume, engine=engine)
    from dropsim.campaign.budget import run_budget
    from dropsim.io.scenario_reader import load_scenario

    with exit_codes():
        sc = load_scenario(scenario, plugins=plugin or ())
    report_warnings(scenario, sc, strict=strict)
    check_address_space("budget")
    out_dir = Path("results") / sc.name / "budget" if out is None else out
    with exit_codes(), stops_between_campaigns("budget", out_dir):
        result = run_budget(
            sc,
            n_drops=sc.campaign.n_drops if drops is None else drops,
            root_seed=root_seed_of(seed, sc.campaign.root_seed),
            jobs=options.jobs,
            engine=options.engine,
            out_dir=out_dir,
            resume=options.resume,
            on_variant=_report_variant,
        )
    for line in result.lines():
        print(line)
    print(f"wall time: {result.wall_time_s:.1f} s  campaigns: {result.out_dir}/<variant>/")
