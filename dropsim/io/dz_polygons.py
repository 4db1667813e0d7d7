"""Drop-zone polygons: the boundary a bundle may land in and the hazards it must miss.

A polygon file is GeoJSON (RFC 7946: a ``Polygon`` or ``MultiPolygon`` geometry, a
``Feature`` or a ``FeatureCollection`` of them; coordinates ``[longitude, latitude]`` in
degrees, WGS84) or KML (every ``<Polygon>``'s ``outerBoundaryIs`` and ``innerBoundaryIs``
rings, ``longitude,latitude[,altitude]``). All the polygons of one file make one area (their
union; holes are holes). The vertices are carried into the site's NED frame (altitudes are
ignored: a polygon lies on the ground) and the geometry is shapely's in metres, east as x and
north as y, so that an impact's ``impact_north_m``/``impact_east_m`` is tested directly.

shapely is dropsim's ``terrain`` extra; without it reading a polygon file is a one-line
error naming the extra. See ``docs/guide/terrain-and-drop-zone.md``.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.frames import Site
from dropsim.io.geodesy import geodetic_to_ned

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Colours of a drawn boundary and hazards (maps and plots).
BOUNDARY_COLOUR = "#2ca02c"
HAZARD_COLOUR = "#d62728"
#: Largest polygon file read [bytes].
MAX_POLYGON_FILE_BYTES = 16 * 1024 * 1024
EXTRA_HINT = "install dropsim's terrain extra: pip install 'dropsim[terrain]'"


class PolygonFileError(ValueError):
    """A polygon file that cannot be used; ``str()`` is one line naming why."""


def _shapely(name: str) -> Any:
    try:
        import shapely
    except ImportError:
        raise PolygonFileError(f"{name}: drop-zone polygons need shapely: {EXTRA_HINT}") from None
    return shapely


Ring = list[tuple[float, float]]  # (longitude_deg, latitude_deg)
#: A polygon as read: its outer ring, then its holes.
RawPolygon = list[Ring]


def read_polygon_rings(data: bytes, name: str) -> list[RawPolygon]:
    """The polygons of a GeoJSON or KML file, as rings of (longitude, latitude) [deg].

    Raises
    ------
    PolygonFileError
        One line: the file and what is wrong (not GeoJSON or KML, no polygon, a ring of fewer
        than three distinct vertices, a coordinate out of range).
    """
    text = _text(data, name)
    stripped = text.lstrip()
    if stripped.startswith("{"):
        polygons = _geojson_polygons(text, name)
    elif stripped.startswith("<"):
        polygons = _kml_polygons(text, name)
    else:
        raise PolygonFileError(f"{name}: expected a GeoJSON object or a KML document")
    if not polygons:
        raise PolygonFileError(f"{name}: expected at least one polygon, found none")
    for polygon in polygons:
        for ring in polygon:
            _check_ring(ring, name)
    return polygons


def _text(data: bytes, name: str) -> str:
    if len(data) > MAX_POLYGON_FILE_BYTES:
        raise PolygonFileError(f"{name}: larger than {MAX_POLYGON_FILE_BYTES} bytes")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise PolygonFileError(f"{name}: not UTF-8 text (byte {exc.start})") from None


def _geojson_polygons(text: str, name: str) -> list[RawPolygon]:
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise PolygonFileError(f"{name}: not valid JSON (line {exc.lineno}: {exc.msg})") from None
    geometries = _geometries(doc, name)
    out: list[RawPolygon] = []
    for geom in geometries:
        kind, coords = geom.get("type"), geom.get("coordinates")
        if kind == "Polygon":
            out.append(_rings(coords, name))
        elif kind == "MultiPolygon" and isinstance(coords, list):
            out.extend(_rings(p, name) for p in coords)
        else:
            raise PolygonFileError(
                f"{name}: expected Polygon or MultiPolygon geometries, got {str(kind)[:40]!r}"
            )
    return out


def _geometries(doc: Any, name: str) -> list[dict[str, Any]]:
    if not isinstance(doc, dict):
        raise PolygonFileError(f"{name}: expected a GeoJSON object")
    kind = doc.get("type")
    if kind == "FeatureCollection" and isinstance(doc.get("features"), list):
        return [g for f in doc["features"] for g in _geometries(f, name)]
    if kind == "Feature":
        return _geometries(doc.get("geometry"), name)
    if kind == "GeometryCollection" and isinstance(doc.get("geometries"), list):
        return [g for sub in doc["geometries"] for g in _geometries(sub, name)]
    if kind in ("Polygon", "MultiPolygon"):
        return [doc]
    raise PolygonFileError(
        f"{name}: expected a FeatureCollection, Feature, Polygon or MultiPolygon, "
        f"got type {str(kind)[:40]!r}"
    )


def _rings(coords: Any, name: str) -> RawPolygon:
    if not isinstance(coords, list) or not coords:
        raise PolygonFileError(f"{name}: expected a polygon's coordinates as a list of rings")
    rings: RawPolygon = []
    for ring in coords:
        if not isinstance(ring, list):
            raise PolygonFileError(f"{name}: expected each ring as a list of positions")
        rings.append([_position(p, name) for p in ring])
    return rings


def _position(p: Any, name: str) -> tuple[float, float]:
    ok = isinstance(p, list) and len(p) >= 2
    ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in p[:2])
    if not ok:
        raise PolygonFileError(
            f"{name}: expected positions [longitude, latitude] in degrees, got {str(p)[:40]}"
        )
    return float(p[0]), float(p[1])


def _kml_polygons(text: str, name: str) -> list[RawPolygon]:
    if "<!DOCTYPE" in text or "<!ENTITY" in text:
        raise PolygonFileError(f"{name}: a KML file with a DTD or entities is not read")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise PolygonFileError(f"{name}: not well-formed XML ({exc})") from None
    out: list[RawPolygon] = []
    for poly in root.iter():
        if _local(poly.tag) != "Polygon":
            continue
        outer = [e for e in poly.iter() if _local(e.tag) == "outerBoundaryIs"]
        inner = [e for e in poly.iter() if _local(e.tag) == "innerBoundaryIs"]
        if len(outer) != 1:
            raise PolygonFileError(f"{name}: expected one outerBoundaryIs in each Polygon")
        out.append([_kml_ring(b, name) for b in (*outer, *inner)])
    return out


def _local(tag: str) -> str:
    return tag.rsplit("}", 1)[-1]


def _kml_ring(boundary: ET.Element, name: str) -> Ring:
    coords = [e for e in boundary.iter() if _local(e.tag) == "coordinates"]
    if len(coords) != 1 or not (coords[0].text or "").strip():
        raise PolygonFileError(f"{name}: expected a LinearRing's coordinates in each boundary")
    ring: Ring = []
    for tup in (coords[0].text or "").split():
        parts = tup.split(",")
        try:
            ring.append((float(parts[0]), float(parts[1])))
        except (ValueError, IndexError):
            raise PolygonFileError(
                f"{name}: expected KML coordinates 'longitude,latitude[,altitude]', "
                f"got {tup[:40]!r}"
            ) from None
    return ring


def _check_ring(ring: Ring, name: str) -> None:
    for lon, lat in ring:
        if not (math.isfinite(lon) and math.isfinite(lat) and -180 <= lon <= 180):
            raise PolygonFileError(f"{name}: longitude {lon!r}: expected -180 to 180 deg")
        if not -90 <= lat <= 90:
            raise PolygonFileError(f"{name}: latitude {lat!r}: expected -90 to 90 deg")
    if len(set(ring)) < 3:
        raise PolygonFileError(f"{name}: expected rings of at least 3 distinct vertices")


@dataclass(frozen=True, eq=False)
class Area:
    """One file's polygons in the site's NED frame.

    Attributes
    ----------
    name : str
        The file's name (as the scenario gives it), naming the area in reports.
    geometry : shapely geometry
        Their union, x east and y north [m].
    rings_ned : tuple of ndarray, shape (k, 2)
        Every ring's vertices (north, east) [m], for drawing.
    rings_deg : tuple of ndarray, shape (k, 2)
        The same rings as read, (longitude, latitude) [deg], for the map exports.
    """

    name: str
    geometry: Any
    rings_ned: tuple[FloatArray, ...]
    rings_deg: tuple[FloatArray, ...]

    def contains(self, north_m: FloatArray, east_m: FloatArray) -> BoolArray:
        """Whether each point is inside the area or on its edge (NaN points: False)."""
        shapely = _shapely(self.name)
        north, east = np.asarray(north_m, dtype=float), np.asarray(east_m, dtype=float)
        ok = np.isfinite(north) & np.isfinite(east)
        out = np.zeros(north.shape, dtype=bool)
        out[ok] = shapely.intersects_xy(self.geometry, east[ok], north[ok])
        return out


def area_from_rings(polygons: Sequence[RawPolygon], name: str, site: Site) -> Area:
    """The :class:`Area` of polygons read by :func:`read_polygon_rings`, about ``site``."""
    shapely = _shapely(name)
    parts, ned, deg = [], [], []
    for polygon in polygons:
        shells = []
        for ring in polygon:
            lonlat = np.array(ring, dtype=np.float64)
            n, e, _ = geodetic_to_ned(
                np.radians(lonlat[:, 1]), np.radians(lonlat[:, 0]), site.height_m, site
            )
            ned.append(np.column_stack([n, e]))
            deg.append(lonlat)
            shells.append(np.column_stack([e, n]))
        part = shapely.Polygon(shells[0], shells[1:])
        if not part.is_valid:
            raise PolygonFileError(
                f"{name}: a polygon is not valid ({shapely.is_valid_reason(part)[:80]})"
            )
        parts.append(part)
    return Area(
        name=name, geometry=shapely.union_all(parts), rings_ned=tuple(ned), rings_deg=tuple(deg)
    )


def read_area(data: bytes, name: str, site: Site) -> Area:
    """An area from a GeoJSON or KML file's bytes, about ``site``."""
    return area_from_rings(read_polygon_rings(data, name), name, site)


