"""The derived guidance values over a matrix of vehicles, release altitudes and winds.

Every cell is a scenario with no guidance values (all four derived,
:func:`dropsim.gnc.guidance.derived.derive_pattern`): one of five vehicles (the paper's
2.3 kg system, a 2.99 kg variant, ``vehicles/toglia2010_paraglider.yaml``,
``vehicles/heavy_cargo_1555kg.yaml``, ``vehicles/madeup_12kg.yaml``), released 300, 700, 1500
or 3000 m above the target, in a wind of W/Vh 0, 0.5, 0.9 or 1.2 at the release (W the speed
at the release, Vh the vehicle's trim airspeed) with one of two profiles:

* ``ramp``: from 270 deg at every altitude, the speed rising linearly from W/2 at the ground
  to W at the release;
* ``veering``: the speed rising from W/3 at the ground to W at the release, its direction
  veering from 250 deg at the ground to 290 deg at the release (sheared like
  ``scenarios/own_drop_1500m.yaml``).

The release is the kinematic estimate's centre
(:func:`dropsim.campaign.plan.kinematic_estimate`, guided): the point the mean wind below the
release carries a parafoil to the target from in the descent time ``h / Vv``, heading
downwind. Sensors are Table 1's with a 3 m GPS bias; the dispersions (for ``--drops``) are
``own_drop_1500m.yaml``'s (release 50 m / 50 m / 30 m, forecast speed scale 15 %, rotation
15 deg).

It writes one CSV row per cell (the nominal drop: its status, TIP and exit altitudes and miss;
with ``--drops N`` also the CEP of N drops, root seed 20261224) and prints the CPU time.

Run:  python benchmarks/guidance_defaults.py --out docs/validation/guidance_defaults_matrix.csv
      python benchmarks/guidance_defaults.py --drops 100 \
          --cells 'slegers2011_2.99kg/1500/veering/0.5' --out campaigns.csv
      python benchmarks/guidance_defaults.py --plot docs/validation/guidance_defaults_matrix.csv
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
VEHICLES = {
    "slegers2011_2.3kg": "slegers2011",
    "slegers2011_2.99kg": "{base: slegers2011, mass_kg: 2.99}",
    "toglia2010_paraglider": str(ROOT / "vehicles" / "toglia2010_paraglider.yaml"),
    "heavy_cargo_1555kg": str(ROOT / "vehicles" / "heavy_cargo_1555kg.yaml"),
    "madeup_12kg": str(ROOT / "vehicles" / "madeup_12kg.yaml"),
}
ALTITUDES_M = (300.0, 700.0, 1500.0, 3000.0)
RATIOS = (0.0, 0.5, 0.9, 1.2)
PROFILES = ("ramp", "veering")
ROOT_SEED = 20261224
COLUMNS = (
    "cell", "vehicle", "altitude_m", "profile", "ratio", "Vh_mps", "Vv_mps", "W_mps",
    "release_range_m", "turn_radius_m", "approach_time_s", "away_distance_m",
    "cycle_distance_m", "status", "em_exit_altitude_m", "tip_altitude_m", "miss_m",
    "drops", "cep_m", "p90_m", "landed", "cpu_s",
)  # fmt: skip


def _profile_rows(profile: str, w_mps: float, h_m: float) -> str:
    rows = []
    for f in (0.0, 0.25, 0.5, 0.75, 1.0):
        if profile == "ramp":
            speed, frm = w_mps * (0.5 + 0.5 * f), 270.0
        else:
            speed, frm = w_mps * (1.0 / 3.0 + 2.0 / 3.0 * f), 250.0 + 40.0 * f
        rows.append(f"    - {{altitude_m: {f * h_m:g}, speed_mps: {speed:.6g}, from_deg: {frm:g}}}")
    return "\n".join(rows)


def _scenario_text(vehicle: str, h_m: float, profile: str, w_mps: float, north: float,
                   east: float, heading_deg: float) -> str:  # fmt: skip
    return f"""schema_version: 1
