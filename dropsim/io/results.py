"""Campaign results on disk: Parquet parts with a manifest, and the final impacts table.

Layout of a campaign's output directory::

    out_dir/
      .dropsim.lock                     held (flock) by the one process writing the folder
      parts/
        manifest.json                   campaign identity; per part its drop ids, row count
                                        and SHA-256
        part-00000000-00000099.parquet  rows of one chunk of drops (first-last drop id)
      inputs.zip                        a copy of every file the scenario names: index.json
                                        (each file's key, name, size and SHA-256) and
                                        the copies, named <sha256>.csv, .yaml, ...
      impacts.parquet                   every drop, sorted by drop_id, self-describing

Every file is written atomically: to a temporary file in the same directory (named
``.<name>.<random>.tmp``), flushed and fsynced, then moved into place with
:func:`os.replace`, and the directory fsynced. A campaign killed at any instant therefore
leaves only complete parts, a manifest that names a subset of them, and perhaps orphan
temporary files, which are ignored (and removed on resume). The manifest is the only source
of truth about what is done: a part file it does not list is ignored and recomputed, and a
listed part is trusted only when it verifies (a plain file name inside ``parts/``, the
SHA-256, row count and drop ids the manifest gives); one that does not is flown again.

Only one process writes a campaign folder at a time: :func:`lock_folder` takes an exclusive
``flock`` on ``.dropsim.lock`` for the whole campaign (the kernel releases it when the holder
dies, even by ``kill -9``). Readers take no lock.

The final ``impacts.parquet`` carries in its file key-value metadata the scenario text, the
root seed, the number of drops, the dropsim version, :data:`SCHEMA_VERSION` and the versions
of Python, numpy, scipy and numba that computed it; its columns are declared in
:mod:`dropsim.io.impacts_schema` (type, unit and meaning of each, stored in the file too), and
:func:`read_impacts` checks a file against that declaration.
"""

from __future__ import annotations

import bisect
import contextlib
import errno
import hashlib
import json
import math
import operator
import os
import platform
import posixpath
import re
import secrets
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass
from importlib import metadata as _metadata
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from dropsim._version import __version__
from dropsim.errors import ParameterError
from dropsim.io.impacts_schema import DECLARED_IN, SCHEMA_VERSION, validate_impacts_schema

if TYPE_CHECKING:
    from dropsim.scenario import InputFile, Scenario

# SCHEMA_VERSION is declared with the columns; results.SCHEMA_VERSION is the same number.

#: File names inside a campaign directory.
PARTS_DIR = "parts"
MANIFEST = "manifest.json"
INPUTS = "inputs.zip"
#: The index of the input copies, inside ``inputs.zip``.
INPUT_INDEX = "index.json"
IMPACTS = "impacts.parquet"
LOCK_FILE = ".dropsim.lock"
#: Key prefix of dropsim's entries in the Parquet file metadata.
META_PREFIX = "dropsim."
_MANIFEST_FORMAT = "dropsim-campaign-manifest/1"
_INPUTS_FORMAT = "dropsim-campaign-inputs/1"


class ResultsError(Exception):
    """A results file or directory that cannot be used; the message is one line."""


class CampaignMismatchError(ResultsError):
    """The output directory holds a different campaign than the one asked for."""


def _cut(text: str, limit: int = 80) -> str:
    one = " ".join(text.split())
    return one if len(one) <= limit else one[: limit - 3] + "..."


class OutputError(ResultsError):
    """A file or folder of the output cannot be written (full disk, file-size limit,
    read-only folder, a folder in use by another campaign); the message names the path and
    the reason on one line."""


class FolderLockedError(OutputError):
    """Another process holds the output folder's lock."""


def _cannot_write(path: Path, exc: OSError) -> OutputError:
    reason = exc.strerror or _one_line_text(exc)
    return OutputError(f"{path}: cannot write ({reason})")


def _one_line_text(exc: BaseException) -> str:
    return " ".join(str(exc).split()) or type(exc).__name__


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
        ``dropsim.__version__`` of the run.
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


