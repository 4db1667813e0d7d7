"""``dropsim weather``: look at a forecast or a sounding as dropsim will fly it
(``show``), and download a small forecast for a site (``fetch``, the one command that uses
the network)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer

from dropsim.cli._common import fail, warn

if TYPE_CHECKING:
    from dropsim.io.weather import GriddedRequest, WeatherProfile

app = typer.Typer(
    name="weather",
    help="Forecasts and soundings: show a profile at a site, fetch a forecast.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

SiteOption = Annotated[
    str | None,
    typer.Option(
        "--site", help="Site latitude,longitude [deg], e.g. 47.0,8.0.", show_default=False
    ),
]
TimeOption = Annotated[
    str | None,
    typer.Option("--time", help="Drop time, ISO 8601 UTC (2026-12-24T15:00Z).", show_default=False),
]


def _site(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        lat, lon = (float(x) for x in parts)
    except ValueError:
        fail(f"--site: expected LAT,LON in degrees (e.g. 47.0,8.0), got {text!r}")
    if not (math.isfinite(lat) and math.isfinite(lon) and abs(lat) <= 90.0 and abs(lon) <= 360.0):
        fail(f"--site: expected latitude -90 to 90 and longitude -180 to 360 deg, got {text!r}")
    return lat, lon


def _member(text: str) -> int | None:
    if text == "all":
        return None
    try:
        n = int(text)
    except ValueError:
        fail(f"--member: expected a member number or 'all', got {text!r}")
    return n


def _request(
    site: str | None, scenario: Path | None, time: str | None, member: str
) -> GriddedRequest:
    from dropsim.io.weather import GriddedRequest, utc_time

    if (site is None) == (scenario is None):
        fail("expected exactly one of --site LAT,LON or --scenario FILE")
    elevation = None
    if scenario is not None:
        from dropsim.io.fields import ScenarioError
        from dropsim.io.scenario_reader import load_scenario

        try:
            s = load_scenario(scenario)
        except ScenarioError as exc:
            fail(str(exc))
        if s.site is None:
            fail(f"{scenario}: the scenario has no site (expected site: {{latitude_deg, ...}})")
        lat, lon = math.degrees(s.site.latitude_rad), math.degrees(s.site.longitude_rad)
        elevation = s.site.height_m
        # without --time, the scenario's own (wind: {model: gridded, time_utc: ...})
        named = [f.keys for f in s.from_files if f.section == "wind" and "time_utc" in f.keys]
        if time is None and named:
            time = str(named[0]["time_utc"])
    else:
        lat, lon = _site(str(site))
    try:
        when = None if time is None else utc_time(time, "--time")
    except ValueError as exc:
        fail(str(exc))
    return GriddedRequest(lat, lon, when, _member(member), elevation)


def profile_table_text(profile: WeatherProfile) -> str:
    """The profile as printed: one block per member, altitude up."""
    from dropsim.io.weather.profile import members_label

    when = "time unknown" if profile.time_utc is None else profile.time_utc.isoformat()
    lines = [
        f"{profile.source}: {members_label(profile.members)}, {when}, "
        f"heights from {profile.heights_from}"
    ]
    speed, direction = profile.speed_mps, profile.from_deg
    for i, number in enumerate(profile.members):
        lines.append(f"member {number}")
        lines.append("  altitude_msl_m  speed_mps  from_deg  temperature_K  pressure_hPa")
        for k in range(profile.altitude_msl_m.shape[1]):
            t = "" if profile.temperature_K is None else f"{profile.temperature_K[i, k]:.2f}"
            p = "" if profile.pressure_Pa is None else f"{profile.pressure_Pa[i, k] / 100:.2f}"
            lines.append(
                f"  {profile.altitude_msl_m[i, k]:14.1f} {speed[i, k]:10.2f} "
                f"{direction[i, k]:9.1f} {t:>14} {p:>13}"
            )
    return "\n".join(lines)


def plot_profile(profile: WeatherProfile, ax: Any = None) -> Any:
    """Speed and direction (from) against altitude above sea level, every member thin, the
    members' spread (min to max speed) shaded and their component mean bold. Returns the
    figure. ``ax``: two matplotlib axes, or ``None`` for a new figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from dropsim.io.weather.profile import from_direction_deg, members_label

    if ax is None:
        fig, ax = plt.subplots(1, 2, figsize=(8.0, 5.0), sharey=True, layout="constrained")
    else:
        fig = ax[0].figure
    z, speed, direction = profile.altitude_msl_m, profile.speed_mps, profile.from_deg
    for i in range(z.shape[0]):
        ax[0].plot(speed[i], z[i], color="0.6", lw=0.8)
        ax[1].plot(direction[i], z[i], ".", color="0.6", ms=3)
    zm = z.mean(axis=0)
    if z.shape[0] > 1:
        ax[0].fill_betweenx(
            zm, speed.min(axis=0), speed.max(axis=0), color="C0", alpha=0.2, label="members' spread"
        )
    um, vm = profile.u_mps.mean(axis=0), profile.v_mps.mean(axis=0)
    ax[0].plot(np.hypot(um, vm), zm, color="C0", lw=2, label="mean of the components")
    ax[1].plot(from_direction_deg(um, vm), zm, color="C0", lw=2)
    ax[0].set(xlabel="speed [m/s]", ylabel="altitude above sea level [m]")
    ax[1].set(xlabel="direction the wind blows from [deg]", xlim=(0, 360), xticks=range(0, 361, 90))
    ax[0].legend(loc="best", fontsize="small")
    fig.suptitle(f"{Path(profile.source).name}: {members_label(profile.members)}")
    return fig


