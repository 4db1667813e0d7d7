"""Gridded forecasts (GRIB2 written by ecCodes, netCDF written by xarray) as a profile at a
site and a time: the interpolation in latitude/longitude (bilinear), time (linear), the
member handling and the height conversion, checked against the fields the tests wrote.

The fields are bilinear in latitude and longitude and linear in time, so the interpolation
must reproduce them exactly (to rounding: 1e-9 relative); the values are stored as IEEE
64-bit numbers (``grid_ieee``, precision 2), so the files hold the written numbers exactly.
"""

from __future__ import annotations

from datetime import datetime, timedelta
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("xarray")
pytest.importorskip("cfgrib")

from _support.weather_files import G0, H0, LATS, LEVELS, LONS, RUN, field, write_grib2

from dropsim.io.weather import (
    GriddedRequest,
    WeatherFileError,
    geometric_from_geopotential_height_m,
    read_gridded_profile,
    standard_altitude_from_pressure_m,
)


def expected(lat: float, lon: float, step: float, m: int, level: float) -> dict[str, float]:
    a, b = np.array([[lat]]), np.array([[lon]])
    return {n: float(field(n, a, b, level, step, m)[0, 0]) for n in ("u", "v", "t", "gh")}


@pytest.fixture(scope="module")
def ensemble(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Three members, steps 0, 3 and 6 h, u, v, t and geopotential on five levels."""
    path = tmp_path_factory.mktemp("grib") / "ens.grib2"
    return write_grib2(
        path, field, lats=LATS, lons=LONS, levels=LEVELS, steps_h=(0, 3, 6), members=(0, 1, 2)
    )


def at(hours: float) -> datetime:
    return RUN + timedelta(hours=hours)


def test_bilinear_in_space_linear_in_time_every_member(ensemble: Path) -> None:
    lat, lon, step = 47.3, 7.65, 4.5  # inside a cell, between the 3 h and 6 h steps
    p = read_gridded_profile(ensemble, GriddedRequest(lat, lon, at(step)))
    assert p.members == (0, 1, 2)
    assert p.time_utc == at(step)
    for i, m in enumerate(p.members):
        for k, level in enumerate(LEVELS):  # 1000 hPa is the lowest: the rows are in order
            e = expected(lat, lon, step, m, level)
            assert p.u_mps[i, k] == pytest.approx(e["u"], rel=1e-12, abs=1e-12)
            assert p.v_mps[i, k] == pytest.approx(e["v"], rel=1e-12, abs=1e-12)
            assert p.temperature_K is not None and p.pressure_Pa is not None
            assert p.temperature_K[i, k] == pytest.approx(e["t"], rel=1e-12)
            assert p.pressure_Pa[i, k] == level * 100.0
            # geometric altitude of the interpolated geopotential height: z = r0 H / (r0 - H)
            r0 = 6_356_766.0
            assert p.altitude_msl_m[i, k] == pytest.approx(r0 * e["gh"] / (r0 - e["gh"]), rel=1e-12)
    assert p.heights_from == "geopotential"
    assert p.notes == ()


def test_one_member_and_a_time_on_a_step(ensemble: Path) -> None:
    p = read_gridded_profile(ensemble, GriddedRequest(47.0, 8.0, at(3.0), member=2))
    assert p.members == (2,)
    e = expected(47.0, 8.0, 3.0, 2, 850.0)
    assert p.u_mps[0, 2] == pytest.approx(e["u"], rel=1e-12)


def test_geopotential_height_gives_the_geopotential_s_altitudes(
    tmp_path: Path, ensemble: Path
) -> None:
    gh = write_grib2(
        tmp_path / "gh.grib2",
        field,
        lats=LATS,
        lons=LONS,
        levels=LEVELS,
        steps_h=(0, 3, 6),
        members=(0, 1, 2),
        names=("u", "v", "gh"),
    )
    req = GriddedRequest(46.8, 8.2, at(1.0))
    a = read_gridded_profile(ensemble, req)
    b = read_gridded_profile(gh, req)
    assert b.heights_from == "geopotential height"
    np.testing.assert_allclose(b.altitude_msl_m, a.altitude_msl_m, rtol=1e-13)
    assert b.temperature_K is None


def test_the_conversion_of_geopotential_height() -> None:
    # The U.S. Standard Atmosphere 1976 tabulates the geopotential altitude of geometric
    # ones (H = r0 z / (r0 + z), r0 = 6 356 766 m): 3000 m is 2998.6 m', 10 000 m is
    # 9984.3 m' (to 0.1 m: the tolerance is half of it, the table's rounding).
    z = geometric_from_geopotential_height_m(np.array([2998.6, 9984.3]))
    np.testing.assert_allclose(z, [3000.0, 10_000.0], atol=0.05 * 1.01)


def test_pressure_through_the_standard_atmosphere() -> None:
    # U.S. Standard Atmosphere 1976, pressure at geometric altitudes (its table, 5 digits):
    # 1000 m 89 876 Pa, 3000 m 70 121 Pa, 5000 m 54 048 Pa, 15 000 m 12 111 Pa. A pressure
    # rounded to 0.5 Pa is about 0.05 m of altitude low down, 0.3 m at 15 km.
    z = standard_altitude_from_pressure_m(np.array([89_876.0, 70_121.0, 54_048.0, 12_111.0]))
    np.testing.assert_allclose(z, [1000.0, 3000.0, 5000.0, 15_000.0], atol=0.5)


def test_no_heights_falls_back_to_the_standard_atmosphere_with_a_warning(tmp_path: Path) -> None:
    path = write_grib2(
        tmp_path / "uv.grib2", field, lats=LATS, lons=LONS, levels=LEVELS, names=("u", "v")
    )
    p = read_gridded_profile(path, GriddedRequest(47.2, 7.2, None))
    assert p.heights_from == "pressure through the standard atmosphere"
    assert len(p.notes) == 1 and "standard atmosphere" in p.notes[0]
    np.testing.assert_allclose(
        p.altitude_msl_m[0], standard_altitude_from_pressure_m(np.array(LEVELS) * 100.0)
    )


def test_heights_above_ground_add_the_orography(tmp_path: Path) -> None:
    def agl(name: str, lat, lon, level, step, m):
        return {"u": 1.0 + level / 100 + 0 * lat, "v": -1.0 + 0 * lat}[name]

    path = write_grib2(
        tmp_path / "agl.grib2",
        agl,
        lats=LATS,
        lons=LONS,
        levels=(10, 80, 500),
        names=("u", "v"),
        type_of_level="heightAboveGround",
        surface={"orog": 420.0},
    )
    p = read_gridded_profile(path, GriddedRequest(47.2, 7.7, None))
    np.testing.assert_allclose(p.altitude_msl_m[0], [430.0, 500.0, 920.0], rtol=1e-12)
    np.testing.assert_allclose(p.u_mps[0], [1.1, 1.8, 6.0], rtol=1e-12)
    assert "orography" in p.heights_from


def test_heights_above_ground_without_orography_take_the_site_elevation(tmp_path: Path) -> None:
    def agl(name: str, lat, lon, level, step, m):
        return 1.0 + 0 * lat

    path = write_grib2(
        tmp_path / "agl.grib2",
        agl,
        lats=LATS,
        lons=LONS,
        levels=(10, 80),
        names=("u", "v"),
        type_of_level="heightAboveGround",
    )
    with pytest.raises(WeatherFileError, match="without orography"):
        read_gridded_profile(path, GriddedRequest(47.2, 7.7, None))
    p = read_gridded_profile(path, GriddedRequest(47.2, 7.7, None, ground_elevation_m=300.0))
    np.testing.assert_allclose(p.altitude_msl_m[0], [310.0, 380.0])


def test_longitudes_0_to_360(tmp_path: Path) -> None:
    lons = (350.0, 351.0, 352.0)
    path = write_grib2(
        tmp_path / "east.grib2",
        field,
        lats=LATS,
        lons=lons,
        levels=(1000.0, 850.0),
        names=("u", "v", "z"),
    )
    p = read_gridded_profile(path, GriddedRequest(47.25, -8.5, None))
    e = expected(47.25, 351.5, 0.0, 0, 1000.0)
    assert p.u_mps[0, 0] == pytest.approx(e["u"], rel=1e-12)


@pytest.mark.parametrize(
    ("request_", "match"),
    [
        (GriddedRequest(49.0, 7.5, at(1.0)), r"latitude 49 outside the file's grid \(46.5 to 48\)"),
        (GriddedRequest(47.0, 9.0, at(1.0)), r"longitude 9 outside"),
        (GriddedRequest(47.0, 8.0, at(7.0)), r"time 2026-12-24T19:00:00Z outside the file's valid"),
        (GriddedRequest(47.0, 8.0, at(-1.0)), r"outside the file's valid times"),
        (GriddedRequest(47.0, 8.0, None), r"3 valid times from .* \(expected the drop's time"),
        (GriddedRequest(47.0, 8.0, at(1.0), member=7), r"member 7: not in the file"),
    ],
)
def test_outside_the_file_is_a_one_line_error(
    ensemble: Path, request_: GriddedRequest, match: str
) -> None:
    with pytest.raises(WeatherFileError, match=match) as info:
        read_gridded_profile(ensemble, request_)
    assert "\n" not in str(info.value) and str(info.value).startswith(str(ensemble))


def test_u_and_v_on_different_levels(tmp_path: Path) -> None:
    u = write_grib2(tmp_path / "u.grib2", field, lats=LATS, lons=LONS, levels=LEVELS, names=("u",))
    v = write_grib2(
        tmp_path / "v.grib2",
        field,
        lats=LATS,
        lons=LONS,
        levels=(1, 2),
        names=("v",),
        type_of_level="hybrid",
    )
    both = tmp_path / "uv.grib2"
    both.write_bytes(u.read_bytes() + v.read_bytes())
    with pytest.raises(WeatherFileError, match="u on isobaricInhPa levels but v on hybrid levels"):
        read_gridded_profile(both, GriddedRequest(47.0, 8.0, None))


def test_no_wind_at_all(tmp_path: Path) -> None:
    t = write_grib2(tmp_path / "t.grib2", field, lats=LATS, lons=LONS, levels=LEVELS, names=("t",))
    with pytest.raises(WeatherFileError, match="no wind"):
        read_gridded_profile(t, GriddedRequest(47.0, 8.0, None))


def test_truncated_and_foreign_files(tmp_path: Path, ensemble: Path) -> None:
    cut = tmp_path / "cut.grib2"
    cut.write_bytes(ensemble.read_bytes()[: ensemble.stat().st_size // 2 + 17])
    with pytest.raises(WeatherFileError) as info:
        read_gridded_profile(cut, GriddedRequest(47.0, 8.0, at(1.0)))
    assert "\n" not in str(info.value)
    text = tmp_path / "notes.grib2"
    text.write_text("hello\n")
    with pytest.raises(WeatherFileError, match="not a GRIB or netCDF file"):
        read_gridded_profile(text, GriddedRequest(47.0, 8.0, None))


# -- netCDF ---------------------------------------------------------------------------------


def _netcdf(path: Path, *, members: bool = True, v_dims: tuple[str, ...] | None = None) -> Path:
    import xarray as xr

    lat = np.array(LATS)[:, None]
    lon = np.array(LONS)[None, :]
    numbers = [0, 1, 2] if members else [0]
    steps = [0.0, 3.0, 6.0]

    def cube(name: str) -> np.ndarray:
        return np.array(
            [[[field(name, lat, lon, lev, s, m) for lev in LEVELS] for s in steps] for m in numbers]
        )

    dims = ("number", "valid_time", "pressure_level", "latitude", "longitude")
    coords = {
        "number": numbers,
        "valid_time": [np.datetime64(at(s).replace(tzinfo=None), "ns") for s in steps],
        "pressure_level": ("pressure_level", np.array(LEVELS), {"units": "hPa"}),
        "latitude": ("latitude", np.array(LATS), {"units": "degrees_north"}),
        "longitude": ("longitude", np.array(LONS), {"units": "degrees_east"}),
    }
    data = {
        "u": (dims, cube("u"), {"standard_name": "eastward_wind", "units": "m s-1"}),
        "v": (v_dims or dims, cube("v"), {"standard_name": "northward_wind", "units": "m s-1"}),
        "z": (dims, cube("z"), {"standard_name": "geopotential", "units": "m2 s-2"}),
        "t": (dims, cube("t"), {"standard_name": "air_temperature", "units": "K"}),
    }
    if v_dims is not None:
        data["v"] = (v_dims, cube("v")[:, :, :, :, :2], data["v"][2])
    ds = xr.Dataset(data, coords=coords)
    if not members:
        ds = ds.isel(number=0)
    ds.to_netcdf(path)
    return path


def test_netcdf_reads_like_grib(tmp_path: Path, ensemble: Path) -> None:
    nc = _netcdf(tmp_path / "ens.nc")
    req = GriddedRequest(47.3, 7.65, at(4.5))
    a, b = read_gridded_profile(ensemble, req), read_gridded_profile(nc, req)
    assert b.members == a.members
    for name in ("altitude_msl_m", "u_mps", "v_mps", "temperature_K", "pressure_Pa"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-13, err_msg=name)


def test_netcdf_without_members(tmp_path: Path) -> None:
    nc = _netcdf(tmp_path / "one.nc", members=False)
    p = read_gridded_profile(nc, GriddedRequest(47.0, 8.0, at(3.0)))
    assert p.members == (0,)
    assert p.u_mps[0, 0] == pytest.approx(expected(47.0, 8.0, 3.0, 0, 1000.0)["u"], rel=1e-12)


def test_netcdf_u_and_v_on_different_grids(tmp_path: Path) -> None:
    dims = ("number", "valid_time", "pressure_level", "latitude", "lon2")
    nc = _netcdf(tmp_path / "bad.nc", v_dims=dims)
    with pytest.raises(WeatherFileError, match="expected the two wind components on the same"):
        read_gridded_profile(nc, GriddedRequest(47.0, 8.0, at(3.0)))


# -- bounded memory ---------------------------------------------------------------------------


@pytest.mark.slow
def test_a_200_MB_file_decodes_only_the_messages_it_needs(tmp_path: Path) -> None:
    """96 global 0.5-degree messages of 2.1 MB (8 steps x u, v, z x 4 levels); a time on one
    step needs 12 of them. The reading process's peak memory grows by far less than the
    file (measured in a child process: ecCodes allocates outside Python's tracemalloc)."""
    import subprocess
    import sys

    lats = tuple(90.0 - 0.5 * j for j in range(361))
    lons = tuple(0.5 * i for i in range(720))
    path = write_grib2(
        tmp_path / "big.grib2",
        field_global,
        lats=lats,
        lons=lons,
        levels=(1000.0, 925.0, 850.0, 700.0),
        steps_h=tuple(range(0, 24, 3)),
        names=("u", "v", "z"),
    )
    size = path.stat().st_size
    assert 190e6 < size < 220e6
    child = (
        "import resource, sys\n"
        "from datetime import datetime, UTC\n"
        "import cfgrib.messages, xarray\n"
        "from dropsim.io.weather import GriddedRequest, read_gridded_profile\n"
        "decoded = []\n"
        "get = cfgrib.messages.Message.message_get\n"
        "def counting(self, key, *args, **kwargs):\n"
        "    if key == 'values':\n"
        "        decoded.append(1)\n"
        "    return get(self, key, *args, **kwargs)\n"
        "cfgrib.messages.Message.message_get = counting\n"
        "before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "p = read_gridded_profile(sys.argv[1], GriddedRequest(47.1, 8.3, "
        "datetime(2026, 12, 24, 21, tzinfo=UTC)))\n"
        "after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
        "print((after - before) * 1024, len(decoded), float(p.u_mps[0, 0]))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", child, str(path)], capture_output=True, text=True, check=True
    ).stdout.split()
    grown, decoded, u = float(out[0]), int(out[1]), float(out[2])
    assert u == pytest.approx(
        float(field_global("u", np.array(47.1), np.array(8.3), 1000.0, 9.0, 0))
    )
    # the 9 h step's u, v and z on 4 levels: 12 of the 96 messages
    assert decoded == 12
    assert grown < 0.5 * size, f"peak memory grew by {grown / 1e6:.0f} MB for {size / 1e6:.0f} MB"


def field_global(name: str, lat, lon, level: float, step: float, m: int):
    if name == "z":
        return G0 * (H0[level] + 0.0 * lat + 0.001 * lon)
    return field(name, lat, lon, level, step, m)


def test_model_levels_with_geopotential_height(tmp_path: Path) -> None:
    """Hybrid (model) levels: the heights from their own geopotential height field."""

    def model(name: str, lat, lon, level, step, m):
        h = 100.0 * level + 0.0 * lat  # level 1 at 100 gpm ... level 4 at 400 gpm
        return {"u": 2.0 + level + 0 * lat, "v": -1.0 + 0 * lat, "gh": h}[name]

    path = write_grib2(
        tmp_path / "hybrid.grib2",
        model,
        lats=LATS,
        lons=LONS,
        levels=(4, 3, 2, 1),
        names=("u", "v", "gh"),
        type_of_level="hybrid",
    )
    p = read_gridded_profile(path, GriddedRequest(47.2, 7.7, None))
    np.testing.assert_allclose(
        p.altitude_msl_m[0], geometric_from_geopotential_height_m(np.array([100.0, 200, 300, 400]))
    )
    np.testing.assert_allclose(p.u_mps[0], [3.0, 4.0, 5.0, 6.0])
    assert p.pressure_Pa is None and p.heights_from == "geopotential height"
