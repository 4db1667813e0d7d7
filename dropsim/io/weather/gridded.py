"""Gridded forecasts and reanalyses (GRIB1, GRIB2 through cfgrib/ecCodes, CF netCDF) as a
profile at a site and a time.

How a forecast becomes a profile
--------------------------------
1. The wind ``u``, ``v`` (eastward, northward) is found on one kind of level: pressure
   (``isobaricInhPa``, a netCDF pressure axis), model (``hybrid``) or height
   (``heightAboveGround``, ``heightAboveSea``). ``u`` and ``v`` on different levels, or
   either missing, is an error.
2. Every field on those levels is interpolated *bilinearly in latitude and longitude* at the
   site, from the four grid points around it, then *linearly in time* between the two
   valid times that bracket the drop's (a time equal to one step takes that step alone).
   A site or a time outside the file is an error, never an extrapolation.
3. The altitude of each level at the site is its geopotential (``z``, m^2/s^2) or geopotential
   height (``gh``, gpm), interpolated like the wind and converted to a geometric altitude
   above sea level (:mod:`dropsim.io.weather.profile`: ``z = r0 H / (r0 - H)``, ``H = Phi /
   g0``); heights above ground add the file's orography; without any height the level's
   pressure goes through the 1976 standard atmosphere, with a warning.
4. An ensemble dimension (``number``, ``realization``, ``member``) is kept: one row per
   member.

Only the messages needed are decoded: the selection (four grid columns, two steps, the
members asked for) is made on xarray's lazy arrays before any value is read, and cfgrib
decodes a GRIB message only when a value of it is read. cfgrib's index of the file goes to
a temporary folder, never beside the input.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import math
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from dropsim.io.weather.profile import (
    FloatArray,
    WeatherFileError,
    WeatherProfile,
    components_from_speed_direction,
    geometric_from_geopotential_height_m,
    geometric_from_geopotential_m,
    sorted_profile_rows,
    standard_altitude_from_pressure_m,
)

#: GRIB level types searched for the wind, in this order.
GRIB_LEVEL_TYPES = (
    "isobaricInhPa",
    "isobaricInPa",
    "hybrid",
    "heightAboveGround",
    "heightAboveSea",
)

#: Names of each quantity: CF standard names first, then the variable names in use.
_NAMES: Mapping[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "u": (("eastward_wind",), ("u", "ua", "uwnd", "U", "UGRD")),
    "v": (("northward_wind",), ("v", "va", "vwnd", "V", "VGRD")),
    "speed": (("wind_speed",), ("ws", "wspd", "wind_speed")),
    "from": (("wind_from_direction",), ("wd", "wdir", "wind_direction")),
    "t": (("air_temperature",), ("t", "ta", "air", "T", "TMP", "temperature")),
    "z": (("geopotential",), ("z", "phi", "geopotential")),
    "gh": (("geopotential_height",), ("gh", "zg", "hgt", "HGT", "geopotential_height")),
    "p": (("air_pressure",), ("pres", "p", "pressure", "PRES")),
    "orog": (("surface_altitude",), ("orog", "hsurf", "HGT_surface")),
}
_LAT = ("latitude", "lat", "nav_lat")
_LON = ("longitude", "lon", "nav_lon")
_MEMBER = ("number", "member", "realization", "ensemble", "ens", "ensemble_member")
_PRESSURE_UNITS: Mapping[str, float] = {
    "Pa": 1.0,
    "hPa": 100.0,
    "mb": 100.0,
    "mbar": 100.0,
    "millibars": 100.0,
    "millibar": 100.0,
}


def _magic(path: Path) -> str:
    """``"grib"`` or ``"netcdf"`` from a file's first bytes, or a one-line error."""
    try:
        with path.open("rb") as f:
            head = f.read(8)
    except OSError as exc:
        raise WeatherFileError(path, f"cannot be read ({exc.strerror or exc})") from None
    kind = starts_like_a_forecast(head)
    if kind:
        return kind
    shown = head.decode("latin-1", errors="replace")
    raise WeatherFileError(
        path, f"not a GRIB or netCDF file (it starts with {shown!r}; expected GRIB, CDF or HDF5)"
    )


