"""The briefing card: one printable page a crew takes on the run-in.

From a finished plan of a scenario with a run-in (:mod:`dropsim.campaign.release_window`) the
card gives the CARP and the release window's two ends in decimal degrees, degrees-minutes-
seconds and MGRS (:mod:`dropsim.io.grid_refs`), the run-in's heading, track and speeds, the
release altitude above sea level and above the ground, the winds the plan used (their source
and, where known, their time), p at the CARP with its Wilson interval, the dispersion of the
CARP's drops (CEP and R95 about the target) and the plan's map with the track and the window
drawn on it. The page is self-contained (the map inline, no script, no external resource) and
prints on one A4 or letter sheet.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dropsim.campaign.plan import POINTS, read_plan_of
from dropsim.campaign.release_window import ReleaseWindow, plan_window, stick_stretch
from dropsim.io.geodesy import Site, ned_to_geodetic
from dropsim.io.grid_refs import GridRef, grid_ref
from dropsim.report import _table

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.artist import Artist
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from dropsim.scenario import Scenario

#: Colours of the run-in on the map: the track, and the window on it.
TRACK_COLOUR = "#555555"
WINDOW_COLOUR = "#1f77b4"


class BriefError(ValueError):
    """A card that cannot be made (no site, no CARP); the message is one line."""


@dataclass(frozen=True, kw_only=True)
class Dispersion:
    """The dispersion of the drops flown at the CARP (about the target).

    Attributes
    ----------
    n_drops, n_landed : int
    cep_m, r95_m : float
        Radius about the target holding 50 % and 95 % of the drops [m].
    median_miss_m : float
    """

    n_drops: int
    n_landed: int
    cep_m: float
    r95_m: float
    median_miss_m: float


@dataclass(frozen=True, kw_only=True)
class BriefingCard:
    """What the card shows (:func:`briefing_card`); positions as :class:`GridRef`."""

    scenario_name: str
    plan_dir: str
    carp: GridRef
    enter: GridRef
    leave: GridRef
    window: ReleaseWindow
    release_altitude_agl_m: float
    release_altitude_msl_m: float
    radius_m: float
    probability: float
    p: float
    p_ci_low: float
    p_ci_high: float
    p_drops: int
    winds: tuple[tuple[str, str], ...]
    dispersion: Dispersion | None
    map_uri: str
    stick: tuple[int, float, tuple[float, float] | None] | None = None


def draw_run_in(ax: Axes, window: ReleaseWindow, span_m: float) -> list[Any]:
    """Draw the run-in track (``span_m`` either side of its reference point), the window on
    it, its ends and the best point on an axes in (east, north) metres; returns the legend
    handles."""
    from matplotlib.lines import Line2D

    a, b = window.position(-span_m), window.position(span_m)
    ax.plot([a[1], b[1]], [a[0], b[0]], color=TRACK_COLOUR, ls="--", lw=1.2, zorder=4)
    ax.annotate(
        "",
        xy=(b[1], b[0]),
        xytext=window.position(0.9 * span_m)[::-1],
        arrowprops={"arrowstyle": "-|>", "color": TRACK_COLOUR, "lw": 1.2},
        zorder=4,
    )
    (n1, e1), (n2, e2) = window.position(window.enter_m), window.position(window.leave_m)
    ax.plot([e1, e2], [n1, n2], color=WINDOW_COLOUR, lw=4.5, solid_capstyle="butt", zorder=7)
    ax.plot([e1, e2], [n1, n2], ls="", marker="|", ms=14, mew=2.5, color="k", zorder=8)
    handles: list[Any] = [
        Line2D(
            [], [], color=TRACK_COLOUR, ls="--", lw=1.2,
            label=f"run-in track {math.degrees(window.track_rad) % 360.0:.0f} deg "
            f"(heading {math.degrees(window.heading_rad) % 360.0:.0f} deg)",
        ),
        Line2D(
            [], [], color=WINDOW_COLOUR, lw=4.5,
            label=f"release window {window.enter_m:+.0f} to {window.leave_m:+.0f} m "
            f"({window.duration_s:.1f} s)",
        ),
    ]  # fmt: skip
    best = window.best
    if best is not None:
        ax.plot(best.east_m, best.north_m, marker="o", ms=11, mfc="none", mec="k", mew=2, zorder=8)
        handles.append(
            Line2D(
                [], [], marker="o", mfc="none", mec="k", mew=2, ls="",
                label=f"best point on the track: p = {best.p:.2f}",
            )
        )  # fmt: skip
    return handles


def card_map(
    scenario: Scenario, plan_dir: Path, doc: dict[str, Any], window: ReleaseWindow
) -> Figure:
    """The plan's map (:func:`dropsim.plots.plan_plot`) with the run-in and its window, and the
    scenario's drop zone where it has one (:func:`dropsim.plots.draw_drop_zone`)."""
    import pyarrow.parquet as pq

    from dropsim.campaign.plan import TABLE
    from dropsim.plots import draw_drop_zone, plan_plot

    table = pq.read_table(Path(plan_dir) / TABLE).to_pandas()
    points = {
        mode: {c: table.loc[table["mode"] == mode, src].to_numpy() for c, src in _MAP_COLUMNS}
        for mode in doc["regions"]
    }
    s, nom = doc["settings"], scenario.nominal
    alt, wn, we = nom.wind.arrays(None)
    fig = plan_plot(
        points,
        doc["regions"],
        target_north_m=nom.target_north_m,
        target_east_m=nom.target_east_m,
        radius_m=float(s["radius_m"]),
        probability=float(s["probability"]),
        drops_per_point=int(s["drops_per_point"]),
        wind_altitude_m=alt,
        wind_north_mps=wn,
        wind_east_mps=we,
        release_altitude_m=nom.release_altitude_m,
        title=f"{scenario.name}: run-in and release window",
    )
    zone = scenario.drop_zone
    hazards = [] if zone is None else [(f"hazard {h.name}", h.rings_ned) for h in zone.hazards]
    handles = [] if zone is None else draw_drop_zone(fig.axes[0], zone.boundary.rings_ned, hazards)
    add_run_in(fig, window, float(doc["regions"]["guided"]["bound"]["radius_m"]), handles)
    return fig


