"""``dropsim export``: a campaign's impacts (or one drop's trajectory) as KML and GeoJSON."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from dropsim.cli._common import EXIT_OUTPUT_ERROR, fail

if TYPE_CHECKING:
    import pandas as pd

    from dropsim.io.geodesy import Site
    from dropsim.io.maps import MapLine
    from dropsim.scenario import Scenario

#: Most trajectories that --trajectories re-flies (each is a whole drop).
MAX_TRAJECTORIES = 50


def resolve_site(site: str | None, scenario: Scenario | Site | None, source: Path) -> Site:
    """The geodetic site of the map: ``--site``, else the scenario's (or the site stored
    with a trajectory), else a one-line error."""
    from dropsim.io.geodesy import Site

    if site is not None:
        try:
            return Site.parse(site)
        except ValueError as exc:
            fail(f"--site: {exc}")
    own = scenario if isinstance(scenario, Site) else getattr(scenario, "site", None)
    if isinstance(own, Site):
        return own
    fail(
        f"{source}: no geodetic site (the scenario has no site); pass --site LAT,LON[,ELEV] "
        "(degrees, degrees, metres above the WGS84 ellipsoid) for the NED origin"
    )


def parse_drop_ids(text: str, df: pd.DataFrame) -> list[int]:
    """``"3,17,42"`` or ``"worst:5"`` as drop ids of the table (one-line error otherwise)."""
    text = text.strip()
    if text.startswith("worst:"):
        try:
            n = int(text.split(":", 1)[1])
        except ValueError:
            fail(f"--trajectories: expected worst:N with an integer N, got {text!r}")
        if not 1 <= n <= MAX_TRAJECTORIES:
            fail(f"--trajectories: expected 1 <= N <= {MAX_TRAJECTORIES}, got {n}")
        landed = df[df["status"] == "landed"]
        worst = landed.sort_values("miss_m", ascending=False, kind="stable").head(n)
        return [int(i) for i in worst["drop_id"]]
    try:
        ids = [int(p) for p in text.split(",") if p.strip()]
    except ValueError:
        fail(f"--trajectories: expected drop ids like 3,17,42 or worst:N, got {text!r}")
    known = set(int(i) for i in df["drop_id"])
    unknown = [i for i in ids if i not in known]
    if unknown or not ids:
        fail(f"--trajectories: no such drop(s) {unknown or text!r} in the table")
    if len(ids) > MAX_TRAJECTORIES:
        fail(f"--trajectories: at most {MAX_TRAJECTORIES} drops, got {len(ids)}")
    return ids


def fly_lines(scenario: Scenario, root_seed: int, ids: list[int]) -> list[MapLine]:
    """Re-fly the chosen drops (a drop is a pure function of its seed) as 3-D lines."""

    from dropsim.io.maps import trajectory_line
    from dropsim.sim import simulate_drop

    lines = []
    for i in ids:
        sampled = scenario.sample(root_seed, i)
        result = simulate_drop(sampled.config, sampled.rng, record=True)
        state = result.trajectory.state if result.trajectory else None
        if state is None or not len(state):
            continue
        lines.append(
            trajectory_line(
                state[:, 0],
                state[:, 1],
                -state[:, 2],
                name=f"drop {i} (miss {result.miss_m:.1f} m)",
                properties={"drop_id": i, "status": result.status, "miss_m": result.miss_m},
            )
        )
    return lines


_ResultsArgument = Annotated[
    Path,
    typer.Argument(
        help="impacts.parquet of 'dropsim run' (or its directory), trajectory.parquet "
        "of 'dropsim fly', or the folder of 'dropsim plan' (with --scenario).",
        show_default=False,
    ),
]

_GeojsonOption = Annotated[
    Path | None, typer.Option("--geojson", help="Write an RFC 7946 GeoJSON file here.")
]

_SiteOption = Annotated[
    str | None,
    typer.Option(
        "--site",
        help="LAT,LON[,ELEV]: WGS84 position of the NED origin (degrees; ELEV metres "
        "above the ellipsoid, default 0).",
    ),
]

_TrajectoriesOption = Annotated[
    str | None,
    typer.Option(
        "--trajectories",
        help="Also draw these drops' 3-D trajectories (re-flown): ids like 3,17 or worst:N.",
    ),
]

_AboutOption = Annotated[
    str, typer.Option("--about", help="Centre of the CEP circle: target or mpi.")
]

_ScenarioOption = Annotated[
    Path | None,
    typer.Option("--scenario", help="The scenario a plan folder was made from."),
]


def export(
    results: _ResultsArgument,
    kml: Annotated[Path | None, typer.Option("--kml", help="Write a KML file here.")] = None,
    geojson: _GeojsonOption = None,
    site: _SiteOption = None,
    trajectories: _TrajectoriesOption = None,
    about: _AboutOption = "target",
    scenario: _ScenarioOption = None,
) -> None:
    """Put a campaign's impacts on a map: each drop's impact (coloured by miss, with its id,
    status and miss), the target, the CEP circle, the 50 % and 95 % ellipses and the mean
    point of impact; or one drop's 3-D trajectory with its phase events; or a release plan's
    launch acceptability regions (polygons), its CARP and the target.
    """
    if kml is None and geojson is None:
        fail("expected --kml FILE and/or --geojson FILE")
    if about not in ("target", "mpi"):
        fail(f"--about: expected 'target' or 'mpi', got {about!r}")

    from dropsim.io.maps import MapError, write_maps

    layers, where = _layers(results, scenario, site, trajectories, about)
    try:
        written = [str(p) for p in write_maps(layers, where, geojson=geojson, kml=kml)]
    except MapError as exc:
        fail(str(exc), code=EXIT_OUTPUT_ERROR)
    n = sum(1 for _ in layers.items())
    print(f"{layers.title}: {n} features at {_site_text(where)}")
    print("wrote " + " and ".join(written))


def _layers(
    results: Path, scenario: Path | None, site: str | None, trajectories: str | None, about: str
) -> Any:
    """The map's layers and its origin: of a release plan, one drop's trajectory or a
    campaign's impacts, whichever ``results`` is."""
    from dropsim.io.trajectory import is_trajectory_file

    if results.is_dir() and (results / "plan.json").is_file():
        if trajectories is not None:
            fail("--trajectories: only for an impacts table (this is a release plan)")
        return _plan_layers(results, scenario, site)
    if scenario is not None:
        fail("--scenario: only for the folder of a release plan (dropsim plan)")
    if results.is_file() and is_trajectory_file(results):
        if trajectories is not None:
            fail("--trajectories: only for an impacts table (this is one drop's trajectory)")
        return _trajectory_layers(results, site)
    return _impact_layers(results, site, trajectories, about)


