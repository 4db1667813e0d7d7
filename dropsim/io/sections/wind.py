"""The ``wind`` section: a ramp, a profile (table or sounding), an ensemble, and gusts."""

from __future__ import annotations

import posixpath
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from dropsim.frames import Site
from dropsim.io.fields import (
    DEG,
    FieldReader,
    dataclass_section,
    describe_value,
    join_key,
    point_values,
)
from dropsim.io.sections.soundings import not_a_regular_file, sounding_file
from dropsim.io.weather.scenario_inputs import forecast_profile
from dropsim.io.weather.scenario_winds import member_winds
from dropsim.io.weather.soundings import SOUNDING_FORMATS
from dropsim.truth.wind import (
    DRYDEN_INTENSITIES_W20_MPS,
    DrydenGusts,
    ProfileWind,
    RampWind,
)

_WIND_MODELS = ("ramp", "profile", "ensemble", "gridded")
_GUST_MODELS = ("dryden",)
_PROFILE_COLUMNS = ("altitude_m", "speed_mps", "from_deg")


def _profile_table(r: FieldReader, node: Any, key: str) -> ProfileWind:
    if not isinstance(node, list) or not node:
        raise r.error(
            key,
            f"expected a non-empty list of rows {{{', '.join(_PROFILE_COLUMNS)}}}, "
            f"got {describe_value(node)}",
        )
    alt: list[float] = []
    speed: list[float] = []
    from_rad: list[float] = []
    for i, row in enumerate(node):
        rk = f"{key}[{i}]"
        values = point_values(r, row, rk, _PROFILE_COLUMNS, ())
        if values["altitude_m"] < 0.0:
            raise r.error(
                f"{rk}.altitude_m",
                f"expected an altitude >= 0 m above ground, got {values['altitude_m']!r}",
            )
        if alt and not values["altitude_m"] > alt[-1]:
            raise r.error(
                f"{rk}.altitude_m",
                "expected strictly increasing altitudes, got "
                f"{values['altitude_m']!r} after {alt[-1]!r}",
            )
        if values["speed_mps"] < 0.0:
            raise r.error(f"{rk}.speed_mps", f"expected >= 0 m/s, got {values['speed_mps']!r}")
        alt.append(values["altitude_m"])
        speed.append(values["speed_mps"])
        from_rad.append(values["from_deg"] * DEG)
    return r.build(
        key,
        lambda: ProfileWind(
            altitude_m=np.array(alt),
            speed_mps=np.array(speed),
            from_direction_rad=np.array(from_rad),
        ),
        {},
    )


def check_covers(r: FieldReader, wind: ProfileWind, key: str, release_altitude_m: float) -> None:
    """A profile must reach the release altitude (and start at or below the ground)."""
    top = float(wind.altitude_m[-1])
    if top < release_altitude_m:
        raise r.error(
            key,
            f"the profile stops at {top:g} m above the ground, below the release at "
            f"{release_altitude_m:g} m (expected it to cover the release altitude)",
        )
    if float(wind.altitude_m[0]) > 0.0:
        raise r.error(
            key,
            f"the profile starts at {float(wind.altitude_m[0]):g} m above the ground "
            "(expected a row at or below the ground)",
        )


def _profile_source(
    r: FieldReader, m: Mapping[str, Any], key: str, ground_elevation_m: float | None
) -> ProfileWind:
    """``table: [...]`` or ``file: sounding.csv`` (exactly one)."""
    if ("table" in m) == ("file" in m):
        raise r.error(key, "expected exactly one of table (inline rows) or file (a CSV sounding)")
    if "table" in m:
        return _profile_table(r, m["table"], join_key(key, "table"))
    fmt = None
    if "format" in m:
        fmt = r.choice(m["format"], join_key(key, "format"), ("csv", *SOUNDING_FORMATS))
    if fmt == "csv":
        fmt = None
    return sounding_file(r, m["file"], join_key(key, "file"), ground_elevation_m, fmt)


def ensemble_mean(members: Sequence[ProfileWind]) -> ProfileWind:
    """The component mean of profiles on the union of their altitudes (the forecast the
    flight software is told when each drop flies one member)."""
    arrays = [w.arrays(None) for w in members]
    grid = np.unique(np.concatenate([a[0] for a in arrays]))
    north = np.mean([np.interp(grid, a, n) for a, n, _ in arrays], axis=0)
    east = np.mean([np.interp(grid, a, e) for a, _, e in arrays], axis=0)
    return ProfileWind(
        altitude_m=grid,
        speed_mps=np.hypot(north, east),
        from_direction_rad=np.arctan2(-east, -north),
    )


