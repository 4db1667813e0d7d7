"""Map exports of a campaign or of one drop: GeoJSON (RFC 7946) and KML.

What goes on the map is first collected as :class:`MapLayers` in local NED coordinates
(points, closed rings, 3-D lines, each with a colour and properties); :func:`geojson_document`
and :func:`kml_text` then place them on the earth about a :class:`~dropsim.io.geodesy.Site`.
The statistics are :class:`dropsim.summaries.DispersionStats`, computed by the campaign layer
above this one.

GeoJSON follows RFC 7946: WGS84, positions as ``[longitude, latitude, height]`` with the
height above the ellipsoid, polygon exterior rings counter-clockwise, no ``crs`` member.
Styling uses the widely read simplestyle properties (``marker-color``, ``stroke``...).
KML is written with simplekml (KML 2.2, as Google Earth reads it); trajectory heights are
``relativeToGround`` there, so they sit on the viewer's terrain.
"""

from __future__ import annotations

import contextlib
import html
import itertools
import json
import math
import os
import secrets
import unicodedata
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dropsim.frames import target_to_ned
from dropsim.io.atomic import json_safe as _json_value
from dropsim.io.geodesy import Site, ned_to_geodetic
from dropsim.summaries import DispersionStats

#: Decimal places of exported longitudes and latitudes: 1e-8 deg is about 1 mm.
COORD_DECIMALS = 8
#: Points on a drawn circle or ellipse.
RING_POINTS = 96
#: Steps of the miss colour scale, from on target to R95 and beyond.
COLOUR_STEPS = 10


class MapError(ValueError):
    """A map that cannot be made or written; the message is one line."""


@dataclass(frozen=True, kw_only=True)
class MapPoint:
    """A point on the ground (or at ``altitude_m`` above it) in the site's NED frame [m]."""

    name: str
    north_m: float
    east_m: float
    altitude_m: float = 0.0
    colour: str = "#000000"
    kind: str = "point"
    properties: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class MapRing:
    """A closed outline on the ground (circle, ellipse, a region with its ``holes``: each a
    ``(north_m, east_m)`` pair of arrays) in the site's NED frame [m]."""

    name: str
    north_m: np.ndarray
    east_m: np.ndarray
    holes: tuple[tuple[np.ndarray, np.ndarray], ...] = ()
    colour: str = "#000000"
    kind: str = "ring"
    properties: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class MapLine:
    """A 3-D line (a trajectory), NED position and altitude above the ground [m]."""

    name: str
    north_m: np.ndarray
    east_m: np.ndarray
    altitude_m: np.ndarray
    colour: str = "#1f77b4"
    kind: str = "trajectory"
    properties: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class MapLayers:
    """Everything one map shows, grouped into named folders."""

    title: str
    folders: tuple[tuple[str, tuple[MapPoint | MapRing | MapLine, ...]], ...]

    def items(self) -> Iterable[tuple[str, MapPoint | MapRing | MapLine]]:
        """(folder name, item) of every item, in order."""
        for name, items in self.folders:
            for item in items:
                yield name, item


# -- colours ---------------------------------------------------------------------------------

_RAMP = ((0.0, (26, 152, 80)), (0.5, (254, 224, 139)), (1.0, (215, 48, 39)))


def miss_colour(miss_m: float, scale_m: float) -> str:
    """``#rrggbb`` from green (on target) through yellow to red (``miss >= scale_m``), in
    :data:`COLOUR_STEPS` steps (so that a KML file shares a few styles)."""
    if not (math.isfinite(miss_m) and math.isfinite(scale_m) and scale_m > 0):
        return "#808080"
    f = round(min(max(miss_m / scale_m, 0.0), 1.0) * COLOUR_STEPS) / COLOUR_STEPS
    for (f0, c0), (f1, c1) in itertools.pairwise(_RAMP):
        if f <= f1:
            w = (f - f0) / (f1 - f0)
            rgb = [round(a + w * (b - a)) for a, b in zip(c0, c1, strict=True)]
            return "#{:02x}{:02x}{:02x}".format(*rgb)
    return "#{:02x}{:02x}{:02x}".format(*_RAMP[-1][1])  # pragma: no cover


