"""``dropsim weather fetch`` against mocked clients (Herbie for GFS and GEFS, ecmwf-opendata
for ECMWF): NOT run against the real services (no network where this was written). The
mocks check what dropsim asks for (run, steps, levels, members, variables) and answer with
GRIB2 files written by ecCodes; the netCDF dropsim writes must hold the box around the site
and give the same profile as the full fields."""

from __future__ import annotations

import re
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("herbie")
pytest.importorskip("ecmwf.opendata")

from _support.weather_files import write_grib2

from dropsim.cli import app
from dropsim.io.weather import GriddedRequest, WeatherFileError, read_gridded_profile
from dropsim.io.weather import fetch as fetch_module
from dropsim.io.weather.fetch import FetchRequest, fetch_forecast, run_and_steps

RUN00 = datetime(2026, 12, 24, 0, 0, tzinfo=UTC)
NOW = datetime(2026, 12, 24, 10, 0, tzinfo=UTC)
DROP = datetime(2026, 12, 24, 15, 30, tzinfo=UTC)
LATS = tuple(54.0 - j for j in range(15))  # 54 N to 40 N
LONS = tuple(float(i) for i in range(16))  # 0 to 15 E


def field(name: str, lat: np.ndarray, lon: np.ndarray, level: float, step: float, m: int):
    height = 44_330.8 * (1.0 - (level / 1013.25) ** 0.190263)  # about the ISA's
    return {
        "u": 2.0 + 0.1 * lat + 0.2 * lon + 0.3 * step + m + height / 1000,
        "v": -1.0 + 0.05 * lat * lon - 0.1 * step - m + 0 * lat,
        "t": 288.0 - 0.0065 * height + 0 * lat,
        "gh": height + 3.0 * lat + 0 * lon,
    }[name]


def _levels(search: str) -> list[int]:
    return [int(x) for x in re.search(r"\(([\d|]+)\) mb", search).group(1).split("|")]


class FakeHerbie:
    calls: ClassVar[list[dict[str, Any]]] = []

    def __init__(
        self,
        date: datetime,
        *,
        model: str,
        product: str,
        fxx: int,
        save_dir: Path,
        verbose: bool,
        member: int | None = None,
    ) -> None:
        self.kw = {"date": date, "model": model, "product": product, "fxx": fxx, "member": member}

    def download(self, search: str, *, save_dir: Path, verbose: bool, errors: str) -> Path:
        FakeHerbie.calls.append({**self.kw, "search": search})
        m = self.kw["member"] or 0
        path = Path(save_dir) / f"{self.kw['model']}_{m}_{self.kw['fxx']}.grib2"
        return write_grib2(
            path,
            field,
            lats=LATS,
            lons=LONS,
            levels=_levels(search),
            steps_h=(self.kw["fxx"],),
            members=None if self.kw["member"] is None else (m,),
            names=("u", "v", "t", "gh"),
            run=self.kw["date"],
        )


class FakeClient:
    calls: ClassVar[list[dict[str, Any]]] = []

    def __init__(self, source: str) -> None:
        self.source = source

    def retrieve(self, **request: Any) -> None:
        FakeClient.calls.append({"source": self.source, **request})
        write_grib2(
            Path(request["target"]),
            field,
            lats=LATS,
            lons=LONS,
            levels=request["levelist"],
            steps_h=request["step"],
            names=tuple(request["param"]),
            run=RUN00,
        )


@pytest.fixture(autouse=True)
def mocked_clients(monkeypatch: pytest.MonkeyPatch) -> None:
    import ecmwf.opendata
    import herbie

    FakeHerbie.calls, FakeClient.calls = [], []
    monkeypatch.setattr(herbie, "Herbie", FakeHerbie)
    monkeypatch.setattr(ecmwf.opendata, "Client", FakeClient)
    monkeypatch.setattr(fetch_module, "GEFS_MEMBERS", (0, 1, 2))


def test_the_run_and_the_steps_around_the_drop() -> None:
    assert run_and_steps("gfs", DROP, NOW) == (datetime(2026, 12, 24, 0, tzinfo=UTC), (15, 16))
    assert run_and_steps("ecmwf", DROP, NOW)[1] == (15, 18)
    on_step = datetime(2026, 12, 24, 18, tzinfo=UTC)
    assert run_and_steps("gefs", on_step, NOW)[1] == (18,)
    with pytest.raises(ValueError, match="beyond its 144 h"):
        run_and_steps("ecmwf", datetime(2027, 1, 2, tzinfo=UTC), NOW)