def add_run_in(
    fig: Figure, window: ReleaseWindow, bound_radius_m: float, more: Sequence[Artist] = ()
) -> None:
    """Draw the run-in and its window on a plan's map (:func:`dropsim.plots.plan_plot`'s
    figure), across the bound searched, and add them to its legend (after ``more``, other
    artists drawn on the map)."""
    ax = fig.axes[0]
    handles = draw_run_in(ax, window, 1.2 * bound_radius_m)
    legend = ax.get_legend()
    old = list(legend.legend_handles) if legend is not None else []
    ax.legend(
        handles=[*old, *more, *handles],
        loc="upper center",
        bbox_to_anchor=(0.5, -0.09),
        ncol=2,
        fontsize=8,
        framealpha=0.9,
    )


_MAP_COLUMNS = (
    ("north_m", "release_north_m"),
    ("east_m", "release_east_m"),
    ("p", "p"),
    ("outcome", "outcome"),
)


def _png_uri(fig: Figure) -> str:
    """The figure as an inline PNG, cropped to its drawing (the card has no room to spare)."""
    import base64
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _pairs(rows: list[list[str]]) -> str:
    """A two-column table of names and values, without a header row; cells are escaped."""
    body = "".join(
        f'<tr><th class="l">{html.escape(k)}</th><td class="l">{html.escape(v)}</td></tr>'
        for k, v in rows
    )
    return f"<table>{body}</table>"


def carp_dispersion(plan_dir: Path, carp_key: str) -> Dispersion | None:
    """The dispersion about the target of the drops the plan flew at the CARP
    (:func:`dropsim.campaign.stats.campaign_stats`; ``None`` when the point's table is not in
    the folder)."""
    from dropsim.campaign.stats import campaign_stats
    from dropsim.io.impacts_table import read_impacts

    path = Path(plan_dir) / POINTS / carp_key / "impacts.parquet"
    if not path.is_file():
        return None
    df, meta = read_impacts(path)
    stats = campaign_stats(df, meta.root_seed)
    return Dispersion(
        n_drops=stats.n_drops,
        n_landed=stats.n_landed,
        cep_m=stats.cep_m,
        r95_m=stats.r95_m,
        median_miss_m=float(np.nanmedian(df["miss_m"].to_numpy(float))),
    )


