"""Error budget of a scenario: how much of the CEP each error source is responsible for.

The error sources (:data:`SOURCES`) are the budget sources of the registry of dispersed
quantities (:data:`dropsim.scenario.DISPERSED`: the release dispersion, the wind magnitude W,
the wind direction, the ground-wind increment WF of the section 6 ramp, the parafoil mass),
the parts of the Table 1 sensor errors (:data:`SENSOR_PARTS`: GPS bias, GPS noise, altimeter,
heading, attitude, velocity, body rates) and the gusts. A budget varies only the sources the
scenario actually disperses (:func:`scenario_sources`). It flies the same campaign (same root
seed, same number of drops) for several variants of the scenario:

``none``
    No dispersion and perfect sensors: what is left is the guidance's own residual miss
    (in a sheared or veering wind it can be the whole CEP). Printed first.
``alone_<source>``
    Only that source dispersed: every other dispersion is fixed at its mean and every other
    sensor error is zero. Reported as its CEP and as the increment over the residual.
``without_<source>``
    Every source but that one (when the scenario disperses two or more).
``all``
    The scenario as it is (when it disperses anything).

Because every dispersed quantity of a drop draws from its own named stream
(:data:`dropsim.scenario.STREAMS`, one grandchild ``SeedSequence`` per quantity) and the
sensor biases and noise are drawn whatever the sigmas, fixing one source leaves the draws of
every other source unchanged: drop 17 of ``alone_release`` has the same release point as drop
17 of ``all``. The differences between the variants are therefore the effect of the sources,
not of reshuffled random numbers.

References
----------
Slegers & Yakimenko (2011), section 6 (the Monte Carlo case and its error sources) and
Table 1 (sensor errors).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from dropsim.campaign.drops import check_engine
from dropsim.campaign.runner import run_campaign
from dropsim.errors import ParameterError
from dropsim.io.atomic import lock_folder
from dropsim.io.impacts_table import read_impacts
from dropsim.scenario import DISPERSED, Distribution, Fixed, Scenario
from dropsim.summaries import BudgetRow, CepDifference, ErrorBudget
from dropsim.truth.sensors import IM_PSI, MEASUREMENT_NAMES, SensorErrors

__all__ = [
    "KINDS",
    "SENSOR_PARTS",
    "SOURCES",
    "SOURCE_INPUTS",
    "Variant",
    "budget_variants",
    "run_budget",
    "scenario_sources",
    "sensors_with",
    "variant_scenario",
    "verdict_lines",
]

#: The words of each registry budget source (the ``source`` of :data:`DISPERSED`).
_REGISTRY_LABELS: Mapping[str, str] = {
    "release": "release",
    "wind_speed": "wind magnitude W",
    "wind_direction": "wind direction",
    "wind_increment": "ground-wind increment WF",
    "parafoil_mass": "parafoil mass",
    "forecast_member": "forecast ensemble member",
    "forecast_speed": "forecast speed scale",
    "forecast_direction": "forecast direction rotation",
    "forecast_error_profile": "forecast error profile",
}
#: The parts of the Table 1 sensor errors: the :class:`~dropsim.truth.sensors.SensorErrors`
#: sigmas each keeps (``heading`` is the yaw channel, ``attitude`` roll and pitch) and words.
SENSOR_PARTS: Mapping[str, tuple[tuple[str, ...], str]] = {
    "gps_bias": (("gps_bias_m",), "GPS bias"),
    "gps_noise": (("gps_noise_m",), "GPS noise"),
    "altimeter": (("altitude_bias_m", "altitude_noise_m"), "altimeter"),
    "heading": (("heading_bias_rad", "heading_noise_rad"), "heading (yaw)"),
    "attitude": (("euler_bias_rad", "euler_noise_rad"), "attitude (roll, pitch)"),
    "velocity": (("velocity_bias_mps", "velocity_noise_mps"), "velocity u, v, w"),
    "body_rates": (("rate_bias_radps", "rate_noise_radps"), "body rates p, q, r"),
}
_REGISTRY_SOURCES = tuple(dict.fromkeys(q.source for q in DISPERSED))
#: Every error source, in table order, with the words used in the table.
SOURCES: Mapping[str, str] = {
    **{s: _REGISTRY_LABELS.get(s, s.replace("_", " ")) for s in _REGISTRY_SOURCES},
    **{f"sensor_{p}": f"sensors: {label}" for p, (_, label) in SENSOR_PARTS.items()},
    "gusts": "gusts",
}
#: The bias columns of the impacts table of each sensor part.
_PART_BIASES: Mapping[str, tuple[str, ...]] = {
    "gps_bias": ("gps_north_m", "gps_east_m"),
    "gps_noise": (),
    "altimeter": ("altitude_m",),
    "heading": (MEASUREMENT_NAMES[IM_PSI],),
    "attitude": ("phi_rad", "theta_rad"),
    "velocity": ("u_mps", "v_mps", "w_mps"),
    "body_rates": ("p_radps", "q_radps", "r_radps"),
}
#: The sampled inputs (columns of the impacts table) that each source draws.
SOURCE_INPUTS: Mapping[str, tuple[str, ...]] = {
    **{s: tuple(q.column for q in DISPERSED if q.source == s) for s in _REGISTRY_SOURCES},
    **{f"sensor_{p}": tuple(f"sensor_bias_{c}" for c in cols) for p, cols in _PART_BIASES.items()},
    "gusts": ("gust_rms_mps",),
}
#: Kinds of variant, in table order.
KINDS = ("none", "alone", "without", "all")


def _at_mean(dist: Distribution) -> Distribution:
    """The distribution's mean as a :class:`Fixed` (a ``Fixed`` is returned as it is)."""
    return dist if isinstance(dist, Fixed) else Fixed(value=dist.expected_mean)


