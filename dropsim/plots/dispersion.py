"""Dispersion figures of a campaign: the impacts with the CEP circle and the containment
ellipses (Slegers & Yakimenko 2011, Fig. 9), and the histogram of the radial miss.

Coordinates are the assumed-wind target frame of :mod:`dropsim.frames`: x "down range" (the way
the assumed wind blows), y "cross range" (to its right), origin at the target. They are drawn
as a map seen from above with the wind blowing up the page: cross range to the right on the
horizontal axis, down range up the vertical axis.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Ellipse as EllipsePatch
from numpy.typing import ArrayLike, NDArray

from dropsim.errors import ParameterError
from dropsim.plots._common import axes_of, finite_pairs, north_arrow, target_frame_axes
from dropsim.plots.dz import draw_drop_zone
from dropsim.summaries import DispersionStats

__all__ = ["TargetFrameZone", "cep_plot", "miss_histogram"]

#: A drop zone in the target frame: the boundary's rings and each hazard's (label, rings),
#: every ring an array of shape (k, 2) of (down range, cross range) [m].
TargetFrameZone = tuple[
    Sequence[NDArray[np.float64]], Sequence[tuple[str, Sequence[NDArray[np.float64]]]]
]


def cep_plot(
    downrange_m: ArrayLike,
    crossrange_m: ArrayLike,
    stats: DispersionStats,
    *,
    about: str = "target",
    ellipses: bool = True,
    title: str | None = None,
    scenario_name: str | None = None,
    wind_towards_rad: float | None = None,
    colour_by: ArrayLike | None = None,
    colour_label: str = "wind-to-airspeed ratio W/Vh [-]",
    drop_zone: TargetFrameZone | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Impact dispersion with the target, the CEP circle and the containment ellipses.

    In the style of Slegers & Yakimenko (2011), Fig. 9: impacts as points around the target
    at the origin, the CEP drawn as a circle, axes in metres at equal scale.

    Parameters
    ----------
    downrange_m, crossrange_m : array_like, shape (n,)
        Impacts in the assumed-wind target frame (the table's ``miss_downwind_m`` and
        ``miss_crosswind_m``) [m]. Non-finite points (failed drops) are left out.
    stats : DispersionStats
        Statistics of the same impacts (:func:`dropsim.campaign.stats.dispersion_stats`).
    about : {"target", "mpi"}
        Centre of the CEP circle: the target (the paper's definition) or the mean point of
        impact, with the matching radius.
    ellipses : bool
        Also draw the containment ellipses (about the mean point of impact).
    title : str or None
        Axes title; default "<scenario>: impact dispersion (n of m landed)".
    scenario_name : str or None
        Put in the default title.
    wind_towards_rad : float or None
        Heading the assumed wind blows towards (the down-range axis), clockwise from north
        [rad]; when given, a north arrow shows where north lies on the page.
    colour_by : array_like, shape (n,), or None
        A value per impact (e.g. the table's ``wind_to_airspeed_ratio``) to colour the
        points by, with a colour bar; None: one colour.
    colour_label : str
        Label of that colour bar.
    drop_zone : (boundary rings, hazards) or None
        A drop zone to draw under the impacts (:func:`dropsim.plots.dz.draw_drop_zone`): the
        boundary's rings and each hazard's (label, rings), every ring of shape (k, 2) in the
        target frame, (down range, cross range) [m]; None: no drop zone.
    ax : matplotlib.axes.Axes or None
        Axes to draw on; a new figure when None.

    Returns
    -------
    matplotlib.figure.Figure

    References
    ----------
    Slegers & Yakimenko (2011), section 6 and Fig. 9.
    """
    if about not in ("target", "mpi"):
        raise ParameterError("about", f"expected 'target' or 'mpi', got {about!r}")
    x_all = np.asarray(downrange_m, dtype=float)
    y_all = np.asarray(crossrange_m, dtype=float)
    x, y = finite_pairs(x_all, y_all)
    fig, ax = axes_of(ax, (7.2, 6.4) if colour_by is not None else (6.4, 6.4))
    if drop_zone is not None:
        draw_drop_zone(ax, *drop_zone)
    _impacts(fig, ax, x_all, y_all, x, y, colour_by, colour_label)
    ax.plot(0.0, 0.0, marker="+", color="black", ms=14, mew=2, ls="", label="target", zorder=4)
    has_mpi = math.isfinite(stats.mpi_x_m) and math.isfinite(stats.mpi_y_m)
    if has_mpi:
        ax.plot(
            stats.mpi_y_m,
            stats.mpi_x_m,
            marker="x",
            color="tab:red",
            ms=8,
            mew=2,
            ls="",
            label="mean point of impact",
            zorder=4,
        )
    _cep_circle(ax, stats, about, has_mpi)
    if ellipses:
        _ellipses(ax, stats)
    target_frame_axes(ax)
    if wind_towards_rad is not None and math.isfinite(wind_towards_rad):
        north_arrow(ax, wind_towards_rad)
    default = f"impact dispersion ({stats.n_landed} of {stats.n_drops} landed)"
    ax.set_title(
        title or (f"{scenario_name}: {default}" if scenario_name else default.capitalize())
    )
    # "best" placement costs O(points); past a few thousand impacts a fixed corner is used.
    ax.legend(loc="best" if x.size <= 2000 else "upper left", fontsize="small", framealpha=0.9)
    return fig


