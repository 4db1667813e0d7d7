"""Test-session setup.

The Ctrl-C tests (tests/test_campaign.py, tests/test_campaign_hardening.py) send SIGINT to
a campaign and check that it stops with its drops saved. A test run started as a background
job of a non-interactive shell (``pytest &`` in a script) inherits SIGINT *ignored*, and
Python, like dropsim's campaign runner, leaves an ignored signal ignored: those tests would
then fail for a reason that is not the code's. So the test process gets Python's usual
handler back; the processes it starts inherit the default disposition (a handler does not
survive ``exec``, an ignored signal would).
"""

import signal
from typing import Any

import pytest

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
