"""Several bundles a pass (issue 27, item 2): a stick of one is today's drop bit for bit; the
bundles of a pass share its wind and aircraft errors, are released ``k T`` apart along the
aircraft's ground track, and fly with their own sensor streams; the closest approach of two
canopies is a closed-form distance on straight tracks.

The scenario is the run-in example (three bundles a pass) lowered to 250 m above the ground
(a few seconds a pass); the functions below are given their stick explicitly.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from _support import ROOT

from dropsim.campaign.bundles import (
    Bundles,
    bundle_drop,
    closest_approach_m,
    release_offset_m,
    run_pass,
)
from dropsim.campaign.drops import run_drop
from dropsim.errors import ParameterError
from dropsim.io.scenario_reader import load_scenario

EXAMPLE = ROOT / "scenarios" / "run_in_example.yaml"
SEED = 20261224


@pytest.fixture(scope="module")
def scenario(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    text = EXAMPLE.read_text()
    text = text.replace("altitude_msl_m: 1220.0", "altitude_msl_m: 670.0")
    text = text.replace("range_m: 1500.0", "range_m: 500.0")
    text = text.replace(
        "soundings/example_site.csv", str(EXAMPLE.parent / "soundings/example_site.csv")
    )
    path = tmp_path_factory.mktemp("bundles") / "small.yaml"
    path.write_text(text)
    return load_scenario(path)


def _same(a: object, b: object) -> bool:
    """Equal, bit for bit (NaN equals NaN)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def test_a_stick_of_one_is_todays_drop_bit_for_bit(scenario) -> None:  # type: ignore[no-untyped-def]
    for pass_id in (0, 3):
        today = run_drop(scenario, SEED, pass_id)
        (row,) = run_pass(scenario, Bundles(count=1, interval_s=0.0), SEED, pass_id)
        assert set(row) - set(today) == {"pass_id", "bundle", "pass_closest_approach_m"}
        assert all(_same(row[k], today[k]) for k in today), pass_id
        assert (row["pass_id"], row["bundle"]) == (pass_id, 0)


@pytest.mark.slow
def test_bundles_of_a_pass_share_the_wind_and_space_along_the_track(scenario) -> None:  # type: ignore[no-untyped-def]
    sticks = Bundles(count=3, interval_s=1.5)
    pass_id = 2
    rows = run_pass(scenario, sticks, SEED, pass_id)
    today = run_drop(scenario, SEED, pass_id)
    assert [r["bundle"] for r in rows] == [0, 1, 2]
    assert [r["drop_id"] for r in rows] == [6, 7, 8]
    assert all(r["drop_index"] == pass_id for r in rows)
    # bundle 0 is the pass's drop, recorded or not, bit for bit
    assert all(_same(rows[0][k], today[k]) for k in today if k != "drop_id")
    # the pass's draws are shared: every wind, vehicle and gust input is equal
    shared = [
        k
        for k in today
        if k.startswith(("wind_", "gust_", "parafoil_")) or k == "release_altitude_m"
    ]
    assert "wind_speed_mps" in shared or any(k.startswith("wind_") for k in shared)
    for k in shared:
        assert all(_same(r[k], rows[0][k]) for r in rows), k
    # each bundle its own sensor biases
    biases = [tuple(r[k] for k in r if k.startswith("sensor_bias_")) for r in rows]
    assert len(set(biases)) == 3
    # released k T apart along the ground velocity: airspeed on the heading plus the pass's wind
    first = scenario.sample(SEED, pass_id)
    cfg = first.config
    alt, wn, we = cfg.wind.arrays(None)
    h = cfg.release_heading_rad
    vn = 65.0 * math.cos(h) + float(np.interp(cfg.release_altitude_m, alt, wn))
    ve = 65.0 * math.sin(h) + float(np.interp(cfg.release_altitude_m, alt, we))
    for k, r in enumerate(rows):
        assert r["release_north_m"] - rows[0]["release_north_m"] == pytest.approx(
            k * 1.5 * vn, abs=1e-9
        )
        assert r["release_east_m"] - rows[0]["release_east_m"] == pytest.approx(
            k * 1.5 * ve, abs=1e-9
        )
    # one closest approach for the pass, on every row; positive and finite for landed canopies
    ca = {r["pass_closest_approach_m"] for r in rows}
    assert len(ca) == 1 and 0.0 < ca.pop() < math.inf
    # a pass is a pure function of (scenario, seed, pass)
    again = run_pass(scenario, sticks, SEED, pass_id)
    assert all(_same(a[k], b[k]) for a, b in zip(rows, again, strict=True) for k in a)


def test_bundle_zero_is_the_pass_itself(scenario) -> None:  # type: ignore[no-untyped-def]
    first = scenario.sample(SEED, 1)
    same = bundle_drop(
        scenario, first, root_seed=SEED, pass_id=1, bundle=0, interval_s=2.0, airspeed_mps=65.0
    )
    assert same is first
    assert release_offset_m(first, 65.0, 0.0) == (0.0, 0.0)


