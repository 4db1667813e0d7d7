"""Release-planning figure (``dropsim plan``): the launch acceptability region on a map."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.collections import PathCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, PathPatch
from matplotlib.path import Path as MplPath
from numpy.typing import ArrayLike

from dropsim.plots._common import axes_of

__all__ = ["plan_plot"]


def _wind_bands(
    altitude_m: np.ndarray, north_mps: np.ndarray, east_mps: np.ndarray, top_m: float, n: int
) -> list[tuple[float, float, float, float]]:
    """(bottom, top, mean north, mean east) of ``n`` equal altitude bands up to ``top_m``."""
    out = []
    edges = np.linspace(0.0, top_m, n + 1)
    for lo, hi in itertools.pairwise(edges):
        z = np.linspace(lo, hi, 21)
        out.append(
            (
                float(lo),
                float(hi),
                float(np.mean(np.interp(z, altitude_m, north_mps))),
                float(np.mean(np.interp(z, altitude_m, east_mps))),
            )
        )
    return out


def plan_plot(
    points: dict[str, dict[str, np.ndarray]],
    regions: dict[str, dict[str, object]],
    *,
    target_north_m: float,
    target_east_m: float,
    radius_m: float,
    probability: float,
    drops_per_point: int,
    wind_altitude_m: ArrayLike,
    wind_north_mps: ArrayLike,
    wind_east_mps: ArrayLike,
    release_altitude_m: float,
    title: str = "",
    ax: Axes | None = None,
) -> Figure:
    """The launch acceptability region on a map: the bound searched, every point flown
    coloured by its p and shaped by its outcome, each region's outline, the target, the CARP
    and the wind by altitude band. Nothing is coloured where no point was flown.

    Parameters
    ----------
    points : dict
        By mode (``"guided"``, ``"unguided"``): arrays ``north_m``, ``east_m``, ``p`` and
        ``outcome`` (``succeeded``, ``failed``, ``undecided``) of the release points flown.
    regions : dict
        By mode, as in ``plan.json``: ``polygons`` (each with ``north_m``, ``east_m`` and
        ``holes``, NED [m]), ``bound`` (``centre_north_m``, ``centre_east_m``, ``radius_m``),
        ``carp`` (a mapping with ``north_m``, ``east_m``, ``p``, ``p_ci_low``, ``p_ci_high``,
        ``heading_rad``, or ``None``), ``best`` (the same, the best point flown),
        ``area_m2``, ``explored_fraction`` and ``stop_reason``.
    target_north_m, target_east_m : float
        Target, NED [m].
    radius_m, probability : float
        The required radius [m] and probability.
    drops_per_point : int
        The most drops a point (M).
    wind_altitude_m, wind_north_mps, wind_east_mps : array_like
        The forecast wind's table (altitude [m], NED components [m/s]).
    release_altitude_m : float
        Top of the wind bands [m].
    title : str
    ax : Axes or None

    Returns
    -------
    Figure
    """
    fig, ax = axes_of(ax, (8.2, 8.9))
    handles: list[Artist] = []
    for mode, reg in regions.items():
        _bound(ax, mode, reg, handles)
    colour_scale = None
    for mode in ("guided", "unguided"):
        flown = points.get(mode)
        drawn = _flown_points(ax, mode, flown, handles) if flown is not None else None
        colour_scale = drawn if drawn is not None else colour_scale
    for mode, reg in regions.items():
        _region(ax, mode, reg, probability, handles)
        carp, best = reg.get("carp"), reg.get("best")
        if isinstance(carp, dict):
            _carp(ax, mode, carp, reg.get("bound"), handles)
        elif isinstance(best, dict):
            _best(ax, mode, best, handles)
    ax.plot(target_east_m, target_north_m, marker="*", ms=18, color="gold", mec="k", zorder=5)
    ax.add_patch(
        Circle((target_east_m, target_north_m), radius_m, fill=False, color="k", lw=1.0, zorder=5)
    )
    handles.append(
        Line2D(
            [],
            [],
            marker="*",
            ms=13,
            color="gold",
            mec="k",
            ls="",
            label=f"target, R = {radius_m:g} m",
        )
    )
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.grid(True, lw=0.4, alpha=0.5)
    if colour_scale is not None:
        cbar = fig.colorbar(colour_scale, ax=ax, shrink=0.8, pad=0.02)
        cbar.set_label(
            f"p(miss <= {radius_m:g} m) of each point flown (at most {drops_per_point} drops)\n"
            "o: interval above P, X: below, s: undecided; blank: not flown"
        )
    # the wind by altitude band, as arrows in the upper left corner (towards where it blows)
    bands = _wind_bands(
        np.asarray(wind_altitude_m, float),
        np.asarray(wind_north_mps, float),
        np.asarray(wind_east_mps, float),
        release_altitude_m,
        3,
    )
    _wind_arrows(ax, bands)
    ax.text(0.02, 0.99, "wind (towards)", transform=ax.transAxes, va="top", fontsize=8)
    # below the map, so that it hides no point of the field
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.09),
        ncol=2,
        fontsize=8,
        framealpha=0.9,
    )
    ax.set_title(
        title or f"Launch acceptability region: p(miss <= {radius_m:g} m) >= {probability:g}"
    )
    return fig


#: Colour and line style of each mode's bound and region.
_STYLES = {"guided": ("#d62728", "-"), "unguided": ("#ff7f0e", "--")}
#: Marker of each outcome of a point flown.
_MARKERS = {"succeeded": "o", "undecided": "s", "failed": "X"}


def _style(mode: str) -> tuple[str, str]:
    return _STYLES.get(mode, ("k", "-"))


def _bound(ax: Axes, mode: str, reg: dict[str, object], handles: list[Artist]) -> None:
    """The circle a mode's search was bounded to, and its legend entry."""
    color, _ = _style(mode)
    bound = reg.get("bound")
    if not isinstance(bound, dict):
        return
    ax.add_patch(
        Circle(
            (bound["centre_east_m"], bound["centre_north_m"]), bound["radius_m"],
            fill=False, color=color, ls=":", lw=1.2, zorder=1,
        )
    )  # fmt: skip
    explored = 100.0 * float(reg["explored_fraction"])  # type: ignore[arg-type]
    stopped = ", stopped at --max-drops" if reg.get("stop_reason") == "max_drops" else ""
    handles.append(
        Line2D(
            [], [], color=color, ls=":", lw=1.2,
            label=f"{mode} bound searched ({explored:.0f} % explored{stopped})",
        )
    )  # fmt: skip


