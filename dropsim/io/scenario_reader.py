"""Scenario files -> :class:`~dropsim.scenario.Scenario`: the dispatch over the sections.

Schema version 1. Every key carries its unit (``altitude_m``, ``towards_deg``,
``psidot_max_degps``). Degrees exist only in keys that say so and are converted to radians
here: a dataclass field ``x_rad`` is the key ``x_deg`` and ``x_radps`` is ``x_degps``. Every
wind direction says its convention in its key: ``towards_deg`` (where the air moves) or
``from_deg`` (meteorological, where it comes from); the ambiguous ``heading_deg`` of a wind is
refused with a hint (:data:`~dropsim.io.fields.DIRECTION_FIELDS`). The keys
of the sections that mirror a dataclass (parafoil, guidance, idvd, control, navigation,
sensors, ramp wind, simulation) are derived from its fields, so the schema cannot drift from
the code. Each section is read by its module of :mod:`dropsim.io.sections`; the
writer is :mod:`dropsim.io.scenario_writer`.

Every problem with a file is a :class:`~dropsim.io.fields.ScenarioError`: one line naming
the file, the dotted key in the file's own terms and what was expected, e.g.::

    scenarios/x.yaml: wind.sped_mps: unknown key (expected one of: model, speed_mps, ...)

A scenario, in brief (see ``scenarios/*.yaml`` for complete, commented files)::

    schema_version: 1                      # required
    name: example                          # optional, default: the file's stem
    parafoil: slegers2011                  # a variant, a file, or {base|file: .., <fields>}
    target: {north_m: 0.0, east_m: 0.0}
    release: {north_m: -760.0, east_m: 0.0, altitude_m: 700.0, heading_deg: 0.0}
    start: release                         # or tip
    guidance: {law: slegers2011, turn_radius_m: 37.5, idvd: {n_nodes: 25}}  # the law's keys
    control: {model: plant, horizon_steps: 10}
    navigation: {}
    sensors: table1                        # or none, or {preset: table1, <fields>}
    wind: {model: ramp, speed_mps: 4.75, towards_deg: 0.0, ground_increment_mps: 0.0,
           gusts: {model: dryden, intensity: light}}  # gusts optional; or w20_mps: 7.7
    prior: {wind: forecast, airspeed_h_mps: null}  # or calm, true_wind, {speed_mps, towards_deg}
    dispersions:
      release: {north_offset_m: {distribution: normal, mean: 0.0, std: 50.0}}
      wind: {speed_mps: {distribution: normal, mean: 4.75, std: 2.0}}
    campaign: {drops: 100, seed: 20110301}
    simulation: {dt_s: 0.05, control_period_s: 0.5, max_time_s: 1200.0}
    actuator: {time_constant_s: 0.2, rate_limit_per_s: null}  # optional brake servo
    deployment: {aircraft_speed_mps: 40.0, opening_time_s: 3.0, altitude_loss_m: 30.0}  # optional
"""

from __future__ import annotations

import math
import typing
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, TypeVar

from dropsim.gnc.navigation import NavigationSettings
from dropsim.io.dz_polygons import DropZone
from dropsim.io.fields import (
    INPUT_FILES_KEY,
    FieldReader,
    check_schema_version,
    dataclass_section,
    read_yaml,
)
from dropsim.io.input_files import InputFiles, InputSource
from dropsim.io.sections.atmosphere import atmosphere_section
from dropsim.io.sections.bundles import KEY_DOC as BUNDLES_KEY_DOC
from dropsim.io.sections.bundles import bundles_section
from dropsim.io.sections.campaign import campaign_section
from dropsim.io.sections.control import control_section
from dropsim.io.sections.dispersions import dispersion_keys, dispersions_section
from dropsim.io.sections.dz import dz_section, terrain_record
from dropsim.io.sections.guidance import PriorSection, guidance_section, prior_section
from dropsim.io.sections.placement import Placement, placement_section
from dropsim.io.sections.sensors import sensors_section
from dropsim.io.sections.sweep import check_sweep_section
from dropsim.io.sections.vehicle import derived_guidance, parafoil_section
from dropsim.io.sections.wind import check_covers, wind_section
from dropsim.scenario import (
    FromFiles,
    Scenario,
    mean_wind_below_ned_mps,
)
from dropsim.sim import DropConfig, SimSettings
from dropsim.truth.actuator import ServoSettings
from dropsim.truth.atmosphere import Atmosphere
from dropsim.truth.deployment import Deployment
from dropsim.truth.wind import (
    DrydenGusts,
    ProfileWind,
    RampWind,
)

