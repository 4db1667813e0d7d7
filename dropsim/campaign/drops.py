"""One drop of a campaign, as a worker process flies it: sampled, flown, made a row.

The workers of :func:`dropsim.campaign.runner.run_campaign` unpickle their task function
from here, so this module imports only what flying a drop needs: the scenario, the closed
loop and their numpy and numba; not pandas, pyarrow or matplotlib, which only the
campaign's own process uses, nor scipy.optimize, whose work (the trim glide) the campaign's
process does once, with the MPC's gains, and hands to the workers (:func:`campaign_setup`;
docs/validation/performance.md#worker-start-up). pymap3d is imported only for a scenario
with a site.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

from dropsim.errors import ParameterError
from dropsim.scenario import SampledDrop, Scenario, seed_text
from dropsim.sim import ENGINES as ENGINES  # the loops a drop can be flown by
from dropsim.sim import (
    DropResult,
    FlightSetup,
    flight_setup,
    simulate_drop,
)

if TYPE_CHECKING:
    from dropsim.frames import Site
    from dropsim.truth.terrain import Terrain


def _seed_columns(root_seed: int, drop_id: int) -> dict[str, Any]:
    return {
        "drop_id": drop_id,
        "seed": seed_text(root_seed, drop_id),
        "root_seed": root_seed,
        "drop_index": drop_id,
    }


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def check_engine(engine: object) -> str:
    """``engine`` when it is one of :data:`ENGINES`; else a :class:`ParameterError` naming
    them. Entry points that fly drops call it first, before any folder is written."""
    if not isinstance(engine, str) or engine not in ENGINES:
        raise ParameterError("engine", f"expected one of {', '.join(ENGINES)}, got {engine!r}")
    return engine


def run_drop(
    scenario: Scenario, root_seed: int, drop_id: int, *, engine: str = "auto"
) -> dict[str, Any]:
    """Sample and fly one drop; return its row of the impacts table. Never raises.

    Parameters
    ----------
    scenario : Scenario
    root_seed : int
        Campaign root seed.
    drop_id : int
        Index of the drop (>= 0).
    engine : str
        The loop that flies it (:data:`ENGINES`); the row does not depend on it.

    Returns
    -------
    dict
        ``drop_id``, the seed description (``seed``, ``root_seed``, ``drop_index``), every
        sampled input, and :meth:`DropResult.as_row`. An exception (while sampling or
        flying) gives status ``"error"`` with ``"<Type>: <message>"``; a ``"landed"`` result
        with a non-finite impact or miss gives status ``"diverged"``.
    """
    row = _seed_columns(root_seed, drop_id)
    try:
        sampled = scenario.sample(root_seed, drop_id)
    except Exception as exc:
        row.update(DropResult.failure("error", f"sampling: {_one_line(exc)}").as_row())
        return row
    return fly_sampled(scenario, row, sampled, engine=engine)[0]


def fly_sampled(
    scenario: Scenario,
    row: dict[str, Any],
    sampled: SampledDrop,
    *,
    record: bool = False,
    engine: str = "auto",
) -> tuple[dict[str, Any], DropResult | None]:
    """Fly a sampled drop and complete its ``row`` (:func:`run_drop`); also the result
    (``None`` when the flight raised). Never raises."""
    row.update(sampled.inputs)
    result = None
    # simulate_drop's defaults are not passed (tests stand in for it with (config, rng))
    options: dict[str, Any] = {}
    if record:
        options["record"] = True
    if engine != "auto":
        options["engine"] = engine
    try:
        result = simulate_drop(sampled.config, sampled.rng, **options)
        result_row = result.as_row()
    except Exception as exc:
        result_row = DropResult.failure("error", _one_line(exc)).as_row()
    if result_row["status"] == "landed":
        impact = [result_row[k] for k in ("impact_north_m", "impact_east_m", "miss_m")]
        if not all(isinstance(v, float) and math.isfinite(v) for v in impact):
            failed = DropResult.failure("diverged", "landed with a non-finite impact point")
            result_row = failed.as_row()
    row.update(result_row)
    terrain = scenario.nominal.terrain
    ground_m = 0.0  # the impact's height above the site's ground: 0 on the flat ground
    if terrain is not None:
        ground_m = _terrain_height(terrain, row["impact_north_m"], row["impact_east_m"])
        row["impact_ground_elevation_m"] = scenario.nominal.ground_elevation_m + ground_m
    if scenario.site is not None:
        down = scenario.site.height_m - scenario.nominal.ground_elevation_m  # the ground plane
        if terrain is not None:
            down -= ground_m
        row.update(
            impact_geodetic(scenario.site, row["impact_north_m"], row["impact_east_m"], down)
        )
    return row, result


def _terrain_height(terrain: Terrain, north_m: float, east_m: float) -> float:
    """The terrain's height above the site's ground at an impact [m] (NaN: not landed)."""
    if not (math.isfinite(north_m) and math.isfinite(east_m)):
        return math.nan
    return terrain.height_at(north_m, east_m)


def impact_geodetic(
    site: Site, north_m: float, east_m: float, down_m: float = 0.0
) -> dict[str, float]:
    """``impact_latitude_deg`` and ``impact_longitude_deg`` (WGS84) of an impact on the
    ground plane of the site's NED frame (NaN for a drop that did not land)."""
    if not (math.isfinite(north_m) and math.isfinite(east_m)):
        return {"impact_latitude_deg": math.nan, "impact_longitude_deg": math.nan}
    # scalar math, not pymap3d's numpy functions: the columns must not depend on dispatch
    from dropsim.io.geodesy import ned_point_to_geodetic

    lat, lon, _ = ned_point_to_geodetic(north_m, east_m, down_m, site)
    return {
        "impact_latitude_deg": math.degrees(lat),
        "impact_longitude_deg": math.degrees(lon),
    }


def campaign_setup(scenario: Scenario, root_seed: int, drop_id: int) -> FlightSetup | None:
    """The nominal vehicle's set-up, from one drop of the campaign, to hand to its workers
    (``None`` when that drop cannot be sampled: each worker then computes its own)."""
    try:
        return flight_setup(scenario.sample(root_seed, drop_id).config)
    except Exception:  # the drop's own row says why
        return None
