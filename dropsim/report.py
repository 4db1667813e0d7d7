"""A campaign as one self-contained HTML file: statistics, figures, worst drops, failures.

The page has no external resource of any kind: the figures are PNGs embedded as ``data:``
URIs, the style sheet is inline, there is no script. It reads offline and can be mailed.

This module composes the statistics (:mod:`dropsim.campaign.stats`), the figures
(:mod:`dropsim.plots`) and the tables (:mod:`dropsim.io`), so it sits in its own layer
between those and the command line.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dropsim._version import __version__
from dropsim.campaign.stats import campaign_stats
from dropsim.io.atomic import ResultsError
from dropsim.io.campaign_folder import read_run_log
from dropsim.io.impacts_table import IMPACTS, ImpactsMetadata, read_impacts
from dropsim.io.scenario_identity import name_and_wind_heading, resolved_part
from dropsim.plots import cep_plot, miss_histogram
from dropsim.summaries import DispersionStats, residual_share_line

#: Drops listed in the "worst drops" table.
N_WORST = 10
#: Input columns shown for each worst drop: (column, heading, factor, decimals).
_INPUTS = (
    ("release_north_m", "release N [m]", 1.0, 1),
    ("release_east_m", "release E [m]", 1.0, 1),
    ("release_altitude_m", "release alt [m]", 1.0, 1),
    ("wind_speed_mps", "W [m/s]", 1.0, 2),
    ("wind_towards_rad", "wind towards [deg]", 180.0 / math.pi, 1),
    ("wind_ground_increment_mps", "WF [m/s]", 1.0, 2),
    ("wind_to_airspeed_ratio", "W/Vh [-]", 1.0, 2),
)
#: Result columns of the worst-drops table: (column, heading, factor, decimals).
_RESULTS = (
    ("miss_m", "miss [m]", 1.0, 1),
    ("miss_downwind_m", "along wind [m]", 1.0, 1),
    ("miss_crosswind_m", "across wind [m]", 1.0, 1),
    ("impact_time_s", "flight time [s]", 1.0, 1),
)

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", Helvetica, Arial, sans-serif;
       margin: 1.5em auto; max-width: 1100px; color: #222; line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.6em; margin-bottom: 0.1em; }
h2 { font-size: 1.2em; border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
.sub { color: #666; margin-top: 0; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.6em; text-align: right; }
th { background: #f4f4f4; }
td.l, th.l { text-align: left; }
.figs { display: flex; flex-wrap: wrap; gap: 1em; align-items: flex-start; }
.figs figure { margin: 0; flex: 1 1 420px; max-width: 540px; }
.figs img { width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.85em; color: #555; }
pre { background: #f8f8f8; border: 1px solid #e4e4e4; padding: 0.8em; overflow-x: auto;
      font-size: 0.82em; }
.key { display: grid; grid-template-columns: max-content auto; gap: 0.1em 1.2em; }
.key dt { color: #555; } .key dd { margin: 0; }
.partial { background: #fff3cd; border: 1px solid #e0c36c; padding: 0.5em 0.8em; }
"""


class ReportError(ValueError):
    """A report that cannot be made; the message is one line."""


@dataclass(frozen=True, kw_only=True)
class BudgetEntry:
    """One variant of an error budget read back from its directory."""

    name: str
    label: str
    stats: DispersionStats


@dataclass(frozen=True, kw_only=True)
class Budget:
    """An error budget read back: its variants in the budget's order, and its conclusions
    (the residual's share, the largest sources with their intervals)."""

    entries: tuple[BudgetEntry, ...]
    conclusions: tuple[str, ...]


def _png_data_uri(fig: Any, dpi: int = 110) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _fmt(value: Any, digits: int = 2) -> str:
    if value is None:
        return "-"
    if isinstance(value, float | np.floating):
        return f"{float(value):.{digits}f}" if math.isfinite(float(value)) else "-"
    return str(value)


