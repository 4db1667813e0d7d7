"""Read a campaign's impacts table and plot the miss against the wind-to-airspeed ratio."""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
df = pd.read_parquet("results/slegers2011_montecarlo/impacts.parquet")
landed = df[df["status"] == "landed"]
ratio = landed["wind_to_airspeed_ratio"]
print(f"{len(landed)} of {len(df)} drops landed; median miss {landed['miss_m'].median():.1f} m")

fig, ax = plt.subplots(figsize=(7, 3.5))
ax.scatter(ratio, landed["miss_downwind_m"], s=12, label="along the wind")
ax.scatter(ratio, landed["miss_crosswind_m"], s=12, label="across the wind")
ax.axhline(0.0, color="0.5", lw=0.8)
ax.set_xlabel("wind-to-airspeed ratio [-]")
ax.set_ylabel("miss [m]")
ax.legend()
fig.tight_layout()
fig.savefig(out / "read_impacts.png", dpi=110)
