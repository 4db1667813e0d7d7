"""Run a Monte Carlo campaign: fan drops out to workers, write them as they arrive, resume.

A drop is a pure function of (scenario, root seed, drop index) (:func:`run_drop`): the
scenario draws the drop's configuration and sensor-noise stream from
``SeedSequence(root_seed, spawn_key=(drop_index, ...))``, and the closed loop flies it. So the
impacts table does not depend on the number of workers, the backend, the chunking, or on
whether the campaign ran in one go or was interrupted and resumed.

Drops are grouped into chunks (one joblib task each); chunks are submitted a few at a time
and each is written to disk as a Parquet part the moment it comes back
(``return_as="generator_unordered"``), so the parent's memory holds a handful of chunks, not
the campaign. When every drop is written the parts are assembled into
``out_dir/impacts.parquet`` (see :mod:`dropsim.io.results`).

Failures stay at the single-drop boundary: an exception while sampling or flying a drop,
and a "landed" result with a non-finite impact, become a row with status ``"error"`` or
``"diverged"`` and the message; the campaign goes on. So does a worker process that dies
(SIGKILL from the out-of-memory killer, SIGSEGV): the drops it may have been flying are
flown again one a task, then those that still kill a worker alone, one at a time, so that
the drop is known; a drop that kills its worker :data:`CRASH_ATTEMPTS` times alone becomes
an ``"error"`` row saying so (the same row however often the campaign is run).

The process running the campaign holds the output folder's lock
(:func:`dropsim.io.results.lock_folder`) from start to end. Its loky workers (and those of
its private dask cluster) watch it and exit within :data:`WATCHDOG_PERIOD_S` seconds when it
dies, so ``kill -9`` leaves no orphaned worker. SIGTERM and SIGHUP stop the campaign as
Ctrl-C does, with its finished drops saved.
"""

from __future__ import annotations

import math
import os
import re
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures.process import BrokenProcessPool
from contextlib import AbstractContextManager, ExitStack, contextmanager, nullcontext
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import dropsim
from dropsim.campaign import stats as _stats
from dropsim.campaign.drops import (
    _one_line,
    _run_chunk,
    _seed_columns,
    campaign_setup,
)
from dropsim.campaign.drops import impact_geodetic as impact_geodetic
from dropsim.campaign.drops import run_drop as run_drop
from dropsim.io import results as _results
from dropsim.io.impacts_schema import impacts_schema
from dropsim.scenario import MAX_DROPS, MAX_ROOT_SEED, Scenario
from dropsim.sim import DropResult, FlightSetup

# joblib says at import when this system cannot give worker processes their semaphores (no
# /dev/shm, say): "... joblib will operate in serial mode", a line before whatever the command
# says next, even a one-line error about the input. It is kept here and said once, as a
# campaign's warning, when a campaign would have used workers.
with warnings.catch_warnings(record=True) as _import_notes:
    warnings.simplefilter("always")
    import joblib
#: Why joblib cannot start worker processes on this system ('' when it can).
NO_WORKERS_REASON = " ".join(
    next((str(w.message) for w in _import_notes if "serial mode" in str(w.message)), "").split()
)
for _note in _import_notes:
    if "serial mode" not in str(_note.message):
        warnings.warn_explicit(_note.message, _note.category, _note.filename, _note.lineno)

#: Backends of :func:`run_campaign`.
BACKENDS = ("loky", "dask")
#: Largest number of drops in one chunk (one task, one part file).
MAX_CHUNK = 200
#: Chunks per worker below :data:`MAX_CHUNK`: enough that the last ones are short and no core
#: waits long for the other at the end, few enough that a part file is not written for every
#: few drops.
CHUNKS_PER_WORKER = 12
#: With ``jobs=-1`` (every core), a campaign of fewer drops still to fly runs in the calling
#: process: starting workers costs more than they win below about this many drops
#: (docs/validation/performance.md#how-many-workers).
MIN_DROPS_FOR_WORKERS = 150
#: Times a drop that kills its worker process is flown alone before it becomes a failure row.
CRASH_ATTEMPTS = 2
#: Worker deaths in a row that neither write a drop nor point at one before the campaign stops.
MAX_FRUITLESS_CRASHES = 3
#: How often a worker checks that the campaign's process is still alive [s].
WATCHDOG_PERIOD_S = 0.5
#: Signals that stop a campaign as Ctrl-C does (those present on this platform).
STOP_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name)
)


class CampaignError(Exception):
    """A campaign that cannot start or could not finish; the message is one line."""


