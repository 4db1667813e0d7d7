"""The compiled drop (dropsim.drop_kernel) against the Python loop: the same rows, events and
sensor stream, bit for bit, for every shipped scenario and built-in law.

numba compiles without fast-math, so a twin written operation for operation as its Python
source gives the same IEEE results; these tests insist on it (no tolerance) on the
scenarios a user starts from (the paper's, the own drop's sheared sounding, the Toglia
paraglider, the 1,555 kg cargo canopy, a terrain and drop zone, a run-in with bundles, winds
above the airspeed) and on each built-in law. A law edited in Python without its twin fails
here; so does a twin whose source, run by the interpreter (``NUMBA_DISABLE_JIT=1``), does not
give what its compiled build gives.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import subprocess
import sys
from typing import Any

import numpy as np
import pandas as pd
import pytest
from _support import ROOT

from dropsim.campaign.runner import run_campaign
from dropsim.errors import ParameterError
from dropsim.gnc.guidance import resolve_law
from dropsim.io.impacts_table import read_impacts
from dropsim.io.scenario_reader import load_scenario
from dropsim.sim import DropConfig, DropResult, simulate_drop

#: The shipped scenarios of one campaign each (the sweeps are grids of these).
SCENARIOS = sorted(
    p.name
    for p in (ROOT / "scenarios").glob("*.yaml")
    if p.name not in {"law_options_sweep.yaml", "slegers2011_sweep.yaml"}
)
#: Drops flown both ways per scenario: each its own winds, errors and release.
N_DROPS = 3


def _flown(config: DropConfig, seed_rng: Any, engine: str) -> tuple[DropResult, Any]:
    rng = np.random.Generator(type(seed_rng.bit_generator)())
    rng.bit_generator.state = seed_rng.bit_generator.state
    return simulate_drop(config, rng, engine=engine), rng.bit_generator.state  # type: ignore[arg-type]


def _same(a: DropResult, b: DropResult) -> list[str]:
    """The fields in which two results differ (NaN equal to NaN, floats by their bits)."""
    ra, rb = a.as_row(), b.as_row()
    differ = [
        k
        for k in ra
        if not (
            ra[k] == rb[k] or (isinstance(ra[k], float) and math.isnan(ra[k]) and math.isnan(rb[k]))  # type: ignore[arg-type]
        )
    ]
    if a.events != b.events:
        differ.append("events")
    return differ


def _assert_both_ways(config: DropConfig, rng: Any) -> DropResult:
    python, python_stream = _flown(config, rng, "python")
    compiled, compiled_stream = _flown(config, rng, "compiled")
    assert _same(python, compiled) == [], (python.as_row(), compiled.as_row())
    assert python_stream == compiled_stream  # the sensor stream ends in the same place
    return python


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_shipped_scenario_flies_the_same_tables_both_ways(name: str, tmp_path) -> None:
    """The scenario's first drops as a campaign (bundles, terrain and drop-zone columns
    included), flown by each engine in one process: the impacts tables are equal with
    ``check_exact`` (every float to the bit), and their metadata too."""
    scenario = load_scenario(ROOT / "scenarios" / name)
    tables = {}
    for engine in ("python", "compiled"):
        run_campaign(
            scenario, n_drops=N_DROPS, root_seed=scenario.campaign.root_seed, jobs=1,
            out_dir=tmp_path / engine, engine=engine,
        )  # fmt: skip
        tables[engine] = read_impacts(tmp_path / engine / "impacts.parquet")
    python, compiled = tables["python"], tables["compiled"]
    assert len(python[0]) >= N_DROPS
    pd.testing.assert_frame_equal(python[0], compiled[0], check_exact=True)
    assert python[1] == compiled[1]


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_shipped_scenario_leaves_the_sensor_stream_in_the_same_place(name: str) -> None:
    """Drop by drop, the result and where the drop's sensor stream ends are the same."""
    scenario = load_scenario(ROOT / "scenarios" / name)
    for index in range(N_DROPS):
        drop = scenario.sample(scenario.campaign.root_seed, index)
        _assert_both_ways(drop.config, drop.rng)


@pytest.mark.parametrize("law", ["unguided", "spiral", "constant_rate_turn", "slegers2011"])
def test_every_built_in_law_flies_the_same_both_ways(law: str) -> None:
    scenario = load_scenario(ROOT / "scenarios" / "own_drop_1500m.yaml")
    resolved = resolve_law(law)
    for index in range(N_DROPS):
        drop = scenario.sample(scenario.campaign.root_seed, index)
        config = dataclasses.replace(
            drop.config, guidance_law=law, law=resolved, guidance=resolved.cls.Params()
        )
        _assert_both_ways(config, drop.rng)


def test_a_law_without_a_twin_is_flown_in_python_or_refused() -> None:
    """``auto`` flies a plug-in law in Python; ``compiled`` refuses it in one line."""
    scenario = load_scenario(ROOT / "scenarios" / "slegers2011_montecarlo.yaml")
    drop = scenario.sample(scenario.campaign.root_seed, 0)
    law = resolve_law("_support.plugin_law:HoldHeading")
    config = dataclasses.replace(
        drop.config, guidance_law=law.name, law=law, guidance=law.cls.Params()
    )
    auto, _ = _flown(config, drop.rng, "auto")
    python, _ = _flown(config, drop.rng, "python")
    assert _same(auto, python) == []
    with pytest.raises(ParameterError, match="engine"):
        _flown(config, drop.rng, "compiled")


def test_an_unknown_engine_is_refused() -> None:
    scenario = load_scenario(ROOT / "scenarios" / "slegers2011_montecarlo.yaml")
    drop = scenario.sample(scenario.campaign.root_seed, 0)
    with pytest.raises(ParameterError, match="engine"):
        _flown(drop.config, drop.rng, "fortran")


_INTERPRETED = """
import json, sys
import numpy as np
from dropsim.io.impacts_table import read_impacts
from dropsim.io.scenario_reader import load_scenario
from dropsim.sim import simulate_drop
scenario = load_scenario(sys.argv[1])
rows = []
for index in range(int(sys.argv[2])):
    drop = scenario.sample(scenario.campaign.root_seed, index)
    result = simulate_drop(drop.config, drop.rng, engine="compiled")
    row = result.as_row()
    rows.append({k: (v if isinstance(v, str) else float(v).hex()) for k, v in row.items()})
print(json.dumps(rows))
"""


@pytest.mark.slow
def test_the_compiled_drop_is_its_source_interpreted(tmp_path) -> None:
    """The whole compiled drop run by the interpreter (``NUMBA_DISABLE_JIT=1``: every twin,
    the navigator's step and the plant as plain Python) gives the compiled build's rows."""
    script = tmp_path / "fly.py"
    script.write_text(_INTERPRETED)
    scenario = str(ROOT / "scenarios" / "slegers2011_montecarlo.yaml")

    def run(jit: bool) -> list[dict[str, str]]:
        env = dict(os.environ)
        if not jit:
            env["NUMBA_DISABLE_JIT"] = "1"
        done = subprocess.run(
            [sys.executable, str(script), scenario, "2"],
            env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
        rows: list[dict[str, str]] = json.loads(done.stdout)
        return rows

    compiled, interpreted = run(True), run(False)
    assert len(compiled) == 2
    assert compiled == interpreted
