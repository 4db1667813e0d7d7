"""The results of dropsim's campaign analyses, as plain frozen dataclasses: dispersion
statistics, error budgets and comparisons.

:mod:`dropsim.campaign` computes them (:mod:`~dropsim.campaign.stats`,
:mod:`~dropsim.campaign.budget`, :mod:`~dropsim.campaign.compare`); the figures
(:mod:`dropsim.plots`), the maps (:mod:`dropsim.io.maps`), the report (:mod:`dropsim.report`)
and the command line read them. They live in a layer of their own, below both, so that every
reader takes the real types rather than a copy of their attributes, and they import nothing
but numpy: a result is data and the few lines that describe it.

Coordinates are the assumed-wind target frame of :mod:`dropsim.frames` (x *down range*, the
direction the assumed wind blows towards; y *cross range*, to its right; origin at the target);
the definitions of the statistics are those of :mod:`dropsim.campaign.stats`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dropsim.errors import ParameterError

__all__ = [
    "BudgetRow",
    "CepDifference",
    "Comparison",
    "DispersionStats",
    "DropChange",
    "Ellipse",
    "ErrorBudget",
    "RatioBin",
    "residual_share_line",
]

# =============================================================================================
# Dispersion statistics (dropsim.campaign.stats)
# =============================================================================================


@dataclass(frozen=True, kw_only=True)
class Ellipse:
    """A covariance-based containment ellipse in the target frame.

    Attributes
    ----------
    containment : float
        Fraction of a bivariate normal population inside the ellipse [-].
    center_x_m, center_y_m : float
        Centre (the mean point of impact): down range and cross range [m].
    semi_major_m, semi_minor_m : float
        Semi-axes [m].
    orientation_rad : float
        Angle of the major axis from the down-range axis towards the cross-range axis,
        in (-pi/2, pi/2] [rad].
    """

    containment: float
    center_x_m: float
    center_y_m: float
    semi_major_m: float
    semi_minor_m: float
    orientation_rad: float

    @property
    def label(self) -> str:
        """Legend text, e.g. ``"50 % ellipse"``."""
        return f"{100.0 * self.containment:g} % ellipse"

    def contains(self, x_m: ArrayLike, y_m: ArrayLike) -> NDArray[np.bool_]:
        """Whether each point (down range, cross range) [m] lies inside (or on) the ellipse."""
        dx = np.asarray(x_m, dtype=float) - self.center_x_m
        dy = np.asarray(y_m, dtype=float) - self.center_y_m
        c, s = math.cos(self.orientation_rad), math.sin(self.orientation_rad)
        u = c * dx + s * dy
        v = -s * dx + c * dy
        a, b = self.semi_major_m, self.semi_minor_m
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.asarray((u / a) ** 2 + (v / b) ** 2 <= 1.0)


@dataclass(frozen=True, kw_only=True)
class RatioBin:
    """CEP of the landed drops in one bin of wind-to-airspeed ratio.

    Attributes
    ----------
    label : str
        ``"<0.5"``, ``"0.5-0.75"``, ``"0.75-1.0"`` or ``">=1.0"``.
    lower, upper : float
        Bin edges [-], ``lower <= ratio < upper`` (infinite at the ends).
    n_landed : int
        Landed drops in the bin.
    cep_m : float
        CEP about the target of those drops [m]; NaN when the bin is empty.
    """

    label: str
    lower: float
    upper: float
    n_landed: int
    cep_m: float


@dataclass(frozen=True, kw_only=True)
class DispersionStats:
    """Summary statistics of a campaign's impacts (target frame, ``dropsim.campaign.stats``).

    Attributes
    ----------
    n_drops : int
        Rows in the table, landed or not.
    n_landed : int
        Drops included in the statistics.
    failures : tuple of (str, int)
        Count of excluded drops by status, sorted by status.
    failure_policy : str
        How failed drops are treated (``dropsim.campaign.stats.FAILURE_POLICY``).
    interpolation : str
        Quantile rule of every radius (``dropsim.campaign.stats.INTERPOLATION``).
    cep_m : float
        CEP about the target [m].
    cep_ci_low_m, cep_ci_high_m : float
        Percentile-bootstrap interval of the CEP [m].
    ci_level : float
        Level of that interval [-].
    n_bootstrap : int
        Resamples behind it.
    mean_miss_m : float
        Mean radial miss about the target of the landed drops [m].
    r90_m, r95_m : float
        Radii holding 90 % and 95 % of the impacts about the target [m].
    mpi_x_m, mpi_y_m : float
        Mean point of impact, down range and cross range of the target [m]; these are also
        the mean miss along and across the assumed wind.
    std_x_m, std_y_m : float
        Standard deviation (``ddof=1``) of the miss along and across the assumed wind [m].
    cep_mpi_m : float
        CEP about the mean point of impact [m] (the precision part, bias removed).
    r90_mpi_m, r95_mpi_m : float
        Radii about the mean point of impact holding 90 % and 95 % of the impacts [m].
    ellipses : tuple of Ellipse
        Containment ellipses for ``dropsim.campaign.stats.ELLIPSE_CONTAINMENTS`` (50 % and 95 %).
    by_wind_ratio : tuple of RatioBin
        CEP by wind-to-airspeed ratio bin; empty when no ratio was given.
    """

    n_drops: int
    n_landed: int
    failures: tuple[tuple[str, int], ...]
    failure_policy: str
    interpolation: str
    cep_m: float
    cep_ci_low_m: float
    cep_ci_high_m: float
    ci_level: float
    n_bootstrap: int
    mean_miss_m: float
    r90_m: float
    r95_m: float
    mpi_x_m: float
    mpi_y_m: float
    std_x_m: float
    std_y_m: float
    cep_mpi_m: float
    ellipses: tuple[Ellipse, ...]
    r90_mpi_m: float = math.nan
    r95_mpi_m: float = math.nan
    by_wind_ratio: tuple[RatioBin, ...]

    @property
    def n_failed(self) -> int:
        """Number of drops excluded from the statistics."""
        return self.n_drops - self.n_landed

    def ellipse(self, containment: float) -> Ellipse:
        """The ellipse of that containment (0.5 or 0.95)."""
        for e in self.ellipses:
            if math.isclose(e.containment, containment):
                return e
        raise KeyError(f"no {100 * containment:g} % ellipse; have {self.ellipses!r}")

    def lines(self, *, about: str = "target") -> list[str]:
        """Human-readable summary, one statistic a line.

        Parameters
        ----------
        about : {"target", "mpi"}
            Which CEP to put first.
        """
        if about not in ("target", "mpi"):
            raise ParameterError("about", f"expected 'target' or 'mpi', got {about!r}")
        pct = f"{100 * self.ci_level:g} %"
        cep_target = (
            f"CEP about target: {self.cep_m:.2f} m "
            f"({pct} CI {self.cep_ci_low_m:.2f}-{self.cep_ci_high_m:.2f} m, "
            f"bootstrap of {self.n_bootstrap})"
        )
        cep_mpi = f"CEP about mean point of impact: {self.cep_mpi_m:.2f} m"
        failed = ", ".join(f"{s} {n}" for s, n in self.failures) or "none"
        out = [
            f"drops: {self.n_drops}  landed: {self.n_landed}  failed: {self.n_failed} ({failed})",
            f"failure policy: {self.failure_policy}",
            *((cep_target, cep_mpi) if about == "target" else (cep_mpi, cep_target)),
            f"R90: {self.r90_m:.2f} m  R95: {self.r95_m:.2f} m (about target)"
            if about == "target"
            else f"R90: {self.r90_mpi_m:.2f} m  R95: {self.r95_mpi_m:.2f} m (about mean point "
            f"of impact; about target {self.r90_m:.2f} m, {self.r95_m:.2f} m)",
            f"mean point of impact: {self.mpi_x_m:+.2f} m down range, "
            f"{self.mpi_y_m:+.2f} m cross range",
            f"miss along wind: mean {self.mpi_x_m:+.2f} m, std {self.std_x_m:.2f} m; "
            f"across wind: mean {self.mpi_y_m:+.2f} m, std {self.std_y_m:.2f} m",
        ]
        for e in self.ellipses:
            out.append(
                f"{e.label}: semi-axes {e.semi_major_m:.2f} x {e.semi_minor_m:.2f} m, "
                f"major axis {math.degrees(e.orientation_rad):+.1f} deg from down range"
            )
        if self.by_wind_ratio:
            parts = [
                f"{b.label}: {b.cep_m:.2f} m (n={b.n_landed})"
                if b.n_landed
                else f"{b.label}: - (n=0)"
                for b in self.by_wind_ratio
            ]
            out.append("CEP by wind/airspeed ratio: " + "; ".join(parts))
        out.append(f"radius quantiles: {self.interpolation}")
        return out


# =============================================================================================
# Error budget (dropsim.campaign.budget)
# =============================================================================================


@dataclass(frozen=True, kw_only=True)
class BudgetRow:
    """The campaign of one variant and its statistics.

    Attributes
    ----------
    name, kind, source, label : str or None
        As in ``dropsim.campaign.budget.Variant``.
    out_dir : Path
        The variant's campaign directory.
    impacts_path : Path
        Its ``impacts.parquet``.
    n_drops, n_landed, n_failed : int
        Drops of the campaign; landed drops (those in the statistics); the others.
    failures : tuple of (str, int)
        Failed drops by status.
    cep_m : float
        CEP about the target [m].
    cep_ci_low_m, cep_ci_high_m : float
        Percentile-bootstrap interval of the CEP [m], at level ``ci_level``.
    ci_level : float
        Level of that interval [-] (0.95).
    mean_miss_m : float
        Mean radial miss distance from the target of the landed drops [m].
    r90_m : float
        Radius about the target holding 90 % of the landed drops [m].
    wall_time_s : float
        Wall time of the variant's campaign [s].
    stats : DispersionStats
        Every statistic of the campaign (``dropsim.campaign.stats.campaign_stats``).
    """

    name: str
    kind: str
    source: str | None
    label: str
    out_dir: Path
    impacts_path: Path
    n_drops: int
    n_landed: int
    n_failed: int
    failures: tuple[tuple[str, int], ...]
    cep_m: float
    cep_ci_low_m: float
    cep_ci_high_m: float
    ci_level: float
    mean_miss_m: float
    r90_m: float
    wall_time_s: float
    stats: DispersionStats


@dataclass(frozen=True, kw_only=True)
class ErrorBudget:
    """Outcome of ``dropsim.campaign.budget.run_budget``: one row per variant.

    Attributes
    ----------
    scenario_name : str
    n_drops : int
        Drops of every variant's campaign.
    root_seed : int
        Root seed shared by every variant.
    out_dir : Path
        Parent of the variants' directories.
    rows : tuple of BudgetRow
        In ``dropsim.campaign.budget.budget_variants`` order.
    wall_time_s : float
        Wall time of the whole budget [s].
    verdict : tuple of str
        The conclusions (``dropsim.campaign.budget.verdict_lines``): the largest source
        alone and the largest reduction when removed, each difference with its paired
        bootstrap interval.
    """

    scenario_name: str
    n_drops: int
    root_seed: int
    out_dir: Path
    rows: tuple[BudgetRow, ...]
    wall_time_s: float
    verdict: tuple[str, ...] = ()

    def row(self, name: str) -> BudgetRow:
        """The row of a variant by name (``"all"``, ``"alone_release"``, ...)."""
        for r in self.rows:
            if r.name == name:
                return r
        valid = ", ".join(r.name for r in self.rows)
        raise KeyError(f"no variant {name!r} (expected one of: {valid})")

    def _by_source(self, kind: str) -> dict[str, BudgetRow]:
        return {r.source: r for r in self.rows if r.kind == kind and r.source is not None}

    @property
    def residual_cep_m(self) -> float:
        """CEP of the ``none`` variant: the guidance's own residual [m]."""
        return self.row("none").cep_m

    @property
    def all_cep_m(self) -> float:
        """CEP of the scenario as it is [m] (``none``'s when it disperses nothing)."""
        names = {r.name for r in self.rows}
        return self.row("all" if "all" in names else "none").cep_m

    def increment_m(self, source: str) -> float:
        """CEP of ``alone_<source>`` minus the residual CEP [m]: what the source adds."""
        return self.row(f"alone_{source}").cep_m - self.residual_cep_m

    @property
    def dominant_alone(self) -> str | None:
        """The source whose ``alone`` variant has the largest CEP (``None``: no finite CEP)."""
        alone = {s: r.cep_m for s, r in self._by_source("alone").items() if math.isfinite(r.cep_m)}
        return max(alone, key=alone.__getitem__) if alone else None

    @property
    def dominant_removed(self) -> str | None:
        """The source whose removal lowers the CEP most, i.e. whose ``without`` variant has
        the smallest CEP (``None``: no finite CEP)."""
        without = {
            s: r.cep_m for s, r in self._by_source("without").items() if math.isfinite(r.cep_m)
        }
        return min(without, key=without.__getitem__) if without else None

    def lines(self) -> list[str]:
        """The budget as a text table, one variant a line, the residual first, each source
        alone with its increment over the residual, and the conclusions (``verdict``)."""
        pct = f"{100 * self.rows[0].ci_level:g} %" if self.rows else "95 %"
        width = max([len("variant"), *(len(r.label) for r in self.rows)])
        out = [
            f"error budget: {self.scenario_name}  {self.n_drops} drops a variant  "
            f"root seed {self.root_seed}",
            f"{'variant':<{width}}  {'CEP [m]':>8}  {'over resid. [m]':>15}  "
            f"{pct + ' CI [m]':>15}  {'mean miss [m]':>13}  {'R90 [m]':>8}  failures",
        ]
        residual = self.residual_cep_m
        for r in self.rows:
            ci = f"{r.cep_ci_low_m:.2f}-{r.cep_ci_high_m:.2f}"
            detail = ", ".join(f"{s} {n}" for s, n in r.failures)
            failed = f"{r.n_failed} ({detail})" if r.n_failed else "0"
            over = f"{r.cep_m - residual:+.2f}" if r.kind == "alone" else ""
            out.append(
                f"{r.label:<{width}}  {r.cep_m:>8.2f}  {over:>15}  {ci:>15}  "
                f"{r.mean_miss_m:>13.2f}  {r.r90_m:>8.2f}  {failed}"
            )
        share = residual_share_line(residual, self.all_cep_m)
        out += [share] if share else []
        out += list(self.verdict)
        if len(self.rows) == 1:
            out.append("the scenario disperses nothing: its CEP is the guidance's residual")
        out.append("CEP, mean miss and R90 about the target, failed drops excluded")
        return out