def _site_text(site: Site) -> str:
    return (
        f"lat {math.degrees(site.latitude_rad):.6f} deg, lon "
        f"{math.degrees(site.longitude_rad):.6f} deg, {site.height_m:g} m"
    )


def _impact_layers(results: Path, site: str | None, trajectories: str | None, about: str) -> Any:
    from dropsim.campaign.stats import campaign_stats
    from dropsim.io.atomic import ResultsError
    from dropsim.io.campaign_folder import stored_scenario
    from dropsim.io.fields import ScenarioError
    from dropsim.io.impacts_table import read_impacts
    from dropsim.io.maps import impact_layers

    try:
        df, meta = read_impacts(results)
    except ResultsError as exc:
        fail(str(exc))
    try:
        sc = stored_scenario(results, meta)
    except (ScenarioError, ResultsError) as exc:
        fail(str(exc))
    where = resolve_site(site, sc, results)
    try:
        stats = campaign_stats(df, meta.root_seed)
    except (KeyError, ValueError) as exc:
        fail(f"{results}: {exc}")
    lines = []
    if trajectories is not None:
        lines = fly_lines(sc, meta.root_seed, parse_drop_ids(trajectories, df))
    layers = impact_layers(
        df,
        stats,
        target_north_m=sc.nominal.target_north_m,
        target_east_m=sc.nominal.target_east_m,
        wind_towards_rad=sc.nominal.assumed_wind_towards_rad,
        about=about,
        title=f"{sc.name}: {stats.n_landed} of {stats.n_drops} landed, CEP {stats.cep_m:.1f} m",
        trajectories=lines,
    )
    return layers, where


def _plan_layers(folder: Path, scenario_path: Path | None, site: str | None) -> Any:
    from dropsim.campaign.plan import PlanError, read_plan_of
    from dropsim.io.fields import ScenarioError
    from dropsim.io.maps import plan_layers
    from dropsim.io.scenario_reader import load_scenario

    if scenario_path is None:
        fail(f"{folder}: a release plan; pass --scenario FILE, the scenario it was made from")
    try:
        sc = load_scenario(scenario_path)
    except ScenarioError as exc:
        fail(str(exc))
    try:
        doc = read_plan_of(sc, folder)
    except PlanError as exc:
        fail(str(exc))
    where = resolve_site(site, sc, folder)
    settings = doc.get("settings", {})
    release_m = sc.nominal.release_altitude_m
    title = (
        f"{sc.name}: release plan at {release_m:.0f} m above the target, "
        f"p(miss <= {settings.get('radius_m', 0):g} m) >= {settings.get('probability', 0):g}"
    )
    layers = plan_layers(
        doc,
        target_north_m=sc.nominal.target_north_m,
        target_east_m=sc.nominal.target_east_m,
        title=title,
        release_altitude_m=release_m,
    )
    return layers, where


def _stored_site(description: dict[str, Any], path: Path) -> Site | None:
    """The site `dropsim fly` stored with a trajectory of a scenario that has one."""
    from dropsim.io.geodesy import Site

    stored = description.get("site")
    if stored is None:
        return None
    try:
        return Site.from_degrees(
            float(stored["latitude_deg"]), float(stored["longitude_deg"]), float(stored["height_m"])
        )
    except (KeyError, TypeError, ValueError) as exc:
        fail(f"{path}: unreadable site in the trajectory's description ({exc})")


def _trajectory_layers(path: Path, site: str | None) -> Any:
    from dropsim.io.maps import trajectory_layers
    from dropsim.io.trajectory import read_trajectory

    try:
        frame, description, events = read_trajectory(path)
    except ValueError as exc:
        fail(str(exc))
    where = resolve_site(site, _stored_site(description, path), path)
    tn, te = description.get("target_north_m"), description.get("target_east_m")
    miss = description.get("miss_m")
    what = "nominal drop" if description.get("nominal") else f"drop {description.get('drop')}"
    title = f"{Path(str(description.get('scenario', path))).stem}: {what}"
    if isinstance(miss, float) and math.isfinite(miss):
        title += f", miss {miss:.1f} m"
    props: dict[str, Any] = {
        k: description[k]
        for k in ("drop", "root_seed", "status", "miss_m", "nominal")
        if k in description
    }
    layers = trajectory_layers(
        frame,
        events,
        target_north_m=float(tn) if isinstance(tn, int | float) else None,
        target_east_m=float(te) if isinstance(te, int | float) else None,
        title=title,
        properties=props,
    )
    return layers, where
