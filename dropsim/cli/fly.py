"""``dropsim fly``: one drop, its phase events, a trajectory table and its plot."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from dropsim.cli._common import (
    EXIT_OUTPUT_ERROR,
    MAX_DROPS,
    STRICT_HELP,
    PluginOption,
    fail,
    report_nominal_warnings,
    report_warnings,
)

if TYPE_CHECKING:
    from dropsim.scenario import SampledDrop, Scenario
    from dropsim.sim import DropResult

_DropOption = Annotated[
    int, typer.Option(help="Index of the campaign drop to fly (its dispersed inputs).")
]

_SeedOption = Annotated[
    int | None, typer.Option(help="Campaign root seed (default: the scenario's).")
]

_NominalOption = Annotated[
    bool, typer.Option("--nominal", help="Fly without dispersion of release and wind.")
]

_PerfectSensorsOption = Annotated[
    bool,
    typer.Option("--perfect-sensors", help="With --nominal: no sensor errors at all."),
]

_OutOption = Annotated[
    Path | None,
    typer.Option(help="Output directory (default: results/<scenario>/fly_<drop>/)."),
]

_ForceOption = Annotated[
    bool,
    typer.Option("--force", help="Replace the trajectory already in the output directory."),
]


def fly(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file.")],
    drop: _DropOption = 0,
    seed: _SeedOption = None,
    nominal: _NominalOption = False,
    perfect_sensors: _PerfectSensorsOption = False,
    out: _OutOption = None,
    force: _ForceOption = False,
    strict: Annotated[bool, typer.Option("--strict", help=STRICT_HELP)] = False,
    plugin: PluginOption = None,
) -> None:
    """Fly one drop and print its events; write trajectory.parquet and trajectory.png
    (a trajectory already in the output directory is kept unless --force).

    Without --nominal this is drop DROP of the campaign with root seed SEED, bit for bit
    the row `dropsim run` writes for it. Warns (errors with --strict, before anything is
    written) when the nominal drop's turn initiation point is too low, energy management
    never ends or it misses by more than 30 m; without --nominal that flies the nominal drop
    too (a few seconds of CPU).
    """
    if not 0 <= drop < MAX_DROPS:
        fail(f"--drop: expected an index 0 to {MAX_DROPS - 1} (10^8 drops at most), got {drop}")
    if perfect_sensors and not nominal:
        fail("--perfect-sensors: only with --nominal (a campaign drop has its own sensors)")
    from dropsim.io.scenario_reader import load_scenario
    from dropsim.sim import simulate_drop

    try:
        sc = load_scenario(scenario, plugins=plugin or ())
    except ValueError as exc:
        fail(str(exc))
    report_warnings(scenario, sc, strict=strict)
    root = sc.campaign.root_seed if seed is None else seed
    sampled = _sample(sc, root, None if nominal else drop, perfect_sensors=perfect_sensors)
    label = "nominal" if nominal else f"drop{drop}"
    out_dir = out if out is not None else Path("results") / sc.name / f"fly_{label}"
    _make_room(out_dir, force=force)
    result = simulate_drop(sampled.config, sampled.rng, record=True)
    # the drop just flown is the one the warnings judge when it is the campaign's nominal
    is_nominal = nominal and not perfect_sensors and root == sc.campaign.root_seed
    report_nominal_warnings(scenario, sc, strict=strict, result=result if is_nominal else None)
    what = "nominal drop" if nominal else f"drop {drop} of root seed {root}"
    sensors = "perfect sensors" if perfect_sensors else "sensors as configured"
    for line in (*(f"{sc.name}: {n}" for n in sc.notes), f"{sc.name}: {what} ({sensors})"):
        print(line)
    for line in event_lines(result):
        print(line)
    if result.trajectory is None or len(result.trajectory) == 0:
        print("  no trajectory recorded")  # a drop that failed at once: done, nothing to write
        return
    description = {
        "scenario": str(scenario),
        "root_seed": root,
        "drop": drop,
        "nominal": nominal,
        "perfect_sensors": perfect_sensors,
    }
    _write(out_dir, sc, sampled, result, description, title=f"{sc.name}: {what}")
    # A drop that did not land is a result (its status and reason are printed): exit 0.


def _sample(sc: Scenario, root: int, drop: int | None, *, perfect_sensors: bool) -> SampledDrop:
    """Drop ``drop`` of the campaign of root seed ``root``, or the nominal drop (None)."""
    try:
        if drop is None:
            return sc.nominal_drop(sensor_errors=not perfect_sensors, root_seed=root)
        return sc.sample(root, drop)
    except ValueError as exc:
        fail(str(exc))


def _make_room(out_dir: Path, *, force: bool) -> None:
    """Create ``out_dir``, refusing to replace a trajectory flown before unless ``force``."""
    there = [
        out_dir / n for n in ("trajectory.parquet", "trajectory.png") if (out_dir / n).exists()
    ]
    if there and not force:  # as `run` keeps a campaign: nothing is replaced unasked
        fail(
            f"{there[0]}: already there (a drop flown before); pass --force to replace it, "
            "or another --out"
        )
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(f"--out: cannot create {out_dir}: {exc.strerror}", EXIT_OUTPUT_ERROR)


def event_lines(result: DropResult) -> list[str]:
    """The drop's phase events as a table, then its miss (or why it did not land)."""
    lines = [f"  {'event':<11} {'time[s]':>8} {'north[m]':>9} {'east[m]':>9} {'alt[m]':>8}"]
    lines += [
        f"  {ev.name:<11} {ev.time_s:8.1f} {ev.north_m:9.1f} {ev.east_m:9.1f} {ev.altitude_m:8.1f}"
        for ev in result.events
    ]
    if result.status == "landed":
        lines.append(
            f"  miss {result.miss_m:.2f} m ({result.miss_downwind_m:+.2f} m along, "
            f"{result.miss_crosswind_m:+.2f} m across the assumed wind); ground speed "
            f"{result.impact_ground_speed_mps:.2f} m/s, heading "
            f"{math.degrees(result.impact_heading_rad) % 360:.0f} deg"
        )
    else:
        lines.append(f"  {result.status}: {result.message}")
    return lines


