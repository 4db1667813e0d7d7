"""The brake servo (scenario section ``actuator``, docs/reference/vehicle.md#actuator)."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from dropsim.io.fields import ScenarioError
from dropsim.io.scenario_reader import load_scenario
from dropsim.sim import simulate_drop
from dropsim.truth.actuator import Servo, ServoSettings

ROOT = Path(__file__).resolve().parents[1]


def test_step_response_has_the_configured_time_constant() -> None:
    """A unit step reaches 1 - 1/e after one time constant (exact first-order steps)."""
    servo = Servo(ServoSettings(time_constant_s=0.2))
    y = servo.deliver(1.0, 40, 0.01)
    assert y[19] == pytest.approx(1.0 - math.exp(-1.0), rel=1e-12)  # t = 0.20 s
    assert np.all(np.diff(y) > 0.0) and y[-1] < 1.0


def test_rate_limit_is_the_configured_slope() -> None:
    """With a rate limit of 0.5 / s the step rises 0.5 per second until it is reached."""
    servo = Servo(ServoSettings(time_constant_s=0.0, rate_limit_per_s=0.5))
    y = servo.deliver(1.0, 300, 0.01)
    np.testing.assert_allclose(np.diff(y[:150]), 0.005, rtol=1e-9)
    assert y[199] == pytest.approx(1.0) and y[198] < 1.0 and y[-1] == 1.0
    servo_down = Servo(ServoSettings(rate_limit_per_s=2.0), position=1.0)
    assert servo_down.deliver(-1.0, 10, 0.05)[-1] == pytest.approx(0.0)


def test_instant_servo_is_no_servo() -> None:
    """time_constant 0 and no rate limit deliver the command itself."""
    servo = Servo(ServoSettings())
    assert np.array_equal(servo.deliver(0.37, 5, 0.05), np.full(5, 0.37))


def test_bad_settings_and_yaml_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="time_constant_s"):
        ServoSettings(time_constant_s=-0.1)
    with pytest.raises(ValueError, match="rate_limit_per_s"):
        ServoSettings(rate_limit_per_s=0.0)
    text = (ROOT / "scenarios" / "slegers2011_fig7.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(text + "\nactuator: {time_constant: 0.2}\n")
    with pytest.raises(ScenarioError, match=r"actuator\.time_constant: unknown key"):
        load_scenario(bad)


def test_fig7_terminal_run_with_a_0p2_s_servo_lag_still_lands(tmp_path: Path) -> None:
    """Fig. 7 terminal run (W = 3.7 m/s, from the TIP, no sensor errors) with a 0.2 s
    first-order servo: it still lands close. Measured: 0.59 m (0.15 m without the lag);
    the bound 2 m is the size of the paper's Fig. 7 miss scale, well inside the 37.5 m turn
    radius the guidance plans with."""
    text = (ROOT / "scenarios" / "slegers2011_fig7.yaml").read_text()
    path = tmp_path / "fig7_lag.yaml"
    path.write_text(text + "\nactuator: {time_constant_s: 0.2}\n")
    scenario = load_scenario(path)
    assert scenario.nominal.actuator == ServoSettings(time_constant_s=0.2)
    drop = scenario.nominal_drop()  # what `dropsim fly` flies
    lagged = simulate_drop(drop.config, np.random.default_rng(0))
    instant = simulate_drop(
        dataclasses.replace(drop.config, actuator=None), np.random.default_rng(0)
    )
    assert lagged.status == "landed" and instant.status == "landed"
    assert lagged.miss_m < 2.0
    assert lagged.miss_m != instant.miss_m  # the servo is in the loop
