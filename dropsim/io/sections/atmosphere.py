"""The ``atmosphere`` section: constant, ISA or a density profile (rows or a CSV sounding)."""

from __future__ import annotations

from typing import Any

import numpy as np

from dropsim.frames import Site
from dropsim.io.fields import FieldReader, describe_value, join_key, point_values, short_repr
from dropsim.io.sections.soundings import (
    SOUNDING_ALTITUDES,
    SOUNDING_DENSITY,
    SOUNDING_PRESSURES,
    SOUNDING_SPEEDS,
    SOUNDING_TEMPERATURES,
    SOUNDING_THERMO,
    csv_altitudes_agl,
    read_sounding_csv,
)
from dropsim.io.weather.scenario_inputs import forecast_profile, names_a_forecast
from dropsim.io.weather.scenario_winds import thermo_rows
from dropsim.truth.atmosphere import (
    PROFILE_DENSITY_RANGE_KGPM3,
    Atmosphere,
    density_from_temperature_pressure_kgpm3,
)

#: The descriptions of this section's keys in the generated key reference.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("atmosphere", "model"): (
        "choice",
        "the vehicle's air",
        "`constant` (`density_kgpm3`), `isa` (`temperature_offset_K`) or `profile` (`table` or "
        "`file`) ([atmosphere](../model/atmosphere-and-site.md)).",
    ),
    ("atmosphere", "table"): (
        "list of rows",
        "none",
        "`model: profile`: rows `{altitude_m, temperature_K, pressure_Pa}` or `{altitude_m, "
        "density_kgpm3}`, altitudes above the ground.",
    ),
    ("atmosphere", "file"): (
        "path",
        "none",
        "`model: profile`: a CSV sounding with temperature and pressure (or density) columns, a "
        "Wyoming or EOL cls sounding, or a GRIB or netCDF forecast (with `time_utc`).",
    ),
    ("atmosphere", "time_utc"): (
        "ISO 8601 time",
        "none",
        "With a GRIB or netCDF `file`: the time at which its temperature and pressure are read at "
        "the site (required for such a file).",
    ),
}


def atmosphere_section(
    r: FieldReader,
    node: Any,
    key: str,
    ground_elevation_m: float | None,
    release_altitude_m: float,
    site: Site | None = None,
) -> Atmosphere:
    m = r.mapping(node, key)
    if "model" not in m:
        raise r.error(
            join_key(key, "model"), "missing required key (one of: constant, isa, profile)"
        )
    model = r.choice(m["model"], join_key(key, "model"), ("constant", "isa", "profile"))
    if model == "constant":
        r.check_keys(m, key, ("model", "density_kgpm3"), ("density_kgpm3",))
        rho = r.number(m["density_kgpm3"], join_key(key, "density_kgpm3"))
        return r.build(key, lambda: Atmosphere(model="constant", density_kgpm3=rho),
                       {"density_kgpm3": join_key(key, "density_kgpm3")})  # fmt: skip
    if model == "profile":
        where, label, alt, rho_rows = _profile_rows(r, m, key, ground_elevation_m, site)
        if alt[0] > 0.0:
            raise r.error(
                where,
                f"{label}the profile starts {alt[0]:g} m above the ground (expected a row at or "
                "below the ground)",
            )
        if alt[-1] < release_altitude_m:
            raise r.error(
                where,
                f"{label}the profile stops at {alt[-1]:g} m above the ground, below the release at "
                f"{release_altitude_m:g} m (expected it to cover the release altitude)",
            )
        if alt[0] < 0.0:  # rows below the ground: one row at the ground, interpolated
            rho0 = float(np.interp(0.0, alt, rho_rows))
            keep = [i for i, a in enumerate(alt) if a > 0.0]
            alt = [0.0, *(alt[i] for i in keep)]
            rho_rows = [rho0, *(rho_rows[i] for i in keep)]
        return r.build(
            key,
            lambda: Atmosphere(
                model="profile",
                profile_altitude_m=tuple(alt),
                profile_density_kgpm3=tuple(rho_rows),
            ),
            {"profile_density_kgpm3": where, "profile_altitude_m": where},
        )
    r.check_keys(m, key, ("model", "temperature_offset_K"), ())
    dt = r.number(m.get("temperature_offset_K", 0.0), join_key(key, "temperature_offset_K"))
    return r.build(key, lambda: Atmosphere(model="isa", temperature_offset_K=dt),
                   {"temperature_offset_K": join_key(key, "temperature_offset_K")})  # fmt: skip


def _profile_rows(
    r: FieldReader,
    m: dict[str, Any],
    key: str,
    ground_elevation_m: float | None,
    site: Site | None,
) -> tuple[str, str, list[float], list[float]]:
    """The key, the label of messages, the altitudes above the ground and the densities of
    ``{model: profile, table: [...]}``, ``{..., file: sounding}`` or ``{..., file:
    forecast, time_utc: ...}``."""
    r.check_keys(m, key, ("model", "table", "file", "time_utc"), ())
    if ("table" in m) == ("file" in m):
        raise r.error(key, "expected exactly one of table (inline rows) or file (a CSV sounding)")
    if "table" in m:
        where = join_key(key, "table")
        return (where, "", *_density_table(r, m["table"], where))
    where, label = join_key(key, "file"), f"{short_repr(m['file'])}: "
    if names_a_forecast(r, m["file"]):
        return (where, label, *_density_forecast(r, m, key, ground_elevation_m, site))
    if "time_utc" in m:
        raise r.error(join_key(key, "time_utc"), "only for a forecast file (GRIB or netCDF)")
    return (where, label, *_density_sounding(r, m["file"], where, ground_elevation_m))


