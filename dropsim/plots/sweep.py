"""Sweep figure (``dropsim sweep``): the CEP against a swept value, a line per law."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from dropsim.plots._common import axes_of

__all__ = ["sweep_plot"]


def sweep_plot(
    x: ArrayLike,
    cep_m: ArrayLike,
    cep_ci_low_m: ArrayLike,
    cep_ci_high_m: ArrayLike,
    curve: Sequence[str],
    *,
    x_label: str,
    failed_share: ArrayLike | None = None,
    title: str | None = None,
    ci_level: float = 0.95,
    log_y: bool | None = None,
    ax: Axes | None = None,
) -> Figure:
    """CEP against a swept value, a line per curve (law) with its bootstrap interval as a band.

    Parameters
    ----------
    x : array_like, shape (n,)
        The swept value of each summary row (W / Vh for a wind-speed sweep).
    cep_m, cep_ci_low_m, cep_ci_high_m : array_like, shape (n,)
        CEP about the target and its interval [m] (NaN: no landed drop; not drawn).
    curve : sequence of str, length n
        The curve of each row (the law's label); curves are drawn in order of appearance.
    x_label : str
        Label of the x axis.
    failed_share : array_like or None, shape (n,)
        Share of drops that did not land [-]; rows where it is above zero are marked with
        a hollow circle and the share in the legend's note.
    title : str or None
        Axes title; default "CEP against the swept value".
    ci_level : float
        Level of the intervals, for the legend [-].
    log_y : bool or None
        A logarithmic CEP axis; ``None``: when the largest CEP is over 20 times the smallest
        (a law that fails at some points would flatten the others on a linear axis).
    ax : matplotlib.axes.Axes or None
        Axes to draw on; a new figure when None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    xs = np.asarray(x, dtype=float)
    c = np.asarray(cep_m, dtype=float)
    lo = np.asarray(cep_ci_low_m, dtype=float)
    hi = np.asarray(cep_ci_high_m, dtype=float)
    names = [str(s) for s in curve]
    if not (xs.shape == c.shape == lo.shape == hi.shape == (len(names),)) or xs.ndim != 1:
        raise ValueError("x, cep_m, cep_ci_low_m, cep_ci_high_m, curve: expected equal lengths")
    failed = np.zeros_like(xs) if failed_share is None else np.asarray(failed_share, dtype=float)
    fig, ax = axes_of(ax, (7.2, 4.8))
    markers = ("o", "s", "^", "D", "v", "P", "X", "*")
    marked = False
    for k, name in enumerate(dict.fromkeys(names)):
        rows = np.array([n == name for n in names])
        order = np.argsort(xs[rows], kind="stable")
        xr, cr, lr, hr, fr = (a[rows][order] for a in (xs, c, lo, hi, failed))
        (line,) = ax.plot(
            xr, cr, marker=markers[k % len(markers)], ms=5, lw=1.6, label=name, zorder=3
        )
        ax.fill_between(xr, lr, hr, color=line.get_color(), alpha=0.18, lw=0, zorder=2)
        bad = fr > 0.0
        if np.any(bad):
            marked = True
            ax.scatter(
                xr[bad], cr[bad], s=110, facecolors="none", edgecolors=line.get_color(),
                lw=1.2, zorder=4,
            )  # fmt: skip
    if "ratio" in x_label:  # W = Vh: beyond it the parafoil cannot fly into the wind
        ax.axvline(1.0, color="0.5", lw=0.8, ls=":", zorder=1)
        ax.annotate(
            "W = Vh", xy=(1.0, 1.0), xycoords=("data", "axes fraction"), xytext=(3, -3),
            textcoords="offset points", ha="left", va="top", fontsize="small", color="0.4",
        )  # fmt: skip
    ax.set_xlabel(x_label)
    ax.set_ylabel("CEP about the target [m]")
    finite = c[np.isfinite(c) & (c > 0.0)]
    if log_y is None:
        log_y = bool(finite.size) and float(finite.max()) > 20.0 * float(finite.min())
    if log_y:
        ax.set_yscale("log")
    else:
        ax.set_ylim(bottom=0.0)
    ax.grid(True, which="both" if log_y else "major", alpha=0.3)
    note = f"bands: {100 * ci_level:g} % bootstrap CI"
    if marked:
        note += "; circled: some drops did not land (excluded)"
    ax.set_title(title or "CEP against the swept value")
    ax.legend(title=note, title_fontsize="small", fontsize="small", loc="upper left")
    return fig
