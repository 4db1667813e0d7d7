"""Where a campaign's impacts fell in its drop zone: p(inside the boundary), p(in each
hazard), p(in any hazard) and p(inside and clear of every hazard), each with its Wilson
score interval (:func:`dropsim.campaign.plan.wilson_interval`, the plan's).

Every proportion is over all the campaign's drops: a drop that did not land (timeout,
diverged, error) is inside nothing, so it counts against p(inside) and p(inside and clear),
and it is not counted in a hazard (the summary says how many did not land). The geometry is
:mod:`dropsim.io.dz_polygons`'s. See ``docs/guide/terrain-and-drop-zone.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from dropsim.campaign.plan.points import CI_LEVEL, wilson_interval
from dropsim.frames import ned_to_target
from dropsim.io.dz_polygons import (
    BOUNDARY_COLOUR,
    HAZARD_COLOUR,
    Area,
    DropZone,
    DropZoneOutcome,
)

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from dropsim.scenario import Scenario

    FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class AreaProbability:
    """The share of drops that fell in an area, with its Wilson interval.

    Attributes
    ----------
    label : str
        What the area is (``inside the boundary``, ``in hazard <file>``, ...).
    count, drops : int
        Drops in the area, and all the campaign's drops.
    low, high : float
        The Wilson score interval at ``CI_LEVEL`` (95 %).
    """

    label: str
    count: int
    drops: int
    low: float
    high: float

    @property
    def p(self) -> float:
        """The proportion (NaN for no drops)."""
        return self.count / self.drops if self.drops else float("nan")

    def line(self) -> str:
        """One line: ``p(<label>) = 0.930 (95 % CI 0.886-0.958; 186 of 200 drops)``."""
        return (
            f"p({self.label}) = {self.p:.3f} ({CI_LEVEL:.0%} CI {self.low:.3f}-{self.high:.3f}; "
            f"{self.count} of {self.drops} drops)"
        )


def _probability(label: str, hits: np.ndarray) -> AreaProbability:
    count, drops = int(np.sum(hits)), int(hits.size)
    low, high = wilson_interval(count, drops)
    return AreaProbability(label=label, count=count, drops=drops, low=low, high=high)


@dataclass(frozen=True)
class DropZoneSummary:
    """A campaign's impacts against its drop zone.

    Attributes
    ----------
    drops, landed : int
        All drops, and those that landed.
    inside : AreaProbability
        Inside the boundary (or on its edge).
    hazards : tuple of AreaProbability
        In each hazard (or on its edge), in the scenario's order.
    any_hazard : AreaProbability
        In at least one hazard.
    good : AreaProbability
        Inside the boundary and clear of every hazard (``dropsim plan --criterion dz``).
    """

    drops: int
    landed: int
    inside: AreaProbability
    hazards: tuple[AreaProbability, ...]
    any_hazard: AreaProbability
    good: AreaProbability

    def lines(self) -> list[str]:
        """The summary, one line per proportion."""
        out = [self.inside.line(), *(h.line() for h in self.hazards)]
        if self.hazards:
            out += [self.any_hazard.line(), self.good.line()]
        if self.landed < self.drops:
            out.append(
                f"({self.drops - self.landed} of {self.drops} drops did not land: inside nothing)"
            )
        return out


def drop_zone_outcome(zone: DropZone, impacts: pd.DataFrame) -> DropZoneOutcome:
    """Per drop of an impacts table: inside the boundary, in each hazard (a drop that did
    not land: in nothing)."""
    landed = impacts["status"].to_numpy(dtype=str) == "landed"
    north = np.where(landed, impacts["impact_north_m"].to_numpy(dtype=float), np.nan)
    east = np.where(landed, impacts["impact_east_m"].to_numpy(dtype=float), np.nan)
    return zone.outcome(north, east)


def drop_zone_summary(
    zone: DropZone, impacts: pd.DataFrame, hazard_names: Sequence[str] | None = None
) -> DropZoneSummary:
    """The proportions of a campaign's drops inside the boundary and in the hazards.

    Parameters
    ----------
    zone : DropZone
    impacts : pandas.DataFrame
        An impacts table (``status``, ``impact_north_m``, ``impact_east_m``).
    hazard_names : sequence of str, optional
        How to name the hazards (default: their files' names).
    """
    outcome = drop_zone_outcome(zone, impacts)
    names = list(hazard_names) if hazard_names is not None else [h.name for h in zone.hazards]
    return DropZoneSummary(
        drops=len(impacts),
        landed=int(np.sum(impacts["status"].to_numpy(dtype=str) == "landed")),
        inside=_probability("inside the boundary", outcome.inside),
        hazards=tuple(
            _probability(f"in hazard {n}", h) for n, h in zip(names, outcome.in_hazard, strict=True)
        ),
        any_hazard=_probability("in any hazard", outcome.in_any_hazard),
        good=_probability("inside and clear of every hazard", outcome.good),
    )


# -- the plan's criteria ------------------------------------------------------------------------

#: What a plan counts as a success: within the radius of the target, or inside the drop
#: zone's boundary and clear of every hazard.
CRITERIA = ("radius", "dz")


def successes(zone: DropZone | None, impacts: pd.DataFrame, criterion: str, radius_m: float) -> int:
    """The drops of an impacts table that meet a plan's criterion (a drop that did not land
    meets none).

    Parameters
    ----------
    zone : DropZone or None
        The scenario's drop zone (needed for ``criterion="dz"``).
    impacts : pandas.DataFrame
    criterion : {"radius", "dz"}
    radius_m : float
        The required radius about the target [m] (``criterion="radius"``).
    """
    if criterion == "dz":
        if zone is None:
            raise ValueError("criterion: 'dz' needs the scenario's drop zone (dz: boundary)")
        return int(np.sum(drop_zone_outcome(zone, impacts).good))
    landed = impacts["status"].to_numpy(dtype=str) == "landed"
    return int(np.sum(landed & (impacts["miss_m"].to_numpy(dtype=float) <= radius_m)))


def reach_radius_m(zone: DropZone, target_north_m: float, target_east_m: float) -> float:
    """The farthest point of the boundary from the target [m]: the radius a plan for the
    drop zone adds to its search's bound where a plan for a radius adds that radius."""
    rings = zone.boundary.rings_ned
    return max(
        float(np.max(np.hypot(r[:, 0] - target_north_m, r[:, 1] - target_east_m))) for r in rings
    )