class CampaignInterrupted(CampaignError):
    """The campaign was stopped (Ctrl-C, SIGTERM, workers that keep dying) with its finished
    drops saved.

    Attributes
    ----------
    n_done, n_drops : int
        Drops on disk and drops in the campaign.
    out_dir : Path
    """

    def __init__(self, message: str, *, n_done: int, n_drops: int, out_dir: Path) -> None:
        super().__init__(message)
        self.n_done = n_done
        self.n_drops = n_drops
        self.out_dir = out_dir


class CampaignOutputError(CampaignInterrupted):
    """The campaign stopped because a part, the manifest or the final table could not be
    written (full disk, file-size limit, read-only folder); the drops already saved are
    on disk and ``resume=True`` continues once the output can be written."""


@dataclass(frozen=True, kw_only=True)
class Progress:
    """State of a running campaign, given to the ``progress`` callback after each chunk.

    Attributes
    ----------
    n_done : int
        Drops on disk, including those found on resume.
    n_drops : int
        Drops in the campaign.
    n_failed : int
        Failed drops among those run by this invocation.
    n_run : int
        Drops run by this invocation so far.
    elapsed_s : float
        Wall time since this invocation started running drops [s].
    """

    n_done: int
    n_drops: int
    n_failed: int
    n_run: int
    elapsed_s: float

    @property
    def rate_per_s(self) -> float:
        """Drops per second of this invocation [1/s] (NaN before the first chunk)."""
        return self.n_run / self.elapsed_s if self.n_run and self.elapsed_s > 0 else math.nan

    @property
    def remaining_s(self) -> float:
        """Estimated time to finish at the current rate [s] (NaN when unknown)."""
        rate = self.rate_per_s
        return (self.n_drops - self.n_done) / rate if rate > 0 else math.nan


@dataclass(frozen=True, kw_only=True)
class CampaignSummary:
    """Outcome of :func:`run_campaign`.

    Attributes
    ----------
    out_dir : Path
    impacts_path : Path
        The final table, ``out_dir/impacts.parquet``.
    n_drops : int
        Drops in the campaign.
    n_run : int
        Drops flown by this invocation (the rest were on disk already).
    n_failed : int
        Drops of the whole table that did not land.
    root_seed : int
    backend : str
    wall_time_s : float
        Wall time of this invocation, from start to the final table [s].
    stats : DispersionStats
        Statistics of the whole table (bootstrap seeded from the root seed).
    """

    out_dir: Path
    impacts_path: Path
    n_drops: int
    n_run: int
    n_failed: int
    root_seed: int
    backend: str
    wall_time_s: float
    stats: _stats.DispersionStats

    @property
    def drops_per_s(self) -> float:
        """Drops flown per second of wall time by this invocation [1/s]."""
        return self.n_run / self.wall_time_s if self.wall_time_s > 0 else math.nan


# -- one drop -----------------------------------------------------------------------------------


def crash_row(scenario: Scenario, root_seed: int, drop_id: int, how: str) -> dict[str, Any]:
    """The row of a drop that killed its worker process :data:`CRASH_ATTEMPTS` times.

    Parameters
    ----------
    scenario : Scenario
    root_seed : int
    drop_id : int
    how : str
        How the worker died (e.g. ``"SIGSEGV(-11)"``).

    Returns
    -------
    dict
        The seed columns, the drop's sampled inputs (drawn here: sampling is pure) and a
        failure with status ``"error"``.
    """
    sticks = scenario.bundles
    index = drop_id if sticks is None else sticks.pass_of(drop_id)[0]  # a bundle: its pass
    row = _seed_columns(root_seed, index)
    try:
        row.update(scenario.sample(root_seed, index).inputs)
    except Exception:  # the drop's own row would say why; here the crash is the news
        pass
    if sticks is not None:
        from dropsim.campaign.bundles import bundle_crash_row

        row = bundle_crash_row(sticks, {**row, "drop_id": drop_id}, None)
    message = (
        f"worker process died flying this drop alone (exit {how}, attempts alone: "
        f"{CRASH_ATTEMPTS}); out of memory or a crash in compiled code"
    )
    row.update(DropResult.failure("error", message).as_row())
    return row


class _WorkersKeepDying(Exception):
    """Workers died :data:`MAX_FRUITLESS_CRASHES` times in a row with nothing to show."""


def _is_worker_death(exc: BaseException) -> bool:
    """A loky worker that died (TerminatedWorkerError) or dask's KilledWorker."""
    return isinstance(exc, BrokenProcessPool) or type(exc).__name__ == "KilledWorker"