def test_gfs_asks_for_the_levels_and_cuts_the_box(tmp_path: Path) -> None:
    out = fetch_forecast(
        FetchRequest("gfs", 47.2, 8.3, DROP, 1.0), tmp_path / "gfs.nc", now_utc=NOW
    )
    assert [c["fxx"] for c in FakeHerbie.calls] == [15, 16]
    assert {c["product"] for c in FakeHerbie.calls} == {"pgrb2.0p25"}
    assert FakeHerbie.calls[0]["search"].startswith(":(UGRD|VGRD|TMP|HGT):(1000|975|")
    import xarray as xr

    with xr.open_dataset(out) as ds:
        assert list(ds["latitude"].values) == [48.0, 47.0]
        assert list(ds["longitude"].values) == [8.0, 9.0]
        assert ds.sizes["valid_time"] == 2
    full = write_grib2(
        tmp_path / "full.grib2",
        field,
        lats=LATS,
        lons=LONS,
        levels=fetch_module.LEVELS_HPA["gfs"],
        steps_h=(15, 16),
        names=("u", "v", "t", "gh"),
        run=RUN00,
    )
    req = GriddedRequest(47.2, 8.3, DROP)
    a, b = read_gridded_profile(out, req), read_gridded_profile(full, req)
    for name in ("altitude_msl_m", "u_mps", "v_mps", "temperature_K", "pressure_Pa"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-12, err_msg=name)


def test_gefs_fetches_every_member(tmp_path: Path) -> None:
    out = fetch_forecast(FetchRequest("gefs", 47.2, 8.3, DROP), tmp_path / "gefs.nc", now_utc=NOW)
    assert sorted((c["member"], c["fxx"]) for c in FakeHerbie.calls) == [
        (m, s) for m in (0, 1, 2) for s in (15, 18)
    ]
    p = read_gridded_profile(out, GriddedRequest(47.2, 8.3, DROP))
    assert p.members == (0, 1, 2)
    np.testing.assert_allclose(p.u_mps[2] - p.u_mps[0], 2.0, rtol=1e-12)


def test_ecmwf_open_data(tmp_path: Path) -> None:
    out = fetch_forecast(FetchRequest("ecmwf", 47.2, 8.3, DROP), tmp_path / "ifs.nc", now_utc=NOW)
    (call,) = FakeClient.calls
    assert call["date"] == "20261224" and call["time"] == 0 and call["step"] == [15, 18]
    assert call["levtype"] == "pl" and call["param"] == ["u", "v", "t", "gh"]
    assert read_gridded_profile(out, GriddedRequest(47.2, 8.3, DROP)).members == (0,)


def test_a_failing_client_is_one_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(self: FakeClient, **request: Any) -> None:
        raise ConnectionError("no route to host")

    monkeypatch.setattr(FakeClient, "retrieve", refuse)
    with pytest.raises(WeatherFileError, match=r"ecmwf 2026-12-24 00Z steps \[15, 18\]: no route"):
        fetch_forecast(FetchRequest("ecmwf", 47.2, 8.3, DROP), tmp_path / "x.nc", now_utc=NOW)
    assert not (tmp_path / "x.nc").exists()


def test_the_command(tmp_path: Path) -> None:
    out = tmp_path / "f.nc"
    res = CliRunner().invoke(
        app,
        [
            "weather",
            "fetch",
            "ecmwf",
            "--site",
            "47.2,8.3",
            "--time",
            "2026-12-24T15:30Z",
            "--out",
            str(out),
        ],
    )
    assert res.exit_code == 0, res.output
    assert out.is_file() and f"wrote {out}" in res.output
    res = CliRunner().invoke(
        app,
        [
            "weather",
            "fetch",
            "icon",
            "--site",
            "47,8",
            "--time",
            "2026-12-24T15:30Z",
            "--out",
            str(out),
        ],
    )
    assert res.exit_code == 2 and "model: 'icon' (expected one of gfs, gefs, ecmwf)" in res.output
