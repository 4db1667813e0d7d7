"""Statistics of a stick: per bundle, and for the whole pass.

For a campaign flown with ``bundles`` (:mod:`dropsim.campaign.bundles`), the impacts table has
one row per bundle with its ``pass_id`` and ``bundle``. Per bundle position in the stick: how
many landed, p that it landed within the radius (Wilson interval) and its median miss. For the
stick: p that *every* bundle of a pass landed within the radius (a pass with a bundle that did
not land fails), the spread of the pass's impacts along the aircraft's ground track (the
largest minus the smallest along-track coordinate of its landed bundles: how long a stretch of
the drop zone a stick covers) and the closest approach of two canopies of a pass in the air.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from dropsim.campaign.plan import PlanSettings, wilson_interval

#: The radius a stick is judged by when no plan gives one (the plan's default) [m].
DEFAULT_RADIUS_M = PlanSettings().radius_m


@dataclass(frozen=True, kw_only=True)
class BundleStats:
    """One position in the stick, over every pass."""

    bundle: int
    n: int
    n_landed: int
    within: int
    p: float
    p_ci_low: float
    p_ci_high: float
    median_miss_m: float


@dataclass(frozen=True, kw_only=True)
class StickStats:
    """The stick over every pass.

    Attributes
    ----------
    radius_m : float
        The criterion [m].
    track_rad : float
        The ground track the spread is measured along, clockwise from north [rad].
    bundles : tuple of BundleStats
    n_passes, all_within : int
        Passes, and those whose every bundle landed within ``radius_m``.
    p_all, p_all_ci_low, p_all_ci_high : float
        ``all_within / n_passes`` and its Wilson interval.
    spread_median_m, spread_p95_m : float
        Median and 95th percentile of the along-track spread of a pass's landed impacts [m]
        (NaN without a pass with two landed bundles).
    closest_min_m, closest_p05_m : float
        Smallest and 5th-percentile closest approach of two canopies of a pass [m].
    """

    radius_m: float
    track_rad: float
    bundles: tuple[BundleStats, ...]
    n_passes: int
    all_within: int
    p_all: float
    p_all_ci_low: float
    p_all_ci_high: float
    spread_median_m: float
    spread_p95_m: float
    closest_min_m: float
    closest_p05_m: float


def _quantile(values: Any, q: float) -> float:
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    return float(np.quantile(v, q)) if v.size else math.nan


def stick_stats(df: Any, radius_m: float, track_rad: float) -> StickStats:
    """The statistics of a bundled impacts table (a pandas DataFrame with ``pass_id``,
    ``bundle``, ``status``, ``miss_m``, ``impact_north_m``, ``impact_east_m`` and
    ``pass_closest_approach_m``)."""
    landed = (df["status"] == "landed").to_numpy()
    miss = df["miss_m"].to_numpy(float)
    ok = landed & (miss <= radius_m)
    along = df["impact_north_m"].to_numpy(float) * math.cos(track_rad) + df[
        "impact_east_m"
    ].to_numpy(float) * math.sin(track_rad)
    bundle = df["bundle"].to_numpy(int)
    passes = df["pass_id"].to_numpy(int)
    per: list[BundleStats] = []
    for k in sorted(set(bundle.tolist())):
        pick = bundle == k
        n, w = int(pick.sum()), int(ok[pick].sum())
        lo, hi = wilson_interval(w, n)
        per.append(
            BundleStats(
                bundle=k, n=n, n_landed=int(landed[pick].sum()), within=w, p=w / n,
                p_ci_low=lo, p_ci_high=hi,
                median_miss_m=_quantile(miss[pick & landed], 0.5),
            )
        )  # fmt: skip
    ids, inverse = np.unique(passes, return_inverse=True)
    every = np.ones(ids.size, dtype=bool)
    np.logical_and.at(every, inverse, ok)
    spread = np.full(ids.size, math.nan)
    for j in range(ids.size):
        a = along[(inverse == j) & landed]
        if a.size >= 2:
            spread[j] = float(a.max() - a.min())
    closest = df.groupby("pass_id")["pass_closest_approach_m"].first().to_numpy(float)
    w_all = int(every.sum())
    lo, hi = wilson_interval(w_all, int(ids.size))
    finite = closest[np.isfinite(closest)]
    return StickStats(
        radius_m=radius_m,
        track_rad=track_rad,
        bundles=tuple(per),
        n_passes=int(ids.size),
        all_within=w_all,
        p_all=w_all / ids.size,
        p_all_ci_low=lo,
        p_all_ci_high=hi,
        spread_median_m=_quantile(spread, 0.5),
        spread_p95_m=_quantile(spread, 0.95),
        closest_min_m=float(finite.min()) if finite.size else math.nan,
        closest_p05_m=_quantile(closest, 0.05),
    )


def stick_lines(s: StickStats) -> list[str]:
    """The statistics as printed lines."""
    lines = [
        f"bundle {b.bundle}: p(miss <= {s.radius_m:g} m) = {b.p:.2f} (95 % CI {b.p_ci_low:.2f}-"
        f"{b.p_ci_high:.2f}), {b.n_landed} of {b.n} landed, median miss {b.median_miss_m:.1f} m"
        for b in s.bundles
    ]
    lines.append(
        f"stick: every bundle within {s.radius_m:g} m on {s.all_within} of {s.n_passes} passes, "
        f"p = {s.p_all:.2f} (95 % CI {s.p_all_ci_low:.2f}-{s.p_all_ci_high:.2f}); spread along "
        f"the track ({math.degrees(s.track_rad) % 360.0:.0f} deg) median "
        f"{s.spread_median_m:.1f} m, 95 % {s.spread_p95_m:.1f} m; closest approach of two "
        f"canopies: smallest {s.closest_min_m:.1f} m, 5 % of passes below {s.closest_p05_m:.1f} m"
    )
    return lines


def campaign_stick_lines(
    scenario: Any, impacts_path: Any, radius_m: float = DEFAULT_RADIUS_M
) -> list[str]:
    """The stick statistics of a finished bundled campaign, as printed lines, along the
    ground track of the scenario's run-in (its release heading at the aircraft's speed in the
    forecast wind at the release altitude)."""
    from dropsim.campaign.bundles import aircraft_airspeed_mps
    from dropsim.campaign.release_window import ground_track
    from dropsim.io.impacts_table import read_impacts
    from dropsim.scenario import forecast_wind_ned_mps

    nom = scenario.nominal
    wn, we = forecast_wind_ned_mps(nom.wind, nom.release_altitude_m)
    track, _ = ground_track(nom.release_heading_rad, aircraft_airspeed_mps(scenario), wn, we)
    df, _ = read_impacts(impacts_path)
    return stick_lines(stick_stats(df, radius_m, track))


def stick_lines_of_run(scenario: Any, impacts_path: Any, plan_dir: Any = None) -> list[str]:
    """:func:`campaign_stick_lines` at the radius of the plan a campaign was released from
    (``dropsim run --plan``), or :data:`DEFAULT_RADIUS_M`."""
    radius = DEFAULT_RADIUS_M
    if plan_dir is not None:
        from dropsim.campaign.plan import read_plan

        radius = float(read_plan(plan_dir)["settings"]["radius_m"])
    return campaign_stick_lines(scenario, impacts_path, radius)