def starts_like_a_forecast(head: bytes) -> str:
    """``"grib"``, ``"netcdf"`` (netCDF 3 or HDF5-based netCDF 4) or ``""`` from a file's
    first eight bytes."""
    if head.startswith(b"GRIB"):
        return "grib"
    if head[:3] == b"CDF" or head.startswith(b"\x89HDF\r\n\x1a\n"):
        return "netcdf"
    return ""


def is_gridded_file(path: str | Path) -> bool:
    """Whether ``path`` starts like a GRIB or netCDF file."""
    try:
        _magic(Path(path))
    except WeatherFileError:
        return False
    return True


def _xarray() -> Any:
    try:
        import xarray
    except ImportError:
        raise WeatherFileError(
            "dropsim",
            "reading GRIB and netCDF needs the weather extra: pip install 'dropsim[weather]'",
        ) from None
    return xarray


def _find(ds: Any, what: str) -> str | None:
    standard, names = _NAMES[what]
    for name, var in ds.data_vars.items():
        if var.attrs.get("standard_name") in standard:
            return str(name)
    return next((n for n in names if n in ds.data_vars), None)


#: GRIB short names of each quantity; heights above ground also have the fixed-height wind
#: parameters (10 m and 100 m), which ecCodes names apart from ``u`` and ``v``.
_GRIB_SHORT_NAMES: Mapping[str, tuple[str, ...]] = {
    "u": ("u",),
    "v": ("v",),
    "t": ("t",),
    "z": ("z",),
    "gh": ("gh",),
    "pres": ("pres",),
}
_GRIB_FIXED_HEIGHTS: Mapping[str, tuple[str, ...]] = {"u": ("10u", "100u"), "v": ("10v", "100v")}


class _GribFile:
    """Opens the messages of one file, a level type and a short name at a time; every
    opening shares one index of the file (in a temporary folder)."""

    def __init__(self, path: Path, index_dir: str) -> None:
        self.path = path
        self.xr = _xarray()
        self.kwargs = {
            # one index per input file (several files may share the folder)
            "indexpath": str(Path(index_dir) / f"{hashlib.sha1(bytes(path)).hexdigest()[:16]}.idx"),
            "errors": "raise",
            "values_dtype": np.dtype("float64"),
        }
        self.opened: list[Any] = []

    def open(self, type_of_level: str, short_name: str) -> Any | None:
        """The one variable of these messages, with its level as a dimension (or None)."""
        keys = {"typeOfLevel": type_of_level, "shortName": short_name}
        try:
            ds = self.xr.open_dataset(
                self.path,
                engine="cfgrib",
                decode_timedelta=True,
                backend_kwargs={**self.kwargs, "filter_by_keys": keys},
            )
        except Exception as exc:  # cfgrib/ecCodes raise many kinds for a bad file
            raise WeatherFileError(self.path, f"GRIB: {_cfgrib_reason(exc)}") from None
        self.opened.append(ds)
        if len(ds.data_vars) != 1:
            return None
        var = next(iter(ds.data_vars.values()))
        if (
            type_of_level != "surface"
            and type_of_level in ds.coords
            and type_of_level not in var.dims
        ):
            var = var.expand_dims(type_of_level)
        return var

    def quantity(self, type_of_level: str, what: str) -> Any | None:
        """A quantity on a level type, its pieces (10 m, 100 m, the rest) joined."""
        names = _GRIB_SHORT_NAMES[what]
        if type_of_level == "heightAboveGround":
            names = names + _GRIB_FIXED_HEIGHTS.get(what, ())
        pieces = [v for v in (self.open(type_of_level, n) for n in names) if v is not None]
        if not pieces:
            return None
        joined = pieces[0] if len(pieces) == 1 else self.xr.concat(pieces, dim=type_of_level)
        return joined.sortby(type_of_level).rename(what)

    def close(self) -> None:
        for ds in self.opened:
            ds.close()


