"""Comparison figure of two campaigns: their impacts overlaid, each with its CEP circle
(``dropsim compare``), in the target frame of :mod:`dropsim.plots.dispersion`."""

from __future__ import annotations

import math

from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from numpy.typing import ArrayLike

from dropsim.plots._common import axes_of, finite_pairs, target_frame_axes

__all__ = ["comparison_plot"]


def comparison_plot(
    a_downrange_m: ArrayLike,
    a_crossrange_m: ArrayLike,
    b_downrange_m: ArrayLike,
    b_crossrange_m: ArrayLike,
    *,
    cep_a_m: float,
    cep_b_m: float,
    label_a: str = "A",
    label_b: str = "B",
    title: str | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Two campaigns' impacts overlaid, each in its colour with its CEP circle about the target.

    Parameters
    ----------
    a_downrange_m, a_crossrange_m : array_like, shape (n,)
        Impacts of campaign A in the assumed-wind target frame (the table's
        ``miss_downwind_m`` and ``miss_crosswind_m``) [m]; non-finite points are left out.
    b_downrange_m, b_crossrange_m : array_like, shape (m,)
        The same for campaign B [m].
    cep_a_m, cep_b_m : float
        CEP about the target of each campaign [m] (drawn as circles; NaN draws none).
    label_a, label_b : str
        Legend names of the campaigns.
    title : str or None
        Axes title; default "impact dispersion: A vs B".
    ax : matplotlib.axes.Axes or None
        Axes to draw on; a new figure when None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    xa, ya = finite_pairs(a_downrange_m, a_crossrange_m)
    xb, yb = finite_pairs(b_downrange_m, b_crossrange_m)
    fig, ax = axes_of(ax, (6.4, 7.6))
    for x, y, r, name, colour, marker, ls in (
        (xa, ya, cep_a_m, label_a, "tab:blue", "o", "-"),
        (xb, yb, cep_b_m, label_b, "tab:orange", "^", "--"),
    ):
        ax.scatter(
            y, x, s=16, color=colour, marker=marker, alpha=0.7, linewidths=0,
            label=f"{name}: impacts (n={x.size})", zorder=3,
        )  # fmt: skip
        if math.isfinite(r):
            ax.add_patch(
                Circle(
                    (0.0, 0.0), r, fill=False, color=colour, lw=1.8, ls=ls,
                    label=f"{name}: CEP = {r:.1f} m", zorder=2,
                )
            )  # fmt: skip
    ax.plot(0.0, 0.0, marker="+", color="black", ms=14, mew=2, ls="", label="target", zorder=4)
    target_frame_axes(ax)
    ax.set_title(title or f"impact dispersion: {label_a} vs {label_b}")
    # Below the axes, so that it never hides impacts.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=1, fontsize="small")
    return fig
