"""The ``parts/`` of a campaign in flight: completed chunks of drops and their manifest.

The manifest is the only source of truth about what is done: a part file it does not list is
ignored and recomputed, and a listed part is trusted only when it verifies (a plain file name
inside ``parts/``, the SHA-256, row count and drop ids the manifest gives); one that does not is
flown again. A part is complete before the manifest lists it, and the manifest is replaced
atomically (:func:`dropsim.io.atomic.atomic_write`), so a killed campaign leaves only complete
parts and a manifest naming a subset of them. :class:`PartStore` writes them and assembles the
final table; :func:`read_partial` reads an unfinished campaign's drops while it runs.
"""

from __future__ import annotations

import bisect
import contextlib
import functools
import itertools
import json
import operator
import re
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pyarrow as pa
import pyarrow.parquet as pq

from dropsim.errors import ParameterError
from dropsim.io.atomic import (
    ResultsError,
    atomic_write,
    cannot_write,
    file_sha256,
    is_temp_file,
    one_line_text,
)
from dropsim.io.campaign_folder import (
    INPUTS,
    RUN_LOG,
    CampaignIdentity,
    CampaignMismatchError,
    changed_inputs,
    changed_scenario_keys,
    read_input_copies,
    stored_drop_identity,
    stored_identity_digest,
    write_input_copies,
)
from dropsim.io.impacts_table import (
    IMPACTS,
    META_PREFIX,
    ImpactsMetadata,
    read_impacts,
    read_parquet,
    rows_to_table,
)

if TYPE_CHECKING:
    import pandas as pd

    from dropsim.scenario import InputFile


#: File names inside a campaign directory.
PARTS_DIR = "parts"

MANIFEST = "manifest.json"

_MANIFEST_FORMAT = "dropsim-campaign-manifest/1"

#: The line of a stored resolved scenario that records its input files' digest.
_INPUT_FILES_LINE = re.compile(r"^input_files:", re.MULTILINE)


@dataclass(frozen=True)
class _Part:
    file: str
    drop_ids: Sequence[int]  # a range when consecutive (:func:`_compact`)
    sha256: str = ""
    n_rows: int = -1  # as listed; -1: the length of drop_ids

    @functools.cached_property
    def manifest_line(self) -> str:
        """The part's line of the manifest (made once: the manifest is rewritten for every
        part, and its older lines do not change)."""
        entry = {
            "file": self.file,
            "n_rows": len(self.drop_ids),
            "sha256": self.sha256,
            "drop_ids": _to_runs(self.drop_ids),
        }
        return json.dumps(entry, separators=(", ", ": "))


def _compact(ids: Sequence[int]) -> Sequence[int]:
    """``ids`` as a ``range`` when they are consecutive and ascending (a chunk's usually are),
    else as a tuple: what a part holds in memory, not a list per drop."""
    if len(ids) and list(ids) == list(range(ids[0], ids[0] + len(ids))):
        return range(ids[0], ids[0] + len(ids))
    return tuple(ids)


#: The only part file names that are followed (no separators, no ``..``, no links out).
_PART_NAME = re.compile(r"part-\d{8}-\d{8}\.parquet")

#: Rows of the final table written at a time (its row groups hold at least this many, but
#: the last): :meth:`PartStore.finalize` streams the parts through a buffer of about this
#: size, so assembling 10^5 drops takes no more memory than assembling 10^4.
FINAL_ROW_GROUP = 8192


def _write_table(path: Path, table: pa.Table) -> None:
    atomic_write(path, lambda f: pq.write_table(table, f))


def _to_runs(ids: Iterable[int]) -> list[list[int]]:
    """Sorted ids as half-open runs ``[[start, stop], ...]``."""
    runs: list[list[int]] = []
    for i in sorted(ids):
        if runs and runs[-1][1] == i:
            runs[-1][1] = i + 1
        else:
            runs.append([i, i + 1])
    return runs


