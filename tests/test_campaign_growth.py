"""Campaigns that grow and can be read while running (issue 15 item 3).

Requirements: a drop is a pure function of (resolved scenario, root seed, drop index)
(docs/guide/maps-and-reports.md#campaigns-that-grow), so a finished campaign extended with
``--resume --drops M`` equals a fresh M-drop run bit for bit; resume compares the resolved
scenario (a comment edit resumes, a changed dispersion is refused naming its key); ``cep`` on
an unfinished campaign gives the statistics of the drops done so far, labelled partial, equal
to those of the same drops taken from the full table.

The campaign is the short terminal-guidance fixture of tests/test_campaign.py (Fig. 7 start
at the TIP, dispersed, in gusts): about 30 ms of flight a drop.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from typer.testing import CliRunner

from dropsim.campaign.runner import CampaignInterrupted, Progress, run_campaign
from dropsim.campaign.stats import campaign_stats
from dropsim.cli import app
from dropsim.io.campaign_folder import CampaignMismatchError
from dropsim.io.impacts_table import read_impacts
from dropsim.io.parts import is_unfinished_campaign, read_partial
from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import Scenario

YAML = """\
# Terminal guidance from the TIP of Fig. 7 (test fixture).
schema_version: 1
name: growth_test
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -33.0, east_m: 75.0, altitude_m: 93.0, heading_deg: 0.0}
start: tip
sensors: table1
wind:
  {model: ramp, speed_mps: 3.7, towards_deg: 0.0, ground_increment_mps: 0.0,
   gusts: {model: dryden, intensity: surface_wind}}
prior: {wind: true_wind}
dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
  wind:
    speed_mps: {distribution: normal, mean: 3.7, std: 1.0}
    towards_deg: {distribution: normal, mean: 0.0, std: 10.0}
campaign: {drops: 12, seed: 11}
simulation: {max_time_s: 300.0}
"""
# The same scenario with other comments, another layout and key order, and another default
# drop count (campaign.drops is no part of any drop): every drop is the same.
YAML_REWORDED = """\
schema_version: 1
name: growth_test   # renamed comment
campaign:
  drops: 40         # the default count changes no drop
  seed: 11
parafoil: slegers2011
release: {east_m: 75.0, north_m: -33.0, altitude_m: 93.0, heading_deg: 0.0}
target: {north_m: 0.0, east_m: 0.0}
start: tip
sensors: table1
wind:
  model: ramp
  speed_mps: 3.7
  towards_deg: 0.0
  ground_increment_mps: 0.0
  gusts: {model: dryden, intensity: surface_wind}
prior: {wind: true_wind}
dispersions:
  wind:
    towards_deg: {distribution: normal, mean: 0.0, std: 10.0}
    speed_mps: {distribution: normal, mean: 3.7, std: 1.0}
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
simulation: {max_time_s: 300.0}
"""
SEED = 11
N_SMALL, N_FULL = 8, 12


@pytest.fixture(scope="module")
def paths(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("growth")
    out = {"yaml": d / "growth.yaml", "reworded": d / "reworded.yaml"}
    out["yaml"].write_text(YAML)
    out["reworded"].write_text(YAML_REWORDED)
    return out


@pytest.fixture(scope="module")
def scenario(paths: dict[str, Path]) -> Scenario:
    return load_scenario(paths["yaml"])


@pytest.fixture(scope="module")
def fresh(scenario: Scenario, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh 12-drop campaign: what every grown campaign must equal."""
    out = tmp_path_factory.mktemp("fresh")
    run_campaign(scenario, n_drops=N_FULL, root_seed=SEED, jobs=1, out_dir=out, chunk_size=3)
    return out / "impacts.parquet"