@contextlib.contextmanager
def _open_grib(path: Path) -> Iterator[tuple[Any, Any | None]]:
    """The wind's level type as one dataset (u, v and what else is on the same levels), and
    the surface fields (or None)."""
    with tempfile.TemporaryDirectory(prefix="dropsim-cfgrib-") as idx:
        grib = _GribFile(path, idx)
        try:
            found: dict[str, tuple[bool, bool]] = {}
            for t in GRIB_LEVEL_TYPES:
                u, v = grib.quantity(t, "u"), grib.quantity(t, "v")
                found[t] = (u is not None, v is not None)
                if u is not None and v is not None:
                    yield _grib_levels(grib, t, u, v), _grib_surface(grib)
                    return
            raise WeatherFileError(path, _no_wind_reason(found))
        finally:
            grib.close()


def _same_grid(a: Any, b: Any) -> bool:
    return bool(a.dims == b.dims and all(a[d].equals(b[d]) for d in a.dims))


def _grib_levels(grib: _GribFile, type_of_level: str, u: Any, v: Any) -> Any:
    if not _same_grid(u, v):
        raise WeatherFileError(
            grib.path,
            f"u on {dict(u.sizes)} but v on {dict(v.sizes)} (expected the two wind components "
            "on the same levels and grid)",
        )
    others = (grib.quantity(type_of_level, q) for q in ("t", "z", "gh", "pres"))
    same = [a for a in others if a is not None and _same_grid(a, u)]
    return grib.xr.merge([u, v, *same], compat="override", join="exact")


def _grib_surface(grib: _GribFile) -> Any | None:
    for name in ("orog", "z"):
        var = grib.open("surface", name)
        if var is not None:
            return var.to_dataset()
    return None


def _cfgrib_reason(exc: Exception) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) < 200 else text[:197] + "..."


def _no_wind_reason(found: Mapping[str, tuple[bool, bool]]) -> str:
    u_on = [t for t, (u, _) in found.items() if u]
    v_on = [t for t, (_, v) in found.items() if v]
    if u_on or v_on:
        return (
            f"u on {', '.join(u_on) or 'no'} levels but v on {', '.join(v_on) or 'no'} levels "
            "(expected both on the same levels)"
        )
    return f"no wind (expected u and v on one of the level types {', '.join(GRIB_LEVEL_TYPES)})"


@contextlib.contextmanager
def _open_netcdf(path: Path) -> Iterator[tuple[Any, Any | None]]:
    xr = _xarray()
    try:
        ds = xr.open_dataset(path, decode_timedelta=True)
    except Exception as exc:  # the netCDF engines raise many kinds for a bad file
        raise WeatherFileError(path, f"netCDF: {_cfgrib_reason(exc)}") from None
    try:
        has = (
            _find(ds, "u") is not None or _find(ds, "speed") is not None,
            _find(ds, "v") is not None or _find(ds, "from") is not None,
        )
        if not all(has):
            raise WeatherFileError(path, _no_wind_reason({"the file's": has}))
        yield ds, ds
    finally:
        ds.close()


@dataclasses.dataclass(frozen=True)
class _Axes:
    """The dimensions of the wind: names, and the vertical coordinate's kind."""

    lat: str
    lon: str
    time: str | None
    member: str | None
    level: str
    level_kind: str  # "pressure", "height_agl", "height_msl", "model"
    level_factor: float  # to Pa for pressure, to m for heights


def _coord_name(path: Path, var: Any, names: Sequence[str], what: str) -> str:
    for d in var.dims:
        if d in names or var[d].attrs.get("standard_name") in names:
            return str(d)
    raise WeatherFileError(path, f"no {what} axis on the wind (expected one of {', '.join(names)})")


