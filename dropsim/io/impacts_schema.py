"""The impacts table's schema: every column, its type, unit and meaning, in one place.

:data:`IMPACT_COLUMNS` is the declaration. From it follow the pyarrow schema the campaign
writes (:func:`impacts_schema`, with each column's unit and meaning in its field metadata
and the whole list as JSON in the file's key-value metadata), the column order of the file,
the reader's validation (:func:`validate_impacts_schema`) and the column reference in the
docs (``docs/reference/impacts-table.md``, written by :func:`columns_markdown`; a test
checks that it is current).

To add a column: compute it where the row is made (a drop's sampled inputs in
``Scenario.sample``, its outcome in ``DropResult.as_row``, the seed columns in the runner),
then add one :class:`Column` to :data:`IMPACT_COLUMNS`, where it should appear in the file.
``tests/unit/test_impacts_schema.py`` fails until the rows and the declaration agree, and a
campaign refuses to write an undeclared column. Renaming a column or changing its meaning
also bumps :data:`SCHEMA_VERSION`. Then run ``python -m dropsim.io.impacts_schema`` to
rewrite the docs page.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Literal

import pyarrow as pa

if TYPE_CHECKING:  # not at run time: reading a table must not import the numerical core
    from dropsim.scenario import Scenario

#: Version of the impacts-table layout; bump when columns are renamed or change meaning.
#: 2: ``wind_heading_rad`` renamed ``wind_towards_rad``.
SCHEMA_VERSION = 2
#: Key of the column list (JSON) in the Parquet file's key-value metadata.
COLUMNS_METADATA_KEY = "dropsim.columns"
#: Where the declaration lives, for error messages.
DECLARED_IN = "dropsim/io/impacts_schema.py"

Dtype = Literal["int64", "float64", "string"]
Group = Literal["drop", "outcome", "input"]

_ARROW_TYPES: Mapping[str, pa.DataType] = MappingProxyType(
    {"int64": pa.int64(), "float64": pa.float64(), "string": pa.string()}
)
#: Arrow types a reader accepts for each declared type (files of older writers used
#: ``large_string``).
_ACCEPTED: Mapping[str, tuple[pa.DataType, ...]] = MappingProxyType(
    {
        "int64": (pa.int64(),),
        "float64": (pa.float64(),),
        "string": (pa.string(), pa.large_string()),
    }
)


def _disperses(field: str) -> Callable[[Scenario], bool]:
    """A condition: the scenario disperses the registry quantity ``field``."""

    def test(scenario: Scenario) -> bool:
        return getattr(scenario.dispersions, field, None) is not None

    return test


#: Conditions under which a conditional column is present: name -> (description, test).
CONDITIONS: Mapping[str, tuple[str, Callable[[Scenario], bool]]] = MappingProxyType(
    {
        "gusts": (
            "the scenario has turbulence (wind.gusts)",
            lambda scenario: scenario.gusts is not None,
        ),
        "parafoil_mass": (
            "the scenario disperses the parafoil mass (dispersions.parafoil.mass_kg)",
            lambda scenario: getattr(scenario.dispersions, "parafoil_mass_kg", None) is not None,
        ),
        "site": (
            "the scenario places its drop zone on the Earth (site:)",
            lambda scenario: scenario.site is not None,
        ),
        "terrain": (
            "the scenario has a terrain (site.terrain)",
            lambda scenario: scenario.nominal.terrain is not None,
        ),
        "bundles": (
            "the scenario releases a stick of bundles a pass (bundles:)",
            lambda scenario: scenario.bundles is not None,
        ),
        **{
            f"forecast_{name}": (
                f"the scenario disperses its forecast's {what} (dispersions.forecast)",
                _disperses(field),
            )
            for name, field, what in (
                ("member", "forecast_member", "ensemble member"),
                ("speed_scale", "forecast_speed_scale", "speed scale"),
                ("rotation", "forecast_rotation_rad", "direction rotation"),
                ("error_profile", "forecast_error_rms_mps", "error profile"),
            )
        },
    }
)


@dataclass(frozen=True)
class Column:
    """One column of the impacts table.

    Attributes
    ----------
    name : str
        Column name; its suffix is its unit (``_m``, ``_s``, ``_rad``, ``_mps``, ``_radps``,
        ``_kg``).
    dtype : {"int64", "float64", "string"}
        Arrow type of the column.
    unit : str
        SI unit (``"m"``, ``"s"``, ``"rad"``, ``"m/s"``, ``"rad/s"``, ``"kg"``), ``"1"`` for a
        dimensionless number or a count, ``""`` for text.
    meaning : str
        What the value is, with its direction convention where it has one.
    group : {"drop", "outcome", "input"}
        Which part of the row it belongs to: the drop's identity, its outcome
        (``DropResult.as_row``) or a sampled input (``SampledDrop.inputs``; null in the row
        of a drop whose sampling failed).
    present_when : str or None
        A key of :data:`CONDITIONS` for a column that only some scenarios have; ``None``:
        every table has it.
    """

    name: str
    dtype: Dtype
    unit: str
    meaning: str
    group: Group
    present_when: str | None = None

    def __post_init__(self) -> None:
        if self.dtype not in _ARROW_TYPES:
            raise ValueError(f"{self.name}: dtype: expected one of {list(_ARROW_TYPES)}")
        if self.present_when is not None and self.present_when not in CONDITIONS:
            raise ValueError(f"{self.name}: present_when: expected one of {list(CONDITIONS)}")

    @property
    def arrow_type(self) -> pa.DataType:
        """The pyarrow type of the column."""
        return _ARROW_TYPES[self.dtype]

    def field(self) -> pa.Field:
        """The pyarrow field, with ``unit`` and ``meaning`` in its metadata."""
        return pa.field(
            self.name,
            self.arrow_type,
            metadata={"unit": self.unit, "meaning": self.meaning},
        )


def _event_columns(name: str, what: str) -> tuple[Column, ...]:
    nan = "; NaN if it did not happen"
    return (
        Column(f"{name}_time_s", "float64", "s", f"time since release of {what}{nan}", "outcome"),
        Column(f"{name}_north_m", "float64", "m", f"true north position at {what}{nan}", "outcome"),
        Column(f"{name}_east_m", "float64", "m", f"true east position at {what}{nan}", "outcome"),
        Column(
            f"{name}_altitude_m",
            "float64",
            "m",
            f"true altitude above the target's ground level at {what}{nan}",
            "outcome",
        ),
    )


#: The sensor-bias columns: (measurement channel, unit, what it measures); the channels are
#: ``dropsim.truth.sensors.MEASUREMENT_NAMES``, in that order.
_BIASES = (
    ("gps_north_m", "m", "GPS north position"),
    ("gps_east_m", "m", "GPS east position"),
    ("altitude_m", "m", "altitude"),
    ("phi_rad", "rad", "roll angle"),
    ("theta_rad", "rad", "pitch angle"),
    ("psi_rad", "rad", "yaw angle"),
    ("u_mps", "m/s", "body-axis velocity u"),
    ("v_mps", "m/s", "body-axis velocity v"),
    ("w_mps", "m/s", "body-axis velocity w"),
    ("p_radps", "rad/s", "roll rate p"),
    ("q_radps", "rad/s", "pitch rate q"),
    ("r_radps", "rad/s", "yaw rate r"),
)

_NAN = "; NaN unless landed"

#: Every column of the impacts table, in file order.
IMPACT_COLUMNS: tuple[Column, ...] = (
    # -- the drop ------------------------------------------------------------------------
    Column(
        "drop_id",
        "int64",
        "1",
        "index of the drop in the campaign, 0 to n-1; the table is sorted by it",
        "drop",
    ),
    Column(
        "seed",
        "string",
        "",
        "the drop's seed sequence, SeedSequence(root_seed, spawn_key=(drop_index, ...))",
        "drop",
    ),
    Column("root_seed", "int64", "1", "the campaign's root seed", "drop"),
    Column("drop_index", "int64", "1", "index of the drop in its seed sequence", "drop"),
    # -- the outcome (DropResult.as_row) -------------------------------------------------
    Column("status", "string", "", "landed, timeout, diverged or error", "outcome"),
    Column("message", "string", "", "why a drop did not land (empty when landed)", "outcome"),
    Column("impact_north_m", "float64", "m", f"impact point, NED north{_NAN}", "outcome"),
    Column("impact_east_m", "float64", "m", f"impact point, NED east{_NAN}", "outcome"),
    Column("impact_time_s", "float64", "s", f"time of impact since release{_NAN}", "outcome"),
    Column(
        "miss_m",
        "float64",
        "m",
        f"horizontal distance from the impact to the target{_NAN}",
        "outcome",
    ),
    Column(
        "miss_downwind_m",
        "float64",
        "m",
        "miss along the assumed wind (target frame x, positive downwind of the target)" + _NAN,
        "outcome",
    ),
    Column(
        "miss_crosswind_m",
        "float64",
        "m",
        "miss across the assumed wind (target frame y, positive to the right of x)" + _NAN,
        "outcome",
    ),
    Column(
        "impact_ground_speed_mps",
        "float64",
        "m/s",
        f"horizontal ground speed at impact{_NAN}",
        "outcome",
    ),
    Column(
        "impact_track_rad",
        "float64",
        "rad",
        f"ground-track direction at impact, towards, clockwise from north{_NAN}",
        "outcome",
    ),
    Column(
        "impact_heading_rad",
        "float64",
        "rad",
        f"heading at impact, clockwise from north, in (-pi, pi]{_NAN}",
        "outcome",
    ),
    *_event_columns("em_exit", "the end of energy management"),
    *_event_columns("tip", "the turn initiation point (start of the final turn)"),
    *_event_columns("fa_start", "the start of the final approach"),
    # -- the sampled inputs (SampledDrop.inputs) -----------------------------------------
    Column("release_north_m", "float64", "m", "release point, NED north", "input"),
    Column("release_east_m", "float64", "m", "release point, NED east", "input"),
    Column(
        "release_altitude_m",
        "float64",
        "m",
        "release altitude above the target's ground level",
        "input",
    ),
    Column(
        "wind_speed_mps",
        "float64",
        "m/s",
        "wind speed aloft W (for a profile table: its largest speed)",
        "input",
    ),
    Column(
        "wind_towards_rad",
        "float64",
        "rad",
        "direction the wind aloft blows towards, clockwise from north",
        "input",
    ),
    Column(
        "wind_ground_increment_mps",
        "float64",
        "m/s",
        "ground-wind increment WF of the ramp (for a profile table: bottom minus top speed)",
        "input",
    ),
    Column(
        "gust_rms_mps",
        "float64",
        "m/s",
        "RMS horizontal gust speed of the drop's turbulence, from the ground to the nominal "
        "release altitude (0 for the nominal drop)",
        "input",
        present_when="gusts",
    ),
    Column(
        "parafoil_mass_kg",
        "float64",
        "kg",
        "mass of the parafoil-and-payload system flown by the truth model",
        "input",
        present_when="parafoil_mass",
    ),
    *(
        Column(
            f"sensor_bias_{channel}",
            "float64",
            unit,
            f"bias of the {what} measurement drawn for the drop (0 with perfect sensors)",
            "input",
        )
        for channel, unit, what in _BIASES
    ),
    Column(
        "wind_to_airspeed_ratio",
        "float64",
        "1",
        "wind speed at release over the parafoil's trim horizontal airspeed Vh",
        "input",
    ),
    Column(
        "forecast_member",
        "float64",
        "1",
        "index of the forecast ensemble member the drop's truth wind was drawn from",
        "input",
        present_when="forecast_member",
    ),
    Column(
        "forecast_speed_scale",
        "float64",
        "1",
        "factor applied to the forecast profile's wind speed for the drop's truth",
        "input",
        present_when="forecast_speed_scale",
    ),
    Column(
        "forecast_rotation_rad",
        "float64",
        "rad",
        "clockwise rotation of the forecast profile's wind direction for the drop's truth",
        "input",
        present_when="forecast_rotation",
    ),
    Column(
        "forecast_error_rms_mps",
        "float64",
        "m/s",
        "RMS over altitude of the Gauss-Markov wind error profile drawn for the drop's truth",
        "input",
        present_when="forecast_error_profile",
    ),
    Column(
        "pass_id",
        "int64",
        "1",
        "the pass (one draw of wind, gusts, vehicle and release errors) the bundle was released "
        "on; drop_id is pass_id times the bundles a pass plus bundle",
        "drop",
        present_when="bundles",
    ),
    Column(
        "bundle",
        "int64",
        "1",
        "the bundle's place in its pass's stick (0 first out)",
        "drop",
        present_when="bundles",
    ),
    Column(
        "pass_closest_approach_m",
        "float64",
        "m",
        "closest approach of any two canopies of the pass in the air, the same on each of its "
        "rows; NaN when no two flew at once",
        "outcome",
        present_when="bundles",
    ),
    Column(
        "impact_latitude_deg",
        "float64",
        "deg",
        "geodetic latitude (WGS84) of the impact point; NaN unless landed",
        "outcome",
        present_when="site",
    ),
    Column(
        "impact_longitude_deg",
        "float64",
        "deg",
        "geodetic longitude (WGS84, positive east) of the impact point; NaN unless landed",
        "outcome",
        present_when="site",
    ),
    Column(
        "impact_ground_elevation_m",
        "float64",
        "m",
        "elevation above mean sea level of the terrain at the impact point (the site's "
        "elevation plus the terrain's height there); NaN unless landed",
        "outcome",
        present_when="terrain",
    ),
)

_BY_NAME: Mapping[str, Column] = MappingProxyType({c.name: c for c in IMPACT_COLUMNS})
if len(_BY_NAME) != len(IMPACT_COLUMNS):  # pragma: no cover - a declaration error
    raise RuntimeError("IMPACT_COLUMNS: a column is declared twice")


def column(name: str) -> Column:
    """The declaration of one column by name.

    Raises
    ------
    KeyError
        No such column.
    """
    try:
        return _BY_NAME[name]
    except KeyError:
        raise KeyError(f"{name!r} is not a column of the impacts table") from None


def columns_for(scenario: Scenario | None) -> tuple[Column, ...]:
    """The columns a campaign of ``scenario`` writes, in file order.

    Parameters
    ----------
    scenario : Scenario or None
        ``None``: the columns every table has (no conditional ones).
    """
    return tuple(
        c
        for c in IMPACT_COLUMNS
        if c.present_when is None
        or (scenario is not None and CONDITIONS[c.present_when][1](scenario))
    )


def schema_of(columns: Iterable[Column]) -> pa.Schema:
    """The pyarrow schema of these columns, with the column list (name, type, unit,
    meaning) as JSON under :data:`COLUMNS_METADATA_KEY` in the schema metadata."""
    cols = list(columns)
    doc = [{"name": c.name, "type": c.dtype, "unit": c.unit, "meaning": c.meaning} for c in cols]
    return pa.schema(
        [c.field() for c in cols],
        metadata={COLUMNS_METADATA_KEY: json.dumps(doc, ensure_ascii=False)},
    )


def impacts_schema(scenario: Scenario | None) -> pa.Schema:
    """The pyarrow schema of a campaign's impacts table.

    Parameters
    ----------
    scenario : Scenario or None
        The scenario flown (it decides the conditional columns); ``None``: the columns
        every table has.

    Returns
    -------
    pyarrow.Schema
        One field per column of :func:`columns_for`, in file order, each with its ``unit``
        and ``meaning`` in the field metadata.
    """
    return schema_of(columns_for(scenario))


def validate_impacts_schema(schema: pa.Schema, source: str) -> list[str]:
    """Check a table's schema against the declaration.

    Parameters
    ----------
    schema : pyarrow.Schema
        The schema of a file being read.
    source : str
        The file, for the messages.

    Returns
    -------
    list of str
        One-line problems, each ``"<file>: column '<name>': <what was expected>"``; empty
        when the table is a valid impacts table (every unconditional column present, each
        column declared and of its declared type).
    """
    problems = []
    present = set(schema.names)
    for name in schema.names:
        col = _BY_NAME.get(name)
        if col is None:
            problems.append(
                f"{source}: column {name!r}: not a column of the impacts table "
                f"(schema version {SCHEMA_VERSION}); expected only the columns listed in "
                "docs/reference/impacts-table.md"
            )
            continue
        found = schema.field(name).type
        if found not in _ACCEPTED[col.dtype]:
            problems.append(
                f"{source}: column {name!r}: expected {col.dtype} ({_unit_text(col)}), "
                f"found {found}"
            )
    for col in IMPACT_COLUMNS:
        if col.present_when is None and col.name not in present:
            problems.append(
                f"{source}: column {col.name!r}: missing (expected {col.dtype}, "
                f"{_unit_text(col)}: {col.meaning})"
            )
    return problems


def _unit_text(col: Column) -> str:
    return {"": "text", "1": "dimensionless"}.get(col.unit, col.unit)


def columns_markdown() -> str:
    """The docs page listing every column (``docs/reference/impacts-table.md``)."""
    lines = [
        "# The impacts table",
        "",
        "<!-- Written by `python -m dropsim.io.impacts_schema` from the declaration in",
        f"     {DECLARED_IN}; tests/unit/test_impacts_schema.py checks it is current. -->",
        "",
        "`dropsim run` writes `impacts.parquet`, one row per drop, sorted by `drop_id`. A",
        "failed drop is a row too: its `status` and `message` say why, and its outcome columns",
        "are NaN. The file carries its own description in the Parquet key-value metadata:",
        "",
        "- `dropsim.scenario_text`, `dropsim.root_seed`, `dropsim.n_drops`,",
        "  `dropsim.dropsim_version`, `dropsim.schema_version` (the campaign);",
        f"- `{COLUMNS_METADATA_KEY}`, the list below as JSON (name, type, unit, meaning);",
        "- and each column's `unit` and `meaning` in its Arrow field metadata",
        "  (`pyarrow.parquet.read_schema(path).field('miss_m').metadata`).",
        "",
        "`dropsim.read_impacts` (and every command that reads a table) checks the file against",
        "this list and refuses, in one line naming the file and the column, a missing column,",
        "an unknown one or one of the wrong type.",
        "",
        f"Schema version {SCHEMA_VERSION}. Units are SI; `1` is a dimensionless number or a",
        "count. Directions say their convention (*towards*, clockwise from north). The target",
        "frame has x along the wind guidance assumed (downwind) and y to its right.",
        "",
        "| column | type | unit | meaning |",
        "|---|---|---|---|",
    ]
    for c in IMPACT_COLUMNS:
        meaning = c.meaning
        if c.present_when is not None:
            meaning += f" (only when {CONDITIONS[c.present_when][0]})"
        unit = c.unit or "-"
        lines.append(f"| `{c.name}` | {c.dtype} | {unit} | {meaning.replace('|', '/')} |")
    lines += [
        "",
        "## Adding a column",
        "",
        "Compute the value where the row is made (a sampled input in `Scenario.sample`, an",
        "outcome in `DropResult.as_row`), then declare it, once, as a `Column` in",
        f"`IMPACT_COLUMNS` in `{DECLARED_IN}` (its type, unit, meaning and place",
        "in the file). A campaign refuses to write a column that is not declared, and",
        "`tests/unit/test_impacts_schema.py` fails until the rows and the declaration agree.",
        "Renaming a column or changing its meaning also bumps `SCHEMA_VERSION` there. Then",
        "rewrite this page with `python -m dropsim.io.impacts_schema`.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Write the docs page: ``python -m dropsim.io.impacts_schema [PATH]``."""
    import sys
    from pathlib import Path

    args = sys.argv[1:] if argv is None else argv
    path = Path(args[0]) if args else Path("docs/reference/impacts-table.md")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(columns_markdown(), encoding="utf-8")
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