def _how_it_died(exc: BaseException) -> str:
    """The exit codes loky reports (``"SIGKILL(-9)"``), or ``"unknown"``."""
    found = re.search(r"exit codes of the workers are \{([^}]*)\}", str(exc))
    return found.group(1) if found and found.group(1) else "unknown"


# -- fan-out -----------------------------------------------------------------------------------


def _watch_parent(parent_pid: int, period_s: float = WATCHDOG_PERIOD_S) -> None:
    """In a worker: exit at once when the process ``parent_pid`` is no longer our parent.

    A process whose parent dies is re-parented (to init or a subreaper), so ``os.getppid``
    changes; a daemon thread polls it. This is how the workers of a ``kill -9``'d campaign
    go away instead of living on, each holding its memory and the caller's terminal.
    """

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(period_s)
        os._exit(1)

    if os.getppid() != parent_pid:
        os._exit(1)
    threading.Thread(target=watch, name="dropsim-parent-watchdog", daemon=True).start()


def _init_loky_worker(parent_pid: int) -> None:
    """Initializer of the loky workers: ignore Ctrl-C, exit when the campaign dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _watch_parent(parent_pid)


def _chunks(ids: Sequence[int], size: int) -> Iterator[list[int]]:
    for start in range(0, len(ids), size):
        yield list(ids[start : start + size])


def _n_workers(jobs: int) -> int:
    cpus = os.cpu_count() or 1
    return cpus + 1 + jobs if jobs < 0 else jobs


def default_chunk_size(n_missing: int, n_workers: int) -> int:
    """Drops per chunk: about :data:`CHUNKS_PER_WORKER` chunks per worker, at most
    :data:`MAX_CHUNK`.

    Parameters
    ----------
    n_missing : int
        Drops still to run.
    n_workers : int
        Worker processes.
    """
    per_chunk = math.ceil(n_missing / (CHUNKS_PER_WORKER * max(1, n_workers)))
    return max(1, min(MAX_CHUNK, per_chunk))


def effective_jobs(jobs: int, n_missing: int, backend: str) -> int:
    """The worker processes a campaign uses: ``jobs``, except that ``-1`` (every core) on
    the local backend flies fewer than :data:`MIN_DROPS_FOR_WORKERS` drops in this process
    (``1``), where workers would not pay for their start-up. An explicit count is kept."""
    if backend == "loky" and jobs == -1 and n_missing < MIN_DROPS_FOR_WORKERS:
        return 1
    return jobs


@contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Ignore SIGINT for the duration (a no-op outside the main thread)."""
    try:
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:  # not the main thread: signals are not ours to change
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


