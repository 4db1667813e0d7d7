"""Comparison of two campaigns' impacts: paired statistics when the drops are the same drops.

Two impacts tables are *paired* when they share the root seed and, for every drop id the two
have in common, every sampled input column (release point, wind, sensor biases, parafoil mass:
:func:`input_columns`) holds the same value. Then drop ``i`` of A and drop ``i`` of B met the
same release, wind and sensor errors, and only the design differs (guidance options, law,
control settings), so the per-drop difference of the miss, B - A, isolates the design's effect
from the sampling noise (common random numbers). See ``docs/guide/comparing-campaigns.md``.

Two campaigns of one scenario that differ in a distribution's parameter (a sensor's sigma, a
release spread) draw every drop's inputs from the same seed streams: every quantity has its own
stream (:data:`dropsim.scenario.STREAMS`), so drop ``i`` meets the same random numbers in both
and only the changed quantity's values differ. Such columns are *differing by design*
(:func:`design_columns`); the tables are paired when every other input is the same.

Paired statistics use the drops that landed in both tables. Their bootstrap resamples drop ids
jointly (the same indices for A and B), so the CEP difference's interval carries the pairing.
Unpaired tables are compared as two distributions: each CEP with its own bootstrap interval and
the two-sided Mann-Whitney U test of the landed misses.

Every interval is a percentile bootstrap seeded from the root seed of A with
:func:`dropsim.campaign.stats.bootstrap_rng`, so a comparison is reproducible.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.stats import (
    STATUS_COLUMN,
    X_COLUMN,
    Y_COLUMN,
    bootstrap_cep_ci,
    bootstrap_rng,
    cep,
    landed_mask,
)
from dropsim.errors import ParameterError
from dropsim.scenario import DISPERSED, Scenario
from dropsim.summaries import CepDifference, Comparison, DropChange
from dropsim.truth.sensors import MEASUREMENT_NAMES

#: Columns every compared table must hold.
REQUIRED_COLUMNS = ("drop_id", STATUS_COLUMN, X_COLUMN, Y_COLUMN)
#: Prefix of the sampled sensor-bias columns.
SENSOR_BIAS_PREFIX = "sensor_bias_"
#: How many of the most changed drops are listed.
N_TOP_CHANGES = 5


def input_columns(columns: Sequence[str]) -> tuple[str, ...]:
    """The sampled-input columns among a table's columns, in table order.

    These are the columns of the registry of dispersed quantities
    (:data:`dropsim.scenario.DISPERSED`) and the sensor biases (``sensor_bias_*``): what a drop
    draws from its seed before it flies. Derived columns (``wind_to_airspeed_ratio`` depends on
    the vehicle) and outcomes are not inputs.
    """
    registry = {q.column for q in DISPERSED}
    return tuple(c for c in columns if c in registry or c.startswith(SENSOR_BIAS_PREFIX))


def design_columns(scenario_a: Scenario, scenario_b: Scenario) -> tuple[str, ...]:
    """The sampled-input columns whose distribution differs between two scenarios.

    With the same root seed and the same stream layout (the same dropsim), their drops draw
    the same random numbers, and these columns differ by design: a dispersed quantity whose
    distribution differs (its parameters, or its kind), or a sensor bias whose sigma does
    (``sensor_bias_<channel>``: the biases are the same standard normals times each sigma).
    """
    dist_a = {q.column: d for q, d in scenario_a.dispersions.items()}
    dist_b = {q.column: d for q, d in scenario_b.dispersions.items()}
    out = [q.column for q in DISPERSED if dist_a.get(q.column) != dist_b.get(q.column)]
    sigma_a = scenario_a.nominal.sensors.bias_sigmas()
    sigma_b = scenario_b.nominal.sensors.bias_sigmas()
    out += [
        f"{SENSOR_BIAS_PREFIX}{name}"
        for name, a, b in zip(MEASUREMENT_NAMES, sigma_a, sigma_b, strict=True)
        if a != b
    ]
    return tuple(out)


def _columns(df: Any, name: str) -> dict[str, NDArray[Any]]:
    missing = [c for c in REQUIRED_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"{name}: not an impacts table (lacks column(s) {', '.join(missing)})")
    cols = {str(c): df[c].to_numpy() for c in df.columns}
    ids = cols["drop_id"]
    if np.unique(ids).size != ids.size:
        raise ValueError(f"{name}: drop_id: expected unique drop ids, found duplicates")
    return cols


def _same_values(a: NDArray[Any], b: NDArray[Any]) -> bool:
    """Exactly equal, NaN equal to NaN (a failed drop's input may be NaN in both)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype.kind in "fc" and b.dtype.kind in "fc":
        return bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))
    return bool(np.array_equal(a, b))


