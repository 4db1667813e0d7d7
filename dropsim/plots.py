"""Figures of dropsim results. Every function takes data (arrays, tables, statistics objects),
draws on the given ``ax`` or on a new figure, and returns the figure; none shows or saves.

Figures are built with :class:`matplotlib.figure.Figure` directly (not ``pyplot``), so they
need no GUI backend and leave no global state behind; ``fig.savefig(path)`` writes them.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Protocol

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Ellipse as EllipsePatch
from numpy.typing import ArrayLike

from dropsim.errors import ParameterError
from dropsim.frames import ned_to_target, target_to_ned, wrap_angle
from dropsim.trajectory import Trajectory


def _axes(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    if ax is not None:
        fig = ax.get_figure(root=True)
        if not isinstance(fig, Figure):
            raise ParameterError("ax", "expected axes that belong to a figure")
        return fig, ax
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.add_subplot()


# =============================================================================================
# Dispersion plots (campaign results)
# =============================================================================================
#
# Coordinates are the assumed-wind target frame of dropsim.frames: x "down range" (the way
# the assumed wind blows), y "cross range" (to its right), origin at the target. They are
# drawn as a map seen from above with the wind blowing up the page: cross range to the right
# on the horizontal axis, down range up the vertical axis (Slegers & Yakimenko 2011, Fig. 9).
# The statistics arguments are read by attribute (dropsim.campaign.stats.DispersionStats
# fits), so this module does not import the campaign layer.


class EllipseLike(Protocol):
    """A containment ellipse in the target frame (``stats.Ellipse`` fits)."""

    @property
    def label(self) -> str: ...
    @property
    def center_x_m(self) -> float: ...
    @property
    def center_y_m(self) -> float: ...
    @property
    def semi_major_m(self) -> float: ...
    @property
    def semi_minor_m(self) -> float: ...
    @property
    def orientation_rad(self) -> float: ...


class DispersionStatsLike(Protocol):
    """The statistics a dispersion plot draws (``stats.DispersionStats`` fits)."""

    @property
    def n_landed(self) -> int: ...
    @property
    def n_drops(self) -> int: ...
    @property
    def cep_m(self) -> float: ...
    @property
    def cep_ci_low_m(self) -> float: ...
    @property
    def cep_ci_high_m(self) -> float: ...
    @property
    def ci_level(self) -> float: ...
    @property
    def cep_mpi_m(self) -> float: ...
    @property
    def r90_m(self) -> float: ...
    @property
    def r95_m(self) -> float: ...
    @property
    def r90_mpi_m(self) -> float: ...
    @property
    def r95_mpi_m(self) -> float: ...
    @property
    def mpi_x_m(self) -> float: ...
    @property
    def mpi_y_m(self) -> float: ...
    @property
    def ellipses(self) -> Sequence[EllipseLike]: ...


def _finite_pairs(x_m: ArrayLike, y_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    x = np.asarray(x_m, dtype=float)
    y = np.asarray(y_m, dtype=float)
    if x.shape != y.shape or x.ndim != 1:
        raise ValueError(f"x_m, y_m: expected equal 1-D shapes, got {x.shape} and {y.shape}")
    ok = np.isfinite(x) & np.isfinite(y)
    return x[ok], y[ok]


def cep_plot(
    downrange_m: ArrayLike,
    crossrange_m: ArrayLike,
    stats: DispersionStatsLike,
    *,
    about: str = "target",
    ellipses: bool = True,
    title: str | None = None,
    scenario_name: str | None = None,
    wind_towards_rad: float | None = None,
    colour_by: ArrayLike | None = None,
    colour_label: str = "wind-to-airspeed ratio W/Vh [-]",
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
    x, y = _finite_pairs(x_all, y_all)
    fig, ax = _axes(ax, (7.2, 6.4) if colour_by is not None else (6.4, 6.4))
    if colour_by is None:
        ax.scatter(
            y, x, s=14, color="tab:blue", alpha=0.75, linewidths=0, label="impacts", zorder=3
        )
    else:
        c_all = np.asarray(colour_by, dtype=float)
        if c_all.shape != x_all.shape:
            raise ParameterError("colour_by", f"expected shape {x_all.shape}, got {c_all.shape}")
        c = c_all[np.isfinite(x_all) & np.isfinite(y_all)]
        points = ax.scatter(
            y, x, c=c, s=16, cmap="viridis", alpha=0.9, linewidths=0, label="impacts", zorder=3
        )
        fig.colorbar(points, ax=ax, shrink=0.8, label=colour_label)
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
    if ellipses:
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
    _target_frame_axes(ax)
    if wind_towards_rad is not None and math.isfinite(wind_towards_rad):
        _north_arrow(ax, wind_towards_rad)
    default = f"impact dispersion ({stats.n_landed} of {stats.n_drops} landed)"
    ax.set_title(
        title or (f"{scenario_name}: {default}" if scenario_name else default.capitalize())
    )
    # "best" placement costs O(points); past a few thousand impacts a fixed corner is used.
    ax.legend(loc="best" if x.size <= 2000 else "upper left", fontsize="small", framealpha=0.9)
    return fig


def _target_frame_axes(ax: Axes) -> None:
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


def _north_arrow(ax: Axes, wind_towards_rad: float) -> None:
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


def miss_histogram(
    miss_m: ArrayLike,
    stats: DispersionStatsLike,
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
        xs, ys = _finite_pairs(downrange_m, crossrange_m)
        r = np.hypot(xs - stats.mpi_x_m, ys - stats.mpi_y_m)
        marks = (stats.cep_mpi_m, stats.r90_mpi_m, stats.r95_mpi_m)
        where = "mean point of impact"
    else:
        r = np.asarray(miss_m, dtype=float)
        marks = (stats.cep_m, stats.r90_m, stats.r95_m)
        where = "target"
    r = r[np.isfinite(r)]
    fig, ax = _axes(ax, (6.4, 4.0))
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


# =============================================================================================
# Trajectory plots (one drop; Slegers & Yakimenko 2011, Fig. 7, 8 and 10)
# =============================================================================================
#
# Drawn in the frame guidance flew its terminal phase in (x along the wind it believed,
# origin at the target), with the wind blowing up the page like the dispersion plot.

#: Legend label and colour of each guidance phase, in flight order; a phase not listed is
#: drawn in grey under its own name.
PHASE_STYLES: dict[str, tuple[str, str]] = {
    "energy_management": ("energy management", "#4C72B0"),
    "homing": ("homing", "#55A868"),
    "final_turn": ("final turn", "#C44E52"),
    "final_approach": ("final approach", "#8172B2"),
    "backing_approach": ("backing approach", "#CCB974"),
    "min_miss": ("min-miss", "#64B5CD"),
}
#: The legend labels of :data:`PHASE_STYLES`.
PHASE_LABELS = tuple(label for label, _ in PHASE_STYLES.values())


def _phase_style(name: str) -> tuple[str, str]:
    return PHASE_STYLES.get(name, (name.replace("_", " "), "0.5"))


#: The zoom panel of the trajectory plot shows the track from where it last came within this
#: horizontal distance of the target [m]: the final turn and approach, which decide the miss.
ZOOM_RADIUS_M = 150.0


def _wrapped_deg(t: np.ndarray, angle_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Angles wrapped to (-180, 180] deg against time, with a NaN breaking the line at each
    wrap (so that no vertical stroke joins +180 to -180)."""
    deg = np.degrees(np.asarray(wrap_angle(np.asarray(angle_rad, dtype=float)), dtype=float))
    jump = np.flatnonzero(np.abs(np.diff(deg)) > 180.0) + 1
    if not jump.size:
        return t, deg
    return np.insert(t.astype(float), jump, np.nan), np.insert(deg, jump, np.nan)