@pytest.fixture(scope="module")
def small(scenario: Scenario, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A finished 8-drop campaign directory (copied by each test that extends it)."""
    out = tmp_path_factory.mktemp("small")
    run_campaign(scenario, n_drops=N_SMALL, root_seed=SEED, jobs=1, out_dir=out, chunk_size=3)
    return out


def copy_of(src: Path, tmp_path: Path) -> Path:
    dst = tmp_path / "campaign"
    shutil.copytree(src, dst)
    return dst


def invoke(*args: str) -> Any:
    res = CliRunner().invoke(app, list(args))
    assert "Traceback" not in res.output
    return res


def test_extension_equals_a_fresh_run_bit_for_bit(
    paths: dict[str, Path], small: Path, fresh: Path, tmp_path: Path
) -> None:
    out = copy_of(small, tmp_path)
    res = invoke(
        "run", str(paths["yaml"]), "--out", str(out), "--drops", "12", "--resume", "-j", "1"
    )
    assert res.exit_code == 0, res.output
    assert "flown now 4, found on disk 8" in res.stdout
    assert (out / "impacts.parquet").read_bytes() == fresh.read_bytes()


def test_comment_edit_resumes_and_changes_no_drop(
    paths: dict[str, Path], small: Path, fresh: Path, tmp_path: Path
) -> None:
    out = copy_of(small, tmp_path)
    reworded = load_scenario(paths["reworded"])
    summary = run_campaign(
        reworded, n_drops=N_FULL, root_seed=SEED, jobs=1, out_dir=out, resume=True
    )
    assert summary.n_run == N_FULL - N_SMALL
    a, meta = read_impacts(out)
    b, _ = read_impacts(fresh)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert meta.scenario_text.startswith("schema_version: 1\nname: growth_test   # renamed")


def test_changed_dispersion_is_refused_naming_the_key(
    paths: dict[str, Path], small: Path, tmp_path: Path
) -> None:
    changed = tmp_path / "changed.yaml"
    changed.write_text(YAML.replace("mean: 3.7, std: 1.0", "mean: 3.7, std: 1.5"))
    out = copy_of(small, tmp_path)
    res = invoke("run", str(changed), "--out", str(out), "--drops", "12", "--resume")
    assert res.exit_code == 2
    (line,) = res.stderr.strip().splitlines()
    assert "scenario changed at dispersions.wind.speed_mps.std" in line
    # the same from the final table alone (no parts left, as in a copied results folder)
    shutil.rmtree(out / "parts")
    res = invoke("run", str(changed), "--out", str(out), "--resume")
    assert res.exit_code == 2 and "dispersions.wind.speed_mps.std" in res.stderr


def test_a_campaign_grows_but_does_not_shrink(
    scenario: Scenario, small: Path, tmp_path: Path
) -> None:
    out = copy_of(small, tmp_path)
    with pytest.raises(CampaignMismatchError, match="can grow, not shrink, so --drops 8 or more"):
        run_campaign(scenario, n_drops=6, root_seed=SEED, jobs=1, out_dir=out, resume=True)
    with pytest.raises(CampaignMismatchError, match="root_seed"):
        run_campaign(scenario, n_drops=N_FULL, root_seed=SEED + 1, jobs=1, out_dir=out, resume=True)


def interrupt_after(n: int) -> Any:
    def progress(p: Progress) -> None:
        if p.n_run >= n:
            raise KeyboardInterrupt

    return progress


def stats_text(res: Any) -> list[str]:
    return [ln for ln in res.stdout.splitlines() if not ln.startswith(("impacts:", "PARTIAL"))]


def test_partial_statistics_equal_the_same_drops_of_the_full_table(
    paths: dict[str, Path], scenario: Scenario, small: Path, fresh: Path, tmp_path: Path
) -> None:
    """A campaign stopped after 6 of 12 drops (its parts and manifest on disk are what a
    kill leaves: a part is complete before the manifest lists it), and a finished 8-drop
    campaign stopped while growing to 12: `cep` on each labels the statistics partial, and
    they are those of the same drops taken from the fresh 12-drop table."""
    full, meta = read_impacts(fresh)
    stopped = tmp_path / "stopped"
    with pytest.raises(CampaignInterrupted):
        run_campaign(
            scenario,
            n_drops=N_FULL,
            root_seed=SEED,
            jobs=1,
            out_dir=stopped,
            chunk_size=3,
            progress=interrupt_after(6),
        )
    grown = copy_of(small, tmp_path)
    with pytest.raises(CampaignInterrupted):
        run_campaign(
            scenario,
            n_drops=N_FULL,
            root_seed=SEED,
            jobs=1,
            out_dir=grown,
            resume=True,
            chunk_size=2,
            progress=interrupt_after(2),
        )
    for out, n_done in ((stopped, 6), (grown, 10)):
        assert is_unfinished_campaign(out)
        part, info = read_partial(out)
        assert (info.n_done, info.n_drops, info.root_seed) == (n_done, N_FULL, SEED)
        same = full[full["drop_id"].isin(part["drop_id"])].reset_index(drop=True)
        pd.testing.assert_frame_equal(part[list(same.columns)], same, check_exact=True)
        res = invoke("cep", str(out))
        assert res.exit_code == 0, res.output
        assert f"PARTIAL: {n_done} of {N_FULL} drops done" in res.stdout
        expected = campaign_stats(same, meta.root_seed)
        assert stats_text(res) == expected.lines()
        assert expected.lines()[0].startswith(f"drops: {n_done}  landed: ")
    assert not is_unfinished_campaign(small)
    assert "PARTIAL" not in invoke("cep", str(small)).stdout


def test_force_quiet_and_version(
    paths: dict[str, Path], small: Path, fresh: Path, tmp_path: Path
) -> None:
    out = copy_of(small, tmp_path)
    res = invoke("run", str(paths["yaml"]), "--out", str(out), "-j", "1")
    assert res.exit_code == 2 and "--resume" in res.stderr
    res = invoke("run", str(paths["yaml"]), "--out", str(out), "--force", "--resume")
    assert res.exit_code == 2 and "--force" in res.stderr
    (out / "notes.txt").write_text("mine")
    res = invoke("run", str(paths["yaml"]), "--out", str(out), "--force", "--quiet", "-j", "1")
    assert res.exit_code == 0, res.output
    assert res.stdout == "" and res.stderr == ""
    assert (out / "impacts.parquet").read_bytes() == fresh.read_bytes()  # 12: scenario default
    assert (out / "notes.txt").read_text() == "mine"  # --force deletes the campaign's files only
    res = invoke("--version")
    assert res.exit_code == 0 and re.fullmatch(r"dropsim \d+\.\d+\.\d+\S*\n", res.stdout)