def _from_runs(runs: Sequence[Sequence[int]]) -> list[int]:
    return [i for start, stop in runs for i in range(int(start), int(stop))]


class IdRanges(Sequence[int]):
    """Ascending drop ids held as ``range`` runs: a campaign of 10^8 drops not yet started is
    one range, not a list of 10^8 integers. Indexing and slicing give ints and lists."""

    def __init__(self, runs: Iterable[range]) -> None:
        self._runs = [r for r in runs if len(r)]
        self._starts: list[int] = []
        n = 0
        for r in self._runs:
            self._starts.append(n)
            n += len(r)
        self._len = n

    def __len__(self) -> int:
        return self._len

    def __iter__(self) -> Iterator[int]:
        for r in self._runs:
            yield from r

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, IdRanges | list | tuple | range):
            return NotImplemented
        return len(self) == len(other) and all(a == b for a, b in zip(self, other, strict=False))

    __hash__ = None  # type: ignore[assignment]  # mutable-looking, like a list

    def __repr__(self) -> str:
        runs = ", ".join(f"{r.start}-{r.stop - 1}" for r in self._runs)
        return f"IdRanges({runs})"

    def _at(self, i: int) -> int:
        k = bisect.bisect_right(self._starts, i) - 1
        return self._runs[k][i - self._starts[k]]

    def __getitem__(self, index: Any) -> Any:
        if isinstance(index, slice):
            return [self._at(i) for i in range(*index.indices(self._len))]
        i = operator.index(index)
        if i < 0:
            i += self._len
        if not 0 <= i < self._len:
            raise IndexError("drop id index out of range")
        return self._at(i)