# -- layers of a campaign and of one drop -----------------------------------------------------


def _circle(
    centre_x_m: float, centre_y_m: float, a_m: float, b_m: float, angle_rad: float
) -> tuple[np.ndarray, np.ndarray]:
    """Closed ellipse outline in the target frame (x down range, y cross range) [m]."""
    t = np.linspace(0.0, 2.0 * np.pi, RING_POINTS + 1)
    u, v = a_m * np.cos(t), b_m * np.sin(t)
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    x = centre_x_m + c * u - s * v
    y = centre_y_m + s * u + c * v
    x[-1], y[-1] = x[0], y[0]
    return x, y


def impact_layers(
    df: pd.DataFrame,
    stats: DispersionStats,
    *,
    target_north_m: float,
    target_east_m: float,
    wind_towards_rad: float,
    about: str = "target",
    title: str = "",
    trajectories: Sequence[MapLine] = (),
) -> MapLayers:
    """The map of a campaign: impacts, target, CEP circle, ellipses, MPI, trajectories.

    Parameters
    ----------
    df : pandas.DataFrame
        An impacts table (:func:`dropsim.io.impacts_table.read_impacts`).
    stats : DispersionStats
        Its statistics (target frame).
    target_north_m, target_east_m : float
        The target in the NED frame of the site [m].
    wind_towards_rad : float
        Heading the assumed wind blows towards (the x axis of the target frame) [rad].
    about : {"target", "mpi"}
        Centre of the CEP circle, with the matching radius.
    title : str
        Name of the map.
    trajectories : sequence of MapLine
        Optional 3-D lines, e.g. from :func:`trajectory_line`.
    """
    if about not in ("target", "mpi"):
        raise MapError(f"about: expected 'target' or 'mpi', got {about!r}")
    tn, te = target_north_m, target_east_m

    def to_ned(x: Any, y: Any) -> tuple[np.ndarray, np.ndarray]:
        n, e = target_to_ned(np.asarray(x, float), np.asarray(y, float), tn, te, wind_towards_rad)
        return np.asarray(n, float), np.asarray(e, float)

    scale = stats.r95_m if math.isfinite(stats.r95_m) and stats.r95_m > 0 else 1.0
    keep = ("drop_id", "status", "message", "miss_m", "miss_downwind_m", "miss_crosswind_m")
    extra = [c for c in ("impact_time_s", "wind_to_airspeed_ratio") if c in df.columns]
    points = []
    for rec in df.to_dict("records"):
        n, e = float(rec["impact_north_m"]), float(rec["impact_east_m"])
        if not (math.isfinite(n) and math.isfinite(e)):
            continue  # a drop that never reached the ground has no place on the map
        props = {k: _json_value(rec[k]) for k in (*keep, *extra) if k in rec}
        props["message"] = props.get("message") or ""
        points.append(
            MapPoint(
                name=f"drop {int(rec['drop_id'])}",
                north_m=n,
                east_m=e,
                colour=miss_colour(float(rec["miss_m"]), scale),
                kind="impact",
                properties=props,
            )
        )
    stat_items: list[MapPoint | MapRing | MapLine] = [
        MapPoint(name="target", north_m=tn, east_m=te, colour="#000000", kind="target")
    ]
    has_mpi = math.isfinite(stats.mpi_x_m) and math.isfinite(stats.mpi_y_m)
    if has_mpi:
        mn, me = to_ned(stats.mpi_x_m, stats.mpi_y_m)
        stat_items.append(
            MapPoint(
                name="mean point of impact",
                north_m=float(mn),
                east_m=float(me),
                colour="#d62728",
                kind="mpi",
                properties={
                    "mpi_downrange_m": _json_value(stats.mpi_x_m),
                    "mpi_crossrange_m": _json_value(stats.mpi_y_m),
                },
            )
        )
    if about == "target":
        cx, cy, radius, name = 0.0, 0.0, stats.cep_m, "CEP about target"
    else:
        cx, cy, radius, name = stats.mpi_x_m, stats.mpi_y_m, stats.cep_mpi_m, "CEP about MPI"
    if math.isfinite(radius) and radius > 0 and (about == "target" or has_mpi):
        rn, re = to_ned(*_circle(cx, cy, radius, radius, 0.0))
        stat_items.append(
            MapRing(
                name=f"{name} ({radius:.1f} m)",
                north_m=rn,
                east_m=re,
                colour="#000000",
                kind="cep",
                properties={"radius_m": radius, "about": about},
            )
        )
    for ell in stats.ellipses:
        if not (math.isfinite(ell.semi_major_m) and math.isfinite(ell.semi_minor_m)):
            continue
        en, ee = to_ned(
            *_circle(
                ell.center_x_m,
                ell.center_y_m,
                ell.semi_major_m,
                ell.semi_minor_m,
                ell.orientation_rad,
            )
        )
        stat_items.append(
            MapRing(
                name=ell.label,
                north_m=en,
                east_m=ee,
                colour="#d62728",
                kind="ellipse",
                properties={
                    "semi_major_m": ell.semi_major_m,
                    "semi_minor_m": ell.semi_minor_m,
                    "orientation_from_downrange_deg": math.degrees(ell.orientation_rad),
                },
            )
        )
    folders: list[tuple[str, tuple[MapPoint | MapRing | MapLine, ...]]] = [
        ("impacts", tuple(points)),
        ("statistics", tuple(stat_items)),
    ]
    if trajectories:
        folders.append(("trajectories", tuple(trajectories)))
    return MapLayers(title=title or "dropsim impacts", folders=tuple(folders))


