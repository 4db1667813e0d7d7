"""Warnings for scenarios that are legal but probably wrong.

:func:`check_scenario` runs a few quick checks on a valid :class:`~dropsim.scenario.Scenario`
and returns one :class:`ScenarioWarning` per finding, naming the scenario file's key in the
file's own terms. The commands that read a scenario (``validate``, ``run``, ``fly``,
``budget``) print them on stderr, one line each; with ``--strict`` they are errors (exit 2).
See ``docs/reference/plausibility.md``.

The checks:

* a prior wind or an assumed wind direction more than :data:`MAX_DIRECTION_ERROR_DEG` from
  the mean wind below the release (the flight software would lay its pattern out across or
  against the wind);
* a release outside the reach of the vehicle in the mean wind: gliding at its trim from the
  release for ``t = h / Vv`` it can land anywhere in a disc of radius ``Vh t`` about
  ``release + W t``, with ``W`` the mean wind below the release; a target outside that disc
  cannot be reached by any guidance;
* a guidance geometry that does not fit the release: one circuit of the energy-management
  box (two legs of ``cycle_distance_m`` and two half turns of radius ``turn_radius_m``)
  longer than the still-air glide from the release, ``Vh h / Vv``; a turn radius below the
  smallest radius the vehicle flies at full asymmetric brake (its steady turn at
  ``control.brake_limit``);
* a dispersion of zero width (a normal with ``std: 0``, a uniform with ``low == high``):
  it draws nothing; a number or ``{distribution: fixed}`` says so;
* the vehicle's own warnings, as ``dropsim trim`` prints them (neutral or unstable roll, a
  glide ratio outside 1-6, a steady turn at delta_a/d 0.25, 0.5 or 1 pulling more than 1 g
  or diverging), and those of its file (:attr:`Scenario.vehicle_warnings`);
* a scenario ``atmosphere`` with a vehicle whose ``air_density_kgpm3`` is not 1.225: the
  plant flies the atmosphere (the vehicle's density is only that of ``dropsim trim``);
* a ``profile`` atmosphere whose density differs from the standard atmosphere's at the same
  altitude by more than :data:`MAX_DENSITY_DEVIATION` (a hot or cold day moves it by about
  10 %; more is usually a wrong unit or column).

:func:`nominal_drop_warnings` flies the nominal drop (a few seconds of CPU; ``validate`` and
``fly`` do, ``run`` and ``budget`` do not) and warns when, with a law that flies the paper's
pattern, its turn initiation point is below the altitude its final turn needs
(``Vv pi R / Vh`` at trim: no approach is left), when energy management never ends, or when
it does not land within :data:`MAX_NOMINAL_MISS_M` of the target.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from dropsim.frames import wrap_angle
from dropsim.scenario import Fixed, Scenario, mean_wind_below_ned_mps
from dropsim.sim import DropResult, simulate_drop
from dropsim.truth.atmosphere import isa_density_kgpm3
from dropsim.truth.parafoil import ParafoilParams
from dropsim.truth.trim import (
    SteadyTurn,
    TrimError,
    steady_turn,
    trim,
    vehicle_warnings,
)

__all__ = [
    "MAX_DENSITY_DEVIATION",
    "MAX_DIRECTION_ERROR_DEG",
    "MAX_NOMINAL_MISS_M",
    "ScenarioWarning",
    "check_scenario",
    "nominal_drop_warnings",
]

#: Largest angle between a prior or assumed wind direction and the mean wind [deg].
MAX_DIRECTION_ERROR_DEG = 45.0
#: Largest relative difference of a profile atmosphere's density from the ISA's at the same
#: altitude before a warning: ISA + 30 K or - 30 K moves the density by about 10-12 %.
MAX_DENSITY_DEVIATION = 0.15
#: Largest miss of the nominal drop before a warning [m]: twice the paper's 1,000-drop CEP
#: (about 14 m, docs/validation/montecarlo.md), so that a nominal drop, free of every
#: dispersion, that misses by more is a pattern that does not fit the drop, not bad luck.
MAX_NOMINAL_MISS_M = 30.0
#: Below this mean wind speed its direction is not compared [m/s].
_CALM_MPS = 1.0


@dataclass(frozen=True, kw_only=True)
class ScenarioWarning:
    """One finding: the dotted key of the scenario file and what is probably wrong.

    ``str(warning)`` is one line, ``<key>: <message>``.

    Attributes
    ----------
    key : str
        The dotted key of the scenario file the finding is about.
    message : str
        What is probably wrong, one line.
    """

    key: str
    message: str

    def __str__(self) -> str:
        return f"{self.key}: {self.message}"


def _deg(rad: float) -> float:
    return math.degrees(float(wrap_angle(rad))) % 360.0


#: The asymmetric deflections of the steady turns checked (those ``dropsim trim`` prints).
VEHICLE_TURNS = (0.25, 0.5, 1.0)


@functools.lru_cache(maxsize=32)
def _steady_turn(parafoil: ParafoilParams, brake: float) -> SteadyTurn | TrimError:
    """The vehicle's steady turn at ``brake``, or why it has none (a turn that diverges)."""
    try:
        return steady_turn(parafoil, brake)
    except TrimError as exc:
        return exc


