"""Results on disk: atomic files, the parts manifest, resume bookkeeping, the final table.

Source of the requirements: the project's ARCHITECTURE.md ("parts/*.parquet + manifest --on
completion--> impacts.parquet (atomic rename)"; the Parquet file is self-describing) and
STYLE.md rule 10 (one-line errors).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

import dropsim
from dropsim.io.atomic import OutputError, ResultsError, atomic_write, is_temp_file
from dropsim.io.campaign_folder import (
    CampaignIdentity,
    CampaignMismatchError,
    stored_identity_digest,
)
from dropsim.io.impacts_schema import SCHEMA_VERSION, impacts_schema
from dropsim.io.impacts_table import ImpactsMetadata, read_impacts, write_csv
from dropsim.io.parts import MANIFEST, PartStore, is_unfinished_campaign, read_partial

TEXT = "name: test\ncampaign: {n_drops: 6, root_seed: 3}\n"
SCHEMA = impacts_schema(None)


def identity(n_drops: int = 6, root_seed: int = 3, text: str = TEXT) -> CampaignIdentity:
    return CampaignIdentity.of(text, root_seed=root_seed, n_drops=n_drops)


def meta(n_drops: int = 6) -> ImpactsMetadata:
    return ImpactsMetadata(
        scenario_text=TEXT,
        root_seed=3,
        n_drops=n_drops,
        dropsim_version=dropsim.__version__,
        schema_version=SCHEMA_VERSION,
    )


def row(i: int) -> dict[str, object]:
    return {"drop_id": i, "status": "landed", "miss_m": 0.5 * i, "wind_speed_mps": 4.0 + i}


def one_line(exc: BaseException) -> bool:
    return "\n" not in str(exc) and len(str(exc)) > 0


# -- atomic writes -------------------------------------------------------------------------


def test_atomic_write_keeps_old_file_when_writer_fails(tmp_path: Path) -> None:
    target = tmp_path / "f.bin"
    target.write_bytes(b"old")

    def broken(f: object) -> None:
        f.write(b"half")  # type: ignore[attr-defined]
        raise RuntimeError("disk on fire")

    with pytest.raises(RuntimeError):
        atomic_write(target, broken)
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.bin"]  # temp removed


def test_atomic_write_replaces_and_names_temp_files(tmp_path: Path) -> None:
    target = tmp_path / "f.bin"
    seen: list[Path] = []

    def writer(f: object) -> None:
        seen.extend(p for p in tmp_path.iterdir())
        f.write(b"new")  # type: ignore[attr-defined]

    atomic_write(target, writer)
    assert target.read_bytes() == b"new"
    # While writing, only a temporary file in the same directory exists.
    assert len(seen) == 1 and is_temp_file(seen[0]) and seen[0].parent == tmp_path


# -- parts and manifest ----------------------------------------------------------------------


def test_manifest_lists_parts_and_ids(tmp_path: Path) -> None:
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    assert store.missing_ids() == [0, 1, 2, 3, 4, 5]
    store.write_part([row(4), row(5)])
    store.write_part([row(0), row(2)])
    doc = json.loads((tmp_path / "parts" / "manifest.json").read_text())
    assert doc["identity"]["root_seed"] == 3
    assert doc["identity"]["n_drops"] == 6
    assert doc["identity"]["dropsim_version"] == dropsim.__version__
    assert doc["identity"]["scenario_sha256"] == stored_identity_digest(TEXT)
    assert [p["drop_ids"] for p in doc["parts"]] == [[[4, 6]], [[0, 1], [2, 3]]]
    assert all((tmp_path / "parts" / p["file"]).is_file() for p in doc["parts"])
    assert store.missing_ids() == [1, 3]
    with pytest.raises(ValueError, match="twice"):
        store.write_part([row(5)])


def test_resume_fills_exactly_the_missing_drops(tmp_path: Path) -> None:
    first = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    first.write_part([row(0), row(1)])
    first.write_part([row(3)])
    # Debris of a killed run: an orphan temp file and a complete part the manifest never
    # listed (killed between the rename and the manifest update), holding wrong data.
    parts = tmp_path / "parts"
    (parts / ".part-00000004-00000005.parquet.deadbeef0000.tmp").write_bytes(b"\x00junk")
    pd.DataFrame([{"drop_id": 4, "status": "bogus"}]).to_parquet(
        parts / "part-00000004-00000004.parquet"
    )
    (tmp_path / ".impacts.parquet.0123456789ab.tmp").write_bytes(b"junk")

    again = PartStore(tmp_path, identity(), resume=True, schema=SCHEMA)
    assert again.missing_ids() == [2, 4, 5]
    assert not any(is_temp_file(p) for p in [*parts.iterdir(), *tmp_path.iterdir()])
    again.write_part([row(5), row(2), row(4)])
    path = again.finalize(meta())
    df, m = read_impacts(path)
    assert df["drop_id"].tolist() == [0, 1, 2, 3, 4, 5]  # each exactly once, sorted
    assert df["status"].tolist() == ["landed"] * 6  # the unlisted 'bogus' part is ignored
    assert list(df.columns) == SCHEMA.names  # the declared columns, in their order
    assert df["miss_m"].tolist() == [0.5 * i for i in range(6)]
    assert m == meta()


def test_vanished_part_is_recomputed(tmp_path: Path) -> None:
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(0), row(1)])
    p = store.write_part([row(2)])
    p.unlink()
    assert PartStore(tmp_path, identity(), resume=True, schema=SCHEMA).missing_ids() == [2, 3, 4, 5]


def test_existing_campaign_needs_resume(tmp_path: Path) -> None:
    PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    with pytest.raises(ResultsError, match="--resume") as err:
        PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    assert one_line(err.value)


@pytest.mark.parametrize(
    ("other", "word"),
    [
        (identity(root_seed=4), "root_seed"),
        (identity(n_drops=5), "n_drops 6 on disk vs 5 requested: a campaign can grow, not shrink"),
        (identity(text=TEXT.replace("name: test", "name: other")), "resolved scenario differs"),
        (
            CampaignIdentity(
                scenario_sha256=stored_identity_digest(TEXT),
                root_seed=3,
                n_drops=6,
                dropsim_version="0.0.1",
            ),
            "dropsim_version",
        ),
    ],
)
def test_mismatched_campaign_is_refused(tmp_path: Path, other: CampaignIdentity, word: str) -> None:
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(0)])
    with pytest.raises(CampaignMismatchError, match=word) as err:
        PartStore(tmp_path, other, resume=True, schema=SCHEMA)
    assert one_line(err.value)
    assert "different campaign" in str(err.value)


def test_comment_edits_resume_and_more_drops_extend(tmp_path: Path) -> None:
    """The identity is the parsed scenario (comments and layout do not count, nor the
    campaign defaults); more drops than on disk extend the campaign by the next ids."""
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(0)])
    edited = "# a comment\nname:   test   # another\ncampaign: {n_drops: 60, root_seed: 3}\n"
    assert identity(text=edited) == identity()
    assert PartStore(tmp_path, identity(text=edited), resume=True, schema=SCHEMA).missing_ids() == [
        1,
        2,
        3,
        4,
        5,
    ]
    assert PartStore(
        tmp_path, identity(n_drops=8), resume=True, schema=SCHEMA
    ).missing_ids() == list(range(1, 8))


def test_mismatch_checked_against_final_table_without_manifest(tmp_path: Path) -> None:
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(i) for i in range(6)])
    store.finalize(meta())
    (tmp_path / "parts" / "manifest.json").unlink()
    with pytest.raises(CampaignMismatchError, match="root_seed"):
        PartStore(tmp_path, identity(root_seed=9), resume=True, schema=SCHEMA)
    PartStore(tmp_path, identity(), resume=True, schema=SCHEMA)  # the same campaign is accepted


def test_finalize_refuses_incomplete_campaign(tmp_path: Path) -> None:
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(0)])
    with pytest.raises(ResultsError, match="5 of 6 drops missing"):
        store.finalize(meta())
    assert not (tmp_path / "impacts.parquet").exists()


def test_unreadable_manifest(tmp_path: Path) -> None:
    PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    (tmp_path / "parts" / "manifest.json").write_text("{not json")
    with pytest.raises(ResultsError, match="unreadable campaign manifest") as err:
        PartStore(tmp_path, identity(), resume=True, schema=SCHEMA)
    assert one_line(err.value)


@pytest.mark.parametrize("text", ["{not json", "[1, 2]", '"a manifest"'])
def test_unreadable_manifest_of_a_partial_campaign(tmp_path: Path, text: str) -> None:
    """Reading an unfinished campaign (``dropsim cep`` on a folder still running) with a
    manifest that is not a JSON mapping is a one-line error, not a traceback."""
    PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    (tmp_path / "parts" / "manifest.json").write_text(text)
    for read in (read_partial, is_unfinished_campaign):
        with pytest.raises(ResultsError, match="unreadable campaign manifest") as err:
            read(tmp_path)
        assert one_line(err.value)


def test_failure_rows_missing_inputs_get_nan(tmp_path: Path) -> None:
    """A row of a drop whose sampling failed has no inputs; the column is NaN there."""
    store = PartStore(tmp_path, identity(n_drops=2), resume=False, schema=SCHEMA)
    store.write_part([{"drop_id": 1, "status": "error", "miss_m": math.nan}])
    store.write_part([row(0)])
    df, _ = read_impacts(store.finalize(meta(n_drops=2)))
    assert df["wind_speed_mps"].iloc[0] == 4.0
    assert math.isnan(df["wind_speed_mps"].iloc[1])


# -- the final table ---------------------------------------------------------------------------


def test_metadata_round_trip_and_directory_argument(tmp_path: Path) -> None:
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(i) for i in range(6)])
    store.finalize(meta())
    raw = pq.read_schema(tmp_path / "impacts.parquet").metadata
    assert raw[b"dropsim.scenario_text"] == TEXT.encode()
    assert raw[b"dropsim.root_seed"] == b"3"
    assert raw[b"dropsim.dropsim_version"] == dropsim.__version__.encode()
    assert raw[b"dropsim.schema_version"] == str(SCHEMA_VERSION).encode()
    df, m = read_impacts(tmp_path)  # a campaign directory works too
    assert len(df) == 6 and m.scenario_text == TEXT


@pytest.mark.parametrize(
    ("key", "value"),
    [("root_seed", b"-5"), ("root_seed", b"abc"), ("root_seed", b""), ("n_drops", b"0"),
     ("root_seed", str(2**63).encode()), ("schema_version", b"1.5")],
)  # fmt: skip
def test_malformed_integer_metadata_names_key_and_range(
    tmp_path: Path, key: str, value: bytes
) -> None:
    """Issue 21: ``root_seed: -5`` was read (and failed later, elsewhere) and ``abc`` gave
    "metadata invalid literal for int() ... missing or malformed"."""
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(i) for i in range(6)])
    path = store.finalize(meta())
    table = pq.read_table(path)
    raw = dict(table.schema.metadata)
    raw[f"dropsim.{key}".encode()] = value
    pq.write_table(table.replace_schema_metadata(raw), path)
    with pytest.raises(ResultsError) as err:
        read_impacts(path)
    text = str(err.value)
    assert one_line(err.value) and f"metadata dropsim.{key}: expected an integer" in text
    assert repr(value.decode()) in text


def test_read_missing_file(tmp_path: Path) -> None:
    with pytest.raises(ResultsError, match="no such impacts file") as err:
        read_impacts(tmp_path / "nope.parquet")
    assert one_line(err.value)


@pytest.mark.parametrize("content", [b"", b"this is not parquet at all", b"PAR1\x00\x01PAR1"])
def test_read_corrupt_file(tmp_path: Path, content: bytes) -> None:
    bad = tmp_path / "impacts.parquet"
    bad.write_bytes(content)
    with pytest.raises(ResultsError, match="not a readable Parquet file") as err:
        read_impacts(bad)
    assert one_line(err.value)


def test_read_truncated_file(tmp_path: Path) -> None:
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(i) for i in range(6)])
    path = store.finalize(meta())
    path.write_bytes(path.read_bytes()[:-100])
    with pytest.raises(ResultsError, match="not a readable Parquet file") as err:
        read_impacts(path)
    assert one_line(err.value)


def test_read_foreign_parquet(tmp_path: Path) -> None:
    path = tmp_path / "other.parquet"
    pd.DataFrame({"a": [1, 2]}).to_parquet(path)
    with pytest.raises(ResultsError, match="not a dropsim impacts table") as err:
        read_impacts(path)
    assert one_line(err.value)


def test_read_newer_schema(tmp_path: Path) -> None:
    path = tmp_path / "future.parquet"
    newer = ImpactsMetadata(
        scenario_text=TEXT,
        root_seed=3,
        n_drops=1,
        dropsim_version="99.0",
        schema_version=SCHEMA_VERSION + 1,
    )
    table = pa.table({"drop_id": [0]}).replace_schema_metadata(newer.to_parquet_metadata())
    pq.write_table(table, path)
    with pytest.raises(ResultsError, match="newer"):
        read_impacts(path)


def test_csv_export_round_trips_floats(tmp_path: Path) -> None:
    df = pd.DataFrame({"drop_id": [0, 1], "miss_m": [0.1 + 0.2, 1.0 / 3.0], "s": ["a", "b"]})
    path = write_csv(df, tmp_path / "impacts.csv")
    back = pd.read_csv(path)
    pd.testing.assert_frame_equal(back, df)
    with pytest.raises(ResultsError, match="cannot write"):
        write_csv(df, tmp_path / "no_such_dir" / "x.csv")


# -- verification against the manifest ------------------------------------------------------


def test_listed_parts_are_verified(tmp_path: Path) -> None:
    """A manifest entry is trusted only when its file is a part inside parts/ with the
    manifest's SHA-256, row count and ids; runs outside the campaign are not expanded."""
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    for ids in ([0, 1], [2, 3], [4], [5]):
        store.write_part([row(i) for i in ids])
    path = tmp_path / "parts" / "manifest.json"
    doc = json.loads(path.read_text())
    doc["parts"][0]["sha256"] = "f" * 64
    doc["parts"][1]["file"] = "../" + doc["parts"][1]["file"]
    doc["parts"][2]["drop_ids"] = [[0, 10**15]]  # a crafted run: refused, not expanded
    path.write_text(json.dumps(doc))
    again = PartStore(tmp_path, identity(), resume=True, schema=SCHEMA)
    assert again.missing_ids() == [0, 1, 2, 3, 4]
    assert len(again.rejected) == 3 and all(one_line(ValueError(r)) for r in again.rejected)
    assert "checksum" in again.rejected[0] and "not a part file name" in again.rejected[1]
    assert "outside the campaign" in again.rejected[2]


def test_manifest_counts_only_what_it_wrote(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A failed manifest write leaves the store's count at what the manifest on disk lists."""
    store = PartStore(tmp_path, identity(), resume=False, schema=SCHEMA)
    store.write_part([row(0)])
    real = atomic_write

    def full(path: Path, write: object) -> None:
        if Path(path).name == MANIFEST:
            raise OSError(28, "No space left on device")
        real(path, write)  # type: ignore[arg-type]

    monkeypatch.setattr("dropsim.io.parts.atomic_write", full)
    with pytest.raises(OutputError, match=r"manifest.json: cannot write \(No space"):
        store.write_part([row(1), row(2)])
    assert store.completed_ids() == {0}
    monkeypatch.undo()
    assert PartStore(tmp_path, identity(), resume=True, schema=SCHEMA).completed_ids() == {0}
