"""Scenarios written as resolved YAML (every default explicit), and their summary for people."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import yaml

from dropsim.io.fields import (
    DEG,
    INPUT_FILES_KEY,
    SCHEMA_VERSION,
    direction_keys,
    init_fields,
    yaml_name,
)
from dropsim.scenario import (
    Distribution,
    Fixed,
    GaussMarkov,
    Normal,
    Scenario,
    Uniform,
    input_files_digest,
)
from dropsim.truth.atmosphere import Atmosphere
from dropsim.truth.parafoil import (
    PARAFOIL_VARIANTS,
)
from dropsim.truth.sensors import SensorErrors
from dropsim.truth.wind import (
    ProfileWind,
    RampWind,
)


class _Flow(dict[str, Any]):
    """A short mapping, written on one line."""


class ScenarioDumper(yaml.SafeDumper):
    """Safe dumper that writes :class:`_Flow` mappings in flow style."""


def _represent_flow(dumper: yaml.SafeDumper, data: _Flow) -> yaml.Node:
    return dumper.represent_mapping("tag:yaml.org,2002:map", data, flow_style=True)


ScenarioDumper.add_representer(_Flow, _represent_flow)


def _out_float(value: float, factor: float) -> float:
    if factor == 1.0:
        return float(value)
    return float(f"{value / factor:.12g}")  # degrees: drop the last-ulp noise of rad -> deg


def _dataclass_to_yaml(obj: Any, skip: Sequence[str] = ()) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in init_fields(type(obj)):
        if f.name in skip:
            continue
        name, factor = yaml_name(f.name)
        directions = direction_keys(type(obj), f.name)
        if directions is not None:
            name = directions[0]  # written towards, as the field holds it
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            out[name] = _dataclass_to_yaml(value)
        elif isinstance(value, bool) or value is None or isinstance(value, int | str):
            out[name] = value
        else:
            out[name] = _out_float(value, factor)
    return out


def _distribution_to_yaml(dist: Distribution, factor: float) -> dict[str, Any]:
    if isinstance(dist, Normal):
        return _Flow(
            distribution="normal",
            mean=_out_float(dist.mean, factor),
            std=_out_float(dist.std, factor),
        )
    if isinstance(dist, Uniform):
        return _Flow(
            distribution="uniform",
            low=_out_float(dist.low, factor),
            high=_out_float(dist.high, factor),
        )
    if isinstance(dist, GaussMarkov):
        return _Flow(
            distribution="gauss_markov",
            std=_out_float(dist.std, factor),
            correlation_length_m=dist.correlation_length_m,
        )
    return _Flow(distribution="fixed", value=_out_float(dist.value, factor))


def _profile_rows(wind: ProfileWind) -> list[_Flow]:
    return [
        _Flow(altitude_m=float(a), speed_mps=float(s), from_deg=_out_float(d, DEG))
        for a, s, d in zip(wind.altitude_m, wind.speed_mps, wind.from_direction_rad, strict=True)
    ]


def scenario_mapping(scenario: Scenario) -> dict[str, Any]:
    """The resolved document of ``scenario``: every section, every value explicit, in the
    file's keys and units (what :func:`scenario_to_text` writes)."""
    nom = scenario.nominal
    out: dict[str, Any] = {"schema_version": SCHEMA_VERSION, "name": scenario.name}
    variant = [k for k, v in sorted(PARAFOIL_VARIANTS.items()) if v == nom.parafoil]
    out["parafoil"] = variant[0] if variant else _dataclass_to_yaml(nom.parafoil)
    site = scenario.site
    if site is not None:
        out["site"] = _Flow(
            latitude_deg=math.degrees(site.latitude_rad),
            longitude_deg=math.degrees(site.longitude_rad),
            elevation_m=site.height_m,
        )
    if nom.atmosphere is not None:
        out["atmosphere"] = _atmosphere_yaml(scenario, nom.atmosphere)
    out["target"] = _Flow(north_m=nom.target_north_m, east_m=nom.target_east_m)
    if nom.ground_elevation_m != (site.height_m if site is not None else 0.0):
        out["target"]["elevation_m"] = nom.ground_elevation_m
    out["release"] = _Flow(
        north_m=nom.release_north_m,
        east_m=nom.release_east_m,
        altitude_m=nom.release_altitude_m,
        heading_deg=_out_float(nom.release_heading_rad, DEG),
    )
    out["start"] = nom.start
    out["guidance"] = {
        "law": nom.guidance_law,
        "assumed_wind_towards_deg": _out_float(nom.assumed_wind_towards_rad, DEG),
        **_dataclass_to_yaml(nom.guidance),
    }
    out["control"] = {"model": nom.control_model, **_dataclass_to_yaml(nom.control)}
    out["navigation"] = _dataclass_to_yaml(nom.navigation)
    out["sensors"] = _sensors_yaml(nom.sensors)
    out["wind"] = _wind_yaml(scenario)
    out["prior"] = _prior_yaml(scenario)
    out["dispersions"] = _dispersions_yaml(scenario)
    out["campaign"] = _Flow(drops=scenario.campaign.n_drops, seed=scenario.campaign.root_seed)
    out["simulation"] = _dataclass_to_yaml(nom.sim)
    if nom.actuator is not None:
        out["actuator"] = _Flow(_dataclass_to_yaml(nom.actuator))
    if nom.deployment is not None:
        out["deployment"] = _Flow(_dataclass_to_yaml(nom.deployment))
    if scenario.input_files:
        out[INPUT_FILES_KEY] = _Flow(
            files=len(scenario.input_files), sha256=input_files_digest(scenario.input_files)
        )
    return out


