"""Fly a sweep: one campaign per grid point and law, with common random numbers.

Every campaign of a sweep is an ordinary campaign (:func:`dropsim.campaign.runner.run_campaign`)
in its own folder ``OUT/campaigns/p<point>-<law>/``, with the sweep's root seed and drop count,
so ``jobs``, the dask backend, the crash handling and the resume of a campaign all apply, and
drop ``i`` draws the same numbers in every one of them (:mod:`dropsim.io.sweep_yaml`). When
every campaign is complete their rows are joined into ``OUT/sweep.parquet`` (a row per drop,
with the ``point``, ``law`` and ``point_<key>`` columns in front) and their statistics into
``OUT/summary.parquet`` (a row per point and law). Both are written atomically.

The folder ``OUT`` is locked while the sweep runs. ``OUT/sweep.json`` records what the sweep
is (the scenario file's text, the axes, the laws, the root seed); a sweep resumed in the
folder must be the same sweep, and each of its campaigns then runs exactly its missing drops.

Each point's statistics also compare every law with the first one on the same drops (paired:
:func:`dropsim.campaign.compare.compare_tables`), which the common random numbers make
meaningful: the CEP difference's interval is that of the paired bootstrap.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from dropsim._version import __version__
from dropsim.campaign import stats as _stats
from dropsim.campaign.compare import compare_tables
from dropsim.campaign.drops import check_engine
from dropsim.campaign.runner import CampaignSummary, Progress, run_campaign, shared_dask_scheduler
from dropsim.io.atomic import ResultsError, atomic_write, lock_folder
from dropsim.io.campaign_folder import (
    check_folder_manifest,
    read_described_table,
    scenario_sha256,
    write_described_table,
)
from dropsim.io.impacts_table import read_impacts
from dropsim.io.sweep_yaml import RATIO_KEY, LawVariant, SweepDesign, SweepPoint
from dropsim.sim import STATUSES

#: Files of a sweep folder.
SWEEP_TABLE = "sweep.parquet"
SUMMARY_TABLE = "summary.parquet"
SWEEP_MANIFEST = "sweep.json"
CAMPAIGNS_DIR = "campaigns"
#: Key of the sweep's description (JSON) in the tables' metadata.
SWEEP_METADATA_KEY = "dropsim.sweep"
_FORMAT = "dropsim-sweep/1"


class SweepMismatchError(ResultsError):
    """The output folder holds another sweep."""


@dataclass(frozen=True, kw_only=True)
class SweepCampaign:
    """One campaign of a sweep.

    Attributes
    ----------
    index : int
        Its place in the sweep (points slowest, then laws).
    point : SweepPoint
    law : LawVariant
    folder : str
        Its folder under ``OUT/campaigns/``.
    """

    index: int
    point: SweepPoint
    law: LawVariant
    folder: str


@dataclass(frozen=True, kw_only=True)
class SweepProgress:
    """What a running sweep reports: the campaign it is in and that campaign's progress."""

    campaign: SweepCampaign
    n_campaigns: int
    progress: Progress


@dataclass(frozen=True, kw_only=True)
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    out_dir, table_path, summary_path : Path
    summary : pandas.DataFrame
        The summary table (a row per point and law, see :func:`summary_frame`).
    n_drops : int
        Drops per campaign.
    n_campaigns : int
    n_run : int
        Drops flown by this invocation.
    wall_time_s : float
        Wall time of this invocation [s].
    """

    out_dir: Path
    table_path: Path
    summary_path: Path
    summary: pd.DataFrame
    n_drops: int
    n_campaigns: int
    n_run: int
    wall_time_s: float


def campaigns_of(design: SweepDesign) -> tuple[SweepCampaign, ...]:
    """The sweep's campaigns, points slowest then laws in their order."""
    out: list[SweepCampaign] = []
    width = max(3, len(str(len(design.points) - 1)))
    for point in design.points:
        for law in design.laws:
            out.append(
                SweepCampaign(
                    index=len(out),
                    point=point,
                    law=law,
                    folder=f"p{point.index:0{width}d}-{law.label}",
                )
            )
    return tuple(out)