@dataclass(frozen=True, eq=False)
class DropZone:
    """A drop zone's boundary and hazards, in the site's NED frame.

    Attributes
    ----------
    boundary : Area
        Where a bundle may land.
    hazards : tuple of Area
        What a bundle must miss, each its own file.
    """

    boundary: Area
    hazards: tuple[Area, ...] = ()

    def outcome(self, north_m: FloatArray, east_m: FloatArray) -> DropZoneOutcome:
        """Where each impact fell: inside the boundary, in each hazard.

        Parameters
        ----------
        north_m, east_m : ndarray, shape (n,)
            Impact points, NED [m]; NaN for a drop that did not land (then in nothing).
        """
        return DropZoneOutcome(
            inside=self.boundary.contains(north_m, east_m),
            in_hazard=tuple(h.contains(north_m, east_m) for h in self.hazards),
        )


@dataclass(frozen=True, eq=False)
class DropZoneOutcome:
    """Per impact: inside the boundary, and in each hazard (boolean arrays of shape (n,))."""

    inside: BoolArray
    in_hazard: tuple[BoolArray, ...]

    @property
    def in_any_hazard(self) -> BoolArray:
        """In at least one hazard."""
        out = np.zeros(self.inside.shape, dtype=bool)
        for h in self.in_hazard:
            out |= h
        return out

    @property
    def good(self) -> BoolArray:
        """Inside the boundary and clear of every hazard (the plan's ``dz`` criterion)."""
        return self.inside & ~self.in_any_hazard
