"""What every dropsim figure shares: the axes it draws on and the target-frame map axes."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from dropsim.errors import ParameterError


def axes_of(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is not None:
        fig = ax.get_figure(root=True)
        if not isinstance(fig, Figure):
            raise ParameterError("ax", "expected axes that belong to a figure")
        return fig, ax
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


def finite_pairs(x_m: ArrayLike, y_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x_m, dtype=float)
    y = np.asarray(y_m, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"x_m, y_m: expected equal 1-D shapes, got {x.shape} and {y.shape}")
    ok = np.isfinite(x) & np.isfinite(y)
    return x[ok], y[ok]


def target_frame_axes(ax: Axes) -> None:
    """Equal-aspect target-frame axes (cross range right, down range up), grid, and the
    arrow of the assumed wind blowing up the page."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("Cross range [m]")
    ax.set_ylabel("Down range [m]")
    ax.grid(True, alpha=0.3)
    ax.annotate(
        "assumed\nwind",
        xy=(0.96, 0.20),
        xytext=(0.96, 0.04),
        xycoords="axes fraction",
        ha="center",
        va="bottom",
        fontsize="small",
        arrowprops={"arrowstyle": "-|>", "color": "0.3"},
        color="0.3",
    )


def north_arrow(ax: Axes, wind_towards_rad: float) -> None:
    """An arrow to north in the top-right corner of a plot whose vertical axis is down
    range (the way the assumed wind blows, ``wind_towards_rad`` clockwise from north) and
    whose horizontal axis is cross range (to its right)."""
    # north in the target frame: x = cos(chi) down range, y = -sin(chi) cross range
    dx, dy = -math.sin(wind_towards_rad), math.cos(wind_towards_rad)  # page: right, up
    cx, cy, half = 0.92, 0.86, 0.06
    ax.annotate(
        "",
        xy=(cx + half * dx, cy + half * dy),
        xytext=(cx - half * dx, cy - half * dy),
        xycoords="axes fraction",
        arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 1.5},
        zorder=6,
    )
    ax.text(
        cx + 1.8 * half * dx,
        cy + 1.8 * half * dy,
        "N",
        transform=ax.transAxes,
        ha="center",
        va="center",
        fontweight="bold",
        zorder=6,
    )
