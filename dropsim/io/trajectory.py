"""Time histories of one drop <-> Parquet."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

import dropsim
from dropsim.gnc.guidance import PHASES
from dropsim.io.results import atomic_write, environment_versions
from dropsim.sim import DropResult

#: Schema version of the trajectory table.
TRAJECTORY_SCHEMA_VERSION = 1
_STATE_COLUMNS = (
    "north_m", "east_m", "down_m", "phi_rad", "theta_rad", "psi_rad",
    "u_mps", "v_mps", "w_mps", "p_radps", "q_radps", "r_radps",
)  # fmt: skip


def trajectory_frame(result: DropResult) -> pd.DataFrame:
    """The recorded time histories as a table, one row per control period.

    Columns: ``time_s``; the true state ``true_<name>`` (NED position, Euler angles, body
    velocity and rates); the estimates ``est_north_m``, ``est_east_m``, ``est_down_m``,
    ``est_phi_rad``, ``est_theta_rad``, ``est_psi_rad``, ``est_wind_north_mps``,
    ``est_wind_east_mps``, ``est_airspeed_h_mps``, ``est_sink_rate_mps``; the true wind
    ``wind_north_mps``, ``wind_east_mps``; ``brake`` (delta_a/d), ``heading_ref_rad`` and
    ``phase`` (name).
    """
    tr = result.trajectory
    if tr is None:
        raise ValueError("result: expected a drop flown with record=True")
    state = np.asarray(tr["state"])
    cols: dict[str, object] = {"time_s": np.asarray(tr["time_s"])}
    for i, name in enumerate(_STATE_COLUMNS):
        cols[f"true_{name}"] = state[:, i]
    pos = np.asarray(tr["est_position_ned_m"])
    eul = np.asarray(tr["est_euler_rad"])
    for i, name in enumerate(("north_m", "east_m", "down_m")):
        cols[f"est_{name}"] = pos[:, i]
    for i, name in enumerate(("phi_rad", "theta_rad", "psi_rad")):
        cols[f"est_{name}"] = eul[:, i]
    wind_est = np.asarray(tr["est_wind_ned_mps"])
    wind = np.asarray(tr["wind_ned_mps"])
    cols["est_wind_north_mps"] = wind_est[:, 0]
    cols["est_wind_east_mps"] = wind_est[:, 1]
    cols["est_airspeed_h_mps"] = np.asarray(tr["est_airspeed_h_mps"])
    cols["est_sink_rate_mps"] = np.asarray(tr["est_sink_rate_mps"])
    cols["wind_north_mps"] = wind[:, 0]
    cols["wind_east_mps"] = wind[:, 1]
    cols["brake"] = np.asarray(tr["brake"])
    cols["heading_ref_rad"] = np.asarray(tr["heading_ref_rad"])
    cols["frame_heading_rad"] = np.asarray(tr["frame_heading_rad"])
    cols["phase"] = [PHASES[int(k)] for k in np.asarray(tr["phase"])]
    return pd.DataFrame(cols)


def write_trajectory(path: Path, result: DropResult, *, description: Mapping[str, object]) -> Path:
    """Write the trajectory table atomically, with ``description`` (JSON) and the versions
    of Python, numpy, scipy and numba (:func:`~dropsim.io.results.environment_versions`) in
    its metadata."""
    table = pa.Table.from_pandas(trajectory_frame(result), preserve_index=False)
    meta = {
        b"dropsim_version": dropsim.__version__.encode(),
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