@dataclass(frozen=True, kw_only=True)
class ImpactsMetadata:
    """The self-description stored in ``impacts.parquet``.

    Attributes
    ----------
    scenario_text : str
        The scenario file's text, verbatim.
    root_seed : int
    n_drops : int
    dropsim_version : str
    schema_version : int
    python_version, numpy_version, scipy_version, numba_version : str
        The environment that computed the table (``environment_versions``); their last
        bits can move a table's values, so a table says what made it. Empty when read from
        a table written before they were recorded.
    numerics_pin : str
        The CPU kernels numpy and OpenBLAS were pinned to (``dropsim._numerics.pin_state()``),
        or why none were; empty in a table written before it was recorded. A drop's
        arithmetic does not go through either library (dropsim/_fixed_order.py), so this is a
        record, not a condition of reproducing the table.
    libm : str
        The C library whose math functions the drops called, with a fingerprint of those
        functions (``dropsim._numerics.libm()``): glibc picks other variants on CPUs without
        FMA, which differ in the last bit of a few values in 100,000.
    numba_target : str
        The CPU the compiled kernels were built for and how (``dropsim._numerics.numba_target()``).
        Both empty in a table written before they were recorded.
    """

    scenario_text: str
    root_seed: int
    n_drops: int
    dropsim_version: str
    schema_version: int
    python_version: str = ""
    numpy_version: str = ""
    scipy_version: str = ""
    numba_version: str = ""
    numerics_pin: str = ""
    libm: str = ""
    numba_target: str = ""

    def to_parquet_metadata(self) -> dict[bytes, bytes]:
        """Key-value pairs for the Parquet footer."""
        return {(META_PREFIX + k).encode(): str(v).encode("utf-8") for k, v in asdict(self).items()}

    @classmethod
    def from_parquet_metadata(cls, meta: Mapping[bytes, bytes], source: str) -> ImpactsMetadata:
        """Parse the footer written by :meth:`to_parquet_metadata`."""
        try:
            values = {
                k.decode("utf-8")[len(META_PREFIX) :]: v.decode("utf-8")
                for k, v in meta.items()
                if k.startswith(META_PREFIX.encode())
            }
        except UnicodeDecodeError as exc:
            raise ResultsError(
                f"{source}: not a dropsim impacts table (metadata is not UTF-8 text: byte "
                f"{exc.start})"
            ) from None
        missing = [k for k in _REQUIRED_KEYS if k not in values]
        if missing:
            raise ResultsError(
                f"{source}: not a dropsim impacts table (metadata {META_PREFIX}{missing[0]} "
                "missing)"
            )
        return cls(
            scenario_text=values["scenario_text"],
            root_seed=_metadata_integer(values, "root_seed", 0, source),
            n_drops=_metadata_integer(values, "n_drops", 1, source),
            dropsim_version=values["dropsim_version"],
            schema_version=_metadata_integer(values, "schema_version", 1, source),
            **{k: values.get(k, "") for k in _VERSION_KEYS},
        )


#: The metadata every impacts table holds.
_REQUIRED_KEYS = ("scenario_text", "root_seed", "n_drops", "dropsim_version", "schema_version")


def _metadata_integer(values: Mapping[str, str], key: str, low: int, source: str) -> int:
    """An integer of a table's metadata, ``low`` to 2**63 - 1 (a signed 64-bit column), or a
    one-line error naming the key."""
    text = values[key]
    value = None
    if re.fullmatch(r"[0-9]{1,19}", text.strip()):
        value = int(text)
    if value is None or not low <= value <= 2**63 - 1:
        raise ResultsError(
            f"{source}: metadata {META_PREFIX}{key}: expected an integer {low} to 2**63 - 1, "
            f"got {_cut(repr(text))}"
        )
    return value


_VERSION_KEYS = (
    "python_version",
    "numpy_version",
    "scipy_version",
    "numba_version",
    "numerics_pin",
    "libm",
    "numba_target",
)