def _part_sigmas(sensors: SensorErrors, part: str) -> tuple[float, ...]:
    if part == "heading":
        return (sensors.yaw_bias_rad, sensors.yaw_noise_rad)
    return tuple(float(getattr(sensors, f)) for f in SENSOR_PARTS[part][0])


def sensors_with(sensors: SensorErrors, parts: Collection[str]) -> SensorErrors:
    """The sensor errors with only some parts of :data:`SENSOR_PARTS` left on.

    Every sigma of a part not listed is zero; the heading and the attitude are separated
    through ``heading_bias_rad`` / ``heading_noise_rad``. With every part on it is
    ``sensors`` itself; with none, :meth:`SensorErrors.none` (same sample period).

    Parameters
    ----------
    sensors : SensorErrors
        The scenario's sensor errors.
    parts : collection of str
        The names of the :data:`SENSOR_PARTS` left on.
    """
    keep = set(parts)
    if keep >= set(SENSOR_PARTS):
        return sensors
    changes: dict[str, Any] = {}
    for part, (names, _) in SENSOR_PARTS.items():
        if part == "heading":
            bias, noise = (sensors.yaw_bias_rad, sensors.yaw_noise_rad)
            changes["heading_bias_rad"] = bias if part in keep else 0.0
            changes["heading_noise_rad"] = noise if part in keep else 0.0
        elif part not in keep:
            changes.update(dict.fromkeys(names, 0.0))
    if not keep:
        return SensorErrors.none(sample_period_s=sensors.sample_period_s)
    return replace(sensors, **changes)


def _source_disperses(scenario: Scenario, source: str) -> bool:
    if source == "gusts":
        return scenario.gusts is not None and scenario.gusts.w20_mps != 0.0
    if source.startswith("sensor_"):
        return any(v > 0.0 for v in _part_sigmas(scenario.nominal.sensors, source[7:]))
    d = scenario.dispersions
    return any(d.is_dispersed(q.field) for q in DISPERSED if q.source == source)


def scenario_sources(scenario: Scenario) -> tuple[str, ...]:
    """The error sources a scenario disperses, in :data:`SOURCES` order.

    A registry source counts when one of its quantities has a distribution of non-zero
    width; a sensor part when one of its sigmas is above zero; the gusts when the scenario
    has turbulence of non-zero intensity. The others would only repeat ``none``.

    Parameters
    ----------
    scenario : Scenario
        The scenario whose dispersions, sensor errors and gusts are read.
    """
    return tuple(s for s in SOURCES if _source_disperses(scenario, s))