def residual_share_line(residual_cep_m: float, all_cep_m: float) -> str:
    """How much of the CEP with every source the guidance residual is ('' when undefined)."""
    if not (math.isfinite(all_cep_m) and all_cep_m > 0.0 and math.isfinite(residual_cep_m)):
        return ""
    return (
        f"guidance residual (no error at all): {residual_cep_m:.2f} m of the {all_cep_m:.2f} m "
        f"CEP with every source ({100.0 * residual_cep_m / all_cep_m:.0f} %)"
    )


# =============================================================================================
# Comparison of two campaigns (dropsim.campaign.compare)
# =============================================================================================


@dataclass(frozen=True, kw_only=True)
class DropChange:
    """One drop's miss in both campaigns.

    Attributes
    ----------
    drop_id : int
        The drop id (the same drop in both, since the tables are paired).
    miss_a_m, miss_b_m : float
        Radial miss about the target in A and in B [m].
    """

    drop_id: int
    miss_a_m: float
    miss_b_m: float

    @property
    def difference_m(self) -> float:
        """Miss in B minus miss in A [m]; negative when B lands closer."""
        return self.miss_b_m - self.miss_a_m


@dataclass(frozen=True, kw_only=True)
class Comparison:
    """Result of :func:`dropsim.campaign.compare.compare_tables` (B against A).

    Attributes
    ----------
    paired : bool
        Whether the tables are paired (same root seed, identical sampled inputs per common
        drop id). The paired statistics below are NaN / empty when not.
    unpaired_reason : str
        Why they are not paired, one clause (empty when paired).
    differing_inputs : tuple of str
        Sampled input columns whose values differ for some common drop id.
    by_design : tuple of str
        Those of them that differ by design (the caller's ``by_design``: drawn from the same
        streams with another distribution); the tables are paired despite them.
    root_seed_a, root_seed_b : int
        The tables' root seeds.
    n_drops_a, n_drops_b : int
        Rows of each table.
    n_landed_a, n_landed_b : int
        Landed drops of each table.
    n_common : int
        Drop ids present in both tables.
    n_landed_both : int
        Drop ids landed in both (the paired sample).
    cep_a_m, cep_b_m : float
        CEP about the target [m] of the compared drops: the drops landed in both when paired,
        every landed drop of each table otherwise.
    cep_a_ci_m, cep_b_ci_m : (float, float)
        Percentile-bootstrap intervals of those CEPs [m].
    ci_level : float
        Level of every interval [-].
    n_bootstrap : int
        Resamples behind every interval.
    mean_difference_m, median_difference_m : float
        Mean and median of the per-drop miss difference B - A [m] (paired).
    mean_difference_ci_m, median_difference_ci_m : (float, float)
        Their bootstrap intervals [m].
    share_closer : float
        Fraction of the paired drops that land strictly closer in B [-].
    share_farther : float
        Fraction that land strictly farther in B [-] (the rest are ties).
    cep_difference_m : float
        CEP of B minus CEP of A on the paired drops [m].
    cep_difference_ci_m : (float, float)
        Its paired bootstrap interval (drop ids resampled jointly) [m].
    top_changes : tuple of DropChange
        The paired drops with the largest nonzero ``|B - A|`` (at most
        :data:`dropsim.campaign.compare.N_TOP_CHANGES`), largest first, ties by drop id;
        empty when none changed.
    mannwhitney_u : float
        Mann-Whitney U statistic of B's landed misses against A's (unpaired), NaN when paired.
    mannwhitney_p : float
        Its two-sided p-value, NaN when paired.
    """

    paired: bool
    unpaired_reason: str
    differing_inputs: tuple[str, ...]
    root_seed_a: int
    root_seed_b: int
    n_drops_a: int
    n_drops_b: int
    n_landed_a: int
    n_landed_b: int
    n_common: int
    n_landed_both: int
    cep_a_m: float
    cep_b_m: float
    cep_a_ci_m: tuple[float, float]
    cep_b_ci_m: tuple[float, float]
    ci_level: float
    n_bootstrap: int
    mean_difference_m: float = math.nan
    mean_difference_ci_m: tuple[float, float] = (math.nan, math.nan)
    median_difference_m: float = math.nan
    median_difference_ci_m: tuple[float, float] = (math.nan, math.nan)
    share_closer: float = math.nan
    share_farther: float = math.nan
    cep_difference_m: float = math.nan
    cep_difference_ci_m: tuple[float, float] = (math.nan, math.nan)
    top_changes: tuple[DropChange, ...] = ()
    mannwhitney_u: float = math.nan
    mannwhitney_p: float = math.nan
    by_design: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.paired == bool(self.unpaired_reason):
            raise ParameterError("unpaired_reason", "expected a reason exactly when not paired")
        if not 0.0 < self.ci_level < 1.0:
            raise ParameterError("ci_level", f"expected 0 < level < 1, got {self.ci_level!r}")

    def lines(self) -> list[str]:
        """Human-readable summary, one statistic a line (B - A throughout)."""
        pct = f"{100 * self.ci_level:g} %"

        def ci(v: tuple[float, float]) -> str:
            return f"{pct} CI [{v[0]:+.2f}, {v[1]:+.2f}] m"

        def ci_abs(v: tuple[float, float]) -> str:
            return f"{pct} CI {v[0]:.2f}-{v[1]:.2f} m"

        out = [
            f"drops: A {self.n_drops_a} ({self.n_drops_a - self.n_landed_a} failed), "
            f"B {self.n_drops_b} ({self.n_drops_b - self.n_landed_b} failed); "
            f"{self.n_common} drop ids in both, {self.n_landed_both} landed in both",
        ]
        if self.paired:
            same = (
                "the same seed streams per drop id; differing by design: "
                f"{', '.join(self.by_design)} (drawn with another distribution)"
                if self.by_design
                else "identical sampled inputs per drop id"
            )
            out += [
                f"paired: root seed {self.root_seed_a}, {same}; "
                f"statistics of the {self.n_landed_both} drops landed in both",
                f"CEP about target: A {self.cep_a_m:.2f} m ({ci_abs(self.cep_a_ci_m)}), "
                f"B {self.cep_b_m:.2f} m ({ci_abs(self.cep_b_ci_m)})",
                f"CEP difference B - A: {self.cep_difference_m:+.2f} m "
                f"({ci(self.cep_difference_ci_m)}, paired bootstrap of {self.n_bootstrap})",
                f"miss difference B - A: mean {self.mean_difference_m:+.2f} m "
                f"({ci(self.mean_difference_ci_m)}), median {self.median_difference_m:+.2f} m "
                f"({ci(self.median_difference_ci_m)})",
                f"closer in B: {100 * self.share_closer:.1f} % of drops, farther: "
                f"{100 * self.share_farther:.1f} %, "
                f"unchanged: {100 * (1 - self.share_closer - self.share_farther):.1f} %",
                f"largest changes (top {len(self.top_changes)} by |B - A|):"
                if self.top_changes
                else "largest changes: none, every paired drop lands where it did",
            ]
            out += [
                f"  drop {c.drop_id}: A {c.miss_a_m:.2f} m, B {c.miss_b_m:.2f} m, "
                f"B - A {c.difference_m:+.2f} m"
                for c in self.top_changes
            ]
        else:
            out += [
                f"not paired: {self.unpaired_reason}; comparing the distributions of the "
                f"landed misses instead",
                f"CEP about target: A {self.cep_a_m:.2f} m ({ci_abs(self.cep_a_ci_m)}, "
                f"n={self.n_landed_a}), B {self.cep_b_m:.2f} m ({ci_abs(self.cep_b_ci_m)}, "
                f"n={self.n_landed_b})",
                f"Mann-Whitney U (two-sided) of the misses: U = {self.mannwhitney_u:.1f}, "
                f"p = {self.mannwhitney_p:.3g}",
            ]
        return out


@dataclass(frozen=True, kw_only=True)
class CepDifference:
    """CEP(B) - CEP(A) on the drops landed in both, with its paired bootstrap interval.

    Attributes
    ----------
    difference_m : float
        CEP of B minus CEP of A [m] (NaN without a drop landed in both).
    ci_m : (float, float)
        Its percentile-bootstrap interval [m], drop ids resampled jointly.
    n_drops : int
        The drops landed in both.
    """

    difference_m: float
    ci_m: tuple[float, float]
    n_drops: int

    @property
    def resolved(self) -> bool:
        """Whether the interval excludes 0 (B's CEP told apart from A's at its level)."""
        lo, hi = self.ci_m
        return bool(lo > 0.0 or hi < 0.0)