class _CtrlC:
    """Ctrl-C (and SIGTERM, SIGHUP) for the duration of a campaign, remembered even where
    Python loses it.

    Python turns SIGINT into a KeyboardInterrupt in whatever code the main thread is running.
    When that code is a garbage-collector callback or a ``__del__`` (distributed installs one
    such callback), the interpreter prints "Exception ignored in ..." and carries on: the
    Ctrl-C is gone and the campaign would run to the end. This handler raises the same
    KeyboardInterrupt and also records the press, and :meth:`check`, called after each part
    is written, raises it again; the "Exception ignored" report of a lost press is dropped,
    since the press is not lost. SIGTERM (``kill``, a batch system's time limit) and SIGHUP (a
    closed terminal) are handled the same way, so they too stop the campaign with its drops
    saved. A signal that was ignored when the campaign started (SIGINT in a background job
    of a non-interactive shell, SIGHUP under ``nohup``) stays ignored, as Python itself does.
    """

    def __init__(self) -> None:
        self.pressed = False
        #: Name of the first stop signal received (``"SIGTERM"``), or ``""``.
        self.signal_name = ""
        self._previous: dict[int, Any] = {}
        self._previous_hook: Any = None

    def __enter__(self) -> _CtrlC:
        try:
            for sig in STOP_SIGNALS:
                if signal.getsignal(sig) is not signal.SIG_IGN:
                    self._previous[sig] = signal.signal(sig, self._handler)
        except ValueError:  # not the main thread: signals are not ours to change
            pass
        if self._previous:
            self._previous_hook = sys.unraisablehook
            sys.unraisablehook = self._unraisable
        return self

    def __exit__(self, *exc: object) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)
        if self._previous:
            sys.unraisablehook = self._previous_hook
        self._previous = {}

    def _unraisable(self, unraisable: Any) -> None:
        if self.pressed and isinstance(unraisable.exc_value, KeyboardInterrupt):
            return
        self._previous_hook(unraisable)

    def _handler(self, signum: int, frame: object) -> None:
        if not self.pressed:
            self.signal_name = signal.Signals(signum).name
        self.pressed = True
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt if Ctrl-C was pressed since the campaign started."""
        if self.pressed:
            raise KeyboardInterrupt


def stop_signals() -> _CtrlC:
    """Ctrl-C, SIGTERM and SIGHUP as ``KeyboardInterrupt`` for the whole of a command that
    flies several campaigns (a plan, a sweep, a budget): a stop between two campaigns then
    ends as one during a campaign does (a campaign's own handler takes over while it runs).
    The context manager's ``signal_name`` is the signal received (``""`` for Ctrl-C)."""
    return _CtrlC()


def address_space_limit_bytes() -> int | None:
    """The soft ``RLIMIT_AS`` of this process (``ulimit -v``) [bytes], or None (unlimited)."""
    try:
        import resource
    except ImportError:  # pragma: no cover - not POSIX
        return None
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    return None if soft == resource.RLIM_INFINITY else int(soft)


def out_of_memory_text() -> str:
    """``out of memory (...)``, naming the address-space limit when there is one."""
    limit = address_space_limit_bytes()
    return "out of memory " + (
        f"(the address-space limit, ulimit -v, is {limit // 1024} KiB)"
        if limit is not None
        else "(no address-space limit is set: the machine's memory is exhausted)"
    )


def _quiet_worker_plugin() -> Any:
    """A plugin for the workers of *our* local cluster: they exit when this process dies
    (:func:`_watch_parent`), and one shutdown message is hidden.

    joblib's dask backend makes every worker open a client of its own (for nested
    parallelism). When the cluster is torn down mid-campaign (Ctrl-C), that client can be
    garbage-collected after its event loop closed, and Python prints "Exception ignored in
    Client.__del__ ... RuntimeError: IOLoop is closed" from each worker. Only that exact
    unraisable exception is dropped; everything else reaches the previous hook.
    """
    from distributed import WorkerPlugin

    campaign_pid = os.getpid()

    class QuietClientShutdown(WorkerPlugin):
        def setup(self, worker: Any) -> None:
            if os.getppid() == campaign_pid:  # a worker process started by our nanny
                _watch_parent(campaign_pid)
            previous = sys.unraisablehook

            def hook(unraisable: Any) -> None:
                exc = unraisable.exc_value
                if isinstance(exc, RuntimeError) and str(exc) == "IOLoop is closed":
                    return
                previous(unraisable)

            sys.unraisablehook = hook

    return QuietClientShutdown()


def _start_local_cluster(stack: ExitStack, n_workers: int) -> Any:
    """A private local dask cluster of ``n_workers`` single-threaded processes, closed with
    ``stack``."""
    import logging

    from dask.distributed import LocalCluster

    # Worker processes inherit an ignored SIGINT (and Python then installs no
    # KeyboardInterrupt handler in them), so a terminal's Ctrl-C, sent to the whole process
    # group, stops the campaign in this process only, without tracebacks from every worker.
    # Ctrl-C is therefore ignored while the cluster starts.
    with _sigint_ignored():
        return stack.enter_context(
            LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                # None means distributed's default port 8787, which warns (an error under
                # -W error) when another cluster on the host holds it; ":0" takes any port.
                dashboard_address=":0",
                # Teardown after Ctrl-C makes workers log lost connections; a failed drop is
                # a row and a lost worker stops the run, so the private cluster's own logs
                # add nothing.
                silence_logs=logging.CRITICAL,
            )
        )


@contextmanager
def shared_dask_scheduler(backend: str, scheduler: str | None, jobs: int) -> Iterator[str | None]:
    """The scheduler that a command flying many campaigns (a plan's points, a sweep's grid)
    passes to each of them.

    With the dask backend and no ``scheduler``, one local cluster is started here for all of
    them (a cluster per campaign costs seconds each) and its address is yielded; otherwise
    ``scheduler`` itself. The cluster is closed on leaving, Ctrl-C included.

    Raises
    ------
    CampaignError
        dask is not installed, or the cluster does not start.
    """
    if backend != "dask" or scheduler:
        yield scheduler
        return
    try:
        import dask.distributed  # noqa: F401
    except ImportError as exc:  # pragma: no cover - dask is an optional dependency
        raise CampaignError(
            f"backend 'dask' needs dask[distributed] ({exc}); pip install 'dropsim[dask]'"
        ) from None
    with ExitStack() as stack:
        try:
            cluster = _start_local_cluster(stack, max(1, _n_workers(jobs)))
        except Exception as exc:
            raise CampaignError(f"cannot use a local dask cluster: {_one_line(exc)}") from None
        yield str(cluster.scheduler_address)


