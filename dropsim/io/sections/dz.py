"""The ``dz`` section, and the terrain helpers of ``site.terrain`` (read in
:mod:`dropsim.io.sections.placement`): the ground as it is.

``site: {..., terrain: FILE}`` names an elevation model (:mod:`dropsim.io.terrain`: a GeoTIFF
or the plain grid). With it the drop's ground (the frame's ``down = 0``, which guidance aims
at and release altitudes above the ground are measured from) is the terrain's elevation
under the target, unless ``target.elevation_m`` gives it; every drop ends where its path
meets the terrain.

``dz: {boundary: FILE, hazards: [FILE, ...]}`` names GeoJSON or KML polygons
(:mod:`dropsim.io.dz_polygons`): where a bundle may land and what it must miss. It needs a
site (the polygons are in latitude and longitude). No drop depends on it; the statistics,
the report, the maps and ``dropsim plan --criterion dz`` read it.

Each file is read through the scenario's input files (its digest enters the campaign's
identity, a campaign folder keeps its copy), and the resolved scenario writes the keys as
they were given. See ``docs/guide/terrain-and-drop-zone.md``.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING, Any

from dropsim.frames import Site
from dropsim.io.dz_polygons import MAX_POLYGON_FILE_BYTES, Area, DropZone, PolygonFileError
from dropsim.io.dz_polygons import read_area as _read_area
from dropsim.io.terrain import (
    MAX_TERRAIN_FILE_BYTES,
    TerrainFileError,
    read_elevations,
    terrain_above,
)
from dropsim.scenario import FromFiles
from dropsim.truth.terrain import Terrain, TerrainExtentError

if TYPE_CHECKING:
    from dropsim.io.fields import FieldReader

#: Most hazard files of a drop zone.
MAX_HAZARDS = 100
#: The top-level keys of the ``dz`` section.
DZ_KEYS = ("boundary", "hazards")

#: The key reference's text for the keys no parameter dataclass mirrors.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("", "dz"): (
        "mapping",
        "none",
        (
            "The drop zone: boundary (a GeoJSON or KML polygon file) and hazards (a list of "
            "them); needs a site ([terrain and drop zone](../guide/terrain-and-drop-zone.md))."
        ),
    ),
}


def read_site_terrain(r: FieldReader, written: Any, key: str, site: Site) -> Terrain:
    """The elevations (above mean sea level) of the file ``site.terrain`` names, on a grid
    about the site."""
    name = r.string(written, key)
    path, data = r.inputs.read_bytes(
        r,
        name,
        key,
        max_bytes=MAX_TERRAIN_FILE_BYTES,
        what="terrain file",
        limit="dropsim.io.terrain.MAX_TERRAIN_FILE_BYTES",
    )
    try:
        return read_elevations(data, str(path), site)
    except TerrainFileError as exc:
        raise r.error(key, str(exc)) from None


def ground_and_terrain(
    r: FieldReader,
    elevations: Terrain,
    target: tuple[float, float],
    target_elevation_m: float | None,
    key: str = "site.terrain",
) -> tuple[float, Terrain]:
    """The drop's ground elevation [m] (``target.elevation_m`` if given, else the terrain's
    under the target) and the terrain as heights above it."""
    if target_elevation_m is None:
        try:
            target_elevation_m = elevations.height_at(*target)
        except TerrainExtentError:
            raise r.error(
                key,
                f"the target (north {target[0]:.1f} m, east {target[1]:.1f} m) is outside the "
                f"terrain's extent ({elevations.extent_text()})",
            ) from None
    try:
        return target_elevation_m, terrain_above(elevations, target_elevation_m, key)
    except TerrainFileError as exc:
        raise r.error(key, str(exc).removeprefix(f"{key}: ")) from None


def terrain_record(name: Any, terrain: Terrain) -> FromFiles:
    """The record by which the resolved scenario writes ``site.terrain`` as it was given."""
    return FromFiles(section="site", keys={"terrain": name}, value=terrain)


def _area(r: FieldReader, written: Any, key: str, site: Site) -> Area:
    name = r.string(written, key)
    path, data = r.inputs.read_bytes(
        r,
        name,
        key,
        max_bytes=MAX_POLYGON_FILE_BYTES,
        what="polygon file",
        limit="dropsim.io.dz_polygons.MAX_POLYGON_FILE_BYTES",
    )
    try:
        area = _read_area(data, str(path), site)
    except PolygonFileError as exc:
        raise r.error(key, str(exc)) from None
    return replace(area, name=name)  # named as the scenario names it


def dz_section(r: FieldReader, node: Any, site: Site | None) -> tuple[DropZone, FromFiles]:
    """The ``dz`` section: the drop zone and the record that writes it back as given."""
    m = r.mapping(node, "dz")
    r.check_keys(m, "dz", DZ_KEYS, ("boundary",))
    if site is None:
        raise r.error(
            "dz", "drop-zone polygons are in latitude and longitude: they need a site (site:)"
        )
    boundary = _area(r, m["boundary"], "dz.boundary", site)
    hazards_node = m.get("hazards", [])
    if not isinstance(hazards_node, list) or len(hazards_node) > MAX_HAZARDS:
        raise r.error("dz.hazards", f"expected a list of at most {MAX_HAZARDS} polygon files")
    hazards = tuple(_area(r, h, f"dz.hazards[{i}]", site) for i, h in enumerate(hazards_node))
    zone = DropZone(boundary=boundary, hazards=hazards)
    keys: dict[str, Any] = {"boundary": m["boundary"]}
    if hazards_node:
        keys["hazards"] = list(hazards_node)
    return zone, FromFiles(section="dz", keys=keys, value=zone)