@functools.lru_cache(maxsize=8)
def _vehicle_findings(parafoil: ParafoilParams) -> tuple[str, ...]:
    turns = [_steady_turn(parafoil, da) for da in VEHICLE_TURNS]
    for t in turns:
        if isinstance(t, TrimError):  # a turn that diverges: the scenario may still fly straight
            return (str(t),)
    steady = tuple(t for t in turns if isinstance(t, SteadyTurn))
    return tuple(vehicle_warnings(parafoil, trim(parafoil), steady))


def _smallest_radius_m(parafoil: ParafoilParams, brake: float) -> float:
    turn = _steady_turn(parafoil, brake)
    # no steady turn: reported with the vehicle's findings
    return turn.radius_m if isinstance(turn, SteadyTurn) else 0.0


def check_scenario(scenario: Scenario) -> list[ScenarioWarning]:
    """The plausibility warnings of a scenario (empty: nothing looks wrong).

    Parameters
    ----------
    scenario : Scenario

    Returns
    -------
    list of ScenarioWarning
        In the order of the checks in the module's description.
    """
    out: list[ScenarioWarning] = []
    nom = scenario.nominal
    h = nom.release_altitude_m
    vh, vv = scenario.trim_Vh_mps, scenario.trim_Vv_mps
    wn, we = mean_wind_below_ned_mps(nom.wind, h)
    w = math.hypot(wn, we)
    mean_towards = math.atan2(we, wn)

    def direction(key: str, towards_rad: float, what: str) -> None:
        off = abs(float(wrap_angle(towards_rad - mean_towards)))
        if w >= _CALM_MPS and math.degrees(off) > MAX_DIRECTION_ERROR_DEG:
            out.append(
                ScenarioWarning(
                    key=key,
                    message=(
                        f"{what} blows towards {_deg(towards_rad):.0f} deg (from "
                        f"{_deg(towards_rad + math.pi):.0f}), {math.degrees(off):.0f} deg off "
                        f"the mean wind below the release ({w:.1f} m/s towards "
                        f"{_deg(mean_towards):.0f} deg, from {_deg(mean_towards + math.pi):.0f}); "
                        f"expected within {MAX_DIRECTION_ERROR_DEG:g} deg (is a from/towards "
                        "convention swapped?)"
                    ),
                )
            )

    prior = nom.prior_wind_ned_mps
    if prior is not None and not scenario.prior_wind_from_truth and math.hypot(*prior) > 0.0:
        direction("prior.wind", math.atan2(prior[1], prior[0]), "the prior wind")
    direction("guidance.assumed_wind_towards_deg", nom.assumed_wind_towards_rad, "the assumed wind")

    t = h / vv
    cn = nom.release_north_m + wn * t
    ce = nom.release_east_m + we * t
    gap = math.hypot(nom.target_north_m - cn, nom.target_east_m - ce) - vh * t
    if gap > 0.0:
        out.append(
            ScenarioWarning(
                key="release",
                message=(
                    f"the target is {gap:.0f} m beyond the reach of the vehicle in the mean wind "
                    f"below the release (a {t:.0f} s glide at Vh {vh:.2f} m/s, Vv {vv:.2f} m/s "
                    f"reaches {vh * t:.0f} m about the point the wind carries it to, "
                    f"{w * t:.0f} m downwind)"
                ),
            )
        )

    g = nom.guidance  # a law's parameters: the pattern checks apply to those that have them
    cycle = getattr(g, "cycle_distance_m", None)
    radius = getattr(g, "turn_radius_m", None)
    if isinstance(cycle, float) and isinstance(radius, float):
        out.extend(_pattern_warnings(scenario, cycle, radius))

    for q, dist in scenario.dispersions.items():
        if dist is not None and not isinstance(dist, Fixed) and dist.expected_std == 0.0:
            out.append(
                ScenarioWarning(
                    key=f"dispersions.{q.group}.{q.yaml_key}",
                    message=(
                        "a distribution of zero width draws nothing (every drop gets "
                        f"{dist.expected_mean / q.factor:g} {q.unit}); give a number or "
                        "{distribution: fixed, value: ...} if that is meant"
                    ),
                )
            )
    vehicle_rho = nom.flown_parafoil.air_density_kgpm3
    if nom.atmosphere is not None and vehicle_rho != 1.225:
        out.append(
            ScenarioWarning(
                key="atmosphere",
                message=(
                    f"the plant flies this atmosphere, not the vehicle's air_density_kgpm3 "
                    f"({vehicle_rho:g} kg/m^3, only the density dropsim trim reports at)"
                ),
            )
        )
    out.extend(_density_warnings(scenario))
    out.extend(_terrain_warnings(scenario))
    findings = (*scenario.vehicle_warnings, *_vehicle_findings(nom.flown_parafoil))
    out.extend(ScenarioWarning(key="parafoil", message=m) for m in findings)
    return out


