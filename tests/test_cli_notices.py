"""The notice while the compiled plant is built (issue 15 item 3): shown exactly when numba's
cache holds no current build of the plant's kernels."""

from __future__ import annotations

import io
from pathlib import Path

import pytest

from dropsim.cli import run as run_cli
from dropsim.io.scenario_yaml import load_scenario
from dropsim.sim import simulate_drop
from dropsim.truth import dynamics

ROOT = Path(__file__).resolve().parents[1]


def test_kernels_are_cached_once_a_drop_has_flown() -> None:
    """After one drop the kernels are compiled and (cache=True) written to numba's cache, so
    the next process loads them: no notice then."""
    sc = load_scenario(ROOT / "scenarios" / "slegers2011_fig7.yaml")
    drop = sc.nominal_drop(sensor_errors=False)
    simulate_drop(drop.config, drop.rng)
    assert dynamics.compiled_kernels_cached() is True


@pytest.mark.parametrize("cached", [True, False])
def test_compile_notice_only_when_not_cached(monkeypatch: pytest.MonkeyPatch, cached: bool) -> None:
    monkeypatch.setattr(dynamics, "compiled_kernels_cached", lambda: cached)
    out = io.StringIO()
    run_cli.compile_notice(out)
    text = out.getvalue()
    assert ("building the compiled plant" in text) is (not cached)
    assert text.count("\n") == (0 if cached else 1)