def test_closest_approach_of_straight_tracks() -> None:
    t = np.linspace(0.0, 10.0, 41)
    a = (t, np.column_stack([t, 0.0 * t, 0.0 * t]))
    # b released 1 s later, 3 m to the east, flying the same line one metre behind a
    tb = t + 1.0
    b = (tb, np.column_stack([t, 3.0 + 0.0 * t, 0.0 * t]))
    assert closest_approach_m([a, b]) == pytest.approx(math.sqrt(10.0), abs=1e-12)
    # a third canopy that converges on a at t = 5 s
    c = (t, np.column_stack([t, 10.0 - 2.0 * t, 0.0 * t]))
    assert closest_approach_m([a, b, c]) == pytest.approx(0.0, abs=1e-12)
    # no two in the air together, or a bundle without a flight
    late = (t + 20.0, a[1])
    assert math.isnan(closest_approach_m([a, late, None]))


@pytest.mark.parametrize(
    ("count", "interval", "field"),
    [(0, 1.0, "count"), (51, 1.0, "count"), (True, 1.0, "count"), (3, 0.0, "interval_s"),
     (3, -1.0, "interval_s"), (3, 61.0, "interval_s"), (3, math.nan, "interval_s")],
)  # fmt: skip
def test_bad_bundles_name_their_field(count: int, interval: float, field: str) -> None:
    with pytest.raises(ParameterError) as err:
        Bundles(count=count, interval_s=interval)
    assert err.value.field == field


def test_stick_statistics_on_a_table_of_known_values() -> None:
    import pandas as pd

    from dropsim.campaign.plan import wilson_interval
    from dropsim.campaign.stick_stats import stick_lines, stick_stats

    # three passes of two bundles, track due east: pass 0 both within 50 m (spread 30 m),
    # pass 1 bundle 1 at 80 m (spread 100 m), pass 2 bundle 0 did not land (no spread)
    df = pd.DataFrame(
        {
            "pass_id": [0, 0, 1, 1, 2, 2],
            "bundle": [0, 1, 0, 1, 0, 1],
            "status": ["landed", "landed", "landed", "landed", "timeout", "landed"],
            "miss_m": [10.0, 20.0, 20.0, 80.0, math.nan, 5.0],
            "impact_north_m": [0.0, 0.0, 0.0, 0.0, math.nan, 0.0],
            "impact_east_m": [-10.0, 20.0, -20.0, 80.0, math.nan, 5.0],
            "pass_closest_approach_m": [12.0, 12.0, 4.0, 4.0, math.nan, math.nan],
        }
    )
    s = stick_stats(df, 50.0, math.pi / 2)
    assert (s.n_passes, s.all_within) == (3, 1)
    assert (s.p_all_ci_low, s.p_all_ci_high) == wilson_interval(1, 3)
    assert [b.within for b in s.bundles] == [2, 2]
    assert [b.n_landed for b in s.bundles] == [2, 3]
    assert s.spread_median_m == pytest.approx(65.0, abs=1e-12)  # of 30 and 100
    assert s.closest_min_m == 4.0
    assert "every bundle within 50 m on 1 of 3 passes" in stick_lines(s)[-1]


@pytest.mark.slow
def test_a_bundled_campaign_is_the_same_for_any_chunking_and_on_resume(
    scenario, tmp_path: Path
) -> None:  # type: ignore[no-untyped-def]
    import dataclasses

    import pyarrow.parquet as pq

    from dropsim.campaign.runner import run_campaign

    sticks = dataclasses.replace(scenario, bundles=Bundles(count=3, interval_s=1.0))
    a = run_campaign(sticks, n_drops=3, root_seed=SEED, jobs=1, out_dir=tmp_path / "a")
    b = run_campaign(
        sticks, n_drops=3, root_seed=SEED, jobs=1, out_dir=tmp_path / "b", chunk_size=1
    )
    ta, tb = pq.read_table(a.impacts_path), pq.read_table(b.impacts_path)
    assert ta.num_rows == 9 and ta.equals(tb)
    assert ta.column("pass_id").to_pylist() == [0, 0, 0, 1, 1, 1, 2, 2, 2]
    assert ta.column("bundle").to_pylist() == [0, 1, 2] * 3
    # grown by one pass on resume: the first three passes' rows unchanged
    c = run_campaign(sticks, n_drops=4, root_seed=SEED, jobs=1, out_dir=tmp_path / "a", resume=True)
    tc = pq.read_table(c.impacts_path)
    assert tc.num_rows == 12 and tc.slice(0, 9).equals(ta)
    # the same scenario without bundles writes none of the bundle columns
    bare = dataclasses.replace(scenario, bundles=None)
    plain = run_campaign(bare, n_drops=2, root_seed=SEED, jobs=1, out_dir=tmp_path / "p")
    names = pq.read_table(plain.impacts_path).column_names
    assert not {"pass_id", "bundle", "pass_closest_approach_m"} & set(names)
