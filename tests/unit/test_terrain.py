"""Terrain: the ground under the vehicle on a grid (dropsim.truth.terrain), flown by the closed
loop (dropsim.sim), read from a GeoTIFF or the plain grid (dropsim.io.terrain).

Every terrain here is synthetic, written by the test. The properties checked are those the
terrain must have by construction (issue 26):

* a flat terrain at the site's elevation is today's flat ground, bit for bit (the contact
  test and the crossing reduce to ``down >= 0`` and ``-z0 / (z1 - z0)`` at height 0);
* on a tilted plane every impact lies on the plane (bilinear interpolation reproduces a
  plane, the crossing is refined to 1e-6 m; the 0.1 m bound is the issue's);
* a slope rising along a straight glide shortens the landing by what the glide path
  predicts (a trim glide in still air is a straight line of slope Vv / Vh);
* a path that leaves the grid is an error row, never a silent flat ground.
"""

from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
import pytest
from _support.terrain import geotiff, north_up

from dropsim.frames import Site
from dropsim.gnc.guidance.unguided import UnguidedParams
from dropsim.io.terrain import PLAIN_GRID_CORNER, TerrainFileError, read_terrain
from dropsim.sim import DropConfig, DropResult, simulate_drop
from dropsim.truth import trim as trim_analysis
from dropsim.truth.terrain import Terrain, TerrainExtentError
from dropsim.truth.wind import RampWind

SITE = Site.from_degrees(47.0, 8.0, 420.0)
BOX = (-6000.0, 6000.0)


def plane(a: float, b: float, c: float, step_m: float = 500.0) -> Terrain:
    """h = a + b north + c east on a grid over BOX x BOX."""
    north = np.arange(BOX[0], BOX[1] + step_m / 2, step_m)
    east = np.arange(BOX[0], BOX[1] + step_m / 2, step_m)
    n, e = np.meshgrid(north, east, indexing="ij")
    return Terrain(north_m=north, east_m=east, height_m=a + b * n + c * e)


def fly(config: DropConfig, seed: int = 7) -> DropResult:
    return simulate_drop(config, np.random.default_rng(seed))


def configs() -> list[DropConfig]:
    """The paper's drop, one in a crosswind from elsewhere, one released higher."""
    base = DropConfig()
    return [
        base,
        dataclasses.replace(
            base,
            release_north_m=-300.0,
            release_east_m=900.0,
            release_heading_rad=-1.2,
            wind=RampWind(speed_mps=3.0, towards_rad=1.9),
        ),
        dataclasses.replace(base, release_altitude_m=1100.0, release_north_m=-1200.0),
    ]


@pytest.mark.slow
@pytest.mark.parametrize("index", range(3))
def test_flat_terrain_at_the_site_elevation_is_the_flat_ground_bit_for_bit(index: int) -> None:
    config = configs()[index]
    flat = Terrain.flat(0.0, BOX, BOX)
    today = fly(config)
    on_terrain = fly(dataclasses.replace(config, terrain=flat))
    assert today.status == "landed"
    assert on_terrain.as_row() == today.as_row()  # every float equal: the same bits
    assert on_terrain.events == today.events


def test_the_crossing_on_zero_heights_is_the_flat_formula_to_the_bit() -> None:
    rng = np.random.default_rng(3)
    flat = Terrain.flat(0.0, BOX, BOX)
    for _ in range(200):
        prev = rng.normal(size=12)
        new = rng.normal(size=12)
        prev[2], new[2] = -abs(prev[2]), abs(new[2])
        z0, z1 = prev[2], new[2]
        assert flat.crossing(prev, new) == -z0 / (z1 - z0)


@pytest.mark.slow
@pytest.mark.parametrize("index", range(3))
def test_on_a_tilted_plane_every_impact_lies_on_the_plane(index: int) -> None:
    # 4 % north, -3 % east: the ground is 40 to 240 m below or above the site's along the
    # paths, so the valley side (below down = 0, flown one step at a time) is flown too
    tilted = plane(0.0, 0.04, -0.03)
    result = fly(dataclasses.replace(configs()[index], terrain=tilted))
    assert result.status == "landed", result.message
    impact = result.event("impact")
    assert impact is not None
    ground = 0.04 * impact.north_m - 0.03 * impact.east_m
    assert abs(impact.altitude_m - ground) < 0.1


@pytest.mark.slow
def test_a_valley_below_the_site_is_flown_into() -> None:
    """Ground 60 m below the site's everywhere: the drop goes on below down = 0 and ends
    60 m lower, later than on the flat ground."""
    config = configs()[0]
    today = fly(config)
    low = fly(dataclasses.replace(config, terrain=Terrain.flat(-60.0, BOX, BOX)))
    impact = low.event("impact")
    assert low.status == "landed" and impact is not None
    assert abs(impact.altitude_m + 60.0) < 1e-6
    assert low.impact_time_s > today.impact_time_s + 60.0 / 5.0  # sink rate below 5 m/s


