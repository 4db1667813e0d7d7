"""Test-session setup and the fixtures tests in several folders share.

The tests are a map of the code: tests/unit/ (a module or a model against published values,
fast), tests/integration/ (whole drops, campaigns, the CLI, files), tests/acceptance/ (the
paper's reproduction, determinism, the committed results, the README and the docs, the bounds
the code keeps). What they share that is not a fixture (the repository root, the small
campaign, the BLAS trap) is in tests/_support/.

The Ctrl-C tests (tests/integration/test_campaign.py, tests/integration/test_campaign_hardening.py)
send SIGINT to a campaign and check that it stops with its drops saved. A test run started as a
background job of a non-interactive shell (``pytest &`` in a script) inherits SIGINT *ignored*, and
Python, like dropsim's campaign runner, leaves an ignored signal ignored: those tests would
then fail for a reason that is not the code's. So the test process gets Python's usual
handler back; the processes it starts inherit the default disposition (a handler does not
survive ``exec``, an ignored signal would).
"""

import os
import signal
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import IO, Any

import pytest
from _support.campaigns import (
    KILL_DROPS,
    SMALL_YAML,
    alive,
    children,
    gated_dropsim,
    listed_drops,
    poll,
)

from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import Scenario

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture
def local_clusters_started(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """The worker counts of the local dask clusters the campaign runner starts during the
    test, one entry per cluster (the clusters themselves start as usual)."""
    from dropsim.campaign import parallel

    started: list[int] = []
    real = parallel._start_local_cluster

    def counting(stack: Any, n_workers: int) -> Any:
        started.append(n_workers)
        return real(stack, n_workers)

    monkeypatch.setattr(parallel, "_start_local_cluster", counting)
    return started


@pytest.fixture(scope="module")
def scenario_path(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The test module's scenario file: its ``SCENARIO_YAML`` (the small campaign,
    :data:`_support.campaigns.SMALL_YAML`, if it has none) written as its ``SCENARIO_FILE``
    (``small.yaml``) in a folder of its own."""
    text = getattr(request.module, "SCENARIO_YAML", SMALL_YAML)
    path = tmp_path_factory.mktemp("scenario") / getattr(
        request.module, "SCENARIO_FILE", "small.yaml"
    )
    path.write_text(text)
    return path


@pytest.fixture(scope="module")
def scenario(scenario_path: Path) -> Scenario:
    """The test module's scenario (:func:`scenario_path`), loaded."""
    return load_scenario(scenario_path)


@pytest.fixture
def campaign_process(
    scenario_path: Path, tmp_path: Path
) -> Iterator[Callable[[Path], tuple[subprocess.Popen[str], IO[str]]]]:
    """Start `dropsim run --jobs 2` on KILL_DROPS drops, held after its first saved part
    (:data:`GATED_DROPSIM`); kill whatever is left at the end."""
    started: list[subprocess.Popen[str]] = []
    watched: set[int] = set()

    def start(out: Path) -> tuple[subprocess.Popen[str], IO[str]]:
        args = [str(scenario_path), "--drops", str(KILL_DROPS), "--jobs", "2", "--out", str(out)]
        proc, err, ready = gated_dropsim("part", ["run", *args], tmp_path)
        started.append(proc)

        def two_workers_and_a_part() -> bool:
            assert proc.poll() is None, "the campaign ended before it could be stopped"
            watched.update(children(proc.pid))
            return len(watched) >= 2 and ready.exists()

        poll(two_workers_and_a_part, 180.0, "two workers and a saved part")
        assert listed_drops(out) > 0
        return proc, err

    yield start
    for proc in started:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=60)
    for pid in watched:
        if alive(pid):
            os.kill(pid, signal.SIGKILL)
