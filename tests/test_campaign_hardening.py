"""A campaign's process and output under attack: kills, dying workers, full disks, two writers,
damaged parts (issue 8, items 2-4).

Source of the requirements: the project's standards ("no result is ever lost: output written
atomically; an interrupted campaign resumes without losing or duplicating a drop; one failed
drop is a row with a reason"; "same seed, same results ... on resume"; exit codes 0 done,
2 bad input, 3 output error, 130 interrupted) and docs/reference/campaign-folder.md.

The campaign is the small gusty terminal-guidance fixture of ``test_campaign.py``. Every wait
on another process polls with a generous deadline (never a fixed sleep), so that the tests
hold on a loaded machine.
"""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import resource
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import IO, Any

import pytest
from test_campaign import SMALL_YAML, rows_equal, same_table, table_row
from typer.testing import CliRunner

from dropsim.campaign import parallel, runner
from dropsim.campaign.budget import run_budget
from dropsim.campaign.runner import (
    CampaignInterrupted,
    CampaignOutputError,
    run_campaign,
)
from dropsim.cli import app
from dropsim.io.atomic import (
    LOCK_FILE,
    FolderLockedError,
    ResultsError,
    atomic_write,
    is_temp_file,
    lock_folder,
)
from dropsim.io.impacts_table import IMPACTS, environment_versions, read_impacts
from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import SampledDrop, Scenario

N_DROPS = 12
SEED = 11
#: Seconds within which the workers of a dead campaign must be gone (the issue's figure).
ORPHAN_DEADLINE_S = 10.0
#: Drops of the campaigns killed from outside (eight parts at two workers).
KILL_DROPS = 40


