"""Campaign runner and the ``run`` / ``cep`` commands: determinism, resume, kills, failures.

Source of the requirements: ARCHITECTURE.md ("a drop is a pure function of (scenario, root
seed, drop index): any worker count, any backend, a resume or a single-drop rerun gives the
same row, bit for bit"), STYLE.md rules 6 (failures are rows), 10 (one-line errors) and 12
(determinism is tested).

The campaigns are small and short: the Fig. 7 terminal-guidance run from the TIP at 93 m
(Slegers & Yakimenko 2011, section 6) with dispersed release, wind and Table 1 sensor errors,
about 30 ms of simulation a drop.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest
from _support.campaigns import N_DROPS, SEED, SMALL_YAML, rows_equal, same_table, table_row
from typer.testing import CliRunner

from dropsim.campaign import drops, parallel, runner
from dropsim.campaign.runner import CampaignInterrupted, Progress, run_campaign, run_drop
from dropsim.cli import app
from dropsim.io.atomic import ResultsError
from dropsim.io.campaign_folder import CampaignMismatchError
from dropsim.io.impacts_table import read_impacts
from dropsim.scenario import SampledDrop, Scenario
from dropsim.sim import DropConfig, DropResult


@pytest.fixture(scope="module")
def reference(scenario: Scenario, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The uninterrupted in-process campaign (jobs=1) that everything else must equal."""
    out = tmp_path_factory.mktemp("reference")
    run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out)
    return out / "impacts.parquet"


# -- the reference itself ------------------------------------------------------------------------


def test_reference_table_layout(reference: Path, scenario: Scenario) -> None:
    df, meta = read_impacts(reference)
    assert df["drop_id"].tolist() == list(range(N_DROPS))
    assert (df["status"] == "landed").all()  # the fixture is benign: failures are injected
    assert list(df.columns[:4]) == ["drop_id", "seed", "root_seed", "drop_index"]
    assert df["seed"].iloc[3] == f"SeedSequence({SEED}, spawn_key=(3,))"
    sampled = scenario.sample(SEED, 0)
    assert set(sampled.inputs) <= set(df.columns)  # every sampled input is recorded
    assert set(DropResult.failure("error", "").as_row()) <= set(df.columns)
    # the source file first, then its resolved form (which inlines any parafoil file)
    assert meta.scenario_text.startswith(SMALL_YAML)
    assert "# dropsim scenario, resolved" in meta.scenario_text
    assert meta.root_seed == SEED and meta.n_drops == N_DROPS


# -- determinism -------------------------------------------------------------------------------


def test_jobs_2_equals_jobs_1(scenario: Scenario, reference: Path, tmp_path: Path) -> None:
    summary = run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=2, out_dir=tmp_path)
    assert summary.n_run == N_DROPS and summary.n_failed == 0
    same_table(summary.impacts_path, reference)


def test_chunking_does_not_change_results(
    scenario: Scenario, reference: Path, tmp_path: Path
) -> None:
    out = tmp_path / "c5"
    run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out, chunk_size=5)
    same_table(out / "impacts.parquet", reference)
    manifest = json.loads((out / "parts" / "manifest.json").read_text())
    assert [p["n_rows"] for p in manifest["parts"]] == [5, 5, 2]


def test_tapered_chunks_on_workers_equal_one_part(scenario: Scenario, tmp_path: Path) -> None:
    """A campaign large enough for its default chunks to taper (more than MIN_TAPERED_CHUNK
    drops a chunk) on two workers writes the table of the same campaign flown as one part in
    this process; its parts shrink towards the end."""
    n = 2 * parallel.CHUNKS_PER_WORKER * 2 * parallel.MIN_TAPERED_CHUNK  # chunks of 16
    one = run_campaign(
        scenario, n_drops=n, root_seed=SEED, jobs=1, out_dir=tmp_path / "one", chunk_size=n
    )
    two = run_campaign(scenario, n_drops=n, root_seed=SEED, jobs=2, out_dir=tmp_path / "two")
    same_table(two.impacts_path, one.impacts_path)
    manifest = json.loads((tmp_path / "two" / "parts" / "manifest.json").read_text())
    sizes = [k for _, k in sorted((p["drop_ids"][0][0], p["n_rows"]) for p in manifest["parts"])]
    assert sizes[0] == 16 and sizes == sorted(sizes, reverse=True) and sum(sizes) == n
    assert sizes[-2] == parallel.MIN_TAPERED_CHUNK  # the last holds what is left


