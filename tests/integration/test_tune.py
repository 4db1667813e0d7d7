"""`dropsim tune`: a search of guidance values with common random numbers.

Requirements: issue 23 item 3. Every trial flies the same drops (same root seed and ids); the
same settings give the same trials; a search stopped in the middle of a trial (Ctrl-C) or killed
(SIGKILL) and resumed writes the table of a search never stopped, each trial once; a finished
search resumed with more trials equals a longer one; the printed ``guidance:`` section is YAML
that the scenario reader accepts and that flies the tuned values exactly; bad keys, bounds and
objectives are one-line errors with exit code 2. The scenario is a short drop (160 m release,
no guidance section: its values are derived), a few drops a trial, so a search is seconds.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from _support import ROOT
from typer.testing import CliRunner

from dropsim.campaign import tune as _tune
from dropsim.campaign.compare import input_columns
from dropsim.campaign.runner import CampaignInterrupted
from dropsim.cli import app
from dropsim.io.atomic import ResultsError
from dropsim.io.impacts_table import read_impacts
from dropsim.io.scenario_reader import load_scenario
from dropsim.truth.trim import steady_turn, trim

SMALL_YAML = """\
schema_version: 1
name: small_tune
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -150.0, east_m: 20.0, altitude_m: 160.0, heading_deg: 0.0}
sensors: table1
wind: {model: ramp, speed_mps: 3.0, towards_deg: 0.0, ground_increment_mps: 0.5,
       ramp_top: RAMP_TOP}
dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 10.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 10.0}
  wind:
    speed_mps: {distribution: normal, mean: 3.0, std: 1.0}
    towards_deg: {distribution: normal, mean: 0.0, std: 10.0}