def plan_layers(
    doc: Mapping[str, Any],
    *,
    target_north_m: float,
    target_east_m: float,
    title: str,
    release_altitude_m: float | None = None,
) -> MapLayers:
    """The map of a release plan (``plan.json`` of ``dropsim plan``): each mode's launch
    acceptability region as a polygon (release points, site NED frame), its CARP (guided) or
    best point flown, and the target.

    The region and the points are drawn on the ground, under the release points (as a
    footprint of where to release overhead); their release altitude above the target's
    ground is in their name and in the property ``release_altitude_agl_m``.

    Parameters
    ----------
    doc : mapping
        The plan's summary, as :func:`dropsim.campaign.plan.read_plan` returns it.
    target_north_m, target_east_m : float
        The target in the site's NED frame [m].
    title : str
        The map's title.
    release_altitude_m : float or None
        The plan's release altitude above the target's ground [m].
    """
    settings = doc.get("settings", {})
    probability = settings.get("probability")
    at = "" if release_altitude_m is None else f", release at {release_altitude_m:.0f} m AGL"
    altitude = {} if release_altitude_m is None else {"release_altitude_agl_m": release_altitude_m}
    radius = settings.get("radius_m")
    colours = {"guided": "#d62728", "unguided": "#ff7f0e"}
    folders: list[tuple[str, tuple[MapPoint | MapRing | MapLine, ...]]] = []
    for mode, region in sorted(doc.get("regions", {}).items()):
        if not isinstance(region, Mapping):
            continue
        colour = colours.get(mode, "#1f77b4")
        items: list[MapPoint | MapRing | MapLine] = []
        bound = region.get("bound")
        if isinstance(bound, Mapping):
            angle = np.linspace(0.0, 2.0 * math.pi, 73)
            r = float(bound["radius_m"])
            items.append(
                MapRing(
                    name=f"{mode} bound searched ({_percent(region.get('explored_fraction'))} "
                    "explored)",
                    north_m=float(bound["centre_north_m"]) + r * np.cos(angle),
                    east_m=float(bound["centre_east_m"]) + r * np.sin(angle),
                    colour=colour,
                    kind="bound",
                    properties={
                        "mode": mode,
                        "radius_m": r,
                        "explored_fraction": _json_value(region.get("explored_fraction")),
                        "stop_reason": region.get("stop_reason"),
                    },
                )
            )
        polygons = region.get("polygons") or []
        for k, poly in enumerate(polygons):
            north = np.asarray(poly["north_m"], dtype=float)
            east = np.asarray(poly["east_m"], dtype=float)
            holes = tuple(
                (
                    np.append(np.asarray(h["north_m"], float), h["north_m"][0]),
                    np.append(np.asarray(h["east_m"], float), h["east_m"][0]),
                )
                for h in poly.get("holes") or []
            )
            which = f" {k + 1} of {len(polygons)}" if len(polygons) > 1 else ""
            items.append(
                MapRing(
                    name=f"{mode} LAR{which} (p >= {probability:g}){at}",
                    north_m=np.append(north, north[0]),
                    east_m=np.append(east, east[0]),
                    holes=holes,
                    colour=colour,
                    kind="ring",
                    properties={
                        "mode": mode,
                        "probability": probability,
                        "radius_m": radius,
                        **altitude,
                        "area_m2": _json_value(region.get("area_m2")),
                        "n_regions": len(polygons),
                        **{k: _json_value(v) for k, v in region.get("extent", {}).items()},
                    },
                )
            )
        carp = region.get("carp")
        point = carp if isinstance(carp, Mapping) else region.get("best")
        if isinstance(point, Mapping):
            label = "CARP" if isinstance(carp, Mapping) else "best point flown"
            items.append(
                MapPoint(
                    name=f"{mode} {label}: p = {point['p']:.2f}{at}",
                    north_m=float(point["north_m"]),
                    east_m=float(point["east_m"]),
                    colour=colour,
                    kind="release",
                    properties={
                        "p": point["p"],
                        "p_ci_low": point["p_ci_low"],
                        "p_ci_high": point["p_ci_high"],
                        "drops": point["drops"],
                        "median_miss_m": _json_value(point["median_miss_m"]),
                        "release_heading_deg": math.degrees(point["heading_rad"]) % 360.0,
                        **altitude,
                    },
                )
            )
        if items:
            folders.append((f"{mode} release region", tuple(items)))
    folders.append(
        (
            "target",
            (
                MapPoint(
                    name=f"target (R = {radius:g} m)" if radius is not None else "target",
                    north_m=target_north_m,
                    east_m=target_east_m,
                    colour="#000000",
                    kind="target",
                ),
            ),
        )
    )
    return MapLayers(title=title, folders=tuple(folders))


