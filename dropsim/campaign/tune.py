"""Tune guidance parameters by Monte Carlo with common random numbers (``dropsim tune``).

A *trial* is one set of values of the tuned ``guidance`` keys, flown as an ordinary campaign
(:func:`dropsim.campaign.runner.run_campaign`) of the same drops: every trial has the same root
seed and drop ids, so drop ``i`` meets the same release, wind and sensor errors in every trial
and only the guidance differs (common random numbers, as in ``dropsim sweep``). The trial's
objective is the CEP of its drops or the share within a radius; a drop that did not land counts
as a miss beyond any radius (unlike the dispersion statistics, which leave failures out: a
tuner that left them out would be rewarded for values that make the hard drops fail).

The search is Optuna's TPE sampler, seeded, asked and told one trial at a time. TPE is built
for a small budget of expensive, noisy evaluations (tens of trials of hundreds of drops each),
where a population method such as differential evolution would spend its whole budget on its
first generation. Trial 0 is the scenario's own values (when inside the bounds), so the table
holds the defaults' objective on the tuning drops.

The folder ``OUT`` is locked while the search runs. ``OUT/tune.json`` records what the search
is (the scenario file's text, the search space, the objective, the drops and the root seed,
the sampler and its seed). Every finished trial is a row of ``OUT/trials.parquet``, rewritten
atomically after each trial, and each trial's drops are the campaign ``OUT/trials/tNNNN/``.
A search resumed in the folder must be the same search: the recorded trials are replayed into
a new sampler with the same seed (which then asks for the very same values: the sampler is a
pure function of its seed and the trials told to it), the trial that was running resumes its
campaign, and the search goes on. So a search stopped at any point (Ctrl-C, ``kill -9``) and
resumed writes the same table as one never stopped, and a finished search resumed with more
trials equals a longer search.

The best trial's values are then checked on *fresh* drops: the scenario's defaults and the
tuned values each fly ``fresh_drops`` drops of another root seed (derived from the tuning
seed, :func:`fresh_root_seed`), and the paired difference of the objective, with its paired
bootstrap interval, says whether the improvement holds on drops the search never saw.
See ``docs/guide/tune.md``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
import typing
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml
from numpy.typing import NDArray

from dropsim._version import __version__
from dropsim.campaign.drops import check_engine
from dropsim.campaign.runner import (
    CampaignSummary,
    Progress,
    run_campaign,
    shared_dask_scheduler,
)
from dropsim.campaign.tune_objective import CI_LEVEL as CI_LEVEL
from dropsim.campaign.tune_objective import N_BOOTSTRAP as N_BOOTSTRAP
from dropsim.campaign.tune_objective import Objective as Objective
from dropsim.campaign.tune_objective import TuneError as TuneError
from dropsim.campaign.tune_objective import _median_counting_failures
from dropsim.campaign.tune_objective import misses as misses
from dropsim.campaign.tune_objective import objective_ci as objective_ci
from dropsim.campaign.tune_objective import parse_objective as parse_objective
from dropsim.campaign.tune_records import FreshCheck as FreshCheck
from dropsim.campaign.tune_records import TrialProgress as TrialProgress
from dropsim.campaign.tune_records import TrialRecord as TrialRecord
from dropsim.campaign.tune_records import TuneResult as TuneResult
from dropsim.campaign.tune_records import fresh_check as fresh_check
from dropsim.io.atomic import ResultsError, atomic_write, lock_folder
from dropsim.io.campaign_folder import (
    check_folder_manifest,
    read_described_table,
    scenario_sha256,
    write_described_table,
)
from dropsim.io.impacts_table import read_impacts
from dropsim.scenario import MAX_ROOT_SEED, Scenario

__all__ = [
    "DEFAULT_DROPS",
    "DEFAULT_FRESH_DROPS",
    "DEFAULT_PARAMS",
    "DEFAULT_TRIALS",
    "FreshCheck",
    "Objective",
    "TrialProgress",
    "TrialRecord",
    "TuneDesign",
    "TuneError",
    "TuneMismatchError",
    "TuneResult",
    "TunedParam",
    "fresh_check",
    "fresh_root_seed",
    "load_tune",
    "misses",
    "objective_ci",
    "parse_objective",
    "parse_params",
    "read_trials",
    "run_tune",
    "tune_description",
]

#: The keys tuned when ``--params`` is not given: the pattern's geometry.
DEFAULT_PARAMS = ("away_distance_m", "cycle_distance_m", "turn_radius_m", "approach_time_s")
#: Default drops per trial, trials, and drops of each fresh-seed campaign (the benchmark's
#: settings, benchmarks/tune.py).
DEFAULT_DROPS = 100
DEFAULT_TRIALS = 40
DEFAULT_FRESH_DROPS = 1000
#: Default seed of the sampler.
DEFAULT_SAMPLER_SEED = 0
#: Trials drawn at random (uniformly in the box) before TPE models the results.
N_STARTUP_TRIALS = 10
#: Significant digits of a tried value, counted on its bound's width (a 1,400 m wide range
#: is tried to the metre): the values tried are the values printed, exactly.
RESOLUTION_DIGITS = 4

#: Bounds of the pattern's keys, as shares of the still-air glide range from the release
#: (release height above the target x trim glide ratio; the paper's 450 m and 125 m are 0.34
#: and 0.094 of its 700 m x 1.9).
AWAY_RANGE_SHARES = (0.05, 0.6)
CYCLE_RANGE_SHARES = (0.02, 0.25)
#: Brake fractions of the steady turns whose radii bound ``turn_radius_m`` (the tighter turn
#: first: a planned turn tighter than the vehicle's turn at 0.8 brake cannot be flown).
TURN_BRAKE_FRACTIONS = (0.8, 0.1)
#: Bounds of ``approach_time_s`` in units of the time to fly one turn radius R / Vh at trim,
#: R of the turn at :data:`APPROACH_BRAKE_FRACTION` (the paper: 7.5 s = 1.3 R / Vh).
APPROACH_RADIUS_TIMES = (0.25, 4.0)
APPROACH_BRAKE_FRACTION = 0.36
#: Bounds of any other numeric key: these multiples of the scenario's value.
OTHER_KEY_FACTORS = (0.5, 2.0)

#: Files and folders of a tune folder.
TRIALS_TABLE = "trials.parquet"
TUNE_MANIFEST = "tune.json"
TUNED_GUIDANCE = "guidance.yaml"
TRIALS_DIR = "trials"
FRESH_DIR = "fresh"
#: Key of the search's description (JSON) in the trials table's metadata.
TUNE_METADATA_KEY = "dropsim.tune"
_FORMAT = "dropsim-tune/1"
#: Entropy word of the fresh root seed ("FRSH"), apart from every drop's and the bootstrap's.
_FRESH_WORD = 0x46525348
_SAMPLER = "optuna.samplers.TPESampler"


class TuneMismatchError(ResultsError):
    """The output folder holds another search, or trials that do not replay."""


# -- the search space ----------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class TunedParam:
    """One tuned ``guidance`` key.

    Attributes
    ----------
    key : str
        Its key under ``guidance`` (``away_distance_m``; ``idvd.k_psi`` for a nested one), in
        the key's own unit (degrees for a ``_deg`` key).
    low, high : float
        The bounds, low < high (integers for an integer key).
    integer : bool
        An integer key (``n_updates``).
    default : float
        The scenario's own value (set in the file or derived from the vehicle).
    decimals : int
        Decimals of a tried value (:data:`RESOLUTION_DIGITS` on the width).
    bounds_from : str
        Where the bounds come from: ``"--params"`` or the rule, with its numbers.
    """

    key: str
    low: float
    high: float
    integer: bool
    default: float
    decimals: int
    bounds_from: str

    def round(self, value: float) -> float | int:
        """A tried value as it is flown and printed (rounded, within the bounds)."""
        if self.integer:
            return min(max(round(value), int(self.low)), int(self.high))
        rounded = round(float(value), self.decimals) + 0.0  # no -0.0
        return min(max(rounded, self.low), self.high)

    def describe(self) -> dict[str, Any]:
        return {"key": self.key, "low": self.low, "high": self.high, "integer": self.integer}


def _numeric_keys(cls: type, prefix: str = "") -> dict[str, tuple[tuple[str, ...], float, bool]]:
    """The numeric YAML keys of a guidance law's parameter dataclass: key -> (attribute path,
    factor from the key's unit to the field's, integer)."""
    from dropsim.io.fields import yaml_name as _yaml_name

    out: dict[str, tuple[tuple[str, ...], float, bool]] = {}
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        hint = hints[f.name]
        name, factor = _yaml_name(f.name)
        if hint is float or hint is int:
            out[prefix + name] = ((f.name,), factor, hint is int)
        elif isinstance(hint, type) and dataclasses.is_dataclass(hint):
            for k, (path, fac, integer) in _numeric_keys(hint, f"{prefix}{name}.").items():
                out[k] = ((f.name, *path), fac, integer)
    return out


def parse_params(text: str | None) -> list[tuple[str, tuple[float, float] | None]]:
    """``KEY,KEY=LOW:HIGH,...`` (the command line's ``--params``) as (key, bounds or None).

    Parameters
    ----------
    text : str or None
        The option's value; None for no option.

    Raises
    ------
    TuneError
        An empty item, a repeated key, bounds that are not LOW:HIGH numbers.
    """
    if text is None:
        return [(k, None) for k in DEFAULT_PARAMS]
    out: list[tuple[str, tuple[float, float] | None]] = []
    for item in str(text).split(","):
        key, sep, spec = item.strip().partition("=")
        key = key.strip().removeprefix("guidance.")
        if not key:
            raise TuneError(f"--params: expected KEY or KEY=LOW:HIGH items, got {text!r}")
        if any(k == key for k, _ in out):
            raise TuneError(f"--params: {key} is given twice")
        bounds = None
        if sep:
            low, colon, high = spec.partition(":")
            try:
                lo, hi = float(low), float(high)
            except ValueError:
                lo = hi = math.nan
            if not colon or not (math.isfinite(lo) and math.isfinite(hi)):
                raise TuneError(
                    f"--params: {key}: expected bounds LOW:HIGH (numbers), got {spec!r}"
                )
            if not lo < hi:
                raise TuneError(f"--params: {key}: expected LOW < HIGH, got {spec!r}")
            bounds = (lo, hi)
        out.append((key, bounds))
    return out


def _decimals(width: float) -> int:
    return max(0, RESOLUTION_DIGITS - 1 - math.floor(math.log10(width)))


#: A rule's bound that would leave out the scenario's own value is moved past it by this
#: factor, so that the defaults are a point of the search (trial 0) and not on its edge.
DEFAULT_MARGIN_FACTOR = 1.5


def _holding_the_default(
    low: float, high: float, rule: str, default: float
) -> tuple[float, float, str]:
    """The rule's bounds widened, where needed, to hold the scenario's own value."""
    if not (math.isfinite(default) and default > 0) or low <= default <= high:
        return low, high, rule
    low, high = (
        min(low, default / DEFAULT_MARGIN_FACTOR),
        max(high, default * DEFAULT_MARGIN_FACTOR),
    )
    return low, high, f"{rule}, widened to hold the scenario's value {default:.4g}"


def _rule_bounds(key: str, default: float, base: Scenario) -> tuple[float, float, str]:
    """The bounds of a key the user gave none for, and the rule that made them."""
    from dropsim.truth.trim import steady_turn, trim

    parafoil = base.nominal.parafoil
    height_m = base.nominal.release_altitude_m
    glide = trim(parafoil)
    range_m = height_m * float(glide.glide_ratio)
    if key in ("away_distance_m", "cycle_distance_m"):
        shares = AWAY_RANGE_SHARES if key == "away_distance_m" else CYCLE_RANGE_SHARES
        return (
            shares[0] * range_m,
            shares[1] * range_m,
            f"{shares[0]:g}-{shares[1]:g} of the still-air glide range {range_m:.0f} m "
            f"({height_m:.0f} m x glide ratio {glide.glide_ratio:.2f})",
        )
    if key == "turn_radius_m":
        tight, wide = (float(steady_turn(parafoil, b).radius_m) for b in TURN_BRAKE_FRACTIONS)
        return (
            tight,
            wide,
            f"the vehicle's steady turns at {TURN_BRAKE_FRACTIONS[0]:g} and "
            f"{TURN_BRAKE_FRACTIONS[1]:g} of full brake",
        )
    if key == "approach_time_s":
        radius = float(steady_turn(parafoil, APPROACH_BRAKE_FRACTION).radius_m)
        unit_s = radius / float(glide.Vh_mps)
        a, b = APPROACH_RADIUS_TIMES
        return (
            a * unit_s,
            b * unit_s,
            f"{a:g}-{b:g} x R / Vh = {unit_s:.2f} s (R {radius:.1f} m, the turn at "
            f"{APPROACH_BRAKE_FRACTION:g} brake; Vh {glide.Vh_mps:.2f} m/s)",
        )
    a, b = OTHER_KEY_FACTORS
    if not (math.isfinite(default) and default > 0):
        raise TuneError(
            f"--params: {key}: the scenario's value is {default:g}, so no bounds follow from "
            f"it; give them as {key}=LOW:HIGH"
        )
    return a * default, b * default, f"{a:g}-{b:g} x the scenario's value {default:g}"


# -- the design ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class TuneDesign:
    """A scenario file, the guidance keys tuned and the objective.

    Use :func:`load_tune`; :meth:`scenario` gives the scenario of one set of values.

    Attributes
    ----------
    path : Path
    text : str
        The file's text.
    data : dict
        Its parsed document (never modified).
    base : Scenario
        The scenario as the file gives it (its guidance values are the *defaults*).
    params : tuple of TunedParam
    objective : Objective
    plugins : tuple of str
    """

    path: Path
    text: str
    data: dict[str, Any]
    base: Scenario
    params: tuple[TunedParam, ...]
    objective: Objective
    plugins: tuple[str, ...] = ()
    _built: dict[tuple[Any, ...], Scenario] = field(default_factory=dict, compare=False, repr=False)

    @property
    def defaults(self) -> dict[str, float | int]:
        """The scenario's own value of every tuned key."""
        return {p.key: p.default for p in self.params}

    def guidance_mapping(self, values: Mapping[str, float | int]) -> dict[str, Any]:
        """The file's ``guidance`` section with ``values`` set (nested keys as mappings)."""
        from dropsim.io.sweep_yaml import set_key as _set
        from dropsim.io.sweep_yaml import unshared as _unshared

        data = {"guidance": _unshared(self.data.get("guidance") or {})}
        for key, value in values.items():
            _set(data, f"guidance.{key}", value, str(self.path))
        section: dict[str, Any] = data["guidance"]
        return section

    def section_text(self, values: Mapping[str, float | int]) -> str:
        """A ready ``guidance:`` section (YAML) with ``values`` set."""
        return yaml.safe_dump(
            {"guidance": self.guidance_mapping(values)}, sort_keys=False, width=96
        )

    def scenario(self, values: Mapping[str, float | int], label: str) -> Scenario:
        """The scenario with the tuned keys at ``values`` (built once, then kept).

        Raises
        ------
        TuneError
            The values make no valid scenario (the message names the key).
        """
        ident = tuple(sorted(values.items()))
        built = self._built.get(ident)
        if built is not None:
            return built
        from dropsim.io.fields import ScenarioError
        from dropsim.io.scenario_reader import parse_scenario
        from dropsim.io.sweep_yaml import unshared as _unshared

        data = _unshared(self.data)
        data.pop("sweep", None)
        data["guidance"] = self.guidance_mapping(values)
        header = f"# dropsim tune of {self.path} ({self.base.name}): {label}\n"
        text = header + yaml.safe_dump(data, sort_keys=False, width=96)
        try:
            sc = parse_scenario(data, path=self.path, text=text, plugins=self.plugins)
        except ScenarioError as exc:
            raise TuneError(f"{label}: {exc}") from None
        self._built[ident] = sc
        return sc


def load_tune(
    path: str | Path,
    *,
    params: Sequence[tuple[str, tuple[float, float] | None]] | None = None,
    objective: Objective | None = None,
    plugins: Sequence[str] = (),
) -> TuneDesign:
    """Read a scenario file and set up its search.

    Parameters
    ----------
    path : str or Path
        The scenario file.
    params : sequence of (key, bounds or None), or None
        The tuned keys (:func:`parse_params`); ``None``: :data:`DEFAULT_PARAMS` with the
        rule's bounds. A key without bounds gets the rule's (``docs/guide/tune.md``).
    objective : Objective or None
        Default: the CEP.
    plugins : sequence of str
        As for the scenario reader.

    Raises
    ------
    dropsim.io.fields.ScenarioError
        The file is not a valid scenario.
    TuneError
        A key that is not a numeric key of the scenario's guidance law, bounds that make no
        valid scenario, a truth that depends on the guidance (``wind.ramp_top: guidance_tip``).
    """
    from dropsim.io.scenario_reader import parse_scenario, read_scenario_data

    p = Path(path)
    data, text = read_scenario_data(p)
    base = parse_scenario(data, path=p, text=text, plugins=plugins)
    why = base.truth_law_dependence()
    if why:
        raise TuneError(f"{p}: tuning needs a truth that the guidance does not change: {why}")
    law = base.nominal.guidance_law
    keys = _numeric_keys(type(base.nominal.guidance))
    chosen = parse_params(None) if params is None else list(params)
    if not chosen:
        raise TuneError("--params: expected at least one key")
    tuned = []
    for key, bounds in chosen:
        if key not in keys:
            raise TuneError(
                f"--params: {key}: not a numeric guidance key of the law {law} (expected one "
                f"of: {', '.join(keys)})"
            )
        attr, factor, integer = keys[key]
        value: Any = base.nominal.guidance
        for a in attr:
            value = getattr(value, a)
        default = value if integer else float(value) / factor
        if bounds is None:
            low, high, rule = _rule_bounds(key, default, base)
            low, high, rule = _holding_the_default(low, high, rule, default)
        else:
            (low, high), rule = bounds, "--params"
            if integer and (low != int(low) or high != int(high)):
                raise TuneError(f"--params: {key}: an integer key needs integer bounds")
        decimals = 0 if integer else _decimals(high - low)
        if bounds is None:  # outwards to the resolution of the values tried
            low = round(math.floor(low * 10**decimals) / 10**decimals, decimals)
            high = round(math.ceil(high * 10**decimals) / 10**decimals, decimals)
            if low == high:
                high += 1
        tuned.append(
            TunedParam(
                key=key,
                low=float(low),
                high=float(high),
                integer=integer,
                default=int(default) if integer else float(default),
                decimals=decimals,
                bounds_from=rule,
            )
        )
    design = TuneDesign(
        path=p,
        text=text,
        data=data,
        base=base,
        params=tuple(tuned),
        objective=objective or Objective(kind="cep"),
        plugins=tuple(plugins),
    )
    for corner in ("low", "high"):  # bounds that make no scenario fail now, not in trial 17
        values = {t.key: t.round(getattr(t, corner)) for t in tuned}
        design.scenario(values, f"--params at every key's {corner} bound")
    return design


def fresh_root_seed(root_seed: int) -> int:
    """The root seed of the fresh-seed check: drawn from ``[root_seed, "FRSH"]``, so it is
    neither the tuning seed nor any drop's stream.

    Parameters
    ----------
    root_seed : int
        The search's root seed.
    """
    word = np.random.SeedSequence([int(root_seed), _FRESH_WORD]).generate_state(1, np.uint64)[0]
    return int(word) & MAX_ROOT_SEED


# -- the folder ---------------------------------------------------------------------------------


def tune_description(
    design: TuneDesign, *, n_drops: int, root_seed: int, sampler_seed: int
) -> dict[str, Any]:
    """What identifies a search (``OUT/tune.json`` and the trials table's metadata).

    Parameters
    ----------
    design : TuneDesign
        The search's scenario, tuned keys and objective (:func:`load_tune`).
    n_drops : int
        Drops per trial.
    root_seed : int
        Root seed of every trial's drops.
    sampler_seed : int
        Seed of the TPE sampler.
    """
    import optuna

    return {
        "format": _FORMAT,
        "scenario_file": str(design.path),
        "scenario_sha256": scenario_sha256(design.text),
        "params": [p.describe() for p in design.params],
        "objective": design.objective.name,
        "n_drops": int(n_drops),
        "root_seed": int(root_seed),
        "sampler": {
            "name": _SAMPLER,
            "seed": int(sampler_seed),
            "n_startup_trials": N_STARTUP_TRIALS,
            "multivariate": True,
            "optuna_version": optuna.__version__,
        },
        "dropsim_version": __version__,
    }


def _check_manifest(out_dir: Path, description: dict[str, Any], *, resume: bool) -> None:
    check_folder_manifest(
        out_dir,
        TUNE_MANIFEST,
        TRIALS_DIR,
        description,
        resume=resume,
        noun="search",
        manifest_kind="tune",
        children_noun="tuning trials",
        mismatch=TuneMismatchError,
    )


def _write_text(path: Path, text: str) -> None:
    data = text.encode("utf-8")
    atomic_write(path, lambda f: f.write(data))


def _trials_frame(design: TuneDesign, trials: Sequence[TrialRecord]) -> pd.DataFrame:
    columns = ["trial", *(p.key for p in design.params), "is_defaults", "objective",
               "objective_ci_low", "objective_ci_high", "cep_m", "n_landed",
               "n_failed"]  # fmt: skip
    df = pd.DataFrame([t.row() for t in trials], columns=columns)
    for p in design.params:
        df[p.key] = df[p.key].astype("int64" if p.integer else "float64")
    return df.astype({"trial": "int64", "is_defaults": "bool", "n_landed": "int64",
                      "n_failed": "int64"})  # fmt: skip


def _write_trials(path: Path, df: pd.DataFrame, description: dict[str, Any]) -> None:
    meta = {
        TUNE_METADATA_KEY.encode(): json.dumps(description).encode("utf-8"),
        b"dropsim.dropsim_version": __version__.encode(),
    }
    write_described_table(path, df, meta)


def read_trials(path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A trials table and its search's description.

    Parameters
    ----------
    path : Path
        The trials table, ``OUT/trials.parquet``.

    Raises
    ------
    dropsim.io.atomic.ResultsError
        Not readable, or not a trials table.
    """
    return read_described_table(path, TUNE_METADATA_KEY, "trials table")


def _records(design: TuneDesign, df: pd.DataFrame) -> list[TrialRecord]:
    out = []
    for k, r in enumerate(df.to_dict("records")):
        if int(r["trial"]) != k:
            raise TuneMismatchError(
                f"trials table: expected trial {k} in row {k}, got {r['trial']}"
            )
        out.append(
            TrialRecord(
                trial=k,
                values={p.key: (int if p.integer else float)(r[p.key]) for p in design.params},
                is_defaults=bool(r["is_defaults"]),
                objective=float(r["objective"]),
                objective_ci_low=float(r["objective_ci_low"]),
                objective_ci_high=float(r["objective_ci_high"]),
                cep_m=float(r["cep_m"]),
                n_landed=int(r["n_landed"]),
                n_failed=int(r["n_failed"]),
            )
        )
    return out


# -- the search -----------------------------------------------------------------------------------


def _study(design: TuneDesign, sampler_seed: int) -> Any:
    import optuna

    sampler = optuna.samplers.TPESampler(
        seed=sampler_seed, n_startup_trials=N_STARTUP_TRIALS, multivariate=True
    )
    return optuna.create_study(
        sampler=sampler, direction="minimize" if design.objective.minimize else "maximize"
    )


def _distributions(design: TuneDesign) -> dict[str, Any]:
    import optuna.distributions as od

    return {
        p.key: od.IntDistribution(int(p.low), int(p.high))
        if p.integer
        else od.FloatDistribution(p.low, p.high)
        for p in design.params
    }


def _defaults_inside(design: TuneDesign) -> bool:
    return all(p.low <= p.default <= p.high for p in design.params)


def run_tune(
    design: TuneDesign,
    *,
    n_drops: int = DEFAULT_DROPS,
    n_trials: int = DEFAULT_TRIALS,
    root_seed: int,
    sampler_seed: int = DEFAULT_SAMPLER_SEED,
    fresh_drops: int = DEFAULT_FRESH_DROPS,
    jobs: int,
    out_dir: Path,
    backend: str = "loky",
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[TrialProgress], None] | None = None,
    on_trial: Callable[[TrialRecord, bool], None] | None = None,
    on_warning: Callable[[str], None] | None = None,
    engine: str = "auto",
) -> TuneResult:
    """Search the tuned keys, write ``OUT/trials.parquet``, check the best on fresh drops.

    Parameters
    ----------
    design : TuneDesign
        From :func:`load_tune`.
    n_drops : int
        Drops per trial (the same drop ids in every trial).
    n_trials : int
        Trials, trial 0 the scenario's own values when they are inside the bounds.
    root_seed : int
        Root seed of every trial's drops.
    sampler_seed : int
        Seed of the TPE sampler.
    fresh_drops : int
        Drops of each of the two fresh-seed campaigns (defaults, tuned).
    jobs : int
        As for :func:`dropsim.campaign.runner.run_campaign`, for every campaign, except that
        ``jobs=-1`` uses every core even for campaigns of few drops (the workers are started
        once for the whole search).
    out_dir : Path
        The search's folder: ``trials.parquet``, ``tune.json`` and a folder per campaign.
    backend, scheduler : str, str or None
        As for :func:`dropsim.campaign.runner.run_campaign`, for every campaign.
    resume : bool
        Continue the search in ``out_dir`` (the same search: scenario text, search space,
        objective, drops, root seed, sampler and its seed); more trials than on disk extend it.
    progress : callable or None
        Called with a :class:`TrialProgress` as each trial's drops are written.
    on_trial : callable or None
        Called with each trial's record and whether it was flown now (False: found on disk).
    on_warning : callable or None
        Receives one-line warnings of the campaigns.
    engine : str
        As for :func:`dropsim.campaign.runner.run_campaign`, for every campaign.

    Raises
    ------
    dropsim.errors.ParameterError
        ``engine`` is not one of :data:`dropsim.campaign.drops.ENGINES`.
    TuneError
        Bad arguments.
    TuneMismatchError
        ``resume`` and ``out_dir`` holds another search, or its trials do not replay.
    dropsim.campaign.runner.CampaignInterrupted, dropsim.campaign.runner.CampaignError,
    dropsim.io.atomic.ResultsError
        As :func:`~dropsim.campaign.runner.run_campaign`; the finished trials are kept.
    """
    t0 = time.perf_counter()
    check_engine(engine)
    _check_run_arguments(n_drops, n_trials, fresh_drops, root_seed, sampler_seed)
    import optuna

    if backend == "loky" and jobs < 0:
        # Every trial's campaign has fewer drops than make workers worth starting for one
        # campaign (runner.effective_jobs), but the search starts them once for all its
        # campaigns (loky reuses them): -1 means every core here too.
        jobs = max(1, (os.cpu_count() or 1) + 1 + jobs)
    out_dir = Path(out_dir)
    description = tune_description(
        design, n_drops=n_drops, root_seed=root_seed, sampler_seed=sampler_seed
    )
    search = _Search(
        design=design, out_dir=out_dir, description=description, n_drops=n_drops,
        n_trials=n_trials, root_seed=root_seed,
        flights=_Flights(jobs=jobs, backend=backend, scheduler=scheduler, n_trials=n_trials,
                         progress=progress, on_warning=on_warning, engine=engine),
    )  # fmt: skip
    notes = []
    if not search.enqueue:
        notes.append("the scenario's own values are outside the bounds: no trial flies them")
    verbosity = optuna.logging.get_verbosity()
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        with (
            lock_folder(out_dir),
            shared_dask_scheduler(backend, scheduler, jobs) as search.flights.scheduler,
        ):
            _check_manifest(out_dir, description, resume=resume)
            _write_text(out_dir / TUNE_MANIFEST, json.dumps(description, indent=1) + "\n")
            trials = search.trials(sampler_seed, on_trial)
            best = search.best(trials)
            check = search.fresh(best, fresh_drops)
            section = design.section_text(best.values)
            guidance_path = out_dir / TUNED_GUIDANCE
            _write_text(
                guidance_path,
                f"# dropsim tune of {design.path}: trial {best.trial}, {design.objective.label} "
                f"{design.objective.format(best.objective)} on the tuning drops\n" + section,
            )
    finally:
        optuna.logging.set_verbosity(verbosity)
    return TuneResult(
        out_dir=out_dir,
        table_path=search.table_path,
        guidance_path=guidance_path,
        trials=tuple(trials),
        best=best,
        section=section,
        fresh=check,
        n_run=search.flights.n_run,
        wall_time_s=time.perf_counter() - t0,
        notes=tuple(notes),
    )


def _check_run_arguments(
    n_drops: int, n_trials: int, fresh_drops: int, root_seed: int, sampler_seed: int
) -> None:
    """:class:`TuneError` for counts and seeds out of their ranges."""
    for name, v, least in (("n_drops", n_drops, 2), ("n_trials", n_trials, 1),
                           ("fresh_drops", fresh_drops, 2)):  # fmt: skip
        if isinstance(v, bool) or not isinstance(v, int) or v < least:
            raise TuneError(f"{name}: expected an integer >= {least}, got {v!r}")
    for name, v in (("root_seed", root_seed), ("sampler_seed", sampler_seed)):
        if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= MAX_ROOT_SEED:
            raise TuneError(f"{name}: expected an integer 0 to 2**63 - 1, got {v!r}")


@dataclass(kw_only=True)
class _Flights:
    """The campaigns of a search (trials and fresh drops), and the drops they flew now."""

    jobs: int
    backend: str
    scheduler: str | None
    n_trials: int
    progress: Callable[[TrialProgress], None] | None
    on_warning: Callable[[str], None] | None
    engine: str = "auto"
    n_run: int = 0

    def fly(self, sc: Scenario, n: int, seed: int, folder: Path, what: str) -> NDArray[np.float64]:
        """Fly (or resume) the campaign in ``folder``; its misses, in drop order."""
        progress = self.progress

        def report(p: Progress) -> None:
            if progress is not None:
                progress(TrialProgress(what=what, n_trials=self.n_trials, progress=p))

        summary: CampaignSummary = run_campaign(
            sc, n_drops=n, root_seed=seed, jobs=self.jobs, out_dir=folder, backend=self.backend,
            scheduler=self.scheduler, resume=True, progress=report, on_warning=self.on_warning,
            engine=self.engine,
        )  # fmt: skip
        self.n_run += summary.n_run
        df, _ = read_impacts(summary.impacts_path)
        return misses(df)


@dataclass(kw_only=True)
class _Search:
    """One search: its trials (replayed from the folder, then flown) and its fresh check."""

    design: TuneDesign
    out_dir: Path
    description: dict[str, Any]
    n_drops: int
    n_trials: int
    root_seed: int
    flights: _Flights

    @property
    def enqueue(self) -> bool:
        """Whether trial 0 flies the scenario's own values."""
        return _defaults_inside(self.design)

    @property
    def table_path(self) -> Path:
        return self.out_dir / TRIALS_TABLE

    @property
    def width(self) -> int:
        """Digits of a trial's folder name."""
        return max(4, len(str(self.n_trials - 1)))

    def recorded(self) -> list[TrialRecord]:
        """The trials on disk (of this very search)."""
        if not self.table_path.exists():
            return []
        df, meta = read_trials(self.table_path)
        if {k: v for k, v in meta.items() if k != "scenario_file"} != {
            k: v for k, v in self.description.items() if k != "scenario_file"
        }:
            raise TuneMismatchError(f"{self.table_path}: trials of another search")
        return _records(self.design, df)

    def trials(
        self, sampler_seed: int, on_trial: Callable[[TrialRecord, bool], None] | None
    ) -> list[TrialRecord]:
        """The first ``n_trials`` trials, each told to the sampler: those on disk replayed
        (the sampler must ask for the very values recorded), the rest flown and written."""
        design = self.design
        done = self.recorded()
        study = _study(design, sampler_seed)
        if self.enqueue:
            study.enqueue_trial(design.defaults)
        dists = _distributions(design)
        trials: list[TrialRecord] = []
        for k in range(self.n_trials):
            ask = study.ask(dists)
            is_defaults = self.enqueue and k == 0
            values = (
                design.defaults
                if is_defaults
                else {p.key: p.round(ask.params[p.key]) for p in design.params}
            )
            flown_now = k >= len(done)
            if flown_now:
                done.append(self.fly_trial(k, values, is_defaults))
                _write_trials(self.table_path, _trials_frame(design, done), self.description)
            record = done[k]
            self.check_replay(record, k, values, is_defaults)
            study.tell(ask, record.objective)  # inf (most drops failed) is allowed
            trials.append(record)
            if on_trial is not None:
                on_trial(record, flown_now)
        return trials

    def check_replay(
        self, record: TrialRecord, k: int, values: dict[str, float | int], is_defaults: bool
    ) -> None:
        """:class:`TuneMismatchError` when a recorded trial is not what the sampler asks."""
        if record.values != values or record.is_defaults != is_defaults:
            raise TuneMismatchError(
                f"{self.table_path}: trial {k} does not replay (recorded "
                f"{record.values}, the sampler now asks {values}); the search "
                "cannot be continued in this folder"
            )

    def fly_trial(self, k: int, values: dict[str, float | int], is_defaults: bool) -> TrialRecord:
        """Fly trial ``k`` with ``values`` on the search's drops; its record."""
        objective = self.design.objective
        miss = self.flights.fly(
            self.design.scenario(values, f"trial {k}"),
            self.n_drops,
            self.root_seed,
            self.out_dir / TRIALS_DIR / f"t{k:0{self.width}d}",
            f"trial {k}",
        )
        low, high = objective_ci(objective, miss, self.root_seed)
        landed = int(np.count_nonzero(np.isfinite(miss)))
        return TrialRecord(
            trial=k, values=values, is_defaults=is_defaults, objective=objective.value(miss),
            objective_ci_low=low, objective_ci_high=high,
            cep_m=float(_median_counting_failures(miss)), n_landed=landed,
            n_failed=int(miss.size - landed),
        )  # fmt: skip

    def best(self, trials: Sequence[TrialRecord]) -> TrialRecord:
        """The best of ``trials`` (the first of equals; a folder may hold more trials)."""
        best = trials[0]
        for t in trials[1:]:
            if self.design.objective.better(t.objective, best.objective):
                best = t
        return best

    def fresh(self, best: TrialRecord, fresh_drops: int) -> FreshCheck:
        """The defaults and the best values on ``fresh_drops`` drops of the fresh root seed."""
        design = self.design
        seed = fresh_root_seed(self.root_seed)
        fresh = self.out_dir / FRESH_DIR
        fly = self.flights.fly
        miss_d = fly(design.base, fresh_drops, seed, fresh / "defaults", "fresh defaults")
        tuned_sc = design.scenario(best.values, f"trial {best.trial}")
        miss_t = (
            miss_d
            if best.is_defaults
            else fly(
                tuned_sc, fresh_drops, seed, fresh / f"t{best.trial:0{self.width}d}", "fresh tuned"
            )
        )
        return fresh_check(design.objective, miss_d, miss_t, seed)
