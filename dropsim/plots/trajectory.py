"""Trajectory figure of one drop: ground track, its zoom on the final turn and approach, and
the time histories (Slegers & Yakimenko 2011, Fig. 7, 8 and 10).

Drawn in the frame guidance flew its terminal phase in (x along the wind it believed, origin at
the target), with the wind blowing up the page like the dispersion plot.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from dropsim.frames import ned_to_target, target_to_ned, wrap_angle
from dropsim.trajectory import Trajectory

__all__ = ["PHASE_LABELS", "PHASE_STYLES", "ZOOM_RADIUS_M", "trajectory_plot"]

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
    state = trajectory.state
    phase = trajectory.phase
    frame_heading = trajectory.signal("frame_heading_rad")
    to_frame = _TargetFrame(target_north_m, target_east_m, float(frame_heading[-1]))
    x, y = to_frame(state[:, 0], state[:, 1])
    fig = Figure(figsize=(17.0, 7.0), layout="constrained")
    grid = fig.add_gridspec(3, 3, width_ratios=(1.15, 0.9, 1.0))
    ax = fig.add_subplot(grid[:, 0])
    zoom = fig.add_subplot(grid[:, 1])
    # the zoom: from the last time the drop came within ZOOM_RADIUS_M of the target
    outside = np.flatnonzero(np.hypot(x, y) > ZOOM_RADIUS_M)
    z0 = int(outside[-1]) + 1 if outside.size else 0
    _phase_tracks(ax, zoom, x, y, phase, z0)
    em = np.flatnonzero(phase == "energy_management")
    if em.size and None not in (away_distance_m, cycle_distance_m, turn_radius_m):
        assert away_distance_m is not None and cycle_distance_m is not None
        assert turn_radius_m is not None
        # the box as it was laid out when energy management ended (its frame follows the
        # wind estimate), drawn in the final frame; not at all for runs that start at the TIP
        box = (away_distance_m, cycle_distance_m, turn_radius_m)
        _em_box(ax, to_frame, box, float(frame_heading[em[-1]]))
    _plans_and_events(ax, zoom, to_frame, trajectory, events)
    for a in (ax, zoom):
        a.plot(0.0, 0.0, "*", color="gold", mec="k", ms=16, label="target", zorder=5)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("cross range [m]")
    ax.set_ylabel("down range (along the wind) [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title or "ground track")
    if z0 > 0:
        _zoom_extent(ax, zoom, x[z0:], y[z0:])
    zoom.set_aspect("equal", adjustable="box")
    zoom.set_xlabel("cross range [m]")
    zoom.set_ylabel("down range [m]")
    zoom.grid(True, alpha=0.3)
    zoom.set_title(f"last {ZOOM_RADIUS_M:.0f} m to the target: final turn and approach")
    _time_histories([fig.add_subplot(grid[i, 2]) for i in range(3)], trajectory)
    return fig


class _TargetFrame:
    """NED positions [m] to the target frame of heading ``chi_rad`` about the target, as
    arrays (x down range, y cross range)."""

    def __init__(self, target_north_m: float, target_east_m: float, chi_rad: float) -> None:
        self.north_m, self.east_m, self.chi_rad = target_north_m, target_east_m, chi_rad

    def __call__(self, north_m: ArrayLike, east_m: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        x_m, y_m = ned_to_target(
            np.asarray(north_m), np.asarray(east_m), self.north_m, self.east_m, self.chi_rad
        )
        return np.asarray(x_m), np.asarray(y_m)


def _phase_tracks(
    ax: Axes, zoom: Axes, x: np.ndarray, y: np.ndarray, phase: np.ndarray, z0: int
) -> None:
    """The ground track a line per phase, on the whole track and (from ``z0``) the zoom."""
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


def _em_box(
    ax: Axes, to_frame: _TargetFrame, box: tuple[float, float, float], chi_box_rad: float
) -> None:
    """The energy-management box (away distance, cycle distance, turn radius [m]) laid out in
    the frame of heading ``chi_box_rad``, drawn in ``to_frame``'s."""
    away_m, cycle_m, R = box
    near, far = -away_m, -away_m - cycle_m
    bx = np.array([near, near, far, far])
    by = np.array([-R, R, R, -R])
    box_x, box_y = to_frame(*target_to_ned(bx, by, to_frame.north_m, to_frame.east_m, chi_box_rad))
    ax.fill(box_y, box_x, facecolor="0.85", edgecolor="0.5", lw=0.8, zorder=0, label="EM box")