def _percent(fraction: Any) -> str:
    return f"{100.0 * fraction:.0f} %" if isinstance(fraction, float) else "?"


def trajectory_line(
    north_m: Any, east_m: Any, altitude_m: Any, *, name: str, properties: Mapping[str, Any]
) -> MapLine:
    """A trajectory as a 3-D line (positions NED, altitude above the ground) [m]."""
    return MapLine(
        name=name,
        north_m=np.asarray(north_m, dtype=float),
        east_m=np.asarray(east_m, dtype=float),
        altitude_m=np.asarray(altitude_m, dtype=float),
        properties={k: _json_value(v) for k, v in properties.items()},
    )


def trajectory_layers(
    frame: pd.DataFrame,
    events: Sequence[Mapping[str, Any]],
    *,
    target_north_m: float | None,
    target_east_m: float | None,
    title: str,
    properties: Mapping[str, Any],
) -> MapLayers:
    """The map of one drop: its 3-D track, its phase events, the target (when known).

    Parameters
    ----------
    frame : pandas.DataFrame
        A trajectory table (:func:`dropsim.io.trajectory.trajectory_frame`).
    events : sequence of mapping
        Its events (name, time_s, north_m, east_m, altitude_m).
    target_north_m, target_east_m : float or None
        The target in the site's NED frame [m]; None leaves it off the map.
    """
    line = trajectory_line(
        frame["true_north_m"],
        frame["true_east_m"],
        -frame["true_down_m"].to_numpy(dtype=float),
        name=title,
        properties=properties,
    )
    marks = [
        MapPoint(
            name=str(ev["name"]),
            north_m=float(ev["north_m"]),
            east_m=float(ev["east_m"]),
            altitude_m=float(ev["altitude_m"]),
            colour="#1f77b4",
            kind="event",
            properties={
                "time_s": _json_value(float(ev["time_s"])),
                "altitude_m": _json_value(float(ev["altitude_m"])),
            },
        )
        for ev in events
    ]
    if target_north_m is not None and target_east_m is not None:
        marks.append(
            MapPoint(
                name="target",
                north_m=target_north_m,
                east_m=target_east_m,
                colour="#000000",
                kind="target",
            )
        )
    return MapLayers(title=title, folders=(("trajectory", (line,)), ("events", tuple(marks))))


