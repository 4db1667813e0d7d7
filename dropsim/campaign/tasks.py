"""The worker task of a campaign: the rows of a chunk of drops, or of whole passes.

A module of its own, beside :mod:`dropsim.campaign.drops` (one drop) and
:mod:`dropsim.campaign.bundles` (the bundles of a pass), so that a worker unpickling its task
imports only what flying needs, and neither of those two imports the other's caller.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from dropsim.campaign.bundles import run_chunk_of_passes
from dropsim.campaign.drops import run_drop
from dropsim.scenario import Scenario
from dropsim.sim import FlightSetup, install_flight_setup

__all__ = ["run_chunk"]


def run_chunk(
    scenario: Scenario,
    root_seed: int,
    drop_ids: Sequence[int],
    setup: FlightSetup | None = None,
    engine: str = "auto",
) -> list[dict[str, Any]]:
    """Worker task: the rows of a chunk of drops, in the order given.

    Parameters
    ----------
    scenario : Scenario
        The campaign's scenario.
    root_seed : int
        The campaign's root seed.
    drop_ids : sequence of int
        The rows to fly (with bundles, every row of each pass they touch).
    setup : FlightSetup or None
        The campaign process's trims and MPC gains
        (:func:`dropsim.campaign.drops.campaign_setup`), installed first.
    engine : str
        The loop that flies each drop (:data:`dropsim.campaign.drops.ENGINES`); the rows do
        not depend on it.
    """
    if setup is not None:
        install_flight_setup(setup)
    if scenario.bundles is not None:  # rows are bundles: fly each pass once, in one task
        return run_chunk_of_passes(scenario, scenario.bundles, root_seed, drop_ids, engine=engine)
    return [run_drop(scenario, root_seed, int(i), engine=engine) for i in drop_ids]
