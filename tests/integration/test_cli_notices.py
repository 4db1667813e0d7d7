"""The notice while the compiled plant is built (issue 15 item 3): shown exactly when numba's
cache holds no current build of the plant's kernels."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import pytest
from _support import ROOT

from dropsim import drop_kernel
from dropsim.cli import _options as run_cli
from dropsim.io.scenario_reader import load_scenario
from dropsim.sim import simulate_drop
from dropsim.truth import dynamics


def test_kernels_are_cached_once_a_drop_has_flown() -> None:
    """After one drop the kernels are compiled and (cache=True) written to numba's cache, so
    the next process loads them: no notice then."""
    sc = load_scenario(ROOT / "scenarios" / "slegers2011_fig7.yaml")
    drop = sc.nominal_drop(sensor_errors=False)
    simulate_drop(drop.config, drop.rng)
    assert dynamics.compiled_kernels_cached() is True
    assert drop_kernel.kernel_cached() is True


@pytest.mark.parametrize("cached", [True, False])
def test_compile_notice_only_when_not_cached(monkeypatch: pytest.MonkeyPatch, cached: bool) -> None:
    monkeypatch.setattr(dynamics, "compiled_kernels_cached", lambda: cached)
    monkeypatch.setattr(drop_kernel, "kernel_cached", lambda: True)
    out = io.StringIO()
    run_cli.compile_notice(out)
    text = out.getvalue()
    assert ("building the compiled drop" in text) is (not cached)
    assert text.count("\n") == (0 if cached else 1)


#: `dropsim` on a system without named semaphores (no /dev/shm, as in some containers):
#: joblib's check at import fails as it does there, with ENOSYS.
NO_SEMAPHORES = """
import sys
import _multiprocessing

class _NoSemaphores:
    def __init__(self, *args, **kwargs):
        raise OSError(38, "Function not implemented")

_multiprocessing.SemLock = _NoSemaphores
from dropsim.cli import main
sys.argv = ["dropsim", *sys.argv[1:]]
main()
"""


def test_joblib_serial_mode_is_said_once_where_it_matters(tmp_path: Path) -> None:
    """Issue 21: joblib's "... joblib will operate in serial mode" was printed at import, a
    line before a one-line error about the input. Now a bad scenario is one line; a campaign
    that would use workers says once that it flies in this process, and flies."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("schema_version: 1\nname: x\ntarget: {north_m: 0.0, east_m: 0.0}\n")
    cmd = [sys.executable, "-c", NO_SEMAPHORES]
    res = subprocess.run([*cmd, "run", str(bad)], capture_output=True, text=True, timeout=300)
    assert res.returncode == 2
    assert res.stderr.splitlines() == [f"dropsim: error: {bad}: release: missing required key"]
    args = [str(ROOT / "scenarios" / "slegers2011_fig7.yaml"), "--drops", "2", "--jobs", "2"]
    res = subprocess.run(
        [*cmd, "run", *args, "--out", str(tmp_path / "out"), "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert res.returncode == 0, res.stderr
    (line,) = res.stderr.splitlines()
    assert "no worker processes on this system" in line and "flown in this process" in line