def _level_kind(path: Path, var: Any, dim: str) -> tuple[str, float]:
    attrs = var[dim].attrs
    units = str(attrs.get("units", ""))
    if dim in ("isobaricInhPa", "isobaricInPa") or units in _PRESSURE_UNITS:
        return "pressure", _PRESSURE_UNITS.get(units, 100.0 if dim == "isobaricInhPa" else 1.0)
    if dim == "hybrid" or "model" in dim or "hybrid" in str(attrs.get("standard_name", "")):
        return "model", 1.0
    if units in ("m", "metre", "meter", "meters", "km"):
        factor = 1000.0 if units == "km" else 1.0
        msl = dim == "heightAboveSea" or attrs.get("standard_name") == "altitude"
        return ("height_msl" if msl else "height_agl"), factor
    raise WeatherFileError(
        path,
        f"vertical axis {dim!r} with units {units!r} (expected pressure, model levels or "
        "heights in m)",
    )


def _axes(path: Path, var: Any) -> _Axes:
    lat = _coord_name(path, var, _LAT, "latitude")
    lon = _coord_name(path, var, _LON, "longitude")
    member = next((str(d) for d in var.dims if d in _MEMBER), None)
    times = [str(d) for d in var.dims if d in ("time", "valid_time", "step")]
    if len(times) > 1:
        raise WeatherFileError(
            path,
            f"the wind varies along {' and '.join(times)} (expected one forecast run: "
            "one time axis)",
        )
    rest = [str(d) for d in var.dims if d not in (lat, lon, member, *times)]
    if len(rest) != 1:
        raise WeatherFileError(
            path, f"the wind has {len(rest)} vertical axes {rest} (expected one, with >= 2 levels)"
        )
    kind, factor = _level_kind(path, var, rest[0])
    return _Axes(lat, lon, times[0] if times else None, member, rest[0], kind, factor)


def _bracket(
    path: Path, grid: FloatArray, x: float, what: str, wrap: float = 0.0
) -> tuple[list[int], list[float]]:
    """Indices and weights of the two grid values around ``x`` (one if ``x`` is on one).

    ``wrap`` (360 for a global longitude axis) joins the last value to the first."""
    g = np.asarray(grid, dtype=np.float64)
    if g.size == 1:
        if x == g[0]:
            return [0], [1.0]
        raise WeatherFileError(path, f"{what} {x:g} is not the file's one {what} {g[0]:g}")
    if wrap:
        x = g.min() + (x - g.min()) % wrap
    order = np.argsort(g)
    s = g[order]
    hit = np.flatnonzero(s == x)
    if hit.size:
        return [int(order[hit[0]])], [1.0]
    k = int(np.searchsorted(s, x))
    if 0 < k < s.size:
        w = (x - s[k - 1]) / (s[k] - s[k - 1])
        return [int(order[k - 1]), int(order[k])], [1.0 - w, w]
    step = float(np.median(np.diff(s)))
    if wrap and abs(s[0] + wrap - s[-1] - step) <= 1e-6 * wrap:  # across the 0/360 seam
        w = (x - s[-1]) / step if x > s[-1] else (x + wrap - s[-1]) / step
        return [int(order[-1]), int(order[0])], [1.0 - w, w]
    raise WeatherFileError(
        path,
        f"{what} {x:g} outside the file's grid ({s[0]:g} to {s[-1]:g}) (expected a site "
        "inside the forecast's area)",
    )


def _valid_times(ds: Any, axes: _Axes) -> list[datetime]:
    if axes.time is None:
        t = ds.get("valid_time", ds.get("time"))
        values: Any = [] if t is None else np.atleast_1d(t.values)
    elif axes.time == "step":
        values = np.atleast_1d(ds["valid_time"].values)
    else:
        values = np.atleast_1d(ds[axes.time].values)
    return [_utc(v) for v in values]


