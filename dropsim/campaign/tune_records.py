"""The records of ``dropsim tune``: a trial, the fresh-drop check of the best values against
the defaults, the progress of a search and its outcome (see :mod:`dropsim.campaign.tune`)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.runner import Progress
from dropsim.campaign.stats import bootstrap_rng
from dropsim.campaign.tune_objective import Objective, _bootstrap


@dataclass(frozen=True, kw_only=True)
class TrialRecord:
    """One finished trial (a row of the trials table).

    Attributes
    ----------
    trial : int
    values : dict
        The tuned keys' values flown.
    is_defaults : bool
        The scenario's own values (trial 0, when inside the bounds).
    objective, objective_ci_low, objective_ci_high : float
        The objective of its drops and its bootstrap interval.
    cep_m : float
        Median radial miss, failed drops counted beyond any radius [m].
    n_landed, n_failed : int
    """

    trial: int
    values: dict[str, float | int]
    is_defaults: bool
    objective: float
    objective_ci_low: float
    objective_ci_high: float
    cep_m: float
    n_landed: int
    n_failed: int

    def row(self) -> dict[str, Any]:
        return {
            "trial": self.trial,
            **self.values,
            "is_defaults": self.is_defaults,
            "objective": self.objective,
            "objective_ci_low": self.objective_ci_low,
            "objective_ci_high": self.objective_ci_high,
            "cep_m": self.cep_m,
            "n_landed": self.n_landed,
            "n_failed": self.n_failed,
        }


@dataclass(frozen=True, kw_only=True)
class FreshCheck:
    """The tuned values against the defaults on fresh drops (tuned minus defaults).

    Attributes
    ----------
    root_seed : int
        The fresh root seed.
    n_drops : int
        Drops of each campaign (the same drop ids: paired).
    defaults, tuned : float
        The objective of each on those drops.
    defaults_ci, tuned_ci : (float, float)
        Their bootstrap intervals.
    difference, difference_ci : float, (float, float)
        tuned - defaults and its paired bootstrap interval (drop ids resampled jointly).
    ratio, ratio_ci : float, (float, float)
        For the CEP: defaults / tuned (above 1: the tuned values are better) and its paired
        interval; NaN for ``p_within``.
    """

    root_seed: int
    n_drops: int
    defaults: float
    tuned: float
    defaults_ci: tuple[float, float]
    tuned_ci: tuple[float, float]
    difference: float
    difference_ci: tuple[float, float]
    ratio: float = math.nan
    ratio_ci: tuple[float, float] = (math.nan, math.nan)

    def verdict(self, objective: Objective) -> str:
        """One sentence: whether the paired interval shows the tuned values better, worse, or
        neither, on the fresh drops."""
        low, high = self.difference_ci
        better, worse = (high < 0, low > 0) if objective.minimize else (low > 0, high < 0)
        if self.difference == 0.0 and low == high == 0.0:
            return "the tuned values are the defaults: no difference"
        if better:
            return "the tuned values are better than the defaults on the fresh drops"
        if worse:
            return (
                "the tuned values are WORSE than the defaults on the fresh drops: the search "
                "fitted its drops; keep the defaults, or tune with more drops"
            )
        return (
            "on the fresh drops the tuned values are not shown better than the defaults (the "
            "interval holds 0)"
        )


def fresh_check(
    objective: Objective, miss_defaults: NDArray[np.float64], miss_tuned: NDArray[np.float64],
    root_seed: int,
) -> FreshCheck:  # fmt: skip
    """Paired comparison of two campaigns of the same drops (misses by drop id)."""
    n = miss_defaults.size
    if miss_tuned.size != n:
        raise ValueError("miss_tuned: expected the same drops as miss_defaults")
    d, t = objective.value(miss_defaults), objective.value(miss_tuned)

    def ci(f: Callable[[NDArray[np.int64]], NDArray[np.float64]]) -> tuple[float, float]:
        return _bootstrap(f, n, bootstrap_rng(root_seed))  # the same resamples for every one

    ov = objective.values
    out = FreshCheck(
        root_seed=root_seed,
        n_drops=n,
        defaults=d,
        tuned=t,
        defaults_ci=ci(lambda i: ov(miss_defaults[i])),
        tuned_ci=ci(lambda i: ov(miss_tuned[i])),
        difference=t - d,
        difference_ci=ci(lambda i: ov(miss_tuned[i]) - ov(miss_defaults[i])),
    )
    if objective.kind == "cep":
        with np.errstate(divide="ignore", invalid="ignore"):
            out = dataclasses.replace(
                out,
                ratio=d / t if t > 0 else math.nan,
                ratio_ci=ci(lambda i: ov(miss_defaults[i]) / ov(miss_tuned[i])),
            )
    return out


@dataclass(frozen=True, kw_only=True)
class TrialProgress:
    """What a running search reports: the campaign it is flying and that campaign's progress.

    Attributes
    ----------
    what : str
        ``"trial 3"``, ``"fresh defaults"`` or ``"fresh tuned"``.
    n_trials : int
    progress : Progress
    """

    what: str
    n_trials: int
    progress: Progress


@dataclass(frozen=True, kw_only=True)
class TuneResult:
    """Outcome of :func:`run_tune`.

    Attributes
    ----------
    out_dir, table_path, guidance_path : Path
        The folder, the trials table and the tuned ``guidance:`` section (YAML).
    trials : tuple of TrialRecord
        Every trial, in order.
    best : TrialRecord
        The best trial on the tuning drops (the first of equals).
    section : str
        The best values as a ready ``guidance:`` section (YAML).
    fresh : FreshCheck
    n_run : int
        Drops flown by this invocation.
    wall_time_s : float
    notes : tuple of str
        What the search did that the user should know (defaults outside the bounds).
    """

    out_dir: Path
    table_path: Path
    guidance_path: Path
    trials: tuple[TrialRecord, ...]
    best: TrialRecord
    section: str
    fresh: FreshCheck
    n_run: int
    wall_time_s: float
    notes: tuple[str, ...] = ()