name: matrix
parafoil: {vehicle}
target: {{north_m: 0.0, east_m: 0.0}}
release: {{north_m: {north:.3f}, east_m: {east:.3f}, altitude_m: {h_m:g}, heading_deg: {heading_deg:.3f}}}
sensors: {{preset: table1, gps_bias_m: 3.0}}
wind:
  model: profile
  table:
{_profile_rows(profile, w_mps, h_m)}
dispersions:
  release:
    north_offset_m: {{distribution: normal, mean: 0.0, std: 50.0}}
    east_offset_m: {{distribution: normal, mean: 0.0, std: 50.0}}
    altitude_offset_m: {{distribution: normal, mean: 0.0, std: 30.0}}
  forecast:
    speed_scale: {{distribution: normal, mean: 1.0, std: 0.15}}
    rotation_deg: {{distribution: normal, mean: 0.0, std: 15.0}}
campaign: {{drops: 100, seed: {ROOT_SEED}}}
simulation: {{max_time_s: 3000}}
"""  # noqa: E501


def cell_scenario(tmp: Path, vehicle: str, h_m: float, profile: str, ratio: float):  # type: ignore[no-untyped-def]
    """The cell's scenario, released at the kinematic estimate's centre."""
    from dropsim.campaign.plan import PlanSettings, kinematic_estimate
    from dropsim.io.scenario_reader import load_scenario
    from dropsim.truth.trim import trim

    spec = VEHICLES[vehicle]
    path = tmp / "cell.yaml"
    path.write_text(_scenario_text(spec, h_m, profile, 0.0, 0.0, 0.0, 90.0))
    vh = float(trim(load_scenario(path).nominal.parafoil).Vh_mps)
    w = ratio * vh
    path.write_text(_scenario_text(spec, h_m, profile, w, 0.0, 0.0, 90.0))
    est = kinematic_estimate(load_scenario(path), PlanSettings(), "guided")
    n, e = est.centre_north_m, est.centre_east_m
    heading = math.degrees(math.atan2(-e, -n)) % 360.0 if math.hypot(n, e) > 1.0 else 90.0
    path.write_text(_scenario_text(spec, h_m, profile, w, n, e, heading))
    return load_scenario(path), w, math.hypot(n, e)


def fly_cell(tmp: Path, vehicle: str, h_m: float, profile: str, ratio: float,
             drops: int) -> dict[str, object]:  # fmt: skip
    import numpy as np

    from dropsim.campaign.stats import cep, radius_quantile
    from dropsim.sim import simulate_drop

    t0 = time.process_time()
    sc, w, rng_m = cell_scenario(tmp, vehicle, h_m, profile, ratio)
    g = sc.nominal.guidance
    nominal = sc.nominal_drop(root_seed=ROOT_SEED)
    result = simulate_drop(nominal.config, nominal.rng)
    alt = {ev.name: ev.altitude_m for ev in result.events}
    row: dict[str, object] = {
        "cell": f"{vehicle}/{h_m:g}/{profile}/{ratio:g}",
        "vehicle": vehicle, "altitude_m": h_m, "profile": profile, "ratio": ratio,
        "Vh_mps": round(sc.trim_Vh_mps, 3), "Vv_mps": round(sc.trim_Vv_mps, 3),
        "W_mps": round(w, 3), "release_range_m": round(rng_m, 1),
        "turn_radius_m": round(g.turn_radius_m, 2), "approach_time_s": round(g.approach_time_s, 2),
        "away_distance_m": round(g.away_distance_m, 1),
        "cycle_distance_m": round(g.cycle_distance_m, 1), "status": result.status,
        "em_exit_altitude_m": round(alt["em_exit"], 1) if "em_exit" in alt else "",
        "tip_altitude_m": round(alt["tip"], 1) if "tip" in alt else "",
        "miss_m": round(result.miss_m, 2) if result.status == "landed" else "",
        "drops": 0, "cep_m": "", "p90_m": "", "landed": "",
    }  # fmt: skip
    if drops:
        miss = []
        for i in range(drops):
            d = sc.sample(ROOT_SEED, i)
            r = simulate_drop(d.config, d.rng)
            if r.status == "landed":
                miss.append(r.miss_m)
        radii = np.asarray(miss)
        row.update(drops=drops, landed=len(miss))
        if len(miss):
            row.update(cep_m=round(cep(radii), 2), p90_m=round(radius_quantile(radii, 0.9), 2))
    row["cpu_s"] = round(time.process_time() - t0, 1)
    return row


def plot(table: Path, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = list(csv.DictReader(table.open()))
    fig, axes = plt.subplots(2, 5, figsize=(16, 6.5), sharex=True, sharey=True)
    for j, vehicle in enumerate(VEHICLES):
        for i, profile in enumerate(PROFILES):
            ax = axes[i, j]
            for h, marker in zip(ALTITUDES_M, "os^D", strict=True):
                sel = [r for r in rows if r["vehicle"] == vehicle and r["profile"] == profile
                       and float(r["altitude_m"]) == h]  # fmt: skip
                x = [float(r["ratio"]) + 0.03 * (ALTITUDES_M.index(h) - 1.5) for r in sel]
                y = [float(r["miss_m"]) if r["miss_m"] else 999.0 for r in sel]
                ax.semilogy(x, y, marker, ms=5, label=f"{h:g} m", alpha=0.8)
            ax.axhline(30.0, color="k", lw=0.8, ls="--")
            ax.set_ylim(0.1, 2000.0)
            ax.set_title(f"{vehicle}\n{profile}", fontsize=9)
            ax.grid(True, which="major", alpha=0.3)
            if i == 1:
                ax.set_xlabel("W/Vh at the release")
            if j == 0:
                ax.set_ylabel("nominal miss [m]")
    axes[0, 0].legend(fontsize=8, title="release AGL", title_fontsize=8)
    fig.suptitle("Nominal drops with the derived guidance values (dashed: the 30 m bound)")
    fig.tight_layout()
    fig.savefig(png, dpi=100)


def summary(table: Path, column: str) -> str:
    """A markdown table of one column: a row per vehicle and altitude, a column per wind."""
    rows = list(csv.DictReader(table.open()))
    head = [f"{p} {r:g}" for p in PROFILES for r in RATIOS]
    lines = ["| vehicle | release [m] | " + " | ".join(head) + " |",
             "|---|---|" + "---|" * len(head)]  # fmt: skip
    for vehicle in VEHICLES:
        for h in ALTITUDES_M:
            cells = []
            for p in PROFILES:
                for ratio in RATIOS:
                    found = [r[column] for r in rows if r["vehicle"] == vehicle
                             and float(r["altitude_m"]) == h and r["profile"] == p
                             and float(r["ratio"]) == ratio]  # fmt: skip
                    cells.append(f"{float(found[0]):.0f}" if found and found[0] else "-")
            lines.append(f"| {vehicle} | {h:g} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="CSV to write (rows appended as cells end)")
    parser.add_argument("--drops", type=int, default=0, help="campaign drops a cell (0: nominal)")
    parser.add_argument("--cells", default="", help="comma-separated cell names (default: all)")
    parser.add_argument("--plot", type=Path, help="plot this CSV to the PNG beside it")
    parser.add_argument("--summary", type=Path, help="print this CSV's markdown tables")
    args = parser.parse_args(argv)
    if args.summary:
        for column in ("miss_m", "tip_altitude_m"):
            print(f"{column}:\n{summary(args.summary, column)}\n")
        return 0
    if args.plot:
        plot(args.plot, args.plot.with_suffix(".png"))
        return 0
    wanted = {c for c in args.cells.split(",") if c}
    done: set[str] = set()
    if args.out.exists():
        done = {r["cell"] for r in csv.DictReader(args.out.open())}
    else:
        args.out.write_text(",".join(COLUMNS) + "\n")
    t0 = time.process_time()
    with tempfile.TemporaryDirectory() as tmp:
        for vehicle in VEHICLES:
            for h in ALTITUDES_M:
                for profile in PROFILES:
                    for ratio in RATIOS:
                        name = f"{vehicle}/{h:g}/{profile}/{ratio:g}"
                        if (wanted and name not in wanted) or name in done:
                            continue
                        row = fly_cell(Path(tmp), vehicle, h, profile, ratio, args.drops)
                        with args.out.open("a", newline="") as fh:
                            csv.DictWriter(fh, COLUMNS).writerow(row)
                        print(
                            f"{name}: {row['status']} tip {row['tip_altitude_m']} miss "
                            f"{row['miss_m']} cep {row['cep_m']} ({row['cpu_s']} s)",
                            flush=True,
                        )
    print(f"CPU time {time.process_time() - t0:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