def test_single_drop_rerun_equals_its_row(scenario: Scenario, reference: Path) -> None:
    for drop_id in (0, 7, N_DROPS - 1):
        assert rows_equal(run_drop(scenario, SEED, drop_id), table_row(reference, drop_id))


def interrupted_in_process(
    scenario: Scenario, out: Path, progress: Callable[[Progress], None], chunk_size: int
) -> CampaignInterrupted:
    """Run the small campaign in this process (jobs=1) and return how it was interrupted."""
    with pytest.raises(CampaignInterrupted, match="--resume") as err:
        run_campaign(
            scenario,
            n_drops=N_DROPS,
            root_seed=SEED,
            jobs=1,
            out_dir=out,
            chunk_size=chunk_size,
            progress=progress,
        )
    return err.value


def test_resume_after_interrupt(scenario: Scenario, reference: Path, tmp_path: Path) -> None:
    """Ctrl-C (KeyboardInterrupt, here raised from the progress callback after two chunks)
    leaves the finished chunks on disk and a message naming --resume; the resumed run flies
    exactly the missing drops and gives the uninterrupted table."""
    calls: list[Progress] = []

    def interrupt_after_two_chunks(p: Progress) -> None:
        calls.append(p)
        if len(calls) == 3:  # the start report, then two chunks
            raise KeyboardInterrupt

    err = interrupted_in_process(scenario, tmp_path, interrupt_after_two_chunks, 3)
    assert err.n_done == 6 and err.n_drops == N_DROPS
    assert "6 of 12 drops saved" in str(err)
    assert not (tmp_path / "impacts.parquet").exists()

    seen: list[Progress] = []
    summary = run_campaign(
        scenario,
        n_drops=N_DROPS,
        root_seed=SEED,
        jobs=2,
        out_dir=tmp_path,
        resume=True,
        progress=seen.append,
    )
    assert summary.n_run == 6
    assert seen[0].n_done == 6 and seen[-1].n_done == N_DROPS
    same_table(summary.impacts_path, reference)

    # Resuming a finished campaign flies nothing and changes nothing.
    again = run_campaign(
        scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=tmp_path, resume=True
    )
    assert again.n_run == 0
    same_table(again.impacts_path, reference)


def test_resume_refuses_another_campaign(scenario: Scenario, reference: Path) -> None:
    out = reference.parent
    with pytest.raises(CampaignMismatchError, match="root_seed"):
        run_campaign(
            scenario, n_drops=N_DROPS, root_seed=SEED + 1, jobs=1, out_dir=out, resume=True
        )
    with pytest.raises(ResultsError, match="already holds a campaign"):
        run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out)


@pytest.mark.slow
def test_dask_backend_equals_loky(scenario: Scenario, reference: Path, tmp_path: Path) -> None:
    """joblib's dask backend on a local cluster, started by the runner and given by address."""
    from dask.distributed import LocalCluster

    summary = run_campaign(
        scenario, n_drops=N_DROPS, root_seed=SEED, jobs=2, out_dir=tmp_path / "a", backend="dask"
    )
    same_table(summary.impacts_path, reference)
    with LocalCluster(
        n_workers=1, threads_per_worker=2, processes=True, dashboard_address=":0"
    ) as cluster:
        summary = run_campaign(
            scenario,
            n_drops=N_DROPS,
            root_seed=SEED,
            jobs=-1,
            out_dir=tmp_path / "b",
            backend="dask",
            scheduler=cluster.scheduler_address,
        )
    same_table(summary.impacts_path, reference)


def test_unreachable_scheduler_is_one_line(scenario: Scenario, tmp_path: Path) -> None:
    import dask

    with (
        dask.config.set({"distributed.comm.timeouts.connect": "0.5s"}),
        pytest.raises(runner.CampaignError, match="cannot use scheduler") as err,
    ):
        run_campaign(
            scenario,
            n_drops=2,
            root_seed=SEED,
            jobs=1,
            out_dir=tmp_path,
            backend="dask",
            scheduler="tcp://127.0.0.1:9",
        )
    assert "\n" not in str(err)


