"""``dropsim weather fetch``: the smallest useful forecast for a drop, downloaded through a
well-kept client and cut to a box around the site.

What it asks for: u, v, temperature and geopotential height on the pressure levels from
1000 to 500 hPa (the ground to about 5.5 km: above any parafoil release), at the two steps
of the latest run that bracket the drop's time (one when the time falls on a step), for
every member of an ensemble. GFS and GEFS come through Herbie (NOAA's files, only the GRIB
messages its index names, fetched by byte range), ECMWF's open data through
ecmwf-opendata. The global fields are then cut to ``box_deg`` around the site and written
as one CF netCDF file (the two wind components, ``t`` and ``gh``, a ``number`` axis for the
members), which :func:`dropsim.io.weather.read_gridded_profile` reads.

This is the only module of dropsim that uses the network. It has been tested against
mocked clients only (no network where it was written).
"""

from __future__ import annotations

import dataclasses
import math
import tempfile
from collections.abc import Sequence
from datetime import UTC, datetime, timedelta
from pathlib import Path
from typing import Any

import numpy as np

from dropsim.io.weather.gridded import _GribFile, _xarray
from dropsim.io.weather.profile import WeatherFileError

#: The pressure levels fetched [hPa] for each model (those its files have up to 500 hPa).
LEVELS_HPA: dict[str, tuple[int, ...]] = {
    "gfs": (1000, 975, 950, 925, 900, 850, 800, 750, 700, 650, 600, 550, 500),
    "gefs": (1000, 925, 850, 700, 500),
    "ecmwf": (1000, 925, 850, 700, 600, 500),
}
#: Hours between steps, longest lead [h] and the delay before a run is online [h].
_STEPS: dict[str, tuple[int, int, int]] = {
    "gfs": (1, 120, 5),
    "gefs": (3, 240, 6),
    "ecmwf": (3, 144, 8),
}
#: GEFS members: the control (0) and 30 perturbed.
GEFS_MEMBERS = tuple(range(31))
MODELS = tuple(LEVELS_HPA)


@dataclasses.dataclass(frozen=True)
class FetchRequest:
    """What to fetch: ``model`` (``gfs``, ``gefs`` or ``ecmwf``), the site [deg], the drop's
    time (timezone-aware UTC) and the half-width of the box around the site [deg]."""

    model: str
    latitude_deg: float
    longitude_deg: float
    time_utc: datetime
    box_deg: float = 1.0

    def __post_init__(self) -> None:
        if self.model not in MODELS:
            raise ValueError(f"model: {self.model!r} (expected one of {', '.join(MODELS)})")
        if not 0.25 <= self.box_deg <= 10.0:
            raise ValueError(f"--box-deg: {self.box_deg:g} (expected 0.25 to 10 deg)")


def run_and_steps(
    model: str, time_utc: datetime, now_utc: datetime
) -> tuple[datetime, tuple[int, ...]]:
    """The latest run online at ``now_utc`` (00, 06, 12, 18 UTC) and the steps [h] that
    bracket ``time_utc`` in it (a time before that run takes the run of its own day)."""
    every, longest, delay = _STEPS[model]
    ready = min(time_utc, now_utc - timedelta(hours=delay))
    run = ready.replace(minute=0, second=0, microsecond=0, hour=ready.hour - ready.hour % 6)
    lead_h = (time_utc - run).total_seconds() / 3600.0
    if lead_h > longest:
        raise ValueError(
            f"--time: {lead_h:.0f} h after the latest {model} run ({run:%Y-%m-%d %H}Z), beyond "
            f"its {longest} h (expected a time within {longest} h)"
        )
    low = int(math.floor(lead_h / every) * every)
    steps = (low,) if low == lead_h else (low, low + every)
    return run, steps