class PartStore:
    """The ``parts/`` directory of one campaign: completed chunks and their manifest.

    Parameters
    ----------
    out_dir : Path
        Campaign output directory (created if absent).
    identity : CampaignIdentity
        The campaign being run.
    resume : bool
        Continue the campaign found in ``out_dir``. Without it, a directory that already
        holds a campaign (a manifest or an ``impacts.parquet``) is refused.
    schema : pyarrow.Schema
        The columns of every part and of the final table, in order
        (:func:`dropsim.io.impacts_schema.impacts_schema`).

    Raises
    ------
    CampaignMismatchError
        ``resume`` and the directory holds a campaign with another identity.
    ResultsError
        The directory holds a campaign and ``resume`` is false, or the manifest is unreadable.
    OutputError
        The folder or the manifest cannot be written.

    Notes
    -----
    The caller holds the folder's lock (:func:`lock_folder`). On resume a complete final
    table of this campaign (every drop id once) is the campaign done, with or without
    ``parts/``; otherwise every listed part is verified and :attr:`rejected` says why a part
    was not trusted (its drops are missing again and get flown).
    """

    def __init__(
        self,
        out_dir: Path,
        identity: CampaignIdentity,
        *,
        resume: bool,
        scenario_identity_text: str = "",
        input_files: Sequence[InputFile] = (),
        schema: pa.Schema,
    ) -> None:
        self.out_dir = Path(out_dir)
        self.schema = schema
        self.parts_dir = self.out_dir / PARTS_DIR
        self.identity = identity
        self.scenario_identity_text = scenario_identity_text
        self.input_files = tuple(input_files)
        self._parts: list[_Part] = []
        self._done: set[int] = set()  # the drop ids of self._parts
        #: One line per listed part that did not verify and will be flown again.
        self.rejected: list[str] = []
        #: Whether the folder already holds this campaign's complete final table.
        self.final_complete = False
        manifest = self.parts_dir / MANIFEST
        final = self.out_dir / IMPACTS
        existing = manifest.exists() or final.exists()
        if existing and not resume:
            raise ResultsError(
                f"{self.out_dir} already holds a campaign; pass --resume to continue it, "
                "or choose another --out"
            )
        self._holds_it = False  # the folder holds this campaign (its inputs are checked)
        if final.exists() and self._final_verifies(final):
            self._check_inputs()
            self.final_complete = True  # done: nothing to fly, nothing to write
            return
        try:
            self.parts_dir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise cannot_write(self.parts_dir, exc) from None
        if manifest.exists():
            on_disk, parts = self._read_manifest(manifest)
            diff = self._named_differences(on_disk, self._stored_identity_text)
            if diff:
                raise CampaignMismatchError(
                    f"{self.out_dir} holds a different campaign ({'; '.join(diff)}); "
                    "use another --out or delete it"
                )
            self._parts = self._verified(parts)
            self._holds_it = True
        for tmp in [*self.parts_dir.iterdir(), *self.out_dir.iterdir()]:
            if is_temp_file(tmp):
                with contextlib.suppress(OSError):
                    tmp.unlink()
        if self._holds_it:
            self._check_inputs()
        elif self.input_files:
            write_input_copies(self.out_dir, self.input_files)  # before the manifest names them
        self._write_manifest(self._parts)
        self._done = {i for p in self._parts for i in p.drop_ids}

    def _check_inputs(self) -> None:
        """The folder's input copies are this campaign's, each with its digest (on resume)."""
        if not self.input_files:
            return
        kept = read_input_copies(self.out_dir)
        path = self.out_dir / INPUTS
        if kept is None:
            raise ResultsError(
                f"{path}: missing, so the copies of the scenario's {len(self.input_files)} "
                "input files are not kept; the campaign folder is incomplete (start it anew "
                "with --force, or use another --out)"
            )
        listed = [(f.key, f.name, f.sha256) for f in kept.files]
        if listed != [(f.key, f.name, f.sha256) for f in self.input_files]:
            raise ResultsError(
                f"{path}: lists other input files than this campaign's identity records "
                "(edited, or from another campaign)"
            )

    def _final_verifies(self, final: Path) -> bool:
        """Whether ``final`` is this campaign's complete table; raises when it is readable
        but another campaign's, or unreadable with no manifest to rebuild it from."""
        manifest_exists = (self.parts_dir / MANIFEST).exists()
        try:
            df, meta = read_impacts(final)
        except ResultsError:
            if manifest_exists:
                return False  # rebuilt from the verified parts
            raise
        stored = stored_drop_identity(meta.scenario_text)
        self._holds_it = True
        on_disk = CampaignIdentity(
            scenario_sha256=stored_identity_digest(stored),
            root_seed=meta.root_seed,
            n_drops=meta.n_drops,
            dropsim_version=meta.dropsim_version,
            schema_version=meta.schema_version,
        )
        diff = self._named_differences(on_disk, stored)
        if diff:
            raise CampaignMismatchError(
                f"{final} is a different campaign ({'; '.join(diff)}); "
                "use another --out or delete it"
            )
        ids = df["drop_id"].tolist() if "drop_id" in df.columns else []
        if ids == list(range(self.identity.n_drops)):
            return True
        if manifest_exists or ids == list(range(meta.n_drops)):
            return False  # rebuilt from the parts, or a complete table being grown
        raise ResultsError(
            f"{final}: holds {len(ids)} rows, not drops 0-{self.identity.n_drops - 1} once "
            "each, and there is no parts/ manifest to rebuild it from; delete it or choose "
            "another --out"
        )

    def _verified(self, parts: Sequence[_Part]) -> list[_Part]:
        """The listed parts that verify against the manifest; the others in :attr:`rejected`."""
        kept: list[_Part] = []
        seen: set[int] = set()
        for p in parts:
            why = self._why_not(p, seen)
            if why:
                self.rejected.append(
                    f"{self.parts_dir / p.file}: {why}; its {len(p.drop_ids)} drops are flown again"
                )
            else:
                kept.append(p)
                seen.update(p.drop_ids)
        return kept

    def _why_not(self, part: _Part, seen: set[int]) -> str:
        if not _PART_NAME.fullmatch(part.file):
            return "not a part file name (a manifest entry may only name a file in parts/)"
        path = self.parts_dir / part.file
        if path.is_symlink() or not path.is_file():
            return "missing (or not a regular file)"
        ids = part.drop_ids
        if not ids or any(not 0 <= i < self.identity.n_drops for i in ids):
            return "drop ids outside the campaign"
        if len(set(ids)) != len(ids) or seen.intersection(ids):
            return "drop ids listed twice"
        if part.n_rows not in (-1, len(ids)):
            return "row count differs from its drop ids in the manifest"
        if not part.sha256:
            return "no checksum in the manifest"
        try:
            if file_sha256(path) != part.sha256:
                return "checksum differs from the manifest"
            table = read_parquet(path, columns=["drop_id"])
        except (OSError, pa.ArrowException, KeyError) as exc:
            return f"unreadable ({one_line_text(exc)[:200]})"
        if table.num_rows != len(ids) or table.column("drop_id").to_pylist() != list(ids):
            return "rows differ from the manifest"
        return ""

    # manifest ---------------------------------------------------------------------------

    _stored_identity_text = ""

    def _named_differences(self, on_disk: CampaignIdentity, stored_text: str) -> list[str]:
        """:meth:`CampaignIdentity.differences`, naming the scenario keys that changed."""
        diff = self.identity.differences(on_disk)
        if on_disk.scenario_sha256 != self.identity.scenario_sha256:
            if self.input_files and stored_text and not _INPUT_FILES_LINE.search(stored_text):
                return [
                    f"this scenario names {len(self.input_files)} input files, the campaign on "
                    "disk records none: one started before dropsim kept copies of input files "
                    "cannot be resumed, start it anew with --force"
                ]
            keys = (
                changed_scenario_keys(stored_text, self.scenario_identity_text)
                if stored_text and self.scenario_identity_text
                else []
            )
            if any(k.startswith("input_files.") for k in keys):
                changed = changed_inputs(self.out_dir, self.input_files)
                keys = [k for k in keys if not k.startswith("input_files.")]
                if changed:
                    diff = [d for d in diff if d != "resolved scenario differs"] + changed
            if keys:
                shown = ", ".join(keys[:5]) + (
                    f" and {len(keys) - 5} more" if len(keys) > 5 else ""
                )
                diff = [
                    f"scenario changed at {shown}" if d == "resolved scenario differs" else d
                    for d in diff
                ]
        return diff

    def _read_manifest(self, path: Path) -> tuple[CampaignIdentity, list[_Part]]:
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
            if doc.get("format") != _MANIFEST_FORMAT:
                raise ValueError(f"format {doc.get('format')!r}")
            self._stored_identity_text = str(doc.get("scenario", ""))
            identity = CampaignIdentity(**doc["identity"])
            parts = []
            for p in doc["parts"]:
                ids = self._listed_ids(p["drop_ids"])
                part = _Part(
                    file=str(p["file"]),
                    drop_ids=_compact(ids),
                    sha256=str(p.get("sha256", "")),
                    n_rows=int(p["n_rows"]),
                )
                parts.append(part)
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise ResultsError(
                f"{path}: unreadable campaign manifest ({one_line_text(exc)[:200]})"
            ) from None
        return identity, parts

    def _listed_ids(self, runs: Sequence[Sequence[int]]) -> list[int]:
        """Ids of a manifest entry; none (so the part will not verify) when a run is not
        inside the campaign, which is checked before any run is expanded."""
        n = self.identity.n_drops
        for start, stop in runs:
            if not (isinstance(start, int) and isinstance(stop, int) and 0 <= start < stop <= n):
                return []
        return _from_runs(runs)

    def _write_manifest(self, parts: Sequence[_Part]) -> None:
        """Write the manifest listing ``parts``; only then are they what is on disk."""
        doc = {
            "format": _MANIFEST_FORMAT,
            "identity": asdict(self.identity),
            # the resolved scenario, so that a refused resume can name the keys that changed
            "scenario": self.scenario_identity_text,
        }
        # One line per part keeps the file readable and diffable at thousands of parts.
        head = json.dumps(doc, indent=1)[:-2]
        lines = [p.manifest_line for p in parts]
        text = head + ',\n "parts": [\n  ' + ",\n  ".join(lines) + "\n ]\n}\n"
        path = self.parts_dir / MANIFEST
        try:
            atomic_write(path, lambda f: f.write(text.encode("utf-8")))
        except OSError as exc:
            raise cannot_write(path, exc) from None
        self._parts = list(parts)

    # queries ----------------------------------------------------------------------------

    def completed_ids(self) -> set[int]:
        """Drop ids on disk: in the parts the manifest on disk lists (or every drop when the
        final table is complete)."""
        if self.final_complete:
            return set(range(self.identity.n_drops))
        return set(self._done)

    def missing_ids(self) -> IdRanges:
        """Drop ids of the campaign not yet written, ascending (as runs, never a list the
        size of the campaign); none when the final table is complete."""
        if self.final_complete:
            return IdRanges([])
        runs = []
        start = 0
        for first, stop in _to_runs(self.completed_ids()):
            runs.append(range(start, min(first, self.identity.n_drops)))
            start = stop
        runs.append(range(start, self.identity.n_drops))
        return IdRanges(runs)

    @property
    def part_files(self) -> list[Path]:
        """Paths of the listed parts, in the order they were written."""
        return [self.parts_dir / p.file for p in self._parts]

    # writing ----------------------------------------------------------------------------

    def write_part(self, rows: Sequence[Mapping[str, Any]]) -> Path:
        """Write one chunk of rows as a part, then list it in the manifest.

        Parameters
        ----------
        rows : sequence of mapping
            One record per drop, each with an integer ``drop_id`` not already written, and
            only columns of the store's schema (see :func:`rows_to_table`); written in
            drop-id order.

        Returns
        -------
        Path
            The part file.

        Raises
        ------
        OutputError
            The part or the manifest cannot be written; the drops on disk are unchanged.
        """
        if not rows:
            raise ParameterError("rows", "expected at least one row")
        # in drop-id order, as the manifest lists them (as runs) and checks them on resume
        rows = sorted(rows, key=lambda r: int(r["drop_id"]))
        ids = [int(r["drop_id"]) for r in rows]
        clash = sorted(self._done.intersection(ids))
        if clash or len(set(ids)) != len(ids):
            raise ParameterError("rows", f"drop ids written twice: {clash or ids}")
        name = f"part-{min(ids):08d}-{max(ids):08d}.parquet"
        path = self.parts_dir / name
        try:
            _write_table(path, rows_to_table(rows, self.schema))
        except OSError as exc:
            raise cannot_write(path, exc) from None
        part = _Part(file=name, drop_ids=_compact(ids), sha256=file_sha256(path))
        self._write_manifest([*self._parts, part])
        self._done.update(ids)
        return path

    def finalize(self, metadata: ImpactsMetadata) -> Path:
        """Assemble every listed part into ``out_dir/impacts.parquet``, atomically.

        The columns are the store's schema, in its order (so the layout does not depend on
        how drops were chunked), with the schema's metadata (every column's unit and
        meaning) and ``metadata``.

        Parameters
        ----------
        metadata : ImpactsMetadata
            Written into the file footer.

        Returns
        -------
        Path
            The impacts table.

        Raises
        ------
        ResultsError
            Drops are missing (the campaign is not complete).
        OutputError
            The table cannot be written (the parts stay as they are).
        """
        if self.final_complete:
            return self.out_dir / IMPACTS
        missing = self.missing_ids()
        if missing:
            raise ResultsError(
                f"{self.out_dir}: {len(missing)} of {self.identity.n_drops} drops missing; "
                "resume the campaign to complete it"
            )
        meta = dict(self.schema.metadata or {})
        meta.update(metadata.to_parquet_metadata())
        schema = self.schema.with_metadata(meta)

        def write(f: Any) -> None:
            with pq.ParquetWriter(f, schema) as writer:
                for batch in self._sorted_rows():
                    writer.write_table(batch.replace_schema_metadata(meta))

        path = self.out_dir / IMPACTS
        try:
            atomic_write(path, write)
        except OSError as exc:
            raise cannot_write(path, exc) from None
        return path

    def _read_part(self, path: Path) -> pa.Table:
        try:
            part = read_parquet(path)  # the file's own schema: the campaign's, normally
            if not part.schema.equals(self.schema):
                part = pq.read_table(path, schema=self.schema)  # cast, or say why not
            return part.replace_schema_metadata(self.schema.metadata)
        except (OSError, pa.ArrowException) as exc:
            first = " ".join(str(exc).split())
            raise ResultsError(
                f"{path}: not a part of this campaign's schema ({first}); delete it and "
                "resume to recompute it"
            ) from None

    def _sorted_rows(self) -> Iterator[pa.Table]:
        """Every listed part's rows in drop-id order, about :data:`FINAL_ROW_GROUP` at a time.

        The parts are read in the order of their smallest drop id, one at a time. The rows
        below the next part's smallest id can come from no later part, so they are final;
        the others (a part whose ids reach past the next one's, as after a worker's death
        or a resume) wait for the parts to come. Memory holds a row group and the parts
        that overlap, not the campaign.
        """
        parts = sorted(self._parts, key=lambda p: min(p.drop_ids))
        firsts = [min(p.drop_ids) for p in parts]
        held: pa.Table | None = None  # read, not yet final
        ready: list[pa.Table] = []
        n_ready = 0
        for k, part in enumerate(parts):
            table = self._read_part(self.parts_dir / part.file)
            held = table if held is None else pa.concat_tables([held, table])
            ids = held.column("drop_id").to_pylist()
            if any(a > b for a, b in itertools.pairwise(ids)):  # sorted: kept as is
                held = held.sort_by("drop_id")  # (its import of pyarrow.compute: 0.1 s)
            if k + 1 < len(parts):
                import pyarrow.compute as pc  # here: 0.1 s to import; one part does without

                final = pc.less(held.column("drop_id"), firsts[k + 1])
                ready.append(held.filter(final))
                held = held.filter(pc.invert(final))
            else:
                ready.append(held)
                held = None
            n_ready += ready[-1].num_rows
            if n_ready >= FINAL_ROW_GROUP or held is None:
                yield pa.concat_tables(ready).combine_chunks()
                ready, n_ready = [], 0
        if not parts:
            yield self.schema.empty_table()