#: A target's elevation this far from the terrain under it is warned about [m].
MAX_TARGET_ABOVE_TERRAIN_M = 1.0


def _terrain_warnings(scenario: Scenario) -> list[ScenarioWarning]:
    """A ``target.elevation_m`` away from the terrain under the target: guidance aims at the
    target's elevation, the drops end on the terrain."""
    nom = scenario.nominal
    if nom.terrain is None:
        return []
    try:
        height = nom.terrain.height_at(nom.target_north_m, nom.target_east_m)
    except ValueError:  # the reader has refused a target outside the terrain
        return []
    if abs(height) <= MAX_TARGET_ABOVE_TERRAIN_M:
        return []
    return [
        ScenarioWarning(
            key="target.elevation_m",
            message=(
                f"{nom.ground_elevation_m:g} m, {abs(height):.1f} m "
                f"{'below' if height > 0 else 'above'} the terrain under the target "
                f"({nom.ground_elevation_m + height:.1f} m): guidance aims at the target's "
                "elevation and the drops end on the terrain (leave it out to take the "
                "terrain's)"
            ),
        )
    ]


def _density_warnings(scenario: Scenario) -> list[ScenarioWarning]:
    """A measured density far from the standard atmosphere's at the same altitude."""
    atm = scenario.nominal.atmosphere
    if atm is None or atm.model != "profile":
        return []
    ground = scenario.nominal.ground_elevation_m
    for z, rho in zip(atm.profile_altitude_m, atm.profile_density_kgpm3, strict=True):
        try:
            isa = float(isa_density_kgpm3(z + ground))
        except ValueError:  # outside the ISA's tabulated range: nothing to compare with
            continue
        if abs(rho / isa - 1.0) > MAX_DENSITY_DEVIATION:
            return [
                ScenarioWarning(
                    key="atmosphere",
                    message=(
                        f"density {rho:.3f} kg/m^3 at {z:g} m above the ground is "
                        f"{100.0 * (rho / isa - 1.0):+.0f} % from the standard atmosphere's "
                        f"{isa:.3f} (more than {100.0 * MAX_DENSITY_DEVIATION:g} %: check the "
                        "sounding's units and the ground elevation)"
                    ),
                )
            ]
    return []