_T = TypeVar("_T")

_TOP_KEYS = (
    "schema_version",
    "name",
    "description",
    "parafoil",
    "site",
    "dz",
    "atmosphere",
    "target",
    "release",
    "start",
    "guidance",
    "control",
    "navigation",
    "sensors",
    "wind",
    "prior",
    "dispersions",
    "campaign",
    "simulation",
    "actuator",
    "deployment",
    "bundles",
    "sweep",
)
_REQUIRED_TOP_KEYS = ("target", "release", "wind")


def read_scenario_data(path: str | Path) -> tuple[Any, str]:
    """The parsed document and the text of a scenario file, read as :func:`load_scenario`
    reads it (for the sweep, which changes keys and reads the document again)."""
    return read_yaml(Path(path))


def parse_scenario(
    data: Any, *, path: str | Path, text: str = "", plugins: Sequence[str] = ()
) -> Scenario:
    """Build a scenario from already-parsed YAML data.

    Parameters
    ----------
    data : object
        The parsed document (a mapping of sections).
    path : str or Path
        The file the data came from: named in errors, and the directory of relative
        parafoil files.
    text : str
        The document's text, kept as ``Scenario.source_text``.
    plugins : sequence of str
        Modules from which ``guidance.law`` may load a law outside dropsim
        (``package.module:ClassName``); the command line's ``--plugin``.

    Raises
    ------
    ScenarioError
    """
    return parse_scenario_document(
        data, path=Path(path), display=str(path), text=text, plugins=plugins
    )


