"""The paper's Fig. 8 terminal run (W = -7.7 m/s, it lands backwards) with `dropsim fly`."""

import shutil
import sys
import tempfile
from pathlib import Path

from _cli import dropsim

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
with tempfile.TemporaryDirectory() as tmp:
    text = dropsim("fly", "scenarios/slegers2011_fig8.yaml", "--nominal", "--out", tmp)
    shutil.copy(Path(tmp) / "trajectory.png", out / "fig8.png")
(out / "fig8.txt").write_text(text.replace(tmp, "results/slegers2011_fig8/fly_nominal"))