def _pattern_warnings(scenario: Scenario, cycle_m: float, radius_m: float) -> list[ScenarioWarning]:
    """The energy-management box and the turn radius against the vehicle and the release."""
    out: list[ScenarioWarning] = []
    nom = scenario.nominal
    h, vh, vv = nom.release_altitude_m, scenario.trim_Vh_mps, scenario.trim_Vv_mps
    glide_m = vh * h / vv
    circuit_m = 2.0 * cycle_m + 2.0 * math.pi * radius_m
    if nom.start == "release" and circuit_m > glide_m:
        out.append(
            ScenarioWarning(
                key="guidance.cycle_distance_m",
                message=(
                    f"one circuit of the energy-management box ({circuit_m:.0f} m of air path: "
                    f"two legs of {cycle_m:g} m and two half turns of radius "
                    f"{radius_m:g} m) is longer than the glide from the release "
                    f"({glide_m:.0f} m in still air)"
                ),
            )
        )
    smallest = _smallest_radius_m(nom.parafoil, nom.control.brake_limit)
    if radius_m < smallest:
        out.append(
            ScenarioWarning(
                key="guidance.turn_radius_m",
                message=(
                    f"{radius_m:g} m is below the smallest turn radius of the vehicle, "
                    f"{smallest:.1f} m at full brake ({nom.control.brake_limit:g}): it cannot "
                    "fly the planned turns"
                ),
            )
        )
    return out


def nominal_drop_warnings(
    scenario: Scenario, result: DropResult | None = None
) -> list[ScenarioWarning]:
    """Warnings from the nominal drop of a scenario whose law flies the paper's pattern.

    Parameters
    ----------
    scenario : Scenario
    result : DropResult, optional
        The nominal drop already flown (``sensor_errors`` as configured, the campaign's root
        seed); flown here when not given (a few seconds of CPU).

    Returns
    -------
    list of ScenarioWarning
        Empty for a law without the pattern's turn radius (nothing to compare) and for a
        drop that starts at the turn initiation point.
    """
    nom = scenario.nominal
    radius = getattr(nom.guidance, "turn_radius_m", None)
    if not isinstance(radius, float) or nom.start != "release":
        return []
    if result is None:
        drop = scenario.nominal_drop(root_seed=scenario.campaign.root_seed)
        result = simulate_drop(drop.config, drop.rng)
    out: list[ScenarioWarning] = []
    names = {ev.name: ev for ev in result.events}
    vh, vv = scenario.trim_Vh_mps, scenario.trim_Vv_mps
    turn_m = vv * math.pi * radius / vh
    if "em_exit" not in names and "em_skipped" not in names:
        out.append(
            ScenarioWarning(
                key="guidance.away_distance_m",
                message=(
                    "the nominal drop never leaves energy management (no exit before the "
                    f"ground, {result.status}): the box is out of reach or too far upwind"
                ),
            )
        )
    tip = names.get("tip")
    if tip is not None and tip.altitude_m < turn_m:
        out.append(
            ScenarioWarning(
                key="guidance.approach_time_s",
                message=(
                    "the nominal drop reaches its turn initiation point at "
                    f"{tip.altitude_m:.0f} m, below the {turn_m:.0f} m its final turn needs "
                    "(Vv pi R / Vh at trim): the exit from energy management leaves too little "
                    "altitude for the way back"
                ),
            )
        )
    if result.status != "landed":
        out.append(
            ScenarioWarning(
                key="release",
                message=f"the nominal drop does not land ({result.status}: {result.message})",
            )
        )
    elif result.miss_m > MAX_NOMINAL_MISS_M:
        out.append(
            ScenarioWarning(
                key="guidance",
                message=(
                    f"the nominal drop misses by {result.miss_m:.1f} m (more than "
                    f"{MAX_NOMINAL_MISS_M:g} m with every dispersion off): `dropsim fly --nominal` "
                    "shows where the pattern goes wrong"
                ),
            )
        )
    return out
