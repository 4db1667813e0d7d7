"""``dropsim tune`` against the derived defaults on cells of the guidance-defaults matrix.

Each cell is :mod:`guidance_defaults`'s scenario (released at the kinematic estimate's
centre, the own drop's dispersions and sensors). ``dropsim tune`` searches the four pattern
values with a reduced budget (``--trials`` x ``--drops``) and checks the best against the
derived defaults on ``--fresh-drops`` paired drops of a fresh root seed; this prints each
cell's fresh-seed line (docs/validation/guidance-defaults.md).

Run:  python benchmarks/tune_cells.py --out /tmp/tune_cells
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import guidance_defaults as matrix

CELLS = (
    ("toglia2010_paraglider", 1500.0, "veering", 0.5),
    ("madeup_12kg", 700.0, "ramp", 0.9),
    ("slegers2011_2.3kg", 3000.0, "veering", 1.2),
    ("slegers2011_2.99kg", 300.0, "ramp", 0.5),
)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="folder of the searches")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--drops", type=int, default=50)
    parser.add_argument("--fresh-drops", type=int, default=500)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    dropsim = str(Path(sys.executable).with_name("dropsim"))
    for vehicle, h_m, profile, ratio in CELLS:
        name = f"{vehicle}_{h_m:g}_{profile}_{ratio:g}"
        with tempfile.TemporaryDirectory() as tmp:
            matrix.cell_scenario(Path(tmp), vehicle, h_m, profile, ratio)
            scenario = args.out / f"{name}.yaml"
            scenario.write_text((Path(tmp) / "cell.yaml").read_text())
        t0 = time.perf_counter()
        res = subprocess.run(
            [dropsim, "tune", str(scenario), "--trials", str(args.trials), "--drops",
             str(args.drops), "--fresh-drops", str(args.fresh_drops), "--jobs", str(args.jobs),
             "--out", str(args.out / name), "--resume"],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
        print(f"== {name} (exit {res.returncode}, {time.perf_counter() - t0:.0f} s wall)")
        print(res.stdout.strip())
        if res.returncode:
            print(res.stderr.strip())
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