def _table(head: Sequence[str], rows: Sequence[Sequence[Any]], left: int = 1) -> str:
    """An HTML table; the first ``left`` columns are left-aligned; cells are escaped."""

    def cell(tag: str, i: int, v: Any) -> str:
        cls = ' class="l"' if i < left else ""
        return f"<{tag}{cls}>{html.escape(str(v))}</{tag}>"

    out = ["<table>", "<tr>" + "".join(cell("th", i, h) for i, h in enumerate(head)) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(cell("td", i, v) for i, v in enumerate(r)) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def read_budget(budget_dir: Path, meta: ImpactsMetadata, source: Path) -> Budget:
    """The error budget of the campaign ``meta`` describes (``dropsim budget --out DIR``):
    its variants in the budget's order (the residual, each source alone, each removed, all)
    and its verdict.

    Parameters
    ----------
    budget_dir : Path
        The budget's directory.
    meta : ImpactsMetadata
        The reported campaign's metadata: the budget must be of its scenario.
    source : Path
        The reported table, named in errors.

    Raises
    ------
    ReportError
        Not a budget directory, a variant missing or unreadable, or the budget of another
        scenario (a variant's resolved scenario is not the one this campaign's budget flies).
    """
    from dropsim.campaign.budget import budget_variants, verdict_lines
    from dropsim.campaign.runner import campaign_identity
    from dropsim.io.campaign_folder import stored_identity_digest
    from dropsim.io.fields import ScenarioError
    from dropsim.io.scenario_identity import scenario_from_stored_text

    budget_dir = Path(budget_dir)
    if not budget_dir.is_dir():
        raise ReportError(f"--budget: {budget_dir} is not a directory")
    if not any(budget_dir.glob(f"*/{IMPACTS}")):
        raise ReportError(f"--budget: {budget_dir} holds no variant (no */{IMPACTS})")
    try:
        scenario = scenario_from_stored_text(meta.scenario_text, str(source))
    except ScenarioError as exc:
        raise ReportError(f"--budget: {exc}") from None
    entries, tables, root_seed = [], {}, meta.root_seed
    for v in budget_variants(scenario):
        try:
            df, m = read_impacts(budget_dir / v.name)
        except ResultsError as exc:
            raise ReportError(
                f"--budget: {budget_dir} is not the budget of {scenario.name} ({source}): "
                f"its variant {v.name}: {exc}"
            ) from None
        expected, _ = campaign_identity(v.scenario, root_seed=m.root_seed, n_drops=m.n_drops)
        if stored_identity_digest(m.scenario_text) != expected.scenario_sha256:
            raise ReportError(
                f"--budget: {budget_dir} is not the budget of {scenario.name} ({source}): "
                f"its variant {v.name} flies another scenario than {v.label} of it"
            )
        entries.append(
            BudgetEntry(name=v.name, label=v.label, stats=campaign_stats(df, m.root_seed))
        )
        tables[v.name] = df
        root_seed = m.root_seed  # (every variant's: one budget, one seed)
    ceps = {e.name: e.stats.cep_m for e in entries}
    share = residual_share_line(ceps["none"], ceps.get("all", ceps["none"]))
    verdict = verdict_lines(tables, ceps, root_seed)
    return Budget(entries=tuple(entries), conclusions=(*([share] if share else []), *verdict))


def _worst_rows(df: pd.DataFrame, n: int) -> tuple[list[str], list[list[str]]]:
    landed = df[df["status"] == "landed"].sort_values("miss_m", ascending=False, kind="stable")
    cols = [col for col in (*_RESULTS, *_INPUTS) if col[0] in df.columns]
    head = ["drop", *(col[1] for col in cols)]
    rows = []
    for rec in landed.head(n).to_dict("records"):
        row = [str(int(rec["drop_id"]))]
        row += [_fmt(float(rec[c]) * f, digits) for c, _, f, digits in cols]
        rows.append(row)
    return head, rows


def _stats_rows(stats: DispersionStats, about: str) -> list[list[str]]:
    pct = f"{100 * stats.ci_level:g} %"
    target = [
        "CEP about target",
        f"{stats.cep_m:.2f} m",
        f"{pct} CI {stats.cep_ci_low_m:.2f}-{stats.cep_ci_high_m:.2f} m "
        f"(bootstrap of {stats.n_bootstrap})",
    ]
    mpi = ["CEP about mean point of impact", f"{stats.cep_mpi_m:.2f} m", "bias removed"]
    rows = [target, mpi] if about == "target" else [mpi, target]
    rows += [
        ["R90 / R95 about target", f"{stats.r90_m:.2f} / {stats.r95_m:.2f} m", ""],
        [
            "mean point of impact",
            f"{stats.mpi_x_m:+.2f} m down range, {stats.mpi_y_m:+.2f} m cross range",
            "the mean miss along / across the assumed wind",
        ],
        [
            "spread (1 sigma)",
            f"{stats.std_x_m:.2f} m along, {stats.std_y_m:.2f} m across the wind",
            "",
        ],
        ["mean miss", f"{stats.mean_miss_m:.2f} m", "about target"],
    ]
    for e in stats.ellipses:
        rows.append(
            [
                e.label,
                f"{e.semi_major_m:.2f} x {e.semi_minor_m:.2f} m",
                f"major axis {math.degrees(e.orientation_rad):+.1f} deg from down range",
            ]
        )
    return rows


def _wall_time(out_dir: Path) -> str:
    log = read_run_log(out_dir)
    if not log:
        return "not recorded (table written before dropsim recorded run times)"
    total = sum(float(r.get("wall_time_s", 0.0)) for r in log)
    parts = " + ".join(f"{float(r.get('wall_time_s', 0.0)):.1f}" for r in log)
    runs = f" over {len(log)} runs ({parts} s)" if len(log) > 1 else ""
    return f"{total:.1f} s{runs}"


def build_report(
    results: Path,
    *,
    about: str = "target",
    budget_dir: Path | None = None,
    n_worst: int = N_WORST,
) -> str:
    """The HTML text of the report of an impacts table.

    Parameters
    ----------
    results : Path
        ``impacts.parquet`` (or its campaign directory).
    about : {"target", "mpi"}
        Centre of the CEP drawn and listed first.
    budget_dir : Path or None
        An error budget's output directory, for the budget table.
    n_worst : int
        Rows of the worst-drops table.

    Raises
    ------
    ReportError, dropsim.io.atomic.ResultsError
        One line.
    """
    if about not in ("target", "mpi"):
        raise ReportError(f"about: expected 'target' or 'mpi', got {about!r}")
    results = Path(results)
    df, meta = read_impacts(results)
    out_dir = results if results.is_dir() else results.parent
    budget = read_budget(budget_dir, meta, results) if budget_dir is not None else None
    stats = campaign_stats(df, meta.root_seed)
    name, wind_heading = name_and_wind_heading(meta.scenario_text)
    return _page(
        df,
        meta,
        stats,
        name or "campaign",
        out_dir,
        wind_towards_rad=wind_heading,
        about=about,
        budget=budget,
        n_worst=n_worst,
    )


def _page(
    df: pd.DataFrame,
    meta: ImpactsMetadata,
    stats: DispersionStats,
    name: str,
    out_dir: Path,
    *,
    wind_towards_rad: float | None,
    about: str,
    budget: Budget | None,
    n_worst: int,
) -> str:
    esc = html.escape
    x = df["miss_downwind_m"].to_numpy(dtype=float)
    y = df["miss_crosswind_m"].to_numpy(dtype=float)
    ratio = (
        df["wind_to_airspeed_ratio"].to_numpy(dtype=float)
        if "wind_to_airspeed_ratio" in df.columns
        else None
    )
    landed = df["status"].to_numpy() == "landed"
    disp = _png_data_uri(
        cep_plot(
            x,
            y,
            stats,
            about=about,
            scenario_name=name,
            wind_towards_rad=wind_towards_rad,
            colour_by=ratio,
        )
    )
    hist = _png_data_uri(
        miss_histogram(
            df["miss_m"].to_numpy(dtype=float)[landed],
            stats,
            about=about,
            downrange_m=x[landed],
            crossrange_m=y[landed],
        )
    )
    parts: list[str] = []
    add = parts.append
    add("<!DOCTYPE html>")
    add('<html lang="en"><head><meta charset="utf-8">')
    add('<meta name="viewport" content="width=device-width, initial-scale=1">')
    add(f"<title>{esc(name)}: dropsim report</title>")
    add(f"<style>{_CSS}</style></head><body>")
    add(f"<h1>{esc(name)}</h1>")
    generated = _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    add(
        f'<p class="sub">dropsim campaign report: {stats.n_drops} drops, '
        f"{stats.n_landed} landed; generated {esc(generated)} by dropsim "
        f"{esc(__version__)}</p>"
    )

    add("<h2>Run</h2>")
    failed = ", ".join(f"{s} {n}" for s, n in stats.failures) or "none"
    meta_rows = [
        ("impacts table", str(out_dir / IMPACTS)),
        ("dropsim version of the run", meta.dropsim_version),
        ("table schema version", str(meta.schema_version)),
        ("root seed", str(meta.root_seed)),
        ("drops", f"{meta.n_drops} ({stats.n_landed} landed, {stats.n_failed} failed: {failed})"),
        ("wall time", _wall_time(out_dir)),
    ]
    add('<dl class="key">')
    for k, v in meta_rows:
        add(f"<dt>{esc(k)}</dt><dd>{esc(v)}</dd>")
    add("</dl>")

    add("<h2>Dispersion</h2>")
    add('<div class="figs">')
    add(
        f'<figure><img src="{disp}" alt="impact dispersion" width="540">'
        "<figcaption>Impacts in the assumed-wind target frame (down range up the page), "
        "coloured by W/Vh, with the CEP circle and the containment ellipses.</figcaption>"
        "</figure>"
    )
    add(
        f'<figure><img src="{hist}" alt="miss histogram" width="500">'
        f"<figcaption>Radial miss about the {'target' if about == 'target' else 'MPI'} "
        "with CEP, R90 and R95.</figcaption></figure>"
    )
    add("</div>")

    add("<h2>Statistics</h2>")
    add(_table(["statistic", "value", "note"], _stats_rows(stats, about), left=3))
    if stats.by_wind_ratio:
        add("<p>CEP about the target by wind-to-airspeed ratio W/Vh:</p>")
        add(
            _table(
                ["W/Vh bin", "landed drops", "CEP [m]"],
                [[b.label, b.n_landed, _fmt(b.cep_m)] for b in stats.by_wind_ratio],
            )
        )
    add(
        f"<p class='sub'>{esc(stats.failure_policy)}. Radius quantiles: "
        f"{esc(stats.interpolation)}.</p>"
    )

    add(f"<h2>Worst {min(n_worst, stats.n_landed)} drops and their inputs</h2>")
    head, rows = _worst_rows(df, n_worst)
    add(_table(head, rows))
    add(
        "<p class='sub'>Rerun one with <code>dropsim fly SCENARIO --drop N</code> "
        "(the same drop, bit for bit).</p>"
    )

    add("<h2>Failures</h2>")
    bad = df[df["status"] != "landed"]
    if len(bad):
        add(
            _table(
                ["drop", "status", "message"],
                [[int(r["drop_id"]), r["status"], r["message"]] for r in bad.to_dict("records")],
                left=3,
            )
        )
    else:
        add("<p>None: every drop landed.</p>")

    if budget is not None:
        add("<h2>Error budget</h2>")
        rows_b = [
            [
                b.label,
                _fmt(b.stats.cep_m),
                f"{_fmt(b.stats.cep_ci_low_m)}-{_fmt(b.stats.cep_ci_high_m)}",
                _fmt(b.stats.mean_miss_m),
                _fmt(b.stats.r90_m),
                b.stats.n_failed,
            ]
            for b in budget.entries
        ]
        add(
            _table(
                ["variant", "CEP [m]", "95 % CI [m]", "mean miss [m]", "R90 [m]", "failed"],
                rows_b,
            )
        )
        add(
            "<p class='sub'>Each variant flies the same drops with only the named error "
            "sources on; CEP, mean miss and R90 about the target.</p>"
        )
        add(
            "<ul>"
            + "".join(f"<li>{esc(line.strip())}</li>" for line in budget.conclusions)
            + "</ul>"
        )

    add("<h2>Scenario (resolved)</h2>")
    resolved = resolved_part(meta.scenario_text) or meta.scenario_text
    add(f"<pre>{esc(resolved)}</pre>")
    add("<details><summary>Scenario file as written</summary>")
    source = meta.scenario_text[: len(meta.scenario_text) - len(resolved)].rstrip("\n")
    add(f"<pre>{esc(source or '(not stored)')}</pre></details>")
    add("</body></html>")
    return "\n".join(parts) + "\n"
