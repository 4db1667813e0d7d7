"""``dropsim brief``: the briefing card of a plan with a run-in (issue 27, item 3).

One small plan is flown for the module (the run-in example at 250 m above the ground on a
200 m grid, 3 drops a point, about 60 drops): the card's positions are checked against the
plan's own table through the ``mgrs`` library, its window against the library function, and
the page in headless Chromium (decoded map, no request leaves the page) where a browser is
installed (``.ci/run`` installs Debian's).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import mgrs
import numpy as np
import pyarrow.parquet as pq
import pytest
from _support import ROOT
from matplotlib.lines import Line2D
from typer.testing import CliRunner

from dropsim.brief import card_map
from dropsim.campaign.plan import read_plan_of
from dropsim.campaign.release_window import WindowError, plan_window, scenario_run_in
from dropsim.cli import app
from dropsim.io.scenario_reader import load_scenario

EXAMPLE = ROOT / "scenarios" / "run_in_example.yaml"
runner = CliRunner()
pytestmark = pytest.mark.slow


def _scenario_text(deployment: bool = True) -> str:
    text = EXAMPLE.read_text()
    text = text.replace("altitude_msl_m: 1220.0", "altitude_msl_m: 670.0")
    text = text.replace("range_m: 1500.0", "range_m: 500.0")
    text = text.replace(
        "soundings/example_site.csv", str(EXAMPLE.parent / "soundings/example_site.csv")
    )
    if not deployment:
        text = re.sub(r"^deployment:.*$", "", text, flags=re.M)
    return text


def _without_bundles(text: str) -> str:
    return re.sub(r"^bundles:.*$", "", text, flags=re.M)


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    folder = tmp_path_factory.mktemp("brief")
    scenario = folder / "run_in_small.yaml"
    scenario.write_text(_scenario_text())
    plan_dir = folder / "plan"
    res = runner.invoke(
        app,
        ["plan", str(scenario), "--heading", "scenario", "--grid", "200", "--drops-per-point",
         "3", "--no-unguided", "--jobs", "1", "--out", str(plan_dir), "--quiet"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    return scenario, plan_dir


def test_card_positions_are_the_plans_through_the_mgrs_library(
    planned: tuple[Path, Path], tmp_path: Path
) -> None:
    scenario, plan_dir = planned
    out = tmp_path / "card.html"
    res = runner.invoke(
        app, ["brief", str(plan_dir), "--scenario", str(scenario), "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    page = out.read_text()
    table = pq.read_table(plan_dir / "plan.parquet").to_pylist()
    (carp,) = [r for r in table if r["carp"]]
    want = mgrs.MGRS().toMGRS(
        carp["release_latitude_deg"], carp["release_longitude_deg"], MGRSPrecision=5
    )
    spaced = f"{want[:-12]} {want[-12:-10]} {want[-10:-5]} {want[-5:]}"
    assert spaced in page
    assert f"CARP {spaced}" in res.output
    window = plan_window(load_scenario(scenario), plan_dir)
    assert f"{window.enter_m:+.0f} m, {window.enter_s:+.1f} s" in page
    assert f"{window.leave_m:+.0f} m, {window.leave_s:+.1f} s" in page
    assert "670 m MSL, 250 m AGL" in page
    # the example's stick: 3 bundles 1 s apart, its first bundle out early enough for the last
    first = (window.enter_m, window.leave_m - 2.0 * window.ground_speed_mps)
    assert "stick: 3 bundles 1 s apart" in page
    assert f"first bundle out between {first[0]:+.0f} and {first[1]:+.0f} m" in page
    # self-contained: the only image is inline, nothing is fetched
    assert re.findall(r'src="([a-z]+):', page) == ["data"]
    assert "http" not in page.replace("http-equiv", "")


def test_card_map_draws_the_scenarios_drop_zone(planned: tuple[Path, Path], tmp_path: Path) -> None:
    scenario, plan_dir = planned
    plain = load_scenario(scenario)
    doc = read_plan_of(plain, plan_dir)
    window = plan_window(plain, plan_dir, doc)
    assert all(
        a.get_gid() is None for a in card_map(plain, plan_dir, doc, window).axes[0].get_children()
    )
    # the same scenario with the example site's drop zone (same site and target)
    dz = ROOT / "scenarios" / "dz"
    with_dz = tmp_path / "with_dz.yaml"
    with_dz.write_text(
        scenario.read_text() + f"dz: {{boundary: {dz / 'example_site_boundary.geojson'}, "
        f"hazards: [{dz / 'example_site_road.geojson'}, {dz / 'example_site_shed.kml'}]}}\n"
    )
    sc = load_scenario(with_dz)
    assert sc.drop_zone is not None
    fig = card_map(sc, plan_dir, doc, window)
    ax = fig.axes[0]
    drawn = {a.get_gid(): a for a in ax.get_children() if a.get_gid()}
    assert set(drawn) == {"dz_boundary_0", "dz_hazard_0_0", "dz_hazard_1_0"}
    # in the map's NED frame: east across, north up
    boundary = drawn["dz_boundary_0"]
    assert isinstance(boundary, Line2D)
    ring = sc.drop_zone.boundary.rings_ned[0]
    assert np.array_equal(boundary.get_xdata(), ring[:, 1])
    assert np.array_equal(boundary.get_ydata(), ring[:, 0])
    legend = ax.get_legend()
    assert legend is not None
    labels = [t.get_text() for t in legend.get_texts()]
    assert "boundary" in labels
    assert [f"hazard {h.name}" for h in sc.drop_zone.hazards] == [
        t for t in labels if t.startswith("hazard ")
    ]
    fig.savefig(tmp_path / "card_map.png", dpi=80)


def test_card_of_another_scenario_or_without_a_speed_is_one_line(
    planned: tuple[Path, Path], tmp_path: Path
) -> None:
    _, plan_dir = planned
    other = tmp_path / "other.yaml"
    other.write_text(_scenario_text().replace("heading_deg: 100.0", "heading_deg: 101.0"))
    res = runner.invoke(app, ["brief", str(plan_dir), "--scenario", str(other)])
    assert res.exit_code == 2
    assert "is the plan of another scenario" in res.output
    assert "Traceback" not in res.output and len(res.output.strip().splitlines()) == 1
    bare = tmp_path / "bare.yaml"
    bare.write_text(_scenario_text(deployment=False))
    res = runner.invoke(app, ["validate", str(bare)])  # a stick needs the aircraft's speed
    assert res.exit_code == 2
    assert f"{bare}: bundles: a stick is released from an aircraft" in res.output
    bare.write_text(_without_bundles(_scenario_text(deployment=False)))
    with pytest.raises(WindowError, match=r"^deployment.aircraft_speed_mps: a run-in needs"):
        scenario_run_in(load_scenario(bare), 0.0)


def test_card_renders_in_headless_chromium(planned: tuple[Path, Path], tmp_path: Path) -> None:
    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        pytest.skip("no chromium on this machine (.ci/run installs Debian's)")
    scenario, plan_dir = planned
    out = tmp_path / "card.html"
    assert (
        runner.invoke(
            app, ["brief", str(plan_dir), "--scenario", str(scenario), "--out", str(out)]
        ).exit_code
        == 0
    )
    probe = (
        "<script>window.addEventListener('load', function () {"
        "var i = document.images[0]; document.body.setAttribute('data-probe',"
        " i.naturalWidth + 'x' + i.naturalHeight + ' ' +"
        " performance.getEntriesByType('resource').length); });</script>"
    )
    probed = tmp_path / "probed.html"
    probed.write_text(out.read_text().replace("<head>", "<head>" + probe, 1))
    args = [exe, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
            "--host-resolver-rules=MAP * ~NOTFOUND", "--virtual-time-budget=10000"]  # fmt: skip
    dom = subprocess.run(
        [*args, "--dump-dom", probed.as_uri()], capture_output=True, text=True, timeout=180
    ).stdout
    found = re.search(r'data-probe="(\d+)x(\d+) (\d+)"', dom)
    assert found is not None, dom[:500]
    width, height, fetched = (int(g) for g in found.groups())
    assert width > 500 and height > 500  # the map decoded
    assert fetched == 0  # no resource fetched: the page is self-contained
