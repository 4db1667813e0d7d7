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
``"diverged"`` and the message; the campaign goes on.
"""

from __future__ import annotations

import math
import os
import signal
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import joblib

import dropsim
from dropsim.campaign import stats as _stats
from dropsim.io import results as _results
from dropsim.scenario import MAX_DROPS, MAX_ROOT_SEED, Scenario, seed_text
from dropsim.sim import DropResult, simulate_drop

#: Backends of :func:`run_campaign`.
BACKENDS = ("loky", "dask")
#: Largest number of drops in one chunk (one task, one part file).
MAX_CHUNK = 200
#: Columns that lead the impacts table, in this order; sampled inputs follow the results.
HEAD_COLUMNS = ("drop_id", "seed", "root_seed", "drop_index")
RESULT_COLUMNS = tuple(DropResult.failure("error", "").as_row())


class CampaignError(Exception):
    """A campaign that cannot start or could not finish; the message is one line."""


class CampaignInterrupted(CampaignError):
    """The campaign was stopped (Ctrl-C or a lost worker) with its finished drops saved.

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


def _seed_columns(root_seed: int, drop_id: int) -> dict[str, Any]:
    return {
        "drop_id": drop_id,
        "seed": seed_text(root_seed, drop_id),
        "root_seed": root_seed,
        "drop_index": drop_id,
    }


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def run_drop(scenario: Scenario, root_seed: int, drop_id: int) -> dict[str, Any]:
    """Sample and fly one drop; return its row of the impacts table. Never raises.

    Parameters
    ----------
    scenario : Scenario
    root_seed : int
        Campaign root seed.
    drop_id : int
        Index of the drop (>= 0).

    Returns
    -------
    dict
        ``drop_id``, the seed description (``seed``, ``root_seed``, ``drop_index``), every
        sampled input, and :meth:`DropResult.as_row`. An exception (while sampling or
        flying) gives status ``"error"`` with ``"<Type>: <message>"``; a ``"landed"`` result
        with a non-finite impact or miss gives status ``"diverged"``.
    """
    row = _seed_columns(root_seed, drop_id)
    try:
        sampled = scenario.sample(root_seed, drop_id)
    except Exception as exc:
        row.update(DropResult.failure("error", f"sampling: {_one_line(exc)}").as_row())
        return row
    row.update(sampled.inputs)
    try:
        result = simulate_drop(sampled.config, sampled.rng)
        result_row = result.as_row()
    except Exception as exc:
        result_row = DropResult.failure("error", _one_line(exc)).as_row()
    if result_row["status"] == "landed":
        impact = [result_row[k] for k in ("impact_north_m", "impact_east_m", "miss_m")]
        if not all(isinstance(v, float) and math.isfinite(v) for v in impact):
            failed = DropResult.failure("diverged", "landed with a non-finite impact point")
            result_row = failed.as_row()
    row.update(result_row)
    return row


def _run_chunk(scenario: Scenario, root_seed: int, drop_ids: Sequence[int]) -> list[dict[str, Any]]:
    """Worker task: the rows of a chunk of drops, in the order given."""
    return [run_drop(scenario, root_seed, int(i)) for i in drop_ids]


# -- fan-out -----------------------------------------------------------------------------------


