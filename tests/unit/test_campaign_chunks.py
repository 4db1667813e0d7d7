"""How a campaign's drops are cut into tasks and its parts assembled: invariants.

Source of the requirements: ARCHITECTURE.md (a drop is a pure function of its id, so the
table does not depend on the chunking; parts are assembled into one table sorted by drop id)
and issue 29 (workers that pay for themselves: the last chunks are short, so that no worker
waits long for the others; the memory of a campaign's process does not grow with the number
of drops beyond what the statistics need).
"""

from __future__ import annotations

import itertools
import math
import random
from pathlib import Path

import pyarrow.parquet as pq
import pytest

import dropsim
from dropsim.campaign import parallel
from dropsim.campaign.parallel import MIN_TAPERED_CHUNK, TAPER, tapered_chunks
from dropsim.io import parts
from dropsim.io.campaign_folder import CampaignIdentity
from dropsim.io.impacts_schema import SCHEMA_VERSION, impacts_schema
from dropsim.io.impacts_table import ImpactsMetadata, read_impacts
from dropsim.io.parts import IdRanges, PartStore

SCHEMA = impacts_schema(None)
TEXT = "name: chunks\n"


# -- tapered chunks ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("n", "largest", "workers", "multiple"),
    [
        (10_000, 200, 2, 1),
        (100_000, 200, 2, 1),
        (1_000, 42, 2, 1),
        (37, 200, 2, 1),
        (5, 3, 2, 1),
        (1, 200, 4, 1),
        (3_000, 200, 8, 1),
        (900, 60, 2, 3),  # bundles: whole passes of three
        (8_000, 64, 3, 4),
    ],
)
def test_tapered_chunks_cover_every_drop_once_and_shrink(
    n: int, largest: int, workers: int, multiple: int
) -> None:
    """Every id exactly once, in order; sizes never grow, never exceed the largest chunk (or
    the next multiple of a pass), are multiples of a pass; and each chunk but the smallest
    holds at most 1 / (TAPER * workers) of the drops not yet handed out, so the last chunks
    are short and the workers end close together."""
    ids = list(range(n))
    chunks = list(tapered_chunks(ids, largest, workers, multiple))
    assert list(itertools.chain.from_iterable(chunks)) == ids
    sizes = [len(c) for c in chunks]
    cap = multiple * math.ceil(largest / multiple)
    assert all(a >= b for a, b in itertools.pairwise(sizes[:-1]))  # the last is what is left
    assert max(sizes) <= cap
    assert all(s % multiple == 0 for s in sizes[:-1])
    left = n
    floor = multiple * math.ceil(MIN_TAPERED_CHUNK / multiple)
    for s in sizes:
        share = multiple * math.ceil(math.ceil(left / (TAPER * workers)) / multiple)
        assert s <= max(share, floor, 1)
        left -= s
    if n >= 10 * cap * TAPER * workers:  # a long campaign: mostly whole chunks
        assert sizes.count(cap) >= 0.9 * n / cap - TAPER * workers


def test_tapered_chunks_end_short_and_are_not_many_more() -> None:
    """At 10,000 drops on two workers the last chunk holds at most MIN_TAPERED_CHUNK drops
    and the taper adds a few dozen parts to the 50 of 200 drops."""
    chunks = list(tapered_chunks(IdRanges([range(10_000)]), 200, 2))
    assert len(chunks[-1]) <= MIN_TAPERED_CHUNK
    assert 50 < len(chunks) <= 50 + 40


