"""The drop-zone map: the boundary, the hazards, the terrain's contours and the impacts, in
the site's NED frame seen from above (east to the right, north up).

Takes plain arrays and returns the figure; never shows or saves.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike, NDArray

from dropsim.io.dz_polygons import BOUNDARY_COLOUR, HAZARD_COLOUR


def drop_zone_plot(
    boundary_rings_ned: Sequence[NDArray[np.float64]],
    hazards: Sequence[tuple[str, Sequence[NDArray[np.float64]]]],
    *,
    impact_north_m: ArrayLike,
    impact_east_m: ArrayLike,
    target_north_m: float,
    target_east_m: float,
    terrain: tuple[ArrayLike, ArrayLike, ArrayLike] | None = None,
    contour_step_m: float = 2.0,
    title: str = "",
    ax: Axes | None = None,
) -> Figure:
    """Impacts on the drop zone.

    Parameters
    ----------
    boundary_rings_ned : sequence of ndarray, shape (k, 2)
        The boundary's rings, (north, east) [m] about the site.
    hazards : sequence of (label, rings)
        Each hazard's label (its line of the summary, say) and rings, as the boundary's.
    impact_north_m, impact_east_m : array_like, shape (n,)
        Impact points [m] (NaN: not landed, not drawn).
    target_north_m, target_east_m : float
        The target [m].
    terrain : (north_m, east_m, elevation_m) or None
        A grid (shapes (a,), (b,), (a, b)) drawn as contours every ``contour_step_m``, above
        mean sea level [m].
    title : str
    ax : matplotlib.axes.Axes or None
        Draw into these axes (default: a new figure).
    """
    if ax is None:
        fig = Figure(figsize=(7.0, 6.8), layout="constrained")
        ax = fig.add_subplot()
    else:
        owner = ax.get_figure(root=True)
        if not isinstance(owner, Figure):
            raise ValueError("ax: expected axes that belong to a figure")
        fig = owner
    north = np.asarray(impact_north_m, dtype=float)
    east = np.asarray(impact_east_m, dtype=float)
    draw_drop_zone(ax, boundary_rings_ned, hazards)
    ok = np.isfinite(north) & np.isfinite(east)
    ax.scatter(east[ok], north[ok], s=10, color="tab:blue", alpha=0.7, linewidths=0,
               label=f"impacts ({int(ok.sum())})", zorder=3)  # fmt: skip
    ax.plot(target_east_m, target_north_m, marker="+", color="black", ms=14, mew=2, ls="",
            label="target", zorder=4)  # fmt: skip
    ax.autoscale_view()
    ax.set_aspect("equal", adjustable="box")  # the box adjusts: the limits stay the zone's
    if terrain is not None:
        _contours(ax, terrain, contour_step_m)
    ax.set_xlabel("East of the site [m]")
    ax.set_ylabel("North of the site [m]")
    ax.grid(True, alpha=0.3)
    ax.set_title(title or "Impacts on the drop zone")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize="small", framealpha=0.9)
    return fig


def draw_drop_zone(
    ax: Axes,
    boundary_rings: Sequence[NDArray[np.float64]],
    hazards: Sequence[tuple[str, Sequence[NDArray[np.float64]]]],
) -> list[Artist]:
    """Draw a drop zone's boundary (outlined) and hazards (filled) into ``ax``.

    Each ring is an array of shape (k, 2) of (vertical, horizontal) plot coordinates [m]:
    (north, east) on a map of the site's NED frame, (down range, cross range) on a plot of
    the assumed-wind target frame (:func:`dropsim.plots.cep_plot`).

    Each artist's ``gid`` names it (``dz_boundary_<ring>``, ``dz_hazard_<hazard>_<ring>``;
    an SVG keeps them as element ids).

    Returns
    -------
    list of matplotlib.artist.Artist
        The labelled artists ("boundary", then one per hazard), for a legend.
    """
    labelled: list[Artist] = []
    for i, ring in enumerate(boundary_rings):
        (line,) = ax.plot(ring[:, 1], ring[:, 0], color=BOUNDARY_COLOUR, lw=2.0,
                          label="boundary" if i == 0 else None, zorder=2,
                          gid=f"dz_boundary_{i}")  # fmt: skip
        labelled += [line] if i == 0 else []
    for j, (label, rings) in enumerate(hazards):
        for k, ring in enumerate(rings):
            (patch,) = ax.fill(ring[:, 1], ring[:, 0], color=HAZARD_COLOUR, alpha=0.35, lw=1.5,
                               ec=HAZARD_COLOUR, label=label if k == 0 else None, zorder=2,
                               gid=f"dz_hazard_{j}_{k}")  # fmt: skip
            labelled += [patch] if k == 0 else []
    return labelled


def _contours(ax: Axes, terrain: tuple[ArrayLike, ArrayLike, ArrayLike], step_m: float) -> None:
    """The terrain's contours over the axes' present view (set by the drop zone)."""
    north, east, elevation = (np.asarray(a, dtype=float) for a in terrain)
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    lo, hi = float(np.min(elevation)), float(np.max(elevation))
    levels = np.arange(np.floor(lo / step_m) * step_m, hi + step_m, step_m)
    cs = ax.contour(east, north, elevation, levels=levels, colors="0.55", linewidths=0.7,
                    zorder=1)  # fmt: skip
    ax.clabel(cs, fontsize="x-small", fmt="%.0f m")
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