def trajectory_plot(
    trajectory: Trajectory,
    events: Sequence[tuple[str, float, float, float, float]],
    *,
    away_distance_m: float | None = None,
    cycle_distance_m: float | None = None,
    turn_radius_m: float | None = None,
    target_north_m: float = 0.0,
    target_east_m: float = 0.0,
    title: str = "",
) -> Figure:
    """Ground track and time histories of one drop.

    Parameters
    ----------
    trajectory : Trajectory
        ``DropResult.trajectory``: its time, true state, phase, the signals ``brake``,
        ``heading_ref_rad`` and ``frame_heading_rad``, and its final-turn plans.
    events : sequence of (name, time_s, north_m, east_m, altitude_m)
    away_distance_m, cycle_distance_m, turn_radius_m : float
        Guidance geometry, for the energy-management box [m] (``None``: no box, e.g. a law
        without one).
    target_north_m, target_east_m : float
        The target, NED [m]: the origin of the ground track.
    title : str

    Returns
    -------
    matplotlib.figure.Figure
        Left: ground track (cross range right, down range up, metres, equal aspect) with the
        target, the EM box, the TIP, the FA start and the trajectory updates. Middle: the
        same, zoomed on the last :data:`ZOOM_RADIUS_M` to the target (final turn and
        approach; its extent is outlined on the whole track). Right: altitude, heading
        wrapped to +-180 deg (with its command) and brake against time, shaded by phase.
    """
    t = trajectory.time_s
    state = trajectory.state
    phase = trajectory.phase
    frame_heading = trajectory.signal("frame_heading_rad")
    chi = float(frame_heading[-1])
    tn, te = target_north_m, target_east_m

    def to_frame(north_m: ArrayLike, east_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        x_m, y_m = ned_to_target(np.asarray(north_m), np.asarray(east_m), tn, te, chi)
        return np.asarray(x_m), np.asarray(y_m)

    x, y = to_frame(state[:, 0], state[:, 1])
    ev = {name: (tt, n, e, h) for name, tt, n, e, h in reversed(list(events))}
    altitude = -state[:, 2]
    fig = Figure(figsize=(17.0, 7.0), layout="constrained")
    grid = fig.add_gridspec(3, 3, width_ratios=(1.15, 0.9, 1.0))
    ax = fig.add_subplot(grid[:, 0])
    zoom = fig.add_subplot(grid[:, 1])
    # the zoom: from the last time the drop came within ZOOM_RADIUS_M of the target
    outside = np.flatnonzero(np.hypot(x, y) > ZOOM_RADIUS_M)
    z0 = int(outside[-1]) + 1 if outside.size else 0
    flown = [*PHASE_STYLES, *sorted(set(phase.tolist()) - set(PHASE_STYLES))]
    for name in flown:
        mask = phase == name
        if np.any(mask):
            # break the line where the phase is absent so segments do not join across phases
            xs = np.where(mask, x, np.nan)
            ys = np.where(mask, y, np.nan)
            label, colour = _phase_style(name)
            ax.plot(ys, xs, color=colour, lw=1.6, label=label)
            if np.any(mask[z0:]):
                zoom.plot(ys[z0:], xs[z0:], color=colour, lw=1.8, label=label)
    # the box as it was laid out when energy management ended (its frame follows the wind
    # estimate), drawn in the final frame; not at all for runs that start at the TIP
    em = np.flatnonzero(phase == "energy_management")
    if em.size and None not in (away_distance_m, cycle_distance_m, turn_radius_m):
        assert away_distance_m is not None and cycle_distance_m is not None
        assert turn_radius_m is not None
        R = turn_radius_m
        chi_box = float(frame_heading[em[-1]])
        near, far = -away_distance_m, -away_distance_m - cycle_distance_m
        bx = np.array([near, near, far, far])
        by = np.array([-R, R, R, -R])
        box_x, box_y = to_frame(*target_to_ned(bx, by, tn, te, chi_box))
        ax.fill(box_y, box_x, facecolor="0.85", edgecolor="0.5", lw=0.8, zorder=0, label="EM box")
    for i, plan in enumerate(trajectory.plans):
        px, py = to_frame(plan.north_m, plan.east_m)
        for a in (ax, zoom):
            a.plot(py, px, "k--", lw=0.9, label="planned turn" if i == 0 else None)
            if i > 0:
                a.plot(py[0], px[0], "kd", ms=6, label="trajectory update" if i == 1 else None)
    marks = (("release", "k^", "release"), ("em_exit", "bs", "EM exit"), ("tip", "ro", "TIP"),
             ("fa_start", "mD", "FA start"), ("impact", "kx", "impact"))  # fmt: skip
    for name, style, label in marks:
        if name in ev:
            ex, ey = to_frame(ev[name][1], ev[name][2])
            ax.plot(ey, ex, style, ms=8, label=f"{label} ({round(ev[name][3])} m)")
            if math.hypot(ex, ey) <= ZOOM_RADIUS_M:
                zoom.plot(ey, ex, style, ms=8, label=f"{label} ({round(ev[name][3])} m)")
    for a in (ax, zoom):
        a.plot(0.0, 0.0, "*", color="gold", mec="k", ms=16, label="target", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("cross range [m]")
    ax.set_ylabel("down range (along the wind) [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "ground track")
    if z0 > 0:
        # the zoom's extent: its own track and the target, with a margin
        zx = np.concatenate([x[z0:], [0.0]])
        zy = np.concatenate([y[z0:], [0.0]])
        pad = 0.08 * max(float(np.ptp(zx)), float(np.ptp(zy)), 20.0)
        zoom.set_xlim(float(zy.min()) - pad, float(zy.max()) + pad)
        zoom.set_ylim(float(zx.min()) - pad, float(zx.max()) + pad)
        # its outline on the whole track
        (x_lo, x_hi), (y_lo, y_hi) = zoom.get_ylim(), zoom.get_xlim()
        ax.plot([y_lo, y_hi, y_hi, y_lo, y_lo], [x_lo, x_lo, x_hi, x_hi, x_lo], color="0.4",
                lw=0.8, ls=":", zorder=1)  # fmt: skip
    zoom.set_aspect("equal", adjustable="box")
    zoom.set_xlabel("cross range [m]")
    zoom.set_ylabel("down range [m]")
    zoom.grid(True, alpha=0.3)
    zoom.set_title(f"last {ZOOM_RADIUS_M:.0f} m to the target: final turn and approach")

    axes = [fig.add_subplot(grid[i, 2]) for i in range(3)]
    # phase spans, each reaching to the start of the next so that they tile the time axis
    change = np.flatnonzero(phase[1:] != phase[:-1]) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(t) - 1]])
    for a in axes:
        for i0, i1 in zip(starts, ends, strict=True):
            a.axvspan(t[i0], t[i1], color=_phase_style(phase[i0])[1], alpha=0.08, lw=0)
        a.grid(True, alpha=0.3)
    axes[0].plot(t, altitude, "k", lw=1.2)
    axes[0].set_ylabel("altitude [m]")
    axes[1].plot(*_wrapped_deg(t, state[:, 5]), "k", lw=1.2, label="heading")
    axes[1].plot(
        *_wrapped_deg(t, trajectory.signal("heading_ref_rad")),
        "r--",
        lw=1.0,
        label="command",
    )
    axes[1].set_ylabel("heading [deg]")
    axes[1].set_ylim(-185.0, 185.0)
    axes[1].set_yticks([-180, -90, 0, 90, 180])
    axes[1].legend(loc="best", fontsize=8)
    axes[2].step(t, trajectory.signal("brake"), "k", where="post", lw=1.0)
    axes[2].set_ylabel("brake δa/d [-]")
    axes[2].set_ylim(-1.1, 1.1)
    axes[2].set_xlabel("time since release [s]")
    return fig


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
    xa, ya = _finite_pairs(a_downrange_m, a_crossrange_m)
    xb, yb = _finite_pairs(b_downrange_m, b_crossrange_m)
    fig, ax = _axes(ax, (6.4, 7.6))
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
    _target_frame_axes(ax)
    ax.set_title(title or f"impact dispersion: {label_a} vs {label_b}")
    # Below the axes, so that it never hides impacts.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=1, fontsize="small")
    return fig


