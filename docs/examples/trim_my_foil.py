"""`dropsim trim` on the example vehicle file of "Your own vehicle"."""

import sys
from pathlib import Path

from _cli import dropsim

out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(".")
(out / "trim_my_foil.txt").write_text(dropsim("trim", "--parafoil", "docs/examples/my_foil.yaml"))
