"""Write the synthetic terrain and drop-zone polygons of scenarios/example_site_dz.yaml.

Made up for the example (docs/guide/terrain-and-drop-zone.md), about the site of
scenarios/example_site.yaml (47.0 N, 8.0 E, 420 m) and its target 1200 m north and 300 m
west of it:

* ``scenarios/terrain/example_site_terrain.csv``: the plain grid (200 m nodes, north -3000
  to 5600 m, east -6400 to 2600 m: every release a plan searches), ground rising 2 %
  towards the west (towards the release, 3 km west of the target) with a 30 m hill 800 m
  west of the target;
* ``scenarios/dz/example_site_boundary.geojson``: the cleared area, about 700 m by 450 m;
* ``scenarios/dz/example_site_road.geojson``: a 12 m road across it 38 m east (downwind) of
  the target;
* ``scenarios/dz/example_site_shed.kml``: a 25 m by 30 m shed 20 m south-west of it.

Run from the repository's root: ``python benchmarks/example_site_terrain.py``; with
``--figure RUN`` (a campaign folder of the scenario) it draws the guide's map instead,
``docs/guide/terrain-and-drop-zone.png``.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from dropsim.frames import Site
from dropsim.io.geodesy import ned_to_geodetic
from dropsim.io.terrain import PLAIN_GRID_CORNER

ROOT = Path(__file__).resolve().parents[1]
SITE = Site.from_degrees(47.0, 8.0, 420.0)
TARGET_N, TARGET_E = 1200.0, -300.0


def elevation_m(north: np.ndarray, east: np.ndarray) -> np.ndarray:
    """The synthetic ground above mean sea level [m]."""
    slope = -0.02 * (east - TARGET_E)  # rising 2 % westwards
    hill_r2 = (north - TARGET_N) ** 2 + (east - (TARGET_E - 800.0)) ** 2
    return 420.0 + slope + 30.0 * np.exp(-hill_r2 / (2.0 * 300.0**2))


def terrain_csv() -> str:
    north = np.arange(-3000.0, 5600.0 + 1.0, 200.0)
    east = np.arange(-6400.0, 2600.0 + 1.0, 200.0)
    n, e = np.meshgrid(north, east, indexing="ij")
    z = elevation_m(n, e)
    lines = [
        "# Synthetic terrain about scenarios/example_site.yaml's site (made up for the example):",
        "# rows north, columns east [m] about the site; elevations above mean sea level [m].",
        ",".join([PLAIN_GRID_CORNER, *(f"{v:g}" for v in east)]),
    ]
    lines += [",".join([f"{v:g}", *(f"{h:.2f}" for h in z[i])]) for i, v in enumerate(north)]
    return "\n".join(lines) + "\n"


def lonlat(points_ne: list[tuple[float, float]]) -> list[list[float]]:
    """A closed ring of (north, east) about the target [m] as [lon, lat] [deg]."""
    n = np.array([TARGET_N + p[0] for p in points_ne])
    e = np.array([TARGET_E + p[1] for p in points_ne])
    lat, lon, _ = ned_to_geodetic(n, e, 0.0, SITE)
    ring = [
        [round(math.degrees(b), 8), round(math.degrees(a), 8)]
        for a, b in zip(lat, lon, strict=True)
    ]
    return [*ring, ring[0]]


def geojson(name: str, ring: list[list[float]]) -> str:
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"name": name},
                "geometry": {"type": "Polygon", "coordinates": [ring]},
            }
        ],
    }
    return json.dumps(doc, indent=1) + "\n"


def kml(name: str, ring: list[list[float]]) -> str:
    coords = " ".join(f"{lon},{lat},0" for lon, lat in ring)
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n'
        '<kml xmlns="http://www.opengis.net/kml/2.2">\n'
        f"<Placemark><name>{name}</name><Polygon><outerBoundaryIs><LinearRing>\n"
        f"<coordinates>{coords}</coordinates>\n"
        "</LinearRing></outerBoundaryIs></Polygon></Placemark>\n</kml>\n"
    )


def figure(run: Path) -> None:
    """The guide's map from a campaign of scenarios/example_site_dz.yaml."""
    from dropsim.campaign.dz import drop_zone_summary
    from dropsim.io.campaign_folder import stored_scenario
    from dropsim.io.impacts_table import read_impacts
    from dropsim.report import drop_zone_figure

    df, meta = read_impacts(run)
    scenario = stored_scenario(run, meta)
    assert scenario.drop_zone is not None
    summary = drop_zone_summary(scenario.drop_zone, df)
    fig = drop_zone_figure(scenario, df, [h.line() for h in summary.hazards])
    out = ROOT / "docs/guide/terrain-and-drop-zone.png"
    fig.savefig(out, dpi=90)
    print(f"wrote {out.relative_to(ROOT)}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--figure", type=Path, help="draw the guide's map from this campaign")
    args = parser.parse_args()
    if args.figure is not None:
        figure(args.figure)
        return
    (ROOT / "scenarios/terrain").mkdir(exist_ok=True)
    (ROOT / "scenarios/dz").mkdir(exist_ok=True)
    (ROOT / "scenarios/terrain/example_site_terrain.csv").write_text(terrain_csv())
    boundary = [(-230.0, -380.0), (-220.0, 340.0), (200.0, 360.0), (240.0, -120.0), (150.0, -390.0)]
    road = [(-260.0, 38.0), (-260.0, 50.0), (260.0, 50.0), (260.0, 38.0)]
    shed = [(-45.0, -40.0), (-45.0, -10.0), (-20.0, -10.0), (-20.0, -40.0)]
    files = {
        "scenarios/dz/example_site_boundary.geojson": geojson("cleared area", lonlat(boundary)),
        "scenarios/dz/example_site_road.geojson": geojson("road", lonlat(road)),
        "scenarios/dz/example_site_shed.kml": kml("shed", lonlat(shed)),
    }
    for rel, text in files.items():
        (ROOT / rel).write_text(text)
    print("wrote scenarios/terrain/example_site_terrain.csv and", ", ".join(files))


if __name__ == "__main__":
    main()
