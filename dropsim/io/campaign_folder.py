"""A campaign's folder: what identifies the campaign, and what the folder keeps beside its table.

Layout of a campaign's output directory::

    out_dir/
      .dropsim.lock                     held (flock) by the one process writing the folder
                                        (dropsim.io.atomic.lock_folder)
      parts/                            the drops done so far (dropsim.io.parts)
        manifest.json                   campaign identity; per part its drop ids, row count
                                        and SHA-256
        part-00000000-00000099.parquet  rows of one chunk of drops (first-last drop id)
      inputs.zip                        a copy of every file the scenario names: index.json
                                        (each file's key, name, size and SHA-256) and
                                        the copies, named <sha256>.csv, .yaml, ...
      run_log.json                      wall time of each invocation that flew drops
      impacts.parquet                   every drop, sorted by drop_id, self-describing
                                        (dropsim.io.impacts_table)

Two runs are the same campaign, and so resumable into one table, when their
:class:`CampaignIdentity` is the same: the digest of the resolved scenario the drops depend on,
the root seed, the number of drops (which may grow), the dropsim and schema versions. The
folders of campaigns that sweeps and tuning write are described by a manifest of their own
(:func:`check_folder_manifest`) and Parquet tables that carry their description
(:func:`write_described_table`).
"""

from __future__ import annotations

import hashlib
import json
import posixpath
import re
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import pyarrow as pa
import pyarrow.parquet as pq

from dropsim._version import __version__
from dropsim.io.atomic import ResultsError, atomic_write, cannot_write, cut_text, one_line_text
from dropsim.io.impacts_schema import SCHEMA_VERSION
from dropsim.io.impacts_table import ImpactsMetadata, read_impacts

if TYPE_CHECKING:  # pandas is imported where a frame is made (pyarrow's to_pandas)
    import pandas as pd

    from dropsim.scenario import InputFile, Scenario


INPUTS = "inputs.zip"

#: The index of the input copies, inside ``inputs.zip``.
INPUT_INDEX = "index.json"

_INPUTS_FORMAT = "dropsim-campaign-inputs/1"

#: File of the run log beside the impacts table.
RUN_LOG = "run_log.json"


class CampaignMismatchError(ResultsError):
    """The output directory holds a different campaign than the one asked for."""


def scenario_sha256(scenario_text: str) -> str:
    """SHA-256 hex digest of the scenario text (UTF-8)."""
    return hashlib.sha256(scenario_text.encode("utf-8")).hexdigest()


@dataclass(frozen=True, kw_only=True)
class CampaignIdentity:
    """What makes two runs the same campaign (and so resumable into one table).

    Attributes
    ----------
    scenario_sha256 : str
        Digest of the resolved scenario the drops depend on (:func:`stored_identity_digest`).
    root_seed : int
        Root of every drop's seed sequence.
    n_drops : int
        Number of drops in the campaign.
    dropsim_version : str
        ``__version__`` of the run.
    schema_version : int
        :data:`SCHEMA_VERSION` of the run.
    """

    scenario_sha256: str
    root_seed: int
    n_drops: int
    dropsim_version: str
    schema_version: int = SCHEMA_VERSION

    @classmethod
    def of(cls, scenario_text: str, *, root_seed: int, n_drops: int) -> CampaignIdentity:
        """Identity of a campaign of this scenario text run by this dropsim.

        The digest is that of the resolved scenario in the text, parsed, without its
        ``campaign`` defaults (:func:`stored_identity_digest`): comments and layout do not
        count.
        """
        return cls(
            scenario_sha256=stored_identity_digest(scenario_text),
            root_seed=int(root_seed),
            n_drops=int(n_drops),
            dropsim_version=__version__,
        )

    def differences(self, other: CampaignIdentity) -> list[str]:
        """Human-readable list of the fields that differ (empty when the same campaign).

        ``self`` is the campaign requested, ``other`` the one on disk. More drops than on
        disk is no difference: a campaign grows by its next drop ids (:func:`can_grow`).
        """
        out = []
        for name, mine in asdict(self).items():
            theirs = getattr(other, name)
            if name == "n_drops" and mine > theirs:
                continue
            if mine != theirs:
                if name == "scenario_sha256":
                    out.append("resolved scenario differs")
                elif name == "n_drops":
                    out.append(
                        f"n_drops {theirs!r} on disk vs {mine!r} requested: a campaign can "
                        f"grow, not shrink, so --drops {theirs} or more"
                    )
                else:
                    out.append(f"{name} {theirs!r} on disk vs {mine!r} requested")
        return out