def json_safe(value: Any) -> Any:
    """``value`` as strict JSON takes it: numpy scalars as Python numbers, every non-finite
    float ``null`` (JSON has no NaN), through dicts, lists and tuples."""
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value


def environment_versions() -> dict[str, str]:
    """Versions of Python and of the numerical libraries in this environment.

    Returns
    -------
    dict
        ``python_version``, ``numpy_version``, ``scipy_version`` and ``numba_version``, as
        :class:`ImpactsMetadata` takes them (read from the installed distributions, without
        importing them), ``numerics_pin``, the CPU kernels they were pinned to, ``libm``,
        the C library and its math functions' fingerprint, and ``numba_target``.
    """
    from dropsim import _numerics

    out = {"python_version": platform.python_version()}
    for dist in ("numpy", "scipy", "numba"):
        try:
            out[f"{dist}_version"] = _metadata.version(dist)
        except _metadata.PackageNotFoundError:  # pragma: no cover - all are dependencies
            out[f"{dist}_version"] = "not installed"
    out["numerics_pin"] = _numerics.pin_state()
    out["libm"] = _numerics.libm()
    out["numba_target"] = _numerics.numba_target()
    return out


# -- the folder lock --------------------------------------------------------------------------


@contextlib.contextmanager
def lock_folder(folder: Path) -> Iterator[Path]:
    """Hold the exclusive write lock of a campaign folder for the duration.

    The folder is created if absent. The lock is an ``flock`` on ``folder/.dropsim.lock``,
    which holds the holder's pid; the kernel releases it when the holder exits or is
    killed, so a campaign killed with ``kill -9`` can be resumed at once. Where ``fcntl`` is
    not available (Windows) no lock is taken.

    Parameters
    ----------
    folder : Path
        The campaign's output folder.

    Yields
    ------
    Path
        The folder.

    Raises
    ------
    FolderLockedError
        Another process holds the lock (the message names its pid).
    OutputError
        The folder or its lock file cannot be created.
    """
    folder = Path(folder)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise _cannot_write(folder, exc) from None
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        yield folder
        return
    path = folder / LOCK_FILE
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise _cannot_write(path, exc) from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as exc:
            if exc.errno not in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise _cannot_write(path, exc) from None
            holder = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
            who = f"pid {holder}" if holder.isdigit() else "a process that is starting"
            raise FolderLockedError(
                f"{folder}: in use by another dropsim campaign ({who}); wait for it to end "
                "or choose another --out"
            ) from None
        with contextlib.suppress(OSError):  # the pid is for messages only
            os.ftruncate(fd, 0)
            os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
        yield folder
    finally:
        os.close(fd)  # releases the lock


# -- atomic files -----------------------------------------------------------------------------


def _fsync_dir(directory: Path) -> None:
    """Make a rename in ``directory`` durable (no-op where directories cannot be opened)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path: Path, write: Callable[[IO[bytes]], object]) -> None:
    """Write a file so that ``path`` is either absent, the old file, or complete.

    Parameters
    ----------
    path : Path
        Destination.
    write : callable
        Writes the content to the binary file object it is given.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    # O_EXCL: never share a temporary file; mode 0o666 lets the umask decide, as for open().
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    _fsync_dir(path.parent)


def is_temp_file(path: Path) -> bool:
    """Whether ``path`` is one of :func:`atomic_write`'s temporary files."""
    return path.name.startswith(".") and path.name.endswith(".tmp")


def _write_table(path: Path, table: pa.Table) -> None:
    atomic_write(path, lambda f: pq.write_table(table, f))


