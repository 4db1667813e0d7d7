"""The release window: the stretch of a straight run-in track inside a plan's LAR.

A crew does not release at a point: it flies a straight run-in at a heading and an airspeed and
releases while it is over the right stretch of the track. Given a finished plan (its guided LAR,
the lattice polygons of ``plan.json``, and the points it flew, ``plan.parquet``) and a run-in
(:class:`RunIn`), :func:`release_window` finds

* the aircraft's ground track: its heading's airspeed vector plus the forecast wind at the
  release altitude (the aircraft crabs; the track is where it goes over the ground), through the
  CARP (or a given point near it);
* where the track enters and leaves the LAR, as signed distances along the track from the point
  the track passes through (negative: before it) and as seconds at the ground speed;
* the best point flown on the track inside the window (the flown lattice node whose square the
  track crosses, highest p), with its Wilson interval.

The LAR's polygons are the outline of the lattice squares of its nodes, so where a straight
line enters and leaves them is exact: the crossings of the line with every edge (outer rings
and holes), each stretch between two consecutive crossings kept when its midpoint lies inside.

A window is only meaningful for a plan whose points were released on the run-in's heading
(``plan --heading scenario`` with the scenario's ``release.heading_deg`` the run-in's, or a
plan whose rule gave that same heading everywhere); :func:`release_window` refuses any other.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.plan import TABLE, PlanError, points_in_ring, read_plan_of, wilson_interval
from dropsim.scenario import Scenario, forecast_wind_ned_mps

FloatArray = NDArray[np.float64]

#: Largest difference between the run-in's heading and a plan point's release heading [rad]
#: (plan.json stores headings as doubles: anything larger is another heading).
HEADING_TOLERANCE_RAD = 1e-6
#: The columns of ``plan.parquet`` a window reads.
_POINT_COLUMNS = ("point", "release_north_m", "release_east_m", "release_heading_rad", "p",
                  "within", "drops")  # fmt: skip
#: Crossings closer than this along the track are one [m].
_SAME_M = 1e-6


class WindowError(PlanError):
    """A release window that cannot be found (the track misses the LAR, a plan flown on other
    headings, a wind faster than the aircraft); the message is one line."""


@dataclass(frozen=True, kw_only=True)
class RunIn:
    """A straight run-in.

    Attributes
    ----------
    heading_rad : float
        The aircraft's heading through the air, clockwise from true north (towards) [rad].
    airspeed_mps : float
        The aircraft's true airspeed [m/s] (> 0).
    through_north_m, through_east_m : float or None
        A point of the track, NED [m]; ``None``: the plan's guided CARP.
    """

    heading_rad: float
    airspeed_mps: float
    through_north_m: float | None = None
    through_east_m: float | None = None

    def __post_init__(self) -> None:
        if not math.isfinite(self.heading_rad):
            raise WindowError(f"heading_rad: expected a finite heading, got {self.heading_rad!r}")
        if not (math.isfinite(self.airspeed_mps) and self.airspeed_mps > 0.0):
            raise WindowError(f"airspeed_mps: expected > 0 m/s, got {self.airspeed_mps!r}")
        if (self.through_north_m is None) != (self.through_east_m is None):
            raise WindowError("through_north_m: give both through_north_m and through_east_m")


@dataclass(frozen=True, kw_only=True)
class WindowPoint:
    """A flown release point of the plan on the track.

    Attributes
    ----------
    point : str
        Its key (folder under ``OUT/points/``).
    north_m, east_m : float
        The point, NED [m].
    along_m : float
        Its position along the track from the track's reference point (positive after) [m].
    across_m : float
        Its distance from the track, positive right of it [m].
    p, p_ci_low, p_ci_high : float
        Its p and Wilson interval.
    drops : int
    """

    point: str
    north_m: float
    east_m: float
    along_m: float
    across_m: float
    p: float
    p_ci_low: float
    p_ci_high: float
    drops: int


@dataclass(frozen=True, kw_only=True)
class ReleaseWindow:
    """The stretch of a run-in track inside the LAR.

    Attributes
    ----------
    heading_rad, airspeed_mps : float
        The run-in's (:class:`RunIn`).
    wind_north_mps, wind_east_mps : float
        Forecast wind at the release altitude, NED [m/s].
    track_rad : float
        Direction of the ground track, clockwise from north (towards) [rad].
    ground_speed_mps : float
        Speed over the ground along the track [m/s].
    through_north_m, through_east_m : float
        The track's reference point (the CARP unless given), NED [m]; along-track distances
        are measured from it.
    enter_m, leave_m : float
        Where the track enters and leaves the LAR's stretch that holds (or is nearest) the
        reference point, along the track [m] (negative: before the reference point).
    stretches : tuple of (float, float)
        Every stretch of the track inside the LAR, in flight order [m].
    best : WindowPoint or None
        The flown point with the highest p whose lattice square the window crosses (``None``
        when none was flown there).
    step_m : float
        The plan's lattice step [m].
    """

    heading_rad: float
    airspeed_mps: float
    wind_north_mps: float
    wind_east_mps: float
    track_rad: float
    ground_speed_mps: float
    through_north_m: float
    through_east_m: float
    enter_m: float
    leave_m: float
    stretches: tuple[tuple[float, float], ...]
    best: WindowPoint | None
    step_m: float

    @property
    def enter_s(self) -> float:
        """Seconds from the reference point to the window's start (negative: before) [s]."""
        return self.enter_m / self.ground_speed_mps

    @property
    def leave_s(self) -> float:
        """Seconds from the reference point to the window's end [s]."""
        return self.leave_m / self.ground_speed_mps

    @property
    def length_m(self) -> float:
        """Length of the window along the track [m]."""
        return self.leave_m - self.enter_m

    @property
    def duration_s(self) -> float:
        """How long the aircraft is over the window [s]."""
        return self.length_m / self.ground_speed_mps

    def position(self, along_m: float) -> tuple[float, float]:
        """The point of the track ``along_m`` from the reference point, NED [m]."""
        return (
            self.through_north_m + along_m * math.cos(self.track_rad),
            self.through_east_m + along_m * math.sin(self.track_rad),
        )