def parse_scenario_document(
    data: Any,
    *,
    path: Path,
    display: str,
    text: str,
    plugins: Sequence[str],
    copies: InputSource | None = None,
) -> Scenario:
    """:func:`parse_scenario`, naming the file ``display`` in errors; with ``copies`` (a
    campaign folder's input copies) every file a key names is read from them, and they are
    the scenario's ``input_files``. The sections are read in the order of the file's schema,
    so the first problem reported is always the same one."""
    inputs = InputFiles(copies)
    r = FieldReader(display, path.parent, inputs)
    top = _top_mapping(r, data)
    from_files: list[FromFiles] = []  # the sections read from files, for the resolved text
    name = _scenario_name(r, top, path)
    vehicle = parafoil_section(r, top.get("parafoil"), "parafoil")
    place = placement_section(r, top)
    drop_zone = _terrain_and_drop_zone(r, top, place, from_files)
    atmosphere = _atmosphere(r, top, place, from_files)
    start = r.choice(top["start"], "start", ("release", "tip")) if "start" in top else "release"
    law, guidance, assumed_heading = guidance_section(r, top.get("guidance"), "guidance", plugins)
    control, control_model = control_section(r, top.get("control"), "control")
    navigation = dataclass_section(r, NavigationSettings, top.get("navigation"), "navigation")
    sensors = sensors_section(r, top.get("sensors"), "sensors")
    wind, gusts, ensemble = _wind(r, top, place, from_files)
    prior = prior_section(r, top.get("prior"), "prior")
    prior_wind, assumed_heading = _forecast_prior(place, atmosphere, wind, prior, assumed_heading)
    guidance, notes = derived_guidance(
        r, top.get("guidance"), guidance, vehicle.params, place, wind, assumed_heading
    )
    dispersions = dispersions_section(r, top.get("dispersions"), "dispersions")
    campaign = campaign_section(r, top.get("campaign"), "campaign")
    sim = dataclass_section(r, SimSettings, top.get("simulation"), "simulation")
    if "sweep" in top:  # used by `dropsim sweep` only; checked here like every section
        check_sweep_section(r, top, plugins)
    # truth-side brake servo (absent: instant); the canopy's opening (absent: guided from
    # the release)
    actuator = _optional_section(r, top, "actuator", ServoSettings)
    deployment = _optional_section(r, top, "deployment", Deployment)
    bundles = bundles_section(r, top, deployment)  # a stick a pass; absent: one bundle

    nominal = r.build(
        "",
        lambda: DropConfig(
            parafoil=vehicle.params,
            target_north_m=place.target_north_m,
            target_east_m=place.target_east_m,
            release_north_m=place.release_north_m,
            release_east_m=place.release_east_m,
            release_altitude_m=place.release_altitude_m,
            release_heading_rad=place.release_heading_rad,
            wind=wind,
            guidance_law=law.name,
            law=law,
            guidance=guidance,
            assumed_wind_towards_rad=assumed_heading,
            control=control,
            control_model=typing.cast(Literal["plant", "paper_eq35"], control_model),
            navigation=navigation,
            sensors=sensors,
            start=typing.cast(Literal["release", "tip"], start),
            prior_wind_ned_mps=prior_wind,
            prior_airspeed_h_mps=prior.airspeed_h_mps,
            prior_sink_rate_mps=prior.sink_rate_mps,
            atmosphere=atmosphere,
            ground_elevation_m=place.ground_elevation_m or 0.0,
            sim=sim,
            actuator=actuator,
            deployment=deployment,
            terrain=place.terrain,
        ),
        {
            "release_altitude_m": "release.altitude_m",
            "release_heading_rad": "release.heading_deg",
            "assumed_wind_towards_rad": "guidance.assumed_wind_towards_deg",
            "control_model": "control.model",
            "start": "start",
        },
    )
    try:
        scenario = r.build(
            "",
            lambda: Scenario(
                name=name,
                nominal=nominal,
                dispersions=dispersions,
                campaign=campaign,
                prior_wind_from_truth=prior.wind_from_truth,
                gusts=gusts,
                site=place.site,
                wind_ensemble=ensemble,
                drop_zone=drop_zone,
                bundles=bundles,
                source_text=text,
                input_files=tuple(inputs.files if copies is None else copies.files),
                from_files=tuple(from_files),
                notes=(*notes, *r.notes),
                vehicle_warnings=vehicle.warnings,
            ),
            {
                **dispersion_keys(),
                "name": "name",
                "altitude_step_m": "wind.gusts.altitude_step_m",
            },
        )
    except RuntimeError as exc:  # the parafoil has no trim glide (TrimError)
        raise r.error("parafoil", str(exc)) from None
    _check_profiles_cover(r, top["wind"], wind, ensemble, place.release_altitude_m)
    return scenario


def _top_mapping(r: FieldReader, data: Any) -> dict[str, Any]:
    """The document's sections, after the checks of the document as a whole."""
    if data is None:
        raise r.error("", "empty file (expected a mapping of sections, schema_version first)")
    top = r.mapping(data, "")
    check_schema_version(r, top)
    if INPUT_FILES_KEY in top:
        raise r.error(
            INPUT_FILES_KEY,
            "written by dropsim in a campaign's stored scenario (the digest of the files it "
            "names), not a key of a scenario file: remove it",
        )
    r.check_keys(top, "", _TOP_KEYS, _REQUIRED_TOP_KEYS)
    return top


def _scenario_name(r: FieldReader, top: Mapping[str, Any], path: Path) -> str:
    """``name`` (default: the file's stem), after checking ``description`` is text."""
    name = path.stem
    if "name" in top:
        name = r.string(top["name"], "name")
        if not name.strip():
            raise r.error("name", "expected a non-empty string")
    if "description" in top:
        r.string(top["description"], "description")
    return name


def _atmosphere(
    r: FieldReader, top: Mapping[str, Any], place: Placement, from_files: list[FromFiles]
) -> Atmosphere | None:
    """``atmosphere`` (absent: the vehicle's own air), recorded in ``from_files`` when it
    was read from a file."""
    if "atmosphere" not in top:
        return None
    n_read = len(r.inputs.files)
    atmosphere = atmosphere_section(
        r,
        top["atmosphere"],
        "atmosphere",
        place.ground_elevation_m,
        place.release_altitude_m,
        place.site,
    )
    if len(r.inputs.files) > n_read:
        from_files.append(_from_files("atmosphere", top["atmosphere"], atmosphere))
    return atmosphere


