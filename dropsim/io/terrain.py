"""Terrain files -> a :class:`~dropsim.truth.terrain.Terrain` (plain arrays) for the plant.

Two formats, told apart by their first bytes:

* a **GeoTIFF** elevation model (band 1, metres above mean sea level, any coordinate
  reference system rasterio knows), read with rasterio (the ``terrain`` extra). Its grid is
  resampled, bilinearly, onto a regular north/east grid about the site at about the file's
  own spacing, covering the largest NED rectangle inside the file's footprint;
* the **plain grid**, a CSV text file already in the site's NED frame::

      north_m\\east_m,-3000,-2900,...,3000
      -3000,421.5,421.7,...,430.2
      -2900,...

  The first row gives the east coordinates of the columns [m], the first column the north
  coordinates of the rows [m] (both strictly increasing, about the site), every other cell
  the ground's elevation above mean sea level at that node [m]. Lines starting with ``#``
  are comments.

:func:`read_elevations` gives the file's elevations on the NED grid (a
:class:`~dropsim.truth.terrain.Terrain` whose heights are above mean sea level);
:func:`terrain_above` makes them heights above the drop's ground (the frame's ``down = 0``,
at ``ground_elevation_m``), so that a terrain at that elevation is 0 everywhere, exactly. A
node without data (GeoTIFF ``nodata``, NaN, an empty cell) is an error: the ground there
would be unknown. See ``docs/guide/terrain-and-drop-zone.md``.
"""

from __future__ import annotations

import csv
import io
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.frames import Site
from dropsim.io.geodesy import geodetic_to_ned, ned_to_geodetic
from dropsim.truth.terrain import MAX_TERRAIN_NODES, Terrain

FloatArray = NDArray[np.float64]

#: Largest terrain file read [bytes] (a 4000 x 4000 float32 GeoTIFF is 64 MB).
MAX_TERRAIN_FILE_BYTES = 128 * 1024 * 1024
#: The plain grid's corner cell.
PLAIN_GRID_CORNER = "north_m\\east_m"
_TIFF_MAGIC = (b"II*\x00", b"MM\x00*", b"II+\x00", b"MM\x00+")
EXTRA_HINT = "install dropsim's terrain extra: pip install 'dropsim[terrain]'"


class TerrainFileError(ValueError):
    """A terrain file that cannot be used; ``str()`` is one line naming why."""


def is_geotiff(data: bytes) -> bool:
    """Whether ``data`` starts as a TIFF (classic or BigTIFF) does."""
    return data[:4] in _TIFF_MAGIC


def read_terrain(data: bytes, name: str, site: Site, ground_elevation_m: float) -> Terrain:
    """The terrain a file's bytes describe, heights above ``ground_elevation_m``
    (:func:`read_elevations` then :func:`terrain_above`)."""
    return terrain_above(read_elevations(data, name, site), ground_elevation_m, name)


def terrain_above(elevations: Terrain, ground_elevation_m: float, name: str) -> Terrain:
    """Elevations [m above mean sea level] made heights above the drop's ground [m]."""
    try:
        return elevations.minus(ground_elevation_m)
    except ValueError as exc:
        raise TerrainFileError(f"{name}: {exc}") from None


def read_elevations(data: bytes, name: str, site: Site) -> Terrain:
    """The elevations a file's bytes describe, on a north/east grid about ``site``.

    Parameters
    ----------
    data : bytes
        The file's contents (GeoTIFF or plain grid).
    name : str
        The file's name, for messages.
    site : Site
        The NED origin.

    Returns
    -------
    Terrain
        Heights above mean sea level [m] (the file's), NED about the site.

    Raises
    ------
    TerrainFileError
        One line: the file, and what is wrong with it.
    """
    if is_geotiff(data):
        north, east, elevation = _geotiff_grid(data, name, site)
    else:
        north, east, elevation = _plain_grid(data, name)
    try:
        return Terrain(north_m=north, east_m=east, height_m=elevation)
    except ValueError as exc:
        raise TerrainFileError(f"{name}: {exc}") from None


def _plain_grid(data: bytes, name: str) -> tuple[FloatArray, FloatArray, FloatArray]:
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise TerrainFileError(
            f"{name}: neither a GeoTIFF nor UTF-8 text (the plain grid), byte {exc.start}"
        ) from None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    if len(rows) < 3 or not rows[0] or rows[0][0].strip() != PLAIN_GRID_CORNER:
        raise TerrainFileError(
            f"{name}: expected a plain terrain grid: a first row {PLAIN_GRID_CORNER!r} then the "
            "east coordinates, then at least two rows of a north coordinate and elevations"
        )
    east = _numbers(name, "row 1 (east coordinates)", rows[0][1:])
    north, heights = [], []
    for i, row in enumerate(rows[1:], start=2):
        values = _numbers(name, f"data row {i}", row)
        if values.size != east.size + 1:
            raise TerrainFileError(
                f"{name}: data row {i}: expected a north coordinate and {east.size} "
                f"elevations, got {values.size} values"
            )
        north.append(values[0])
        heights.append(values[1:])
    return np.array(north), east, np.array(heights)


def _numbers(name: str, where: str, cells: list[str]) -> FloatArray:
    try:
        values = np.array([float(c) for c in cells], dtype=np.float64)
    except ValueError:
        bad = next(c for c in cells if not _is_number(c))
        raise TerrainFileError(f"{name}: {where}: expected numbers, got {bad.strip()!r}") from None
    if not np.all(np.isfinite(values)):
        raise TerrainFileError(f"{name}: {where}: expected finite numbers (no missing data)")
    return values


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _rasterio(name: str) -> Any:
    try:
        import rasterio
        import rasterio.io
        import rasterio.warp
    except ImportError:
        raise TerrainFileError(f"{name}: reading a GeoTIFF needs rasterio: {EXTRA_HINT}") from None
    return rasterio