def _write_outputs(profile: WeatherProfile, out: Path | None, plot: Path | None) -> None:
    from dropsim.io.atomic import atomic_write
    from dropsim.io.weather import sounding_csv_text

    if out is not None:
        if len(profile.members) == 1:
            targets = [(out, 0)]
        else:  # a folder of members, as wind: {model: ensemble, members: FOLDER} reads it
            out.mkdir(parents=True, exist_ok=True)
            targets = [(out / f"member_{n:03d}.csv", i) for i, n in enumerate(profile.members)]
        for path, i in targets:
            data = sounding_csv_text(profile, i).encode("utf-8")
            atomic_write(path, lambda f, data=data: f.write(data))  # type: ignore[misc]
        print(f"wrote {out}" + ("" if len(targets) == 1 else f" ({len(targets)} members)"))
    if plot is not None:
        fig = plot_profile(profile)
        atomic_write(plot, lambda f: fig.savefig(f, format="png", dpi=110))
        print(f"wrote {plot}")


@app.command()
def show(
    file: Annotated[Path, typer.Argument(help="GRIB, netCDF, Wyoming or EOL cls file.")],
    site: SiteOption = None,
    scenario: Annotated[
        Path | None, typer.Option("--scenario", help="Take the site from this scenario.")
    ] = None,
    time: TimeOption = None,
    member: Annotated[str, typer.Option("--member", help="Member number or 'all'.")] = "all",
    fmt: Annotated[
        str | None,
        typer.Option("--format", help="Sounding format: wyoming or eol-cls (default: detected)."),
    ] = None,
    out: Annotated[
        Path | None,
        typer.Option("--out", help="Write dropsim's sounding CSV (a folder for several members)."),
    ] = None,
    plot: Annotated[Path | None, typer.Option("--plot", help="Write a PNG plot.")] = None,
) -> None:
    """Print the profile at the site (altitude above sea level, speed, direction from,
    temperature and pressure where present); write it as dropsim's sounding CSV and plot it.

    A forecast needs --site or --scenario, and --time when it has several valid times; a
    sounding is read as it is.
    """
    from dropsim.io.weather import WeatherFileError, is_gridded_file, read_weather_profile

    request = None
    if fmt is None and is_gridded_file(file):
        request = _request(site, scenario, time, member)
    try:
        profile = read_weather_profile(file, request, fmt)
    except WeatherFileError as exc:
        fail(str(exc))
    for note in profile.notes:
        warn(note)
    print(profile_table_text(profile))
    _write_outputs(profile, out, plot)


@app.command()
def fetch(
    model: Annotated[str, typer.Argument(help="gfs, gefs or ecmwf.")],
    site: SiteOption = None,
    time: TimeOption = None,
    out: Annotated[Path | None, typer.Option("--out", help="netCDF file to write.")] = None,
    box: Annotated[float, typer.Option("--box-deg", help="Half-width of the box [deg].")] = 1.0,
) -> None:
    """Download the smallest useful forecast for a site: the wind, temperature and heights on
    the pressure levels up to 500 hPa, the two steps around --time, a box around the site,
    written as netCDF that ``weather show`` and ``wind: {model: gridded}`` read.

    The only command that uses the network (Herbie for GFS and GEFS, ecmwf-opendata for
    ECMWF's open data).
    """
    from dropsim.io.weather import WeatherFileError, utc_time
    from dropsim.io.weather.fetch import FetchRequest, fetch_forecast

    if site is None or time is None or out is None:
        fail("expected --site LAT,LON, --time T and --out FILE")
    lat, lon = _site(site)
    try:
        request = FetchRequest(model, lat, lon, utc_time(time, "--time"), box)
        written = fetch_forecast(request, out)
    except (WeatherFileError, ValueError) as exc:
        fail(str(exc))
    print(f"wrote {written}")
