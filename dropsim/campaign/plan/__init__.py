"""Release planning: the launch acceptability region (LAR) and the computed air release point.

For a scenario (its vehicle, target, forecast wind, sensors and dispersions), the LAR at a
required radius R and probability P is the set of release points, at the scenario's release
altitude, from which the drop lands within R of the target with probability at least P. Its
best point is the computed air release point (CARP). docs/guide/plan.md describes the method;
in short:

* Every release point is a campaign of up to M drops of the scenario with the nominal release
  moved there (the release's own dispersion kept as offsets), flown by
  :func:`dropsim.campaign.runner.run_campaign` in its own folder ``OUT/points/<key>/``, with
  the same root seed at every point: drop k of every point meets the same wind, release
  offsets and sensor errors (common random numbers).
* p(x) is the fraction of a point's drops that landed within R (a drop that did not land counts
  as a miss); its interval is the Wilson score interval at :data:`CI_LEVEL`. A point is flown
  in stages of :func:`stages` drops and stops as soon as its interval lies wholly above or
  below P (sequential testing): a point where p is clearly 0 costs the first stage only.
* The search covers everything reachable (:func:`kinematic_estimate`): a disc about the
  release point whose still-air glide is centred on the target after the forecast's drift,
  its radius the still-air glide reach plus a maneuver margin plus R. A lattice of step
  ``resolution_m`` covers the disc; its coarse grid (every ``2^k``-th node, about
  :data:`COARSE_CELLS` cells across the disc) is flown first, then every cell whose corners
  disagree (p >= P at some, not at others), or whose corners all fail but one's interval
  reaches P, is split in four, down to cells of ``resolution_m``
  (:class:`~dropsim.campaign.plan.search.Search`). Regions (and holes) that hold a disc of
  diameter sqrt(2) times the coarse spacing hold a coarse node and are found, however many.
* Each lattice node's decision is its p (flown) or the bilinear interpolation of its cell's
  corners (a cell not split: its corners agree); the LAR is the union of the lattice squares
  of the nodes with p >= P, its area their number times ``resolution_m^2``, its boundary the
  outline of those squares (:func:`outline_rings`). The CARP is the flown point with the
  highest p, ties to the one farthest inside.
* A plan stops at ``max_drops`` drops a mode: it then says how much of the bound it explored
  and gives no "empty" answer (:attr:`Region.stop_reason`).

The same plan flown with the ``unguided`` law (no control: the canopy glides on its release
heading) gives the unguided footprint. :func:`plan_release` with ``update`` re-plans a finished
plan after a new wind (:class:`WindUpdate`): its prior is the old region moved with the
bound; it flies the old CARP and the corners of the coarse cells that hold the moved old
boundary or lie within the drift-change bound of it first, keeps the old decisions in every
cell whose flown corners agree with them, and refines only where a decision changed
(:func:`~dropsim.campaign.plan.replan.replan_search`).
"""

from dropsim.campaign.plan.bound import (
    KinematicEstimate,
    check_plannable,
    kinematic_estimate,
    maneuver_margin_m,
    mode_scenario,
    point_key,
    release_heading_rad,
    scenario_at,
)
from dropsim.campaign.plan.files import (
    carp_check_line,
    carp_scenario,
    plan_rows,
    plan_summary,
    points_digest,
    read_plan,
    read_plan_of,
    write_plan,
)
from dropsim.campaign.plan.fly import RampAnchor, anchor_ramp
from dropsim.campaign.plan.lattice import (
    Lattice,
    outline_rings,
    plan_lattice,
    points_in_ring,
    reachable_mask,
    region_polygons,
)
from dropsim.campaign.plan.planner import plan_release
from dropsim.campaign.plan.points import (
    ANCHOR,
    CALM_MPS,
    CI_LEVEL,
    COARSE_CELLS,
    DEFAULT_MAX_DROPS,
    DEFAULT_RESOLUTION_M,
    FIRST_STAGE_DROPS,
    HEADING_RULES,
    MAX_DROPS_PER_POINT,
    MAX_LATTICE_NODES,
    MODES,
    PLAN_VERSION,
    POINTS,
    SETTINGS,
    STOP_REASONS,
    SUMMARY,
    TABLE,
    PlanError,
    PlanSettings,
    PointResult,
    decided,
    stages,
    wilson_interval,
)
from dropsim.campaign.plan.region import PlanResult, Region, wind_axis_rad
from dropsim.campaign.plan.replan import UpdateReport, WindUpdate

__all__ = [
    "ANCHOR",
    "CALM_MPS",
    "CI_LEVEL",
    "COARSE_CELLS",
    "DEFAULT_MAX_DROPS",
    "DEFAULT_RESOLUTION_M",
    "FIRST_STAGE_DROPS",
    "HEADING_RULES",
    "MAX_DROPS_PER_POINT",
    "MAX_LATTICE_NODES",
    "MODES",
    "PLAN_VERSION",
    "POINTS",
    "SETTINGS",
    "STOP_REASONS",
    "SUMMARY",
    "TABLE",
    "KinematicEstimate",
    "Lattice",
    "PlanError",
    "PlanResult",
    "PlanSettings",
    "PointResult",
    "RampAnchor",
    "Region",
    "UpdateReport",
    "WindUpdate",
    "anchor_ramp",
    "carp_check_line",
    "carp_scenario",
    "check_plannable",
    "decided",
    "kinematic_estimate",
    "maneuver_margin_m",
    "mode_scenario",
    "outline_rings",
    "plan_lattice",
    "plan_release",
    "plan_rows",
    "plan_summary",
    "point_key",
    "points_digest",
    "points_in_ring",
    "reachable_mask",
    "read_plan",
    "read_plan_of",
    "region_polygons",
    "release_heading_rad",
    "scenario_at",
    "stages",
    "wilson_interval",
    "wind_axis_rad",
    "write_plan",
]