def _utc(value: Any) -> datetime:
    seconds = (np.datetime64(value, "ns") - np.datetime64(0, "ns")) / np.timedelta64(1, "s")
    return datetime.fromtimestamp(float(seconds), tz=UTC)


def _time_bracket(
    path: Path, times: list[datetime], when: datetime | None
) -> tuple[list[int], list[float], datetime]:
    if not times:
        raise WeatherFileError(path, "no valid time in the file (expected a time coordinate)")
    if when is None:
        if len(times) == 1:
            return [0], [1.0], times[0]
        raise WeatherFileError(
            path,
            f"{len(times)} valid times from {_iso(times[0])} to {_iso(times[-1])} "
            "(expected the drop's time: give time_utc / --time)",
        )
    if not min(times) <= when <= max(times):
        raise WeatherFileError(
            path,
            f"time {_iso(when)} outside the file's valid times ({_iso(min(times))} to "
            f"{_iso(max(times))})",
        )
    seconds = np.array([t.timestamp() for t in times])
    idx, w = _bracket(path, seconds, when.timestamp(), "time")
    return idx, w, when


def _iso(t: datetime) -> str:
    return t.astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")


@dataclasses.dataclass(frozen=True)
class _Selection:
    """Where to read and how to weigh: (dim, indices, weights) of lat, lon, time."""

    picks: dict[str, tuple[list[int], list[float]]]
    members: list[int] | None  # indices along the member axis (None: no such axis)


def _at_site(path: Path, var: Any, axes: _Axes, sel: _Selection) -> FloatArray:
    """``var`` at the site and time: shape (n_members, n_levels), or (n_members,) without a
    vertical axis (a surface field)."""
    index: dict[str, list[int]] = {d: idx for d, (idx, _) in sel.picks.items() if d in var.dims}
    if sel.members is not None and axes.member in var.dims:
        index[str(axes.member)] = sel.members
    sub = var.isel(index)
    order = [d for d in (axes.member, axes.level) if d is not None and d in sub.dims]
    weighed = [d for d in sel.picks if d in sub.dims]
    data = np.asarray(sub.transpose(*order, *weighed).values, dtype=np.float64)
    for d in reversed(weighed):
        data = data @ np.asarray(sel.picks[d][1])
    if axes.member is None or axes.member not in var.dims:
        data = data[None, ...]
    if not np.all(np.isfinite(data)):
        raise WeatherFileError(path, f"{var.name}: missing values at the site (expected numbers)")
    return data


@dataclasses.dataclass(frozen=True)
class GriddedRequest:
    """Where and when to read a forecast.

    Attributes
    ----------
    latitude_deg, longitude_deg : float
        The site (WGS84, east positive) [deg].
    time_utc : datetime or None
        The drop's time (timezone-aware); ``None`` only for a file with one valid time.
    member : int or None
        One ensemble member by its number, or ``None`` for every member.
    ground_elevation_m : float or None
        The ground's elevation above sea level [m], used only for heights above ground in a
        file without orography.
    """

    latitude_deg: float
    longitude_deg: float
    time_utc: datetime | None = None
    member: int | None = None
    ground_elevation_m: float | None = None


def read_gridded_profile(path: str | Path, request: GriddedRequest) -> WeatherProfile:
    """The profile at ``request``'s site and time from a GRIB or netCDF file.

    Raises
    ------
    WeatherFileError
        One line naming the file: not a forecast, no wind, u and v on different levels,
        the site or time outside the file, a member it does not have, missing heights.
    """
    p = Path(path)
    kind = _magic(p)
    opener = _open_grib if kind == "grib" else _open_netcdf
    with opener(p) as (ds, surface):
        return _profile(p, ds, surface, request)


def _wind_vars(path: Path, ds: Any) -> tuple[Any, Any]:
    u_name, v_name = _find(ds, "u"), _find(ds, "v")
    if u_name is not None and v_name is not None:
        u, v = ds[u_name], ds[v_name]
    else:
        u, v = ds[_find(ds, "speed")], ds[_find(ds, "from")]
    if u.dims != v.dims or any(u[d].size != v[d].size for d in u.dims):
        raise WeatherFileError(
            path,
            f"{u.name} on {dict(u.sizes)} but {v.name} on {dict(v.sizes)} (expected the "
            "two wind components on the same levels and grid)",
        )
    return u, v


