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
``out_dir/impacts.parquet`` (see :mod:`dropsim.io.campaign_folder`).

Failures stay at the single-drop boundary: an exception while sampling or flying a drop,
and a "landed" result with a non-finite impact, become a row with status ``"error"`` or
``"diverged"`` and the message; the campaign goes on. So does a worker process that dies
(SIGKILL from the out-of-memory killer, SIGSEGV): the drops it may have been flying are
flown again one a task, then those that still kill a worker alone, one at a time, so that
the drop is known; a drop that kills its worker
:data:`~dropsim.campaign.parallel.CRASH_ATTEMPTS` times alone becomes
an ``"error"`` row saying so (the same row however often the campaign is run).

The process running the campaign holds the output folder's lock
(:func:`dropsim.io.atomic.lock_folder`) from start to end. Its loky workers (and those of
its private dask cluster) watch it and exit within
:data:`~dropsim.campaign.parallel.WATCHDOG_PERIOD_S` seconds when it dies, so ``kill -9``
leaves no orphaned worker. SIGTERM and SIGHUP stop the campaign as Ctrl-C does, with its
finished drops saved. That plumbing (workers, dask, the watchdog, the stop signals, the
retries after a worker's death) is :mod:`dropsim.campaign.parallel`; this module owns the
campaign's folder, its identity and its summary.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from dropsim._version import __version__
from dropsim.campaign import parallel as _parallel
from dropsim.campaign import stats as _stats
from dropsim.campaign.drops import ENGINES as ENGINES
from dropsim.campaign.drops import _one_line, check_engine
from dropsim.campaign.drops import impact_geodetic as impact_geodetic
from dropsim.campaign.drops import run_drop as run_drop
from dropsim.campaign.parallel import BACKENDS as BACKENDS
from dropsim.campaign.parallel import CHUNKS_PER_WORKER as CHUNKS_PER_WORKER
from dropsim.campaign.parallel import MAX_CHUNK as MAX_CHUNK
from dropsim.campaign.parallel import MIN_DROPS_FOR_WORKERS as MIN_DROPS_FOR_WORKERS
from dropsim.campaign.parallel import CampaignError as CampaignError
from dropsim.campaign.parallel import StopSignals, WorkersKeepDying
from dropsim.campaign.parallel import address_space_limit_bytes as address_space_limit_bytes
from dropsim.campaign.parallel import crash_row as crash_row
from dropsim.campaign.parallel import default_chunk_size as default_chunk_size
from dropsim.campaign.parallel import effective_jobs as effective_jobs
from dropsim.campaign.parallel import out_of_memory_text as out_of_memory_text
from dropsim.campaign.parallel import shared_dask_scheduler as shared_dask_scheduler
from dropsim.campaign.parallel import stop_signals as stop_signals
from dropsim.io.atomic import OutputError, lock_folder
from dropsim.io.campaign_folder import CampaignIdentity, append_run_log, is_complete_table
from dropsim.io.impacts_schema import SCHEMA_VERSION, impacts_schema
from dropsim.io.impacts_table import (
    IMPACTS,
    ImpactsMetadata,
    environment_versions,
    read_column_arrays,
)
from dropsim.io.parts import PartStore
from dropsim.scenario import MAX_DROPS, MAX_ROOT_SEED, MAX_ROOT_SEED_TEXT, Scenario
from dropsim.summaries import DispersionStats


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
    stats: DispersionStats

    @property
    def drops_per_s(self) -> float:
        """Drops flown per second of wall time by this invocation [1/s]."""
        return self.n_run / self.wall_time_s if self.wall_time_s > 0 else math.nan

    def lines(self, scenario_name: str) -> list[str]:
        """The end-of-run summary: drops, failures, CEP with its interval, wall time, rate."""
        s = self.stats
        on_disk = self.n_drops - self.n_run
        failed = ", ".join(f"{k} {n}" for k, n in s.failures) or "none"
        pct = f"{100 * s.ci_level:g} %"
        return [
            f"scenario: {scenario_name}  root seed: {self.root_seed}  backend: {self.backend}",
            f"drops: {self.n_drops} (flown now {self.n_run}, found on disk {on_disk})  "
            f"failures: {self.n_failed} ({failed})",
            f"CEP about target: {s.cep_m:.2f} m ({pct} CI {s.cep_ci_low_m:.2f}-"
            f"{s.cep_ci_high_m:.2f} m) from {s.n_landed} landed drops; failed drops excluded",
            f"wall time: {self.wall_time_s:.1f} s  ({self.drops_per_s:.1f} drops/s)",
            f"impacts: {self.impacts_path}",
        ]


def _identity_text(scenario: Scenario) -> str:
    """The text that identifies a scenario: its source file (or its repr when built in code)
    and its fully resolved form, which also covers a parafoil file the scenario refers to."""
    from dropsim.io.scenario_writer import scenario_to_text

    return (scenario.source_text or repr(scenario)) + "\n" + scenario_to_text(scenario)


def campaign_identity(
    scenario: Scenario, *, root_seed: int, n_drops: int
) -> tuple[CampaignIdentity, str]:
    """What a resumed campaign must share with the one on disk, and the resolved text.

    The scenario is compared resolved (every default explicit, the ``campaign`` defaults
    left out), not as the file's text: editing a comment or the layout changes no drop and
    resumes; changing a value that a drop depends on is refused, naming the key. More drops
    than on disk extends the campaign with the next drop ids (a drop depends on its index,
    not on the campaign's size).
    """
    from dropsim.io.scenario_identity import drop_identity_text

    identity_text = drop_identity_text(scenario)
    identity = CampaignIdentity.of(identity_text, root_seed=root_seed, n_drops=n_drops)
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
    engine: str = "auto",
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
        Refused (:class:`~dropsim.io.campaign_folder.CampaignMismatchError`) when ``out_dir`` holds
        another campaign (resolved scenario, root seed, fewer drops or dropsim version; see
        :func:`campaign_identity`). With more drops than on disk, a finished campaign is
        extended by the next drop ids and its table equals a run of that many drops.
    progress : callable or None
        Called with a :class:`Progress` at the start and after each chunk is written.
    chunk_size : int or None
        Drops per task and per part file. Default: at most :func:`default_chunk_size`,
        the last chunks shorter (:func:`~dropsim.campaign.parallel.tapered_chunks`), so that
        no worker waits long for the others at the end. Does not change the results.
    on_warning : callable or None
        Called with a one-line message for each part on disk that does not verify against
        the manifest (it is flown again).
    engine : {"auto", "python", "compiled"}
        The loop that flies each drop (:data:`ENGINES`, see
        :func:`dropsim.sim.simulate_drop`). Not part of the campaign's identity: the table
        does not depend on it, and a campaign may be resumed with another.

    Returns
    -------
    CampaignSummary

    Raises
    ------
    dropsim.errors.ParameterError
        ``engine`` is not one of :data:`ENGINES`.
    CampaignOutputError
        A part, the manifest or the final table could not be written; the drops saved
        before are on disk.
    CampaignInterrupted
        On Ctrl-C, SIGTERM or SIGHUP; every finished chunk is on disk and ``resume=True``
        completes the campaign.
    CampaignError
        Bad arguments, an unusable dask scheduler, or workers that keep dying before they
        fly anything.
    dropsim.io.atomic.FolderLockedError
        Another process is writing ``out_dir``.
    dropsim.io.atomic.OutputError
        ``out_dir`` cannot be created or its manifest cannot be written.
    dropsim.io.atomic.ResultsError
        ``out_dir`` already holds a campaign and ``resume`` is false, or holds another one.
    """
    t_start = time.perf_counter()
    check_engine(engine)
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
        raise CampaignError(
            f"root_seed: expected 0 <= seed <= {MAX_ROOT_SEED_TEXT}, got {root_seed!r}"
        )

    if scenario.bundles is not None:  # a row a bundle: n_drops passes of count bundles
        n_drops *= scenario.bundles.count
    out_dir = Path(out_dir)
    with lock_folder(out_dir):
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
            engine=engine,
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
    engine: str,
) -> CampaignSummary:
    """:func:`run_campaign` once the output folder's lock is held."""
    text = _identity_text(scenario)
    identity, identity_text = campaign_identity(scenario, root_seed=root_seed, n_drops=n_drops)
    store = PartStore(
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
    final = out_dir / IMPACTS
    missing = store.missing_ids()
    jobs = _workers_here(
        effective_jobs(jobs, len(missing), backend), backend, len(missing), on_warning
    )
    n_workers = max(1, _parallel.worker_count(jobs))
    size = chunk_size or default_chunk_size(len(missing), n_workers)
    if scenario.bundles is not None:  # whole passes a chunk
        size = scenario.bundles.count * math.ceil(size / scenario.bundles.count)
    tally = _Tally(n_drops=n_drops, n_missing=len(missing), progress=progress)

    def save(rows: list[dict[str, Any]]) -> None:
        store.write_part(rows)
        tally.add(rows)

    ctrl_c = StopSignals()
    try:
        with ctrl_c:
            tally.report()
            if missing:
                # The workers fly drops, which depend on no input file's record: the records
                # of 10,000 ensemble members would double what every task sends them.
                flown = replace(scenario, input_files=(), from_files=())
                with _parallel.backend_context(backend, scheduler, n_workers):
                    _parallel.fly_drops(
                        flown, root_seed, missing, size, jobs, backend, save, ctrl_c,
                        engine=engine, taper=chunk_size is None,
                    )  # fmt: skip
                ctrl_c.check()  # a press lost while the workers shut down still stops here
            if missing or not final.exists():
                store.finalize(_metadata(text, root_seed, n_drops))
            ctrl_c.check()  # a press lost during the final write is not lost
    except CampaignError:
        raise
    except (KeyboardInterrupt, Exception) as exc:
        raise _stopped(exc, ctrl_c, store, out_dir) from None
    wall_time_s = time.perf_counter() - t_start
    if tally.n_run:
        _log_run(
            out_dir, n_run=tally.n_run, n_drops=n_drops, backend=backend, jobs=jobs,
            wall=wall_time_s,
        )  # fmt: skip
    summary_stats = _final_stats(final, root_seed)
    return CampaignSummary(
        out_dir=out_dir,
        impacts_path=final,
        n_drops=n_drops,
        n_run=tally.n_run,
        n_failed=summary_stats.n_failed,
        root_seed=root_seed,
        backend=backend,
        wall_time_s=wall_time_s,
        stats=summary_stats,
    )


def _final_stats(final: Path, root_seed: int) -> DispersionStats:
    """The statistics of a campaign's final table, from the columns they read only (as
    numpy arrays: no pandas): the summary of 10^5 drops then takes as little memory as that
    of 10^4."""
    wanted = (_stats.X_COLUMN, _stats.Y_COLUMN, _stats.STATUS_COLUMN, _stats.WIND_RATIO_COLUMN)
    columns = read_column_arrays(final, wanted)
    return _stats.stats_from_columns(columns, _stats.bootstrap_rng(root_seed))


def _workers_here(
    jobs: int, backend: str, n_missing: int, on_warning: Callable[[str], None] | None
) -> int:
    """``jobs``, or 1 when this system cannot start loky workers (joblib would fall back to
    threads, with a warning of its own); says so once when drops are to be flown."""
    reason = _parallel.no_workers_reason() if _parallel.worker_count(jobs) > 1 else ""
    if reason and backend == "loky":
        if n_missing and on_warning is not None:
            on_warning(
                f"no worker processes on this system ({reason}): the drops are flown in this "
                "process"
            )
        return 1
    return jobs


class _Tally:
    """Drops flown by this invocation, told to the ``progress`` callback after each part."""

    def __init__(
        self, *, n_drops: int, n_missing: int, progress: Callable[[Progress], None] | None
    ) -> None:
        self.n_drops = n_drops
        self.n_missing = n_missing
        self.progress = progress
        self.n_run = 0
        self.n_failed = 0
        self.t_run = time.perf_counter()

    def add(self, rows: list[dict[str, Any]]) -> None:
        self.n_run += len(rows)
        self.n_failed += sum(1 for r in rows if r["status"] != "landed")
        self.report()

    def report(self) -> None:
        if self.progress is not None:
            self.progress(
                Progress(
                    n_done=self.n_drops - self.n_missing + self.n_run,
                    n_drops=self.n_drops,
                    n_failed=self.n_failed,
                    n_run=self.n_run,
                    elapsed_s=time.perf_counter() - self.t_run,
                )
            )


def _stopped(
    exc: BaseException, ctrl_c: StopSignals, store: PartStore, out_dir: Path
) -> CampaignInterrupted:
    """The error of a campaign that an exception (or a stop signal) ended, its saved drops
    counted."""
    if isinstance(exc, KeyboardInterrupt):
        how = (
            f"stopped by {ctrl_c.signal_name}"
            if ctrl_c.signal_name not in ("", "SIGINT")
            else "interrupted"
        )
        return _interrupted(how, store, out_dir)
    if isinstance(exc, OutputError):
        return _interrupted(str(exc), store, out_dir, CampaignOutputError)
    if isinstance(exc, WorkersKeepDying):
        return _interrupted(f"stopped: {exc}", store, out_dir)
    if isinstance(exc, MemoryError):
        return _interrupted(f"stopped: {out_of_memory_text()}", store, out_dir)
    return _interrupted(f"stopped by {_one_line(exc)}", store, out_dir)


def _metadata(text: str, root_seed: int, n_drops: int) -> ImpactsMetadata:
    return ImpactsMetadata(
        scenario_text=text,
        root_seed=root_seed,
        n_drops=n_drops,
        dropsim_version=__version__,
        schema_version=SCHEMA_VERSION,
        **environment_versions(),
    )


def _log_run(
    out_dir: Path, *, n_run: int, n_drops: int, backend: str, jobs: int, wall: float
) -> None:
    """Record this invocation's wall time beside the table (for reports); best effort: the
    drops are saved whatever happens here."""
    import datetime

    entry = {
        "finished_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "dropsim_version": __version__,
        "n_run": n_run,
        "n_drops": n_drops,
        "backend": backend,
        "jobs": jobs,
        "wall_time_s": round(wall, 3),
    }
    try:
        append_run_log(out_dir, entry)
    except OSError:
        pass


def _interrupted(
    what: str,
    store: PartStore,
    out_dir: Path,
    kind: type[CampaignInterrupted] = CampaignInterrupted,
) -> CampaignInterrupted:
    """The error of a stopped campaign; its count is what the manifest on disk lists."""
    n_done = len(store.completed_ids())
    n_drops = store.identity.n_drops
    final = out_dir / IMPACTS
    if n_done == n_drops and is_complete_table(final, store.identity):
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
