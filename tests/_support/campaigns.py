"""The small campaign of the campaign tests and what they compare its tables and processes with.

:data:`SMALL_YAML` is the short dispersed campaign from the turn initiation point of Fig. 7
(Slegers & Yakimenko 2011, section 6) in gusts, about 30 ms of simulation a drop, that
tests/integration/test_campaign.py, test_campaign_hardening.py and test_input_files.py fly
(the fixtures ``scenario_path``, ``scenario`` and ``campaign_process`` of tests/conftest.py).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd
import pytest

from dropsim.campaign.runner import CampaignInterrupted, run_campaign
from dropsim.io.impacts_table import read_impacts
from dropsim.scenario import Scenario

SMALL_YAML = """\
# A short dispersed campaign from the turn initiation point of Fig. 7 (test fixture), in
# gusts, so that every determinism test below also covers the gust stream.
schema_version: 1
name: small_test
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -33.0, east_m: 75.0, altitude_m: 93.0, heading_deg: 0.0}
start: tip
sensors: table1
wind:
  {model: ramp, speed_mps: 3.7, towards_deg: 0.0, ground_increment_mps: 0.0,
   gusts: {model: dryden, intensity: surface_wind}}
prior: {wind: true_wind}
dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
    east_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
  wind:
    speed_mps: {distribution: normal, mean: 3.7, std: 1.0}
    towards_deg: {distribution: normal, mean: 0.0, std: 10.0}
campaign: {drops: 12, seed: 11}
simulation: {max_time_s: 300.0}
"""


N_DROPS = 12
SEED = 11


#: Drops of the campaigns killed from outside (eight parts at two workers).
KILL_DROPS = 40


def same_table(path: Path, reference: Path) -> None:
    """Equal content (NaN == NaN, exact floats) and the very same bytes on disk."""
    a, meta_a = read_impacts(path)
    b, meta_b = read_impacts(reference)
    pd.testing.assert_frame_equal(a, b, check_exact=True)
    assert meta_a == meta_b
    assert path.read_bytes() == reference.read_bytes()


def rows_equal(a: dict[str, Any], b: dict[str, Any]) -> bool:
    def eq(x: Any, y: Any) -> bool:
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            return True
        return bool(x == y)

    return a.keys() == b.keys() and all(eq(a[k], b[k]) for k in a)


def table_row(path: Path, drop_id: int) -> dict[str, Any]:
    df, _ = read_impacts(path)
    rec = df[df["drop_id"] == drop_id].to_dict("records")
    assert len(rec) == 1
    return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in rec[0].items()}


def one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1, text
    assert "Traceback" not in text
    return lines[0]


def listed_drops(out: Path) -> int:
    doc = json.loads((out / "parts" / "manifest.json").read_text())
    return sum(p["n_rows"] for p in doc["parts"])


def children(pid: int) -> set[int]:
    """Live (non-zombie) processes whose parent is ``pid`` (Linux /proc)."""
    out = set()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        state, ppid = stat.rsplit(")", 1)[1].split()[:2]
        if int(ppid) == pid and state != "Z":
            out.add(int(entry.name))
    return out


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def poll(condition: Callable[[], bool], timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        assert time.monotonic() < deadline, f"timed out after {timeout_s:g} s waiting for {what}"
        time.sleep(0.02)


#: `dropsim` in a child process that holds still at a point where a test stops it: after the
#: first saved part of a campaign (``part``: the progress callback that follows the write) or
#: after the first finished campaign of a plan or sweep (``campaign``: in the main thread,
#: before the next campaign starts). It touches the file ``argv[1]`` there and waits, so that
#: a signal sent once the file exists lands at that point whatever the machine's load.
GATED_DROPSIM = """
import sys, time
from pathlib import Path

ready, gate, args = Path(sys.argv[1]), sys.argv[2], sys.argv[3:]

def hold():
    ready.touch()
    while True:
        time.sleep(0.05)

if gate == "part":
    import dropsim.cli._options as command
    shown = command.ProgressBar.__call__
    def gated(self, p):
        shown(self, p)
        if p.n_run > 0:
            hold()
    command.ProgressBar.__call__ = gated
else:
    import dropsim.campaign.plan.fly as plan, dropsim.campaign.sweep as sweep
    for module in (plan, sweep):
        def gated(*a, _real=module.run_campaign, **k):
            _real(*a, **k)
            hold()
        module.run_campaign = gated
from dropsim.cli import main
sys.argv = ["dropsim", *args]
main()
"""


def gated_dropsim(
    gate: str, args: Sequence[str], tmp_path: Path
) -> tuple[subprocess.Popen[str], IO[str], Path]:
    """Start :data:`GATED_DROPSIM` in its own session, stderr to a file (an orphaned worker
    would hold a pipe open); returns the process, its stderr file and the ready file."""
    err = open(tmp_path / "stderr.txt", "w+")  # closed by the test
    ready = tmp_path / "ready"
    proc = subprocess.Popen(
        [sys.executable, "-c", GATED_DROPSIM, str(ready), gate, *args],
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=err,
        text=True,
    )
    return proc, err, ready


def interrupted_with_parts(scenario: Scenario, out: Path) -> None:
    """A campaign stopped by Ctrl-C after three 3-drop parts (9 of 12 drops on disk)."""
    calls = 0

    def stop(_: Any) -> None:
        nonlocal calls
        calls += 1
        if calls == 4:
            raise KeyboardInterrupt

    with pytest.raises(CampaignInterrupted):
        run_campaign(
            scenario,
            n_drops=N_DROPS,
            root_seed=SEED,
            jobs=1,
            out_dir=out,
            chunk_size=3,
            progress=stop,
        )
    assert listed_drops(out) == 9