def _geotiff_grid(data: bytes, name: str, site: Site) -> tuple[FloatArray, FloatArray, FloatArray]:
    rasterio = _rasterio(name)
    try:
        with rasterio.io.MemoryFile(data) as mem, mem.open() as src:
            if src.crs is None:
                raise TerrainFileError(f"{name}: the GeoTIFF has no coordinate reference system")
            band = src.read(1, masked=True).astype(np.float64)
            if np.ma.is_masked(band) or not np.all(np.isfinite(band.filled(np.nan))):
                raise TerrainFileError(
                    f"{name}: the GeoTIFF has nodes without data (nodata or NaN): the ground "
                    "there would be unknown; fill or crop it"
                )
            return _resampled(np.asarray(band.filled(np.nan)), src, site, rasterio, name)
    except rasterio.errors.RasterioError as exc:
        raise TerrainFileError(f"{name}: not a readable GeoTIFF ({exc})") from None


def _resampled(
    band: FloatArray, src: Any, site: Site, rasterio: Any, name: str
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The GeoTIFF's band on a regular NED grid about ``site`` (bilinear in the file's
    pixel centres), over the largest NED rectangle whose nodes all fall inside them."""
    rows, cols = band.shape
    if rows < 2 or cols < 2:
        raise TerrainFileError(f"{name}: expected a GeoTIFF of at least 2 x 2 pixels")
    # the pixel centres of the border, in NED, bound the rectangle
    first_row, last_row = np.zeros(cols), np.full(cols, rows - 1.0)
    first_col, last_col = np.zeros(rows), np.full(rows, cols - 1.0)
    along_c, along_r = np.arange(cols, dtype=np.float64), np.arange(rows, dtype=np.float64)
    edges = [
        _pixels_to_ned(src, r + 0.5, c + 0.5, site, rasterio)
        for r, c in (
            (first_row, along_c),
            (last_row, along_c),
            (along_r, first_col),
            (along_r, last_col),
        )
    ]
    north_lo, north_hi = _inner(edges[0][0], edges[1][0])
    east_lo, east_hi = _inner(edges[2][1], edges[3][1])
    span_n, span_e = north_hi - north_lo, east_hi - east_lo
    if not (span_n > 0.0 and span_e > 0.0):
        raise TerrainFileError(f"{name}: the GeoTIFF's footprint has no extent about the site")
    step = max(
        span_n / (rows - 1), span_e / (cols - 1), math.sqrt(span_n * span_e / MAX_TERRAIN_NODES)
    )
    n_n, n_e = max(2, int(span_n / step) + 1), max(2, int(span_e / step) + 1)
    # a hair inside, so that round-off in the inverse transform cannot leave the pixels
    shrink = 1e-6 * step
    north = np.linspace(north_lo + shrink, north_hi - shrink, n_n)
    east = np.linspace(east_lo + shrink, east_hi - shrink, n_e)
    grid_n, grid_e = np.meshgrid(north, east, indexing="ij")
    r, c = _ned_to_pixels(src, grid_n.ravel(), grid_e.ravel(), site, rasterio)
    inside = (r >= 0.5) & (r <= rows - 0.5) & (c >= 0.5) & (c <= cols - 0.5)
    if not inside.all():
        raise TerrainFileError(
            f"{name}: the GeoTIFF's footprint is too skewed for a north/east grid about the site"
        )
    return north, east, _bilinear_pixels(band, r - 0.5, c - 0.5).reshape(n_n, n_e)


def _inner(side_a: FloatArray, side_b: FloatArray) -> tuple[float, float]:
    """The interval between two opposite sides' coordinates that lies inside both."""
    low, high = (side_b, side_a) if side_a.mean() > side_b.mean() else (side_a, side_b)
    return float(low.max()), float(high.min())


def _pixels_to_ned(
    src: Any, r: FloatArray, c: FloatArray, site: Site, rasterio: Any
) -> tuple[FloatArray, FloatArray]:
    xs, ys = _apply(src.transform, c, r)
    lon, lat = rasterio.warp.transform(src.crs, "EPSG:4326", list(xs), list(ys))
    heights = np.full(len(lat), site.height_m)
    n, e, _ = geodetic_to_ned(np.radians(lat), np.radians(lon), heights, site)
    return np.asarray(n), np.asarray(e)


def _ned_to_pixels(
    src: Any, north: FloatArray, east: FloatArray, site: Site, rasterio: Any
) -> tuple[FloatArray, FloatArray]:
    lat, lon, _ = ned_to_geodetic(north, east, np.zeros_like(north), site)
    xs, ys = rasterio.warp.transform(
        "EPSG:4326", src.crs, list(np.degrees(lon)), list(np.degrees(lat))
    )
    c, r = _apply(~src.transform, np.asarray(xs), np.asarray(ys))
    return np.asarray(r), np.asarray(c)


def _apply(t: Any, x: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    """An affine transform's map of the points (x, y) (its six coefficients, a to f)."""
    return t.a * x + t.b * y + t.c, t.d * x + t.e * y + t.f


def _bilinear_pixels(band: FloatArray, r: FloatArray, c: FloatArray) -> FloatArray:
    """Bilinear interpolation of ``band`` at fractional (row, column) pixel-centre indices."""
    i = np.clip(np.floor(r).astype(np.int64), 0, band.shape[0] - 2)
    j = np.clip(np.floor(c).astype(np.int64), 0, band.shape[1] - 2)
    t, u = r - i, c - j
    return (1.0 - t) * ((1.0 - u) * band[i, j] + u * band[i, j + 1]) + t * (
        (1.0 - u) * band[i + 1, j] + u * band[i + 1, j + 1]
    )