def _atmosphere_yaml(scenario: Scenario, a: Atmosphere) -> _Flow:
    named = _file_keys(scenario, "atmosphere", a)
    if named is not None:
        return _Flow(model="profile", **named)
    if a.model == "isa":
        return _Flow(model="isa", temperature_offset_K=a.temperature_offset_K)
    if a.model == "profile":
        rows = zip(a.profile_altitude_m, a.profile_density_kgpm3, strict=True)
        return _Flow(
            model="profile",
            table=[_Flow(altitude_m=z, density_kgpm3=rho) for z, rho in rows],
        )
    return _Flow(model="constant", density_kgpm3=a.density_kgpm3)


def _sensors_yaml(sensors: SensorErrors) -> str | dict[str, Any]:
    if sensors == SensorErrors():
        return "table1"
    if sensors == SensorErrors.none():
        return "none"
    return _dataclass_to_yaml(sensors)


def _wind_yaml(scenario: Scenario) -> dict[str, Any]:
    wind = scenario.nominal.wind
    out: dict[str, Any]
    if isinstance(wind, RampWind):
        out = {"model": "ramp", **_dataclass_to_yaml(wind)}
    elif scenario.wind_ensemble:
        named = _file_keys(scenario, "wind", scenario.wind_ensemble)
        members = [{"table": _profile_rows(w)} for w in scenario.wind_ensemble]
        out = {"model": "ensemble", **(named or {"members": members})}
    else:
        named = _file_keys(scenario, "wind", wind)
        out = {"model": "profile", **(named or {"table": _profile_rows(wind)})}
    g = scenario.gusts
    if g is not None:
        level = {"intensity": "surface_wind"} if g.w20_mps is None else {"w20_mps": g.w20_mps}
        out["gusts"] = _Flow(model="dryden", **level, altitude_step_m=g.altitude_step_m)
    return out


def _prior_yaml(scenario: Scenario) -> dict[str, Any]:
    nom = scenario.nominal
    prior: dict[str, Any] = {}
    if scenario.prior_wind_from_truth:
        prior["wind"] = "true_wind"
    elif nom.prior_wind_ned_mps is None:
        prior["wind"] = "calm"
    else:
        north, east = nom.prior_wind_ned_mps
        prior["wind"] = _Flow(
            speed_mps=math.hypot(north, east),
            towards_deg=_out_float(math.atan2(east, north), DEG),
        )
    prior["airspeed_h_mps"] = nom.prior_airspeed_h_mps
    prior["sink_rate_mps"] = nom.prior_sink_rate_mps
    return prior


