"""Acceptance: the paper's section 6 Monte Carlo, run as `dropsim run` runs it.

Slegers & Yakimenko (2011) section 6 and Fig. 9: 100 drops, CEP = 16.8 m. The band asserted
here, 12-22 m, is a chosen acceptance bound (docs/validation/tolerances.md#monte-carlo-cep-band),
about four standard errors either side of 16.8 m: the sampling error of a 100-drop CEP alone
is about 7 % (1-sigma), and our plant trims at 6.6 / 3.5 m/s where the paper quotes
6.82 / 3.05 m/s (docs/model/plant.md#recalibrated-variant), which changes the wind-to-airspeed
ratios and the time under the ground-wind ramp.
docs/validation/montecarlo.md#why-it-differs-from-168-m
explains where our number sits and why, from an error budget; the value-for-value comparison
with the committed table is what catches a change of behaviour.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest

from dropsim.campaign.runner import run_campaign
from dropsim.io.impacts_table import read_impacts
from dropsim.io.scenario_reader import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
REFERENCE = ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet"


@pytest.mark.acceptance
def test_paper_monte_carlo_cep_and_committed_reference(tmp_path: Path) -> None:
    scenario = load_scenario(SCENARIO)
    assert scenario.campaign.n_drops == 100
    summary = run_campaign(
        scenario,
        n_drops=scenario.campaign.n_drops,
        root_seed=scenario.campaign.root_seed,
        jobs=2,
        out_dir=tmp_path,
    )
    stats = summary.stats
    assert stats.n_landed + summary.n_failed == 100
    assert summary.n_failed <= 2  # a failed drop is a row; more than two would be a defect
    assert 12.0 <= stats.cep_m <= 22.0, f"CEP {stats.cep_m:.2f} m outside 12-22 m"
    # The table committed under results/ is exactly what this code produces from a clean
    # checkout (same seed, same results), so the README's figures cannot go stale.
    # It is compared in the reference environment (constraints.txt, which CI installs); a
    # difference elsewhere is first a difference of versions, which both tables record.
    fresh, meta = read_impacts(tmp_path / "impacts.parquet")
    reference, ref_meta = read_impacts(REFERENCE)
    assert ref_meta.root_seed == meta.root_seed
    versions = (
        "python_version", "numpy_version", "scipy_version", "numba_version", "numerics_pin",
        "libm", "numba_target",
    )  # fmt: skip
    env = {k: (getattr(ref_meta, k), getattr(meta, k)) for k in versions}
    assert all(committed for committed, _ in env.values()), "results/ records no versions"
    try:
        pd.testing.assert_frame_equal(fresh, reference, check_exact=True)
    except AssertionError as exc:
        differs = {k: v for k, v in env.items() if v[0] != v[1]}
        raise AssertionError(
            f"{exc}\n(committed, this run) versions that differ: {differs}"
        ) from None