def straight_glide(altitude_m: float) -> DropConfig:
    """An unguided trim glide north in still air from (0, 0): a straight line."""
    return DropConfig(
        guidance_law="unguided",
        guidance=UnguidedParams(),
        release_north_m=0.0,
        release_altitude_m=altitude_m,
        wind=RampWind(speed_mps=0.0, towards_rad=0.0),
    )


@pytest.mark.slow
@pytest.mark.parametrize("slope", [0.02, 0.08])
def test_a_slope_rising_along_the_glide_shortens_it_as_the_glide_path_predicts(
    slope: float,
) -> None:
    """Released at H over ground rising northwards at slope s, a glide of ratio G = Vh / Vv
    meets it after L = H / (1/G + s) instead of H G (the line altitude H - x / G meets the
    plane s x). The glide starts at trim in still air, so it is that line to within the
    integration's round-off; the crossing is refined to 1e-6 m. Tolerance 0.05 m: a
    thousandth of the shortening (tens to hundreds of metres) and far above those errors."""
    height = 600.0
    config = straight_glide(height)
    trim = trim_analysis.trim(config.parafoil)
    glide = trim.Vh_mps / trim.Vv_mps
    flat = fly(config)
    sloped = fly(dataclasses.replace(config, terrain=plane(0.0, slope, 0.0)))
    assert flat.status == sloped.status == "landed"
    assert abs(flat.impact_north_m - height * glide) < 0.05  # the flat glide is that line
    predicted = height * glide - height / (1.0 / glide + slope)
    assert abs((flat.impact_north_m - sloped.impact_north_m) - predicted) < 0.05


@pytest.mark.slow
def test_a_path_leaving_the_terrain_is_an_error_row() -> None:
    # released inside a 2 km square, the unguided glide runs out of it northwards
    small = Terrain.flat(0.0, (-1000.0, 1000.0), (-1000.0, 1000.0))
    result = fly(dataclasses.replace(straight_glide(600.0), terrain=small))
    assert result.status == "error"
    assert "leaves the terrain's extent" in result.message
    assert "north -1000 to 1000 m, east -1000 to 1000 m" in result.message
    assert "\n" not in result.message
    assert math.isnan(result.impact_north_m)


def test_a_release_outside_the_terrain_or_below_it_is_an_error() -> None:
    """Raised as a ValueError, as a deployment that opens below the ground is: the campaign
    makes it the drop's error row with its one-line message."""
    small = Terrain.flat(0.0, (-100.0, 100.0), (-100.0, 100.0))
    message = r"^at release: terrain: the point north -760\.0 m"
    with pytest.raises(TerrainExtentError, match=message):
        fly(dataclasses.replace(DropConfig(), terrain=small))
    high = Terrain.flat(800.0, BOX, BOX)
    with pytest.raises(ValueError, match=r"guided flight starts 100\.0 m below the ground"):
        fly(dataclasses.replace(DropConfig(), terrain=high))


def test_bilinear_reproduces_a_plane_and_checks_its_grid() -> None:
    tilted = plane(12.0, 0.04, -0.03, step_m=700.0)
    rng = np.random.default_rng(5)
    n, e = rng.uniform(*BOX, size=100), rng.uniform(*BOX, size=100)
    assert np.allclose(tilted.heights(n, e), 12.0 + 0.04 * n - 0.03 * e, atol=1e-9, rtol=0)
    with pytest.raises(TerrainExtentError, match="outside the terrain's extent"):
        tilted.height_at(0.0, 7000.0)
    with pytest.raises(ValueError, match="height_m: expected shape"):
        Terrain(north_m=np.array([0.0, 1.0]), east_m=np.array([0.0, 1.0]), height_m=np.zeros(3))
    with pytest.raises(ValueError, match="north_m: expected strictly increasing"):
        Terrain(
            north_m=np.array([1.0, 0.0]), east_m=np.array([0.0, 1.0]), height_m=np.zeros((2, 2))
        )
    with pytest.raises(ValueError, match="finite heights"):
        Terrain(
            north_m=np.array([0.0, 1.0]),
            east_m=np.array([0.0, 1.0]),
            height_m=np.full((2, 2), np.nan),
        )
    assert tilted == plane(12.0, 0.04, -0.03, step_m=700.0)
    assert hash(tilted) == hash(plane(12.0, 0.04, -0.03, step_m=700.0))
    assert tilted != plane(12.0, 0.04, -0.02, step_m=700.0)


# -- files ----------------------------------------------------------------------------------


def plain_grid_text(north: np.ndarray, east: np.ndarray, elevation: np.ndarray) -> str:
    lines = ["# a synthetic terrain", ",".join([PLAIN_GRID_CORNER, *map(repr, east.tolist())])]
    for i, n in enumerate(north):
        lines.append(",".join([repr(float(n)), *map(repr, elevation[i].tolist())]))
    return "\n".join(lines) + "\n"


