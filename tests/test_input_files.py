"""Input files in a campaign's identity (issue 21, item 3).

Requirement (the issue): "a campaign must resume and export whatever it accepted". Before,
the stored scenario inlined a sounding's rows and every ensemble member, so a scenario that
validated and flew (a 45,000-row sounding under the 1 MB sounding limit, a 10,000-member
ensemble) stored a text over the 256 KiB that dropsim reads back: extending it was refused and
``export`` failed. Now the resolved scenario names its files and records one digest of them
(``input_files``), and the campaign folder keeps a copy of each in ``inputs.zip``, checked on
resume (docs/reference/campaign-folder.md#input-files).

The big cases are small campaigns (12 drops from a 93 m release) so that they stay quick; the
interruption is the in-process Ctrl-C of tests/test_campaign_hardening.py.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import signal
import subprocess
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import IO

import pytest
from test_campaign import same_table
from test_campaign_hardening import (
    KILL_DROPS,
    N_DROPS,
    SEED,
    campaign_process,  # noqa: F401  (the fixture, run on the big sounding below)
    interrupted_with_parts,
    one_line,
)
from typer.testing import CliRunner

from dropsim.campaign.runner import run_campaign
from dropsim.cli import app
from dropsim.io.campaign_folder import INPUT_INDEX, INPUTS, CampaignIdentity, stored_scenario
from dropsim.io.fields import ScenarioError
from dropsim.io.impacts_table import read_impacts
from dropsim.io.safe_yaml import MAX_FILE_BYTES
from dropsim.io.scenario_identity import drop_identity_text, scenario_from_stored_text
from dropsim.io.scenario_reader import load_scenario
from dropsim.io.scenario_writer import scenario_to_text
from dropsim.io.sections.soundings import MAX_SOUNDING_BYTES
from dropsim.scenario import Scenario

ROOT = Path(__file__).resolve().parents[1]

#: A short dispersed drop from 93 m (the campaign fixture's geometry) in a file's wind.
SCENARIO = """\
schema_version: 1
name: {name}
parafoil: {parafoil}
site: {{latitude_deg: 47.0, longitude_deg: 8.0, elevation_m: 0.0}}
target: {{north_m: 0.0, east_m: 0.0}}
release: {{north_m: -33.0, east_m: 75.0, altitude_m: 93.0, heading_deg: 0.0}}
start: tip
sensors: table1
wind: {wind}
prior: {{wind: true_wind}}
dispersions:
  release:
    north_offset_m: {{distribution: normal, mean: 0.0, std: 6.0}}
    east_offset_m: {{distribution: normal, mean: 0.0, std: 6.0}}