def _density_forecast(
    r: FieldReader,
    m: dict[str, Any],
    key: str,
    ground_elevation_m: float | None,
    site: Site | None,
) -> tuple[list[float], list[float]]:
    """The density of a gridded forecast's column at the site and ``time_utc``, from its
    temperature and its levels' pressure (the first member's: the density is the same for
    every drop of a campaign)."""
    profile = forecast_profile(r, m, key, site, ground_elevation_m)
    r.notes.extend(profile.notes)
    rows = thermo_rows(profile, ground_elevation_m or 0.0)
    where = join_key(key, "file")
    if rows is None:
        raise r.error(
            where,
            f"{profile.source}: no temperature and pressure on the wind's levels (expected "
            "air temperature t on pressure levels, or with a pressure field)",
        )
    alt, t_k, p_pa = rows
    rho = [
        _checked_density(r, where, _density_of(r, where, float(t), float(p)))
        for t, p in zip(t_k, p_pa, strict=True)
    ]
    return [float(a) for a in alt], rho


def _density_table(r: FieldReader, node: Any, key: str) -> tuple[list[float], list[float]]:
    """Inline density rows: ``altitude_m`` (above the ground) with either ``density_kgpm3``
    or ``temperature_K`` and ``pressure_Pa``."""
    if not isinstance(node, list) or not node:
        raise r.error(
            key,
            "expected a non-empty list of rows {altitude_m, density_kgpm3} or "
            f"{{altitude_m, temperature_K, pressure_Pa}}, got {describe_value(node)}",
        )
    alt: list[float] = []
    rho: list[float] = []
    for i, row in enumerate(node):
        rk = f"{key}[{i}]"
        given = r.mapping(row, rk)
        if "density_kgpm3" in given:
            values = point_values(r, row, rk, ("altitude_m", "density_kgpm3"), ())
            density = values["density_kgpm3"]
        else:
            values = point_values(r, row, rk, ("altitude_m", "temperature_K", "pressure_Pa"), ())
            density = _density_of(r, rk, values["temperature_K"], values["pressure_Pa"])
        if alt and not values["altitude_m"] > alt[-1]:
            raise r.error(
                f"{rk}.altitude_m",
                "expected strictly increasing altitudes, got "
                f"{values['altitude_m']!r} after {alt[-1]!r}",
            )
        alt.append(values["altitude_m"])
        rho.append(_checked_density(r, rk, density))
    return alt, rho


#: Accepted temperature [K] and pressure [Pa] of a sounding row (about -100 to +60 C; the
#: pressure at 30 km to above a deep valley's).
_SOUNDING_T_RANGE_K = (170.0, 335.0)
_SOUNDING_P_RANGE_PA = (1_000.0, 110_000.0)


def _density_of(r: FieldReader, where: str, temperature_K: float, pressure_Pa: float) -> float:
    lo, hi = _SOUNDING_T_RANGE_K
    if not lo <= temperature_K <= hi:
        raise r.error(
            where, f"temperature {temperature_K:g} K not physical (expected {lo:g} to {hi:g} K)"
        )
    plo, phi = _SOUNDING_P_RANGE_PA
    if not plo <= pressure_Pa <= phi:
        raise r.error(
            where, f"pressure {pressure_Pa:g} Pa not physical (expected {plo:g} to {phi:g} Pa)"
        )
    return float(density_from_temperature_pressure_kgpm3(temperature_K, pressure_Pa))


def _checked_density(r: FieldReader, where: str, density: float) -> float:
    lo, hi = PROFILE_DENSITY_RANGE_KGPM3
    if not lo <= density <= hi:
        raise r.error(
            where, f"density {density:g} kg/m^3 not physical (expected {lo:g} to {hi:g} kg/m^3)"
        )
    return density


def _density_sounding(
    r: FieldReader, node: Any, key: str, ground_elevation_m: float | None
) -> tuple[list[float], list[float]]:
    """The density of a CSV sounding: its altitude column with ``density_kgpm3`` or with a
    temperature (``temperature_K``/``temperature_C``) and a pressure (``pressure_Pa``/
    ``pressure_hPa``) column, by the ideal-gas law of dry air. Wind columns are ignored."""
    expected = (
        f"a header with one of {', '.join(SOUNDING_ALTITUDES)} and either density_kgpm3 or "
        f"one of {', '.join(SOUNDING_TEMPERATURES)} and one of {', '.join(SOUNDING_PRESSURES)}"
    )
    known = (*SOUNDING_ALTITUDES, *SOUNDING_SPEEDS, "from_deg", *SOUNDING_THERMO)
    csv = read_sounding_csv(r, node, key, known, expected)
    alt = csv_altitudes_agl(r, csv, key, ground_elevation_m, expected)
    t_col = csv.column(tuple(SOUNDING_TEMPERATURES))
    p_col = csv.column(tuple(SOUNDING_PRESSURES))
    has_rho = SOUNDING_DENSITY in csv.header
    if has_rho == (t_col is not None and p_col is not None) or (has_rho and (t_col or p_col)):
        raise r.error(
            key,
            f"{csv.path}: line {csv.header_line}: no density, or more than one way to it "
            f"(expected {expected})",
        )
    rho: list[float] = []
    for lineno, values in csv.rows:
        where = f"{key} ({csv.path}: line {lineno})"
        if has_rho:
            density = values[csv.header.index(SOUNDING_DENSITY)]
        else:
            assert t_col is not None and p_col is not None
            a, b = SOUNDING_TEMPERATURES[t_col]
            t_k = values[csv.header.index(t_col)] * a + b
            p_pa = values[csv.header.index(p_col)] * SOUNDING_PRESSURES[p_col]
            density = _density_of(r, where, t_k, p_pa)
        rho.append(_checked_density(r, where, density))
    return alt, rho
