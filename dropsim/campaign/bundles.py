"""Several bundles a pass: a stick of N bundles released T seconds apart along the run-in.

A pass is one draw of the scenario (:meth:`dropsim.scenario.Scenario.sample` at the pass's
index): its wind, gusts, vehicle and aircraft errors (the release dispersion) are shared by
every bundle of the pass. Bundle ``k`` (0-based) leaves the aircraft ``k T`` seconds after the
first, so its release point is the pass's moved by ``k T`` times the aircraft's ground velocity
(its airspeed along the release heading plus the pass's wind at the release altitude, without
gusts), at the same altitude and heading; each bundle then opens from its own release point and
flies with its own sensor errors: its ``sensor_biases`` and ``sensor_noise`` streams are
children of the pass's (``spawn_key`` extended by ``k``), and bundle 0 keeps the pass's own, so
that a stick of one bundle is today's drop, bit for bit.

The bundles of a pass are flown in one task, recorded, and the closest approach of any two of
their canopies in the air (on the pass's clock, each canopy from the end of its opening to its
impact) is a column of each of the pass's rows.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.campaign.drops import _seed_columns, fly_sampled, run_drop
from dropsim.errors import ParameterError
from dropsim.scenario import SampledDrop, Scenario, stream_seed
from dropsim.truth.aircraft import Bundles
from dropsim.truth.sensors import MEASUREMENT_NAMES, draw_biases

__all__ = [
    "BUNDLE_COLUMNS",
    "Bundles",
    "aircraft_airspeed_mps",
    "bundle_drop",
    "closest_approach_m",
    "pass_track",
    "release_offset_m",
    "run_pass",
]

FloatArray = NDArray[np.float64]

#: Columns a bundled campaign's rows add (present when the scenario gives ``bundles``).
BUNDLE_COLUMNS = ("pass_id", "bundle", "pass_closest_approach_m")


def aircraft_airspeed_mps(scenario: Scenario) -> float:
    """The aircraft's true airspeed of a scenario's run-in [m/s].

    Parameters
    ----------
    scenario : Scenario
        A scenario with a ``deployment`` section (its ``aircraft_speed_mps``).

    Raises
    ------
    ParameterError
        No ``deployment`` section (no aircraft speed).
    """
    dep = scenario.nominal.deployment
    if dep is None:
        raise ParameterError(
            "deployment.aircraft_speed_mps",
            "bundles need the aircraft's speed (the scenario has no deployment section)",
        )
    return float(dep.aircraft_speed_mps)


def release_offset_m(
    sampled: SampledDrop, airspeed_mps: float, delay_s: float
) -> tuple[float, float]:
    """How far the aircraft has flown ``delay_s`` after the pass's first release, NED [m]:
    its airspeed along the release heading plus the pass's wind (without gusts) at the
    release altitude, times the delay.

    Parameters
    ----------
    sampled : SampledDrop
        The pass (its release heading, altitude and wind).
    airspeed_mps : float
        The aircraft's true airspeed [m/s].
    delay_s : float
        Time after the pass's first release [s].
    """
    cfg = sampled.config
    alt, wn, we = cfg.wind.arrays(None)
    h = cfg.release_altitude_m
    vn = airspeed_mps * math.cos(cfg.release_heading_rad) + float(np.interp(h, alt, wn))
    ve = airspeed_mps * math.sin(cfg.release_heading_rad) + float(np.interp(h, alt, we))
    return vn * delay_s, ve * delay_s


def _child(root_seed: int, pass_id: int, stream: str, bundle: int) -> np.random.SeedSequence:
    parent = stream_seed(root_seed, pass_id, stream)
    return np.random.SeedSequence(parent.entropy, spawn_key=(*parent.spawn_key, bundle))


def bundle_drop(
    scenario: Scenario,
    sampled: SampledDrop,
    *,
    root_seed: int,
    pass_id: int,
    bundle: int,
    interval_s: float,
    airspeed_mps: float,
) -> SampledDrop:
    """Bundle ``bundle`` of the pass ``sampled`` (bundle 0 is the pass itself, untouched).

    Parameters
    ----------
    scenario : Scenario
        The campaign's scenario.
    sampled : SampledDrop
        The pass: its wind, gusts and aircraft errors are the bundle's.
    root_seed : int
        The campaign's root seed; the bundle's own opening and sensor streams are drawn
        from it, the pass and the bundle number.
    pass_id : int
        The pass's index in the campaign.
    bundle : int
        The bundle's number in the stick, 0 for the first out.
    interval_s : float
        Time between two bundles' releases [s].
    airspeed_mps : float
        The aircraft's true airspeed along the run-in [m/s].
    """
    if bundle == 0:
        return sampled
    dn, de = release_offset_m(sampled, airspeed_mps, bundle * interval_s)
    cfg = sampled.config
    biases = draw_biases(
        cfg.sensors, np.random.default_rng(_child(root_seed, pass_id, "sensor_biases", bundle))
    )
    config = replace(
        cfg,
        release_north_m=cfg.release_north_m + dn,
        release_east_m=cfg.release_east_m + de,
        sensor_biases=biases,
    )
    inputs: dict[str, float | int | str] = dict(sampled.inputs)
    inputs["release_north_m"] = config.release_north_m
    inputs["release_east_m"] = config.release_east_m
    for name, value in zip(MEASUREMENT_NAMES, biases.values, strict=True):
        inputs[f"sensor_bias_{name}"] = float(value)
    rng = np.random.default_rng(_child(root_seed, pass_id, "sensor_noise", bundle))
    return SampledDrop(config=config, rng=rng, inputs=inputs)


def closest_approach_m(tracks: list[tuple[FloatArray, FloatArray] | None]) -> float:
    """The smallest distance between any two canopies in the air at the same time [m].

    Parameters
    ----------
    tracks : list of (time, position) or None
        Per bundle: times on the pass's clock [s], shape ``(n,)``, increasing, and positions
        NED [m], shape ``(n, 3)``; ``None`` for a bundle that has no flight to compare.

    Returns
    -------
    float
        NaN when no two canopies were in the air together.
    """
    best = math.inf
    for a in range(len(tracks)):
        for b in range(a + 1, len(tracks)):
            ta, tb = tracks[a], tracks[b]
            if ta is None or tb is None:
                continue
            best = min(best, _pair_closest_m(ta, tb))
    return best if math.isfinite(best) else math.nan


def _pair_closest_m(a: tuple[FloatArray, FloatArray], b: tuple[FloatArray, FloatArray]) -> float:
    lo, hi = max(a[0][0], b[0][0]), min(a[0][-1], b[0][-1])
    if not lo <= hi:
        return math.inf
    times = np.union1d(a[0], b[0])
    times = times[(times >= lo) & (times <= hi)]
    gap = np.zeros_like(times)
    for k in range(3):
        gap += (np.interp(times, a[0], a[1][:, k]) - np.interp(times, b[0], b[1][:, k])) ** 2
    return float(np.sqrt(gap.min())) if times.size else math.inf


def pass_track(
    sampled: SampledDrop, result: Any, delay_s: float
) -> tuple[FloatArray, FloatArray] | None:
    """A bundle's canopy on the pass's clock: its recorded trajectory's times (from the end of
    its opening) moved by its release delay and the opening time, and its NED positions.

    Parameters
    ----------
    sampled : SampledDrop
        The bundle's sampled drop (its opening time).
    result : DropResult
        The bundle's flown drop, recorded; None or no trajectory gives None.
    delay_s : float
        The bundle's release after the pass's first [s].
    """
    tr = result.trajectory
    if tr is None or not len(tr.time_s):
        return None
    dep = sampled.config.deployment
    opening = 0.0 if dep is None else float(dep.opening_time_s)
    return np.asarray(tr.time_s, float) + delay_s + opening, np.asarray(tr.state[:, :3], float)


def run_pass(
    scenario: Scenario, bundles: Bundles, root_seed: int, pass_id: int, *, engine: str = "auto"
) -> list[dict[str, Any]]:
    """Sample and fly every bundle of one pass; their rows, in bundle order. Never raises.

    Each row is :func:`dropsim.campaign.drops.run_drop`'s for its bundle, with ``drop_id``
    :meth:`Bundles.drop_id`, ``drop_index`` the pass's (the seed's index), and
    :data:`BUNDLE_COLUMNS`. A stick of one flies without recording: its row is today's
    drop's plus those columns.

    Parameters
    ----------
    scenario : Scenario
        The campaign's scenario.
    bundles : Bundles
        The stick: how many bundles a pass and their interval.
    root_seed : int
        The campaign's root seed.
    pass_id : int
        The pass's index (the seed streams' drop index).
    engine : str
        The loop that flies each bundle (:data:`dropsim.campaign.drops.ENGINES`).
    """
    from dropsim.sim import DropResult

    def columns(bundle: int) -> dict[str, Any]:
        return {"drop_id": bundles.drop_id(pass_id, bundle), "pass_id": pass_id, "bundle": bundle}

    if bundles.count == 1:
        return [
            {
                **run_drop(scenario, root_seed, pass_id, engine=engine),
                **columns(0),
                "pass_closest_approach_m": math.nan,
            }
        ]
    rows: list[dict[str, Any]] = []
    tracks: list[tuple[FloatArray, FloatArray] | None] = []
    try:
        first = scenario.sample(root_seed, pass_id)
        airspeed = aircraft_airspeed_mps(scenario)
    except Exception as exc:
        failed = DropResult.failure("error", f"sampling: {type(exc).__name__}: {exc}").as_row()
        return [
            {
                **_seed_columns(root_seed, pass_id),
                **failed,
                **columns(k),
                "pass_closest_approach_m": math.nan,
            }
            for k in range(bundles.count)
        ]
    for k in range(bundles.count):
        sampled = bundle_drop(
            scenario, first, root_seed=root_seed, pass_id=pass_id, bundle=k,
            interval_s=bundles.interval_s, airspeed_mps=airspeed,
        )  # fmt: skip
        row, result = fly_sampled(
            scenario, _seed_columns(root_seed, pass_id), sampled, record=True, engine=engine
        )
        rows.append({**row, **columns(k)})
        tracks.append(
            None if result is None else pass_track(sampled, result, k * bundles.interval_s)
        )
    closest = closest_approach_m(tracks)
    return [{**row, "pass_closest_approach_m": closest} for row in rows]


def run_chunk_of_passes(
    scenario: Scenario,
    bundles: Bundles,
    root_seed: int,
    drop_ids: Sequence[int],
    *,
    engine: str = "auto",
) -> list[dict[str, Any]]:
    """The rows of these ``drop_ids`` (bundles), in the order given: each pass they belong to
    flown once (a chunk of whole passes flies each pass once; a lone bundle, as a campaign
    retries one after a worker died, flies its whole pass for its one row)."""
    wanted = [int(i) for i in drop_ids]
    rows: dict[int, dict[str, Any]] = {}
    for pass_id in dict.fromkeys(bundles.pass_of(i)[0] for i in wanted):
        for row in run_pass(scenario, bundles, root_seed, pass_id, engine=engine):
            rows[int(row["drop_id"])] = row
    return [rows[i] for i in wanted]


def bundle_crash_row(
    bundles: Bundles, row: dict[str, Any], sampled_inputs: dict[str, Any] | None
) -> dict[str, Any]:
    """A crashed bundle's row (:func:`dropsim.campaign.runner.crash_row`): the seed columns of
    its pass, its pass's inputs when they could be drawn, and the bundle columns."""
    drop_id = int(row["drop_id"])
    pass_id, bundle = bundles.pass_of(drop_id)
    out = {**row, "drop_index": pass_id, **(sampled_inputs or {})}
    out.update(drop_id=drop_id, pass_id=pass_id, bundle=bundle, pass_closest_approach_m=math.nan)
    return out