def test_loky_run_does_not_import_dask(scenario_path: Path, tmp_path: Path) -> None:
    """dask is imported only for --backend dask (a fresh interpreter: this one has it)."""
    code = (
        "import sys; from pathlib import Path;"
        "from dropsim.io.scenario_reader import load_scenario;"
        "from dropsim.campaign.runner import run_campaign;"
        f"run_campaign(load_scenario({str(scenario_path)!r}), n_drops=2, root_seed=1, jobs=2,"
        f" out_dir=Path({str(tmp_path)!r}));"
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


# -- the kill test -----------------------------------------------------------------------------

KILL_DROPS = 80


@pytest.fixture(scope="module")
def kill_reference(scenario: Scenario, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("kill_reference")
    run_campaign(scenario, n_drops=KILL_DROPS, root_seed=SEED, jobs=2, out_dir=out)
    return out / "impacts.parquet"


def start_and_stop(
    scenario_path: Path, out: Path, sig: signal.Signals, backend: str = "loky"
) -> tuple[int, str]:
    """Start `dropsim run` in its own process group, send ``sig`` to the whole group (the
    command and its loky workers, as a terminal's Ctrl-C does) once two parts are listed in
    the manifest; return the exit code and stderr."""
    cmd = [sys.executable, "-c", "from dropsim.cli import main; main()", "run"]
    args = [str(scenario_path), "--drops", str(KILL_DROPS), "--jobs", "2", "--out", str(out)]
    proc = subprocess.Popen(
        [*cmd, *args, "--backend", backend],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    manifest = out / "parts" / "manifest.json"
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            try:
                if len(json.loads(manifest.read_text())["parts"]) >= 2:
                    break
            except (OSError, ValueError, KeyError):
                pass
            assert proc.poll() is None, "the campaign ended before it could be stopped"
            time.sleep(0.005)
        os.killpg(proc.pid, sig)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
    return proc.returncode, err


def resume_and_compare(scenario_path: Path, out: Path, kill_reference: Path) -> None:
    """Some but not all drops are listed; the resumed run flies exactly the others and
    writes the very bytes of the uninterrupted campaign."""
    manifest = json.loads((out / "parts" / "manifest.json").read_text())
    n_listed = sum(p["n_rows"] for p in manifest["parts"])
    assert 0 < n_listed < KILL_DROPS, "the stop landed outside the campaign"
    assert not (out / "impacts.parquet").exists()
    args = [str(scenario_path), "--drops", str(KILL_DROPS), "--jobs", "2", "--out", str(out)]
    res = CliRunner().invoke(app, ["run", *args, "--resume"])
    assert res.exit_code == 0, res.output
    assert f"flown now {KILL_DROPS - n_listed}" in res.stdout
    df, _ = read_impacts(out / "impacts.parquet")
    assert sorted(df["drop_id"]) == list(range(KILL_DROPS))  # each drop exactly once
    same_table(out / "impacts.parquet", kill_reference)


@pytest.mark.slow
def test_sigkill_then_resume_equals_uninterrupted(
    scenario_path: Path, kill_reference: Path, tmp_path: Path
) -> None:
    """`dropsim run` and its workers killed with SIGKILL part way through (no chance to clean
    up: orphan temporary files are likely), then resumed."""
    code, _ = start_and_stop(scenario_path, tmp_path, signal.SIGKILL)
    assert code == -signal.SIGKILL
    resume_and_compare(scenario_path, tmp_path, kill_reference)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["loky", "dask"])
def test_ctrl_c_saves_and_says_how_to_resume(
    scenario_path: Path, kill_reference: Path, tmp_path: Path, backend: str
) -> None:
    """SIGINT to the process group (a terminal's Ctrl-C reaches the workers too): exit 130
    and one line naming --resume, no traceback from the command or any worker."""
    code, err = start_and_stop(scenario_path, tmp_path, signal.SIGINT, backend)
    assert code == 130
    assert "Traceback" not in err
    assert err.strip().count("\n") == 0 and "--resume" in err and "drops saved" in err
    resume_and_compare(scenario_path, tmp_path, kill_reference)


def test_ctrl_c_lost_by_python_still_stops_the_campaign(scenario: Scenario, tmp_path: Path) -> None:
    """A KeyboardInterrupt raised where Python swallows it (distributed's garbage-collector
    callback does, printing "Exception ignored in ...") must not let the campaign run on:
    the press is remembered and the campaign stops after the part being written. Here the
    swallowing code is the progress callback, so the test is in-process and deterministic."""
    calls = 0

    def swallowing_progress(_: Progress) -> None:
        nonlocal calls
        calls += 1
        if calls == 2:  # after the first part
            try:
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(1.0)  # the handler runs here, in the main thread
            except KeyboardInterrupt:
                pass

    err = interrupted_in_process(scenario, tmp_path, swallowing_progress, 2)
    assert err.n_done == 2  # stopped right after the part that was being written
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored


class _SigintInDel:
    """Sends SIGINT from its finaliser: Python reports the KeyboardInterrupt as "Exception
    ignored in ..." (an unraisable exception) and carries on, as from a GC callback."""

    def __del__(self) -> None:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)


def test_ctrl_c_lost_in_a_finaliser_stops_quietly(
    scenario: Scenario, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """The unraisable path: the press is remembered, the campaign stops after the part being
    written, Python's "Exception ignored" report of the lost press is not printed, and the
    previous hook is back afterwards."""
    calls = 0
    hook = sys.unraisablehook

    def progress(_: Progress) -> None:
        nonlocal calls
        calls += 1
        if calls == 2:
            _SigintInDel()  # collected at once: its __del__ runs here

    err = interrupted_in_process(scenario, tmp_path, progress, 2)
    assert err.n_done == 2
    assert "Exception ignored" not in capfd.readouterr().err
    assert sys.unraisablehook is hook


# -- failures are rows -------------------------------------------------------------------------


def test_raising_and_nan_drops_become_failure_rows(
    scenario: Scenario, reference: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """In-process (jobs=1, so the patch reaches the drops): drop 3's closed loop raises, drop 5
    'lands' at a NaN point. Both become rows, the campaign completes and the other drops are
    untouched."""
    real = drops.simulate_drop
    east_3 = scenario.sample(SEED, 3).config.release_east_m
    east_5 = scenario.sample(SEED, 5).config.release_east_m

    def flaky(config: DropConfig, rng: np.random.Generator) -> DropResult:
        if config.release_east_m == east_3:
            raise RuntimeError("boom\nsecond line")
        if config.release_east_m == east_5:
            ok = real(config, rng)
            return dataclasses.replace(ok, impact_north_m=math.nan, miss_m=math.nan)
        return real(config, rng)

    monkeypatch.setattr(drops, "simulate_drop", flaky)
    summary = run_campaign(scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=tmp_path)
    df, _ = read_impacts(summary.impacts_path)
    assert df.loc[3, "status"] == "error"
    assert df.loc[3, "message"] == "RuntimeError: boom second line"
    assert df.loc[5, "status"] == "diverged"
    assert "non-finite" in df.loc[5, "message"]
    assert math.isnan(df.loc[5, "impact_east_m"])  # the whole result is a failure record
    assert df.loc[3, "wind_speed_mps"] == table_row(reference, 3)["wind_speed_mps"]
    assert summary.n_failed == 2
    assert dict(summary.stats.failures) == {"diverged": 1, "error": 1}
    for i in set(range(N_DROPS)) - {3, 5}:
        assert rows_equal(table_row(summary.impacts_path, i), table_row(reference, i))


@dataclasses.dataclass(frozen=True, kw_only=True)
class FaultyScenario(Scenario):
    """A scenario whose drop 2 cannot be sampled and whose drop 4 releases at a NaN north.

    Defined at module level so that loky workers (separate processes) import it by name.
    """

    def sample(self, root_seed: int, drop_index: int) -> SampledDrop:
        drop = super().sample(root_seed, drop_index)
        if drop_index == 2:
            raise ValueError("injected sampling fault")
        if drop_index == 4:
            config = dataclasses.replace(drop.config, release_north_m=math.nan)
            return SampledDrop(config=config, rng=drop.rng, inputs=drop.inputs)
        return drop


def test_failures_in_loky_workers(scenario: Scenario, reference: Path, tmp_path: Path) -> None:
    fields = {f.name: getattr(scenario, f.name) for f in dataclasses.fields(scenario) if f.init}
    fields["source_text"] = scenario.source_text + "# faulty\n"
    faulty = FaultyScenario(**fields)  # every field of the scenario, the gusts included
    summary = run_campaign(
        faulty, n_drops=N_DROPS, root_seed=SEED, jobs=2, out_dir=tmp_path, chunk_size=2
    )
    df, _ = read_impacts(summary.impacts_path)
    assert df.loc[2, "status"] == "error"
    assert df.loc[2, "message"] == "sampling: ValueError: injected sampling fault"
    assert math.isnan(df.loc[2, "wind_speed_mps"])  # no inputs were drawn
    assert df.loc[2, "seed"] == f"SeedSequence({SEED}, spawn_key=(2,))"
    assert df.loc[4, "status"] in ("error", "diverged")
    assert summary.n_failed == 2
    for i in set(range(N_DROPS)) - {2, 4}:
        assert rows_equal(table_row(summary.impacts_path, i), table_row(reference, i))


# -- command line ------------------------------------------------------------------------------


def invoke(*args: str) -> Any:
    res = CliRunner().invoke(app, list(args))
    assert "Traceback" not in res.output
    return res


def test_help_lists_commands_and_options() -> None:
    res = invoke("--help")
    assert res.exit_code == 0
    assert "run" in res.stdout and "cep" in res.stdout
    res = invoke("run", "--help")
    assert res.exit_code == 0
    for opt in ("--drops", "--seed", "--jobs", "--out", "--backend", "--scheduler", "--resume"):
        assert opt in res.stdout
    res = invoke("cep", "--help")
    assert res.exit_code == 0
    for opt in ("--plot", "--about", "--csv"):
        assert opt in res.stdout


def test_cli_run_then_cep(scenario_path: Path, reference: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    res = invoke("run", str(scenario_path), "--jobs", "1", "--out", str(out))
    assert res.exit_code == 0, res.output
    assert "drops: 12" in res.stdout and "CEP about target" in res.stdout and "CI" in res.stdout
    assert "drops/s" in res.stdout
    same_table(out / "impacts.parquet", reference)  # --drops/--seed default to the scenario

    plot = tmp_path / "fig" / "cep.png"
    plot.parent.mkdir()
    csv = tmp_path / "impacts.csv"
    res = invoke("cep", str(out / "impacts.parquet"), "--plot", str(plot), "--csv", str(csv))
    assert res.exit_code == 0, res.output
    assert "CEP about target" in res.stdout and "R90" in res.stdout and "R95" in res.stdout
    assert "excluded from the CEP" in res.stdout
    assert "CEP by wind/airspeed ratio" in res.stdout
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (tmp_path / "fig" / "cep_hist.png").is_file()
    assert len(pd.read_csv(csv)) == N_DROPS

    res = invoke("cep", str(out), "--about", "mpi")
    assert res.exit_code == 0
    lines = res.stdout.splitlines()
    assert lines.index(next(ln for ln in lines if "about mean point" in ln)) < lines.index(
        next(ln for ln in lines if ln.startswith("CEP about target"))
    )


def test_cli_run_default_out_dir(
    scenario_path: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    res = invoke("run", str(scenario_path), "--drops", "2", "--jobs", "1")
    assert res.exit_code == 0, res.output
    assert (tmp_path / "results" / "small_test" / "impacts.parquet").is_file()


def error_line(res: Any) -> str:
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    return str(lines[0])


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        (["--drops", "0"], "--drops"),
        (["--jobs", "0"], "--jobs"),
        (["--backend", "spark"], "--backend"),
        (["--scheduler", "tcp://x:1"], "--scheduler"),
        (["--seed", "-1"], "root_seed"),
    ],
)
def test_cli_run_bad_arguments(
    scenario_path: Path, tmp_path: Path, extra: list[str], word: str
) -> None:
    res = invoke("run", str(scenario_path), "--out", str(tmp_path / "x"), *extra)
    line = error_line(res)
    assert line.startswith("dropsim: error:") and word in line


def test_cli_run_unparsable_option_exits_2(scenario_path: Path) -> None:
    res = invoke("run", str(scenario_path), "--drops", "many")
    assert res.exit_code == 2


def test_cli_run_missing_or_bad_scenario(tmp_path: Path) -> None:
    line = error_line(invoke("run", str(tmp_path / "nope.yaml")))
    assert "file not found" in line
    bad = tmp_path / "bad.yaml"
    assert "speed_mps: 3.7, towards_deg" in SMALL_YAML
    bad.write_text(SMALL_YAML.replace("speed_mps: 3.7, towards_deg", "sped_mps: 3.7, towards_deg"))
    line = error_line(invoke("run", str(bad), "--out", str(tmp_path / "o")))
    assert "sped_mps" in line


def test_cli_run_existing_and_mismatched(scenario_path: Path, reference: Path) -> None:
    out = str(reference.parent)
    line = error_line(invoke("run", str(scenario_path), "--out", out))
    assert "--resume" in line
    line = error_line(invoke("run", str(scenario_path), "--out", out, "--resume", "--seed", "5"))
    assert "different campaign" in line


def test_cli_cep_missing_corrupt_and_bad_about(reference: Path, tmp_path: Path) -> None:
    line = error_line(invoke("cep", str(tmp_path / "none.parquet")))
    assert "no such impacts file" in line
    corrupt = tmp_path / "corrupt.parquet"
    corrupt.write_bytes(reference.read_bytes()[: len(reference.read_bytes()) // 2])
    line = error_line(invoke("cep", str(corrupt)))
    assert "not a readable Parquet file" in line
    line = error_line(invoke("cep", str(reference), "--about", "centroid"))
    assert "--about" in line
    line = error_line(invoke("cep", str(reference), "--plot", str(tmp_path / "p.unknown")))
    assert "--plot: unknown image format" in line


def test_progress_bar_only_on_a_terminal() -> None:
    import io

    from dropsim.cli._options import ProgressBar

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    p = Progress(n_done=30, n_drops=100, n_failed=2, n_run=30, elapsed_s=3.0)
    tty = Tty()
    bar = ProgressBar(tty)
    bar(p)
    bar.close()
    import re

    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", tty.getvalue())  # rich's colours and cursor
    assert "30/100 drops" in text and "2 failed" in text and "10.0 drops/s" in text
    assert "left 00:07" in text and text.endswith("\n")
    quiet = io.StringIO()
    ProgressBar(quiet)(p)
    assert quiet.getvalue() == ""


def test_worker_task_imports_no_table_plot_or_scipy_libraries(scenario: Scenario) -> None:
    """A worker unpickles the task (runner's chunk function, the scenario and the campaign
    process's trims and MPC gains) and flies it without importing pandas, pyarrow or
    matplotlib (the campaign's own process writes the tables) or scipy.optimize (given the
    set-up, it solves no trim; numba itself loads scipy.linalg's BLAS with its cache): worker
    start-up and memory, docs/validation/performance.md. In a fresh
    interpreter, as a loky worker starts; the row it flies is the parent's row for that
    drop."""
    import pickle

    setup = drops.campaign_setup(scenario, SEED, 2)
    assert setup is not None
    task = pickle.dumps((parallel.run_chunk, scenario, SEED, [2], setup))
    code = (
        "import pickle, sys\n"
        "fn, sc, seed, ids, setup = pickle.loads(sys.stdin.buffer.read())\n"
        "rows = fn(sc, seed, ids, setup)\n"
        "libs = ('pandas', 'pyarrow', 'matplotlib', 'scipy.optimize')\n"
        "heavy = sorted(m for m in libs if m in sys.modules)\n"
        "sys.stdout.buffer.write(pickle.dumps((heavy, rows)))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], input=task, capture_output=True, check=True, timeout=300
    )
    heavy, rows = pickle.loads(done.stdout)
    assert heavy == []
    assert parallel.run_chunk.__module__ == "dropsim.campaign.tasks"
    assert rows_equal(rows[0], run_drop(scenario, SEED, 2))


def test_small_campaigns_run_in_one_process_unless_told() -> None:
    """jobs=-1 (the CLI's default) flies a campaign too small for workers to pay for their
    start-up in the calling process (runner.MIN_DROPS_FOR_WORKERS, measured in
    docs/validation/performance.md#how-many-workers); an explicit worker count, a large
    campaign and the dask backend are left alone. Chunks: about CHUNKS_PER_WORKER a worker."""
    small = runner.MIN_DROPS_FOR_WORKERS - 1
    assert runner.effective_jobs(-1, small, "loky") == 1
    assert runner.effective_jobs(-1, small + 1, "loky") == -1
    assert runner.effective_jobs(2, 10, "loky") == 2
    assert runner.effective_jobs(-1, 10, "dask") == -1
    assert runner.default_chunk_size(10_000, 2) == runner.MAX_CHUNK
    assert runner.default_chunk_size(1_000, 2) == math.ceil(1_000 / (2 * runner.CHUNKS_PER_WORKER))
    assert runner.default_chunk_size(5, 2) == 1