def _ensemble_members(
    r: FieldReader, node: Any, key: str, ground_elevation_m: float | None
) -> tuple[ProfileWind, ...]:
    """``members``: a list of files or ``{table: [...]}`` mappings, or a folder of CSV files."""
    if isinstance(node, str):
        folder, names = r.inputs.csv_names(r, node, key)
        if r.inputs.copies is None:
            for n in names:  # a member is a sounding file: anything else named *.csv is refused
                not_a_file = not_a_regular_file(folder / n)
                if not_a_file:
                    raise r.error(
                        key, f"{folder / n}: {not_a_file} (every *.csv of the folder is a member)"
                    )
        if len(names) < 2:
            raise r.error(
                key,
                f"{folder}: an ensemble needs at least 2 members, found {len(names)} CSV "
                f"sounding{'' if len(names) == 1 else 's'}",
            )
        return tuple(
            sounding_file(r, posixpath.join(node, n), key, ground_elevation_m) for n in names
        )
    if not isinstance(node, list):
        raise r.error(
            key,
            f"expected a list of members (files or {{table: [...]}}) or a folder, got "
            f"{describe_value(node)}",
        )
    if len(node) < 2:
        raise r.error(
            key,
            f"an ensemble needs at least 2 members, got {len(node)} (for one profile use "
            "wind: {model: profile, ...})",
        )
    out = []
    for i, item in enumerate(node):
        ik = f"{key}[{i}]"
        if isinstance(item, str):
            out.append(sounding_file(r, item, ik, ground_elevation_m))
        elif isinstance(item, list):
            raise r.error(
                ik,
                "expected a member (a sounding file or {table: [...]}), got a list: members "
                "are not nested",
            )
        else:
            mm = r.mapping(item, ik)
            r.check_keys(mm, ik, ("table", "file"), ())
            out.append(_profile_source(r, mm, ik, ground_elevation_m))
    return tuple(out)


def _gridded(
    r: FieldReader,
    m: Mapping[str, Any],
    key: str,
    ground_elevation_m: float | None,
    site: Site | None,
) -> tuple[ProfileWind, tuple[ProfileWind, ...]]:
    """``{model: gridded, file: forecast.grib2, time_utc: ..., member: all}``: the forecast's
    column at the site and time; several members are an ensemble (one a drop, the forecast
    their mean), as ``model: ensemble``'s."""
    r.check_keys(m, key, ("model", "file", "time_utc", "member", "gusts"), ("file", "time_utc"))
    member = None
    if m.get("member", "all") != "all":
        member = r.integer(m["member"], join_key(key, "member"))
    profile = forecast_profile(r, m, key, site, ground_elevation_m, member)
    r.notes.extend(profile.notes)
    members = member_winds(profile, ground_elevation_m or 0.0)
    if len(members) == 1:
        return members[0], ()
    return ensemble_mean(members), members


def _gusts_section(r: FieldReader, node: Any, key: str) -> DrydenGusts | None:
    """``gusts: none`` or ``{model: dryden, intensity: light|moderate|severe|surface_wind}``
    or ``{model: dryden, w20_mps: 7.7}`` (with an optional ``altitude_step_m``)."""
    if node == "none":
        return None
    if not isinstance(node, Mapping):
        raise r.error(
            key, f"expected none or a mapping {{model: dryden, ...}}, got {describe_value(node)}"
        )
    m = r.mapping(node, key)
    r.check_keys(m, key, ("model", "intensity", "w20_mps", "altitude_step_m"), ("model",))
    r.choice(m["model"], join_key(key, "model"), _GUST_MODELS)
    if ("intensity" in m) == ("w20_mps" in m):
        raise r.error(key, "expected exactly one of intensity or w20_mps")
    w20: float | None
    if "intensity" in m:
        levels = (*DRYDEN_INTENSITIES_W20_MPS, "surface_wind")
        level = r.choice(m["intensity"], join_key(key, "intensity"), levels)
        w20 = DRYDEN_INTENSITIES_W20_MPS.get(level)  # surface_wind: None, the drop's own
    else:
        w20 = r.number(m["w20_mps"], join_key(key, "w20_mps"))
    extra: dict[str, float] = {}
    if "altitude_step_m" in m:
        extra["altitude_step_m"] = r.number(m["altitude_step_m"], join_key(key, "altitude_step_m"))
    return r.build(
        key,
        lambda: DrydenGusts(w20_mps=w20, **extra),
        {name: join_key(key, name) for name in ("w20_mps", "altitude_step_m")},
    )