def sweep_description(design: SweepDesign, *, root_seed: int) -> dict[str, Any]:
    """What identifies a sweep (``OUT/sweep.json`` and the tables' metadata)."""
    return {
        "format": _FORMAT,
        "scenario_file": str(design.path),
        "scenario_sha256": scenario_sha256(design.text),
        "root_seed": int(root_seed),
        "axes": [
            {"key": a.key, "values": list(a.values), "mean_only": a.mean_only} for a in design.axes
        ],
        "laws": [{"label": v.label, "law": v.law, "changes": dict(v.changes)} for v in design.laws],
        "trim_Vh_mps": design.base.trim_Vh_mps,
    }


def _check_manifest(out_dir: Path, description: dict[str, Any], *, resume: bool) -> None:
    check_folder_manifest(
        out_dir,
        SWEEP_MANIFEST,
        CAMPAIGNS_DIR,
        description,
        resume=resume,
        noun="sweep",
        manifest_kind="sweep",
        children_noun="sweep campaigns",
        mismatch=SweepMismatchError,
    )


def _write_json(path: Path, doc: dict[str, Any]) -> None:
    data = (json.dumps(doc, indent=1) + "\n").encode("utf-8")
    atomic_write(path, lambda f: f.write(data))


def _x_value(design: SweepDesign, point: SweepPoint) -> float:
    """The point's value on the plot's x axis: W / Vh when the wind speed is swept, else the
    first axis's value."""
    key, value = point.values[0]
    if key == "wind.speed_mps":
        return value / design.base.trim_Vh_mps
    return value


def x_label(design: SweepDesign) -> str:
    """Label of the plot's x axis."""
    key = design.axes[0].key
    if key in (RATIO_KEY, "wind.speed_mps"):
        what = "mean " if design.axes[0].mean_only else ""
        return f"{what}wind-to-airspeed ratio W / Vh [-] (Vh = {design.base.trim_Vh_mps:.3f} m/s)"
    return ("mean of " if design.axes[0].mean_only else "") + key


def summary_frame(
    design: SweepDesign,
    tables: list[tuple[SweepCampaign, pd.DataFrame]],
    root_seed: int,
) -> pd.DataFrame:
    """A row per point and law: the drops, the failures by status, the CEP with its bootstrap
    interval, R90, the mean miss, and the paired CEP difference to the first law.

    Columns: ``point``, ``law``, ``point_<key>`` per axis, ``x`` (the plot's abscissa),
    ``drops``, ``landed``, ``n_<status>`` per status, ``cep_m`` (the median radial miss about
    the target), ``cep_ci_low_m``, ``cep_ci_high_m``, ``r90_m``, ``mean_miss_m``,
    ``reference_law``, ``cep_diff_m`` / ``cep_diff_ci_low_m`` / ``cep_diff_ci_high_m`` (this
    law's CEP minus the reference law's, on the drops landed in both, paired bootstrap) and
    ``share_closer`` (the share of those drops that land closer than with the reference law).
    """
    rows = []
    reference: dict[int, pd.DataFrame] = {}
    for c, df in tables:
        s = _stats.campaign_stats(df, root_seed)
        counts = dict(s.failures)
        row: dict[str, Any] = {"point": c.point.index, "law": c.law.label}
        for axis, (_, value) in zip(design.axes, c.point.values, strict=True):
            row[axis.column] = value
        row["x"] = _x_value(design, c.point)
        row["drops"] = s.n_drops
        row["landed"] = s.n_landed
        for status in STATUSES:
            row[f"n_{status}"] = s.n_landed if status == "landed" else int(counts.get(status, 0))
        row.update(
            cep_m=s.cep_m,
            cep_ci_low_m=s.cep_ci_low_m,
            cep_ci_high_m=s.cep_ci_high_m,
            r90_m=s.r90_m,
            mean_miss_m=s.mean_miss_m,
            reference_law=design.laws[0].label,
        )
        ref = reference.setdefault(c.point.index, df)
        cmp = compare_tables(ref, root_seed, df, root_seed)
        row.update(
            cep_diff_m=cmp.cep_difference_m,
            cep_diff_ci_low_m=cmp.cep_difference_ci_m[0],
            cep_diff_ci_high_m=cmp.cep_difference_ci_m[1],
            share_closer=cmp.share_closer,
            paired=cmp.paired,
        )
        rows.append(row)
    return pd.DataFrame(rows)


