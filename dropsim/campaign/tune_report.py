"""The lines ``dropsim tune`` prints: what the search is, each trial, and the outcome with
its fresh-drop check (see :mod:`dropsim.campaign.tune`)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

from dropsim.campaign.tune_objective import CI_LEVEL, Objective

if TYPE_CHECKING:
    from dropsim.campaign.tune import TuneDesign
    from dropsim.campaign.tune_records import TrialRecord, TuneResult


def design_lines(
    design: TuneDesign,
    *,
    n_trials: int,
    n_drops: int,
    root_seed: int,
    sampler_seed: int,
    out_dir: Path,
) -> list[str]:
    """What the search is about to do: trials, drops, seeds, objective, the space."""
    lines = [
        f"tune: {n_trials} trials x {n_drops} drops, root seed {root_seed}, objective "
        f"{design.objective.label}, TPE sampler seed {sampler_seed}, into {out_dir}"
    ]
    lines += [
        f"  {p.key}: {p.low:g} to {p.high:g} ({p.bounds_from}); the scenario's: {p.default:.4g}"
        for p in design.params
    ]
    return lines


def trial_line(t: TrialRecord, goal: Objective, *, width: int, flown_now: bool) -> str:
    """One finished trial: its values and objective (``width``: digits of the trial ids)."""
    values = ", ".join(f"{k} {v:g}" for k, v in t.values.items())
    tag = " (the scenario's values)" if t.is_defaults else ""
    failed = f", {t.n_failed} failed" if t.n_failed else ""
    found = "" if flown_now else " [on disk]"
    return (
        f"trial {t.trial:>{width}}: {values}: {goal.label} "
        f"{goal.format(t.objective)}{failed}{tag}{found}"
    )


def _ci(goal: Objective, v: tuple[float, float], sign: bool = False) -> str:
    digits = 2 if goal.kind == "cep" else 3
    fmt = f"{'+' if sign else ''}.{digits}f"
    return f"{100 * CI_LEVEL:g} % CI {v[0]:{fmt}} to {v[1]:{fmt}}"


def result_text(result: TuneResult, goal: Objective, *, n_drops: int, name: str) -> str:
    """The outcome: the notes, the best trial, its ``guidance:`` section, the fresh-drop
    check of it against the defaults and the verdict (one string, lines ending in newline).
    """
    best, f = result.best, result.fresh
    lines = [f"{name}: {note}" for note in result.notes]
    lines.append(
        f"best: trial {best.trial} of {len(result.trials)}"
        + (" (the scenario's own values)" if best.is_defaults else "")
        + f"; {goal.label} {goal.format(best.objective)} "
        f"({_ci(goal, (best.objective_ci_low, best.objective_ci_high))}) on the {n_drops} "
        "tuning drops"
    )
    text = "".join(line + "\n" for line in lines) + result.section
    lines = [
        f"fresh drops (root seed {f.root_seed}, {f.n_drops} drops, paired): {goal.label} "
        f"defaults {goal.format(f.defaults)} ({_ci(goal, f.defaults_ci)}), tuned "
        f"{goal.format(f.tuned)} ({_ci(goal, f.tuned_ci)})"
    ]
    digits = 2 if goal.kind == "cep" else 3
    diff = f"{f.difference:+.{digits}f}{goal.unit}"
    line = f"tuned - defaults: {diff} ({_ci(goal, f.difference_ci, sign=True)}, paired bootstrap)"
    if math.isfinite(f.ratio):
        line += (
            f"; CEP(defaults) / CEP(tuned) {f.ratio:.3f} "
            f"({100 * CI_LEVEL:g} % CI {f.ratio_ci[0]:.3f} to {f.ratio_ci[1]:.3f})"
        )
    lines += [line, f"verdict: {f.verdict(goal)}"]
    return text + "".join(line + "\n" for line in lines)


def run_line(result: TuneResult) -> str:
    """Drops flown by this invocation, wall time and where the results are."""
    return (
        f"drops flown now: {result.n_run}; wall time {result.wall_time_s:.1f} s; trials: "
        f"{result.table_path}; guidance section: {result.guidance_path}"
    )
