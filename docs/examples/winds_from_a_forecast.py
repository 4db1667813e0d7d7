"""The walk-through of "Winds from a forecast": a small GRIB2 ensemble forecast written here
(synthetic: three members, two steps, a wind veering from 240 to 300 deg and growing with
height), its profile at a site with `dropsim weather show`, and a Wyoming sounding."""

import sys
import tempfile
from datetime import UTC, datetime
from pathlib import Path

import numpy as np
from _cli import dropsim

from dropsim.io.weather.synthetic import write_grib2

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
LEVELS_HPA = (1000, 950, 900, 850, 800, 750, 700)


def field(name, lat, lon, level, step, member):
    """A forecast run at 12 UTC: heights about the standard atmosphere's, the wind veering
    and growing with height, 0.2 m/s stronger per step hour and different per member."""
    height = 44_330.8 * (1.0 - (level / 1013.25) ** 0.190263) + 2.0 * (lat - 47.0)
    speed = 3.0 + 2.5 * height / 1000.0 + 0.2 * step + 0.7 * (member - 1) + 0.0 * lon
    from_rad = np.radians(240.0 + 20.0 * height / 1000.0 + 5.0 * (member - 1))
    return {
        "u": -speed * np.sin(from_rad),
        "v": -speed * np.cos(from_rad),
        "t": 283.0 - 0.0065 * height,
        "gh": height,
    }[name]


forecast = write_grib2(
    out / "forecast.grib2",
    field,
    lats=tuple(47.5 - 0.25 * j for j in range(5)),
    lons=tuple(7.5 + 0.25 * i for i in range(5)),
    levels=LEVELS_HPA,
    steps_h=(0, 3),
    members=(0, 1, 2),
    names=("u", "v", "t", "gh"),
    run=datetime(2026, 12, 24, 12, tzinfo=UTC),
)
shown = dropsim(
    "weather",
    "show",
    str(forecast),
    "--site",
    "47.0,8.0",
    "--time",
    "2026-12-24T13:30Z",
    "--member",
    "1",
    "--out",
    str(out / "forecast_member1.csv"),
    "--plot",
    str(out / "forecast_profile.png"),
)
dropsim(
    "weather",
    "show",
    str(forecast),
    "--site",
    "47.0,8.0",
    "--time",
    "2026-12-24T13:30Z",
    "--out",
    str(out / "forecast_members"),
    "--plot",
    str(out / "forecast_members.png"),
)
shown_text = (
    "$ dropsim weather show forecast.grib2 --site 47.0,8.0 --time 2026-12-24T13:30Z "
    "--member 1 --out forecast_member1.csv --plot forecast_profile.png\n"
    + shown
    + "\n$ head -5 forecast_member1.csv\n"
    + "".join((out / "forecast_member1.csv").read_text().splitlines(keepends=True)[:5])
)
(out / "weather_show.txt").write_text(shown_text.replace(str(out) + "/", ""))
wyoming = dropsim("weather", "show", "docs/examples/weather/wyoming_example.txt")
(out / "weather_wyoming.txt").write_text(
    "$ dropsim weather show docs/examples/weather/wyoming_example.txt\n" + wyoming
)

# A scenario flown from the forecast: the own drop's scenario with the forecast's wind (an
# ensemble of its three members) and its temperature and pressure as the atmosphere.
text = Path("scenarios/own_drop_1500m.yaml").read_text()
head, rest = text.split("\nwind:\n", 1)
head = head.replace(
    "atmosphere: {model: isa, temperature_offset_K: 0.0}",
    'atmosphere: {model: profile, file: forecast.grib2, time_utc: "2026-12-24T13:30Z"}',
)
scenario = out / "forecast_drop.yaml"
scenario.write_text(
    head
    + '\nwind: {model: gridded, file: forecast.grib2, time_utc: "2026-12-24T13:30Z"}\n'
    + rest[rest.index("\ndispersions:") :]
)
with tempfile.TemporaryDirectory() as tmp:
    flown = dropsim("run", str(scenario), "--drops", "10", "--jobs", "1", "--out", tmp)
    flown = flown.replace(tmp, "results/forecast_drop")
(out / "weather_run.txt").write_text(
    "$ dropsim run forecast_drop.yaml --drops 10\n" + flown.replace(str(out) + "/", "")
)