# -- GeoJSON ---------------------------------------------------------------------------------


def _lonlat(site: Site, north_m: Any, east_m: Any, altitude_m: Any) -> list[list[float]]:
    lat, lon, h = ned_to_geodetic(north_m, east_m, -np.asarray(altitude_m, dtype=float), site)
    lon_d = np.round(np.degrees(np.atleast_1d(lon)), COORD_DECIMALS)
    lat_d = np.round(np.degrees(np.atleast_1d(lat)), COORD_DECIMALS)
    h_r = np.round(np.atleast_1d(h), 3)
    return [[float(a), float(b), float(c)] for a, b, c in zip(lon_d, lat_d, h_r, strict=True)]


def _counter_clockwise(ring: list[list[float]]) -> list[list[float]]:
    """RFC 7946 section 3.1.6: exterior rings are counter-clockwise (in lon, lat)."""
    x = np.array([p[0] for p in ring])
    y = np.array([p[1] for p in ring])
    area2 = float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))
    return ring if area2 >= 0 else ring[::-1]


def _unwrapped(positions: list[list[float]]) -> list[list[float]]:
    """The positions with longitudes made continuous (no step above 180 deg)."""
    out = [list(positions[0])] if positions else []
    for p in positions[1:]:
        lon = p[0]
        prev = out[-1][0]
        lon += 360.0 * round((prev - lon) / 360.0)
        out.append([lon, *p[1:]])
    return out


def _normalised(part: list[list[float]]) -> list[list[float]]:
    """A part that lies between two antimeridians, shifted into [-180, 180] deg."""
    mid = 0.5 * (min(p[0] for p in part) + max(p[0] for p in part))
    shift = -360.0 * round(mid / 360.0)
    return [[round(p[0] + shift, COORD_DECIMALS), *p[1:]] for p in part]


def _crossing(a: list[float], b: list[float], lon: float) -> list[float]:
    """The point of segment a-b (continuous longitudes) at longitude ``lon``."""
    w = (lon - a[0]) / (b[0] - a[0])
    rest = (round(x + w * (y - x), COORD_DECIMALS) for x, y in zip(a[1:], b[1:], strict=True))
    return [lon, *rest]


def _split_line(positions: list[list[float]]) -> list[list[list[float]]]:
    """RFC 7946 section 3.1.9: a line that crosses the antimeridian cut into parts that do
    not, each part ending (and the next starting) on it."""
    line = _unwrapped(positions)
    if all(-180.0 <= p[0] <= 180.0 for p in line):
        return [positions]
    parts: list[list[list[float]]] = [[line[0]]]
    for a, b in itertools.pairwise(line):
        lo, hi = sorted((a[0], b[0]))
        first, last = math.ceil((lo - 180.0) / 360.0), math.floor((hi - 180.0) / 360.0)
        edges = [180.0 + 360.0 * k for k in range(first, last + 1)]  # antimeridians passed
        for edge in sorted(edges, reverse=b[0] < a[0]):
            if lo < edge < hi:
                cut = _crossing(a, b, edge)
                parts[-1].append(cut)
                parts.append([cut])
        parts[-1].append(b)
    return [_normalised(part) for part in parts if len(part) >= 2]