def winds_used(scenario: Scenario, wind_time: str | None) -> tuple[tuple[str, str], ...]:
    """The winds the plan used: their source (the scenario's wind section and its files), their
    time, and the forecast at the release altitude."""
    from dropsim.scenario import forecast_wind_ned_mps

    nom = scenario.nominal
    files = [f for f in scenario.input_files if f.key.split(".")[0].startswith("wind")]
    source = type(nom.wind).__name__.replace("Wind", "").lower()
    if files:
        source += " from " + ", ".join(f"{f.name} (sha256 {f.sha256[:12]})" for f in files)
    else:
        source += " given in the scenario file"
    wn, we = forecast_wind_ned_mps(nom.wind, nom.release_altitude_m)
    speed = math.hypot(wn, we)
    frm = (math.degrees(math.atan2(-we, -wn)) % 360.0) if speed > 0 else 0.0
    return (
        ("source", source),
        ("time", wind_time if wind_time else "not recorded by the scenario (give --wind-time)"),
        ("at the release", f"{speed:.1f} m/s from {frm:03.0f} deg"),
    )


def briefing_card(
    scenario: Scenario, plan_dir: Path, site: Site, *, wind_time: str | None = None
) -> BriefingCard:
    """Everything the card shows, from a finished plan of ``scenario`` in ``plan_dir``.

    Raises
    ------
    PlanError
        No finished plan of the scenario there, or no window (see
        :func:`dropsim.campaign.release_window.plan_window`).
    """
    plan_dir = Path(plan_dir)
    doc = read_plan_of(scenario, plan_dir)
    window = plan_window(scenario, plan_dir, doc)
    carp = doc["regions"]["guided"]["carp"]

    def ref(north_m: float, east_m: float) -> GridRef:
        lat, lon, _ = ned_to_geodetic(north_m, east_m, 0.0, site)
        return grid_ref(math.degrees(float(lat)), math.degrees(float(lon)))

    nom = scenario.nominal
    fig = card_map(scenario, plan_dir, doc, window)
    uri = _png_uri(fig)
    import matplotlib.pyplot as plt

    plt.close(fig)
    return BriefingCard(
        scenario_name=scenario.name,
        plan_dir=str(plan_dir),
        carp=ref(float(carp["north_m"]), float(carp["east_m"])),
        enter=ref(*window.position(window.enter_m)),
        leave=ref(*window.position(window.leave_m)),
        window=window,
        release_altitude_agl_m=nom.release_altitude_m,
        release_altitude_msl_m=nom.release_altitude_m + nom.ground_elevation_m,
        radius_m=float(doc["settings"]["radius_m"]),
        probability=float(doc["settings"]["probability"]),
        p=float(carp["p"]),
        p_ci_low=float(carp["p_ci_low"]),
        p_ci_high=float(carp["p_ci_high"]),
        p_drops=int(carp["drops"]),
        winds=winds_used(scenario, wind_time),
        dispersion=carp_dispersion(plan_dir, str(carp["point"])),
        map_uri=uri,
        stick=_stick(scenario, window),
    )


def _stick(
    scenario: Scenario, window: ReleaseWindow
) -> tuple[int, float, tuple[float, float] | None] | None:
    """The scenario's stick (``bundles``): count, interval and where its first bundle may
    leave (:func:`~dropsim.campaign.release_window.stick_stretch`); ``None`` without one."""
    sticks = getattr(scenario, "bundles", None)
    if sticks is None:
        return None
    return sticks.count, sticks.interval_s, stick_stretch(window, sticks.count, sticks.interval_s)


_CSS = """
@page { size: A4 portrait; margin: 10mm; }
body { font-family: sans-serif; font-size: 10pt; margin: 0 auto; max-width: 190mm; color: #111; }
h1 { font-size: 14pt; margin: 0 0 2mm 0; }
h2 { font-size: 11pt; margin: 3mm 0 1mm 0; border-bottom: 1px solid #999; }
table { border-collapse: collapse; width: 100%; }
th, td { border: 1px solid #bbb; padding: 1mm 2mm; text-align: right; }
th { background: #eee; font-weight: normal; }
td.l, th.l { text-align: left; }
.big td { font-size: 11pt; font-family: monospace; }
.cols { display: flex; gap: 4mm; }
.cols > div { flex: 1; }
img { width: 100%; max-height: 150mm; object-fit: contain; }
@media print { img { max-height: 118mm; } h2 { margin-top: 2mm; } }
.note { color: #444; font-size: 8.5pt; }
"""