def _check_sources(on: Collection[str]) -> frozenset[str]:
    unknown = sorted(set(on) - set(SOURCES))
    if unknown:
        raise ParameterError(
            "on", f"unknown error source {unknown[0]!r} (expected some of: {', '.join(SOURCES)})"
        )
    return frozenset(on)


def variant_scenario(scenario: Scenario, *, on: Collection[str]) -> Scenario:
    """The scenario with only some of its error sources left on.

    Parameters
    ----------
    scenario : Scenario
        The scenario as it is (every source on).
    on : collection of str
        Names of :data:`SOURCES` to keep. Each dispersion of a registry source not listed
        becomes a :class:`~dropsim.scenario.Fixed` at the distribution's mean (a quantity
        that is not dispersed keeps its nominal value); the sigmas of a sensor part not
        listed become zero (:func:`sensors_with`); ``"gusts"`` not listed sets the
        turbulence intensity to zero.

    Returns
    -------
    Scenario
        Built with :func:`dataclasses.replace`; everything else (nominal drop, campaign,
        prior, ``source_text``) is the scenario's. With every source on it equals
        ``scenario``.

    Raises
    ------
    ValueError
        An unknown source name.
    """
    keep = _check_sources(on)
    d = scenario.dispersions
    off = {
        q.field: _at_mean(dist)
        for q, dist in d.items()
        if q.source not in keep and dist is not None
    }
    dispersions = d.replace(**off)
    nominal = scenario.nominal
    parts = [
        p
        for p in SENSOR_PARTS
        if f"sensor_{p}" in keep or not _source_disperses(scenario, f"sensor_{p}")
    ]
    sensors = sensors_with(nominal.sensors, parts)
    if sensors != nominal.sensors:
        nominal = replace(nominal, sensors=sensors)
    gusts = scenario.gusts
    if gusts is not None and "gusts" not in keep:
        # Zero intensity rather than none: the variant's impacts table keeps the
        # gust_rms_mps column (all zeros), like every other source at its mean.
        gusts = replace(gusts, w20_mps=0.0)
    # Gusts at each drop's surface wind keep the intensity the full scenario gives them.
    reference = scenario.gust_intensity_dispersions
    if reference is None and dispersions != d:
        reference = d
    return replace(
        scenario,
        nominal=nominal,
        dispersions=dispersions,
        gusts=gusts,
        gust_intensity_dispersions=reference if gusts is not None else None,
    )


@dataclass(frozen=True, kw_only=True)
class Variant:
    """One variant of an error budget: which sources are on, and the scenario it flies.

    Attributes
    ----------
    name : str
        Identifier and sub-directory name: ``all``, ``alone_<source>``, ``without_<source>``
        or ``none``.
    kind : str
        One of :data:`KINDS`.
    source : str or None
        The source a variant of kind ``alone`` or ``without`` is about; otherwise ``None``.
    label : str
        Row label of the table (``"wind direction alone"``).
    sources_on : tuple of str
        The sources left on, in :data:`SOURCES` order.
    scenario : Scenario
        The scenario flown, from :func:`variant_scenario`; its ``source_text`` is the
        original's followed by a comment naming the variant, so that each variant's impacts
        table describes what was flown.
    """

    name: str
    kind: str
    source: str | None
    label: str
    sources_on: tuple[str, ...]
    scenario: Scenario


def _variant(scenario: Scenario, kind: str, source: str | None) -> Variant:
    if kind == "all":
        name, label, on = "all", "all sources", scenario_sources(scenario)
    elif kind == "none":
        name, label, on = "none", "none (guidance residual)", ()
    elif kind == "alone" and source is not None:
        name, label, on = f"alone_{source}", f"{SOURCES[source]} alone", (source,)
    elif kind == "without" and source is not None:
        name, label = f"without_{source}", f"without {SOURCES[source]}"
        on = tuple(s for s in scenario_sources(scenario) if s != source)
    else:  # pragma: no cover - the callers below pass valid pairs only
        raise ParameterError("kind", f"unexpected {kind!r} with source {source!r}")
    sc = variant_scenario(scenario, on=on)
    note = (
        f"\n# dropsim budget variant {name!r}: sources on: {', '.join(on) or 'none'}\n"
        f"# dispersions: {sc.dispersions!r}\n"
        f"# sensors: {sc.nominal.sensors!r}\n"
    )
    text = (scenario.source_text or repr(scenario)) + note
    return Variant(
        name=name,
        kind=kind,
        source=source,
        label=label,
        sources_on=on,
        scenario=replace(sc, source_text=text),
    )