def test_the_plain_grid_gives_heights_above_the_site() -> None:
    north, east = np.array([-1000.0, 0.0, 1500.0]), np.array([-500.0, 500.0])
    elevation = np.array([[400.0, 410.0], [420.0, 425.5], [430.0, 433.0]])
    terrain = read_terrain(plain_grid_text(north, east, elevation).encode(), "t.csv", SITE, 420.0)
    assert terrain.north_m.tolist() == north.tolist()
    assert terrain.height_m.tolist() == (elevation - 420.0).tolist()
    flat = read_terrain(
        plain_grid_text(north, east, np.full((3, 2), 420.0)).encode(), "t.csv", SITE, 420.0
    )
    assert flat.height_m.tobytes() == np.zeros((3, 2)).tobytes()  # 0.0 exactly


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("a,b\n1,2\n", "expected a plain terrain grid"),
        (f"{PLAIN_GRID_CORNER},0,1\n0,1,2\n1,2\n", "data row 3: expected a north coordinate"),
        (f"{PLAIN_GRID_CORNER},0,1\n0,1,x\n1,2,3\n", "data row 2: expected numbers, got 'x'"),
        (f"{PLAIN_GRID_CORNER},0,1\n0,1,nan\n1,2,3\n", "expected finite numbers"),
        (f"{PLAIN_GRID_CORNER},1,0\n0,1,2\n1,2,3\n", "east_m: expected strictly increasing"),
    ],
)
def test_a_bad_plain_grid_is_a_one_line_error_naming_the_file(text: str, message: str) -> None:
    with pytest.raises(TerrainFileError, match=message) as info:
        read_terrain(text.encode(), "bad.csv", SITE, 420.0)
    assert str(info.value).startswith("bad.csv: ")
    assert "\n" not in str(info.value)


def utm_plane() -> tuple[bytes, object]:
    """A plane in UTM 32N coordinates (x east, y north [m]) about the site, 30 m pixels."""
    from rasterio.warp import transform as warp

    xs, ys = warp("EPSG:4326", "EPSG:32632", [8.0], [47.0])
    x0, y0 = xs[0] - 3000.0, ys[0] + 3000.0
    rows = cols = 201
    cx = x0 + 30.0 * (np.arange(cols) + 0.5)
    cy = y0 - 30.0 * (np.arange(rows) + 0.5)
    gx, gy = np.meshgrid(cx, cy)
    elevation = 420.0 + 0.05 * (gy - ys[0]) - 0.02 * (gx - xs[0])

    def in_utm(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        return 420.0 + 0.05 * (y - ys[0]) - 0.02 * (x - xs[0])

    return geotiff("EPSG:32632", north_up(x0, y0, 30.0, 30.0), elevation), in_utm


def test_a_geotiff_plane_in_utm_is_the_same_plane_about_the_site() -> None:
    """The file's plane, resampled onto the NED grid, agrees with the plane evaluated at the
    same points' UTM coordinates: bilinear resampling reproduces a plane, so what remains is
    the round-off of the projections (tolerance 1 mm over heights of tens of metres)."""
    data, in_utm = utm_plane()
    from rasterio.warp import transform as warp

    from dropsim.io.geodesy import ned_to_geodetic

    terrain = read_terrain(data, "dem.tif", SITE, 420.0)
    assert terrain.north_m[0] > -3000.0 and terrain.north_m[-1] < 3000.0
    assert terrain.north_m[-1] - terrain.north_m[0] > 5000.0  # the footprint, not a corner
    n, e = np.meshgrid(terrain.north_m[::17], terrain.east_m[::13], indexing="ij")
    lat, lon, _ = ned_to_geodetic(n.ravel(), e.ravel(), 0.0, SITE)
    x, y = warp("EPSG:4326", "EPSG:32632", list(np.degrees(lon)), list(np.degrees(lat)))
    expected = in_utm(np.asarray(x), np.asarray(y)) - 420.0
    got = terrain.heights(n.ravel(), e.ravel())
    assert np.max(np.abs(got - expected)) < 1e-3


def test_a_geotiff_with_missing_data_is_an_error() -> None:

    elevation = np.full((4, 4), 420.0)
    elevation[1, 2] = -9999.0
    data = geotiff("EPSG:4326", north_up(7.99, 47.01, 0.005, 0.005), elevation, nodata=-9999.0)
    with pytest.raises(TerrainFileError, match=r"dem\.tif: the GeoTIFF has nodes without data"):
        read_terrain(data, "dem.tif", SITE, 420.0)


def test_a_flat_geotiff_at_the_site_elevation_is_zero_to_the_bit() -> None:

    data = geotiff("EPSG:4326", north_up(7.95, 47.05, 0.001, 0.001), np.full((100, 100), 420.0))
    terrain = read_terrain(data, "dem.tif", SITE, 420.0)
    assert not np.any(terrain.height_m)


def test_without_rasterio_a_geotiff_is_a_one_line_error_naming_the_extra(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    data = geotiff("EPSG:4326", north_up(7.95, 47.05, 0.001, 0.001), np.full((10, 10), 420.0))
    monkeypatch.setitem(sys.modules, "rasterio", None)  # import rasterio raises ImportError
    with pytest.raises(TerrainFileError) as info:
        read_terrain(data, "dem.tif", SITE, 420.0)
    assert str(info.value) == (
        "dem.tif: reading a GeoTIFF needs rasterio: install dropsim's terrain extra: "
        "pip install 'dropsim[terrain]'"
    )