def _flown_points(
    ax: Axes, mode: str, flown: dict[str, np.ndarray], handles: list[Artist]
) -> PathCollection | None:
    """A mode's points flown, coloured by p and shaped by outcome; the last scatter drawn
    (the colour bar's), None when none was."""
    if not len(flown["p"]):
        return None
    color = _STYLES[mode][0]
    size = 16 if mode == "guided" else 10
    drawn = None
    for outcome, marker in _MARKERS.items():
        pick = np.asarray(flown["outcome"]) == outcome
        if not pick.any():
            continue
        drawn = ax.scatter(
            np.asarray(flown["east_m"])[pick], np.asarray(flown["north_m"])[pick],
            c=np.asarray(flown["p"])[pick], cmap="viridis", vmin=0.0, vmax=1.0, s=size,
            marker=marker, edgecolors=color if mode == "unguided" else "none",
            linewidths=0.5, zorder=3,
        )  # fmt: skip
        handles.append(
            Line2D(
                [], [], marker=marker, ls="", color="grey", mec=color, ms=5,
                label=f"{mode} points {outcome} ({int(pick.sum())})",
            )
        )  # fmt: skip
    return drawn


def _region(
    ax: Axes, mode: str, reg: dict[str, object], probability: float, handles: list[Artist]
) -> None:
    """A mode's region: its polygons (with their holes) and its legend entry."""
    color, ls = _style(mode)
    polygons = reg.get("polygons") or []
    area = float(reg["area_m2"])  # type: ignore[arg-type]
    for poly in polygons:  # type: ignore[attr-defined]
        rings = [poly, *(poly.get("holes") or [])]
        verts, codes = [], []
        for ring in rings:
            xy = list(zip(ring["east_m"], ring["north_m"], strict=True))
            verts += [*xy, xy[0]]
            codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(xy) - 1) + [MplPath.CLOSEPOLY]
        ax.add_patch(
            PathPatch(
                MplPath(verts, codes), facecolor=color, alpha=0.15, edgecolor=color,
                ls=ls, lw=2.0, zorder=2,
            )
        )  # fmt: skip
    n = len(polygons)  # type: ignore[arg-type]
    label = (
        f"{mode} LAR (p >= {probability:g}): {area / 1e6:.3f} km² in {n} region{'s' * (n > 1)}"
        if n
        else f"{mode} LAR (p >= {probability:g}): none found"
    )
    handles.append(Line2D([], [], color=color, ls=ls, lw=2.0, label=label))