def budget_variants(scenario: Scenario) -> tuple[Variant, ...]:
    """Every variant of the error budget of a scenario, in table order.

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    tuple of Variant
        ``none`` (the guidance residual); ``alone_<source>`` for each of
        :func:`scenario_sources`; ``without_<source>`` for each when there are two or more
        (with one it is ``none``); ``all`` when there is any (with none it is ``none``).
    """
    sources = scenario_sources(scenario)
    without = sources if len(sources) > 1 else ()
    return (
        _variant(scenario, "none", None),
        *(_variant(scenario, "alone", s) for s in sources),
        *(_variant(scenario, "without", s) for s in without),
        *((_variant(scenario, "all", None),) if sources else ()),
    )


def verdict_lines(
    tables: Mapping[str, Any],
    ceps: Mapping[str, float],
    root_seed: int,
    *,
    n_bootstrap: int = 2000,
    ci_level: float = 0.95,
) -> list[str]:
    """Which source gives the largest CEP alone and whose removal lowers it most, each
    difference with its paired bootstrap interval (the variants fly the same drops); the
    sources that cannot be told apart from the first at that level are named so.

    Parameters
    ----------
    tables : mapping of str to pandas.DataFrame
        Each variant's impacts table by variant name (``none``, ``alone_<source>``, ...).
    ceps : mapping of str to float
        Each variant's CEP [m] (of its landed drops, as its table row shows).
    root_seed : int
        The budget's root seed, which seeds every bootstrap
        (:func:`dropsim.campaign.stats.bootstrap_rng`).
    n_bootstrap, ci_level : int, float
        Resamples and level of every interval.

    Returns
    -------
    list of str
        The lines; empty without ``alone`` variants.
    """
    from dropsim.campaign.compare import cep_difference

    pct = f"{100 * ci_level:g} %"

    def diff(a: str, b: str) -> CepDifference:  # CEP(b) - CEP(a) on the drops landed in both
        return cep_difference(
            tables[a], tables[b], root_seed, n_bootstrap=n_bootstrap, ci_level=ci_level
        )

    def shown(d: CepDifference) -> str:
        return f"{d.difference_m:+.2f} m, {pct} CI [{d.ci_m[0]:+.2f}, {d.ci_m[1]:+.2f}] m"

    def of_kind(kind: str) -> dict[str, float]:
        return {
            name.partition("_")[2]: c
            for name, c in ceps.items()
            if name.startswith(f"{kind}_") and math.isfinite(c)
        }

    lines: list[str] = []
    alone = of_kind("alone")
    if alone and "none" in tables:
        top = max(alone, key=alone.__getitem__)
        over = diff("none", f"alone_{top}")
        line = (
            f"largest CEP alone: {SOURCES.get(top, top)} ({alone[top]:.2f} m, {shown(over)} "
            "over the residual)"
        )
        if not over.resolved:
            line += f"; with {over.n_drops} drops not told apart from the residual"
        lines.append(line)
        lines += _ties(top, alone, lambda s: diff(f"alone_{top}", f"alone_{s}"), shown)
    without = of_kind("without")
    if without and "all" in tables:
        top = min(without, key=without.__getitem__)
        down = diff("all", f"without_{top}")
        line = (
            f"largest CEP reduction when removed: {SOURCES.get(top, top)} "
            f"({ceps['all']:.2f} -> {without[top]:.2f} m, {shown(down)})"
        )
        if not down.resolved:
            line += f"; with {down.n_drops} drops not told apart from no change"
        lines.append(line)
        lines += _ties(top, without, lambda s: diff(f"without_{top}", f"without_{s}"), shown)
    return lines


