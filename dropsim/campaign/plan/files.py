"""A plan's folder: its settings file, ``plan.parquet`` and ``plan.json`` (written and read,
checked by their digests), and what ``run --release-at carp --plan`` reads of a plan."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np

from dropsim.campaign.plan.bound import scenario_at
from dropsim.campaign.plan.points import (
    CI_LEVEL,
    PLAN_VERSION,
    POINTS,
    SETTINGS,
    SUMMARY,
    TABLE,
    PlanError,
    PlanSettings,
    PointResult,
    settings_dict,
    stages,
    wilson_interval,
)
from dropsim.campaign.plan.region import PlanResult
from dropsim.campaign.plan.replan import WindUpdate
from dropsim.io.atomic import OutputError, atomic_write, file_sha256, json_safe
from dropsim.io.campaign_folder import scenario_sha256
from dropsim.io.impacts_table import read_impacts
from dropsim.scenario import Scenario


def settings_doc(
    scenario: Scenario, settings: PlanSettings, update: WindUpdate | None
) -> dict[str, Any]:
    from dropsim.io.scenario_identity import drop_identity_text

    doc: dict[str, Any] = {
        "plan_version": PLAN_VERSION,
        "settings": settings_dict(settings),
        "scenario_sha256": scenario_sha256(drop_identity_text(scenario)),
        "update": None,
    }
    if update is not None:
        doc["update"] = {
            "from_plan_sha256": file_sha256(Path(update.from_dir) / SUMMARY),
            "wind_sha256": file_sha256(Path(update.wind_file)),
        }
    return doc


def check_folder(out_dir: Path, doc: dict[str, Any], *, resume: bool) -> None:
    path = out_dir / SETTINGS
    if not path.exists():
        if out_dir.exists() and any(p for p in out_dir.iterdir() if not p.name.startswith(".")):
            if (out_dir / POINTS).exists() or (out_dir / TABLE).exists():
                raise PlanError(f"{out_dir}: holds a damaged plan (no {SETTINGS}); remove it")
        return
    if not resume:
        raise PlanError(
            f"{out_dir}: already holds a plan; --resume continues it (or choose another --out)"
        )
    try:
        old = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PlanError(f"{path}: cannot read the plan's settings ({exc})") from None
    if old.get("plan_version") != PLAN_VERSION:
        raise PlanError(
            f"{out_dir}: holds a plan of version {old.get('plan_version')!r}; this dropsim "
            f"resumes version {PLAN_VERSION} only (plan again into another folder)"
        )
    if old.get("scenario_sha256") != doc["scenario_sha256"]:
        raise PlanError(f"{out_dir}: holds a plan of another scenario; cannot resume it")
    if old.get("update") != doc["update"]:
        raise PlanError(f"{out_dir}: holds a plan of another wind update; cannot resume it")
    for key, value in doc["settings"].items():
        # a budget changes where the search stops, not its path: a larger one continues it
        if key != "max_drops" and old.get("settings", {}).get(key) != value:
            raise PlanError(
                f"{out_dir}: holds a plan with {key} = {old.get('settings', {}).get(key)!r}, "
                f"not {value!r}; cannot resume it with other settings"
            )


# -- outputs -----------------------------------------------------------------------------------


def plan_rows(result: PlanResult, scenario: Scenario) -> list[dict[str, Any]]:
    """One row per release point flown (by mode, then search stage and lattice node)."""
    rows: list[dict[str, Any]] = []
    site = scenario.site
    P = result.settings.probability
    for region in result.regions.values():
        carp_key = region.carp.key if region.carp is not None else ""
        for q in region.points:
            lo, hi = q.ci
            row: dict[str, Any] = {
                "mode": q.mode,
                "point": q.key,
                "i": q.i,
                "j": q.j,
                "level": q.level,
                "release_north_m": q.north_m,
                "release_east_m": q.east_m,
                "release_heading_rad": q.heading_rad,
                "release_altitude_m": scenario.nominal.release_altitude_m,
                "drops": q.drops,
                "within": q.within,
                "p": q.p,
                "p_ci_low": lo,
                "p_ci_high": hi,
                "outcome": q.outcome(P),
                "inside": bool(q.p >= P),
                "carp": q.key == carp_key,
                "median_miss_m": q.median_miss_m,
                "n_landed": q.landed,
                "n_timeout": q.timeout,
                "n_diverged": q.diverged,
                "n_error": q.error,
            }
            if site is not None:
                from dropsim.io.geodesy import ned_to_geodetic

                lat, lon, _ = ned_to_geodetic(q.north_m, q.east_m, 0.0, site)
                row["release_latitude_deg"] = math.degrees(float(lat))
                row["release_longitude_deg"] = math.degrees(float(lon))
            rows.append(row)
    return rows


def point_doc(q: PointResult | None) -> dict[str, Any] | None:
    if q is None:
        return None
    lo, hi = q.ci
    return {
        "north_m": q.north_m,
        "east_m": q.east_m,
        "i": q.i,
        "j": q.j,
        "heading_rad": q.heading_rad,
        "p": q.p,
        "p_ci_low": lo,
        "p_ci_high": hi,
        "drops": q.drops,
        "median_miss_m": q.median_miss_m,
        "point": q.key,
    }


def plan_summary(result: PlanResult, update: WindUpdate | None = None) -> dict[str, Any]:
    """The plan's regions as plain data (``plan.json`` without its ``digests``)."""
    s = result.settings
    regions: dict[str, Any] = {}
    for mode, r in result.regions.items():
        regions[mode] = {
            "bound": asdict(r.estimate),
            "lattice": asdict(r.lattice),
            "polygons": [dict(p) for p in r.polygons],
            "n_regions": len(r.polygons),
            "area_m2": r.area_m2,
            "extent": r.extent,
            "carp": point_doc(r.carp),
            "best": point_doc(r.best),
            "n_points": len(r.points),
            "n_drops": r.n_drops,
            "n_undecided": r.n_undecided,
            "explored_fraction": r.explored_fraction,
            "carried_fraction": r.carried_fraction,
            "stop_reason": r.stop_reason,
            "shown_empty": r.shown_empty,
            "drops_by_level": {str(k): v for k, v in r.drops_by_level.items()},
            "boundary_drops": r.boundary_drops,
        }
    upd = None
    if update is not None and result.update is not None:
        u = result.update
        upd = {
            "from": str(update.from_dir),
            "wind_file": str(update.wind_file),
            "wind_sha256": file_sha256(update.wind_file),
            "old_carp": u.old_carp,
            "old_carp_now": point_doc(u.old_carp_now),
            "distance_m": u.distance_m,
            "band_m": u.band_m,
        }
    return {
        "plan_version": PLAN_VERSION,
        "settings": settings_dict(s),
        "stages": list(stages(s.drops_per_point)) if s.grid_step_m is None else [s.drops_per_point],
        "ci_level": CI_LEVEL,
        "wind_axis_rad": result.wind_axis_rad,
        "n_drops": result.n_drops,
        "ramp_anchor": None if result.anchor is None else asdict(result.anchor),
        "update": upd,
        "regions": regions,
    }