def ground_track(
    heading_rad: float, airspeed_mps: float, wind_north_mps: float, wind_east_mps: float
) -> tuple[float, float]:
    """The ground track's direction [rad] and speed [m/s] of an aircraft flying ``heading_rad``
    at ``airspeed_mps`` in a wind (NED, towards) [m/s].

    Raises
    ------
    WindowError
        A wind whose component against the heading is as fast as the aircraft (no progress).
    """
    vn = airspeed_mps * math.cos(heading_rad) + wind_north_mps
    ve = airspeed_mps * math.sin(heading_rad) + wind_east_mps
    along = vn * math.cos(heading_rad) + ve * math.sin(heading_rad)
    if along <= 0.0:
        raise WindowError(
            f"airspeed_mps: {airspeed_mps:g} m/s makes no headway against a "
            f"{math.hypot(wind_north_mps, wind_east_mps):.1f} m/s wind on heading "
            f"{math.degrees(heading_rad) % 360.0:.0f} deg"
        )
    return math.atan2(ve, vn), math.hypot(vn, ve)


def _rings(polygons: Sequence[Mapping[str, Any]]) -> list[tuple[FloatArray, FloatArray]]:
    rings = []
    for poly in polygons:
        for ring in (poly, *(poly.get("holes") or ())):
            rings.append((np.asarray(ring["north_m"], float), np.asarray(ring["east_m"], float)))
    return rings


def inside_lar(
    polygons: Sequence[Mapping[str, Any]], north_m: FloatArray, east_m: FloatArray
) -> NDArray[np.bool_]:
    """Which points lie inside the LAR's polygons (outer rings less their holes)."""
    inside = np.zeros(np.shape(north_m), dtype=bool)
    for poly in polygons:
        here = points_in_ring(north_m, east_m, poly["north_m"], poly["east_m"])
        for hole in poly.get("holes") or ():
            here &= ~points_in_ring(north_m, east_m, hole["north_m"], hole["east_m"])
        inside |= here
    return inside


