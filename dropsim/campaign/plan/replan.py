"""A re-plan after a new wind: the old plan's region as the new search's prior."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dropsim.campaign.plan.lattice import Lattice, points_in_ring
from dropsim.campaign.plan.points import FloatArray, PlanError, PointResult
from dropsim.campaign.plan.search import Prior

# -- a re-plan after a new wind ----------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class WindUpdate:
    """A re-plan: the old plan's folder, and the file of the new wind (named in the new plan).

    The scenario given to :func:`plan_release` is the one with the new wind
    (:func:`dropsim.io.scenario_yaml.scenario_with_wind`); the old plan must be of the same
    scenario with its old wind (the command checks it) and of the same resolution."""

    from_dir: Path
    wind_file: Path


@dataclass(frozen=True, kw_only=True)
class UpdateReport:
    """What a re-plan says about the guided CARP.

    Attributes
    ----------
    old_carp : dict or None
        The old plan's guided CARP (its ``plan.json`` entry), None if its LAR was empty.
    old_carp_now : PointResult or None
        That point flown under the new wind.
    distance_m : float
        From the old CARP to the new one [m] (NaN when either is missing).
    """

    old_carp: dict[str, Any] | None
    old_carp_now: PointResult | None
    distance_m: float


def prior_from_plan(
    region_doc: dict[str, Any], lattice: Lattice, shift_north_m: float, shift_east_m: float
) -> FloatArray:
    """1 at the lattice nodes inside an old plan's region moved by a shift [m], 0 elsewhere."""
    north, east = lattice.grids()
    north, east = north - shift_north_m, east - shift_east_m
    out = np.zeros(north.shape, dtype=bool)
    for poly in region_doc.get("polygons") or []:
        part = points_in_ring(north, east, poly["north_m"], poly["east_m"])
        for hole in poly.get("holes") or []:
            part &= ~points_in_ring(north, east, hole["north_m"], hole["east_m"])
        out |= part
    return out.astype(float)


def array_prior(values: FloatArray) -> Prior:
    """A prior from its values on a lattice (``[i + half, j + half]``)."""
    half = (values.shape[0] - 1) // 2

    def prior(i: int, j: int) -> float:
        return float(values[i + half, j + half])

    return prior


def lattice_of(doc: dict[str, Any], path: Path) -> Lattice:
    try:
        return Lattice(
            **{k: doc[k] for k in ("origin_north_m", "origin_east_m", "step_m", "half", "coarse")}
        )
    except (KeyError, TypeError) as exc:
        raise PlanError(f"{path}: a region without its lattice ({exc})") from None
