"""GeoTIFF terrains in memory, for the terrain tests (rasterio from the test extra)."""

from __future__ import annotations

import numpy as np
import pytest


def north_up(west: float, north: float, dx: float, dy: float) -> object:
    """A north-up pixel grid whose top-left corner is (west, north) (rasterio's from_origin,
    which warns under affine 3)."""
    from affine import Affine

    return Affine(dx, 0.0, west, 0.0, -dy, north)


def geotiff(
    crs: str, transform: object, elevation: np.ndarray, nodata: float | None = None
) -> bytes:
    rasterio = pytest.importorskip("rasterio")  # installed by the test extra (.ci/run)
    from rasterio.io import MemoryFile

    with MemoryFile() as mem:
        with mem.open(
            driver="GTiff",
            height=elevation.shape[0],
            width=elevation.shape[1],
            count=1,
            dtype="float64",
            crs=crs,
            transform=transform,
            nodata=nodata,
        ) as dst:
            dst.write(elevation, 1)
        assert rasterio is not None
        return bytes(mem.read())
