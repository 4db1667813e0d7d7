"""The parallel plumbing of a campaign: worker processes (loky), dask clusters, the
workers' watchdog, Ctrl-C and the stop signals, and the fan-out of drops in chunks that
survives workers that die.

:func:`fly_drops` flies a campaign's missing drops on the current joblib backend
(:func:`backend_context`) and hands each chunk of rows, as it arrives, to the caller, which
writes it; nothing here knows about the output folder. A worker process that dies (SIGKILL
from the out-of-memory killer, SIGSEGV) does not end the campaign: the drops it may have been
flying are flown again one a task, then those that still kill a worker alone, one at a time;
a drop that kills its worker :data:`CRASH_ATTEMPTS` times alone becomes an ``"error"`` row
(:func:`crash_row`), the same row however often the campaign is run.

Loky workers (and those of a private dask cluster) ignore Ctrl-C, which the terminal sends to
the whole process group, and exit within :data:`WATCHDOG_PERIOD_S` seconds when the
campaign's process dies (:func:`watch_parent`), so ``kill -9`` leaves no orphaned worker.
:class:`StopSignals` turns Ctrl-C, SIGTERM and SIGHUP into a ``KeyboardInterrupt`` that is
not lost where Python would lose it.
"""

from __future__ import annotations

import functools
import math
import os
import re
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, ExitStack, contextmanager, nullcontext
from typing import Any

from dropsim.campaign.drops import _one_line, _seed_columns, campaign_setup
from dropsim.campaign.tasks import run_chunk
from dropsim.scenario import Scenario
from dropsim.sim import DropResult, FlightSetup

# joblib says at import when this system cannot give worker processes their semaphores (no
# /dev/shm, say): "... joblib will operate in serial mode", a line before whatever the command
# says next, even a one-line error about the input. It is kept here and said once, as a
# campaign's warning, when a campaign would have used workers. joblib is imported only for
# workers (or dask): a campaign flown in this process does without it (0.15 s of start-up).


@functools.cache
def _joblib() -> Any:
    """joblib, imported here with its import-time notes caught (:func:`no_workers_reason`)."""
    with warnings.catch_warnings(record=True) as notes:
        warnings.simplefilter("always")
        import joblib
    global _no_workers_reason
    _no_workers_reason = " ".join(
        next((str(w.message) for w in notes if "serial mode" in str(w.message)), "").split()
    )
    for note in notes:
        if "serial mode" not in str(note.message):
            warnings.warn_explicit(note.message, note.category, note.filename, note.lineno)
    return joblib


_no_workers_reason = ""


def no_workers_reason() -> str:
    """Why joblib cannot start worker processes on this system ('' when it can); imports
    joblib."""
    _joblib()
    return _no_workers_reason


#: Backends of :func:`dropsim.campaign.runner.run_campaign`.
BACKENDS = ("loky", "dask")
#: Largest number of drops in one chunk (one task, one part file).
MAX_CHUNK = 200
#: Chunks per worker below :data:`MAX_CHUNK`: few enough that a part file is not written for
#: every few drops (the chunks taper towards the end, :func:`tapered_chunks`).
CHUNKS_PER_WORKER = 12
#: Smallest chunk of the tapering end of a campaign (:func:`tapered_chunks`): a few times a
#: task's own cost (its dispatch and the parent's part write, a few ms) even for a 3 ms drop.
MIN_TAPERED_CHUNK = 8
#: Drops still to hand out per worker and chunk at the end of a campaign: a chunk holds at
#: most ``1 / (TAPER * workers)`` of them, so that the last chunks are short and no worker
#: waits long for the others.
TAPER = 2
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


# -- fan-out -----------------------------------------------------------------------------------


def watch_parent(parent_pid: int, period_s: float = WATCHDOG_PERIOD_S) -> None:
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
    watch_parent(parent_pid)


def _chunks(ids: Sequence[int], size: int) -> Iterator[list[int]]:
    for start in range(0, len(ids), size):
        yield list(ids[start : start + size])


def tapered_chunks(
    ids: Sequence[int], largest: int, n_workers: int, multiple: int = 1
) -> Iterator[list[int]]:
    """``ids`` in consecutive chunks of at most ``largest`` that shrink towards the end.

    Each chunk holds ``ceil(left / (TAPER * n_workers))`` of the ``left`` drops not yet in a
    chunk, at most ``largest`` and at least :data:`MIN_TAPERED_CHUNK` (guided
    self-scheduling): the campaign's bulk goes out in chunks of ``largest``, and the last
    chunks each cost a fraction of a chunk, so that the workers finish within about one short
    chunk of each other instead of one worker flying a whole large chunk while the other
    waits. Every size is a multiple of ``multiple`` (a chunk of bundles holds whole passes).
    The rows do not depend on the chunks.

    Parameters
    ----------
    ids : sequence of int
        The drops to fly, in order.
    largest : int
        Largest chunk, >= 1.
    n_workers : int
        Worker processes, >= 1.
    multiple : int
        Every chunk's size is a multiple of it, >= 1.
    """
    start = 0
    n = len(ids)
    while start < n:
        left = n - start
        size = min(largest, max(MIN_TAPERED_CHUNK, math.ceil(left / (TAPER * n_workers))))
        size = multiple * math.ceil(size / multiple)
        yield list(ids[start : start + size])
        start += size