def _clip(ring: list[list[float]], edge: float, keep_west: bool) -> list[list[float]]:
    """Sutherland-Hodgman: the closed ring clipped to lon <= edge (or >= edge)."""

    def inside(p: list[float]) -> bool:
        return p[0] <= edge if keep_west else p[0] >= edge

    out: list[list[float]] = []
    for a, b in itertools.pairwise(ring):
        if inside(a):
            out.append(a)
        if inside(a) != inside(b) and a[0] != b[0]:
            out.append(_crossing(a, b, edge))
    if out and out[0] != out[-1]:
        out.append(out[0])
    return out


def _split_ring(ring: list[list[float]]) -> list[list[list[float]]]:
    """RFC 7946 section 3.1.9: a closed ring that crosses the antimeridian as the rings on
    either side of it (a ring of a drop zone spans far less than 180 deg of longitude)."""
    cont = _unwrapped(ring)
    if all(-180.0 <= p[0] <= 180.0 for p in cont):
        return [ring]
    lons = [p[0] for p in cont]
    edge = 180.0 + 360.0 * math.floor((max(lons) - 180.0) / 360.0)
    if not min(lons) < edge:  # every point beyond one antimeridian: only shifted
        return [_normalised(cont)]
    halves = [_clip(cont, edge, keep_west=True), _clip(cont, edge, keep_west=False)]
    return [_normalised(h) for h in halves if len(h) >= 4]


def _same_side(a: list[list[float]], b: list[list[float]]) -> bool:
    """Whether two rings lie on the same side of the antimeridian (their mean longitudes'
    signs agree)."""
    return (sum(p[0] for p in a) >= 0.0) == (sum(p[0] for p in b) >= 0.0)


def geojson_document(layers: MapLayers, site: Site) -> dict[str, Any]:
    """The layers as an RFC 7946 FeatureCollection (a plain ``dict`` ready for JSON)."""
    features = []
    for folder, item in layers.items():
        props: dict[str, Any] = {"name": item.name, "kind": item.kind, "folder": folder}
        props.update(item.properties)
        if isinstance(item, MapPoint):
            geometry = {
                "type": "Point",
                "coordinates": _lonlat(site, item.north_m, item.east_m, item.altitude_m)[0],
            }
            props["marker-color"] = item.colour
            props["marker-size"] = "small" if item.kind in ("impact", "event") else "medium"
        elif isinstance(item, MapRing):
            ring = _lonlat(site, item.north_m, item.east_m, np.zeros_like(item.north_m))
            ring[-1] = ring[0]
            polygons = [[_counter_clockwise(r)] for r in _split_ring(ring)]
            for hn, he in item.holes:  # RFC 7946 3.1.6: holes clockwise
                hole = _lonlat(site, hn, he, np.zeros_like(hn))
                hole[-1] = hole[0]
                for piece in _split_ring(hole):
                    # a hole goes with the piece of the outline on its side of the antimeridian
                    side = [p for p in polygons if _same_side(p[0], piece)]
                    (side[0] if side else polygons[0]).append(_counter_clockwise(piece)[::-1])
            geometry = (
                {"type": "Polygon", "coordinates": polygons[0]}
                if len(polygons) == 1
                else {"type": "MultiPolygon", "coordinates": polygons}
            )
            props.update({"stroke": item.colour, "stroke-width": 2, "fill-opacity": 0.0})
        else:
            lines = _split_line(_lonlat(site, item.north_m, item.east_m, item.altitude_m))
            geometry = (
                {"type": "LineString", "coordinates": lines[0]}
                if len(lines) == 1
                else {"type": "MultiLineString", "coordinates": lines}
            )
            props.update({"stroke": item.colour, "stroke-width": 2})
        features.append({"type": "Feature", "geometry": geometry, "properties": props})
    return {
        "type": "FeatureCollection",
        "name": layers.title,
        "site": {
            "latitude_deg": math.degrees(site.latitude_rad),
            "longitude_deg": math.degrees(site.longitude_rad),
            "height_m": site.height_m,
        },
        "features": features,
    }