def rows_to_table(rows: Sequence[Mapping[str, Any]], schema: pa.Schema) -> pa.Table:
    """Rows (one mapping per drop) as a table of exactly ``schema``'s columns, in its order.

    A key missing from a row is null there (the inputs of a drop whose sampling failed).

    Raises
    ------
    ValueError
        A row has a key that is not a column of ``schema``, or a value of the wrong type
        (one line naming the column).
    """
    names = set(schema.names)
    for r in rows:
        extra = sorted(set(r) - names)
        if extra:
            raise ValueError(
                f"row of drop {r.get('drop_id')!r}: column {extra[0]!r} is not declared in the "
                f"impacts schema ({DECLARED_IN})"
            )
    arrays = []
    for f in schema:
        try:
            arrays.append(pa.array([r.get(f.name) for r in rows], type=f.type))
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, OverflowError) as exc:
            first = " ".join(str(exc).split())
            raise ValueError(f"column {f.name!r}: expected {f.type} values ({first})") from None
    return pa.Table.from_arrays(arrays, schema=schema)


# -- id runs ----------------------------------------------------------------------------------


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


# -- the input files: a copy of every file the scenario names ---------------------------------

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
        raise _cannot_write(path, exc) from None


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
                    raise ResultsError(f"{path}: {_cut(copy, 120)} is not the copy of {f.name}")
                if f.sha256 in contents:
                    continue
                try:
                    with z.open(copy) as member:
                        content = member.read(MAX_COPY_BYTES + 1)
                except KeyError:
                    raise ResultsError(
                        f"{path}: no copy of the input file {_cut(f.name, 120)} ({f.key}); "
                        "the archive is incomplete"
                    ) from None
                if hashlib.sha256(content).hexdigest() != f.sha256:
                    raise ResultsError(
                        f"{path}: the copy of the input file {_cut(f.name, 120)} ({f.key}) "
                        "differs from its digest (edited or damaged)"
                    )
                contents[f.sha256] = content
    except ResultsError:
        raise
    except (OSError, ValueError, KeyError, TypeError, AttributeError, zipfile.BadZipFile) as exc:
        raise ResultsError(
            f"{path}: unreadable archive of the input copies ({_one_line_text(exc)[:200]})"
        ) from None
    return InputCopies(files, contents)


def _changed_inputs(out_dir: Path, files: Sequence[InputFile]) -> list[str]:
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
            out.append(f"input file {_cut(name, 120)} ({key}) is new")
        elif old[(key, name)] != sha:
            out.append(f"input file {_cut(name, 120)} ({key}) changed")
    out += [f"input file {_cut(n, 120)} ({k}) is gone" for k, n in old if (k, n) not in new]
    return out


# -- the parts store --------------------------------------------------------------------------

#: The line of a stored resolved scenario that records its input files' digest.
_INPUT_FILES_LINE = re.compile(r"^input_files:", re.MULTILINE)


@dataclass(frozen=True)
class _Part:
    file: str
    drop_ids: tuple[int, ...]
    sha256: str = ""
    n_rows: int = -1  # as listed; -1: the length of drop_ids


#: The only part file names that are followed (no separators, no ``..``, no links out).
_PART_NAME = re.compile(r"part-\d{8}-\d{8}\.parquet")