# =============================================================================================
# Release planning (dropsim plan)
# =============================================================================================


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
    from matplotlib.lines import Line2D
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    fig, ax = _axes(ax, (8.2, 8.9))
    handles: list[object] = []
    styles = {"guided": ("#d62728", "-"), "unguided": ("#ff7f0e", "--")}
    markers = {"succeeded": "o", "undecided": "s", "failed": "X"}
    colour_scale = None
    for mode, reg in regions.items():
        color, ls = styles.get(mode, ("k", "-"))
        bound = reg.get("bound")
        if isinstance(bound, dict):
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
    for mode in ("guided", "unguided"):
        flown = points.get(mode)
        if flown is None or not len(flown["p"]):
            continue
        color = styles[mode][0]
        size = 16 if mode == "guided" else 10
        for outcome, marker in markers.items():
            pick = np.asarray(flown["outcome"]) == outcome
            if not pick.any():
                continue
            colour_scale = ax.scatter(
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
    for mode, reg in regions.items():
        color, ls = styles.get(mode, ("k", "-"))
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
        carp = reg.get("carp")
        best = reg.get("best")
        if isinstance(carp, dict):
            ax.plot(
                carp["east_m"], carp["north_m"], marker="P", ms=13, color=color, mec="k", zorder=6
            )
            heading = carp.get("heading_rad")
            if isinstance(heading, float) and math.isfinite(heading):
                # the aircraft's heading at release, an arrow of a twentieth of the bound
                span = (
                    0.1 * float(bound["radius_m"])
                    if isinstance(bound := reg.get("bound"), dict)
                    else 100.0
                )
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
        elif isinstance(best, dict):
            ax.plot(
                best["east_m"], best["north_m"], marker="D", ms=10, color=color, mec="k", zorder=6
            )
            handles.append(
                Line2D(
                    [], [], marker="D", ms=8, color=color, mec="k", ls="",
                    label=f"{mode} best point: p = {best['p']:.2f} "
                    f"({best['p_ci_low']:.2f}-{best['p_ci_high']:.2f})",
                )
            )  # fmt: skip
    field_drawn = colour_scale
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
    if field_drawn is not None:
        cbar = fig.colorbar(field_drawn, ax=ax, shrink=0.8, pad=0.02)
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


# =============================================================================================
# Sweeps
# =============================================================================================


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
    fig, ax = _axes(ax, (7.2, 4.8))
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