# -- KML ---------------------------------------------------------------------------------------


def _kml_colour(rgb: str, alpha: int = 255) -> str:
    """``#rrggbb`` as KML's ``aabbggrr``."""
    r, g, b = rgb[1:3], rgb[3:5], rgb[5:7]
    return f"{alpha:02x}{b}{g}{r}"


def _kml_style(st: Any, kind: str, colour: str) -> Any:
    """The simplekml style ``st`` set for an item of that kind and colour."""
    if kind in ("ring", "cep", "ellipse", "bound"):
        st.linestyle.color = _kml_colour(colour)
        st.linestyle.width = 2
        st.polystyle.fill = 0
    elif kind == "trajectory":
        st.linestyle.color = _kml_colour(colour)
        st.linestyle.width = 2
    else:
        st.iconstyle.color = _kml_colour(colour)
        st.iconstyle.scale = 0.6 if kind in ("impact", "event") else 1.1
        st.iconstyle.icon.href = "http://maps.google.com/mapfiles/kml/shapes/placemark_circle.png"
        st.labelstyle.scale = 0.0 if kind == "impact" else 0.9
    return st


def _kml_properties(obj: Any, properties: Mapping[str, Any]) -> None:
    """An item's properties as its balloon and its extended data."""
    # The balloon is HTML: each value is escaped as HTML text (so that markup in a message
    # shows as text), and the whole as XML text.
    balloon = "<br/>".join(
        html.escape(_printable(f"{k}: {_describe(v)}")) for k, v in properties.items()
    )
    obj.description = _xml_text(balloon, printable=False)
    for k, v in properties.items():
        obj.extendeddata.newdata(name=_xml_text(str(k)), value=_xml_text(_describe(v)))


def kml_text(layers: MapLayers, site: Site) -> str:
    """The layers as a KML 2.2 document (simplekml), one folder per layer group."""
    import simplekml

    kml = simplekml.Kml(name=_xml_text(layers.title))
    styles: dict[tuple[str, str], Any] = {}

    def style(kind: str, colour: str) -> Any:
        if (kind, colour) not in styles:
            styles[(kind, colour)] = _kml_style(simplekml.Style(), kind, colour)
        return styles[(kind, colour)]

    def degrees(north: Any, east: Any, alt: Any) -> list[tuple[float, float, float]]:
        lat, lon, _ = ned_to_geodetic(north, east, -np.asarray(alt, dtype=float), site)
        lon_d = np.round(np.degrees(np.atleast_1d(lon)), COORD_DECIMALS)
        lat_d = np.round(np.degrees(np.atleast_1d(lat)), COORD_DECIMALS)
        alt_r = np.round(np.broadcast_to(np.asarray(alt, dtype=float), lon_d.shape), 2)
        return [(float(a), float(b), float(c)) for a, b, c in zip(lon_d, lat_d, alt_r, strict=True)]

    kml.parsetext(parse=False)  # every text below is escaped here, once (_xml_text)
    folders: dict[str, Any] = {}
    for folder_name, item in layers.items():
        if folder_name not in folders:
            folders[folder_name] = kml.newfolder(name=_xml_text(folder_name))
        folder = folders[folder_name]
        name = _xml_text(item.name)
        if isinstance(item, MapPoint):
            obj = folder.newpoint(
                name=name, coords=degrees(item.north_m, item.east_m, item.altitude_m)
            )
            if item.altitude_m:
                obj.altitudemode = simplekml.AltitudeMode.relativetoground
        elif isinstance(item, MapRing):
            obj = folder.newpolygon(
                name=name,
                outerboundaryis=degrees(item.north_m, item.east_m, np.zeros_like(item.north_m)),
                innerboundaryis=[degrees(hn, he, np.zeros_like(hn)) for hn, he in item.holes],
            )
            obj.altitudemode = simplekml.AltitudeMode.clamptoground
            obj.tessellate = 1
        else:
            obj = folder.newlinestring(
                name=name, coords=degrees(item.north_m, item.east_m, item.altitude_m)
            )
            obj.altitudemode = simplekml.AltitudeMode.relativetoground
            obj.extrude = 0
        obj.style = style(item.kind, item.colour)
        if item.properties:
            _kml_properties(obj, item.properties)
    return str(kml.kml())