def track_crossings(
    polygons: Sequence[Mapping[str, Any]],
    north_m: float,
    east_m: float,
    track_rad: float,
) -> FloatArray:
    """Where the line through ``(north_m, east_m)`` along ``track_rad`` meets the polygons'
    edges: sorted distances along it [m] (an edge along the line gives its ends)."""
    un, ue = math.cos(track_rad), math.sin(track_rad)
    found: list[float] = []
    for rn, re_ in _rings(polygons):
        an, ae = rn, re_
        dn, de = np.roll(rn, -1) - rn, np.roll(re_, -1) - re_
        # a + r d = p + s u: solve for r (along the edge) and s (along the line)
        det = dn * ue - de * un
        ok = np.abs(det) > 1e-12 * (np.abs(dn) + np.abs(de))
        wn, we = north_m - an, east_m - ae
        with np.errstate(divide="ignore", invalid="ignore"):
            r = (wn * ue - we * un) / det
            s = (wn * de - we * dn) / det
        hit = ok & (r >= -1e-12) & (r <= 1.0 + 1e-12)
        found.extend(float(x) for x in s[hit])
    values = np.sort(np.asarray(found, dtype=float))
    if values.size:
        keep = np.concatenate(([True], np.diff(values) > _SAME_M))
        values = values[keep]
    return values


def track_stretches(
    polygons: Sequence[Mapping[str, Any]], north_m: float, east_m: float, track_rad: float
) -> list[tuple[float, float]]:
    """The stretches of the line (as in :func:`track_crossings`) inside the LAR, in order [m]."""
    s = track_crossings(polygons, north_m, east_m, track_rad)
    if s.size < 2:
        return []
    mid = 0.5 * (s[:-1] + s[1:])
    inside = inside_lar(
        polygons, north_m + mid * math.cos(track_rad), east_m + mid * math.sin(track_rad)
    )
    out: list[tuple[float, float]] = []
    for k in np.nonzero(inside)[0]:
        lo, hi = float(s[k]), float(s[k + 1])
        if out and abs(out[-1][1] - lo) <= _SAME_M:
            out[-1] = (out[-1][0], hi)
        else:
            out.append((lo, hi))
    return out


def _chosen(stretches: list[tuple[float, float]]) -> tuple[float, float]:
    """The stretch holding 0 (the reference point), else the nearest to it."""
    return min(
        stretches, key=lambda st: 0.0 if st[0] <= 0.0 <= st[1] else min(abs(st[0]), abs(st[1]))
    )


def check_headings(points: Mapping[str, Sequence[Any]], heading_rad: float) -> None:
    """Refuse a plan whose points were released on another heading than the run-in's.

    Raises
    ------
    WindowError
    """
    h = np.asarray(points["release_heading_rad"], float)
    if not h.size:
        return
    off = np.abs(np.angle(np.exp(1j * (h - heading_rad))))
    if float(off.max()) > HEADING_TOLERANCE_RAD:
        lo, hi = (math.degrees(float(x)) % 360.0 for x in (h.min(), h.max()))
        raise WindowError(
            f"release.heading_deg: the plan's points were released on headings {lo:.1f}-"
            f"{hi:.1f} deg, the run-in flies {math.degrees(heading_rad) % 360.0:.1f} deg: its LAR "
            "does not hold on this run-in (plan with --heading scenario)"
        )


def best_on_track(
    points: Mapping[str, Sequence[Any]],
    *,
    through_north_m: float,
    through_east_m: float,
    track_rad: float,
    step_m: float,
    enter_m: float,
    leave_m: float,
) -> WindowPoint | None:
    """The flown point with the highest p (then the highest lower bound, then the nearest to
    the track) whose lattice square the window's stretch of the track crosses."""
    n = np.asarray(points["release_north_m"], float) - through_north_m
    e = np.asarray(points["release_east_m"], float) - through_east_m
    c, s = math.cos(track_rad), math.sin(track_rad)
    along, across = n * c + e * s, -n * s + e * c
    # the half-width of a square seen across the track, and its half-length along it
    reach = 0.5 * step_m * (abs(c) + abs(s))
    pick = (
        (np.abs(across) <= reach + _SAME_M)
        & (along >= enter_m - reach)
        & (along <= leave_m + reach)
    )
    if not pick.any():
        return None
    p = np.asarray(points["p"], float)
    within = np.asarray(points["within"], int)
    drops = np.asarray(points["drops"], int)
    lows = np.array(
        [wilson_interval(int(w), int(d))[0] for w, d in zip(within, drops, strict=True)]
    )
    idx = np.nonzero(pick)[0]
    k = int(max(idx, key=lambda i: (p[i], lows[i], -abs(across[i]))))
    lo, hi = wilson_interval(int(within[k]), int(drops[k]))
    return WindowPoint(
        point=str(points["point"][k]),
        north_m=float(n[k] + through_north_m),
        east_m=float(e[k] + through_east_m),
        along_m=float(along[k]),
        across_m=float(across[k]),
        p=float(p[k]),
        p_ci_low=lo,
        p_ci_high=hi,
        drops=int(drops[k]),
    )