def _positions_table(card: BriefingCard) -> str:
    w = card.window
    rows = [
        ["window opens", f"{w.enter_m:+.0f} m, {w.enter_s:+.1f} s", *_formats(card.enter)],
        ["CARP", "0 m, 0.0 s", *_formats(card.carp)],
        ["window closes", f"{w.leave_m:+.0f} m, {w.leave_s:+.1f} s", *_formats(card.leave)],
    ]
    return _table(["", "along track", "decimal degrees", "DMS", "MGRS"], rows, left=5).replace(
        "<table>", '<table class="big">', 1
    )


def _formats(ref: GridRef) -> list[str]:
    return [ref.decimal, ref.dms, ref.mgrs]


def card_html(card: BriefingCard) -> str:
    """The card as one self-contained HTML page."""
    w, d = card.window, card.dispersion
    deg = math.degrees
    run_in = [
        ["heading (through the air)", f"{deg(w.heading_rad) % 360.0:03.0f} deg true"],
        ["ground track", f"{deg(w.track_rad) % 360.0:03.0f} deg true"],
        ["airspeed / ground speed", f"{w.airspeed_mps:.1f} / {w.ground_speed_mps:.1f} m/s"],
        [
            "release altitude",
            f"{card.release_altitude_msl_m:.0f} m MSL, {card.release_altitude_agl_m:.0f} m AGL",
        ],
        ["window length", f"{w.length_m:.0f} m, {w.duration_s:.1f} s"],
    ]
    if card.stick is not None:
        n, t, first = card.stick
        length = (n - 1) * t * w.ground_speed_mps
        run_in.append(
            [
                f"stick: {n} bundles {t:g} s apart ({length:.0f} m)",
                "longer than the window"
                if first is None
                else f"first bundle out between {first[0]:+.0f} and {first[1]:+.0f} m "
                f"({first[0] / w.ground_speed_mps:+.1f} to {first[1] / w.ground_speed_mps:+.1f} s)",
            ]
        )
    best = w.best
    outcome = [
        [
            f"p(miss <= {card.radius_m:g} m) at the CARP",
            f"{card.p:.2f} (95 % CI {card.p_ci_low:.2f}-{card.p_ci_high:.2f}, "
            f"{card.p_drops} drops)",
        ],
        ["required", f"p >= {card.probability:g}"],
    ]
    if best is not None:
        outcome.append(
            [
                "best point on the track",
                f"{best.along_m:+.0f} m from the CARP: p = {best.p:.2f} (95 % CI "
                f"{best.p_ci_low:.2f}-{best.p_ci_high:.2f}, {best.drops} drops)",
            ]
        )
    if d is not None:
        outcome.append(
            [
                "dispersion at the CARP",
                f"CEP {d.cep_m:.0f} m, R95 {d.r95_m:.0f} m about the target "
                f"({d.n_landed} of {d.n_drops} landed)",
            ]
        )
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        f"<title>Briefing card: {html.escape(card.scenario_name)}</title>",
        f"<style>{_CSS}</style></head><body>",
        f"<h1>Briefing card: {html.escape(card.scenario_name)}</h1>",
        f'<p class="note">Plan {html.escape(card.plan_dir)}. Along-track distances and times '
        "from the CARP at the ground speed; negative before it.</p>",
        "<h2>Release points</h2>",
        _positions_table(card),
        '<div class="cols"><div><h2>Run-in</h2>',
        _pairs(run_in),
        "</div><div><h2>Winds used</h2>",
        _pairs([list(r) for r in card.winds]),
        "</div></div>",
        "<h2>Expected outcome</h2>",
        _pairs(outcome),
        "<h2>Map</h2>",
        f'<img src="{card.map_uri}" alt="LAR, run-in track and release window">',
        "</body></html>",
    ]
    return "\n".join(parts) + "\n"


def write_card(card: BriefingCard, path: Path) -> Path:
    """Write the card's page atomically."""
    from dropsim.io.atomic import atomic_write

    text = card_html(card).encode("utf-8")
    atomic_write(Path(path), lambda f: f.write(text))
    return Path(path)
