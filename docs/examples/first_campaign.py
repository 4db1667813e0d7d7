"""The commands of "Your first campaign", run as written (with 30 drops instead of 100)."""

import shutil
import sys
import tempfile
from pathlib import Path

from _cli import dropsim

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
with tempfile.TemporaryDirectory() as tmp:
    campaign = Path(tmp) / "quickstart"
    run = dropsim(
        "run",
        "scenarios/slegers2011_montecarlo.yaml",
        "--drops",
        "30",
        "--jobs",
        "1",
        "--out",
        str(campaign),
    )
    cep = dropsim("cep", str(campaign / "impacts.parquet"), "--plot", str(campaign / "cep.png"))
    shutil.copy(campaign / "cep.png", out / "first_campaign.png")
# Show the paths as the guide's commands name them, not this temporary directory.
text = (run + cep).replace(str(campaign), "results/quickstart")
(out / "first_campaign.txt").write_text(text)