def _dispersions_yaml(scenario: Scenario) -> dict[str, Any]:
    disp: dict[str, Any] = {}
    for q, dist in scenario.dispersions.items():
        if dist is not None and not q.from_wind_section:  # not dispersed: not written
            disp.setdefault(q.group, {})[q.yaml_key] = _distribution_to_yaml(dist, q.factor)
    return disp


def _file_keys(scenario: Scenario, section: str, value: object) -> dict[str, Any] | None:
    """The keys that named the files ``value`` was read from, as written, while the
    scenario still holds that very value (None: write the value itself)."""
    for f in scenario.from_files:
        if f.section == section and f.value is value:
            return dict(f.keys)
    return None


def scenario_to_text(scenario: Scenario) -> str:
    """The scenario as a complete, resolved YAML document (schema version 1).

    Every value is explicit (defaults filled in, a parafoil file's values written out), in
    the YAML's units, so the text describes the campaign on its own, e.g. in the metadata of
    a results file. A section read from files (a sounding, ensemble members) is written as
    the keys that named them, and the text ends with ``input_files``, the digest of every
    file the scenario names (:data:`INPUT_FILES_KEY`; docs/reference/campaign-folder.md).
    :func:`load_scenario` reads a text without files back to the same scenario, and
    :func:`scenario_from_stored_text` one with files, from a campaign folder's copies
    (angles to within 1e-12 relative: they are written in degrees with 12 significant
    digits). The original file is in ``scenario.source_text``.
    """
    header = f"# dropsim scenario, resolved (every default explicit): {scenario.name}\n"
    body = yaml.dump(scenario_mapping(scenario), Dumper=ScenarioDumper, sort_keys=False, width=96)
    return header + body


def _trim_air(scenario: Scenario) -> str:
    """Which air the trim glide (the Vh of W/Vh) is computed in, when the scenario flies
    another: the vehicle's own density, against the scenario's atmosphere at the release."""
    nom = scenario.nominal
    rho = nom.parafoil.air_density_kgpm3
    atm = nom.atmosphere
    if atm is None or (atm.model == "constant" and atm.density_kgpm3 == rho):
        return ""
    ground = nom.ground_elevation_m
    at_release = atm.density_at_kgpm3(ground + nom.release_altitude_m, ground_elevation_m=ground)
    return (
        f" in the vehicle's air, {rho:.3f} kg/m^3 (not the scenario's {atm.model} atmosphere: "
        f"{at_release:.3f} kg/m^3 at the release, where the glide is "
        f"{math.sqrt(rho / at_release):.2f} x as fast)"
    )


def resolved_summary(scenario: Scenario) -> str:
    """Multi-line text for people: a few derived figures, then the resolved YAML."""
    nom = scenario.nominal
    d = scenario.dispersions
    w = nom.wind.speed_at_release_mps()
    lines = [
        f"scenario {scenario.name}: {scenario.campaign.n_drops} drops, root seed "
        f"{scenario.campaign.root_seed}, start at {nom.start}",
        f"trim glide of the parafoil: Vh = {scenario.trim_Vh_mps:.3f} m/s{_trim_air(scenario)}; "
        f"nominal wind {w:.2f} m/s, wind-to-airspeed ratio {w / scenario.trim_Vh_mps:.2f}",
    ]
    dispersed = [
        f"{q.label} {dist.expected_mean / q.factor:+.4g} +- "
        f"{dist.expected_std / q.factor:.4g} {q.unit}"
        for q, dist in d.items()
        if dist is not None and not (isinstance(dist, Fixed) and dist.value == 0.0)
    ]
    lines.append("dispersed (mean +- std): " + ("; ".join(dispersed) if dispersed else "nothing"))
    lines.extend(scenario.notes)
    g = scenario.gusts
    if g is not None:
        w20 = "each drop's surface wind" if g.w20_mps is None else f"{g.w20_mps:.3g} m/s"
        lines.append(f"gusts: low-altitude Dryden, horizontal, W20 = {w20}")
    lines.append("")
    lines.append(scenario_to_text(scenario).rstrip("\n"))
    return "\n".join(lines)