def _ties(
    top: str,
    ceps: Mapping[str, float],
    against: Callable[[str], CepDifference],
    shown: Callable[[CepDifference], str],
) -> list[str]:
    """The line naming the sources whose CEP cannot be told apart from ``top``'s."""
    close = [(s, against(s)) for s in ceps if s != top]
    close = [(s, d) for s, d in close if not d.resolved]
    if not close:
        return []
    n = close[0][1].n_drops
    return [
        f"  cannot be told apart from it with {n} drops: "
        + "; ".join(f"{SOURCES.get(s, s)} ({shown(d)})" for s, d in close)
    ]


def run_budget(
    scenario: Scenario,
    *,
    n_drops: int,
    root_seed: int,
    jobs: int,
    out_dir: Path,
    resume: bool = False,
    on_variant: Callable[[int, int, BudgetRow], None] | None = None,
    engine: str = "auto",
) -> ErrorBudget:
    """Fly the campaign of every variant of the error budget and gather the statistics.

    Parameters
    ----------
    scenario : Scenario
        The scenario as it is.
    n_drops : int
        Drops of each variant's campaign, >= 1.
    root_seed : int
        Root seed of each variant's campaign (the same for all, so that a source's draws are
        the same in every variant where it is on).
    jobs : int
        Worker processes, as in :func:`~dropsim.campaign.runner.run_campaign`.
    out_dir : Path
        Parent directory; variant ``v`` is written to ``out_dir / v`` (its parts and
        ``impacts.parquet``).
    resume : bool
        Continue an interrupted budget: finished variants are read back, an interrupted one
        is completed, the rest are flown.
    on_variant : callable or None
        Called as ``on_variant(done, total, row)`` after each variant's campaign.
    engine : str
        The loop that flies the drops, as in :func:`~dropsim.campaign.runner.run_campaign`.

    Returns
    -------
    ErrorBudget

    Raises
    ------
    dropsim.errors.ParameterError
        ``engine`` is not one of :data:`dropsim.campaign.drops.ENGINES`.
    dropsim.campaign.runner.CampaignError
        Bad arguments, or a campaign that was interrupted
        (:class:`~dropsim.campaign.runner.CampaignInterrupted`; finished variants and drops
        are on disk, ``resume=True`` continues).
    dropsim.io.atomic.ResultsError
        A variant's directory holds a campaign and ``resume`` is false, or another campaign.
    dropsim.io.atomic.FolderLockedError
        Another process is writing ``out_dir`` (a budget) or one of its variants.

    References
    ----------
    Slegers & Yakimenko (2011), section 6.
    """
    t_start = time.perf_counter()
    check_engine(engine)
    out_dir = Path(out_dir)
    variants = budget_variants(scenario)
    rows: list[BudgetRow] = []
    # The budget's folder is locked for the whole budget, each variant's by its campaign.
    with lock_folder(out_dir):
        for k, v in enumerate(variants, start=1):
            summary = run_campaign(
                v.scenario,
                n_drops=n_drops,
                root_seed=root_seed,
                jobs=jobs,
                out_dir=out_dir / v.name,
                resume=resume,
                engine=engine,
            )
            s = summary.stats
            row = BudgetRow(
                name=v.name,
                kind=v.kind,
                source=v.source,
                label=v.label,
                out_dir=summary.out_dir,
                impacts_path=summary.impacts_path,
                n_drops=s.n_drops,
                n_landed=s.n_landed,
                n_failed=s.n_failed,
                failures=s.failures,
                cep_m=s.cep_m,
                cep_ci_low_m=s.cep_ci_low_m,
                cep_ci_high_m=s.cep_ci_high_m,
                ci_level=s.ci_level,
                mean_miss_m=s.mean_miss_m,
                r90_m=s.r90_m,
                wall_time_s=summary.wall_time_s,
                stats=s,
            )
            rows.append(row)
            if on_variant is not None:
                on_variant(k, len(variants), row)
    tables = {r.name: read_impacts(r.impacts_path)[0] for r in rows}
    verdict = verdict_lines(tables, {r.name: r.cep_m for r in rows}, root_seed)
    return ErrorBudget(
        scenario_name=scenario.name,
        n_drops=n_drops,
        root_seed=root_seed,
        out_dir=out_dir,
        rows=tuple(rows),
        wall_time_s=time.perf_counter() - t_start,
        verdict=tuple(verdict),
    )