def _wind(
    r: FieldReader, top: Mapping[str, Any], place: Placement, from_files: list[FromFiles]
) -> tuple[RampWind | ProfileWind, DrydenGusts | None, tuple[ProfileWind, ...]]:
    """``wind``: the forecast, the gusts and the ensemble's members, recorded in
    ``from_files`` when read from files."""
    n_read = len(r.inputs.files)
    wind, gusts, ensemble = wind_section(
        r, top["wind"], "wind", place.ground_elevation_m, place.release_altitude_m, place.site
    )
    if len(r.inputs.files) > n_read:
        from_files.append(_from_files("wind", top["wind"], ensemble or wind))
    return wind, gusts, ensemble


def _forecast_prior(
    place: Placement,
    atmosphere: Atmosphere | None,
    wind: RampWind | ProfileWind,
    prior: PriorSection,
    assumed_heading: float | None,
) -> tuple[tuple[float, float] | None, float]:
    """The prior wind [m/s, NED] and the assumed wind direction towards [rad].

    The flight software starts from the forecast (the scenario's mean wind below the
    release, weighted by descent time) unless the file says otherwise: never from calm and
    north by default.
    """
    forecast = mean_wind_below_ned_mps(
        wind,
        place.release_altitude_m,
        atmosphere=atmosphere,
        ground_elevation_m=place.ground_elevation_m or 0.0,
    )
    prior_wind = forecast if prior.wind_from_forecast else prior.wind_ned_mps
    if assumed_heading is None:  # calm: no direction to assume, north
        assumed_heading = math.atan2(forecast[1], forecast[0]) if math.hypot(*forecast) else 0.0
    return prior_wind, assumed_heading


def _optional_section(r: FieldReader, top: Mapping[str, Any], key: str, cls: type[_T]) -> _T | None:
    """A dataclass section that is absent (or null) unless the file gives it."""
    if top.get(key) is None:
        return None
    return dataclass_section(r, cls, top[key], key)


def _check_profiles_cover(
    r: FieldReader,
    node: Any,
    wind: RampWind | ProfileWind,
    ensemble: tuple[ProfileWind, ...],
    release_altitude_m: float,
) -> None:
    """Every profile the drops fly reaches from the ground to the release."""
    if ensemble:
        for i, w in enumerate(ensemble):
            check_covers(r, w, f"wind.members[{i}]", release_altitude_m)
    elif isinstance(wind, ProfileWind):
        where = "wind.file" if isinstance(node, Mapping) and "file" in node else "wind.table"
        check_covers(r, wind, where, release_altitude_m)


#: The keys of a section that name its data's files (written as the scenario wrote them).
_FILE_KEYS = ("file", "members", "time_utc", "member", "format")


def _terrain_and_drop_zone(
    r: FieldReader, top: Mapping[str, Any], place: Placement, from_files: list[FromFiles]
) -> DropZone | None:
    """The ``dz`` section's drop zone (``None`` without one); the terrain's and the drop
    zone's files recorded in ``from_files``, so that the resolved text names them."""
    if place.terrain is not None:
        from_files.append(terrain_record(top["site"]["terrain"], place.terrain))
    if "dz" not in top:
        return None
    drop_zone, record = dz_section(r, top["dz"], place.site)
    from_files.append(record)
    return drop_zone


def _from_files(section: str, node: Mapping[str, Any], value: object) -> FromFiles:
    """The record that ``section`` (which read files) is written by its file keys."""
    keys = {k: node[k] for k in _FILE_KEYS if k in node}
    if node.get("model") == "gridded":  # written back as itself, not as a profile
        keys = {"model": "gridded", **keys}
    return FromFiles(section=section, keys=keys, value=value)