def release_window(
    region: Mapping[str, Any],
    points: Mapping[str, Sequence[Any]],
    run_in: RunIn,
    *,
    wind_north_mps: float,
    wind_east_mps: float,
) -> ReleaseWindow:
    """The release window of a run-in across a plan's LAR.

    Parameters
    ----------
    region : mapping
        A region of ``plan.json`` (``regions["guided"]``): ``polygons``, ``lattice``
        (``step_m``) and ``carp``.
    points : mapping of str to sequence
        The region's flown points, columns of ``plan.parquet``: ``point``,
        ``release_north_m``, ``release_east_m``, ``release_heading_rad``, ``p``, ``within``,
        ``drops``.
    run_in : RunIn
    wind_north_mps, wind_east_mps : float
        Forecast wind at the release altitude, NED (towards) [m/s].

    Raises
    ------
    WindowError
        An empty LAR with no point given, a plan flown on other headings, a track that misses
        the LAR, or no headway.
    """
    check_headings(points, run_in.heading_rad)
    track, speed = ground_track(
        run_in.heading_rad, run_in.airspeed_mps, wind_north_mps, wind_east_mps
    )
    if run_in.through_north_m is not None and run_in.through_east_m is not None:
        n0, e0 = run_in.through_north_m, run_in.through_east_m
    else:
        carp = region.get("carp")
        if not isinstance(carp, Mapping):
            raise WindowError("the plan's guided LAR is empty: it has no CARP and no window")
        n0, e0 = float(carp["north_m"]), float(carp["east_m"])
    stretches = track_stretches(region.get("polygons") or (), n0, e0, track)
    if not stretches:
        raise WindowError(
            f"the run-in's track ({math.degrees(track) % 360.0:.1f} deg through N {n0:.0f} m "
            f"E {e0:.0f} m) does not cross the plan's guided LAR"
        )
    enter, leave = _chosen(stretches)
    step = float(region["lattice"]["step_m"])
    best = best_on_track(
        points,
        through_north_m=n0,
        through_east_m=e0,
        track_rad=track,
        step_m=step,
        enter_m=enter,
        leave_m=leave,
    )
    return ReleaseWindow(
        heading_rad=run_in.heading_rad,
        airspeed_mps=run_in.airspeed_mps,
        wind_north_mps=wind_north_mps,
        wind_east_mps=wind_east_mps,
        track_rad=track,
        ground_speed_mps=speed,
        through_north_m=n0,
        through_east_m=e0,
        enter_m=enter,
        leave_m=leave,
        stretches=tuple(stretches),
        best=best,
        step_m=step,
    )


def plan_points(plan_dir: Path, mode: str = "guided") -> dict[str, list[Any]]:
    """The points a finished plan flew in one mode: the columns of ``plan.parquet`` that
    :func:`release_window` reads, as lists.

    Raises
    ------
    WindowError
        No readable ``plan.parquet`` in the folder.
    """
    import pyarrow.parquet as pq

    path = Path(plan_dir) / TABLE
    columns = ["mode", *_POINT_COLUMNS]
    try:
        table = pq.read_table(path, columns=columns).to_pydict()
    except (OSError, ValueError, KeyError) as exc:
        raise WindowError(f"{path}: cannot read the plan's points ({exc})") from None
    keep = [k for k, m in enumerate(table["mode"]) if m == mode]
    return {c: [table[c][k] for k in keep] for c in _POINT_COLUMNS}


def scenario_run_in(scenario: Scenario, heading_rad: float) -> RunIn:
    """The scenario's run-in on ``heading_rad`` (the plan's release heading): the aircraft's
    speed of its ``deployment`` section, through the plan's CARP.

    Raises
    ------
    WindowError
        A scenario without a ``deployment`` section (no aircraft speed).
    """
    dep = scenario.nominal.deployment
    if dep is None:
        raise WindowError(
            "deployment.aircraft_speed_mps: a run-in needs the aircraft's speed (the scenario "
            "has no deployment section)"
        )
    return RunIn(heading_rad=heading_rad, airspeed_mps=dep.aircraft_speed_mps)