def _herbie(req: FetchRequest, run: datetime, steps: Sequence[int], folder: Path) -> list[Path]:
    import importlib

    herbie: Any = importlib.import_module("herbie")

    levels = "|".join(str(x) for x in LEVELS_HPA[req.model])
    search = f":(UGRD|VGRD|TMP|HGT):({levels}) mb:"
    product = "pgrb2.0p25" if req.model == "gfs" else "atmos.5"
    members: Sequence[int | None] = GEFS_MEMBERS if req.model == "gefs" else (None,)
    files = []
    for member in members:
        for step in steps:
            extra = {} if member is None else {"member": member}
            h = herbie.Herbie(
                run.replace(tzinfo=None),
                model=req.model,
                product=product,
                fxx=step,
                save_dir=folder,
                verbose=False,
                **extra,
            )
            files.append(Path(h.download(search, save_dir=folder, verbose=False, errors="raise")))
    return files


def _ecmwf(req: FetchRequest, run: datetime, steps: Sequence[int], folder: Path) -> list[Path]:
    from ecmwf.opendata import Client

    target = folder / "ecmwf.grib2"
    Client(source="ecmwf").retrieve(
        date=run.strftime("%Y%m%d"),
        time=run.hour,
        step=list(steps),
        type="fc",
        levtype="pl",
        levelist=list(LEVELS_HPA["ecmwf"]),
        param=["u", "v", "t", "gh"],
        target=str(target),
    )
    return [target]


def _cut(path: Path, files: Sequence[Path], req: FetchRequest, index_dir: str) -> Any:
    """The fetched fields in the box, one dataset (valid_time, number, levels, lat, lon)."""
    xr = _xarray()
    b = req.box_deg
    parts = []
    for f in files:
        grib = _GribFile(f, index_dir)
        try:
            arrays = [grib.quantity("isobaricInhPa", q) for q in ("u", "v", "t", "gh")]
            ds = xr.merge([a for a in arrays if a is not None], compat="override")
            lon = ds["longitude"]
            site_lon = req.longitude_deg % 360.0 if float(lon.min()) >= 0.0 else req.longitude_deg
            lat_ok = np.abs(ds["latitude"].values - req.latitude_deg) <= b
            lon_ok = np.abs((lon.values - site_lon + 180.0) % 360.0 - 180.0) <= b
            ds = ds.isel(latitude=np.flatnonzero(lat_ok), longitude=np.flatnonzero(lon_ok)).load()
        finally:
            grib.close()
        if "step" in ds.dims:  # several steps in one file: index them by their valid time
            ds = ds.swap_dims({"step": "valid_time"})
        for dim in ("valid_time", "number"):
            if dim in ds.coords and dim not in ds.dims:
                ds = ds.expand_dims(dim)
        parts.append(ds.drop_vars([c for c in ("time", "step") if c in ds.coords]))
    if not parts or any(p.sizes.get("latitude", 0) < 2 for p in parts):
        raise WeatherFileError(path, "the download holds no grid around the site")
    return xr.combine_by_coords(parts, combine_attrs="drop_conflicts")


def fetch_forecast(req: FetchRequest, out: str | Path, *, now_utc: datetime | None = None) -> Path:
    """Download the forecast of ``req`` and write it to ``out`` (netCDF, atomically).

    Raises
    ------
    WeatherFileError, ValueError
        One line: the client missing or failing, a time beyond the run's last step.
    """
    from dropsim.io.atomic import atomic_write

    target = Path(out)
    now = datetime.now(UTC) if now_utc is None else now_utc
    run, steps = run_and_steps(req.model, req.time_utc, now)
    fetch = _ecmwf if req.model == "ecmwf" else _herbie
    with tempfile.TemporaryDirectory(prefix="dropsim-fetch-") as tmp:
        try:
            files = fetch(req, run, steps, Path(tmp))
        except ImportError:
            raise WeatherFileError(
                target, "fetching needs the weather extra: pip install 'dropsim[weather]'"
            ) from None
        except Exception as exc:  # the clients raise their own kinds (HTTP, missing files)
            raise WeatherFileError(
                target, f"{req.model} {run:%Y-%m-%d %H}Z steps {list(steps)}: {exc}"
            ) from None
        ds = _cut(target, files, req, tmp)
        data = bytes(ds.to_netcdf())
    atomic_write(target, lambda f: f.write(data))
    return target
