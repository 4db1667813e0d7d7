"""Terminal phase closed on the 6-DoF plant: the paper's Fig. 7 and Fig. 8 runs.

Slegers & Yakimenko (2011) section 6: from the TIP (-33, 75, -93) m in W = -3.7 m/s and
(-137, 75, -93) m in W = -7.7 m/s, constant wind, no noise, R = 37.5 m, Tapp = 7.5 s,
eta_final = 0.95, t1 - texit = 3 s, tpre = 6 s, Kturn = 1, two updates; the paper's impact
errors are 0.4 m and 0.5 m. The guidance uses the plant's own Vh and Vv (6.62 / 3.49 m/s,
docs/model/plant.md#trim) as the estimates the paper's system makes in flight, and the true wind as
its
estimate from energy management.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dropsim.gnc.guidance import GuidanceParams
from dropsim.sim import DropConfig, simulate_drop
from dropsim.truth.sensors import SensorErrors
from dropsim.truth.wind import RampWind

# 2 m: a chosen acceptance bound (docs/validation/tolerances.md#terminal-runs), five times the
# paper's 0.4-0.5 m, allowing for a plant that sinks 14 % faster and turns with a different lag
# than the paper's (docs/model/plant.md#recalibrated-variant).
MISS_BOUND_M = 2.0


def terminal_config(wind_mps: float, tip_x_m: float, **guidance: object) -> DropConfig:
    return DropConfig(
        release_north_m=tip_x_m,
        release_east_m=75.0,
        release_altitude_m=93.0,
        release_heading_rad=0.0,
        wind=RampWind(speed_mps=wind_mps, towards_rad=0.0),
        sensors=SensorErrors.none(),
        start="tip",
        prior_wind_ned_mps=(wind_mps, 0.0),
        guidance=dataclasses.replace(GuidanceParams(), **guidance),  # type: ignore[arg-type]
    )


@pytest.mark.parametrize("air_data", ["estimate", "freeze"])
@pytest.mark.parametrize(("wind_mps", "tip_x_m"), [(3.7, -33.0), (7.7, -137.0)])
def test_fig7_fig8_impact_within_bound(wind_mps: float, tip_x_m: float, air_data: str) -> None:
    """Measured: 0.15 / 0.22 m with the exact prior frozen (the default, the paper's
    reading), 1.11 / 1.34 m with the wind fit running after the TIP (it starts cold at the
    TIP in these runs)."""
    cfg = terminal_config(wind_mps, tip_x_m, air_data_after_tip=air_data)
    result = simulate_drop(cfg, np.random.default_rng(0))
    assert result.status == "landed"
    assert result.miss_m < MISS_BOUND_M
    names = [e.name for e in result.events]
    assert names == ["release", "tip", "fa_start", "impact"]


def test_fig8_lands_backwards_heading_into_wind() -> None:
    """W = -7.7 m/s exceeds Vh: the parafoil lands moving backwards over the ground (towards
    +x, downwind) while heading into the wind (psi near -pi), Fig. 3 and Fig. 8."""
    result = simulate_drop(terminal_config(7.7, -137.0), np.random.default_rng(0))
    assert abs(math.cos(result.impact_track_rad) - 1.0) < 0.05  # ground track downwind (north)
    assert math.cos(result.impact_heading_rad) < -0.95  # heading upwind (south)
    assert result.impact_ground_speed_mps < 7.7 - 6.0


def test_two_updates_are_made() -> None:
    """Section 6: two trajectory updates during the final turn (three IDVD solutions, each
    published in the guidance output and recorded as a plan)."""
    result = simulate_drop(terminal_config(3.7, -33.0), np.random.default_rng(0), record=True)
    assert result.trajectory is not None
    plan_times = np.array([p.time_s for p in result.trajectory.plans])
    assert len(plan_times) == 3
    tip, fa = result.event("tip"), result.event("fa_start")
    assert tip is not None and fa is not None
    assert plan_times[0] == tip.time_s and np.all(np.diff(plan_times) > 0.0)
    assert plan_times[-1] < fa.time_s


def test_terminal_run_is_deterministic() -> None:
    a = simulate_drop(terminal_config(3.7, -33.0), np.random.default_rng(0), record=True)
    b = simulate_drop(terminal_config(3.7, -33.0), np.random.default_rng(0), record=True)
    assert a.as_row() == b.as_row()
    assert a.trajectory is not None and b.trajectory is not None
    np.testing.assert_array_equal(a.trajectory.state, b.trajectory.state)
    assert np.all(np.isfinite(a.trajectory.state))


@pytest.mark.parametrize(("wind_mps", "tip_x_m"), [(3.7, -33.0), (7.7, -137.0)])
def test_paper_eq35_model_also_lands(wind_mps: float, tip_x_m: float) -> None:
    """The MPC on the paper's own eq. (35) A with B / 0.221 (docs/model/mpc.md#roll-yaw-model)
    instead of our
    linearisation: the two models differ by < 0.01 per entry, so the same 2 m bound holds."""
    cfg = dataclasses.replace(terminal_config(wind_mps, tip_x_m), control_model="paper_eq35")
    result = simulate_drop(cfg, np.random.default_rng(0))
    assert result.status == "landed"
    assert result.miss_m < MISS_BOUND_M
