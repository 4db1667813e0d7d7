"""The release window of a straight run-in across a LAR of known shape (issue 27, item 1).

The LAR is built the way a plan builds it (dropsim.campaign.plan.region_polygons over a lattice
mask), here a rectangle of lattice squares, so its edges are known in closed form: the window's
ends are where a straight line through the reference point leaves that rectangle. The
tolerances are those of double-precision arithmetic on metre-sized numbers (1e-9 m).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dropsim.campaign.plan import Lattice, region_polygons
from dropsim.campaign.release_window import (
    RunIn,
    WindowError,
    ground_track,
    release_window,
    track_stretches,
)

STEP = 50.0
HALF = 10


def _rectangle(i_lo: int, i_hi: int, j_lo: int, j_hi: int, hole: int = -1) -> list[dict]:
    """Polygons of the lattice squares of nodes i_lo..i_hi (north) x j_lo..j_hi (east), less a
    square hole of nodes |i|, |j| <= hole."""
    lattice = Lattice(origin_north_m=0.0, origin_east_m=0.0, step_m=STEP, half=HALF, coarse=1)
    k = np.arange(-HALF, HALF + 1)
    i, j = np.meshgrid(k, k, indexing="ij")
    mask = (i >= i_lo) & (i <= i_hi) & (j >= j_lo) & (j <= j_hi)
    if hole >= 0:
        mask &= ~((np.abs(i) <= hole) & (np.abs(j) <= hole))
    return region_polygons(lattice, mask)


def _region(polygons: list[dict], carp: tuple[float, float] = (0.0, 0.0)) -> dict:
    return {
        "polygons": polygons,
        "lattice": {"step_m": STEP},
        "carp": {"north_m": carp[0], "east_m": carp[1]},
    }


def _points(rows: list[tuple[float, float, int, int]], heading_rad: float) -> dict[str, list]:
    """Flown points (north, east, within, drops), all released on ``heading_rad``."""
    return {
        "point": [f"n{n:+.0f}_e{e:+.0f}" for n, e, _, _ in rows],
        "release_north_m": [n for n, _, _, _ in rows],
        "release_east_m": [e for _, e, _, _ in rows],
        "release_heading_rad": [heading_rad] * len(rows),
        "p": [w / d for _, _, w, d in rows],
        "within": [w for _, _, w, _ in rows],
        "drops": [d for _, _, _, d in rows],
    }


def test_ground_track_adds_the_wind() -> None:
    # due north at 50 m/s in a 10 m/s wind towards the east: track atan(10/50), speed sqrt(2600)
    track, speed = ground_track(0.0, 50.0, 0.0, 10.0)
    assert track == pytest.approx(math.atan2(10.0, 50.0), abs=1e-15)
    assert speed == pytest.approx(math.sqrt(2600.0), rel=1e-15)
    with pytest.raises(WindowError, match="no headway"):
        ground_track(0.0, 10.0, -12.0, 0.0)


@pytest.mark.parametrize("heading_deg", [0.0, 30.0, 45.0, 100.0, 200.0, 315.0])
def test_window_ends_on_a_rectangle(heading_deg: float) -> None:
    # nodes i -4..4, j -2..6: the squares span north -225..225 m and east -125..325 m
    n_lo, n_hi, e_lo, e_hi = -225.0, 225.0, -125.0, 325.0
    h = math.radians(heading_deg)
    c, s = math.cos(h), math.sin(h)
    # closed form: the line p(t) = t (cos h, sin h) leaves the box where the first of its two
    # slabs ends, on either side of 0
    ends = []
    for lo, hi, u in ((n_lo, n_hi, c), (e_lo, e_hi, s)):
        if abs(u) > 1e-12:
            a, b = sorted((lo / u, hi / u))
            ends.append((a, b))
    enter = max(a for a, _ in ends)
    leave = min(b for _, b in ends)
    w = release_window(
        _region(_rectangle(-4, 4, -2, 6)),
        _points([], h),
        RunIn(heading_rad=h, airspeed_mps=60.0),
        wind_north_mps=0.0,
        wind_east_mps=0.0,
    )
    assert w.track_rad == pytest.approx(math.atan2(s, c), abs=1e-15)
    assert w.enter_m == pytest.approx(enter, abs=1e-9)
    assert w.leave_m == pytest.approx(leave, abs=1e-9)
    assert w.enter_s == pytest.approx(enter / 60.0, abs=1e-9)
    assert w.duration_s == pytest.approx((leave - enter) / 60.0, abs=1e-9)
    assert w.stretches == ((w.enter_m, w.leave_m),)


def test_window_in_a_crosswind_follows_the_ground_track() -> None:
    # heading north at 40 m/s, wind 30 m/s towards the east: track 36.87 deg, 50 m/s over the
    # ground; on the rectangle above the track leaves through north = 225 m at t = 225 / 0.8
    w = release_window(
        _region(_rectangle(-4, 4, -2, 6)),
        _points([], 0.0),
        RunIn(heading_rad=0.0, airspeed_mps=40.0),
        wind_north_mps=0.0,
        wind_east_mps=30.0,
    )
    assert w.ground_speed_mps == pytest.approx(50.0, rel=1e-15)
    assert w.leave_m == pytest.approx(225.0 / 0.8, abs=1e-9)
    # enters through east = -125 m: t = -125 / 0.6
    assert w.enter_m == pytest.approx(-125.0 / 0.6, abs=1e-9)
    assert w.leave_s == pytest.approx(225.0 / 0.8 / 50.0, abs=1e-12)


def test_a_hole_splits_the_track_into_two_stretches() -> None:
    # rectangle nodes -4..4 x -4..4 (+-225 m) less the hole |i|, |j| <= 1 (+-75 m)
    polygons = _rectangle(-4, 4, -4, 4, hole=1)
    assert track_stretches(polygons, 0.0, 0.0, 0.0) == [(-225.0, -75.0), (75.0, 225.0)]
    # a track along east = 100 m misses the hole: one stretch
    assert track_stretches(polygons, 0.0, 100.0, 0.0) == [(-225.0, 225.0)]
    # diagonal through the hole's corners (a vertex crossing): -225..-75 and 75..225 along
    # the diagonal, times sqrt(2)
    r2 = math.sqrt(2.0)
    got = track_stretches(polygons, 0.0, 0.0, math.pi / 4)
    flat = [x for stretch in got for x in stretch]
    assert flat == pytest.approx([-225.0 * r2, -75.0 * r2, 75.0 * r2, 225.0 * r2], abs=1e-9)


def test_the_window_holding_the_reference_point_is_chosen() -> None:
    polygons = _rectangle(-4, 4, -4, 4, hole=1)
    w = release_window(
        _region(polygons, carp=(150.0, 0.0)),
        _points([], 0.0),
        RunIn(heading_rad=0.0, airspeed_mps=50.0),
        wind_north_mps=0.0,
        wind_east_mps=0.0,
    )
    # through N 150: the second stretch, 75..225 m north, is -75..+75 m along the track
    assert (w.enter_m, w.leave_m) == pytest.approx((-75.0, 75.0), abs=1e-9)
    assert len(w.stretches) == 2


def test_best_point_is_the_highest_p_on_the_track() -> None:
    h = 0.0
    rows = [
        (0.0, 0.0, 45, 50),  # the CARP, on the track
        (100.0, 0.0, 49, 50),  # on the track, higher p: the best
        (-100.0, 0.0, 30, 50),
        (0.0, 100.0, 50, 50),  # off the track (two squares east): ignored
        (500.0, 0.0, 50, 50),  # on the line but outside the window: ignored
    ]
    w = release_window(
        _region(_rectangle(-4, 4, -2, 6)),
        _points(rows, h),
        RunIn(heading_rad=h, airspeed_mps=50.0),
        wind_north_mps=0.0,
        wind_east_mps=0.0,
    )
    assert w.best is not None
    assert (w.best.north_m, w.best.east_m, w.best.along_m) == (100.0, 0.0, 100.0)
    assert w.best.p == pytest.approx(0.98)
    assert w.best.p_ci_low < w.best.p < w.best.p_ci_high


def test_plan_on_other_headings_is_refused() -> None:
    pts = _points([(0.0, 0.0, 45, 50)], math.radians(90.0))
    with pytest.raises(WindowError, match=r"release.heading_deg: .* 90.0-90.0 deg"):
        release_window(
            _region(_rectangle(-4, 4, -2, 6)),
            pts,
            RunIn(heading_rad=0.0, airspeed_mps=50.0),
            wind_north_mps=0.0,
            wind_east_mps=0.0,
        )


def test_a_track_that_misses_the_lar_is_an_error() -> None:
    with pytest.raises(WindowError, match="does not cross"):
        release_window(
            _region(_rectangle(-4, 4, -2, 6)),
            _points([], 0.0),
            RunIn(heading_rad=0.0, airspeed_mps=50.0, through_north_m=0.0, through_east_m=900.0),
            wind_north_mps=0.0,
            wind_east_mps=0.0,
        )


def test_stick_stretch_leaves_room_for_the_last_bundle() -> None:
    from dropsim.campaign.release_window import stick_stretch

    w = release_window(
        _region(_rectangle(-4, 4, -2, 6)),
        _points([], 0.0),
        RunIn(heading_rad=0.0, airspeed_mps=50.0),
        wind_north_mps=0.0,
        wind_east_mps=0.0,
    )
    # 3 bundles 2 s apart at 50 m/s: the stick is 200 m long; the window is -225..225 m
    assert stick_stretch(w, 3, 2.0) == pytest.approx((-225.0, 25.0), abs=1e-9)
    assert stick_stretch(w, 1, 0.0) == (w.enter_m, w.leave_m)
    assert stick_stretch(w, 10, 1.0) == pytest.approx((-225.0, -225.0), abs=1e-9)  # just fits
    assert stick_stretch(w, 11, 1.0) is None