def _ignore_sigint() -> None:
    """Initializer of the loky workers."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _chunks(ids: Sequence[int], size: int) -> Iterator[list[int]]:
    for start in range(0, len(ids), size):
        yield list(ids[start : start + size])


def _n_workers(jobs: int) -> int:
    cpus = os.cpu_count() or 1
    return cpus + 1 + jobs if jobs < 0 else jobs


def default_chunk_size(n_missing: int, n_workers: int) -> int:
    """Drops per chunk: about four chunks per worker, at most :data:`MAX_CHUNK`.

    Parameters
    ----------
    n_missing : int
        Drops still to run.
    n_workers : int
        Worker processes.
    """
    return max(1, min(MAX_CHUNK, math.ceil(n_missing / (4 * max(1, n_workers)))))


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
    """Ctrl-C for the duration of a campaign, remembered even where Python loses it.

    Python turns SIGINT into a KeyboardInterrupt in whatever code the main thread is running.
    When that code is a garbage-collector callback or a ``__del__`` (distributed installs one
    such callback), the interpreter prints "Exception ignored in ..." and carries on: the
    Ctrl-C is gone and the campaign would run to the end. This handler raises the same
    KeyboardInterrupt and also records the press, and :meth:`check`, called after each part
    is written, raises it again; the "Exception ignored" report of a lost press is dropped,
    since the press is not lost. A SIGINT that was ignored when the campaign started (a
    background job of a non-interactive shell) stays ignored, as Python itself does.
    """

    def __init__(self) -> None:
        self.pressed = False
        self._previous: Any = None
        self._previous_hook: Any = None
        self._installed = False

    def __enter__(self) -> _CtrlC:
        try:
            current = signal.getsignal(signal.SIGINT)
            if current is not signal.SIG_IGN:
                self._previous = signal.signal(signal.SIGINT, self._handler)
                self._installed = True
        except ValueError:  # not the main thread: signals are not ours to change
            pass
        if self._installed:
            self._previous_hook = sys.unraisablehook
            sys.unraisablehook = self._unraisable
        return self

    def __exit__(self, *exc: object) -> None:
        if self._installed:
            signal.signal(signal.SIGINT, self._previous)
            sys.unraisablehook = self._previous_hook

    def _unraisable(self, unraisable: Any) -> None:
        if self.pressed and isinstance(unraisable.exc_value, KeyboardInterrupt):
            return
        self._previous_hook(unraisable)

    def _handler(self, signum: int, frame: object) -> None:
        self.pressed = True
        raise KeyboardInterrupt

    def check(self) -> None:
        """Raise KeyboardInterrupt if Ctrl-C was pressed since the campaign started."""
        if self.pressed:
            raise KeyboardInterrupt


def _quiet_worker_plugin() -> Any:
    """A plugin for the workers of *our* local cluster that hides one shutdown message.

    joblib's dask backend makes every worker open a client of its own (for nested
    parallelism). When the cluster is torn down mid-campaign (Ctrl-C), that client can be
    garbage-collected after its event loop closed, and Python prints "Exception ignored in
    Client.__del__ ... RuntimeError: IOLoop is closed" from each worker. Only that exact
    unraisable exception is dropped; everything else reaches the previous hook.
    """
    from distributed import WorkerPlugin

    class QuietClientShutdown(WorkerPlugin):
        def setup(self, worker: Any) -> None:
            previous = sys.unraisablehook

            def hook(unraisable: Any) -> None:
                exc = unraisable.exc_value
                if isinstance(exc, RuntimeError) and str(exc) == "IOLoop is closed":
                    return
                previous(unraisable)

            sys.unraisablehook = hook

    return QuietClientShutdown()


def _dask_context(scheduler: str | None, n_workers: int) -> AbstractContextManager[Any]:
    """Connect to ``scheduler`` (or start a local cluster) and make joblib use it."""
    import logging

    try:
        from dask.distributed import Client, LocalCluster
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
            # Worker processes inherit an ignored SIGINT (and Python then installs no
            # KeyboardInterrupt handler in them), so a terminal's Ctrl-C, sent to the whole
            # process group, stops the campaign in this process only, without tracebacks
            # from every worker. Ctrl-C is therefore ignored while the cluster starts.
            with _sigint_ignored():
                cluster = stack.enter_context(
                    LocalCluster(
                        n_workers=n_workers,
                        threads_per_worker=1,
                        processes=True,
                        # None means distributed's default port 8787, which warns (an
                        # error under -W error) when another cluster on the host holds it;
                        # ":0" takes any free port.
                        dashboard_address=":0",
                        # Teardown after Ctrl-C makes workers log lost connections; a
                        # failed drop is a row and a lost worker stops the run, so the
                        # private cluster's own logs add nothing.
                        silence_logs=logging.CRITICAL,
                    )
                )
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


def _input_columns(scenario: Scenario, root_seed: int) -> list[str]:
    """Input names in the scenario's own order (from drop 0; it is pure, so this is cheap)."""
    try:
        return list(scenario.sample(root_seed, 0).inputs)
    except Exception:
        return []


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
        Worker processes; joblib's convention (-1: all cores, 1: in this process).
        With ``backend="dask"`` and a ``scheduler``, the cluster decides.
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

    Returns
    -------
    CampaignSummary

    Raises
    ------
    CampaignInterrupted
        On Ctrl-C or a lost worker; every finished chunk is on disk and ``resume=True``
        completes the campaign.
    CampaignError
        Bad arguments or an unusable dask scheduler.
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

    out_dir = Path(out_dir)
    text = _identity_text(scenario)
    identity, identity_text = campaign_identity(scenario, root_seed=root_seed, n_drops=n_drops)
    store = _results.PartStore(
        out_dir, identity, resume=resume, scenario_identity_text=identity_text
    )
    final = out_dir / _results.IMPACTS
    missing = store.missing_ids()
    n_workers = max(1, _n_workers(jobs))
    size = chunk_size or default_chunk_size(len(missing), n_workers)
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

    report()
    if missing:
        context = (
            _dask_context(scheduler, n_workers)
            if backend == "dask"
            # Workers ignore Ctrl-C: the terminal sends it to the whole process group, and
            # the parent alone should stop the campaign (cleanly, without worker tracebacks).
            else joblib.parallel_config(backend="loky", initializer=_ignore_sigint)
        )
        tasks = (
            joblib.delayed(_run_chunk)(scenario, root_seed, chunk)
            for chunk in _chunks(missing, size)
        )
        try:
            with _CtrlC() as ctrl_c, context:
                parallel = joblib.Parallel(
                    n_jobs=-1 if backend == "dask" else jobs,
                    return_as="generator_unordered",
                    batch_size=1,
                    pre_dispatch="2*n_jobs",
                    max_nbytes=None,  # chunks are small: no memory-mapping, no temp folder
                )
                outputs = parallel(tasks)
                try:
                    for rows in outputs:
                        store.write_part(rows)
                        n_run += len(rows)
                        n_failed_run += sum(1 for r in rows if r["status"] != "landed")
                        report()
                        ctrl_c.check()
                finally:
                    # Stopping early cancels the chunks in flight; joblib warns about that,
                    # but here it is the point (the saved chunks are what resume needs).
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore", UserWarning)
                        outputs.close()
            ctrl_c.check()  # a press lost while the workers shut down still stops here
        except KeyboardInterrupt:
            raise _interrupted("interrupted", store, out_dir) from None
        except CampaignError:
            raise
        except Exception as exc:
            raise _interrupted(f"stopped by {_one_line(exc)}", store, out_dir) from None
    if missing or not final.exists():
        # The column layout is fixed here, so that it does not depend on the chunking.
        column_order = [
            *HEAD_COLUMNS,
            *RESULT_COLUMNS,
            *(c for c in _input_columns(scenario, root_seed) if c not in HEAD_COLUMNS),
        ]
        metadata = _results.ImpactsMetadata(
            scenario_text=text,
            root_seed=root_seed,
            n_drops=n_drops,
            dropsim_version=dropsim.__version__,
            schema_version=_results.SCHEMA_VERSION,
        )
        try:
            store.finalize(metadata, column_order)
        except KeyboardInterrupt:
            raise _interrupted("interrupted writing the final table", store, out_dir) from None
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


def _interrupted(what: str, store: _results.PartStore, out_dir: Path) -> CampaignInterrupted:
    n_done = len(store.completed_ids())
    n_drops = store.identity.n_drops
    return CampaignInterrupted(
        f"{what}: {n_done} of {n_drops} drops saved in {out_dir}; run the same command "
        "with --resume to finish",
        n_done=n_done,
        n_drops=n_drops,
        out_dir=out_dir,
    )