def _metadata(design: SweepDesign, root_seed: int, n_drops: int) -> dict[bytes, bytes]:
    doc = {**sweep_description(design, root_seed=root_seed), "n_drops": n_drops}
    return {
        SWEEP_METADATA_KEY.encode(): json.dumps(doc).encode("utf-8"),
        b"dropsim.scenario_text": design.text.encode("utf-8"),
        b"dropsim.dropsim_version": __version__.encode(),
    }


def read_sweep(path: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A sweep table (``sweep.parquet`` or ``summary.parquet``) and its sweep description.

    Raises
    ------
    dropsim.io.atomic.ResultsError
        Not readable, or not a sweep table.
    """
    return read_described_table(path, SWEEP_METADATA_KEY, "sweep table")


def run_sweep(
    design: SweepDesign,
    *,
    n_drops: int,
    root_seed: int,
    jobs: int,
    out_dir: Path,
    backend: str = "loky",
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[SweepProgress], None] | None = None,
    on_campaign: Callable[[SweepCampaign, CampaignSummary], None] | None = None,
    on_warning: Callable[[str], None] | None = None,
    chunk_size: int | None = None,
    engine: str = "auto",
) -> SweepResult:
    """Fly every campaign of a sweep and write ``sweep.parquet`` and ``summary.parquet``.

    Parameters
    ----------
    design : SweepDesign
        From :func:`dropsim.io.sweep_yaml.load_sweep`.
    n_drops, root_seed, jobs, backend, scheduler, chunk_size, engine
        As for :func:`dropsim.campaign.runner.run_campaign`, the same for every campaign.
    out_dir : Path
        The sweep's folder.
    resume : bool
        Continue the sweep in ``out_dir`` (the same sweep: scenario text, axes, laws, seed).
    progress : callable or None
        Called with a :class:`SweepProgress` as each campaign's drops are written.
    on_campaign : callable or None
        Called with each campaign and its summary when it is complete (also for campaigns
        found complete on resume).
    on_warning : callable or None
        Receives one-line warnings of the campaigns (parts flown again).

    Raises
    ------
    SweepMismatchError
        ``resume`` and ``out_dir`` holds another sweep.
    dropsim.io.sweep_yaml.SweepError
        A point's scenario is not valid, or its truth depends on the law.
    dropsim.campaign.runner.CampaignInterrupted, dropsim.campaign.runner.CampaignError,
    dropsim.io.atomic.ResultsError
        As :func:`~dropsim.campaign.runner.run_campaign`; the campaigns done are kept.
    """
    t0 = time.perf_counter()
    check_engine(engine)
    campaigns = campaigns_of(design)
    scenarios = [design.scenario(c.point, c.law) for c in campaigns]  # every error up front
    out_dir = Path(out_dir)
    description = sweep_description(design, root_seed=root_seed)
    n_run = 0
    with (
        lock_folder(out_dir),
        shared_dask_scheduler(backend, scheduler, jobs) as scheduler,
    ):
        _check_manifest(out_dir, description, resume=resume)
        _write_json(out_dir / SWEEP_MANIFEST, description)
        tables: list[tuple[SweepCampaign, pd.DataFrame]] = []
        for c, sc in zip(campaigns, scenarios, strict=True):

            def report(p: Progress, c: SweepCampaign = c) -> None:
                if progress is not None:
                    progress(SweepProgress(campaign=c, n_campaigns=len(campaigns), progress=p))

            summary = run_campaign(
                sc,
                n_drops=n_drops,
                root_seed=root_seed,
                jobs=jobs,
                out_dir=out_dir / CAMPAIGNS_DIR / c.folder,
                backend=backend,
                scheduler=scheduler,
                resume=True,  # a fresh folder starts, a finished one is done (sweep.json checked)
                progress=report,
                chunk_size=chunk_size,
                on_warning=on_warning,
                engine=engine,
            )
            n_run += summary.n_run
            if on_campaign is not None:
                on_campaign(c, summary)
            df, _ = read_impacts(summary.impacts_path)
            tables.append((c, df))
        frames = []
        for c, df in tables:
            front = {"point": c.point.index, "law": c.law.label}
            for axis, (_, value) in zip(design.axes, c.point.values, strict=True):
                front[axis.column] = value
            head = pd.DataFrame({k: [v] * len(df) for k, v in front.items()})
            frames.append(pd.concat([head, df.reset_index(drop=True)], axis=1))
        table = pd.concat(frames, ignore_index=True)
        summary_df = summary_frame(design, tables, root_seed)
        meta = _metadata(design, root_seed, n_drops)
        table_path = out_dir / SWEEP_TABLE
        summary_path = out_dir / SUMMARY_TABLE
        write_described_table(table_path, table, meta)
        write_described_table(summary_path, summary_df, meta)
    return SweepResult(
        out_dir=out_dir,
        table_path=table_path,
        summary_path=summary_path,
        summary=summary_df,
        n_drops=n_drops,
        n_campaigns=len(campaigns),
        n_run=n_run,
        wall_time_s=time.perf_counter() - t0,
    )


def summary_lines(summary: pd.DataFrame, design: SweepDesign) -> list[str]:
    """The printed table: a line per point and law (CEP with its interval, R90, failures,
    the paired CEP difference to the first law)."""
    keys = [a.key for a in design.axes]
    width = max(len(v.label) for v in design.laws)
    head = "  ".join(keys)
    ref = design.laws[0].label
    out = [
        f"{head}  {'law':<{width}}  drops  CEP [m] (95 % CI)       R90 [m]  failed  "
        f"CEP - {ref} [m] (95 % CI, paired)"
    ]
    for _, r in summary.iterrows():
        values = "  ".join(f"{r[f'point_{k}']:>{len(k)}.4g}" for k in keys)
        failed = int(r["drops"] - r["landed"])
        if r["law"] == ref:
            diff = "-"
        elif math.isfinite(r["cep_diff_m"]):
            diff = (
                f"{r['cep_diff_m']:+7.2f} ({r['cep_diff_ci_low_m']:+.2f} to "
                f"{r['cep_diff_ci_high_m']:+.2f})"
            )
        else:
            diff = "n/a"
        out.append(
            f"{values}  {r['law']:<{width}}  {int(r['drops']):5d}  {r['cep_m']:7.2f} "
            f"({r['cep_ci_low_m']:6.2f}-{r['cep_ci_high_m']:6.2f})  {r['r90_m']:7.2f}  "
            f"{failed:6d}  {diff}"
        )
    return out


def design_line(design: SweepDesign, *, n_drops: int, root_seed: int, out_dir: Path) -> str:
    """What a sweep is about to fly: points, laws, drops, root seed, folder."""
    n_campaigns = len(design.points) * len(design.laws)
    return (
        f"sweep: {len(design.points)} points x {len(design.laws)} laws "
        f"({', '.join(v.label for v in design.laws)}) x {n_drops} drops = "
        f"{n_campaigns * n_drops} drops, root seed {root_seed}, into {out_dir}"
    )


def campaign_line(c: SweepCampaign, s: CampaignSummary, n_campaigns: int) -> str:
    """One finished campaign of a sweep: its point, law, CEP with interval and failures."""
    st = s.stats
    return (
        f"[{c.index + 1:>{len(str(n_campaigns))}}/{n_campaigns}] {c.point.label()} "
        f"{c.law.label}: CEP {st.cep_m:.2f} m ({st.cep_ci_low_m:.2f}-{st.cep_ci_high_m:.2f}), "
        f"failed {st.n_failed}, flown now {s.n_run} in {s.wall_time_s:.1f} s"
    )


def result_lines(result: SweepResult, design: SweepDesign, plot_path: Path) -> list[str]:
    """The end of a sweep: the table (:func:`summary_lines`), drops flown, where it is."""
    return [
        *summary_lines(result.summary, design),
        f"drops flown now: {result.n_run} of {result.n_campaigns * result.n_drops}; "
        f"wall time {result.wall_time_s:.1f} s",
        f"table: {result.table_path}  summary: {result.summary_path}  plot: {plot_path}",
    ]