def _impacts(
    fig: Figure,
    ax: Axes,
    x_all: NDArray[np.float64],
    y_all: NDArray[np.float64],
    x: NDArray[np.float64],
    y: NDArray[np.float64],
    colour_by: ArrayLike | None,
    colour_label: str,
) -> None:
    """The finite impacts ``x``, ``y`` (of ``x_all``, ``y_all``) as points, in one colour or
    coloured by ``colour_by`` with a colour bar."""
    if colour_by is None:
        ax.scatter(
            y, x, s=14, color="tab:blue", alpha=0.75, linewidths=0, label="impacts", zorder=3
        )
        return
    c_all = np.asarray(colour_by, dtype=float)
    if c_all.shape != x_all.shape:
        raise ParameterError("colour_by", f"expected shape {x_all.shape}, got {c_all.shape}")
    c = c_all[np.isfinite(x_all) & np.isfinite(y_all)]
    points = ax.scatter(
        y, x, c=c, s=16, cmap="viridis", alpha=0.9, linewidths=0, label="impacts", zorder=3
    )
    fig.colorbar(points, ax=ax, shrink=0.8, label=colour_label)


def _cep_circle(ax: Axes, stats: DispersionStats, about: str, has_mpi: bool) -> None:
    """The CEP circle about the target or the mean point of impact, labelled with its
    radius (and its interval about the target), when it can be drawn."""
    if about == "target":
        center, radius = (0.0, 0.0), stats.cep_m
        what = f"CEP = {stats.cep_m:.1f} m"
        if math.isfinite(stats.cep_ci_low_m):
            pct = f"{100 * stats.ci_level:g} %"
            what += f" ({pct} CI {stats.cep_ci_low_m:.1f}-{stats.cep_ci_high_m:.1f})"
    else:
        center, radius = (stats.mpi_y_m, stats.mpi_x_m), stats.cep_mpi_m
        what = f"CEP about MPI = {stats.cep_mpi_m:.1f} m"
    if math.isfinite(radius) and (about == "target" or has_mpi):
        ax.add_patch(
            Circle(center, radius, fill=False, color="black", lw=1.8, label=what, zorder=2)
        )


def _ellipses(ax: Axes, stats: DispersionStats) -> None:
    """The containment ellipses of ``stats`` with finite axes (about the mean point of
    impact)."""
    styles = ("--", ":", "-.")
    for e, ls in zip(stats.ellipses, styles * 3, strict=False):
        if not (math.isfinite(e.semi_major_m) and math.isfinite(e.semi_minor_m)):
            continue
        # The major axis is orientation_rad from down range (vertical) towards cross range
        # (horizontal); matplotlib measures the width axis from the horizontal.
        ax.add_patch(
            EllipsePatch(
                (e.center_y_m, e.center_x_m),
                width=2.0 * e.semi_major_m,
                height=2.0 * e.semi_minor_m,
                angle=90.0 - math.degrees(e.orientation_rad),
                fill=False,
                color="tab:red",
                ls=ls,
                lw=1.2,
                label=f"{e.label} (about MPI)",
                zorder=2,
            )
        )


def miss_histogram(
    miss_m: ArrayLike,
    stats: DispersionStats,
    *,
    about: str = "target",
    downrange_m: ArrayLike | None = None,
    crossrange_m: ArrayLike | None = None,
    bins: int | str = "auto",
    ax: Axes | None = None,
) -> Figure:
    """Histogram of the radial miss with the CEP, R90 and R95 marked.

    Parameters
    ----------
    miss_m : array_like, shape (n,)
        Radial miss of each drop about the target (the table's ``miss_m``) [m]; non-finite
        values (failed drops) are left out.
    stats : DispersionStats
        Statistics of the same impacts.
    about : {"target", "mpi"}
        Distance from the target, or from the mean point of impact (then ``downrange_m``
        and ``crossrange_m`` give the impacts, and the radii marked are those about it).
    downrange_m, crossrange_m : array_like, shape (n,), or None
        The impacts in the target frame [m]; needed with ``about="mpi"``.
    bins : int or str
        Passed to :func:`numpy.histogram_bin_edges`.
    ax : matplotlib.axes.Axes or None
        Axes to draw on; a new figure when None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if about not in ("target", "mpi"):
        raise ParameterError("about", f"expected 'target' or 'mpi', got {about!r}")
    if about == "mpi":
        if downrange_m is None or crossrange_m is None:
            raise ValueError("about='mpi': expected downrange_m and crossrange_m")
        xs, ys = finite_pairs(downrange_m, crossrange_m)
        r = np.hypot(xs - stats.mpi_x_m, ys - stats.mpi_y_m)
        marks = (stats.cep_mpi_m, stats.r90_mpi_m, stats.r95_mpi_m)
        where = "mean point of impact"
    else:
        r = np.asarray(miss_m, dtype=float)
        marks = (stats.cep_m, stats.r90_m, stats.r95_m)
        where = "target"
    r = r[np.isfinite(r)]
    fig, ax = axes_of(ax, (6.4, 4.0))
    if r.size:
        edges = np.histogram_bin_edges(r, bins=bins, range=(0.0, float(r.max()) or 1.0))
        ax.hist(r, bins=edges.tolist(), color="tab:blue", alpha=0.7, edgecolor="white")
    for value, name, ls in zip(marks, ("CEP", "R90", "R95"), ("-", "--", ":"), strict=True):
        if math.isfinite(value):
            ax.axvline(value, color="black", ls=ls, lw=1.5, label=f"{name} = {value:.1f} m")
    ax.set_xlabel(f"Miss distance from the {where} [m]")
    ax.set_ylabel("Drops")
    ax.set_xlim(left=0.0)
    ax.grid(True, alpha=0.3)
    ax.set_title(f"Radial miss about the {where} ({r.size} landed drops)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize="small")
    return fig
