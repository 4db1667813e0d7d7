"""``dropsim tune``: search guidance values by Monte Carlo with common random numbers."""

from __future__ import annotations

import math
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
    check_parallel,
    fail,
    report_warnings,
    warn,
)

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

_SeedOption = Annotated[
    int | None,
    typer.Option("--seed", help="Root seed of the trials' drops (default: campaign.seed)."),
]

_SamplerSeedOption = Annotated[int, typer.Option("--sampler-seed", help="Seed of the TPE sampler.")]

_JobsOption = Annotated[
    int, typer.Option("--jobs", "-j", help="Worker processes; -1 uses every core.")
]

_OutOption = Annotated[
    Path | None,
    typer.Option("--out", help="Output directory (default: results/<scenario name>_tune/)."),
]

_ResumeOption = Annotated[
    bool, typer.Option("--resume", help="Continue the search in the output directory.")
]

_QuietOption = Annotated[
    bool, typer.Option("--quiet", "-q", help="No notices or progress; the results only.")
]


def tune(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file.", show_default=False)],
    params: _ParamsOption = None,
    objective: _ObjectiveOption = "cep",
    drops: Annotated[int, typer.Option("--drops", help="Drops per trial (the same drops).")] = (
        100
    ),
    trials: Annotated[int, typer.Option("--trials", help="Trials (trial 0: the defaults).")] = 40,
    fresh_drops: _FreshDropsOption = 1000,
    seed: _SeedOption = None,
    sampler_seed: _SamplerSeedOption = 0,
    jobs: _JobsOption = -1,
    out: _OutOption = None,
    backend: BackendOption = "loky",
    scheduler: SchedulerOption = None,
    resume: _ResumeOption = False,
    quiet: _QuietOption = False,
    strict: Annotated[bool, typer.Option("--strict", help=STRICT_HELP)] = False,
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

    for name, value, least in (("--drops", drops, 2), ("--trials", trials, 1),
                               ("--fresh-drops", fresh_drops, 2)):  # fmt: skip
        if value < least:
            fail(f"{name}: expected an integer >= {least}, got {value}")
    for flag, given in (("--seed", seed), ("--sampler-seed", sampler_seed)):
        if given is not None and not 0 <= given <= 2**63 - 1:
            fail(f"{flag}: expected an integer 0 to 2**63 - 1, got {given}")
    check_parallel(jobs, backend, scheduler)

    from dropsim.campaign.runner import CampaignError, CampaignInterrupted, CampaignOutputError
    from dropsim.io.results import OutputError, ResultsError
    from dropsim.io.scenario_yaml import ScenarioError

    try:
        goal = _tune.parse_objective(objective)
        design = _tune.load_tune(
            scenario, params=_tune.parse_params(params), objective=goal, plugins=plugin or ()
        )
        report_warnings(scenario, design.base, strict=strict)
    except (_tune.TuneError, ScenarioError) as exc:
        fail(str(exc))
    base = design.base
    root_seed = base.campaign.root_seed if seed is None else seed
    out_dir = Path("results") / f"{base.name}_tune" if out is None else out
    width = len(str(trials - 1))
    if not quiet:
        print(
            f"tune: {trials} trials x {drops} drops, root seed {root_seed}, objective "
            f"{goal.label}, TPE sampler seed {sampler_seed}, into {out_dir}"
        )
        for p in design.params:
            print(
                f"  {p.key}: {p.low:g} to {p.high:g} ({p.bounds_from}); the scenario's: "
                f"{p.default:.4g}"
            )

    def done(t: _tune.TrialRecord, flown_now: bool) -> None:
        if quiet:
            return
        values = ", ".join(f"{k} {v:g}" for k, v in t.values.items())
        tag = " (the scenario's values)" if t.is_defaults else ""
        failed = f", {t.n_failed} failed" if t.n_failed else ""
        found = "" if flown_now else " [on disk]"
        print(
            f"trial {t.trial:>{width}}: {values}: {goal.label} "
            f"{goal.format(t.objective)}{failed}{tag}{found}",
            flush=True,
        )

    try:
        result = _tune.run_tune(
            design,
            n_drops=drops,
            n_trials=trials,
            root_seed=root_seed,
            sampler_seed=sampler_seed,
            fresh_drops=fresh_drops,
            jobs=jobs,
            out_dir=out_dir,
            backend=backend,
            scheduler=scheduler,
            resume=resume,
            on_trial=done,
            on_warning=warn,
        )
    except _tune.TuneError as exc:
        fail(str(exc))
    except (CampaignOutputError, OutputError) as exc:
        fail(str(exc), EXIT_OUTPUT_ERROR)
    except CampaignInterrupted as exc:
        print(
            f"dropsim: tune stopped in {out_dir}: {exc}; the finished trials are kept",
            file=sys.stderr,
        )
        raise typer.Exit(EXIT_INTERRUPTED) from None
    except (CampaignError, ResultsError) as exc:
        fail(str(exc))

    best, f = result.best, result.fresh

    digits = 2 if goal.kind == "cep" else 3

    def ci(v: tuple[float, float], sign: bool = False) -> str:
        fmt = f"{'+' if sign else ''}.{digits}f"
        return f"{100 * _tune.CI_LEVEL:g} % CI {v[0]:{fmt}} to {v[1]:{fmt}}"

    for note in result.notes:
        print(f"{base.name}: {note}")
    print(
        f"best: trial {best.trial} of {len(result.trials)}"
        + (" (the scenario's own values)" if best.is_defaults else "")
        + f"; {goal.label} {goal.format(best.objective)} "
        f"({ci((best.objective_ci_low, best.objective_ci_high))}) on the {drops} tuning drops"
    )
    print(result.section, end="")
    unit = goal.unit
    print(
        f"fresh drops (root seed {f.root_seed}, {f.n_drops} drops, paired): {goal.label} "
        f"defaults {goal.format(f.defaults)} ({ci(f.defaults_ci)}), tuned "
        f"{goal.format(f.tuned)} ({ci(f.tuned_ci)})"
    )
    diff = f"{f.difference:+.{digits}f}{unit}"
    line = f"tuned - defaults: {diff} ({ci(f.difference_ci, sign=True)}, paired bootstrap)"
    if math.isfinite(f.ratio):
        line += (
            f"; CEP(defaults) / CEP(tuned) {f.ratio:.3f} "
            f"({100 * _tune.CI_LEVEL:g} % CI {f.ratio_ci[0]:.3f} to {f.ratio_ci[1]:.3f})"
        )
    print(line)
    print(f"verdict: {f.verdict(goal)}")
    if not quiet:
        print(
            f"drops flown now: {result.n_run}; wall time {result.wall_time_s:.1f} s; trials: "
            f"{result.table_path}; guidance section: {result.guidance_path}"
        )