def wind_section(
    r: FieldReader,
    node: Any,
    key: str,
    ground_elevation_m: float | None = None,
    release_altitude_m: float | None = None,
    site: Site | None = None,
) -> tuple[RampWind | ProfileWind, DrydenGusts | None, tuple[ProfileWind, ...]]:
    m = r.mapping(node, key)
    if "model" not in m:
        raise r.error(
            join_key(key, "model"), f"missing required key (one of: {', '.join(_WIND_MODELS)})"
        )
    model = r.choice(m["model"], join_key(key, "model"), _WIND_MODELS)
    gusts = _gusts_section(r, m["gusts"], join_key(key, "gusts")) if "gusts" in m else None
    if model == "ramp":
        return dataclass_section(r, RampWind, m, key, extra=("model", "gusts")), gusts, ()
    if model == "ensemble":
        r.check_keys(m, key, ("model", "members", "gusts"), ("members",))
        mkey = join_key(key, "members")
        members = _ensemble_members(r, m["members"], mkey, ground_elevation_m)
        return ensemble_mean(members), gusts, members
    if model == "gridded":
        wind, members = _gridded(r, m, key, ground_elevation_m, site)
        return wind, gusts, members
    r.check_keys(m, key, ("model", "table", "file", "format", "gusts"), ())
    wind = _profile_source(r, m, key, ground_elevation_m)
    return wind, gusts, ()


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("wind", "towards_deg"): (
        "float",
        "required, or `from_deg`",
        "Direction the ramp wind blows **towards**, clockwise from north [deg].",
    ),
    ("wind", "from_deg"): (
        "float",
        "required, or `towards_deg`",
        "Direction it blows **from** (meteorological) [deg]; give one of the two.",
    ),
    ("wind", "model"): (
        "choice",
        "required",
        "`ramp` (the paper's section 6 wind; the keys below) or `profile` (a table, `table`).",
    ),
    ("wind", "gusts"): (
        "`none` or mapping",
        "none",
        "Dryden turbulence added to the mean wind (`wind.gusts` below).",
    ),
    ("wind", "table"): (
        "list of rows",
        "required for `profile`",
        (
            "Rows `{altitude_m, speed_mps, from_deg}`, altitudes strictly increasing "
            "(`wind.table[]` below)."
        ),
    ),
    ("wind.table[]", "altitude_m"): (
        "float",
        "required",
        "Altitude above the ground [m], >= 0.",
    ),
    ("wind.table[]", "speed_mps"): (
        "float",
        "required",
        "Wind speed [m/s], >= 0.",
    ),
    ("wind.table[]", "from_deg"): (
        "float",
        "required",
        "Direction the wind blows **from**, clockwise from north (meteorological) [deg].",
    ),
    ("wind.gusts", "model"): (
        "choice",
        "required",
        "The turbulence model.",
    ),
    ("wind.gusts", "intensity"): (
        "choice",
        "one of `intensity`, `w20_mps`",
        (
            "`light`, `moderate`, `severe`: the handbook's W20 of 15 / 30 / 45 kt; "
            "`surface_wind`: each drop's own surface wind W + WF."
        ),
    ),
    ("wind", "file"): (
        "path",
        "none",
        "CSV sounding, units in the header (docs/model/atmosphere-and-site.md), a Wyoming or EOL "
        "cls sounding, or (`model: gridded`) a GRIB or netCDF forecast ([winds from a "
        "forecast](../guide/winds-from-a-forecast.md)).",
    ),
    ("wind", "format"): (
        "choice",
        "detected",
        "The sounding file's format: `csv`, `wyoming` (University of Wyoming text listing) or "
        "`eol-cls` (NCAR EOL dropsonde); without it, detected from the text.",
    ),
    ("wind", "time_utc"): (
        "ISO 8601 time",
        "required",
        "`model: gridded`: the drop's time (`2026-12-24T15:00Z`; without a zone, UTC); the "
        "forecast is interpolated linearly between the two valid times around it.",
    ),
    ("wind", "member"): (
        "int or `all`",
        "`all`",
        "`model: gridded`: one ensemble member by its number, or every member (several members are"
        " an ensemble: one a drop, the forecast their mean).",
    ),
}