def _describe(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)


def _printable(text: str) -> str:
    """``text`` without control characters (the C0 and C1 controls and DEL, lone surrogates,
    the two non-characters XML 1.0 forbids); a tab, newline or return becomes a space."""
    return "".join(" " if c in "\t\n\r" else c for c in text if c in "\t\n\r" or _allowed(c))


def _allowed(c: str) -> bool:
    cat = unicodedata.category(c)
    return not (cat in ("Cc", "Cs") or ord(c) in _NONCHARACTERS)


#: Code points XML 1.0 (section 2.2) does not allow, outside the controls.
_NONCHARACTERS = frozenset((0xFFFE, 0xFFFF))


def _xml_text(text: str, *, printable: bool = True) -> str:
    """``text`` as XML character data: control characters dropped, ``& < > " '`` escaped."""
    return html.escape(_printable(text) if printable else text, quote=True)


# -- writing ---------------------------------------------------------------------------------


def geojson_text(layers: MapLayers, site: Site) -> str:
    """:func:`geojson_document` as strict JSON text."""
    return json.dumps(geojson_document(layers, site), indent=1, allow_nan=False) + "\n"


def write_maps(
    layers: MapLayers, site: Site, *, geojson: Path | None = None, kml: Path | None = None
) -> list[Path]:
    """Write the GeoJSON and/or KML files of the layers: all of them or none.

    Both texts are made before anything is written; each is staged in a temporary file
    beside its destination, and only when every file is complete on disk are they renamed
    into place. A failed write leaves none of the new files (and the older ones, if any, as
    they were).

    Returns
    -------
    list of Path
        The files written, GeoJSON first.

    Raises
    ------
    MapError
        A file cannot be written (one line naming it).
    """
    texts: list[tuple[Path, str]] = []
    if geojson is not None:
        texts.append((Path(geojson), geojson_text(layers, site)))
    if kml is not None:
        texts.append((Path(kml), kml_text(layers, site)))
    staged: list[tuple[Path, Path]] = []
    placed: list[Path] = []
    path = Path()
    try:
        for path, text in texts:
            tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
            staged.append((tmp, path))
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            with os.fdopen(fd, "wb") as f:
                f.write(text.encode("utf-8"))
                f.flush()
                os.fsync(f.fileno())
        for tmp, path in staged:
            os.replace(tmp, path)
            placed.append(path)
    except OSError as exc:
        for tmp, _ in staged:
            with contextlib.suppress(OSError):
                tmp.unlink()
        for done in placed:  # a rename that failed after another succeeded: none stays
            with contextlib.suppress(OSError):
                done.unlink()
        raise MapError(f"{path}: cannot write ({exc.strerror or exc})") from None
    return [p for _, p in staged]


def write_geojson(layers: MapLayers, site: Site, path: Path) -> Path:
    """Write :func:`geojson_document` to ``path`` (atomically)."""
    return write_maps(layers, site, geojson=path)[0]


def write_kml(layers: MapLayers, site: Site, path: Path) -> Path:
    """Write :func:`kml_text` to ``path`` (atomically)."""
    return write_maps(layers, site, kml=path)[0]