@pytest.fixture(scope="module")
def scenario_path(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("scenario") / "small.yaml"
    path.write_text(SMALL_YAML)
    return path


@pytest.fixture(scope="module")
def scenario(scenario_path: Path) -> Scenario:
    return load_scenario(scenario_path)


@pytest.fixture(scope="module")
def reference(scenario: Scenario, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("reference")
    run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out, chunk_size=3)
    return out / "impacts.parquet"


def one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    assert "Traceback" not in text
    return lines[0]


def listed_drops(out: Path) -> int:
    doc = json.loads((out / "parts" / "manifest.json").read_text())
    return sum(p["n_rows"] for p in doc["parts"])


# -- processes: the parent dies, SIGTERM -------------------------------------------------------


def children(pid: int) -> set[int]:
    """Live (non-zombie) processes whose parent is ``pid`` (Linux /proc)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        state, ppid = stat.rsplit(")", 1)[1].split()[:2]
        if int(ppid) == pid and state != "Z":
            out.add(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def poll(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out after {timeout_s:g} s waiting for {what}"
        time.sleep(0.02)


#: `dropsim` in a child process that holds still at a point where a test stops it: after the
#: first saved part of a campaign (``part``: the progress callback that follows the write) or
#: after the first finished campaign of a plan or sweep (``campaign``: in the main thread,
#: before the next campaign starts). It touches the file ``argv[1]`` there and waits, so that
#: a signal sent once the file exists lands at that point whatever the machine's load.
GATED_DROPSIM = """
import sys, time
from pathlib import Path

ready, gate, args = Path(sys.argv[1]), sys.argv[2], sys.argv[3:]

def hold():
    ready.touch()
    while True:
        time.sleep(0.05)

if gate == "part":
    import dropsim.cli._options as command
    shown = command.ProgressBar.__call__
    def gated(self, p):
        shown(self, p)
        if p.n_run > 0:
            hold()
    command.ProgressBar.__call__ = gated
else:
    import dropsim.campaign.plan as plan, dropsim.campaign.sweep as sweep
    for module in (plan, sweep):
        def gated(*a, _real=module.run_campaign, **k):
            _real(*a, **k)
            hold()
        module.run_campaign = gated
from dropsim.cli import main
sys.argv = ["dropsim", *args]
main()
"""


def gated_dropsim(
    gate: str, args: Sequence[str], tmp_path: Path
) -> tuple[subprocess.Popen[str], IO[str], Path]:
    """Start :data:`GATED_DROPSIM` in its own session, stderr to a file (an orphaned worker
    would hold a pipe open); returns the process, its stderr file and the ready file."""
    err = open(tmp_path / "stderr.txt", "w+")  # closed by the test
    ready = tmp_path / "ready"
    proc = subprocess.Popen(
        [sys.executable, "-c", GATED_DROPSIM, str(ready), gate, *args],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=err,
        text=True,
    )
    return proc, err, ready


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


@pytest.mark.slow
def test_kill_9_of_the_parent_leaves_no_worker_and_frees_the_folder(
    campaign_process: Callable[[Path], tuple[subprocess.Popen[str], IO[str]]],
    scenario_path: Path,
    tmp_path: Path,
) -> None:
    """`kill -9` of `dropsim run` alone: its loky workers notice (their parent changes) and
    exit within 10 s; the folder's lock went with the process, so --resume runs at once."""
    out = tmp_path / "out"
    proc, err = campaign_process(out)
    workers = children(proc.pid)
    assert len(workers) >= 2
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    poll(lambda: not any(alive(w) for w in workers), ORPHAN_DEADLINE_S, "orphaned workers")
    err.close()
    args = [str(scenario_path), "--drops", str(KILL_DROPS), "--jobs", "1", "--out", str(out)]
    res = CliRunner().invoke(app, ["run", *args, "--resume"])
    assert res.exit_code == 0, res.output
    df, _ = read_impacts(out / "impacts.parquet")
    assert sorted(df["drop_id"]) == list(range(KILL_DROPS))


@pytest.mark.slow
def test_sigterm_to_the_parent_stops_like_ctrl_c(
    campaign_process: Callable[[Path], tuple[subprocess.Popen[str], IO[str]]],
    tmp_path: Path,
) -> None:
    """SIGTERM to `dropsim run` alone (as `kill` or a batch system sends it): exit 130, one
    line naming the signal, the count the manifest lists, --resume; no worker left."""
    out = tmp_path / "out"
    proc, err = campaign_process(out)
    workers = children(proc.pid)
    os.kill(proc.pid, signal.SIGTERM)
    assert proc.wait(timeout=120) == 130
    poll(lambda: not any(alive(w) for w in workers), ORPHAN_DEADLINE_S, "workers after SIGTERM")
    err.seek(0)
    line = one_line(err.read())
    err.close()
    assert "stopped by SIGTERM" in line and "--resume" in line
    assert f"{listed_drops(out)} of {KILL_DROPS} drops saved" in line


@pytest.mark.slow
@pytest.mark.parametrize("command", ["sweep", "plan"])
def test_sigterm_between_two_campaigns_stops_like_one_during_a_campaign(
    scenario_path: Path, tmp_path: Path, command: str
) -> None:
    """Issue 21: SIGTERM to `plan` or `sweep` after one campaign and before the next killed
    the process (exit -15, no word). It ends as a stop during a campaign does: exit 130, one
    line naming the signal and --resume; and --resume then finishes the command."""
    out = tmp_path / "out"
    if command == "sweep":
        args = [str(scenario_path), "--vary", "wind.speed_mps=2,3", "--drops", "3"]
    else:
        release = tmp_path / "release.yaml"  # a plan moves the release: start from it
        release.write_text(scenario_path.read_text().replace("start: tip", "start: release"))
        args = [str(release), "--drops-per-point", "2", "--resolution-m", "100",
                "--no-unguided"]  # fmt: skip
    args += ["--jobs", "1", "--quiet", "--out", str(out)]
    proc, err, ready = gated_dropsim("campaign", [command, *args], tmp_path)
    try:
        poll(lambda: ready.exists() or proc.poll() is not None, 300.0, "a finished campaign")
        assert proc.poll() is None, "the command ended before it could be stopped"
        os.kill(proc.pid, signal.SIGTERM)
        assert proc.wait(timeout=120) == 130
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=60)
    err.seek(0)
    said = [ln for ln in err.read().splitlines() if not ln.startswith("dropsim: warning: ")]
    err.close()  # (the plan's short release warns that its glide is short: not the point here)
    line = one_line("\n".join(said))
    assert f"{command} stopped by SIGTERM between campaigns" in line and "--resume" in line
    res = CliRunner().invoke(app, [command, *args, "--resume"])
    assert res.exit_code == 0, res.output