def _dask_context(scheduler: str | None, n_workers: int) -> AbstractContextManager[Any]:
    """Connect to ``scheduler`` (or start a local cluster) and make joblib use it."""
    import logging

    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - dask is an optional dependency
        raise CampaignError(
            f"backend 'dask' needs dask[distributed] ({exc}); pip install 'dropsim[dask]'"
        ) from None

    stack = ExitStack()
    # Tearing a cluster down while results are in flight (after Ctrl-C) makes distributed and
    # tornado log connection errors from their event loop; the campaign has already said
    # what happened, so those loggers are quiet while the client and cluster close.
    noisy = [logging.getLogger(name) for name in ("distributed", "tornado.application")]
    levels = [log.level for log in noisy]

    def set_levels(new: Sequence[int]) -> None:
        for log, level in zip(noisy, new, strict=True):
            log.setLevel(level)

    stack.callback(set_levels, levels)
    try:
        if scheduler:
            # The connect timeout is dask's own setting (distributed.comm.timeouts.connect).
            client = stack.enter_context(Client(scheduler))
        else:
            cluster = _start_local_cluster(stack, n_workers)
            client = stack.enter_context(Client(cluster))
            client.register_plugin(_quiet_worker_plugin(), name="dropsim-quiet-shutdown")
        stack.callback(set_levels, [logging.CRITICAL + 1] * len(noisy))
        stack.enter_context(joblib.parallel_config(backend="dask", client=client))
    except Exception as exc:
        stack.close()
        where = f"scheduler {scheduler}" if scheduler else "a local dask cluster"
        raise CampaignError(f"cannot use {where}: {_one_line(exc)}") from None
    return stack


def _identity_text(scenario: Scenario) -> str:
    """The text that identifies a scenario: its source file (or its repr when built in code)
    and its fully resolved form, which also covers a parafoil file the scenario refers to."""
    from dropsim.io.scenario_yaml import scenario_to_text

    return (scenario.source_text or repr(scenario)) + "\n" + scenario_to_text(scenario)


def campaign_identity(
    scenario: Scenario, *, root_seed: int, n_drops: int
) -> tuple[_results.CampaignIdentity, str]:
    """What a resumed campaign must share with the one on disk, and the resolved text.

    The scenario is compared resolved (every default explicit, the ``campaign`` defaults
    left out), not as the file's text: editing a comment or the layout changes no drop and
    resumes; changing a value that a drop depends on is refused, naming the key. More drops
    than on disk extends the campaign with the next drop ids (a drop depends on its index,
    not on the campaign's size).
    """
    from dropsim.io.scenario_yaml import drop_identity_text

    identity_text = drop_identity_text(scenario)
    identity = _results.CampaignIdentity.of(identity_text, root_seed=root_seed, n_drops=n_drops)
    return identity, identity_text


