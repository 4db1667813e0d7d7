"""The trajectory plot draws the ground track about the scenario's target."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from dropsim.io.scenario_reader import load_scenario
from dropsim.plots import PHASE_LABELS, trajectory_plot
from dropsim.sim import simulate_drop

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


def test_ground_track_is_drawn_about_the_target() -> None:
    """The Fig. 7 run, drawn once as flown (target at the origin) and once with every position
    moved 1000 m north and 500 m east, target included: the drawn lines are the same, and
    the track ends at the drop's miss (cross range right, down range up)."""
    sc = load_scenario(SCENARIOS / "slegers2011_fig7.yaml")
    drop = sc.nominal_drop(sensor_errors=False)
    result = simulate_drop(drop.config, drop.rng, record=True)
    assert result.trajectory is not None
    geometry = {"away_distance_m": 450.0, "cycle_distance_m": 125.0, "turn_radius_m": 37.5}
    events = [(e.name, e.time_s, e.north_m, e.east_m, e.altitude_m) for e in result.events]

    def moved(arr: np.ndarray) -> np.ndarray:
        out = np.array(arr, dtype=float, copy=True)
        out[..., 0] += 1000.0
        out[..., 1] += 500.0
        return out

    tr = result.trajectory
    assert tr.plans  # the Fig. 7 run plans its final turn
    shifted = dataclasses.replace(
        tr,
        state=moved(tr.state),
        plans=tuple(
            dataclasses.replace(p, north_m=p.north_m + 1000.0, east_m=p.east_m + 500.0)
            for p in tr.plans
        ),
    )
    shifted_events = [(n, t, north + 1000.0, east + 500.0, h) for n, t, north, east, h in events]

    here = trajectory_plot(result.trajectory, events, **geometry)
    there = trajectory_plot(
        shifted, shifted_events, target_north_m=1000.0, target_east_m=500.0, **geometry
    )
    lines_here = [ln.get_xydata() for ln in here.axes[0].get_lines()]
    lines_there = [ln.get_xydata() for ln in there.axes[0].get_lines()]
    assert len(lines_here) == len(lines_there) > 0
    for a, b in zip(lines_here, lines_there, strict=True):
        assert np.allclose(a, b, equal_nan=True, atol=1e-6)
    phases = [ln for ln in here.axes[0].get_lines() if ln.get_label() in PHASE_LABELS]
    last = phases[-1].get_xydata()  # the final approach, as (cross range, down range)
    last = last[np.all(np.isfinite(last), axis=1)][-1]
    # the last recorded sample is within one control period (< 1 m here) of the impact
    assert abs(np.hypot(*last) - result.miss_m) < 2.0