def points_digest(out_dir: Path, keys: Iterable[str]) -> str:
    """SHA-256 over the impacts tables of a plan's points (by key), or ``""`` when a table is
    missing."""
    import hashlib

    digest = hashlib.sha256()
    for key in sorted(set(keys)):
        path = Path(out_dir) / POINTS / key / "impacts.parquet"
        if not path.is_file():
            return ""
        digest.update(f"{key} {file_sha256(path)}\n".encode())
    return digest.hexdigest()


def write_plan(result: PlanResult, scenario: Scenario, update: WindUpdate | None = None) -> None:
    """Write ``plan.parquet`` and ``plan.json`` (strict JSON: NaN as null), each atomically.

    The table's metadata holds the summary; ``plan.json`` holds the summary and the digests of
    the table and of the points' tables (:func:`read_plan` checks both)."""
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq

    out = result.out_dir
    rows = plan_rows(result, scenario)
    table = pa.Table.from_pylist(rows)
    summary = json_safe(plan_summary(result, update))
    meta = {b"dropsim_plan": json.dumps(summary, sort_keys=True, allow_nan=False).encode()}
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
    buffer = io.BytesIO()
    pq.write_table(table, buffer)
    data = buffer.getvalue()
    import hashlib

    summary["digests"] = {
        TABLE: hashlib.sha256(data).hexdigest(),
        POINTS: points_digest(out, [r["point"] for r in rows]),
    }
    text = json.dumps(summary, indent=1, sort_keys=True, allow_nan=False) + "\n"
    for path, write in (
        (out / TABLE, lambda f: f.write(data)),
        (out / SUMMARY, lambda f: f.write(text.encode())),
    ):
        try:
            atomic_write(path, write)
        except OSError as exc:
            raise OutputError(f"{path}: cannot write ({exc})") from None