def compare_tables(
    df_a: Any,
    root_seed_a: int,
    df_b: Any,
    root_seed_b: int,
    *,
    n_bootstrap: int = 2000,
    ci_level: float = 0.95,
    name_a: str = "A",
    name_b: str = "B",
    by_design: Sequence[str] = (),
) -> Comparison:
    """Compare campaign B with campaign A (differences are B - A).

    Parameters
    ----------
    df_a, df_b : pandas.DataFrame
        Impacts tables (:func:`dropsim.io.impacts_table.read_impacts`); they need ``drop_id``,
        ``status``, ``miss_downwind_m`` and ``miss_crosswind_m``.
    root_seed_a, root_seed_b : int
        Their root seeds (file metadata).
    n_bootstrap : int
        Bootstrap resamples of every interval.
    ci_level : float
        Two-sided level of every interval [-].
    name_a, name_b : str
        How error messages name the tables (e.g. their paths).
    by_design : sequence of str
        Input columns that may differ because the campaigns draw them with another
        distribution from the same seed streams (:func:`design_columns`, for tables of the
        same dropsim); a difference in them does not unpair the tables.

    Returns
    -------
    Comparison

    Raises
    ------
    ValueError
        A table is not an impacts table (a required column is missing) or repeats a drop id.
    """
    if n_bootstrap < 1:
        raise ParameterError("n_bootstrap", f"expected >= 1, got {n_bootstrap!r}")
    a, b = _columns(df_a, name_a), _columns(df_b, name_b)
    ok_a = landed_mask(a[STATUS_COLUMN], a[X_COLUMN], a[Y_COLUMN])
    ok_b = landed_mask(b[STATUS_COLUMN], b[X_COLUMN], b[Y_COLUMN])
    miss_a = np.hypot(a[X_COLUMN].astype(float), a[Y_COLUMN].astype(float))
    miss_b = np.hypot(b[X_COLUMN].astype(float), b[Y_COLUMN].astype(float))
    common, ia, ib = np.intersect1d(a["drop_id"], b["drop_id"], return_indices=True)

    inputs_a, inputs_b = input_columns(list(a)), input_columns(list(b))
    differing = tuple(c for c in inputs_a if c in inputs_b and not _same_values(a[c][ia], b[c][ib]))
    designed = tuple(c for c in differing if c in by_design)
    only_one = tuple(sorted(set(inputs_a) ^ set(inputs_b)))
    reasons = []
    if int(root_seed_a) != int(root_seed_b):
        reasons.append(f"root seeds differ ({root_seed_a} and {root_seed_b})")
    if common.size == 0:
        reasons.append("no drop id in common")
    if len(designed) < len(differing):
        reasons.append(
            f"sampled inputs differ in {', '.join(c for c in differing if c not in designed)}"
        )
    if only_one:
        reasons.append(f"sampled inputs recorded in one table only: {', '.join(only_one)}")
    if not inputs_a or not inputs_b:
        reasons.append("no sampled input columns to check the pairing")
    paired = not reasons
    base: dict[str, Any] = {
        "paired": paired,
        "unpaired_reason": "; ".join(reasons),
        "differing_inputs": differing,
        "by_design": designed if paired else (),
        "root_seed_a": int(root_seed_a),
        "root_seed_b": int(root_seed_b),
        "n_drops_a": int(ok_a.size),
        "n_drops_b": int(ok_b.size),
        "n_landed_a": int(np.count_nonzero(ok_a)),
        "n_landed_b": int(np.count_nonzero(ok_b)),
        "n_common": int(common.size),
        "ci_level": ci_level,
        "n_bootstrap": n_bootstrap,
    }
    both = ok_a[ia] & ok_b[ib]
    n_both = int(np.count_nonzero(both))
    if not paired:
        from scipy.stats import mannwhitneyu

        ra, rb = miss_a[ok_a], miss_b[ok_b]
        if ra.size and rb.size:
            test = mannwhitneyu(rb, ra, alternative="two-sided")
            u, p = float(test.statistic), float(test.pvalue)
        else:
            u = p = math.nan
        return Comparison(
            **base,
            n_landed_both=n_both,
            cep_a_m=cep(ra),
            cep_b_m=cep(rb),
            cep_a_ci_m=bootstrap_cep_ci(
                ra, bootstrap_rng(root_seed_a), n_bootstrap=n_bootstrap, level=ci_level
            ),
            cep_b_ci_m=bootstrap_cep_ci(
                rb, bootstrap_rng(root_seed_b), n_bootstrap=n_bootstrap, level=ci_level
            ),
            mannwhitney_u=u,
            mannwhitney_p=p,
        )

    ids = common[both]
    ra, rb = miss_a[ia][both], miss_b[ib][both]
    d = rb - ra
    n = d.size
    mean_ci, median_ci, cep_diff_ci, cep_a_ci, cep_b_ci = _paired_bootstrap(
        ra, rb, bootstrap_rng(root_seed_a), n_bootstrap, ci_level
    )
    changed = [k for k in range(n) if d[k] != 0.0]
    order = sorted(changed, key=lambda k: (-abs(float(d[k])), int(ids[k])))
    top = tuple(
        DropChange(drop_id=int(ids[k]), miss_a_m=float(ra[k]), miss_b_m=float(rb[k]))
        for k in order[:N_TOP_CHANGES]
    )
    return Comparison(
        **base,
        n_landed_both=n_both,
        cep_a_m=cep(ra),
        cep_b_m=cep(rb),
        cep_a_ci_m=cep_a_ci,
        cep_b_ci_m=cep_b_ci,
        mean_difference_m=float(np.mean(d)) if n else math.nan,
        mean_difference_ci_m=mean_ci,
        median_difference_m=float(np.median(d)) if n else math.nan,
        median_difference_ci_m=median_ci,
        share_closer=float(np.mean(d < 0.0)) if n else math.nan,
        share_farther=float(np.mean(d > 0.0)) if n else math.nan,
        cep_difference_m=cep(rb) - cep(ra) if n else math.nan,
        cep_difference_ci_m=cep_diff_ci,
        top_changes=top,
    )