# -- a campaign's drop zone, as its folder records it ---------------------------------------------


def names_drop_zone(scenario_text: str) -> bool:
    """Whether a table's stored scenario has a ``dz:`` section (without building it)."""
    from dropsim.io.safe_yaml import YamlFileError, parse_yaml
    from dropsim.io.scenario_identity import resolved_part

    part = resolved_part(scenario_text)
    if part is None:
        return False
    try:
        data = parse_yaml(part)
    except YamlFileError:
        return False  # the scenario's own reader says what is wrong, where it is read
    return isinstance(data, dict) and "dz" in data


def stored_drop_zone(results: Path, scenario_text: str) -> DropZone | None:
    """The drop zone of a campaign's stored scenario, read from the copies its folder keeps
    of the polygon files (``None`` when it has no ``dz:`` section).

    Raises
    ------
    dropsim.io.fields.ScenarioError, dropsim.io.atomic.ResultsError
        The stored scenario or its copies cannot be read (one line).
    """
    sc = stored_zone_scenario(results, scenario_text)
    return None if sc is None else sc.drop_zone


def stored_zone_scenario(results: Path, scenario_text: str) -> Scenario | None:
    """A campaign's stored scenario when it has a drop zone, built from the copies its
    folder keeps of its input files (``None`` when it has no ``dz:`` section).

    Raises
    ------
    dropsim.io.fields.ScenarioError, dropsim.io.atomic.ResultsError
        The stored scenario or its copies cannot be read (one line).
    """
    if not names_drop_zone(scenario_text):
        return None
    from dropsim.io.campaign_folder import read_input_copies
    from dropsim.io.scenario_identity import scenario_from_stored_text

    path = Path(results)
    copies = read_input_copies(path if path.is_dir() else path.parent)
    return scenario_from_stored_text(scenario_text, str(results), copies=copies)


def target_frame_zone(
    zone: DropZone, target_north_m: float, target_east_m: float, wind_towards_rad: float
) -> tuple[list[FloatArray], list[tuple[str, list[FloatArray]]]]:
    """A drop zone's rings in the assumed-wind target frame (:func:`dropsim.frames.ned_to_target`),
    each of shape (k, 2), (down range, cross range) [m], as :func:`dropsim.plots.cep_plot`
    draws them: the boundary's, and each hazard's labelled ``hazard <file>``."""

    def rings(area: Area) -> list[FloatArray]:
        out: list[FloatArray] = []
        for ring in area.rings_ned:
            x, y = ned_to_target(ring[:, 0], ring[:, 1], target_north_m, target_east_m,
                                 wind_towards_rad)  # fmt: skip
            out.append(np.column_stack([x, y]))
        return out

    return rings(zone.boundary), [(f"hazard {h.name}", rings(h)) for h in zone.hazards]


# -- maps ------------------------------------------------------------------------------------------


def _rings(area: Area, colour: str, kind: str, properties: dict[str, Any]) -> list[Any]:
    from dropsim.io.maps import MapRing

    return [
        MapRing(
            name=area.name,
            north_m=ring[:, 0],
            east_m=ring[:, 1],
            colour=colour,
            kind=kind,
            properties=properties,
        )
        for ring in area.rings_ned
    ]


def with_drop_zone_layer(layers: Any, zone: DropZone, summary: DropZoneSummary) -> Any:
    """A campaign's map (:class:`dropsim.io.maps.MapLayers`) with a ``drop zone`` folder: the
    boundary and each hazard as outlines, each with its proportion and interval."""

    def props(pr: AreaProbability) -> dict[str, Any]:
        return {
            "p": pr.p,
            "ci_low": pr.low,
            "ci_high": pr.high,
            "drops": pr.drops,
            "line": pr.line(),
        }

    items = _rings(zone.boundary, BOUNDARY_COLOUR, "dz_boundary", props(summary.inside))
    for area, pr in zip(zone.hazards, summary.hazards, strict=True):
        items += _rings(area, HAZARD_COLOUR, "dz_hazard", props(pr))
    return replace(layers, folders=(*layers.folders, ("drop zone", tuple(items))))