def _carp(ax: Axes, mode: str, carp: dict[str, Any], bound: object, handles: list[Artist]) -> None:
    """A mode's CARP, with the aircraft's heading at release when it has one."""
    color, _ = _style(mode)
    ax.plot(carp["east_m"], carp["north_m"], marker="P", ms=13, color=color, mec="k", zorder=6)
    heading = carp.get("heading_rad")
    if isinstance(heading, float) and math.isfinite(heading):
        # the aircraft's heading at release, an arrow of a twentieth of the bound
        span = 0.1 * float(bound["radius_m"]) if isinstance(bound, dict) else 100.0
        ax.annotate(
            "",
            xy=(
                carp["east_m"] + span * math.sin(heading),
                carp["north_m"] + span * math.cos(heading),
            ),
            xytext=(carp["east_m"], carp["north_m"]),
            arrowprops={"arrowstyle": "-|>", "color": color, "lw": 1.8},
            zorder=6,
        )
        handles.append(
            Line2D(
                [], [], color=color, lw=1.8, marker=">", ms=5,
                label=f"release heading at the CARP, {math.degrees(heading) % 360:.0f} deg",
            )
        )  # fmt: skip
    handles.append(
        Line2D(
            [], [], marker="P", ms=10, color=color, mec="k", ls="",
            label=f"{mode} CARP: p = {carp['p']:.2f} "
            f"({carp['p_ci_low']:.2f}-{carp['p_ci_high']:.2f})",
        )
    )  # fmt: skip


def _best(ax: Axes, mode: str, best: dict[str, Any], handles: list[Artist]) -> None:
    """A mode's best point flown (where it has no CARP)."""
    color, _ = _style(mode)
    ax.plot(best["east_m"], best["north_m"], marker="D", ms=10, color=color, mec="k", zorder=6)
    handles.append(
        Line2D(
            [], [], marker="D", ms=8, color=color, mec="k", ls="",
            label=f"{mode} best point: p = {best['p']:.2f} "
            f"({best['p_ci_low']:.2f}-{best['p_ci_high']:.2f})",
        )
    )  # fmt: skip


def _wind_arrows(ax: Axes, bands: list[tuple[float, float, float, float]]) -> None:
    """The wind of each band (bottom, top [m], north, east [m/s]) as an arrow towards where it
    blows and its speed, highest band first, in the upper left corner."""
    top = max(math.hypot(b[2], b[3]) for b in bands) or 1.0
    for k, (lo, hi, wn, we) in enumerate(reversed(bands)):
        y = 0.93 - 0.075 * k
        speed = math.hypot(wn, we)
        if speed > 0:
            dx, dy = 0.04 * we / top, 0.03 * wn / top
            ax.annotate(
                "",
                xy=(0.09 + dx, y + dy),
                xytext=(0.09 - dx, y - dy),
                xycoords="axes fraction",
                arrowprops={"arrowstyle": "-|>", "color": "k", "lw": 1.5},
            )
        ax.text(
            0.16,
            y,
            f"{speed:.1f} m/s at {lo:.0f}-{hi:.0f} m",
            transform=ax.transAxes,
            va="center",
            fontsize=8,
            bbox={"facecolor": "white", "alpha": 0.7, "lw": 0, "pad": 1.0},
        )