def worker_count(jobs: int) -> int:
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


class StopSignals:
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

    def __enter__(self) -> StopSignals:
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


def stop_signals() -> StopSignals:
    """Ctrl-C, SIGTERM and SIGHUP as ``KeyboardInterrupt`` for the whole of a command that
    flies several campaigns (a plan, a sweep, a budget): a stop between two campaigns then
    ends as one during a campaign does (a campaign's own handler takes over while it runs).
    The context manager's ``signal_name`` is the signal received (``""`` for Ctrl-C)."""
    return StopSignals()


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
    (:func:`watch_parent`), and one shutdown message is hidden.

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
                watch_parent(campaign_pid)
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

    from dask.distributed import LocalCluster as _LocalCluster

    # distributed declares no types for its constructors: the cluster is an opaque object here
    new_cluster: Callable[..., Any] = _LocalCluster
    # Worker processes inherit an ignored SIGINT (and Python then installs no
    # KeyboardInterrupt handler in them), so a terminal's Ctrl-C, sent to the whole process
    # group, stops the campaign in this process only, without tracebacks from every worker.
    # Ctrl-C is therefore ignored while the cluster starts.
    with _sigint_ignored():
        return stack.enter_context(
            new_cluster(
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
            cluster = _start_local_cluster(stack, max(1, worker_count(jobs)))
        except Exception as exc:
            raise CampaignError(f"cannot use a local dask cluster: {_one_line(exc)}") from None
        yield str(cluster.scheduler_address)


def dask_context(scheduler: str | None, n_workers: int) -> AbstractContextManager[Any]:
    """Connect to ``scheduler`` (or start a local cluster) and make joblib use it."""
    import logging

    try:
        from dask.distributed import Client as _Client
    except ImportError as exc:  # pragma: no cover - dask is an optional dependency
        raise CampaignError(
            f"backend 'dask' needs dask[distributed] ({exc}); pip install 'dropsim[dask]'"
        ) from None

    # distributed declares no types for its constructors: the client is an opaque object here
    new_client: Callable[..., Any] = _Client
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
            client = stack.enter_context(new_client(scheduler))
        else:
            cluster = _start_local_cluster(stack, n_workers)
            client = stack.enter_context(new_client(cluster))
            client.register_plugin(_quiet_worker_plugin(), name="dropsim-quiet-shutdown")
        stack.callback(set_levels, [logging.CRITICAL + 1] * len(noisy))
        stack.enter_context(_joblib().parallel_config(backend="dask", client=client))
    except Exception as exc:
        stack.close()
        where = f"scheduler {scheduler}" if scheduler else "a local dask cluster"
        raise CampaignError(f"cannot use {where}: {_one_line(exc)}") from None
    return stack


def backend_context(
    backend: str, scheduler: str | None, n_workers: int
) -> AbstractContextManager[Any]:
    """The joblib backend a campaign's drops are flown on: dask (:func:`dask_context`), this
    process when the system has no worker processes (as joblib flies ``n_jobs=1``), or loky
    workers that ignore Ctrl-C (the terminal sends it to the whole process group, and the
    campaign's process alone should stop, cleanly, without worker tracebacks) and exit when
    the campaign's process dies."""
    if backend == "dask":
        return dask_context(scheduler, n_workers)
    if n_workers == 1 or no_workers_reason():
        return nullcontext()
    loky: AbstractContextManager[Any] = _joblib().parallel_config(
        backend="loky", initializer=_init_loky_worker, initargs=(os.getpid(),)
    )
    return loky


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


class WorkersKeepDying(Exception):
    """Workers died :data:`MAX_FRUITLESS_CRASHES` times in a row with nothing to show."""


def _is_worker_death(exc: BaseException) -> bool:
    """A loky worker that died (TerminatedWorkerError) or dask's KilledWorker."""
    from concurrent.futures.process import BrokenProcessPool

    return isinstance(exc, BrokenProcessPool) or type(exc).__name__ == "KilledWorker"


def how_it_died(exc: BaseException) -> str:
    """The exit codes loky reports (``"SIGKILL(-9)"``), or ``"unknown"``."""
    found = re.search(r"exit codes of the workers are \{([^}]*)\}", str(exc))
    return found.group(1) if found and found.group(1) else "unknown"


def fly_drops(
    scenario: Scenario,
    root_seed: int,
    missing: Sequence[int],
    size: int,
    jobs: int,
    backend: str,
    save: Callable[[list[dict[str, Any]]], None],
    ctrl_c: StopSignals,
    engine: str = "auto",
    taper: bool = False,
) -> None:
    """Fly ``missing`` in chunks of ``size`` on the current joblib backend, saving each chunk.

    With ``taper``, the chunks shrink towards the end (:func:`tapered_chunks`; ``size`` is
    the largest); ``engine`` is passed to every drop (:func:`dropsim.campaign.tasks.run_chunk`).

    When a worker process dies, the drops it may have been flying (those handed out and not
    yet saved) are flown again one a task; those in flight when a worker dies again are
    flown alone, one at a time, until each lands a row or has killed its worker
    :data:`CRASH_ATTEMPTS` times (then :func:`crash_row`). The rows do not depend on how
    often this happened: a drop is a pure function of its id.
    """
    pending: Sequence[int] = missing  # flown in chunks of `size` (runs, not a list)
    retry: list[int] = []  # suspects after a worker death: one drop a task
    alone: list[int] = []  # suspects after a death among the retries: one task at a time
    deaths: dict[int, int] = {}
    fruitless = 0
    n_jobs = -1 if backend == "dask" else jobs
    multiple = 1 if scenario.bundles is None else scenario.bundles.count
    n_workers = max(1, worker_count(jobs))

    def chunks(ids: Sequence[int], size: int) -> Iterator[list[int]]:
        if taper and size > 1:
            return tapered_chunks(ids, size, n_workers, multiple)
        return _chunks(ids, size)

    setup = campaign_setup(scenario, root_seed, missing[0]) if missing else None
    while pending or retry or alone:
        ctrl_c.check()
        ids, chunk = _next_round(pending, retry, alone, size)
        death, saved, in_flight = _fly_round(
            scenario, root_seed, chunks(ids, chunk), n_jobs, save, ctrl_c, setup, engine
        )
        done = saved | set(in_flight)
        if alone:
            saved = _settle_alone(scenario, root_seed, alone, deaths, death, saved, save)
        elif retry:
            retry = [i for i in retry if i not in done]
            alone.extend(sorted(in_flight))
        else:
            pending = [i for i in pending if i not in done]
            # with one drop a task already, the suspects are flown alone at once
            (alone if chunk == 1 else retry).extend(sorted(in_flight))
        fruitless = _count_fruitless(fruitless, death, saved, in_flight)


def _next_round(
    pending: Sequence[int], retry: list[int], alone: list[int], size: int
) -> tuple[Sequence[int], int]:
    """The ids of the next round and their chunk size: the first suspect to fly alone, else
    the retries one a task, else the pending drops in chunks of ``size``."""
    if alone:
        return alone[:1], 1
    if retry:
        return retry, 1
    return pending, size


def _settle_alone(
    scenario: Scenario,
    root_seed: int,
    alone: list[int],
    deaths: dict[int, int],
    death: BaseException | None,
    saved: set[int],
    save: Callable[[list[dict[str, Any]]], None],
) -> set[int]:
    """After the round of the suspect ``alone[0]``: count its worker death, save its
    :func:`crash_row` once it has killed :data:`CRASH_ATTEMPTS` workers, and take it off
    ``alone`` once saved. Returns the ids saved in the round."""
    drop_id = alone[0]
    if death is not None:
        deaths[drop_id] = deaths.get(drop_id, 0) + 1
        if deaths[drop_id] >= CRASH_ATTEMPTS:
            save([crash_row(scenario, root_seed, drop_id, how_it_died(death))])
            saved = {drop_id}
    if drop_id in saved:
        alone.pop(0)
    return saved


def _count_fruitless(
    fruitless: int, death: BaseException | None, saved: set[int], in_flight: list[int]
) -> int:
    """The number of worker deaths in a row that flew no drop, after this round; raises
    :class:`WorkersKeepDying` when it reaches :data:`MAX_FRUITLESS_CRASHES`."""
    if death is None:
        return 0
    if saved or in_flight:
        return 0
    fruitless += 1
    if fruitless >= MAX_FRUITLESS_CRASHES:
        raise WorkersKeepDying(
            f"worker processes keep dying without flying a drop ({_one_line(death)})"
        )
    return fruitless


def _fly_round(
    scenario: Scenario,
    root_seed: int,
    chunks: Iterator[list[int]],
    n_jobs: int,
    save: Callable[[list[dict[str, Any]]], None],
    ctrl_c: StopSignals,
    setup: FlightSetup | None = None,
    engine: str = "auto",
) -> tuple[BaseException | None, set[int], list[int]]:
    """One joblib run over ``chunks``: (the worker death that ended it or None, the ids saved,
    the ids handed out to workers and not saved)."""
    saved: set[int] = set()
    if n_jobs == 1:  # in this process, one chunk after the other, as joblib would fly them
        for c in chunks:
            rows = run_chunk(scenario, root_seed, c, setup, engine)
            save(rows)
            saved.update(int(r["drop_id"]) for r in rows)
            ctrl_c.check()
        return None, saved, []
    joblib = _joblib()
    handed_out: list[list[int]] = []  # appended to by joblib's dispatching thread

    def tasks() -> Iterator[Any]:
        for c in chunks:
            handed_out.append(c)
            yield joblib.delayed(run_chunk)(scenario, root_seed, c, setup, engine)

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