def _write(
    out_dir: Path,
    sc: Scenario,
    sampled: SampledDrop,
    result: DropResult,
    arguments: dict[str, object],
    *,
    title: str,
) -> None:
    """Write the trajectory table (described by ``arguments`` and the result) and its plot."""
    from dropsim.io.trajectory import write_trajectory
    from dropsim.plots import trajectory_plot

    description: dict[str, object] = {
        **arguments,
        "target_north_m": sampled.config.target_north_m,
        "target_east_m": sampled.config.target_east_m,
        **result.as_row(),
    }
    if sc.site is not None:  # the NED origin, for `dropsim export` of this trajectory
        description["site"] = {
            "latitude_deg": math.degrees(sc.site.latitude_rad),
            "longitude_deg": math.degrees(sc.site.longitude_rad),
            "height_m": sc.site.height_m,
        }
    table = out_dir / "trajectory.parquet"
    try:
        write_trajectory(table, result, description=description)
    except OSError as exc:
        fail(f"{table}: cannot write ({exc.strerror or exc})", EXIT_OUTPUT_ERROR)
    g = sampled.config.guidance
    box = {  # the energy-management box of the paper's pattern, if the law flies one
        k: getattr(g, k, None) for k in ("away_distance_m", "cycle_distance_m", "turn_radius_m")
    }
    assert result.trajectory is not None
    fig = trajectory_plot(
        result.trajectory,
        [(e.name, e.time_s, e.north_m, e.east_m, e.altitude_m) for e in result.events],
        **box,
        target_north_m=sampled.config.target_north_m,
        target_east_m=sampled.config.target_east_m,
        title=f"{title}, miss {result.miss_m:.1f} m",
    )
    png = out_dir / "trajectory.png"
    try:
        fig.savefig(png, dpi=110)
    except OSError as exc:
        fail(f"{png}: cannot write ({exc.strerror or exc})", EXIT_OUTPUT_ERROR)
    print(f"  wrote {table} and {png}")