def file_sha256(path: Path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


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
            raise _cannot_write(self.parts_dir, exc) from None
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
        stored = _stored_drop_identity(meta.scenario_text)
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
            table = pq.read_table(path, columns=["drop_id"])
        except (OSError, pa.ArrowException, KeyError) as exc:
            return f"unreadable ({_one_line_text(exc)[:200]})"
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
                _changed_scenario_keys(stored_text, self.scenario_identity_text)
                if stored_text and self.scenario_identity_text
                else []
            )
            if any(k.startswith("input_files.") for k in keys):
                changed = _changed_inputs(self.out_dir, self.input_files)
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
                    drop_ids=tuple(ids),
                    sha256=str(p.get("sha256", "")),
                    n_rows=int(p["n_rows"]),
                )
                parts.append(part)
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            raise ResultsError(
                f"{path}: unreadable campaign manifest ({_one_line_text(exc)[:200]})"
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
            "parts": [
                {
                    "file": p.file,
                    "n_rows": len(p.drop_ids),
                    "sha256": p.sha256,
                    "drop_ids": _to_runs(p.drop_ids),
                }
                for p in parts
            ],
        }
        # One line per part keeps the file readable and diffable at thousands of parts.
        head = json.dumps({k: v for k, v in doc.items() if k != "parts"}, indent=1)[:-2]
        lines = [json.dumps(p, separators=(", ", ": ")) for p in doc["parts"]]
        text = head + ',\n "parts": [\n  ' + ",\n  ".join(lines) + "\n ]\n}\n"
        path = self.parts_dir / MANIFEST
        try:
            atomic_write(path, lambda f: f.write(text.encode("utf-8")))
        except OSError as exc:
            raise _cannot_write(path, exc) from None
        self._parts = list(parts)

    # queries ----------------------------------------------------------------------------

    def completed_ids(self) -> set[int]:
        """Drop ids on disk: in the parts the manifest on disk lists (or every drop when the
        final table is complete)."""
        if self.final_complete:
            return set(range(self.identity.n_drops))
        return {i for p in self._parts for i in p.drop_ids}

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
            only columns of the store's schema (see :func:`rows_to_table`).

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
        ids = [int(r["drop_id"]) for r in rows]
        done = self.completed_ids()
        clash = sorted(set(ids) & done)
        if clash or len(set(ids)) != len(ids):
            raise ParameterError("rows", f"drop ids written twice: {clash or ids}")
        name = f"part-{min(ids):08d}-{max(ids):08d}.parquet"
        path = self.parts_dir / name
        try:
            _write_table(path, rows_to_table(rows, self.schema))
        except OSError as exc:
            raise _cannot_write(path, exc) from None
        part = _Part(file=name, drop_ids=tuple(ids), sha256=file_sha256(path))
        self._write_manifest([*self._parts, part])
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
        tables = []
        for f in sorted(self.part_files):
            try:
                tables.append(pq.read_table(f, schema=self.schema))
            except (OSError, pa.ArrowException) as exc:
                first = " ".join(str(exc).split())
                raise ResultsError(
                    f"{f}: not a part of this campaign's schema ({first}); delete it and "
                    "resume to recompute it"
                ) from None
        table = pa.concat_tables(tables) if tables else self.schema.empty_table()
        table = table.sort_by("drop_id")
        meta = dict(self.schema.metadata or {})
        meta.update(metadata.to_parquet_metadata())
        table = table.replace_schema_metadata(meta)
        path = self.out_dir / IMPACTS
        try:
            _write_table(path, table)
        except OSError as exc:
            raise _cannot_write(path, exc) from None
        return path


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


# -- reading and exporting ------------------------------------------------------------------


def read_impacts(path: Path) -> tuple[pd.DataFrame, ImpactsMetadata]:
    """Read an impacts table and its self-description.

    Parameters
    ----------
    path : Path
        An ``impacts.parquet`` written by a campaign (or a campaign directory holding one).

    Returns
    -------
    (pandas.DataFrame, ImpactsMetadata)

    Raises
    ------
    ResultsError
        One line: the file is missing, not Parquet, lacks dropsim's metadata, or its columns
        are not those of :data:`dropsim.io.impacts_schema.IMPACT_COLUMNS` (a missing or
        unknown column, or one of the wrong type; the message names the file and column).
    """
    path = Path(path)
    if path.is_dir():
        path = path / IMPACTS
    if not path.is_file():
        raise ResultsError(f"{path}: no such impacts file")
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ResultsError(f"{path}: not a readable Parquet file ({first_line})") from None
    meta = ImpactsMetadata.from_parquet_metadata(table.schema.metadata or {}, str(path))
    if meta.schema_version > SCHEMA_VERSION:
        raise ResultsError(
            f"{path}: schema version {meta.schema_version} is newer than this dropsim "
            f"({__version__}) reads ({SCHEMA_VERSION}); upgrade dropsim"
        )
    problems = validate_impacts_schema(table.schema, str(path))
    if problems:
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        raise ResultsError(problems[0] + more)
    df = table.to_pandas()
    _check_rows(df, meta, path)
    return df, meta