campaign: {drops: 3, seed: 7}
simulation: {max_time_s: 300.0}
"""
SEED = 7
DROPS = 3
#: More than the sampler's random start-up trials, so that TPE itself proposes some.
TRIALS = _tune.N_STARTUP_TRIALS + 2
FRESH = 4
cli = CliRunner()


@pytest.fixture()
def small(tmp_path: Path) -> Path:
    path = tmp_path / "small.yaml"
    path.write_text(SMALL_YAML.replace("RAMP_TOP", "altitude, ramp_top_altitude_m: 60.0"))
    return path


def _tune_into(small: Path, out: Path, n_trials: int = TRIALS, **kw) -> _tune.TuneResult:
    return _tune.run_tune(
        _tune.load_tune(small), n_drops=DROPS, n_trials=n_trials, root_seed=SEED,
        fresh_drops=FRESH, jobs=1, out_dir=out, **kw,
    )  # fmt: skip


def _table(out: Path) -> pd.DataFrame:
    df, _ = _tune.read_trials(out / _tune.TRIALS_TABLE)
    return df


def test_objectives_count_a_failed_drop_beyond_any_radius() -> None:
    cep = _tune.parse_objective("cep")
    within = _tune.parse_objective("p_within:2.5")
    finite = np.array([4.0, 1.0, 3.0, 2.0])
    assert cep.value(finite) == float(np.median(finite))  # numpy's linear rule when all landed
    assert cep.value([1.0, 2.0, np.inf]) == 2.0  # the failure sorts last
    assert cep.value([1.0, 2.0, 3.0, np.inf]) == 2.5
    assert cep.value([1.0, np.inf, np.inf, 2.0]) == math.inf  # half failed: no finite CEP
    assert within.value([1.0, 2.5, 3.0, np.inf]) == 0.5  # R itself is within
    assert within.name == "p_within:2.5" and not within.minimize and cep.minimize


def test_default_bounds_follow_the_stated_rule(small: Path) -> None:
    """The four keys' bounds (docs/guide/tune.md): shares of the still-air glide range, the
    vehicle's steady turns at 0.8 and 0.1 brake, 0.25-4 turn radii of flight at trim; each
    rounded outwards to the resolution of the values tried, the derived defaults inside (a
    bound that would leave the scenario's value out is moved past it by 1.5 times)."""
    design = _tune.load_tune(small)
    sc = load_scenario(small)
    params = {p.key: p for p in design.params}
    assert tuple(params) == _tune.DEFAULT_PARAMS
    foil = sc.nominal.parafoil
    glide = trim(foil)
    range_m = 160.0 * glide.glide_ratio
    radius = steady_turn(foil, 0.36).radius_m
    expected = {
        "away_distance_m": (0.05 * range_m, 0.6 * range_m),
        "cycle_distance_m": (0.02 * range_m, 0.25 * range_m),
        "turn_radius_m": (steady_turn(foil, 0.8).radius_m, steady_turn(foil, 0.1).radius_m),
        "approach_time_s": (0.25 * radius / glide.Vh_mps, 4.0 * radius / glide.Vh_mps),
    }
    for key, (low, high) in expected.items():
        p = params[key]
        step = 10.0**-p.decimals
        d = getattr(sc.nominal.guidance, key)
        if not low <= d <= high:  # a rule's bound past the scenario's value moves beyond it
            low = min(low, d / _tune.DEFAULT_MARGIN_FACTOR)
            high = max(high, d * _tune.DEFAULT_MARGIN_FACTOR)
            assert "widened to hold the scenario's value" in p.bounds_from, key
        assert low - step < p.low <= low and high <= p.high < high + step, key
        assert p.low <= p.default <= p.high, key
        assert p.default == getattr(sc.nominal.guidance, key)  # the scenario's derived value
    # any other numeric key: 0.5-2 x the scenario's value; integer keys stay integers
    design = _tune.load_tune(small, params=_tune.parse_params("n_updates,idvd.k_psi,exit_lead_s"))
    n_updates, k_psi, lead = design.params
    assert (n_updates.integer, n_updates.low, n_updates.high) == (True, 1.0, 4.0)
    assert k_psi.default == sc.nominal.guidance.idvd.k_psi and not k_psi.integer
    assert (lead.low, lead.high) == (0.5 * 3.0, 2.0 * 3.0)


@pytest.mark.slow
def test_same_settings_same_trials_and_more_trials_extend(small: Path, tmp_path: Path) -> None:
    """Two searches with the same settings write the same table, bit for bit; a finished
    search resumed with more trials equals the longer search; every trial flies the same
    drops (identical sampled inputs per drop id); trial 0 is the scenario's own values."""
    whole = _tune_into(small, tmp_path / "a")
    again = _tune_into(small, tmp_path / "b")
    pd.testing.assert_frame_equal(_table(tmp_path / "a"), _table(tmp_path / "b"), check_exact=True)
    assert whole.section == again.section and whole.fresh == again.fresh
    short = _tune_into(small, tmp_path / "c", n_trials=TRIALS - 3)
    assert len(_table(tmp_path / "c")) == TRIALS - 3 and short.n_run > 0
    longer = _tune_into(small, tmp_path / "c", resume=True)
    pd.testing.assert_frame_equal(_table(tmp_path / "a"), _table(tmp_path / "c"), check_exact=True)
    assert longer.best == whole.best and longer.fresh == whole.fresh
    assert longer.n_run == 3 * DROPS + (0 if short.best == whole.best else FRESH)

    table = _table(tmp_path / "a")
    assert list(table["trial"]) == list(range(TRIALS))
    assert table["is_defaults"].tolist() == [True] + [False] * (TRIALS - 1)
    defaults = _tune.load_tune(small).defaults
    assert {k: table.loc[0, k] for k in defaults} == defaults
    assert len(table.drop_duplicates(subset=list(defaults))) == TRIALS  # the sampler moves
    frames = [
        read_impacts(p)[0]
        for p in sorted((tmp_path / "a" / _tune.TRIALS_DIR).glob("*/impacts.parquet"))
    ]
    assert len(frames) == TRIALS
    cols = list(input_columns(list(frames[0].columns)))
    assert {"release_north_m", "wind_speed_mps", "sensor_bias_gps_north_m"} <= set(cols)
    for df in frames[1:]:
        pd.testing.assert_frame_equal(df[cols], frames[0][cols], check_exact=True)
    # the best is the trial with the lowest objective (the first of equals)
    assert whole.best.objective == table["objective"].min()
    assert whole.best.trial == int(table["objective"].idxmin())
    lo, hi = whole.best.objective_ci_low, whole.best.objective_ci_high
    assert lo <= whole.best.objective <= hi


@pytest.mark.slow
def test_stopped_mid_trial_and_resumed_equals_an_uninterrupted_search(
    small: Path, tmp_path: Path
) -> None:
    """Ctrl-C after the first drop of trial 4: trials 0-3 are rows, trial 4's drop is on disk;
    the resumed search flies every other drop once and writes the table of a search never
    stopped. A folder refuses a second start without --resume, and another search."""
    whole = _tune_into(small, tmp_path / "whole")

    def stop(p: _tune.TrialProgress) -> None:
        if p.what == "trial 4" and p.progress.n_done == 1:
            raise KeyboardInterrupt

    out = tmp_path / "stopped"
    with pytest.raises(CampaignInterrupted, match="1 of 3 drops saved"):
        _tune_into(small, out, progress=stop)
    assert len(_table(out)) == 4
    with pytest.raises(ResultsError, match="--resume"):
        _tune_into(small, out)
    resumed = _tune_into(small, out, resume=True)
    pd.testing.assert_frame_equal(_table(out), _table(tmp_path / "whole"), check_exact=True)
    assert resumed.n_run == (TRIALS - 4) * DROPS - 1 + whole.n_run - TRIALS * DROPS
    assert resumed.fresh == whole.fresh and resumed.section == whole.section
    with pytest.raises(_tune.TuneMismatchError, match="sampler"):
        _tune_into(small, out, resume=True, sampler_seed=1)
    with pytest.raises(_tune.TuneMismatchError, match="n_drops"):
        _tune.run_tune(
            _tune.load_tune(small), n_drops=DROPS + 1, n_trials=TRIALS, root_seed=SEED,
            fresh_drops=FRESH, jobs=1, out_dir=out, resume=True,
        )  # fmt: skip


@pytest.mark.slow
def test_sigkill_then_resume_equals_an_uninterrupted_search(small: Path, tmp_path: Path) -> None:
    """`dropsim tune` killed with SIGKILL once two trials are rows, then resumed with the
    same command and --resume: the same trials table, bit for bit, as a run never stopped."""
    args = ["tune", str(small), "--drops", str(DROPS), "--trials", str(TRIALS),
            "--fresh-drops", str(FRESH), "-j", "1", "-q"]  # fmt: skip
    ref = cli.invoke(app, [*args, "--out", str(tmp_path / "ref")])
    assert ref.exit_code == 0, ref.output
    out = tmp_path / "killed"
    cmd = [sys.executable, "-c", "from dropsim.cli import main; main()", *args, "--out", str(out)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline:
            try:
                if len(_table(out)) >= 2:
                    break
            except (ResultsError, OSError):
                pass
            assert proc.poll() is None, "the search ended before it could be killed"
            time.sleep(0.02)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert 2 <= len(_table(out)) < TRIALS, "the kill landed outside the search"
    res = cli.invoke(app, [*args, "--out", str(out), "--resume"])
    assert res.exit_code == 0, res.output
    pd.testing.assert_frame_equal(_table(out), _table(tmp_path / "ref"), check_exact=True)
    assert res.output == ref.output  # the same best, section and fresh-seed figures


def test_printed_section_is_a_guidance_section_the_reader_accepts(
    small: Path, tmp_path: Path
) -> None:
    """The section printed (and written to OUT/guidance.yaml) parses as YAML; pasted into the
    scenario it sets exactly the best trial's values, and that scenario's fresh drops are the
    tuned campaign's. Also prints the objective's interval and the paired fresh comparison."""
    out = tmp_path / "cli"
    res = cli.invoke(
        app,
        ["tune", str(small), "--drops", str(DROPS), "--trials", "4", "--fresh-drops", str(FRESH),
         "-j", "1", "--out", str(out), "--objective", "p_within:15"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    lines = res.stdout.splitlines()
    start = lines.index("guidance:")
    block = [lines[start]]
    block += [ln for ln in lines[start + 1 :] if ln.startswith("  ")][: len(_tune.DEFAULT_PARAMS)]
    section = yaml.safe_load("\n".join(block))
    assert section == yaml.safe_load((out / _tune.TUNED_GUIDANCE).read_text())
    table = _table(out)
    best = table.loc[table["objective"].idxmax()]  # p_within: the largest share
    assert section["guidance"] == {k: best[k] for k in _tune.DEFAULT_PARAMS}
    path = tmp_path / "tuned.yaml"
    path.write_text(small.read_text() + yaml.safe_dump(section))
    sc = load_scenario(path)
    for key, value in section["guidance"].items():
        assert getattr(sc.nominal.guidance, key) == value
    assert "p(miss <= 15 m)" in res.stdout and "95 % CI" in res.stdout
    assert "tuned - defaults:" in res.stdout and "paired bootstrap" in res.stdout
    assert f"{FRESH} drops, paired" in res.stdout


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--params", "away_distanse_m"], "not a numeric guidance key of the law slegers2011"),
        (["--params", "frame"], "not a numeric guidance key"),
        (["--params", "away_distance_m=1500:200"], "expected LOW < HIGH"),
        (["--params", "away_distance_m=200:x"], "expected bounds LOW:HIGH"),
        (["--params", "away_distance_m=-50:100"], "away_distance_m"),
        (["--params", "turn_radius_m,turn_radius_m"], "given twice"),
        (["--params", "n_updates=0.5:3"], "integer bounds"),
        (["--objective", "cpe"], "expected cep or p_within:R"),
        (["--objective", "p_within:-5"], "expected cep or p_within:R"),
        (["--objective", "p_within"], "expected cep or p_within:R"),
        (["--trials", "0"], "--trials"),
        (["--seed", "-1"], "--seed"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(
    small: Path, tmp_path: Path, extra: list[str], message: str
) -> None:
    out = tmp_path / "out"
    res = cli.invoke(app, ["tune", str(small), "--out", str(out), *extra])
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("dropsim: error:"), res.stderr
    assert message in lines[0]
    assert not out.exists()  # refused before anything is written


def test_a_truth_that_depends_on_the_guidance_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "tip.yaml"
    path.write_text(SMALL_YAML.replace("RAMP_TOP", "guidance_tip"))
    res = cli.invoke(app, ["tune", str(path), "--out", str(tmp_path / "out")])
    assert res.exit_code == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "guidance_tip" in lines[0]


def test_own_drop_bounds_are_stated_and_hold_the_papers_values() -> None:
    """On the shared own drop (1500 m, 2.99 kg canopy), the rule's bounds hold the paper's
    hand-tuned values (450 m, 125 m, 37.5 m, 7.5 s), which fly it well (issue 23)."""
    design = _tune.load_tune(ROOT / "scenarios" / "own_drop_1500m.yaml")
    paper = {"away_distance_m": 450.0, "cycle_distance_m": 125.0, "turn_radius_m": 37.5,
             "approach_time_s": 7.5}  # fmt: skip
    for p in design.params:
        assert p.low < paper[p.key] < p.high, (p.key, p.low, p.high)


def test_fresh_check_is_paired() -> None:
    """The paired bootstrap resamples the same drops for both: halving every miss halves the
    CEP in every resample, so the ratio's interval is exactly 2; the same misses differ by 0."""
    rng = np.random.default_rng(1)
    miss = np.abs(rng.normal(0.0, 20.0, size=200))
    miss[[3, 50]] = np.inf  # two failed drops, failed in both
    cep = _tune.parse_objective("cep")
    half = _tune.fresh_check(cep, miss, 0.5 * miss, root_seed=5)
    assert half.ratio == 2.0 and half.ratio_ci == (2.0, 2.0)
    assert half.difference == pytest.approx(-0.5 * cep.value(miss), rel=1e-12)
    assert half.difference_ci[1] < 0 and "better" in half.verdict(cep)
    same = _tune.fresh_check(cep, miss, miss, root_seed=5)
    assert same.difference == 0.0 and same.difference_ci == (0.0, 0.0)
    assert "no difference" in same.verdict(cep)
    within = _tune.parse_objective("p_within:10")
    worse = _tune.fresh_check(within, miss, miss + 5.0, root_seed=5)
    assert worse.difference < 0 and worse.difference_ci[1] < 0 and math.isnan(worse.ratio)
    assert "WORSE" in worse.verdict(within)


def test_the_commands_defaults_are_the_librarys() -> None:
    """The command repeats the library's defaults (it imports no pandas for --help)."""
    import inspect

    from dropsim.cli.tune import tune

    options = inspect.signature(tune).parameters
    assert options["drops"].default == _tune.DEFAULT_DROPS
    assert options["trials"].default == _tune.DEFAULT_TRIALS
    assert options["fresh_drops"].default == _tune.DEFAULT_FRESH_DROPS
    assert options["sampler_seed"].default == _tune.DEFAULT_SAMPLER_SEED
    assert options["objective"].default == "cep"