def run_campaign(
    scenario: Scenario,
    *,
    n_drops: int,
    root_seed: int,
    jobs: int,
    out_dir: Path,
    backend: str = "loky",
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[Progress], None] | None = None,
    chunk_size: int | None = None,
    on_warning: Callable[[str], None] | None = None,
) -> CampaignSummary:
    """Fly every drop of a campaign in parallel and write ``out_dir/impacts.parquet``.

    Parameters
    ----------
    scenario : Scenario
        The scenario to disperse; its ``source_text`` (or repr) and its resolved text
        identify the campaign and are stored in the table's metadata.
    n_drops : int
        Number of drops, >= 1.
    root_seed : int
        Root seed of every drop's seed sequence.
    jobs : int
        Worker processes; joblib's convention (-1: all cores, 1: in this process). With
        -1 and the loky backend, a campaign with fewer than :data:`MIN_DROPS_FOR_WORKERS`
        drops to fly runs in this process (:func:`effective_jobs`). With
        ``backend="dask"`` and a ``scheduler``, the cluster decides.
    out_dir : Path
        Output directory (parts, manifest, final table).
    backend : {"loky", "dask"}
        ``"loky"``: local processes. ``"dask"``: joblib's dask backend, on the cluster at
        ``scheduler`` or on a local ``distributed.LocalCluster`` of ``jobs`` processes.
    scheduler : str or None
        Address of a dask scheduler (``tcp://host:8786``); only with ``backend="dask"``.
    resume : bool
        Continue the campaign in ``out_dir``, running exactly the drops not yet written.
        Refused (:class:`~dropsim.io.results.CampaignMismatchError`) when ``out_dir`` holds
        another campaign (resolved scenario, root seed, fewer drops or dropsim version; see
        :func:`campaign_identity`). With more drops than on disk, a finished campaign is
        extended by the next drop ids and its table equals a run of that many drops.
    progress : callable or None
        Called with a :class:`Progress` at the start and after each chunk is written.
    chunk_size : int or None
        Drops per task and per part file; default :func:`default_chunk_size`. Does not
        change the results.
    on_warning : callable or None
        Called with a one-line message for each part on disk that does not verify against
        the manifest (it is flown again).

    Returns
    -------
    CampaignSummary

    Raises
    ------
    CampaignOutputError
        A part, the manifest or the final table could not be written; the drops saved
        before are on disk.
    CampaignInterrupted
        On Ctrl-C, SIGTERM or SIGHUP; every finished chunk is on disk and ``resume=True``
        completes the campaign.
    CampaignError
        Bad arguments, an unusable dask scheduler, or workers that keep dying before they
        fly anything.
    dropsim.io.results.FolderLockedError
        Another process is writing ``out_dir``.
    dropsim.io.results.OutputError
        ``out_dir`` cannot be created or its manifest cannot be written.
    dropsim.io.results.ResultsError
        ``out_dir`` already holds a campaign and ``resume`` is false, or holds another one.
    """
    t_start = time.perf_counter()
    if isinstance(n_drops, bool) or not isinstance(n_drops, int) or not 1 <= n_drops <= MAX_DROPS:
        raise CampaignError(f"n_drops: expected an integer 1 to {MAX_DROPS} (10^8), got {n_drops}")
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs == 0:
        raise CampaignError(f"jobs: expected a non-zero integer (-1: all cores), got {jobs!r}")
    if backend not in BACKENDS:
        raise CampaignError(f"backend: expected one of {', '.join(BACKENDS)}, got {backend!r}")
    if scheduler is not None and backend != "dask":
        raise CampaignError("scheduler: only used with backend 'dask'")
    if chunk_size is not None and (isinstance(chunk_size, bool) or chunk_size < 1):
        raise CampaignError(f"chunk_size: expected an integer >= 1, got {chunk_size!r}")
    if (
        isinstance(root_seed, bool)
        or not isinstance(root_seed, int)
        or not 0 <= root_seed <= MAX_ROOT_SEED
    ):
        raise CampaignError(f"root_seed: expected 0 <= seed <= 2**63 - 1, got {root_seed!r}")

    if scenario.bundles is not None:  # a row a bundle: n_drops passes of count bundles
        n_drops *= scenario.bundles.count
    out_dir = Path(out_dir)
    with _results.lock_folder(out_dir):
        summary = _run_locked(
            scenario,
            n_drops=n_drops,
            root_seed=root_seed,
            jobs=jobs,
            out_dir=out_dir,
            backend=backend,
            scheduler=scheduler,
            resume=resume,
            progress=progress,
            chunk_size=chunk_size,
            on_warning=on_warning,
            t_start=t_start,
        )
    return summary