@dataclass(frozen=True, kw_only=True)
class PartialCampaign:
    """What the manifest of an unfinished campaign says.

    Attributes
    ----------
    out_dir : Path
    n_done : int
        Drops written so far (in listed parts that exist).
    n_drops : int
        Drops the campaign will have.
    root_seed : int
    dropsim_version : str
    """

    out_dir: Path
    n_done: int
    n_drops: int
    root_seed: int
    dropsim_version: str
    scenario_text: str = ""


def _manifest_doc(out_dir: Path) -> dict[str, Any] | None:
    path = Path(out_dir) / PARTS_DIR / MANIFEST
    if not path.is_file():
        return None
    try:
        doc: dict[str, Any] = json.loads(path.read_text(encoding="utf-8"))
        if doc.get("format") != _MANIFEST_FORMAT:
            raise ValueError(f"format {doc.get('format')!r}")
        doc["identity"] = CampaignIdentity(**doc["identity"])
        doc["parts"] = [
            _Part(file=str(p["file"]), drop_ids=tuple(_from_runs(p["drop_ids"])))
            for p in doc["parts"]
        ]
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ResultsError(f"{path}: unreadable campaign manifest ({exc})") from None
    return doc


def is_unfinished_campaign(path: Path) -> bool:
    """Whether ``path`` is a campaign directory whose final table is missing or holds
    fewer drops than its manifest (running, killed, or being extended)."""
    path = Path(path)
    if not path.is_dir():
        return False
    doc = _manifest_doc(path)
    if doc is None:
        return False
    if not (path / IMPACTS).is_file():
        return True
    try:
        meta = pq.read_schema(path / IMPACTS).metadata or {}
        n_final = int(meta.get((META_PREFIX + "n_drops").encode(), b"-1"))
    except (OSError, ValueError, pa.ArrowException):
        return False  # read_impacts will say what is wrong with it
    return bool(doc["identity"].n_drops != n_final)