def _plans_and_events(
    ax: Axes,
    zoom: Axes,
    to_frame: _TargetFrame,
    trajectory: Trajectory,
    events: Sequence[tuple[str, float, float, float, float]],
) -> None:
    """The planned final turns, the trajectory updates and the marked events (those within
    :data:`ZOOM_RADIUS_M` of the target on the zoom too)."""
    for i, plan in enumerate(trajectory.plans):
        px, py = to_frame(plan.north_m, plan.east_m)
        for a in (ax, zoom):
            a.plot(py, px, "k--", lw=0.9, label="planned turn" if i == 0 else None)
            if i > 0:
                a.plot(py[0], px[0], "kd", ms=6, label="trajectory update" if i == 1 else None)
    ev = {name: (tt, n, e, h) for name, tt, n, e, h in reversed(list(events))}
    marks = (("release", "k^", "release"), ("em_exit", "bs", "EM exit"), ("tip", "ro", "TIP"),
             ("fa_start", "mD", "FA start"), ("impact", "kx", "impact"))  # fmt: skip
    for name, style, label in marks:
        if name in ev:
            ex, ey = to_frame(ev[name][1], ev[name][2])
            ax.plot(ey, ex, style, ms=8, label=f"{label} ({round(ev[name][3])} m)")
            if math.hypot(ex, ey) <= ZOOM_RADIUS_M:
                zoom.plot(ey, ex, style, ms=8, label=f"{label} ({round(ev[name][3])} m)")


def _zoom_extent(ax: Axes, zoom: Axes, x: np.ndarray, y: np.ndarray) -> None:
    """The zoom's extent, its own track (``x``, ``y``) and the target with a margin, and its
    outline on the whole track."""
    zx = np.concatenate([x, [0.0]])
    zy = np.concatenate([y, [0.0]])
    pad = 0.08 * max(float(np.ptp(zx)), float(np.ptp(zy)), 20.0)
    zoom.set_xlim(float(zy.min()) - pad, float(zy.max()) + pad)
    zoom.set_ylim(float(zx.min()) - pad, float(zx.max()) + pad)
    (x_lo, x_hi), (y_lo, y_hi) = zoom.get_ylim(), zoom.get_xlim()
    ax.plot([y_lo, y_hi, y_hi, y_lo, y_lo], [x_lo, x_lo, x_hi, x_hi, x_lo], color="0.4",
            lw=0.8, ls=":", zorder=1)  # fmt: skip


def _time_histories(axes: list[Axes], trajectory: Trajectory) -> None:
    """Altitude, heading (with its command) and brake against time, shaded by phase."""
    t = trajectory.time_s
    state = trajectory.state
    phase = trajectory.phase
    # phase spans, each reaching to the start of the next so that they tile the time axis
    change = np.flatnonzero(phase[1:] != phase[:-1]) + 1
    starts = np.concatenate([[0], change])
    ends = np.concatenate([change, [len(t) - 1]])
    for a in axes:
        for i0, i1 in zip(starts, ends, strict=True):
            a.axvspan(t[i0], t[i1], color=_phase_style(phase[i0])[1], alpha=0.08, lw=0)
        a.grid(True, alpha=0.3)
    axes[0].plot(t, -state[:, 2], "k", lw=1.2)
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