campaign: {{drops: 12, seed: 11}}
simulation: {{max_time_s: 300.0}}
"""
HEADER = "altitude_agl_m,speed_mps,from_deg\n"
#: Rows of the big sounding: 45,000 levels 1 cm apart (0-449.99 m), under the 1 MB limit.
BIG_ROWS = 45_000
#: Members of the big ensemble, two levels each.
MEMBERS = 10_000


def write_scenario(folder: Path, name: str, wind: str, parafoil: str = "slegers2011") -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(SCENARIO.format(name=name, wind=wind, parafoil=parafoil))
    return path


def inline(sc: Scenario) -> Scenario:
    """The same scenario as if built in code: its resolved text inlines the files' data, as
    every stored scenario did before input files were kept."""
    return dataclasses.replace(sc, input_files=(), from_files=())


@pytest.fixture(scope="module")
def big_sounding(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("big_sounding")
    rows = (
        f"{i / 100:.2f},{3.0 + i / BIG_ROWS:.4f},{250.0 + 40.0 * i / BIG_ROWS:.3f}\n"
        for i in range(BIG_ROWS)
    )
    (folder / "big.csv").write_text(HEADER + "".join(rows))
    assert (folder / "big.csv").stat().st_size <= MAX_SOUNDING_BYTES
    return write_scenario(folder, "big_sounding", "{model: profile, file: big.csv}")


@pytest.fixture(scope="module")
def big_ensemble(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("big_ensemble")
    members = folder / "members"
    members.mkdir()
    for k in range(MEMBERS):  # every member its own file (no two alike)
        speed = 2.0 + k * 3e-4
        (members / f"m{k:05d}.csv").write_text(
            f"{HEADER}0,{speed:.4f},{240 + k % 40}\n500,{speed + 2.0:.4f},{250 + k % 30}\n"
        )
    return write_scenario(folder, "big_ensemble", "{model: ensemble, members: members/}")


def run_cli(*args: str) -> tuple[int, str, str]:
    res = CliRunner().invoke(app, [*args])
    return res.exit_code, res.stdout, res.stderr


@pytest.mark.slow
@pytest.mark.parametrize("case", ["big_sounding", "big_ensemble"])
def test_big_inputs_resume_after_an_interruption_and_export(
    case: str, request: pytest.FixtureRequest, tmp_path: Path
) -> None:
    path: Path = request.getfixturevalue(case)
    sc = load_scenario(path)
    n_files = 1 if case == "big_sounding" else MEMBERS
    assert len(sc.input_files) == n_files
    # What the stored scenario used to be, and is now.
    before = inline(sc).source_text + "\n" + scenario_to_text(inline(sc))
    stored = sc.source_text + "\n" + scenario_to_text(sc)
    assert len(before.encode()) > MAX_FILE_BYTES  # the reader refused to read it back
    assert len(stored.encode()) < 8 << 10
    print(f"{case}: stored scenario text {len(before.encode())} -> {len(stored.encode())} bytes")

    reference = tmp_path / "reference"
    run_campaign(sc, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=reference)
    out = tmp_path / "out"
    interrupted_with_parts(sc, out)  # Ctrl-C after 9 of 12 drops
    summary = run_campaign(sc, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=out, resume=True)
    assert summary.n_run == 3
    same_table(out / "impacts.parquet", reference / "impacts.parquet")
    with zipfile.ZipFile(out / INPUTS) as z:
        assert len(z.namelist()) == 1 + n_files  # the index and one copy of each file
    assert (out / INPUTS).read_bytes() == (reference / INPUTS).read_bytes()

    # A finished campaign extended by two drops, from the command line (refused before: the
    # stored text was unreadable).
    code, stdout, stderr = run_cli(
        "run", str(path), "--jobs", "1", "--out", str(out), "--resume", "--drops", "14"
    )
    assert code == 0, stderr
    assert "flown now 2" in stdout

    # Exported from the copies alone, the folder moved and the scenario's files out of reach.
    moved = tmp_path / "moved"
    shutil.copytree(out, moved)
    hidden = path.parent.with_name(path.parent.name + "_hidden")
    path.parent.rename(hidden)
    try:
        geojson = tmp_path / "impacts.geojson"
        code, stdout, stderr = run_cli("export", str(moved), "--geojson", str(geojson))
        assert code == 0, stderr
        _, meta = read_impacts(moved)
        again = stored_scenario(moved, meta)
    finally:
        hidden.rename(path.parent)
    doc = json.loads(geojson.read_text())
    assert sum(f["properties"]["kind"] == "impact" for f in doc["features"]) == 14
    assert again.input_files == sc.input_files
    assert again.wind_ensemble == sc.wind_ensemble
    assert again.nominal.wind == sc.nominal.wind  # the data, exactly (angles in the text are
    # written in degrees to 12 digits, so the assumed heading reads back to 1e-12)
    assert again.nominal.assumed_wind_towards_rad == pytest.approx(
        sc.nominal.assumed_wind_towards_rad, rel=1e-12
    )


@pytest.fixture()
def scenario_path(big_sounding: Path) -> Path:
    """The scenario ``campaign_process`` (tests/test_campaign_hardening.py) runs."""
    return big_sounding


@pytest.mark.slow
def test_big_sounding_resumes_after_kill_9(
    request: pytest.FixtureRequest, big_sounding: Path, tmp_path: Path
) -> None:
    """`kill -9` of `dropsim run` of the 45,000-row sounding once a part is saved: --resume
    checks the copy and finishes, and the table exports."""
    start: Callable[[Path], tuple[subprocess.Popen[str], IO[str]]]
    start = request.getfixturevalue("campaign_process")
    out = tmp_path / "out"
    proc, err = start(out)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=60)
    err.close()
    args = [str(big_sounding), "--drops", str(KILL_DROPS), "--jobs", "1", "--out", str(out)]
    code, _, stderr = run_cli("run", *args, "--resume")
    assert code == 0, stderr
    df, _ = read_impacts(out)
    assert sorted(df["drop_id"]) == list(range(KILL_DROPS))
    code, _, stderr = run_cli("export", str(out), "--geojson", str(tmp_path / "x.geojson"))
    assert code == 0, stderr


# -- what resume checks --------------------------------------------------------------------------

SMALL_SOUNDING = HEADER + "0,3.0,250\n50,3.5,260\n200,4.5,275\n"


@pytest.fixture()
def small(tmp_path: Path) -> Path:
    """A sounding scenario whose campaign of 4 drops is on disk, interrupted after 2."""
    (tmp_path / "wind.csv").write_text(SMALL_SOUNDING)
    path = write_scenario(tmp_path, "small_sounding", "{model: profile, file: wind.csv}")
    calls = 0

    def stop(_: object) -> None:
        nonlocal calls
        calls += 1
        if calls == 3:
            raise KeyboardInterrupt

    with pytest.raises(Exception, match="drops saved"):
        run_campaign(
            load_scenario(path),
            n_drops=4,
            root_seed=SEED,
            jobs=1,
            out_dir=tmp_path / "out",
            chunk_size=1,
            progress=stop,
        )
    return path


def resume(path: Path) -> tuple[int, str, str]:
    out = path.parent / "out"
    return run_cli("run", str(path), "--jobs", "1", "--out", str(out), "--resume", "--drops", "4")


def rewrite_archive(archive: Path, edit: dict[str, bytes]) -> None:
    """``archive`` with the members in ``edit`` replaced (as a hand edit would leave it)."""
    with zipfile.ZipFile(archive) as z:
        members = {n: z.read(n) for n in z.namelist()}
    members.update(edit)
    with zipfile.ZipFile(archive, "w") as z:
        for n, data in members.items():
            z.writestr(n, data)


def copy_member(archive: Path) -> str:
    with zipfile.ZipFile(archive) as z:
        return next(n for n in z.namelist() if n.endswith(".csv"))


def test_a_tampered_copy_is_refused_in_one_line(small: Path) -> None:
    out = small.parent / "out"
    archive = out / INPUTS
    member = copy_member(archive)
    rewrite_archive(archive, {member: SMALL_SOUNDING.replace("4.5", "9.5").encode()})
    for code, _, stderr in (resume(small), run_cli("cep", str(out))):
        if code == 0:  # cep reads the parts only, never the scenario's files
            continue
        assert code == 2
        line = one_line(stderr)
        assert line.startswith(f"dropsim: error: {archive}: the copy of the input file wind.csv")
        assert "differs from its digest (edited or damaged)" in line
    assert len(list((out / "parts").glob("part-*"))) == 2  # nothing flown, nothing removed


def test_an_edited_index_is_refused(small: Path) -> None:
    archive = small.parent / "out" / INPUTS
    with zipfile.ZipFile(archive) as z:
        index = json.loads(z.read(INPUT_INDEX))
    index["files"][0]["name"] = "other.csv"
    rewrite_archive(archive, {INPUT_INDEX: json.dumps(index).encode()})
    code, _, stderr = resume(small)
    assert code == 2
    assert one_line(stderr) == (
        f"dropsim: error: {archive}: the index's digest is not that of the files it lists"
    )


def test_a_changed_input_file_is_named_when_resume_is_refused(small: Path) -> None:
    (small.parent / "wind.csv").write_text(SMALL_SOUNDING + "400,5.0,280\n")
    code, _, stderr = resume(small)
    assert code == 2
    line = one_line(stderr)
    assert line.startswith(f"dropsim: error: {small.parent / 'out'} holds a different campaign")
    assert "(input file wind.csv (wind.file) changed)" in line


def test_a_missing_archive_is_refused(small: Path) -> None:
    (small.parent / "out" / INPUTS).unlink()
    code, _, stderr = resume(small)
    assert code == 2
    assert "inputs.zip: missing, so the copies of the scenario's 1 input files" in stderr


def test_the_interrupted_campaign_resumes_and_force_clears_the_copies(small: Path) -> None:
    code, stdout, stderr = resume(small)
    assert code == 0, stderr
    assert "flown now 2" in stdout
    out = small.parent / "out"
    code, _, stderr = run_cli(
        "run", str(small), "--jobs", "1", "--out", str(out), "--force", "--drops", "1"
    )
    assert code == 0, stderr
    with zipfile.ZipFile(out / INPUTS) as z:  # written anew for the new campaign
        assert len(z.namelist()) == 2


def test_a_folder_from_before_input_files_is_refused_in_one_line(small: Path) -> None:
    """A campaign started before copies were kept stored the sounding's rows in its identity:
    resuming it is refused, in one line that says what to do."""
    out = small.parent / "out"
    old = inline(load_scenario(small))
    manifest = out / "parts" / "manifest.json"
    doc = json.loads(manifest.read_text())
    doc["scenario"] = drop_identity_text(old)
    doc["identity"]["scenario_sha256"] = CampaignIdentity.of(
        drop_identity_text(old), root_seed=SEED, n_drops=4
    ).scenario_sha256
    manifest.write_text(json.dumps(doc))
    (out / INPUTS).unlink()
    code, _, stderr = resume(small)
    assert code == 2
    line = one_line(stderr)
    assert "this scenario names 1 input files, the campaign on disk records none" in line
    assert line.endswith("start it anew with --force); use another --out or delete it")
    assert "cannot be resumed" in line


def test_the_stored_text_needs_the_copies(small: Path) -> None:
    text = scenario_to_text(load_scenario(small))
    with pytest.raises(ScenarioError, match="names 1 input files: read it from its campaign"):
        scenario_from_stored_text(text, "stored")


# -- what the reader records ---------------------------------------------------------------------


def test_vehicle_files_and_their_bases_are_input_files(tmp_path: Path) -> None:
    """Every file a key names is recorded, a vehicle's base file too; the vehicle's values
    stay written out in the resolved text, and a vehicle file's change is a new identity."""
    (tmp_path / "wind.csv").write_text(SMALL_SOUNDING)
    vehicles = tmp_path / "vehicles"
    vehicles.mkdir()
    shutil.copy(ROOT / "vehicles" / "toglia2010_paraglider.yaml", vehicles / "base.yaml")
    (vehicles / "heavier.yaml").write_text("schema_version: 1\nbase: base.yaml\nmass_kg: 150.0\n")
    path = write_scenario(
        tmp_path, "vehicle", "{model: profile, file: wind.csv}", parafoil="vehicles/heavier.yaml"
    )
    sc = load_scenario(path)
    assert [(f.key, f.name) for f in sc.input_files] == [
        ("parafoil", "vehicles/heavier.yaml"),
        ("parafoil:base", "vehicles/base.yaml"),
        ("wind.file", "wind.csv"),
    ]
    text = scenario_to_text(sc)
    assert "mass_kg: 150.0" in text and "vehicles/heavier.yaml" not in text
    base = vehicles / "base.yaml"
    base.write_text(base.read_text() + "# a comment\n")
    edited = load_scenario(path)
    assert edited.nominal == sc.nominal
    assert drop_identity_text(edited) != drop_identity_text(sc)  # the file's digest changed