def _member_indices(
    path: Path, ds: Any, axes: _Axes, member: int | None
) -> tuple[list[int] | None, tuple[int, ...]]:
    if axes.member is None:
        number = ds.coords.get("number")
        n = int(number.values) if number is not None and number.size == 1 else 0
        if member is not None and member != n:
            raise WeatherFileError(path, f"member {member}: the file has member {n} alone")
        return None, (n,)
    numbers = [int(x) for x in np.atleast_1d(ds[axes.member].values)]
    if member is None:
        return list(range(len(numbers))), tuple(numbers)
    if member not in numbers:
        raise WeatherFileError(
            path, f"member {member}: not in the file (expected one of {numbers[0]}-{numbers[-1]})"
        )
    return [numbers.index(member)], (member,)


def _profile(path: Path, ds: Any, surface: Any | None, req: GriddedRequest) -> WeatherProfile:
    u_var, v_var = _wind_vars(path, ds)
    axes = _axes(path, u_var)
    if ds[axes.level].size < 2:
        raise WeatherFileError(path, "one level of wind (expected a profile: >= 2 levels)")
    lat_grid = np.asarray(ds[axes.lat].values, dtype=np.float64)
    lon_grid = np.asarray(ds[axes.lon].values, dtype=np.float64)
    picks = {
        axes.lat: _bracket(path, lat_grid, req.latitude_deg, "latitude"),
        axes.lon: _bracket(path, lon_grid, req.longitude_deg, "longitude", wrap=360.0),
    }
    t_idx, t_w, when = _time_bracket(path, _valid_times(ds, axes), req.time_utc)
    if axes.time is not None:
        picks[axes.time] = (t_idx, t_w)
    members, numbers = _member_indices(path, ds, axes, req.member)
    sel = _Selection(picks, members)
    u, v = _at_site(path, u_var, axes, sel), _at_site(path, v_var, axes, sel)
    if _find(ds, "u") is None:  # speed and direction
        u, v = components_from_speed_direction(u, v)
    levels = np.asarray(ds[axes.level].values, dtype=np.float64) * axes.level_factor
    alt, heights_from, notes = _heights(path, ds, surface, axes, sel, levels, req, u.shape)
    t_name = _find(ds, "t")
    temp = (
        _at_site(path, ds[t_name], axes, sel) if t_name and ds[t_name].dims == u_var.dims else None
    )
    pres = _pressures(path, ds, axes, sel, levels, u.shape)
    alt, u, v, (temp, pres) = sorted_profile_rows(alt, u, v, temp, pres)
    if not np.all(np.diff(alt, axis=1) > 0.0):
        raise WeatherFileError(
            path, "levels with the same altitude at the site (expected distinct)"
        )
    return WeatherProfile(
        source=str(path),
        latitude_deg=req.latitude_deg,
        longitude_deg=req.longitude_deg,
        time_utc=when,
        members=numbers,
        altitude_msl_m=alt,
        u_mps=u,
        v_mps=v,
        temperature_K=temp,
        pressure_Pa=pres,
        heights_from=heights_from,
        notes=tuple(notes),
    )


def _on_levels(ds: Any, what: str, dims: tuple[str, ...]) -> Any | None:
    name = _find(ds, what)
    return None if name is None or ds[name].dims != dims else ds[name]


