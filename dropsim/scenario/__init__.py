"""Scenarios: a nominal drop, its dispersions and the campaign settings, and the seeded
sampling of one deterministic :class:`~dropsim.sim.DropConfig` per drop.

A :class:`Scenario` is the "stochastic twin" of a drop: it holds the nominal configuration
and the distributions of the uncertain inputs, and :meth:`Scenario.sample` turns
``(root seed, drop index)`` into a plain :class:`~dropsim.sim.DropConfig` that the simulator
flies. A drop is a pure function of (scenario, root seed, drop index).

The package's modules, from the bottom up:

- :mod:`~dropsim.scenario.distributions`: ``Normal``, ``Uniform``, ``Fixed``,
  ``GaussMarkov`` and the registry by name;
- :mod:`~dropsim.scenario.seeds`: the named streams of a drop, their seed sequences, and
  the one bound of a root seed (:data:`MAX_ROOT_SEED`) and of a drop count
  (:data:`MAX_DROPS`);
- :mod:`~dropsim.scenario.winds`: the forecast and the mean wind below the release that a
  flight software starts from;
- :mod:`~dropsim.scenario.dispersions`: the registry of dispersed quantities
  (:data:`DISPERSED`) and :class:`Dispersions`;
- :mod:`~dropsim.scenario.inputs`: the files a scenario names, as read;
- :mod:`~dropsim.scenario.model`: :class:`Scenario`, :class:`CampaignSettings`,
  :class:`SampledDrop`.

Every public name of those modules is imported here: ``from dropsim.scenario import X``.

References
----------
Slegers & Yakimenko (2011), section 6 (the Monte Carlo case); Scientific Python SPEC 7
(``SeedSequence`` spawning).
"""

from dropsim.scenario.dispersions import (
    DISPERSED,
    DISPERSED_BY_FIELD,
    DISPERSION_GROUPS,
    DispersedQuantity,
    Dispersions,
)
from dropsim.scenario.distributions import (
    DISTRIBUTIONS,
    Distribution,
    Fixed,
    GaussMarkov,
    Normal,
    Uniform,
    distribution_by_name,
)
from dropsim.scenario.inputs import FromFiles, InputFile, input_files_digest
from dropsim.scenario.model import CampaignSettings, SampledDrop, Scenario
from dropsim.scenario.seeds import (
    MAX_DROPS,
    MAX_ROOT_SEED,
    MAX_ROOT_SEED_TEXT,
    STREAMS,
    seed_text,
    stream_seed,
)
from dropsim.scenario.winds import forecast_wind_ned_mps, mean_wind_below_ned_mps

__all__ = [
    "DISPERSED",
    "DISPERSED_BY_FIELD",
    "DISPERSION_GROUPS",
    "DISTRIBUTIONS",
    "MAX_DROPS",
    "MAX_ROOT_SEED",
    "MAX_ROOT_SEED_TEXT",
    "STREAMS",
    "CampaignSettings",
    "DispersedQuantity",
    "Dispersions",
    "Distribution",
    "Fixed",
    "FromFiles",
    "GaussMarkov",
    "InputFile",
    "Normal",
    "SampledDrop",
    "Scenario",
    "Uniform",
    "distribution_by_name",
    "forecast_wind_ned_mps",
    "input_files_digest",
    "mean_wind_below_ned_mps",
    "seed_text",
    "stream_seed",
]
