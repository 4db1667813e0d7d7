"""The ``site``, ``target`` and ``release`` sections: where the drop is."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from dropsim.frames import Site
from dropsim.io.fields import DEG, FieldReader, join_key
from dropsim.io.geodesy import geodetic_to_ned
from dropsim.io.sections.dz import ground_and_terrain, read_site_terrain
from dropsim.truth.terrain import Terrain


@dataclasses.dataclass(frozen=True)
class Placement:
    site: Site | None
    ground_elevation_m: float | None
    target_north_m: float
    target_east_m: float
    release_north_m: float
    release_east_m: float
    release_altitude_m: float
    release_heading_rad: float
    terrain: Terrain | None = None


def _site_section(r: FieldReader, node: Any, key: str) -> Site:
    m = r.mapping(node, key)
    names = ("latitude_deg", "longitude_deg", "elevation_m")
    r.check_keys(m, key, (*names, "terrain"), names)
    v = {k: r.number(m[k], join_key(key, k)) for k in names}
    return r.build(
        key,
        lambda: Site.from_degrees(v["latitude_deg"], v["longitude_deg"], v["elevation_m"]),
        {"latitude": join_key(key, "latitude_deg"), "longitude": join_key(key, "longitude_deg"),
         "elevation": join_key(key, "elevation_m")},
    )  # fmt: skip


def _horizontal(
    r: FieldReader, m: Mapping[str, Any], key: str, site: Site | None, height_m: float
) -> tuple[float, float] | None:
    """North/east from ``north_m``/``east_m`` or ``latitude_deg``/``longitude_deg`` (with a
    site); ``None`` when neither pair is given."""
    has_ne = "north_m" in m or "east_m" in m
    has_ll = "latitude_deg" in m or "longitude_deg" in m
    if has_ne and has_ll:
        raise r.error(key, "give either north_m/east_m or latitude_deg/longitude_deg, not both")
    if has_ne:
        for k in ("north_m", "east_m"):
            if k not in m:
                raise r.error(join_key(key, k), "missing required key")
        return r.number(m["north_m"], join_key(key, "north_m")), r.number(
            m["east_m"], join_key(key, "east_m")
        )
    if has_ll:
        for k in ("latitude_deg", "longitude_deg"):
            if k not in m:
                raise r.error(join_key(key, k), "missing required key")
        if site is None:
            raise r.error(
                join_key(key, "latitude_deg"),
                "a geodetic position needs a site (site: latitude_deg, longitude_deg, elevation_m)",
            )
        lat = r.number(m["latitude_deg"], join_key(key, "latitude_deg"))
        lon = r.number(m["longitude_deg"], join_key(key, "longitude_deg"))
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise r.error(
                key,
                f"expected latitude -90 to 90 and longitude -180 to 180 deg, got {lat!r}, {lon!r}",
            )
        n, e, _ = geodetic_to_ned(math.radians(lat), math.radians(lon), height_m, site)
        if math.hypot(float(n), float(e)) > MAX_SITE_DISTANCE_M:
            raise r.error(
                key,
                f"{math.hypot(float(n), float(e)) / 1000:.1f} km from the site (expected within "
                f"{MAX_SITE_DISTANCE_M / 1000:g} km: the frame is a flat-Earth NED at the site)",
            )
        return float(n), float(e)
    return None


#: Farthest a geodetic target or release may lie from the site [m].
MAX_SITE_DISTANCE_M = 50_000.0


def placement_section(r: FieldReader, top: Mapping[str, Any]) -> Placement:
    """Site, target and release: NED offsets (the paper's), geodetic positions about a
    site, or the release as a bearing and range from the target; altitudes above the
    ground (``altitude_m`` = ``altitude_agl_m``) or above sea level. With ``site.terrain``
    the ground is the terrain's elevation under the target unless ``target.elevation_m``
    gives it (:mod:`dropsim.io.sections.dz`)."""
    site = _site_section(r, top["site"], "site") if "site" in top else None
    target, elevation = _target(r, top["target"], site)
    terrain = None
    if site is not None and "terrain" in top["site"]:
        elevations = read_site_terrain(r, top["site"]["terrain"], "site.terrain", site)
        given = elevation if "elevation_m" in top["target"] else None
        elevation, terrain = ground_and_terrain(r, elevations, target, given)
    height = elevation if elevation is not None else 0.0
    rm = r.mapping(top["release"], "release")
    r.check_keys(
        rm,
        "release",
        ("north_m", "east_m", "latitude_deg", "longitude_deg", "bearing_deg", "range_m",
         "altitude_m", "altitude_agl_m", "altitude_msl_m", "heading_deg"),
        (),
    )  # fmt: skip
    altitude = _release_altitude(r, rm, elevation)
    polar = "bearing_deg" in rm or "range_m" in rm
    release = _horizontal(r, rm, "release", site, height + altitude)
    if polar:
        if release is not None:
            raise r.error("release.bearing_deg", "give a position or bearing_deg/range_m, not both")
        release = _bearing_and_range(r, rm, target)
    if release is None:
        raise r.error(
            "release.north_m",
            "missing required key (or latitude_deg/longitude_deg, or bearing_deg/range_m)",
        )
    return Placement(
        site=site,
        ground_elevation_m=elevation,
        target_north_m=target[0],
        target_east_m=target[1],
        release_north_m=release[0],
        release_east_m=release[1],
        release_altitude_m=altitude,
        release_heading_rad=r.number(rm.get("heading_deg", 0.0), "release.heading_deg") * DEG,
        terrain=terrain,
    )


def _target(
    r: FieldReader, node: Any, site: Site | None
) -> tuple[tuple[float, float], float | None]:
    """The target's north/east [m] and the ground's elevation [m] (the target's, else the
    site's; ``None`` when neither gives it)."""
    tm = r.mapping(node, "target")
    r.check_keys(
        tm, "target", ("north_m", "east_m", "latitude_deg", "longitude_deg", "elevation_m"), ()
    )
    elevation: float | None = site.height_m if site is not None else None
    if "elevation_m" in tm:
        elevation = r.number(tm["elevation_m"], "target.elevation_m")
        if not -500.0 <= elevation <= 9000.0:
            raise r.error("target.elevation_m", f"expected -500 to 9000 m, got {elevation!r}")
    height = elevation if elevation is not None else 0.0
    target = _horizontal(r, tm, "target", site, height)
    if target is None:
        raise r.error("target.north_m", "missing required key (or latitude_deg/longitude_deg)")
    return target, elevation


def _release_altitude(r: FieldReader, rm: Mapping[str, Any], elevation: float | None) -> float:
    """The release altitude above the target's ground [m], from exactly one of
    ``altitude_m``, ``altitude_agl_m`` or ``altitude_msl_m``."""
    alt_keys = [k for k in ("altitude_m", "altitude_agl_m", "altitude_msl_m") if k in rm]
    if not alt_keys:
        raise r.error(
            "release.altitude_m",
            "missing required key (altitude_m or altitude_agl_m above the target's ground, "
            "or altitude_msl_m above sea level)",
        )
    if len(alt_keys) > 1:
        raise r.error(
            join_key("release", alt_keys[1]),
            f"give only one release altitude ({alt_keys[0]} given)",
        )
    altitude = r.number(rm[alt_keys[0]], join_key("release", alt_keys[0]))
    if alt_keys[0] == "altitude_msl_m":
        if elevation is None:
            raise r.error(
                "release.altitude_msl_m",
                "an altitude above sea level needs the ground's elevation (site or "
                "target.elevation_m)",
            )
        altitude -= elevation
    if not altitude > 0.0:
        raise r.error(
            join_key("release", alt_keys[0]),
            "expected > 0 m above the target's ground level (release below ground), "
            f"got {altitude!r} m above it",
        )
    return altitude


def _bearing_and_range(
    r: FieldReader, rm: Mapping[str, Any], target: tuple[float, float]
) -> tuple[float, float]:
    """The release's north/east [m] from ``bearing_deg`` (clockwise from north) and
    ``range_m`` from the target."""
    for k in ("bearing_deg", "range_m"):
        if k not in rm:
            raise r.error(join_key("release", k), "missing required key")
    bearing = r.number(rm["bearing_deg"], "release.bearing_deg") * DEG
    rng = r.number(rm["range_m"], "release.range_m")
    if not 0.0 <= rng <= MAX_SITE_DISTANCE_M:
        raise r.error("release.range_m", f"expected 0 to {MAX_SITE_DISTANCE_M:g} m, got {rng!r}")
    return target[0] + rng * math.cos(bearing), target[1] + rng * math.sin(bearing)


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("site", "terrain"): (
        "path",
        "none (flat ground)",
        "Elevation model of the ground: a GeoTIFF (the `terrain` extra) or a plain CSV grid, "
        "relative to the scenario file; the drop ends where its path meets it "
        "([terrain](../model/atmosphere-and-site.md#terrain)).",
    ),
    ("target", "north_m"): (
        "float",
        "required",
        "North coordinate of the target [m].",
    ),
    ("target", "east_m"): (
        "float",
        "required",
        "East coordinate of the target [m].",
    ),
    ("release", "north_m"): (
        "float",
        "required",
        "North coordinate of the release point [m].",
    ),
    ("release", "east_m"): (
        "float",
        "required",
        "East coordinate of the release point [m].",
    ),
    ("release", "altitude_m"): (
        "float",
        "required",
        "Release altitude above the target's ground [m], > 0.",
    ),
    ("release", "heading_deg"): (
        "float",
        "0",
        "Heading at release, clockwise from north [deg].",
    ),
    ("target", "latitude_deg"): (
        "float [deg]",
        "none",
        "WGS84 latitude of the target (needs a site).",
    ),
    ("target", "longitude_deg"): (
        "float [deg]",
        "none",
        "WGS84 longitude of the target (needs a site).",
    ),
    ("target", "elevation_m"): (
        "float [m]",
        "site's",
        "Elevation of the ground plane above sea level.",
    ),
    ("release", "latitude_deg"): (
        "float [deg]",
        "none",
        "WGS84 latitude of the release (needs a site).",
    ),
    ("release", "longitude_deg"): (
        "float [deg]",
        "none",
        "WGS84 longitude of the release (needs a site).",
    ),
    ("release", "bearing_deg"): (
        "float [deg]",
        "none",
        "Bearing from the target to the release, clockwise from north.",
    ),
    ("release", "range_m"): (
        "float [m]",
        "none",
        "Distance from the target to the release.",
    ),
    ("release", "altitude_agl_m"): (
        "float [m]",
        "none",
        "Release altitude above the target's ground (= altitude_m).",
    ),
    ("release", "altitude_msl_m"): (
        "float [m]",
        "none",
        "Release altitude above mean sea level.",
    ),
    ("site", "latitude_deg"): (
        "float [deg]",
        "required",
        "WGS84 latitude of the NED origin (the target's ground).",
    ),
    ("site", "longitude_deg"): ("float [deg]", "required", "WGS84 longitude, east positive."),
    ("site", "elevation_m"): (
        "float [m]",
        "required",
        "Elevation of the ground above mean sea level.",
    ),
}
