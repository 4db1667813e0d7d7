"""The typed trajectory of one drop (dropsim.trajectory) and its Parquet table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from dropsim.io.scenario_reader import load_scenario
from dropsim.io.trajectory import trajectory_frame, write_trajectory
from dropsim.sim import DropResult, simulate_drop
from dropsim.trajectory import SIGNALS, STATE_LABELS, Trajectory
from dropsim.truth import dynamics

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"


@pytest.fixture(scope="module")
def fig7() -> DropResult:
    """The paper's Fig. 7 run (terminal phase from the TIP, no sensor noise)."""
    sc = load_scenario(SCENARIOS / "slegers2011_fig7.yaml")
    drop = sc.nominal_drop(sensor_errors=False)
    return simulate_drop(drop.config, drop.rng, record=True)


def test_state_labels_follow_the_plant_state_order() -> None:
    indices = {
        "north_m": dynamics.IX_N, "east_m": dynamics.IX_E, "down_m": dynamics.IX_D,
        "phi_rad": dynamics.IX_PHI, "theta_rad": dynamics.IX_THETA, "psi_rad": dynamics.IX_PSI,
        "u_mps": dynamics.IX_U, "v_mps": dynamics.IX_V, "w_mps": dynamics.IX_W,
        "p_radps": dynamics.IX_P, "q_radps": dynamics.IX_Q, "r_radps": dynamics.IX_R,
    }  # fmt: skip
    assert len(STATE_LABELS) == dynamics.N_STATES
    assert {label: STATE_LABELS.index(label) for label in STATE_LABELS} == indices


def test_recorded_signals_are_the_declared_ones(fig7: DropResult) -> None:
    """Every signal the closed loop records has a documented meaning, and every documented
    signal is recorded (sim._record and SIGNALS agree)."""
    tr = fig7.trajectory
    assert tr is not None
    assert list(tr.signals) == list(SIGNALS)
    for name, meaning in SIGNALS.items():
        assert name == "brake" or "[" + name.rsplit("_", 1)[1].replace("mps", "m/s") in meaning


def test_trajectory_is_consistent_with_the_result(fig7: DropResult) -> None:
    """One sample per control period (0.5 s), phases as names in flight order, the last
    sample within one period of the impact, and read-only arrays."""
    tr = fig7.trajectory
    assert tr is not None and len(tr) > 10
    np.testing.assert_allclose(np.diff(tr.time_s), 0.5)
    assert tr.state.shape == (len(tr), 12)
    assert np.all(np.isfinite(tr.state))
    # Fig. 7 starts at the TIP: the final turn, then the final approach
    names = [str(p) for p in tr.phase]
    first_fa = names.index("final_approach")
    assert set(names[:first_fa]) == {"final_turn"} and set(names[first_fa:]) == {"final_approach"}
    assert 0.0 < fig7.impact_time_s - tr.time_s[-1] <= 0.5
    assert len(tr.plans) == 3  # section 6: the initial solution and two updates
    assert all(p.north_m.shape == p.east_m.shape and p.north_m.size > 2 for p in tr.plans)
    with pytest.raises(ValueError, match="read-only"):
        tr.state[0, 0] = 1.0
    with pytest.raises(KeyError, match="expected one of"):
        tr.true("altitude_m")
    with pytest.raises(KeyError, match="expected one of"):
        tr.signal("brakes")


def test_trajectory_table_has_one_column_per_label_and_signal(
    fig7: DropResult, tmp_path: Path
) -> None:
    tr = fig7.trajectory
    assert tr is not None
    df = trajectory_frame(fig7)
    expected = ["time_s", *(f"true_{s}" for s in STATE_LABELS), *SIGNALS, "phase"]
    assert list(df.columns) == expected
    assert df["phase"].tolist() == [str(p) for p in tr.phase]
    np.testing.assert_array_equal(df["true_psi_rad"].to_numpy(), tr.true("psi_rad"))
    path = write_trajectory(tmp_path / "t.parquet", fig7, description={"drop": 0})
    back = pd.read_parquet(path)
    pd.testing.assert_frame_equal(back, df, check_dtype=False)


def test_trajectory_rejects_inconsistent_shapes() -> None:
    with pytest.raises(ValueError, match="state: expected shape"):
        Trajectory(time_s=[0.0, 0.5], state=np.zeros((2, 11)), phase=["homing"] * 2)
    with pytest.raises(ValueError, match="phase: expected 2 names"):
        Trajectory(time_s=[0.0, 0.5], state=np.zeros((2, 12)), phase=["homing"])
    with pytest.raises(ValueError, match=r"signals\['brake'\]"):
        Trajectory(
            time_s=[0.0], state=np.zeros((1, 12)), phase=["homing"], signals={"brake": [0, 1]}
        )
