"""``dropsim tune``: search guidance values by Monte Carlo with common random numbers."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dropsim.cli._common import (
    MAX_ROOT_SEED,
    BackendOption,
    EngineOption,
    PluginOption,
    SchedulerOption,
    fail,
    report_warnings,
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
    from dropsim.campaign.tune import TuneDesign
    from dropsim.campaign.tune_records import TrialRecord, TuneResult

_DropsOption = Annotated[int, typer.Option("--drops", help="Drops per trial (the same drops).")]
_TrialsOption = Annotated[int, typer.Option("--trials", help="Trials (trial 0: the defaults).")]

_ParamsOption = Annotated[
    str | None,
    typer.Option(
        "--params",
        help="Comma-separated guidance keys to tune, each KEY or KEY=LOW:HIGH (default: "
        "away_distance_m,cycle_distance_m,turn_radius_m,approach_time_s, bounds from the "
        "vehicle and the release; docs/guide/tune.md).",
        show_default=False,
    ),
]

_ObjectiveOption = Annotated[
    str,
    typer.Option(
        "--objective",
        help="cep (minimise the CEP) or p_within:R (maximise the share within R m); a "
        "drop that did not land counts as a miss beyond any radius.",
    ),
]

_FreshDropsOption = Annotated[
    int,
    typer.Option(
        "--fresh-drops", help="Drops of the fresh-seed check of the best values (paired)."
    ),
]

_SeedOption = Annotated[int | None, seed_option("the trials' drops")]

_SamplerSeedOption = Annotated[int, typer.Option("--sampler-seed", help="Seed of the TPE sampler.")]

_OutOption = Annotated[Path | None, out_option("<scenario name>_tune")]

_ResumeOption = Annotated[bool, resume_option("search")]

_QuietOption = Annotated[
    bool, typer.Option("--quiet", "-q", help="No notices or progress; the results only.")
]


def tune(
    scenario: ScenarioArgument,
    params: _ParamsOption = None,
    objective: _ObjectiveOption = "cep",
    drops: _DropsOption = 100,
    trials: _TrialsOption = 40,
    fresh_drops: _FreshDropsOption = 1000,
    seed: _SeedOption = None,
    sampler_seed: _SamplerSeedOption = 0,
    jobs: JobsOption = -1,
    out: _OutOption = None,
    backend: BackendOption = "loky",
    scheduler: SchedulerOption = None,
    engine: EngineOption = "auto",
    resume: _ResumeOption = False,
    quiet: _QuietOption = False,
    strict: StrictOption = False,
    plugin: PluginOption = None,
) -> None:
    """Search guidance values for the lowest CEP (or the highest share within a radius), one
    campaign of the same drops per trial, and check the best on fresh drops.

    Every trial flies the same root seed and drop ids (common random numbers), so trials
    differ by their guidance alone. The search is Optuna's TPE, seeded; every trial is a row
    of OUT/trials.parquet, and a stopped search continues with --resume. Prints the best
    values as a guidance: section, its objective with a bootstrap interval, and its paired
    improvement over the scenario's own values on drops of another root seed.
    """
    from dropsim.campaign import tune as _tune
    from dropsim.campaign import tune_report as _report

    _check_counts(drops=drops, trials=trials, fresh_drops=fresh_drops)
    _check_seeds(seed=seed, sampler_seed=sampler_seed)
    options = CampaignOptions(
        jobs=jobs, backend=backend, scheduler=scheduler, resume=resume, quiet=quiet, engine=engine
    )
    with exit_codes():
        goal = _tune.parse_objective(objective)
        design = _tune.load_tune(
            scenario, params=_tune.parse_params(params), objective=goal, plugins=plugin or ()
        )
        report_warnings(scenario, design.base, strict=strict)
    base = design.base
    search = _Search(
        design=design,
        trials=trials,
        drops=drops,
        fresh_drops=fresh_drops,
        root_seed=root_seed_of(seed, base.campaign.root_seed),
        sampler_seed=sampler_seed,
        out_dir=out_dir_of(out, f"{base.name}_tune"),
    )
    show = Display(quiet)
    result = search.run(options, show)
    print(_report.result_text(result, goal, n_drops=drops, name=base.name), end="")
    show.line(_report.run_line(result))


@dataclass(frozen=True, kw_only=True)
class _Search:
    """The search the arguments ask for."""

    design: TuneDesign
    trials: int
    drops: int
    fresh_drops: int
    root_seed: int
    sampler_seed: int
    out_dir: Path

    def run(self, options: CampaignOptions, show: Display) -> TuneResult:
        """Say what the search is, run it (a line per trial) and return its result."""
        from dropsim.campaign import tune as _tune
        from dropsim.campaign import tune_report as _report

        goal = self.design.objective
        show.lines(
            _report.design_lines(
                self.design,
                n_trials=self.trials,
                n_drops=self.drops,
                root_seed=self.root_seed,
                sampler_seed=self.sampler_seed,
                out_dir=self.out_dir,
            )
        )
        width = len(str(self.trials - 1))

        def done(t: TrialRecord, flown_now: bool) -> None:
            show.progress(_report.trial_line(t, goal, width=width, flown_now=flown_now))

        stopped = f"tune stopped in {self.out_dir}: {{exc}}; the finished trials are kept"
        with exit_codes(interrupted=stopped):
            result = _tune.run_tune(
                self.design,
                n_drops=self.drops,
                n_trials=self.trials,
                root_seed=self.root_seed,
                sampler_seed=self.sampler_seed,
                fresh_drops=self.fresh_drops,
                out_dir=self.out_dir,
                on_trial=done,
                on_warning=warn,
                **options.keywords(),
            )
        return result


def _check_counts(*, drops: int, trials: int, fresh_drops: int) -> None:
    """One-line errors (exit 2) for --drops, --trials and --fresh-drops."""
    for name, value, least in (("--drops", drops, 2), ("--trials", trials, 1),
                               ("--fresh-drops", fresh_drops, 2)):  # fmt: skip
        if value < least:
            fail(f"{name}: expected an integer >= {least}, got {value}")


def _check_seeds(*, seed: int | None, sampler_seed: int) -> None:
    """One-line errors (exit 2) for --seed and --sampler-seed."""
    for flag, given in (("--seed", seed), ("--sampler-seed", sampler_seed)):
        if given is not None and not 0 <= given <= MAX_ROOT_SEED:
            fail(f"{flag}: expected an integer 0 to 2**63 - 1, got {given}")
