"""What taking a forecast's profile at the site, rather than where the drop flies, moves.

dropsim takes the gridded forecast's profile in ONE column, at the site (the target, the
NED origin), and flies every drop through that column's winds (the truth wind is a function
of altitude only). A real wind varies along the ~3 km between the release and the target;
this measures what that costs on a synthetic GRIB2 forecast (written here with ecCodes)
whose wind speed grows by 1 m/s per 10 km towards the east (1e-4 1/s) over the
``own_drop_1500m`` sounding (250-290 deg, 3-9 m/s, 420 m ground). Its release is 3 km away
on bearing 275 deg, so the column there blows 0.3 m/s slower; the track's own winds lie
between the two columns.

The same campaign (same seeds, every dispersion of ``own_drop_1500m.yaml``) is flown from
the column at the site, at the middle of the track (1.5 km) and at the release; the
differences of the mean point of impact and of the CEP bound what an along-track profile
could change.

Run:  python benchmarks/weather_track.py            (3 x 200 drops, about 2 minutes)
      python benchmarks/weather_track.py --drops 50
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from weather_files import RUN, write_grib2  # noqa: E402

import dropsim  # noqa: E402
from dropsim.io.weather import GriddedRequest, read_gridded_profile, sounding_csv_text  # noqa: E402

SITE_LAT, SITE_LON, GROUND_M = 47.0, 8.0, 420.0
#: Horizontal gradient of the wind speed [1/s]: 1 m/s per 10 km, towards the east.
GRADIENT_PER_S = 1.0e-4
M_PER_DEG_LAT = 111_132.0
M_PER_DEG_LON = 111_320.0 * math.cos(math.radians(SITE_LAT))
#: The own drop's sounding: altitude above the ground [m], speed [m/s], from [deg] (its
#: lowest row 10 m below the ground, so that the column reaches the ground).
SOUNDING = (
    (-10, 3.0, 250),
    (300, 4.5, 260),
    (600, 6.0, 270),
    (900, 7.0, 275),
    (1200, 8.0, 285),
    (1500, 9.0, 290),
    (2000, 9.0, 290),
)
LEVELS_HPA = (975, 950, 925, 900, 875, 850, 825)  # one per sounding row, heights from gh


def field(name: str, lat: np.ndarray, lon: np.ndarray, level: float, step: float, m: int):
    k = LEVELS_HPA.index(int(level))
    agl, speed, from_deg = SOUNDING[k]
    east_m = (lon - SITE_LON) * M_PER_DEG_LON
    s = speed + GRADIENT_PER_S * east_m + 0.0 * lat
    d = math.radians(from_deg)
    if name == "u":
        return -s * math.sin(d)
    if name == "v":
        return -s * math.cos(d)
    return GROUND_M + agl + 0.0 * lat  # gh [gpm]: the geometric altitude 0.1 m higher at 2 km


def column(grib: Path, north_m: float, east_m: float, out: Path) -> Path:
    lat = SITE_LAT + north_m / M_PER_DEG_LAT
    lon = SITE_LON + east_m / M_PER_DEG_LON
    profile = read_gridded_profile(grib, GriddedRequest(lat, lon, RUN))
    out.write_text(sounding_csv_text(profile))
    return out


def scenario_text(csv: Path) -> str:
    text = (ROOT / "scenarios" / "own_drop_1500m.yaml").read_text()
    head, rest = text.split("\nwind:\n", 1)
    tail = rest[rest.index("\ndispersions:") :]
    return f"{head}\nwind: {{model: profile, file: {csv}}}\n{tail}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--drops", type=int, default=200)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        lats = tuple(47.1 - 0.02 * j for j in range(11))
        lons = tuple(7.9 + 0.02 * i for i in range(11))
        grib = write_grib2(
            t / "gradient.grib2",
            field,
            lats=lats,
            lons=lons,
            levels=LEVELS_HPA,
            names=("u", "v", "gh"),
        )
        bearing = math.radians(275.0)
        rows = []
        for label, r in (
            ("site (target)", 0.0),
            ("mid-track 1.5 km", 1500.0),
            ("release 3 km", 3000.0),
        ):
            csv = column(grib, r * math.cos(bearing), r * math.sin(bearing), t / f"c{int(r)}.csv")
            path = t / f"s{int(r)}.yaml"
            path.write_text(scenario_text(csv))
            nominal = dropsim.fly(path, nominal=True, record=False)
            summary = dropsim.run_campaign(path, t / f"out{int(r)}", n_drops=args.drops, jobs=1)
            st = summary.stats
            rows.append((label, nominal.miss_m, st.cep_m, st.mpi_x_m, st.mpi_y_m))
            s = np.loadtxt(csv, delimiter=",", comments="#", skiprows=3)[:, 1]
            print(
                f"{label:18s} column speed {s.min():.3f}-{s.max():.3f} m/s: nominal miss "
                f"{nominal.miss_m:.2f} m, CEP {st.cep_m:.2f} m "
                f"[{st.cep_ci_low_m:.2f}, {st.cep_ci_high_m:.2f}], MPI {st.mpi_x_m:+.2f} m down, "
                f"{st.mpi_y_m:+.2f} m cross ({summary.n_failed} failed of {summary.n_drops})"
            )
        base = rows[0]
        for label, miss, cep, x, y in rows[1:]:
            print(
                f"{label} vs site: CEP {cep - base[2]:+.2f} m, MPI moved "
                f"{math.hypot(x - base[3], y - base[4]):.2f} m, "
                f"nominal miss {miss - base[1]:+.2f} m"
            )


if __name__ == "__main__":
    main()
