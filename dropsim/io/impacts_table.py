"""The final impacts table of a campaign, ``impacts.parquet``: its self-description, reading it
back, and exporting it as CSV.

The table carries in its file key-value metadata (:class:`ImpactsMetadata`) the scenario text,
the root seed, the number of drops, the dropsim version,
:data:`dropsim.io.impacts_schema.SCHEMA_VERSION` and the versions of Python, numpy, scipy and
numba that computed it; its columns are declared in :mod:`dropsim.io.impacts_schema` (type, unit
and meaning of each, stored in the file too), and :func:`read_impacts` checks a file against
that declaration.
"""

from __future__ import annotations

import platform
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass
from importlib import metadata as _metadata
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from dropsim._version import __version__
from dropsim.io.atomic import ResultsError, atomic_write, cut_text
from dropsim.io.impacts_schema import DECLARED_IN, SCHEMA_VERSION, validate_impacts_schema

if TYPE_CHECKING:  # pandas is imported where a frame is made (pyarrow's to_pandas)
    import pandas as pd

IMPACTS = "impacts.parquet"

#: Key prefix of dropsim's entries in the Parquet file metadata.
META_PREFIX = "dropsim."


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
            f"got {cut_text(repr(text))}"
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
        values = [r.get(f.name) for r in rows]
        built = _array_from_buffers(values, f.type)
        if built is not None:
            arrays.append(built)
            continue
        try:
            arrays.append(pa.array(values, type=f.type))
        except (pa.ArrowInvalid, pa.ArrowTypeError, TypeError, OverflowError) as exc:
            first = " ".join(str(exc).split())
            raise ValueError(f"column {f.name!r}: expected {f.type} values ({first})") from None
    return pa.Table.from_arrays(arrays, schema=schema)


#: The Python type :func:`_array_from_buffers` takes for each Arrow type it builds.
_PLAIN_TYPES = {pa.float64(): float, pa.int64(): int, pa.string(): str}
_INT64_MAX = 2**63 - 1


def _array_from_buffers(values: list[Any], arrow_type: pa.DataType) -> pa.Array | None:
    """``pa.array(values, type=arrow_type)`` built from its buffers, or ``None`` to leave the
    column to ``pa.array``.

    Only for float64, int64 and string columns whose every value is ``None`` (null) or of
    exactly the matching Python type (``float``, ``int``, ``str``; not a subclass such as
    ``bool`` or ``numpy.float64``): the array is then the one ``pa.array`` makes, the same
    bits (tests/unit/test_results.py), without ``pa.array``'s import of pandas (pyarrow asks
    pandas whether a list is one of its objects), 0.2 s of a one-drop campaign.
    """
    plain = _PLAIN_TYPES.get(arrow_type)
    if plain is None or not all(v is None or type(v) is plain for v in values):
        return None
    valid = [v is not None for v in values]
    n_null = len(values) - sum(valid)
    validity = pa.py_buffer(np.packbits(valid, bitorder="little")) if n_null else None
    if plain is str:
        try:
            encoded = [v.encode("utf-8") if v is not None else b"" for v in values]
        except UnicodeEncodeError:  # a lone surrogate: pa.array says what is wrong
            return None
        offsets = np.zeros(len(values) + 1, dtype=np.int64)
        np.cumsum([len(b) for b in encoded], out=offsets[1:])
        if offsets[-1] > np.iinfo(np.int32).max:  # past a string array's 32-bit offsets
            return None
        data = pa.py_buffer(b"".join(encoded))
        buffers = [validity, pa.py_buffer(offsets.astype(np.int32)), data]
    else:
        if plain is int and not all(
            v is None or -_INT64_MAX - 1 <= v <= _INT64_MAX for v in values
        ):
            return None
        zero, dtype = (0.0, np.float64) if plain is float else (0, np.int64)
        values_or_zero = [zero if v is None else v for v in values]
        buffers = [validity, pa.py_buffer(np.array(values_or_zero, dtype=dtype))]
    return pa.Array.from_buffers(arrow_type, len(values), buffers, null_count=n_null)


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


def read_parquet(path: Path, *, columns: Sequence[str] | None = None) -> pa.Table:
    """``pyarrow.parquet.read_table(path, columns=columns)`` of one file, read without
    ``pyarrow.dataset`` (whose import imports pandas: 0.2 s of a one-drop campaign).

    The same table for a file as written here (no partitioning, no pandas index).

    Raises
    ------
    OSError, pyarrow.ArrowException
        As ``read_table``: the file is missing or not Parquet.
    """
    with pq.ParquetFile(path) as f:
        return f.read(columns=columns)


def read_column_arrays(path: Path, names: Iterable[str]) -> dict[str, np.ndarray]:
    """Those of the columns ``names`` that the table at ``path`` has, as numpy arrays.

    The arrays a pandas frame of the table would give (``df[name].to_numpy()``: strings as
    objects, a float column's nulls as NaN), read with pyarrow alone: what a campaign's
    summary needs of its own final table, without importing pandas.

    Raises
    ------
    ResultsError
        The file cannot be read.
    """
    try:
        present = set(pq.read_schema(path).names)
        table = read_parquet(path, columns=[n for n in names if n in present])
    except (OSError, pa.ArrowException) as exc:
        first_line = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise ResultsError(f"{path}: not a readable Parquet file ({first_line})") from None
    return {name: _numpy_column(table.column(name)) for name in table.column_names}


def _numpy_column(column: pa.ChunkedArray) -> np.ndarray:
    """``column`` as pandas' ``to_numpy()`` gives it, float64 and string columns without
    pandas (pyarrow's own ``to_numpy`` imports it): a float64 column's values from its
    buffer, nulls as NaN; strings as objects, nulls as NaN."""
    if column.type == pa.float64():
        arr = column.combine_chunks()
        values = np.frombuffer(
            arr.buffers()[1], dtype=np.float64, count=len(arr), offset=8 * arr.offset
        ).copy()
        if arr.null_count:
            bits = np.frombuffer(arr.buffers()[0], dtype=np.uint8)
            valid = np.unpackbits(bits, count=arr.offset + len(arr), bitorder="little")
            values[~valid[arr.offset :].astype(bool)] = np.nan
        return values
    if column.type == pa.string():  # a null as pandas gives it: NaN
        return np.array([np.nan if v is None else v for v in column.to_pylist()], dtype=object)
    other: np.ndarray = column.to_numpy()
    return other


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
            f"{cut_text(str(repeated.iloc[0]))}); the table is damaged or was edited"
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