def plan_window(
    scenario: Scenario, plan_dir: Path, doc: Mapping[str, Any] | None = None
) -> ReleaseWindow:
    """The release window of the scenario's run-in across its finished plan's guided LAR: on
    the plan's release heading (``--heading scenario``: the scenario's ``release.heading_deg``;
    ``into_wind``: into the forecast wind), at the aircraft's speed, through the CARP
    (``doc``: the plan's summary when already read, :func:`~dropsim.campaign.plan.read_plan_of`).

    Raises
    ------
    PlanError
        No finished plan of the scenario in ``plan_dir``.
    WindowError
        See :func:`release_window` and :func:`scenario_run_in`.
    """
    if doc is None:
        doc = read_plan_of(scenario, plan_dir)
    region = doc.get("regions", {}).get("guided")
    if not isinstance(region, Mapping):
        raise WindowError(f"{plan_dir}: the plan has no guided region")
    carp = region.get("carp")
    if not isinstance(carp, Mapping):
        raise WindowError(f"{plan_dir}: the plan's guided LAR is empty: it has no CARP, no window")
    nom = scenario.nominal
    wn, we = forecast_wind_ned_mps(nom.wind, nom.release_altitude_m)
    run_in = scenario_run_in(scenario, float(carp["heading_rad"]))
    return release_window(
        region, plan_points(plan_dir), run_in, wind_north_mps=wn, wind_east_mps=we
    )


def stick_stretch(
    window: ReleaseWindow, count: int, interval_s: float
) -> tuple[float, float] | None:
    """Where the first bundle of a stick of ``count`` bundles ``interval_s`` apart may leave
    so that the last leaves inside the window too: ``(enter_m, leave_m - (count - 1)
    interval_s v_g)`` along the track [m]; ``None`` when the stick is longer than the window."""
    length = (count - 1) * interval_s * window.ground_speed_mps
    if length > window.length_m:
        return None
    return window.enter_m, window.leave_m - length


def window_line(window: ReleaseWindow) -> str:
    """The window in one line, as the plan and the card print it."""
    best = window.best
    text = (
        f"release window on the run-in (heading {math.degrees(window.heading_rad) % 360.0:.0f} "
        f"deg, track {math.degrees(window.track_rad) % 360.0:.0f} deg, ground speed "
        f"{window.ground_speed_mps:.1f} m/s): enters {window.enter_m:+.0f} m "
        f"({window.enter_s:+.1f} s), leaves {window.leave_m:+.0f} m ({window.leave_s:+.1f} s) "
        f"from the CARP, {window.length_m:.0f} m, {window.duration_s:.1f} s long"
    )
    if best is not None:
        text += (
            f"; best point on the track {best.along_m:+.0f} m: p = {best.p:.2f} (95 % CI "
            f"{best.p_ci_low:.2f}-{best.p_ci_high:.2f}, {best.drops} drops)"
        )
    return text


def window_report(scenario: Scenario, plan_dir: Path) -> tuple[ReleaseWindow | None, list[str]]:
    """What ``dropsim plan`` prints of the window: nothing for a scenario without an aircraft
    speed (no ``deployment``), else the window's line (:func:`window_line`) and, with
    ``bundles``, where the stick's first bundle may leave, or why there is no window."""
    if scenario.nominal.deployment is None:
        return None, []
    try:
        window = plan_window(scenario, plan_dir)
    except WindowError as exc:
        return None, [f"no release window: {exc}"]
    lines = [window_line(window)]
    sticks = scenario.bundles
    if sticks is not None:
        first = stick_stretch(window, sticks.count, sticks.interval_s)
        what = f"stick of {sticks.count} bundles {sticks.interval_s:g} s apart"
        lines.append(
            f"{what}: longer than the window"
            if first is None
            else f"{what}: first bundle out from {first[0]:+.0f} to {first[1]:+.0f} m "
            f"({first[0] / window.ground_speed_mps:+.1f} to "
            f"{first[1] / window.ground_speed_mps:+.1f} s) from the CARP"
        )
    return window, lines