def test_out_of_memory_is_one_line_naming_the_limit(
    scenario_path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Issue 21: under `ulimit -v` a sweep printed a MemoryError traceback and a plan
    aborted (exit 127, a thread's storage could not be allocated). A command that flies
    campaigns refuses to start below the address space dropsim needs, naming the limit; a
    MemoryError later is one line (exit 3) and a campaign's drops so far are kept."""

    def limit_address_space() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (10**9, 10**9))

    cmd = [sys.executable, "-c", "from dropsim.cli import main; main()", "sweep"]
    proc = subprocess.run(
        [*cmd, str(scenario_path), "--vary", "wind.speed_mps=2,3", "--out", str(tmp_path / "s")],
        preexec_fn=limit_address_space,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 3, proc.stderr
    line = one_line(proc.stderr)
    assert "address-space limit (ulimit -v) is 976562 KiB" in line and "needs at least" in line

    from dropsim.campaign import sweep

    def no_memory(*args: Any, **kwargs: Any) -> Any:
        raise MemoryError

    monkeypatch.setattr(sweep, "run_campaign", no_memory)
    out = tmp_path / "sweep"
    res = CliRunner().invoke(app, ["sweep", str(scenario_path), "--vary", "wind.speed_mps=2,3",
                                   "--drops", "3", "--jobs", "1", "--out", str(out)])  # fmt: skip
    assert res.exit_code == 3 and "Traceback" not in res.output
    assert one_line(res.stderr).startswith("dropsim: error: out of memory (")
    monkeypatch.undo()
    monkeypatch.setattr(parallel, "fly_drops", no_memory)  # during a campaign: drops kept
    with pytest.raises(CampaignInterrupted, match=r"stopped: out of memory \(.*--resume"):
        run_campaign(load_scenario(scenario_path), n_drops=3, root_seed=SEED, jobs=1,
                     out_dir=tmp_path / "run")  # fmt: skip


def test_worker_watchdog_exits_when_the_parent_is_not_ours() -> None:
    """The watchdog's own check, without processes: a worker started for a parent that is
    already gone (its parent pid differs) exits at once, with os._exit."""
    code = (
        "import os; from dropsim.campaign.parallel import watch_parent;"
        "watch_parent(os.getppid() + 1); print('still here')"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 1 and "still here" not in out.stdout


# -- a worker dies mid-drop --------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, kw_only=True)
class CrashingScenario(Scenario):
    """Drop 5 crashes its worker process every time (SIGSEGV, as a fault in compiled code
    would); drop 8 kills its worker once (SIGKILL, as the out-of-memory killer would), then
    flies. In the campaign's own process (``parent_pid``) every drop samples normally, so
    that the parent can describe a crashed drop. Module level: loky workers import it."""

    parent_pid: int = 0
    crash_dir: str = ""

    def sample(self, root_seed: int, drop_index: int) -> SampledDrop:
        if os.getpid() != self.parent_pid:
            if drop_index == 5:
                resource.setrlimit(resource.RLIMIT_CORE, (0, 0))  # no core file
                os.kill(os.getpid(), signal.SIGSEGV)
            once = Path(self.crash_dir) / "drop8"
            if drop_index == 8 and not once.exists():
                once.touch()
                os.kill(os.getpid(), signal.SIGKILL)
        return super().sample(root_seed, drop_index)


@pytest.mark.slow
def test_worker_killed_mid_drop(
    scenario: Scenario, reference: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The campaign finishes: the drop that always kills its worker becomes an error row
    saying so (with its sampled inputs), the drop that killed its worker once is retried and
    gives its very row, every other row is the uninterrupted one. Each worker death costs a
    restart of the workers (seconds of imports), so the test allows one death alone, not
    the default two; the rule is the same."""
    monkeypatch.setattr(parallel, "CRASH_ATTEMPTS", 1)
    fields = {f.name: getattr(scenario, f.name) for f in dataclasses.fields(scenario) if f.init}
    crashing = CrashingScenario(**fields, parent_pid=os.getpid(), crash_dir=str(tmp_path))
    out = tmp_path / "out"
    # chunks of 2 (parts differ from the reference's 3, the table must not): each worker
    # death costs a restart of the workers, so the test keeps their number small
    summary = run_campaign(
        crashing, n_drops=N_DROPS, root_seed=SEED, jobs=2, out_dir=out, chunk_size=2
    )
    df, _ = read_impacts(summary.impacts_path)
    assert df["drop_id"].tolist() == list(range(N_DROPS))
    assert df.loc[5, "status"] == "error"
    assert df.loc[5, "message"].startswith(
        "worker process died flying this drop alone (exit SIGSEGV(-11), attempts alone: 1)"
    )
    assert df.loc[5, "wind_speed_mps"] == table_row(reference, 5)["wind_speed_mps"]
    assert (tmp_path / "drop8").exists()  # drop 8 did kill a worker
    assert summary.n_failed == 1
    for i in set(range(N_DROPS)) - {5}:
        assert rows_equal(table_row(summary.impacts_path, i), table_row(reference, i))


# -- output errors -----------------------------------------------------------------------------


def full_disk_at(
    monkeypatch: pytest.MonkeyPatch, kind: str, nth: int, exc: BaseException | None = None
) -> None:
    """Make the ``nth`` atomic write of a ``kind`` file (part, manifest, impacts) fail as a
    full disk does (or raise ``exc``)."""
    real = atomic_write
    seen = {"part": 0, "manifest": 0, "impacts": 0}

    def patched(path: Path, write: Callable[[IO[bytes]], object]) -> None:
        name = Path(path).name
        k = "part" if name.startswith("part-") else name.split(".")[0]
        seen[k] += 1
        if k == kind and seen[k] == nth:

            def failing(f: IO[bytes]) -> None:
                write(f)
                raise exc or OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

            real(path, failing)
            return
        real(path, write)

    monkeypatch.setattr("dropsim.io.parts.atomic_write", patched)


@pytest.mark.parametrize(
    ("kind", "nth"),
    [("manifest", 1), ("part", 2), ("manifest", 4), ("impacts", 1)],
    ids=["first-manifest", "second-part", "third-part-manifest", "final-table"],
)
def test_full_disk_at_each_write_step(
    scenario: Scenario,
    scenario_path: Path,
    reference: Path,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    kind: str,
    nth: int,
) -> None:
    """ENOSPC at a write step (in-process, jobs=1, 3-drop parts): one line naming the file and
    the OS error, exit 3, the saved count is what the manifest on disk lists, no temporary
    file is left; once the disk has room, --resume completes the very table."""
    full_disk_at(monkeypatch, kind, nth)
    out = tmp_path / "out"
    args = [str(scenario_path), "--jobs", "1", "--out", str(out)]
    monkeypatch.setattr(runner, "default_chunk_size", lambda n, w: 3)
    res = CliRunner().invoke(app, ["run", *args])
    assert res.exit_code == 3, res.output
    line = one_line(res.stderr)
    target = {"part": "part-", "manifest": "manifest.json", "impacts": "impacts.parquet"}[kind]
    assert line.startswith("dropsim: error: ") and "No space left on device" in line
    assert target in line and str(out) in line
    on_disk = listed_drops(out) if (out / "parts" / "manifest.json").exists() else 0
    expected = {("manifest", 1): 0, ("part", 2): 3, ("manifest", 4): 6, ("impacts", 1): 12}
    assert on_disk == expected[kind, nth]
    if on_disk:  # the count is what the manifest on disk lists
        assert f"{on_disk} of {N_DROPS} drops saved" in line and "--resume" in line
    else:  # the campaign could not start: nothing to claim
        assert "saved" not in line
    assert not (out / "impacts.parquet").exists()
    assert not [p for p in out.rglob("*") if is_temp_file(p)]
    monkeypatch.undo()
    res = CliRunner().invoke(app, ["run", *args, "--resume"])
    assert res.exit_code == 0, res.output
    same_table(out / "impacts.parquet", reference)


@pytest.mark.slow
def test_file_size_limit_is_an_output_error(scenario_path: Path, tmp_path: Path) -> None:
    """`ulimit -f` (RLIMIT_FSIZE) in a real `dropsim run`: writes beyond it fail with EFBIG
    (Python ignores SIGXFSZ); the command says so in one line and exits 3."""
    out = tmp_path / "out"
    limit = 16 * 1024  # bytes: far below one part of the fixture's 12-drop table

    def limit_file_size() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    cmd = [sys.executable, "-c", "from dropsim.cli import main; main()", "run"]
    proc = subprocess.run(
        [*cmd, str(scenario_path), "--jobs", "1", "--out", str(out)],
        preexec_fn=limit_file_size,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 3, proc.stderr
    line = one_line(proc.stderr)
    assert "File too large" in line and "cannot write" in line


def test_ctrl_c_during_the_final_write_is_not_lost(
    scenario: Scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C while the final table is written (jobs=2): the write is abandoned atomically
    and the campaign reports it was interrupted, all drops saved; --resume writes the table."""
    full_disk_at(monkeypatch, "impacts", 1, KeyboardInterrupt())
    with pytest.raises(CampaignInterrupted, match="interrupted: 12 of 12 drops saved") as err:
        run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=2, out_dir=tmp_path)
    assert not isinstance(err.value, CampaignOutputError)
    assert not (tmp_path / "impacts.parquet").exists()
    monkeypatch.undo()
    summary = run_campaign(
        scenario, n_drops=N_DROPS, root_seed=SEED, jobs=2, out_dir=tmp_path, resume=True
    )
    assert summary.n_run == 0


class _SigintInDel:
    """Sends SIGINT from its finaliser, where Python reports the KeyboardInterrupt as
    "Exception ignored" and carries on (as from a garbage-collector callback)."""

    def __del__(self) -> None:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)


def test_ctrl_c_swallowed_during_the_final_write_still_stops(
    scenario: Scenario, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The press lands where Python swallows it, during the final write: the table is
    complete, and the command still says it was interrupted (not a silent exit 0)."""
    real = atomic_write

    def patched(path: Path, write: Callable[[IO[bytes]], object]) -> None:
        if Path(path).name == IMPACTS:
            _SigintInDel()
        real(path, write)

    monkeypatch.setattr("dropsim.io.parts.atomic_write", patched)
    with pytest.raises(CampaignInterrupted, match="after the campaign finished") as err:
        run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=2, out_dir=tmp_path)
    assert str(tmp_path / "impacts.parquet") + " is complete" in str(err.value)


# -- the folder lock ---------------------------------------------------------------------------


@pytest.fixture
def lock_holder(tmp_path: Path) -> Iterator[Callable[[Path], subprocess.Popen[str]]]:
    """Another process that takes a folder's lock and keeps it until killed."""
    procs: list[subprocess.Popen[str]] = []

    def hold(folder: Path) -> subprocess.Popen[str]:
        code = (
            "import sys, time; from dropsim.io.atomic import lock_folder\n"
            f"with lock_folder({str(folder)!r}):\n"
            "    print('locked', flush=True)\n"
            "    time.sleep(600)\n"
        )
        proc = subprocess.Popen(
            [sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, start_new_session=True
        )
        procs.append(proc)
        assert proc.stdout is not None and proc.stdout.readline().strip() == "locked"
        return proc

    yield hold
    for proc in procs:
        if proc.poll() is None:
            proc.kill()
        proc.wait(timeout=60)
        if proc.stdout is not None:
            proc.stdout.close()


def test_two_campaigns_on_one_folder(
    scenario_path: Path,
    reference: Path,
    tmp_path: Path,
    lock_holder: Callable[[Path], subprocess.Popen[str]],
) -> None:
    """A second writer is refused in one line naming the holder's pid (exit 3) and touches
    nothing; readers take no lock; once the holder is killed (-9) the folder is free."""
    out = tmp_path / "out"
    holder = lock_holder(out)
    args = [str(scenario_path), "--jobs", "1", "--out", str(out)]
    res = CliRunner().invoke(app, ["run", *args])
    assert res.exit_code == 3, res.output
    line = one_line(res.stderr)
    assert f"in use by another dropsim campaign (pid {holder.pid})" in line and str(out) in line
    assert sorted(p.name for p in out.iterdir()) == [LOCK_FILE]  # nothing written

    table = out / "impacts.parquet"
    table.write_bytes(reference.read_bytes())
    res = CliRunner().invoke(app, ["cep", str(out)])  # a reader: no lock
    assert res.exit_code == 0, res.output
    table.unlink()

    holder.kill()
    holder.wait(timeout=60)
    res = CliRunner().invoke(app, ["run", *args])
    assert res.exit_code == 0, res.output
    same_table(out / "impacts.parquet", reference)


def test_budget_locks_its_folder(
    scenario: Scenario, tmp_path: Path, lock_holder: Callable[[Path], subprocess.Popen[str]]
) -> None:
    """The error budget writes a folder of campaigns: it takes that folder's lock too."""
    holder = lock_holder(tmp_path / "budget")
    with pytest.raises(FolderLockedError, match=f"pid {holder.pid}"):
        run_budget(scenario, n_drops=2, root_seed=SEED, jobs=1, out_dir=tmp_path / "budget")
    assert not (tmp_path / "budget" / "all").exists()


def test_lock_in_one_process_refuses_a_second_campaign(scenario: Scenario, tmp_path: Path) -> None:
    with (
        lock_folder(tmp_path),
        pytest.raises(FolderLockedError, match=f"pid {os.getpid()}"),
    ):
        run_campaign(scenario, n_drops=2, root_seed=SEED, jobs=1, out_dir=tmp_path)
    run_campaign(scenario, n_drops=2, root_seed=SEED, jobs=1, out_dir=tmp_path)  # released


# -- parts verified against the manifest ---------------------------------------------------------


def interrupted_with_parts(scenario: Scenario, out: Path) -> None:
    """A campaign stopped by Ctrl-C after three 3-drop parts (9 of 12 drops on disk)."""
    calls = 0

    def stop(_: Any) -> None:
        nonlocal calls
        calls += 1
        if calls == 4:
            raise KeyboardInterrupt

    with pytest.raises(CampaignInterrupted):
        run_campaign(
            scenario,
            n_drops=N_DROPS,
            root_seed=SEED,
            jobs=1,
            out_dir=out,
            chunk_size=3,
            progress=stop,
        )
    assert listed_drops(out) == 9


def edit_manifest(out: Path, edit: Callable[[list[dict[str, Any]]], None]) -> None:
    path = out / "parts" / "manifest.json"
    doc = json.loads(path.read_text())
    edit(doc["parts"])
    path.write_text(json.dumps(doc))


def _claim_more_rows(parts: list[dict[str, Any]]) -> None:
    parts[0]["drop_ids"] = [[0, 4]]  # the part holds 0-2: an edited manifest claims 0-3
    parts[0]["n_rows"] = 4


def _escape(parts: list[dict[str, Any]]) -> None:
    parts[1]["file"] = "../../outside.parquet"


def _checksum(parts: list[dict[str, Any]]) -> None:
    parts[2]["sha256"] = "0" * 64


def _truncate(out: Path) -> None:
    part = sorted((out / "parts").glob("part-*.parquet"))[1]
    part.write_bytes(part.read_bytes()[:-40])


@pytest.mark.parametrize(
    ("damage", "reason", "reflown"),
    [
        (lambda out: edit_manifest(out, _claim_more_rows), "rows differ", 6),
        (lambda out: edit_manifest(out, _escape), "not a part file name", 6),
        (lambda out: edit_manifest(out, _checksum), "checksum differs", 6),
        (_truncate, "checksum differs", 6),
    ],
    ids=["tampered-rows", "path-escape", "tampered-checksum", "truncated-part"],
)
def test_damaged_parts_are_flown_again(
    scenario: Scenario,
    scenario_path: Path,
    reference: Path,
    tmp_path: Path,
    damage: Callable[[Path], None],
    reason: str,
    reflown: int,
) -> None:
    """A part that does not verify against the manifest (row count and ids, a file name
    inside parts/, the SHA-256) is named in a one-line warning and flown again; the resumed
    table is the uninterrupted one, each drop once."""
    out = tmp_path / "out"
    interrupted_with_parts(scenario, out)
    # the very part the escaping entry replaces, outside parts/: only the name check stops it
    part = out / "parts" / "part-00000003-00000005.parquet"
    (tmp_path / "outside.parquet").write_bytes(part.read_bytes())
    damage(out)
    args = [str(scenario_path), "--jobs", "1", "--out", str(out), "--resume"]
    res = CliRunner().invoke(app, ["run", *args])
    assert res.exit_code == 0, res.output
    warning = one_line(res.stderr)
    assert warning.startswith("dropsim: warning: ") and reason in warning
    assert "its 3 drops are flown again" in warning or "its 4 drops are flown again" in warning
    assert f"flown now {reflown}" in res.stdout
    same_table(out / "impacts.parquet", reference)


def test_resume_with_parts_gone_and_a_complete_table_is_done(
    scenario: Scenario, reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "out"
    run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out, chunk_size=3)
    for p in (out / "parts").iterdir():
        p.unlink()
    (out / "parts").rmdir()
    again = run_campaign(
        scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out, resume=True
    )
    assert again.n_run == 0
    assert not (out / "parts").exists()
    same_table(out / "impacts.parquet", reference)


def test_table_missing_a_drop_without_parts_is_refused(
    scenario: Scenario, reference: Path, tmp_path: Path
) -> None:
    """A final table that lacks a drop (and no parts to rebuild it from) is not 'done'."""
    df, meta = read_impacts(reference)
    out = tmp_path / "out"
    out.mkdir()
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df.iloc[:-1], preserve_index=False)
    pq.write_table(table.replace_schema_metadata(meta.to_parquet_metadata()), out / IMPACTS)
    with pytest.raises(ResultsError, match="holds 11 rows") as err:
        run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out, resume=True)
    assert "\n" not in str(err.value)


# -- versions in the metadata ------------------------------------------------------------------


def test_table_records_the_numerical_environment(reference: Path) -> None:
    import platform
    from importlib.metadata import version

    _, meta = read_impacts(reference)
    assert meta.python_version == platform.python_version()
    assert meta.numpy_version == version("numpy")
    assert meta.scipy_version == version("scipy")
    assert meta.numba_version == version("numba")


# -- the scenario name as the default output folder ----------------------------------------------


@pytest.mark.parametrize("name", ["../x", "/abs/x", ".hidden", "a/b", "x" * 101, "-rf", "a b"])
def test_scenario_name_must_be_a_safe_file_name(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, name: str
) -> None:
    """`name` becomes results/<name>/: anything but a plain file name is refused in one line
    (exit 2) before a folder is made."""
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "s.yaml"
    path.write_text(SMALL_YAML.replace("name: small_test", f"name: {json.dumps(name)}"))
    res = CliRunner().invoke(app, ["run", str(path), "--drops", "1", "--jobs", "1"])
    assert res.exit_code == 2, res.output
    line = one_line(res.stderr)
    assert "name: expected a safe file name" in line and str(path) in line
    assert not (tmp_path / "results").exists()


def test_fly_records_versions_and_a_failed_write_is_exit_3(
    scenario_path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """`dropsim fly`'s trajectory table carries the versions too; a full disk while writing
    it is one line naming the file, exit 3."""
    import pyarrow.parquet as pq

    from dropsim.io import trajectory

    out = tmp_path / "fly"
    res = CliRunner().invoke(app, ["fly", str(scenario_path), "--out", str(out)])
    assert res.exit_code == 0, res.output
    meta = pq.read_schema(out / "trajectory.parquet").metadata
    versions = environment_versions()
    assert {k: meta[k.encode()].decode() for k in versions} == versions

    def full(path: Path, write: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(trajectory, "atomic_write", full)
    res = CliRunner().invoke(app, ["fly", str(scenario_path), "--out", str(out), "--force"])
    assert res.exit_code == 3
    line = one_line(res.stderr)
    assert "trajectory.parquet: cannot write (No space left on device)" in line
