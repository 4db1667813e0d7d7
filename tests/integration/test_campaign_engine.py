"""The ``engine`` of the entry points that fly campaigns: passed down, checked up front.

Source of the requirements: issue 29 (the compiled drop is chosen with ``engine``, one of
``python``, ``compiled``, ``auto``; the table does not depend on it, so it is no part of a
campaign's identity) and STYLE.md rule 8 (a bad value is an error naming the field).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from _support.campaigns import N_DROPS, SEED, same_table

import dropsim
from dropsim.campaign import drops, tasks
from dropsim.campaign.budget import run_budget
from dropsim.campaign.runner import run_campaign
from dropsim.campaign.stats import campaign_stats
from dropsim.errors import ParameterError
from dropsim.io.impacts_table import read_impacts
from dropsim.scenario import Scenario


def test_engines_fly_equal_tables(scenario: Scenario, tmp_path: Path) -> None:
    """The Python loop and ``auto`` (the compiled drop where it can fly it) write the same
    table, bit for bit, in one process and on two workers; a campaign started with one
    engine resumes with the other (the engine is not in its identity)."""
    python = run_campaign(
        scenario, n_drops=N_DROPS, root_seed=SEED, jobs=1, out_dir=tmp_path / "py",
        engine="python",
    )  # fmt: skip
    auto = run_campaign(
        scenario, n_drops=N_DROPS, root_seed=SEED, jobs=2, out_dir=tmp_path / "auto",
        engine="auto",
    )  # fmt: skip
    same_table(auto.impacts_path, python.impacts_path)
    # the summary's statistics (from the columns they read) are those of the whole table
    df, _ = read_impacts(python.impacts_path)
    assert python.stats == campaign_stats(df, SEED)
    grown = run_campaign(
        scenario, n_drops=N_DROPS + 3, root_seed=SEED, jobs=1, out_dir=tmp_path / "py",
        resume=True, engine="auto",
    )  # fmt: skip
    assert grown.n_run == 3


def test_the_engine_reaches_every_drop(scenario: Scenario, monkeypatch: pytest.MonkeyPatch) -> None:
    """The worker task passes its engine to each drop's simulate_drop; the default, ``auto``,
    is simulate_drop's own default and is not passed."""
    seen: list[dict[str, Any]] = []
    real = drops.simulate_drop

    def spy(config: Any, rng: Any, **options: Any) -> Any:
        seen.append(options)
        return real(config, rng, **{k: v for k, v in options.items() if k != "engine"})

    monkeypatch.setattr(drops, "simulate_drop", spy)
    monkeypatch.setattr(drops, "_SIM_TAKES_ENGINE", True)
    rows = tasks.run_chunk(scenario, SEED, [0, 1], None, "python")
    assert [r["drop_id"] for r in rows] == [0, 1]
    assert seen == [{"engine": "python"}] * 2
    seen.clear()
    tasks.run_chunk(scenario, SEED, [2], None)
    assert seen == [{}]


@pytest.mark.parametrize("engine", ["numba", "", "Python", None, 1])
def test_an_unknown_engine_is_refused_before_anything_is_written(
    scenario: Scenario, tmp_path: Path, engine: Any
) -> None:
    out = tmp_path / "never"
    for fly in (
        lambda: run_campaign(scenario, n_drops=2, root_seed=SEED, jobs=1, out_dir=out,
                             engine=engine),
        lambda: run_budget(scenario, n_drops=2, root_seed=SEED, jobs=1, out_dir=out,
                           engine=engine),
        lambda: dropsim.run_campaign(scenario, out, n_drops=2, jobs=1, engine=engine),
    ):  # fmt: skip
        with pytest.raises(
            ParameterError, match=r"^engine: expected one of python, compiled, auto"
        ):
            fly()
    assert not out.exists()
    assert drops.ENGINES == ("python", "compiled", "auto")
