"""dropsim: Monte Carlo dispersion analysis of autonomous guided parafoil airdrops.

Implements the terminal guidance system of Slegers and Yakimenko, "Terminal guidance of
autonomous parafoils in high wind-to-airspeed ratios", Proc. IMechE G 225 (2011) 336-346,
closed on a 6-DoF parafoil-and-payload model with apparent mass.

The public Python API is what this package exports (:data:`__all__`): load a scenario, fly a
drop, run a campaign, read its impacts table, compute its dispersion statistics and error
budget. It is **provisional** while the version is 0.x: the scenario schema and the commands
are still growing, and names may change between minor versions. Every other module
(``dropsim.sim``, ``dropsim.campaign.runner``, ...) is internal and may change without notice.

Units are SI throughout (metres, seconds, radians, m/s), and every name that carries a
quantity says its unit (``miss_m``, ``impact_time_s``, ``wind_towards_rad``).

``import dropsim`` is deliberately light: it imports neither numpy nor pandas, matplotlib,
numba or scipy. Each public name is loaded on first use (PEP 562).

Examples
--------
>>> import dropsim
>>> result = dropsim.fly("scenarios/slegers2011_fig7.yaml", nominal=True)
>>> result.status
'landed'
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from dropsim import _numerics

_numerics.pin()  # before numpy is imported (a second line of defence: see dropsim._numerics)

from dropsim._version import __version__  # noqa: E402 (after the pin)

#: Public name -> the module that defines it (loaded on first access).
_PUBLIC: dict[str, str] = {
    # functions
    "load_scenario": "dropsim._api",
    "fly": "dropsim._api",
    "run_campaign": "dropsim._api",
    "read_impacts": "dropsim._api",
    "dispersion_stats": "dropsim._api",
    "error_budget": "dropsim._api",
    "trajectory_frame": "dropsim._api",
    "impact_columns": "dropsim._api",
    "plot_impacts": "dropsim._api",
    "summary_frame": "dropsim._api",
    # results and inputs
    "Impacts": "dropsim._api",
    "Scenario": "dropsim.scenario",
    "DropResult": "dropsim.sim",
    "PhaseEvent": "dropsim.sim",
    "Trajectory": "dropsim.trajectory",
    "PlanRecord": "dropsim.trajectory",
    "CampaignSummary": "dropsim.campaign.runner",
    "Progress": "dropsim.campaign.runner",
    "DispersionStats": "dropsim.summaries",
    "Ellipse": "dropsim.summaries",
    "RatioBin": "dropsim.summaries",
    "ErrorBudget": "dropsim.summaries",
    "BudgetRow": "dropsim.summaries",
    "ImpactsMetadata": "dropsim.io.impacts_table",
    # errors
    "ScenarioError": "dropsim.io.fields",
    "ResultsError": "dropsim.io.atomic",
    "CampaignError": "dropsim.campaign.runner",
    "CampaignInterrupted": "dropsim.campaign.runner",
}

__all__ = [
    "BudgetRow",
    "CampaignError",
    "CampaignInterrupted",
    "CampaignSummary",
    "DispersionStats",
    "DropResult",
    "Ellipse",
    "ErrorBudget",
    "Impacts",
    "ImpactsMetadata",
    "PhaseEvent",
    "PlanRecord",
    "Progress",
    "RatioBin",
    "ResultsError",
    "Scenario",
    "ScenarioError",
    "Trajectory",
    "__version__",
    "dispersion_stats",
    "error_budget",
    "fly",
    "impact_columns",
    "load_scenario",
    "plot_impacts",
    "read_impacts",
    "run_campaign",
    "summary_frame",
    "trajectory_frame",
]

if TYPE_CHECKING:  # for type checkers and IDEs; at run time the names load lazily
    from dropsim._api import (
        Impacts,
        dispersion_stats,
        error_budget,
        fly,
        impact_columns,
        load_scenario,
        plot_impacts,
        read_impacts,
        run_campaign,
        summary_frame,
        trajectory_frame,
    )
    from dropsim.campaign.runner import (
        CampaignError,
        CampaignInterrupted,
        CampaignSummary,
        Progress,
    )
    from dropsim.io.atomic import ResultsError
    from dropsim.io.fields import ScenarioError
    from dropsim.io.impacts_table import ImpactsMetadata
    from dropsim.scenario import Scenario
    from dropsim.sim import DropResult, PhaseEvent
    from dropsim.summaries import BudgetRow, DispersionStats, Ellipse, ErrorBudget, RatioBin
    from dropsim.trajectory import PlanRecord, Trajectory


def __getattr__(name: str) -> Any:
    module = _PUBLIC.get(name)
    if module is None:
        raise AttributeError(f"module 'dropsim' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later accesses skip this function
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_PUBLIC})
