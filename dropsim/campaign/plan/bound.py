"""The outer bound of a plan's search (:func:`kinematic_estimate`), the release heading at a
point, and the scenario a plan flies at a point."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from dropsim.campaign.plan.points import CALM_MPS, PlanError, PlanSettings
from dropsim.scenario import Scenario, forecast_wind_ned_mps, mean_wind_below_ned_mps

# -- the bound of the search ------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class KinematicEstimate:
    """The outer bound of a search: every release point from which the target is reachable.

    Attributes
    ----------
    descent_time_s : float
        ``h / Vv`` [s], ``h`` the altitude guided flight starts at.
    glide_reach_m : float
        Still-air reach ``Vh h / Vv`` [m].
    margin_m : float
        Maneuver margin: a half turn, ``pi r``, at the law's turn radius (the vehicle's
        smallest at full brake when the law has none) [m].
    drift_north_m, drift_east_m : float
        Drift of the forecast profile over the descent (its altitude mean times ``h / Vv``) [m].
    centre_north_m, centre_east_m : float
        Guided (and unguided with ``towards_target``): the release point whose still-air reach
        disc, carried by the drift, is centred on the target; unguided: the release point whose
        straight glide on its release heading lands on the target.
    radius_m : float
        Radius of the bound about the centre: ``glide_reach_m + margin_m + R`` (guided), or
        ``margin_m + R`` (unguided on a heading that does not depend on the point).
    """

    descent_time_s: float
    glide_reach_m: float
    margin_m: float
    drift_north_m: float
    drift_east_m: float
    centre_north_m: float
    centre_east_m: float
    radius_m: float


def release_heading_rad(scenario: Scenario, rule: str, north_m: float, east_m: float) -> float:
    """The release heading at a release point under a heading rule [rad].

    ``into_wind``: against the forecast wind at the release altitude (the aircraft's run-in
    into the wind); in calm air (< :data:`CALM_MPS`) towards the target. ``towards_target``:
    towards the target (the scenario's heading at the target itself). ``scenario``: the
    scenario's release heading.
    """
    nom = scenario.nominal
    if rule == "scenario":
        return nom.release_heading_rad
    if rule == "into_wind":
        wn, we = forecast_wind_ned_mps(nom.wind, nom.release_altitude_m)
        if math.hypot(wn, we) >= CALM_MPS:
            return math.atan2(-we, -wn)
    dn, de = nom.target_north_m - north_m, nom.target_east_m - east_m
    if math.hypot(dn, de) < 1e-9:
        return nom.release_heading_rad
    return math.atan2(de, dn)


def maneuver_margin_m(scenario: Scenario) -> float:
    """A half turn at the guidance law's ``turn_radius_m``, or at the vehicle's smallest turn
    radius at full brake for a law without one [m]."""
    radius = getattr(scenario.nominal.guidance, "turn_radius_m", None)
    if not isinstance(radius, float):
        from dropsim.truth.trim import steady_turn

        nom = scenario.nominal
        radius = float(steady_turn(nom.parafoil, nom.control.brake_limit).radius_m)
    return math.pi * radius


def kinematic_estimate(scenario: Scenario, settings: PlanSettings, mode: str) -> KinematicEstimate:
    """The outer bound of the region a plan searches (see the module's text).

    A glide at trim from the altitude ``h`` guided flight starts at lasts ``T = h / Vv`` and
    reaches at most ``Vh T`` in still air; the air carries the canopy by the forecast
    profile's mean below ``h`` times ``T``. With a deployment the glide starts where the canopy
    has opened: ``altitude_loss_m`` lower, thrown forward along the release heading and carried
    by the wind at the release (:class:`~dropsim.truth.deployment.Deployment`). The margin is
    added, so the bound holds every release point a drop can reach the target from.
    """
    nom = scenario.nominal
    deployment = nom.deployment
    h = nom.release_altitude_m - (deployment.altitude_loss_m if deployment is not None else 0.0)
    if not h > 0.0:
        raise PlanError(
            f"deployment.altitude_loss_m: the canopy opens at or below the ground "
            f"({nom.release_altitude_m:g} m release)"
        )
    vh, vv = scenario.trim_Vh_mps, scenario.trim_Vv_mps
    t = h / vv
    wn, we = mean_wind_below_ned_mps(nom.wind, h)
    dn, de = wn * t, we * t
    reach = vh * t
    margin = maneuver_margin_m(scenario)
    tn, te = nom.target_north_m, nom.target_east_m
    fn, fe = forecast_wind_ned_mps(nom.wind, nom.release_altitude_m)
    # a straight glide (unguided) on a heading that is the same everywhere lands on a
    # translate of the release point: its bound is a small disc; towards_target is not
    fixed_heading = mode == "unguided" and settings.heading != "towards_target"
    glide = reach if fixed_heading else 0.0
    # the release x whose opening and glide land on the target:
    # x + opening(heading(x)) + drift + glide u(heading(x)) = target (fixed point in x)
    cn, ce = tn - dn, te - de
    for _ in range(100):
        psi = release_heading_rad(scenario, settings.heading, cn, ce)
        on, oe = 0.0, 0.0
        if deployment is not None:
            on, oe, _ = deployment.displacement(psi, fn, fe, vh)
        new_n = tn - dn - on - glide * math.cos(psi)
        new_e = te - de - oe - glide * math.sin(psi)
        done = math.hypot(new_n - cn, new_e - ce) < 1e-6
        cn, ce = new_n, new_e
        if done:
            break
    radius = margin + _criterion_radius_m(scenario, settings) + (0.0 if fixed_heading else reach)
    return KinematicEstimate(
        descent_time_s=t,
        glide_reach_m=reach,
        margin_m=margin,
        drift_north_m=dn,
        drift_east_m=de,
        centre_north_m=cn,
        centre_east_m=ce,
        radius_m=radius,
    )


# -- scenarios the planner flies --------------------------------------------------------------


def check_plannable(scenario: Scenario) -> None:
    """Refuse a scenario a plan cannot move: a drop that starts at the turn initiation point.

    A truth that depends on the guidance law (the paper's ``wind.ramp_top: guidance_tip``) is
    not refused but anchored first (:func:`anchor_ramp`)."""
    if scenario.nominal.start != "release":
        raise PlanError("start: a plan moves the release; expected start: release, got tip")


def mode_scenario(scenario: Scenario, mode: str) -> Scenario:
    """The scenario a mode flies: as given (guided), or with the ``unguided`` law; one
    bundle a pass (a stick's LAR is its bundles' release points': the window places it)."""
    if scenario.bundles is not None:
        scenario = replace(scenario, bundles=None)
    if mode == "guided":
        return scenario
    return scenario.with_guidance_law("unguided")


def scenario_at(scenario: Scenario, north_m: float, east_m: float, heading_rad: float) -> Scenario:
    """The scenario with its nominal release moved to a point and heading (the release
    dispersion, an offset, is kept)."""
    nominal = replace(
        scenario.nominal,
        release_north_m=float(north_m),
        release_east_m=float(east_m),
        release_heading_rad=float(heading_rad),
    )
    return replace(scenario, nominal=nominal)


def point_key(mode: str, north_m: float, east_m: float) -> str:
    """Folder name of a release point (to the centimetre)."""
    return f"{mode}_n{north_m:+.2f}_e{east_m:+.2f}"


_NO_DROP_ZONE = "criterion: 'dz' plans for a drop zone; the scenario has no dz: section"


def check_criterion(scenario: Scenario, settings: PlanSettings) -> None:
    """Refuse ``criterion="dz"`` for a scenario without a drop zone."""
    if settings.criterion == "dz" and scenario.drop_zone is None:
        raise PlanError(_NO_DROP_ZONE)


def _criterion_radius_m(scenario: Scenario, settings: PlanSettings) -> float:
    """How far from the target a success may land: the radius, or the drop zone's farthest
    boundary point."""
    if settings.criterion == "radius":
        return settings.radius_m
    from dropsim.campaign.dz import reach_radius_m

    if scenario.drop_zone is None:
        raise PlanError(_NO_DROP_ZONE)
    nom = scenario.nominal
    return reach_radius_m(scenario.drop_zone, nom.target_north_m, nom.target_east_m)