def is_complete_table(path: Path, identity: CampaignIdentity) -> bool:
    """Whether ``path`` is a readable final table of this campaign holding every drop once.

    Parameters
    ----------
    path : Path
        An ``impacts.parquet``.
    identity : CampaignIdentity
        The campaign it should hold.
    """
    try:
        df, meta = read_impacts(path)
    except ResultsError:
        return False
    on_disk = CampaignIdentity(
        scenario_sha256=stored_identity_digest(meta.scenario_text),
        root_seed=meta.root_seed,
        n_drops=meta.n_drops,
        dropsim_version=meta.dropsim_version,
        schema_version=meta.schema_version,
    )
    if identity.differences(on_disk) or "drop_id" not in df.columns:
        return False
    return bool(df["drop_id"].tolist() == list(range(identity.n_drops)))


def stored_scenario(results: Path, meta: ImpactsMetadata) -> Scenario:
    """The scenario of a campaign's table, rebuilt from its stored text and, where it names
    files, from the copies its folder keeps (each checked against its digest).

    Parameters
    ----------
    results : Path
        The campaign folder, or the ``impacts.parquet`` in it.
    meta : ImpactsMetadata
        The table's metadata (:func:`read_impacts`).

    Raises
    ------
    ResultsError
        The folder's input copies are unreadable, missing or differ from their digests.
    dropsim.io.fields.ScenarioError
        The stored scenario cannot be read (or names files the folder does not keep).
    """
    from dropsim.io.scenario_identity import scenario_from_stored_text

    path = Path(results)
    copies = read_input_copies(path if path.is_dir() else path.parent)
    return scenario_from_stored_text(meta.scenario_text, str(results), copies=copies)


def stored_drop_identity(scenario_text: str) -> str:
    """The resolved scenario part of a table's stored scenario text (all of it if none)."""
    from dropsim.io.scenario_identity import resolved_part

    return resolved_part(scenario_text) or scenario_text


def stored_identity_digest(scenario_text: str) -> str:
    """Digest of the drops' identity in a table's stored scenario text (the
    ``scenario_sha256`` a campaign of the same resolved scenario has)."""
    from dropsim.io.scenario_identity import drop_identity_digest

    return drop_identity_digest(stored_drop_identity(scenario_text))


def changed_scenario_keys(old_text: str, new_text: str) -> list[str]:
    from dropsim.io.scenario_identity import changed_keys

    return changed_keys(old_text, new_text)


#: The only copy names followed: a digest and a short suffix (no separators, no ``..``).
_COPY_NAME = re.compile(r"(?P<sha>[0-9a-f]{64})(\.[A-Za-z0-9]{1,10})?")

#: Largest copy read back from an archive [bytes] (the largest input a scenario reads is a
#: 1 MB sounding; this only bounds what a crafted archive can make dropsim inflate).
MAX_COPY_BYTES = 64 << 20

#: The archive's members carry this date, so that the same inputs give the same bytes.
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def _copy_name(f: InputFile) -> str:
    suffix = posixpath.splitext(f.name)[1]
    return f.sha256 + (suffix if re.fullmatch(r"\.[A-Za-z0-9]{1,10}", suffix) else "")


def _index_text(files: Sequence[InputFile]) -> str:
    from dropsim.scenario import input_files_digest

    entries = [
        {
            "key": f.key,
            "name": f.name,
            "size_bytes": f.size_bytes,
            "sha256": f.sha256,
            "copy": _copy_name(f),
        }
        for f in files
    ]
    head = json.dumps({"format": _INPUTS_FORMAT, "sha256": input_files_digest(files)}, indent=1)
    lines = [json.dumps(e, ensure_ascii=False) for e in entries]
    return head[:-2] + ',\n "files": [\n  ' + ",\n  ".join(lines) + "\n ]\n}\n"