def test_a_members_folder_is_read_from_any_working_directory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sub = tmp_path / "sub"
    (sub / "members").mkdir(parents=True)
    for k in range(2):
        (sub / "members" / f"m{k}.csv").write_text(SMALL_SOUNDING.replace("3.0", f"{3 + k}.0"))
    write_scenario(sub, "two", "{model: ensemble, members: members/}")
    monkeypatch.chdir(tmp_path)
    sc = load_scenario(Path("sub") / "two.yaml")
    assert [f.name for f in sc.input_files] == ["members/m0.csv", "members/m1.csv"]
    assert "members: members/" in scenario_to_text(sc)


# -- campaigns of scenarios that name no file ----------------------------------------------------


def test_committed_campaign_resumes_as_it_is(tmp_path: Path) -> None:
    """The committed table (a scenario that names no file) is read as before: its stored
    scenario is the one this dropsim resolves, so resuming it flies nothing."""
    path = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
    sc = load_scenario(path)
    assert sc.input_files == () and "input_files" not in scenario_to_text(sc)
    committed = ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet"
    _, meta = read_impacts(committed)
    assert meta.scenario_text == sc.source_text + "\n" + scenario_to_text(sc)
    out = tmp_path / "out"
    out.mkdir()
    shutil.copy(committed, out / "impacts.parquet")
    code, stdout, stderr = run_cli("run", str(path), "--out", str(out), "--resume", "-j", "1")
    assert code == 0, stderr
    assert "flown now 0, found on disk 100" in stdout
    assert not (out / INPUTS).exists()
    assert (out / "impacts.parquet").read_bytes() == committed.read_bytes()