def read_partial(out_dir: Path) -> tuple[pd.DataFrame, PartialCampaign]:
    """The drops an unfinished campaign has written so far, sorted by drop id.

    Safe while the campaign runs: a part is complete before the manifest lists it, and the
    manifest is replaced atomically. The rows are those the final table will hold.

    Raises
    ------
    ResultsError
        No manifest, or a listed part that cannot be read.
    """
    import pandas as pd  # here: a campaign flying drops does not need it

    out_dir = Path(out_dir)
    doc = _manifest_doc(out_dir)
    if doc is None:
        raise ResultsError(f"{out_dir}: no campaign manifest ({PARTS_DIR}/{MANIFEST})")
    identity: CampaignIdentity = doc["identity"]
    frames = []
    n_done = 0
    for part in doc["parts"]:
        path = out_dir / PARTS_DIR / part.file
        if not path.is_file():
            continue  # the runner recomputes a vanished part; so is it left out here
        try:
            frames.append(pq.read_table(path).to_pandas())
        except (OSError, pa.ArrowException) as exc:
            raise ResultsError(f"{path}: unreadable part ({_first_line(exc)})") from None
        n_done += len(part.drop_ids)
    df = pd.concat(frames, ignore_index=True, sort=False) if frames else pd.DataFrame()
    if len(df):
        df = df.sort_values("drop_id", kind="stable", ignore_index=True)
    return df, PartialCampaign(
        out_dir=out_dir,
        n_done=n_done,
        n_drops=identity.n_drops,
        root_seed=identity.root_seed,
        dropsim_version=identity.dropsim_version,
        scenario_text=str(doc.get("scenario", "")),
    )