def write_input_copies(out_dir: Path, files: Sequence[InputFile]) -> None:
    """Keep a copy of each input file in ``out_dir/inputs.zip``, with their index.

    The archive holds ``index.json`` (each file's key, name, size, SHA-256 and copy) and one
    member per distinct file, named by its SHA-256; it is one file written atomically (a
    campaign of 10,000 ensemble members writes one file, not 10,000). Each copy is made
    from the file the scenario read (``path``) and must have the digest it was read with.

    Raises
    ------
    ResultsError
        A file changed (or vanished) since the scenario was read.
    OutputError
        The archive cannot be written.
    """
    import zipfile

    data: dict[str, bytes] = {}
    for f in files:
        name = _copy_name(f)
        if name in data:
            continue
        try:
            content = Path(f.path).read_bytes()
        except OSError as exc:
            raise ResultsError(
                f"{f.path}: cannot read the input file {f.name} ({f.key}) to keep its copy "
                f"({exc.strerror or exc})"
            ) from None
        if hashlib.sha256(content).hexdigest() != f.sha256:
            raise ResultsError(
                f"{f.path}: the input file {f.name} ({f.key}) changed after the scenario was "
                "read; run the command again"
            )
        data[name] = content

    def write(out: IO[bytes]) -> None:
        with zipfile.ZipFile(out, "w", compression=zipfile.ZIP_DEFLATED) as z:
            for member, content in [(INPUT_INDEX, _index_text(files).encode()), *data.items()]:
                info = zipfile.ZipInfo(member, date_time=_ZIP_DATE)
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                z.writestr(info, content)

    path = Path(out_dir) / INPUTS
    try:
        atomic_write(path, write)
    except OSError as exc:
        raise cannot_write(path, exc) from None


class InputCopies:
    """The input copies a campaign folder keeps (``inputs.zip``), every one checked against
    its digest when read (:func:`read_input_copies`).

    Attributes
    ----------
    files : tuple of InputFile
        In the order the scenario names them; ``path`` names the copy
        (``OUT/inputs.zip:<sha256>.csv``).
    """

    def __init__(self, files: Sequence[InputFile], contents: Mapping[str, bytes]) -> None:
        self.files = tuple(files)
        self._contents = dict(contents)  # sha256 -> bytes

    def read(self, f: InputFile) -> bytes:
        """The bytes of the copy of ``f`` (one of :attr:`files`)."""
        return self._contents[f.sha256]


def read_input_copies(out_dir: Path) -> InputCopies | None:
    """The input copies a campaign folder keeps, each checked against its digest.

    Returns
    -------
    InputCopies or None
        None when the folder keeps none (a scenario that names no file, or a folder written
        before copies were kept).

    Raises
    ------
    ResultsError
        One line: the archive or its index is unreadable or not dropsim's, its digest is not
        that of the files it lists, or a copy is missing or differs from its digest (edited
        or damaged).
    """
    import zipfile

    from dropsim.scenario import InputFile, input_files_digest

    path = Path(out_dir) / INPUTS
    if not path.exists():
        return None
    try:
        with zipfile.ZipFile(path) as z:
            with z.open(INPUT_INDEX) as index:
                doc = json.loads(index.read(MAX_COPY_BYTES + 1).decode("utf-8"))
            if doc.get("format") != _INPUTS_FORMAT:
                raise ValueError(f"format {doc.get('format')!r}")
            files = [
                InputFile(
                    key=str(e["key"]),
                    name=str(e["name"]),
                    sha256=str(e["sha256"]),
                    size_bytes=int(e["size_bytes"]),
                    path=f"{path}:{e['copy']}",
                )
                for e in doc["files"]
            ]
            copies = [str(e["copy"]) for e in doc["files"]]
            if doc.get("sha256") != input_files_digest(files):
                raise ResultsError(f"{path}: the index's digest is not that of the files it lists")
            contents: dict[str, bytes] = {}
            for f, copy in zip(files, copies, strict=True):
                match = _COPY_NAME.fullmatch(copy)
                if match is None or match["sha"] != f.sha256:
                    raise ResultsError(f"{path}: {cut_text(copy, 120)} is not the copy of {f.name}")
                if f.sha256 in contents:
                    continue
                try:
                    with z.open(copy) as member:
                        content = member.read(MAX_COPY_BYTES + 1)
                except KeyError:
                    raise ResultsError(
                        f"{path}: no copy of the input file {cut_text(f.name, 120)} ({f.key}); "
                        "the archive is incomplete"
                    ) from None
                if hashlib.sha256(content).hexdigest() != f.sha256:
                    raise ResultsError(
                        f"{path}: the copy of the input file {cut_text(f.name, 120)} ({f.key}) "
                        "differs from its digest (edited or damaged)"
                    )
                contents[f.sha256] = content
    except ResultsError:
        raise
    except (OSError, ValueError, KeyError, TypeError, AttributeError, zipfile.BadZipFile) as exc:
        raise ResultsError(
            f"{path}: unreadable archive of the input copies ({one_line_text(exc)[:200]})"
        ) from None
    return InputCopies(files, contents)