def load_scenario(path: str | Path, *, plugins: Sequence[str] = ()) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        The YAML file; a parafoil ``file`` inside it is relative to its directory.
    plugins : sequence of str
        Modules from which ``guidance.law`` may load a law outside dropsim.

    Returns
    -------
    Scenario
        With the file's text in ``source_text``.

    Raises
    ------
    ScenarioError
        One line naming the file, the dotted key and what was expected.
    """
    p = Path(path)
    data, text = read_yaml(p)
    return parse_scenario(data, path=p, text=text, plugins=plugins)


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("", "schema_version"): (
        "int",
        "required",
        "Version of the file format; this dropsim reads 1.",
    ),
    ("", "name"): (
        "str",
        "the file's stem",
        "Name of the scenario; the default output directory is `results/<name>/`.",
    ),
    ("", "description"): (
        "str",
        "none",
        "Free text.",
    ),
    ("", "sweep"): (
        "mapping",
        "none",
        (
            "What `dropsim sweep` flies by default: the grid and the laws "
            "([sweeps](../guide/sweeps.md)); `dropsim run` ignores it."
        ),
    ),
    ("", "parafoil"): (
        "variant, file or mapping",
        "`slegers2011`",
        (
            "The vehicle: a variant name, a parafoil file (relative to this file, ending in "
            "`.yaml`), or a mapping of [vehicle keys](vehicle-keys.md) with `base` or `file` to"
            " start from."
        ),
    ),
    ("", "target"): (
        "mapping",
        "required",
        "The target point, NED metres.",
    ),
    ("", "release"): (
        "mapping",
        "required",
        "The nominal release point and heading.",
    ),
    ("", "start"): (
        "choice",
        "`release`",
        (
            "`release` flies the whole drop; `tip` starts at the turn initiation point (the "
            "terminal runs of Fig. 7 and 8), with the release point as the TIP."
        ),
    ),
    ("", "guidance"): (
        "mapping",
        "the paper's section 6",
        "Guidance geometry and options ([guidance](../model/guidance.md)).",
    ),
    ("", "control"): (
        "mapping",
        "see below",
        "The yaw-tracking MPC ([MPC](../model/mpc.md)).",
    ),
    ("", "navigation"): (
        "mapping",
        "see below",
        "Tuning of the navigation filters ([navigation](../model/navigation.md)).",
    ),
    ("", "sensors"): (
        "preset or mapping",
        "`table1`",
        (
            "Sensor errors: `table1`, `none`, or a mapping with `preset` and changed fields "
            "([sensors](../model/sensors.md))."
        ),
    ),
    ("", "wind"): (
        "mapping",
        "required",
        "The true mean wind and optional turbulence ([wind](../model/wind.md)).",
    ),
    ("", "prior"): (
        "mapping",
        "calm, trim glide",
        "What the flight software believes at release.",
    ),
    ("", "dispersions"): (
        "mapping",
        "none",
        "Per-drop random draws of the release point and the wind.",
    ),
    ("", "campaign"): (
        "mapping",
        "see below",
        "How many drops, from which root seed.",
    ),
    ("", "simulation"): (
        "mapping",
        "see below",
        "Numerical settings of the closed loop.",
    ),
    ("", "actuator"): (
        "mapping",
        "none (the brake follows the command at once)",
        (
            "The brake servo between the flight software's command and the canopy, truth side "
            "only ([vehicle files](vehicle.md#actuator))."
        ),
    ),
    ("", "deployment"): (
        "mapping",
        "none (guided flight starts at the release point)",
        (
            "The canopy's opening between the aircraft's release and guided flight: forward "
            "throw, drift and height loss, truth side only ([planning the "
            "release](../guide/plan.md#release-and-deployment))."
        ),
    ),
    ("", "bundles"): BUNDLES_KEY_DOC,
    ("", "site"): (
        "mapping",
        "none",
        (
            "Geodetic NED origin: latitude_deg, longitude_deg (WGS84), elevation_m (above sea "
            "level); terrain: a GeoTIFF or plain-grid elevation file ([terrain and drop "
            "zone](../guide/terrain-and-drop-zone.md))."
        ),
    ),
    ("", "atmosphere"): (
        "mapping",
        "vehicle's density",
        (
            "{model: constant, density_kgpm3}, {model: isa, temperature_offset_K} or {model: "
            "profile, file | table} (docs/model/atmosphere-and-site.md)."
        ),
    ),
}