def _run_locked(
    scenario: Scenario,
    *,
    n_drops: int,
    root_seed: int,
    jobs: int,
    out_dir: Path,
    backend: str,
    scheduler: str | None,
    resume: bool,
    progress: Callable[[Progress], None] | None,
    chunk_size: int | None,
    on_warning: Callable[[str], None] | None,
    t_start: float,
) -> CampaignSummary:
    """:func:`run_campaign` once the output folder's lock is held."""
    text = _identity_text(scenario)
    identity, identity_text = campaign_identity(scenario, root_seed=root_seed, n_drops=n_drops)
    store = _results.PartStore(
        out_dir,
        identity,
        resume=resume,
        scenario_identity_text=identity_text,
        input_files=scenario.input_files,
        schema=impacts_schema(scenario),
    )
    for line in store.rejected:
        if on_warning is not None:
            on_warning(line)
    final = out_dir / _results.IMPACTS
    missing = store.missing_ids()
    jobs = effective_jobs(jobs, len(missing), backend)
    if NO_WORKERS_REASON and backend == "loky" and _n_workers(jobs) > 1:
        if missing and on_warning is not None:
            on_warning(
                f"no worker processes on this system ({NO_WORKERS_REASON}): the drops are "
                "flown in this process"
            )
        jobs = 1  # (joblib would fall back to threads, with a warning of its own)
    n_workers = max(1, _n_workers(jobs))
    size = chunk_size or default_chunk_size(len(missing), n_workers)
    if scenario.bundles is not None:  # whole passes a chunk
        size = scenario.bundles.count * math.ceil(size / scenario.bundles.count)
    n_run = 0
    n_failed_run = 0
    t_run = time.perf_counter()

    def report() -> None:
        if progress is not None:
            progress(
                Progress(
                    n_done=n_drops - len(missing) + n_run,
                    n_drops=n_drops,
                    n_failed=n_failed_run,
                    n_run=n_run,
                    elapsed_s=time.perf_counter() - t_run,
                )
            )

    def save(rows: list[dict[str, Any]]) -> None:
        nonlocal n_run, n_failed_run
        store.write_part(rows)
        n_run += len(rows)
        n_failed_run += sum(1 for r in rows if r["status"] != "landed")
        report()

    ctrl_c = _CtrlC()
    try:
        with ctrl_c:
            report()
            if missing:
                context: AbstractContextManager[Any] = (
                    _dask_context(scheduler, n_workers)
                    if backend == "dask"
                    else nullcontext()  # in this process, as joblib flies n_jobs=1
                    if NO_WORKERS_REASON
                    # Workers ignore Ctrl-C: the terminal sends it to the whole process
                    # group, and the parent alone should stop the campaign (cleanly, without
                    # worker tracebacks); they exit when the parent dies.
                    else joblib.parallel_config(
                        backend="loky", initializer=_init_loky_worker, initargs=(os.getpid(),)
                    )
                )
                # The workers fly drops, which depend on no input file's record: the records
                # of 10,000 ensemble members would double what every task sends them.
                flown = replace(scenario, input_files=(), from_files=())
                with context:
                    _fly(flown, root_seed, missing, size, jobs, backend, save, ctrl_c)
                ctrl_c.check()  # a press lost while the workers shut down still stops here
            if missing or not final.exists():
                store.finalize(_metadata(text, root_seed, n_drops))
            ctrl_c.check()  # a press lost during the final write is not lost
    except KeyboardInterrupt:
        how = (
            f"stopped by {ctrl_c.signal_name}"
            if ctrl_c.signal_name not in ("", "SIGINT")
            else "interrupted"
        )
        raise _interrupted(how, store, out_dir) from None
    except _results.OutputError as exc:
        raise _interrupted(str(exc), store, out_dir, CampaignOutputError) from None
    except _WorkersKeepDying as exc:
        raise _interrupted(f"stopped: {exc}", store, out_dir) from None
    except CampaignError:
        raise
    except MemoryError:
        raise _interrupted(f"stopped: {out_of_memory_text()}", store, out_dir) from None
    except Exception as exc:
        raise _interrupted(f"stopped by {_one_line(exc)}", store, out_dir) from None
    wall_time_s = time.perf_counter() - t_start
    if n_run:
        _log_run(
            out_dir, n_run=n_run, n_drops=n_drops, backend=backend, jobs=jobs, wall=wall_time_s
        )
    df, _ = _results.read_impacts(final)
    summary_stats = _stats.campaign_stats(df, root_seed)
    return CampaignSummary(
        out_dir=out_dir,
        impacts_path=final,
        n_drops=n_drops,
        n_run=n_run,
        n_failed=summary_stats.n_failed,
        root_seed=root_seed,
        backend=backend,
        wall_time_s=wall_time_s,
        stats=summary_stats,
    )


def _metadata(text: str, root_seed: int, n_drops: int) -> _results.ImpactsMetadata:
    return _results.ImpactsMetadata(
        scenario_text=text,
        root_seed=root_seed,
        n_drops=n_drops,
        dropsim_version=dropsim.__version__,
        schema_version=_results.SCHEMA_VERSION,
        **_results.environment_versions(),
    )