def read_columns(path: Path, names: Iterable[str]) -> pd.DataFrame:
    """Those of the columns ``names`` that the table at ``path`` has, in the order given.

    What the end of a campaign reads of its own final table for the summary statistics: a
    few columns of 10^5 drops are a few MB, the whole table tens.

    Raises
    ------
    ResultsError
        The file cannot be read.
    """
    try:
        present = set(pq.read_schema(path).names)
        table = pq.read_table(path, columns=[n for n in names if n in present])
    except (OSError, pa.ArrowException) as exc:
        raise ResultsError(f"{path}: unreadable table ({_first_line(exc)})") from None
    df: pd.DataFrame = table.to_pandas()
    return df


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def clear_campaign(out_dir: Path) -> int:
    """Delete a campaign's own files in ``out_dir`` (``--force``): the final table, the
    manifest, the parts, the input copies and temporary files; nothing else. Returns the
    files removed."""
    out_dir = Path(out_dir)
    parts = out_dir / PARTS_DIR
    victims = [out_dir / IMPACTS, out_dir / RUN_LOG, out_dir / INPUTS]
    if parts.is_dir():
        victims += [
            p
            for p in parts.iterdir()
            if p.name == MANIFEST
            or (p.name.startswith("part-") and p.suffix == ".parquet")
            or is_temp_file(p)
        ]
    if out_dir.is_dir():
        victims += [p for p in out_dir.iterdir() if is_temp_file(p)]
    removed = 0
    for p in victims:
        try:
            p.unlink()
            removed += 1
        except FileNotFoundError:
            pass
        except OSError as exc:
            raise ResultsError(f"{p}: cannot remove ({exc.strerror})") from None
    with contextlib.suppress(OSError):
        parts.rmdir()
    return removed