def _paired_bootstrap(
    ra: NDArray[np.float64],
    rb: NDArray[np.float64],
    rng: np.random.Generator,
    n_bootstrap: int,
    ci_level: float,
) -> tuple[tuple[float, float], ...]:
    """Percentile intervals of the paired statistics of misses ``ra``, ``rb`` of the same
    drops: the mean and median of ``rb - ra``, CEP(b) - CEP(a), CEP(a), CEP(b) (NaN below 2
    drops). One index matrix for every statistic: the same drop ids for A and B."""
    n = ra.size
    if n < 2:
        return ((math.nan, math.nan),) * 5
    d = rb - ra
    block = max(1, 500_000 // n)
    boot = np.empty((5, n_bootstrap))
    for start in range(0, n_bootstrap, block):
        stop = min(n_bootstrap, start + block)
        idx = rng.integers(0, n, size=(stop - start, n))
        ca = np.quantile(ra[idx], 0.5, axis=1, method="linear")
        cb = np.quantile(rb[idx], 0.5, axis=1, method="linear")
        boot[0, start:stop] = np.mean(d[idx], axis=1)
        boot[1, start:stop] = np.quantile(d[idx], 0.5, axis=1, method="linear")
        boot[2, start:stop] = cb - ca
        boot[3, start:stop] = ca
        boot[4, start:stop] = cb
    alpha = 1.0 - ci_level
    q = np.quantile(boot, [alpha / 2.0, 1.0 - alpha / 2.0], axis=1, method="linear")
    return tuple((float(q[0, k]), float(q[1, k])) for k in range(5))


def cep_difference(
    df_a: Any,
    df_b: Any,
    root_seed: int,
    *,
    n_bootstrap: int = 2000,
    ci_level: float = 0.95,
) -> CepDifference:
    """CEP(B) - CEP(A) of two tables of the same drops (common random numbers, as the
    variants of an error budget), with the paired bootstrap of :func:`compare_tables`
    seeded from ``root_seed``; no pairing check (the caller knows the drops are the same)."""
    a, b = _columns(df_a, "A"), _columns(df_b, "B")
    ok_a = landed_mask(a[STATUS_COLUMN], a[X_COLUMN], a[Y_COLUMN])
    ok_b = landed_mask(b[STATUS_COLUMN], b[X_COLUMN], b[Y_COLUMN])
    _, ia, ib = np.intersect1d(a["drop_id"], b["drop_id"], return_indices=True)
    both = ok_a[ia] & ok_b[ib]
    ra = np.hypot(a[X_COLUMN][ia][both].astype(float), a[Y_COLUMN][ia][both].astype(float))
    rb = np.hypot(b[X_COLUMN][ib][both].astype(float), b[Y_COLUMN][ib][both].astype(float))
    ci = _paired_bootstrap(ra, rb, bootstrap_rng(root_seed), n_bootstrap, ci_level)[2]
    diff = cep(rb) - cep(ra) if ra.size else math.nan
    return CepDifference(difference_m=diff, ci_m=ci, n_drops=int(ra.size))


def compared_rows(df_a: Any, df_b: Any, *, paired: bool) -> tuple[NDArray[np.bool_], ...]:
    """Row masks of the drops a comparison uses: landed in both tables when ``paired``,
    every landed drop of each table otherwise."""
    a, b = _columns(df_a, "A"), _columns(df_b, "B")
    ok_a = landed_mask(a[STATUS_COLUMN], a[X_COLUMN], a[Y_COLUMN])
    ok_b = landed_mask(b[STATUS_COLUMN], b[X_COLUMN], b[Y_COLUMN])
    if paired:
        both = np.intersect1d(a["drop_id"][ok_a], b["drop_id"][ok_b])
        ok_a = ok_a & np.isin(a["drop_id"], both)
        ok_b = ok_b & np.isin(b["drop_id"], both)
    return ok_a, ok_b