def changed_inputs(out_dir: Path, files: Sequence[InputFile]) -> list[str]:
    """The input files that differ from those a campaign folder keeps, one phrase each."""
    try:
        kept = read_input_copies(out_dir)
    except ResultsError:
        kept = None
    old = {(f.key, f.name): f.sha256 for f in (kept.files if kept else ())}
    new = {(f.key, f.name): f.sha256 for f in files}
    out = []
    for (key, name), sha in new.items():
        if (key, name) not in old:
            out.append(f"input file {cut_text(name, 120)} ({key}) is new")
        elif old[(key, name)] != sha:
            out.append(f"input file {cut_text(name, 120)} ({key}) changed")
    out += [f"input file {cut_text(n, 120)} ({k}) is gone" for k, n in old if (k, n) not in new]
    return out


def read_run_log(out_dir: Path) -> list[dict[str, Any]]:
    """The entries of a campaign's run log (empty when there is none or it is unreadable)."""
    path = Path(out_dir) / RUN_LOG
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return []
    runs = doc.get("runs") if isinstance(doc, dict) else None
    return [dict(r) for r in runs if isinstance(r, dict)] if isinstance(runs, list) else []


def append_run_log(out_dir: Path, entry: Mapping[str, Any]) -> None:
    """Add one invocation (wall time, drops flown, backend...) to the run log, atomically."""
    runs = [*read_run_log(out_dir), dict(entry)]
    text = json.dumps({"format": "dropsim-run-log/1", "runs": runs}, indent=1) + "\n"
    atomic_write(Path(out_dir) / RUN_LOG, lambda f: f.write(text.encode("utf-8")))


def check_folder_manifest(
    out_dir: Path,
    manifest: str,
    children: str,
    description: Mapping[str, Any],
    *,
    resume: bool,
    noun: str,
    manifest_kind: str,
    children_noun: str,
    mismatch: type[ResultsError],
) -> None:
    """Refuse a folder of campaigns (a sweep's, a search's) that this command may not use.

    A folder without ``manifest`` may be used unless it already holds ``children`` and this
    is no ``resume``; a folder with one only on ``resume``, and only if every key of
    ``description`` but ``scenario_file`` is as recorded (else ``mismatch``).
    """
    path = out_dir / manifest
    if not path.exists():
        if not resume and (out_dir / children).exists():
            raise ResultsError(
                f"{out_dir} already holds {children_noun}; pass --resume to continue, or "
                "choose another --out"
            )
        return
    if not resume:
        raise ResultsError(
            f"{out_dir} already holds a {noun}; pass --resume to continue it, or choose "
            "another --out"
        )
    try:
        on_disk = json.loads(path.read_text("utf-8"))
    except (OSError, ValueError) as exc:
        raise ResultsError(f"{path}: unreadable {manifest_kind} manifest ({exc})") from None
    if not isinstance(on_disk, dict):
        raise ResultsError(f"{path}: unreadable {manifest_kind} manifest (not a mapping)")
    differ = [k for k in description if on_disk.get(k) != description[k] and k != "scenario_file"]
    if differ:
        raise mismatch(
            f"{out_dir} holds a different {noun} ({', '.join(differ)} differ); use another "
            "--out or delete it"
        )


def write_described_table(path: Path, df: pd.DataFrame, metadata: Mapping[bytes, bytes]) -> None:
    """``df`` as a Parquet table at ``path``, written atomically, with ``metadata`` added to
    its schema's (a sweep's or a search's description)."""
    table = pa.Table.from_pandas(df, preserve_index=False)
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **metadata})
    atomic_write(path, lambda f: pq.write_table(table, f))


def read_described_table(path: Path, key: str, what: str) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A Parquet table written by :func:`write_described_table` and the JSON description it
    holds under the metadata ``key``; ``what`` names the table in messages.

    Raises
    ------
    ResultsError
        Not readable, or without that metadata.
    """
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise ResultsError(f"{path}: cannot read the {what} ({exc})") from None
    raw = (table.schema.metadata or {}).get(key.encode())
    if raw is None:
        raise ResultsError(f"{path}: not a {what} (no {key} metadata)")
    return table.to_pandas(), json.loads(raw)
