"""Time histories of one drop <-> Parquet."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from dropsim._version import __version__
from dropsim.io.atomic import atomic_write
from dropsim.io.impacts_table import environment_versions
from dropsim.sim import DropResult
from dropsim.trajectory import Trajectory

#: Schema version of the trajectory table.
TRAJECTORY_SCHEMA_VERSION = 1


def trajectory_frame(result: DropResult | Trajectory) -> pd.DataFrame:
    """The recorded time histories as a table, one row per control period.

    Parameters
    ----------
    result : DropResult or Trajectory
        A drop flown with ``record=True``, or its trajectory.

    Returns
    -------
    pandas.DataFrame
        :meth:`Trajectory.columns <dropsim.trajectory.Trajectory.columns>`: ``time_s`` [s];
        the true state ``true_<label>`` for :data:`~dropsim.trajectory.STATE_LABELS` (NED
        position [m], Euler angles [rad], body velocity [m/s] and rates [rad/s]); every
        signal of :data:`~dropsim.trajectory.SIGNALS` (navigation estimates, true wind,
        brake, heading command, target-frame heading); and ``phase`` (its name).
    """
    tr = result.trajectory if isinstance(result, DropResult) else result
    if tr is None:
        raise ValueError("result: expected a drop flown with record=True")
    return pd.DataFrame(tr.columns())


def write_trajectory(path: Path, result: DropResult, *, description: Mapping[str, object]) -> Path:
    """Write the trajectory table atomically, with ``description`` (JSON) and the versions
    of Python, numpy, scipy and numba (:func:`~dropsim.io.impacts_table.environment_versions`) in
    its metadata."""
    table = pa.Table.from_pandas(trajectory_frame(result), preserve_index=False)
    meta = {
        b"dropsim_version": __version__.encode(),
        b"trajectory_schema_version": str(TRAJECTORY_SCHEMA_VERSION).encode(),
        b"drop": json.dumps(dict(description), default=str).encode(),
        b"events": json.dumps([ev.__dict__ for ev in result.events]).encode(),
        **{k.encode(): v.encode() for k, v in environment_versions().items()},
    }
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    path = Path(path)
    atomic_write(path, lambda f: pq.write_table(table, f))
    return path


def is_trajectory_file(path: Path) -> bool:
    """Whether ``path`` is a trajectory table written by :func:`write_trajectory`."""
    try:
        meta = pq.read_schema(Path(path)).metadata or {}
    except (OSError, pa.ArrowException):
        return False
    return b"trajectory_schema_version" in meta


def read_trajectory(path: Path) -> tuple[pd.DataFrame, dict[str, object], list[dict[str, object]]]:
    """Read a trajectory table with its drop description and events.

    Returns
    -------
    (pandas.DataFrame, dict, list of dict)
        The table of :func:`trajectory_frame`, the ``description`` given to
        :func:`write_trajectory`, and the events (name, time_s, north_m, east_m, altitude_m).

    Raises
    ------
    ValueError
        One line: not a readable trajectory table.
    """
    path = Path(path)
    try:
        table = pq.read_table(path)
        meta = table.schema.metadata or {}
        description = json.loads(meta[b"drop"].decode("utf-8"))
        events = json.loads(meta[b"events"].decode("utf-8"))
    except (OSError, pa.ArrowException, KeyError, ValueError) as exc:
        raise ValueError(f"{path}: not a dropsim trajectory table ({exc})") from None
    return table.to_pandas(), dict(description), [dict(e) for e in events]
