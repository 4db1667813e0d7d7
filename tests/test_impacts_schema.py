"""The impacts table is a declared data product (dropsim.io.impacts_schema).

What must hold: the rows a campaign makes have exactly the declared columns (no column is
inferred from a sampled drop any more), the committed table carries the schema with every
column's unit and meaning, the reader refuses a table that does not match in one line naming
the file and the column, and the docs page is generated from the declaration.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from dropsim.campaign import drops, runner
from dropsim.io import impacts_schema as schema
from dropsim.io.atomic import ResultsError
from dropsim.io.impacts_table import read_impacts
from dropsim.io.scenario_reader import load_scenario
from dropsim.scenario import DISPERSED
from dropsim.truth.sensors import MEASUREMENT_NAMES

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "slegers2011_montecarlo.yaml"
GUSTY = ROOT / "scenarios" / "slegers2011_montecarlo_gusts.yaml"
SITE = ROOT / "scenarios" / "example_site.yaml"
REFERENCE = ROOT / "results" / "slegers2011_montecarlo" / "impacts.parquet"
DOCS_PAGE = ROOT / "docs" / "reference" / "impacts-table.md"

_SUFFIX_UNITS = {
    "_m": "m", "_s": "s", "_rad": "rad", "_mps": "m/s", "_radps": "rad/s", "_kg": "kg",
    "_deg": "deg",  # geodetic latitude/longitude, the one boundary kept in degrees
}  # fmt: skip


def test_every_column_is_declared_once_with_a_unit_matching_its_name() -> None:
    names = [c.name for c in schema.IMPACT_COLUMNS]
    assert len(names) == len(set(names))
    for c in schema.IMPACT_COLUMNS:
        suffix = "_" + c.name.rsplit("_", 1)[-1]
        if suffix in _SUFFIX_UNITS:
            assert c.unit == _SUFFIX_UNITS[suffix], c.name
        else:  # text, counts and ratios
            assert c.unit in ("", "1"), c.name
        assert c.meaning and "\n" not in c.meaning
    biases = [c.name for c in schema.IMPACT_COLUMNS if c.name.startswith("sensor_bias_")]
    assert biases == [f"sensor_bias_{m}" for m in MEASUREMENT_NAMES]


@pytest.mark.parametrize("path", [PAPER, GUSTY, SITE], ids=["paper", "gusts", "site"])
def test_rows_of_a_campaign_have_exactly_the_declared_columns(path: Path) -> None:
    """A landed drop's row has every column the scenario's schema declares, nothing more;
    the conditional gust column is there exactly when the scenario has gusts."""
    sc = load_scenario(path)
    row = runner.run_drop(sc, sc.campaign.root_seed, 3)
    assert row["status"] == "landed"
    declared = schema.impacts_schema(sc).names
    assert sorted(row) == sorted(declared)
    assert ("gust_rms_mps" in declared) == (sc.gusts is not None)


def test_a_dispersed_parafoil_mass_adds_its_column() -> None:
    """The mass column is declared conditional: present exactly when the mass is dispersed
    (here N(nominal, 0.1 kg)), and the row then has it."""
    import dataclasses

    from dropsim.scenario import Dispersions, Normal

    sc = load_scenario(PAPER)
    assert "parafoil_mass_kg" not in schema.impacts_schema(sc).names
    values = {q.field: d for q, d in sc.dispersions.items()}
    values["parafoil_mass_kg"] = Normal(mean=sc.nominal.parafoil.mass_kg, std=0.1)
    heavy = dataclasses.replace(sc, dispersions=Dispersions(**values))
    row = runner.run_drop(heavy, 1, 0)
    assert sorted(row) == sorted(schema.impacts_schema(heavy).names)
    assert abs(float(row["parafoil_mass_kg"]) - sc.nominal.parafoil.mass_kg) < 1.0


def test_failed_rows_lack_only_inputs(monkeypatch: pytest.MonkeyPatch) -> None:
    """A drop whose sampling fails has no inputs (null in the table); one whose flight
    raises has them all."""
    sc = load_scenario(PAPER)
    declared = set(schema.impacts_schema(sc).names)
    inputs = {c.name for c in schema.IMPACT_COLUMNS if c.group == "input"}

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("boom")

    monkeypatch.setattr(drops, "simulate_drop", broken)
    flown = runner.run_drop(sc, 1, 0)
    assert flown["status"] == "error" and set(flown) == declared
    monkeypatch.setattr(type(sc), "sample", broken)
    unsampled = runner.run_drop(sc, 1, 0)
    assert unsampled["status"] == "error"
    # the seed columns are in the row itself; only inputs are missing
    assert set(unsampled) <= declared
    assert declared - set(unsampled) <= inputs
    assert {"drop_id", "seed", "root_seed", "drop_index", "status", "miss_m"} <= set(unsampled)
    table = schema.impacts_schema(sc)
    from dropsim.io.impacts_table import rows_to_table

    t = rows_to_table([unsampled, flown], table)
    assert t.schema.names == table.names
    assert t.column("wind_speed_mps").null_count == 1


def test_undeclared_or_mistyped_row_values_are_refused() -> None:
    from dropsim.io.impacts_table import rows_to_table

    s = schema.impacts_schema(None)
    with pytest.raises(ValueError, match=r"'wind_heading_deg' is not declared.*impacts_schema"):
        rows_to_table([{"drop_id": 0, "wind_heading_deg": 1.0}], s)
    with pytest.raises(ValueError, match="column 'miss_m': expected double"):
        rows_to_table([{"drop_id": 0, "miss_m": "far"}], s)


def test_committed_table_carries_the_declared_schema() -> None:
    """The committed paper campaign: its columns are the paper scenario's declared columns in
    order, and each field's unit and meaning are in the file (Arrow field metadata and the
    JSON column list)."""
    file_schema = pq.read_schema(REFERENCE)
    declared = schema.impacts_schema(load_scenario(PAPER))
    assert file_schema.names == declared.names
    for name in file_schema.names:
        col = schema.column(name)
        meta = file_schema.field(name).metadata
        assert meta[b"unit"].decode() == col.unit
        assert meta[b"meaning"].decode() == col.meaning
        assert file_schema.field(name).type == col.arrow_type
    listed = json.loads(file_schema.metadata[schema.COLUMNS_METADATA_KEY.encode()])
    assert [c["name"] for c in listed] == file_schema.names
    df, meta = read_impacts(REFERENCE)
    assert meta.schema_version == schema.SCHEMA_VERSION and len(df) == meta.n_drops == 100


def _rewrite(tmp_path: Path, change: str) -> Path:
    table = pq.read_table(REFERENCE)
    if change == "drop":
        table = table.drop_columns(["miss_crosswind_m"])
    elif change == "add":
        table = table.append_column("wind_ratio", pa.array(np.ones(table.num_rows)))
    elif change == "type":
        i = table.schema.get_field_index("miss_m")
        table = table.set_column(i, "miss_m", pa.array([str(v) for v in table["miss_m"]]))
    path = tmp_path / f"{change}.parquet"
    pq.write_table(table, path)
    return path


@pytest.mark.parametrize(
    ("change", "column", "words"),
    [
        ("drop", "miss_crosswind_m", "missing"),
        ("add", "wind_ratio", "not a column of the impacts table"),
        ("type", "miss_m", "expected float64 (m), found string"),
    ],
)
def test_reader_names_the_file_and_column(
    tmp_path: Path, change: str, column: str, words: str
) -> None:
    path = _rewrite(tmp_path, change)
    with pytest.raises(ResultsError) as err:
        read_impacts(path)
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: column {column!r}: ")
    assert words in message


def test_docs_page_is_generated_from_the_declaration() -> None:
    """docs/reference/impacts-table.md is what `python -m dropsim.io.impacts_schema` writes:
    regenerate it after changing IMPACT_COLUMNS."""
    assert DOCS_PAGE.read_text(encoding="utf-8") == schema.columns_markdown()
    for c in schema.IMPACT_COLUMNS:
        assert f"| `{c.name}` |" in schema.columns_markdown()


def test_every_dispersed_quantity_has_its_column_declared() -> None:
    """The schema names the registry's columns by hand (reading a table must not import the
    numerical core), so a registry row without its declared column would only fail when a
    scenario disperses it: catch that here for every row."""
    declared = {c.name for c in schema.IMPACT_COLUMNS}
    assert [q.column for q in DISPERSED if q.column not in declared] == []