def _check_rows(df: pd.DataFrame, meta: ImpactsMetadata, path: Path) -> None:
    """A complete table has one row per drop: no row, a repeated drop id or a row count other
    than the campaign's is a damaged or crafted file, refused rather than summarised."""
    if "drop_id" not in df.columns:
        raise ResultsError(f"{path}: not a dropsim impacts table (no drop_id column)")
    if len(df) == 0:
        raise ResultsError(f"{path}: the table has no rows (expected {meta.n_drops} drops)")
    repeated = df["drop_id"][df["drop_id"].duplicated()]
    if len(repeated):
        raise ResultsError(
            f"{path}: drop ids appear more than once ({len(repeated)} repeats, first "
            f"{_cut(str(repeated.iloc[0]))}); the table is damaged or was edited"
        )
    if len(df) != meta.n_drops:
        raise ResultsError(
            f"{path}: holds {len(df)} rows for a campaign of {meta.n_drops} drops (metadata); the "
            "table is incomplete or was edited"
        )


def csv_frame(df: pd.DataFrame) -> pd.DataFrame:
    """The impacts table as people read it in a spreadsheet: angles in degrees.

    Columns ending ``_rad`` become ``_deg`` and ``_radps`` become ``_degps`` (values
    converted); ``drop_index``, which repeats ``drop_id`` in a campaign table, is dropped
    when it does.
    """
    out = df.copy()
    if "drop_index" in out.columns and "drop_id" in out.columns:
        if out["drop_index"].equals(out["drop_id"]):
            out = out.drop(columns="drop_index")
    renames = {}
    for col in out.columns:
        for unit, deg in (("_radps", "_degps"), ("_rad", "_deg")):
            if str(col).endswith(unit):
                renames[col] = str(col)[: -len(unit)] + deg
                out[col] = np.degrees(out[col].to_numpy(dtype=float))
                break
    return out.rename(columns=renames)


def write_csv(df: pd.DataFrame, path: Path) -> Path:
    """Export an impacts table as CSV (atomically), with full float precision, angles in
    degrees (:func:`csv_frame`).

    Parameters
    ----------
    df : pandas.DataFrame
        Usually the frame returned by :func:`read_impacts`.
    path : Path
        Destination ``.csv``.
    """
    path = Path(path)
    text = csv_frame(df).to_csv(index=False, float_format="%.17g")
    try:
        atomic_write(path, lambda f: f.write(text.encode("utf-8")))
    except OSError as exc:
        raise ResultsError(f"{path}: cannot write ({exc.strerror})") from None
    return path


# -- the resolved scenario a campaign is identified by ---------------------------------------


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


def _stored_drop_identity(scenario_text: str) -> str:
    """The resolved scenario part of a table's stored scenario text (all of it if none)."""
    from dropsim.io.scenario_identity import resolved_part

    return resolved_part(scenario_text) or scenario_text


def stored_identity_digest(scenario_text: str) -> str:
    """Digest of the drops' identity in a table's stored scenario text (the
    ``scenario_sha256`` a campaign of the same resolved scenario has)."""
    from dropsim.io.scenario_identity import drop_identity_digest

    return drop_identity_digest(_stored_drop_identity(scenario_text))


def _changed_scenario_keys(old_text: str, new_text: str) -> list[str]:
    from dropsim.io.scenario_identity import changed_keys

    return changed_keys(old_text, new_text)


# -- a campaign still running (or killed): the drops done so far -------------------------------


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
        doc = json.loads(path.read_text(encoding="utf-8"))
        if doc.get("format") != _MANIFEST_FORMAT:
            raise ValueError(f"format {doc.get('format')!r}")
        doc["identity"] = CampaignIdentity(**doc["identity"])
        doc["parts"] = [
            _Part(file=str(p["file"]), drop_ids=tuple(_from_runs(p["drop_ids"])))
            for p in doc["parts"]
        ]
    except (OSError, ValueError, KeyError, TypeError) as exc:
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


# -- the run log: wall time of each invocation that flew drops ---------------------------------

#: File of the run log beside the impacts table.
RUN_LOG = "run_log.json"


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