def _heights(
    path: Path,
    ds: Any,
    surface: Any | None,
    axes: _Axes,
    sel: _Selection,
    levels: FloatArray,
    req: GriddedRequest,
    shape: tuple[int, ...],
) -> tuple[FloatArray, str, list[str]]:
    """Geometric altitude above sea level of every level at the site, how, and warnings."""
    dims = ds[_find(ds, "u") or _find(ds, "speed")].dims
    z, gh = _on_levels(ds, "z", dims), _on_levels(ds, "gh", dims)
    if axes.level_kind == "height_msl":
        return np.broadcast_to(levels, shape).copy(), "heights above sea level", []
    if axes.level_kind == "height_agl":
        ground, how = _ground(path, surface, axes, sel, req)
        return np.broadcast_to(levels, shape) + ground[:, None], f"heights above ground + {how}", []
    if z is not None:
        return geometric_from_geopotential_m(_at_site(path, z, axes, sel)), "geopotential", []
    if gh is not None:
        h = _at_site(path, gh, axes, sel)
        return geometric_from_geopotential_height_m(h), "geopotential height", []
    pres = _pressures(path, ds, axes, sel, levels, shape)
    if pres is None:
        raise WeatherFileError(
            path,
            "no heights for the wind's levels (expected geopotential z, geopotential "
            "height gh or pressure on them)",
        )
    note = (
        f"{path}: no geopotential in the file: the levels are placed at the 1976 standard "
        "atmosphere's altitude of their pressure (about 3 % off on a day 10 K from standard)"
    )
    return (
        standard_altitude_from_pressure_m(pres),
        "pressure through the standard atmosphere",
        [note],
    )


def _ground(
    path: Path, surface: Any | None, axes: _Axes, sel: _Selection, req: GriddedRequest
) -> tuple[FloatArray, str]:
    if surface is not None:
        orog, z = _find(surface, "orog"), _find(surface, "z")
        name = orog or z
        if name is not None and axes.level not in surface[name].dims:  # not z on the levels
            g = _at_site(path, surface[name], axes, sel).reshape(-1)
            return (g if orog else geometric_from_geopotential_m(g)), "the file's orography"
    if req.ground_elevation_m is None:
        raise WeatherFileError(
            path,
            "heights above ground without orography in the file (expected the ground's "
            "elevation: site.elevation_m / --elevation)",
        )
    return np.array([req.ground_elevation_m]), "the site's elevation"


def _pressures(
    path: Path, ds: Any, axes: _Axes, sel: _Selection, levels: FloatArray, shape: tuple[int, ...]
) -> FloatArray | None:
    if axes.level_kind == "pressure":
        return np.broadcast_to(levels, shape).copy()
    p = _on_levels(ds, "p", ds[_find(ds, "u") or _find(ds, "speed")].dims)
    if p is None:
        return None
    units = str(p.attrs.get("units", "Pa"))
    return _at_site(path, p, axes, sel) * _PRESSURE_UNITS.get(units, 1.0)


def gridded_time_range(path: str | Path) -> tuple[datetime, datetime]:
    """The first and last valid time of the wind in a GRIB or netCDF file."""
    p = Path(path)
    opener = _open_grib if _magic(p) == "grib" else _open_netcdf
    with opener(p) as (ds, _):
        u, _v = _wind_vars(p, ds)
        times = _valid_times(ds, _axes(p, u))
    return min(times), max(times)


def utc_time(text: str, what: str = "time") -> datetime:
    """A UTC time from ISO 8601 text (``2026-12-24T15:00Z``, ``2026-12-24 15:00``); naive
    times are UTC. Raises ``ValueError`` with a one-line message."""
    t = text.strip()
    if t.endswith(("Z", "z")):
        t = t[:-1] + "+00:00"
    try:
        when = datetime.fromisoformat(t)
    except ValueError:
        raise ValueError(
            f"{what}: {text!r} is not a time (expected ISO 8601, e.g. 2026-12-24T15:00Z)"
        ) from None
    if when.tzinfo is None:
        when = when.replace(tzinfo=UTC)
    if math.isnan(when.timestamp()):  # pragma: no cover - fromisoformat never gives one
        raise ValueError(f"{what}: {text!r}")
    return when.astimezone(UTC)