def test_fly_drops_tapers_only_by_default(monkeypatch: pytest.MonkeyPatch) -> None:
    """An explicit chunk size is kept as it is (the runner passes taper only without one)."""
    seen: list[list[list[int]]] = []

    def fake_round(scenario, root_seed, chunks, n_jobs, save, ctrl_c, setup, engine):  # type: ignore[no-untyped-def]
        handed = list(chunks)
        seen.append(handed)
        return None, {i for c in handed for i in c}, []

    monkeypatch.setattr(parallel, "_fly_round", fake_round)
    monkeypatch.setattr(parallel, "campaign_setup", lambda *a: None)

    class NoBundles:
        bundles = None

    ctrl_c = parallel.StopSignals()
    ids = IdRanges([range(1_000)])
    parallel.fly_drops(NoBundles(), 1, ids, 50, 2, "loky", print, ctrl_c, taper=False)  # type: ignore[arg-type]
    parallel.fly_drops(NoBundles(), 1, ids, 50, 2, "loky", print, ctrl_c, taper=True)  # type: ignore[arg-type]
    fixed, tapered = ([len(c) for c in s] for s in seen)
    assert fixed == [50] * 20
    assert tapered[0] == 50 and tapered[-1] <= MIN_TAPERED_CHUNK and len(tapered) > 20


# -- the final table, streamed -----------------------------------------------------------------


def _row(i: int) -> dict[str, object]:
    return {"drop_id": i, "status": "landed", "miss_m": 0.25 * i, "wind_speed_mps": 3.0 + i}


def test_final_table_is_sorted_and_complete_from_interleaved_parts(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Parts whose ids interleave (a worker's death leaves single-drop parts inside another
    chunk's span; a resume fills gaps) are merged into one table sorted by drop id, written a
    few rows at a time: no batch the writer gets holds more than a row group and the parts
    still open. The frame read back equals the rows, whatever the order of the parts."""
    monkeypatch.setattr(parts, "FINAL_ROW_GROUP", 4)
    n = 40
    rng = random.Random(7)
    ids = list(range(n))
    groups = [ids[0:12:2], ids[1:12:2], ids[12:13], ids[13:30], [30, 35, 39], ids[31:35]]
    groups += [[36, 37, 38]]
    rng.shuffle(groups)
    identity = CampaignIdentity.of(TEXT, root_seed=1, n_drops=n)
    store = PartStore(tmp_path, identity, resume=False, schema=SCHEMA)
    for g in groups:
        store.write_part([_row(i) for i in g])
    batches: list[int] = []
    real = store._sorted_rows

    def counted():  # type: ignore[no-untyped-def]
        for b in real():
            batches.append(b.num_rows)
            yield b

    monkeypatch.setattr(store, "_sorted_rows", counted)
    meta = ImpactsMetadata(
        scenario_text=TEXT,
        root_seed=1,
        n_drops=n,
        dropsim_version=dropsim.__version__,
        schema_version=SCHEMA_VERSION,
    )
    final = store.finalize(meta)
    df, got_meta = read_impacts(final)
    assert df["drop_id"].tolist() == ids
    assert df["miss_m"].tolist() == [0.25 * i for i in ids]
    assert got_meta.n_drops == n
    assert sum(batches) == n and len(batches) > 3
    largest_part = max(len(g) for g in groups)
    assert max(batches) <= parts.FINAL_ROW_GROUP + 2 * largest_part
    assert pq.ParquetFile(final).metadata.num_row_groups == len(batches)


def test_manifest_lines_and_done_set_follow_the_parts(tmp_path: Path) -> None:
    """The store's bookkeeping kept between parts (its done set, each part's manifest line)
    says what a store reading the manifest anew says."""
    identity = CampaignIdentity.of(TEXT, root_seed=1, n_drops=30)
    store = PartStore(tmp_path, identity, resume=False, schema=SCHEMA)
    for g in ([0, 1, 2], [7, 5], list(range(10, 20)), [3]):
        store.write_part([_row(i) for i in g])
    again = PartStore(tmp_path, identity, resume=True, schema=SCHEMA)
    assert again.rejected == []  # [7, 5] is written as the manifest lists it: 5, 7
    assert again.completed_ids() == store.completed_ids() == {0, 1, 2, 3, 5, 7, *range(10, 20)}
    assert again.missing_ids() == store.missing_ids()
    assert [p.manifest_line for p in again._parts] == [p.manifest_line for p in store._parts]
    assert isinstance(store._parts[2].drop_ids, range)  # a chunk is a range, not a tuple
    with pytest.raises(ValueError, match="twice"):
        store.write_part([_row(5)])