def read_plan(out_dir: Path) -> dict[str, Any]:
    """The summary of a finished plan (``plan.json``), checked against its table.

    ``plan.json`` must be of :data:`PLAN_VERSION`, equal the summary the table
    ``plan.parquet`` holds, and name that table's digest; where ``points/`` exists, the
    digest of the points' tables too.

    Raises
    ------
    PlanError
        No finished plan in the folder, an unreadable or older summary, or one that does not
        match its table or its points (one line).
    """
    out_dir = Path(out_dir)
    path = out_dir / SUMMARY
    if not path.is_file():
        raise PlanError(f"{path}: no finished plan here (run dropsim plan first)")
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PlanError(f"{path}: cannot read the plan ({exc})") from None
    if not isinstance(doc, dict) or doc.get("plan_version") != PLAN_VERSION:
        version = doc.get("plan_version") if isinstance(doc, dict) else None
        raise PlanError(
            f"{path}: a plan of version {version!r}; this dropsim reads plan version "
            f"{PLAN_VERSION} only (plan again)"
        )
    digests = doc.pop("digests", None)
    table = out_dir / TABLE
    if not isinstance(digests, dict) or not table.is_file():
        raise PlanError(f"{path}: no digests or no {TABLE}: not a complete plan (plan again)")
    if file_sha256(table) != digests.get(TABLE):
        raise PlanError(f"{table}: does not match the digest in {SUMMARY} (edited or damaged)")
    import pyarrow.parquet as pq

    try:
        meta = pq.read_schema(table).metadata or {}
        stored = json.loads(meta[b"dropsim_plan"].decode())
    except (OSError, KeyError, ValueError) as exc:
        raise PlanError(f"{table}: cannot read the plan's table ({exc})") from None
    if stored != doc:
        raise PlanError(f"{path}: does not match the summary in {TABLE} (edited or damaged)")
    if (out_dir / POINTS).is_dir():
        keys = pq.read_table(table, columns=["point"]).column("point").to_pylist()
        if points_digest(out_dir, keys) != digests.get(POINTS):
            raise PlanError(
                f"{out_dir / POINTS}: its tables do not match the digest in {SUMMARY} "
                "(edited, damaged or incomplete)"
            )
    return doc


def read_plan_of(scenario: Scenario, plan_dir: Path) -> dict[str, Any]:
    """The summary of a finished plan of ``scenario`` (:func:`read_plan`).

    Raises
    ------
    PlanError
        No finished plan in ``plan_dir``, or a plan of another scenario.
    """
    plan_dir = Path(plan_dir)
    doc = read_plan(plan_dir)
    try:
        settings_doc = json.loads((plan_dir / SETTINGS).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PlanError(f"{plan_dir / SETTINGS}: cannot read the plan's settings ({exc})") from None
    from dropsim.io.scenario_identity import drop_identity_text

    if settings_doc.get("scenario_sha256") != scenario_sha256(drop_identity_text(scenario)):
        what = (
            " (a re-plan after a new wind: give the scenario with that wind)"
            if doc.get("update")
            else " (or of another version of it)"
        )
        raise PlanError(f"{plan_dir}: is the plan of another scenario{what}")
    return doc


def carp_scenario(scenario: Scenario, plan_dir: Path) -> tuple[Scenario, str]:
    """The scenario released at the guided CARP of a finished plan, and a line saying where.

    Raises
    ------
    PlanError
        No finished plan in ``plan_dir``, a plan of another scenario, or an empty LAR.
    """
    plan_dir = Path(plan_dir)
    doc = read_plan_of(scenario, plan_dir)
    carp = doc.get("regions", {}).get("guided", {}).get("carp")
    if not isinstance(carp, dict):
        raise PlanError(f"{plan_dir}: the plan's guided LAR is empty: it has no CARP")
    moved = scenario_at(scenario, carp["north_m"], carp["east_m"], carp["heading_rad"])
    line = (
        f"release at the CARP of {plan_dir}: N {carp['north_m']:.1f} m E {carp['east_m']:.1f} m, "
        f"heading {math.degrees(carp['heading_rad']) % 360.0:.0f} deg (plan: p = {carp['p']:.2f}, "
        f"95 % CI {carp['p_ci_low']:.2f}-{carp['p_ci_high']:.2f} from {carp['drops']} drops)"
    )
    anchor = doc.get("ramp_anchor")
    if isinstance(anchor, dict):
        line += (
            f"; the plan started the ground-wind ramp at {anchor['altitude_m']:.1f} m, this "
            "campaign starts it at each drop's TIP, as the scenario says"
        )
    return moved, line


def carp_check_line(plan_dir: Path, impacts_path: Path) -> str:
    """The campaign flown from a plan's CARP against the plan: p(miss <= R) with its
    Wilson interval from the campaign's drops, beside the plan's p there (one line)."""
    doc = read_plan(plan_dir)
    radius = float(doc["settings"]["radius_m"])
    carp = doc["regions"]["guided"]["carp"]
    df, _ = read_impacts(impacts_path)
    landed = (df["status"] == "landed").to_numpy()
    within = int(np.sum(landed & (df["miss_m"].to_numpy(dtype=float) <= radius)))
    n = len(df)
    lo, hi = wilson_interval(within, n)
    return (
        f"p(miss <= {radius:g} m) at the CARP: {within / n:.2f} (95 % CI {lo:.2f}-{hi:.2f}, "
        f"{within} of {n} drops); the plan: {carp['p']:.2f} "
        f"({carp['p_ci_low']:.2f}-{carp['p_ci_high']:.2f}, {carp['drops']} drops)"
    )