def _fly(
    scenario: Scenario,
    root_seed: int,
    missing: Sequence[int],
    size: int,
    jobs: int,
    backend: str,
    save: Callable[[list[dict[str, Any]]], None],
    ctrl_c: _CtrlC,
) -> None:
    """Fly ``missing`` in chunks of ``size`` on the current joblib backend, saving each chunk.

    When a worker process dies, the drops it may have been flying (those handed out and not
    yet saved) are flown again one a task; those in flight when a worker dies again are
    flown alone, one at a time, until each lands a row or has killed its worker
    :data:`CRASH_ATTEMPTS` times (then :func:`crash_row`). The rows do not depend on how
    often this happened: a drop is a pure function of its id.
    """
    pending = list(missing)  # flown in chunks of `size`
    retry: list[int] = []  # suspects after a worker death: one drop a task
    alone: list[int] = []  # suspects after a death among the retries: one task at a time
    deaths: dict[int, int] = {}
    fruitless = 0
    n_jobs = -1 if backend == "dask" else jobs
    setup = campaign_setup(scenario, root_seed, missing[0]) if missing else None
    while pending or retry or alone:
        ctrl_c.check()
        if alone:
            ids, chunk = alone[:1], 1
        elif retry:
            ids, chunk = retry, 1
        else:
            ids, chunk = pending, size
        death, saved, in_flight = _fly_round(
            scenario, root_seed, ids, chunk, n_jobs, save, ctrl_c, setup
        )
        done = saved | set(in_flight)
        if alone:
            drop_id = alone[0]
            if death is not None:
                deaths[drop_id] = deaths.get(drop_id, 0) + 1
                if deaths[drop_id] >= CRASH_ATTEMPTS:
                    save([crash_row(scenario, root_seed, drop_id, _how_it_died(death))])
                    saved = {drop_id}
            if drop_id in saved:
                alone.pop(0)
        elif retry:
            retry = [i for i in retry if i not in done]
            alone.extend(sorted(in_flight))
        else:
            pending = [i for i in pending if i not in done]
            # with one drop a task already, the suspects are flown alone at once
            (alone if chunk == 1 else retry).extend(sorted(in_flight))
        if death is None:
            fruitless = 0
        elif saved or in_flight:
            fruitless = 0
        else:
            fruitless += 1
            if fruitless >= MAX_FRUITLESS_CRASHES:
                raise _WorkersKeepDying(
                    f"worker processes keep dying without flying a drop ({_one_line(death)})"
                )


def _fly_round(
    scenario: Scenario,
    root_seed: int,
    ids: Sequence[int],
    chunk: int,
    n_jobs: int,
    save: Callable[[list[dict[str, Any]]], None],
    ctrl_c: _CtrlC,
    setup: FlightSetup | None = None,
) -> tuple[BaseException | None, set[int], list[int]]:
    """One joblib run over ``ids``: (the worker death that ended it or None, the ids saved,
    the ids handed out to workers and not saved)."""
    handed_out: list[list[int]] = []  # appended to by joblib's dispatching thread

    def tasks() -> Iterator[Any]:
        for c in _chunks(ids, chunk):
            handed_out.append(c)
            yield joblib.delayed(_run_chunk)(scenario, root_seed, c, setup)

    saved: set[int] = set()
    death: BaseException | None = None
    parallel = joblib.Parallel(
        n_jobs=n_jobs,
        return_as="generator_unordered",
        batch_size=1,
        pre_dispatch="2*n_jobs",
        max_nbytes=None,  # chunks are small: no memory-mapping, no temp folder
    )
    outputs = parallel(tasks())
    try:
        for rows in outputs:
            save(rows)
            saved.update(int(r["drop_id"]) for r in rows)
            ctrl_c.check()
    except Exception as exc:
        if not _is_worker_death(exc):
            raise
        death = exc
    finally:
        # Stopping early cancels the chunks in flight; joblib warns about that, but here it
        # is the point (the saved chunks are what resume needs).
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            outputs.close()
    in_flight = [i for c in list(handed_out) for i in c if i not in saved]
    return death, saved, in_flight


def _log_run(
    out_dir: Path, *, n_run: int, n_drops: int, backend: str, jobs: int, wall: float
) -> None:
    """Record this invocation's wall time beside the table (for reports); best effort: the
    drops are saved whatever happens here."""
    import datetime

    entry = {
        "finished_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "dropsim_version": dropsim.__version__,
        "n_run": n_run,
        "n_drops": n_drops,
        "backend": backend,
        "jobs": jobs,
        "wall_time_s": round(wall, 3),
    }
    try:
        _results.append_run_log(out_dir, entry)
    except OSError:
        pass


def _interrupted(
    what: str,
    store: _results.PartStore,
    out_dir: Path,
    kind: type[CampaignInterrupted] = CampaignInterrupted,
) -> CampaignInterrupted:
    """The error of a stopped campaign; its count is what the manifest on disk lists."""
    n_done = len(store.completed_ids())
    n_drops = store.identity.n_drops
    final = out_dir / _results.IMPACTS
    if n_done == n_drops and _results.is_complete_table(final, store.identity):
        # finished after all: the stop came during or after the final write
        return kind(
            f"{what} after the campaign finished: {final} is complete",
            n_done=n_done,
            n_drops=n_drops,
            out_dir=out_dir,
        )
    then = "once the output can be written, " if kind is CampaignOutputError else ""
    return kind(
        f"{what}: {n_done} of {n_drops} drops saved in {out_dir}; {then}run the same command "
        "with --resume to finish",
        n_done=n_done,
        n_drops=n_drops,
        out_dir=out_dir,
    )
