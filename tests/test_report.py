"""The HTML report (``dropsim report``), loaded in a real headless Chromium.

Requirements: issue 15 item 2. One file with no external resources, readable offline: in a
browser it loads without console errors and without any network request, and its images are
decoded (non-zero natural size). The browser is Debian's ``chromium`` (``.ci/run`` installs it
where it is missing); where no browser can be had the browser test skips, saying why.

How the page is probed: a copy of the report gets one inline script at the top of its head
that records error events (script errors and resources that fail to load, captured), calls
to console.error, every resource the page fetched (Resource Timing) and each image's natural
size, and writes them as JSON into the DOM, which ``chromium --headless --dump-dom`` prints.
Host resolution is mapped to nothing, so a request to any server fails rather than leaves.
Chromium's own log (``--enable-logging=stderr``) shows every console message of the page;
there must be none.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from dropsim.campaign.stats import campaign_stats
from dropsim.cli import app
from dropsim.io.impacts_table import read_impacts

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "results" / "slegers2011_montecarlo"

PROBE = """<script>
window.__probe = {errors: [], console: []};
window.addEventListener("error", function (e) {
  var t = e.target || {};
  window.__probe.errors.push(e.message || ("failed to load " + (t.src || t.href || t.tagName)));
}, true);
var __ce = console.error;
console.error = function () {
  window.__probe.console.push(Array.prototype.join.call(arguments, " "));
  __ce.apply(console, arguments);
};
window.addEventListener("load", function () {
  var p = window.__probe;
  p.resources = performance.getEntriesByType("resource").map(function (r) { return r.name; });
  p.images = Array.prototype.map.call(document.images, function (i) {
    return {w: i.naturalWidth, h: i.naturalHeight, complete: i.complete, alt: i.alt};
  });
  var out = document.createElement("pre");
  out.id = "probe-result";
  out.textContent = JSON.stringify(p);
  document.body.appendChild(out);
});
</script>"""


def chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def browser_args(exe: str) -> list[str]:
    return [
        exe,
        "--headless",
        "--no-sandbox",  # CI runs as root, where Chromium's sandbox refuses to start
        "--disable-gpu",
        "--no-first-run",
        "--host-resolver-rules=MAP * ~NOTFOUND",
        "--enable-logging=stderr",
        "--v=0",
        "--virtual-time-budget=10000",
    ]


def invoke(*args: str) -> Any:
    res = CliRunner().invoke(app, list(args))
    assert "Traceback" not in res.output
    return res


#: A small budget: two sources (the release and the wind speed), no sensor errors, 6 drops
#: of the Fig. 7 run from the turn initiation point (six variants, a few seconds).
BUDGET_YAML = """\
schema_version: 1
name: report_budget
parafoil: slegers2011
target: {north_m: 0.0, east_m: 0.0}
release: {north_m: -33.0, east_m: 75.0, altitude_m: 93.0, heading_deg: 0.0}
start: tip
sensors: none
wind: {model: ramp, speed_mps: 3.7, towards_deg: 0.0, ground_increment_mps: 0.0}
prior: {wind: true_wind}
dispersions:
  release:
    north_offset_m: {distribution: normal, mean: 0.0, std: 6.0}
  wind:
    speed_mps: {distribution: normal, mean: 3.7, std: 1.0}
campaign: {drops: 6, seed: 5}
simulation: {max_time_s: 300.0}
"""


@pytest.fixture(scope="module")
def budget_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A budget as `dropsim budget` writes it (one campaign directory per variant)."""
    from dropsim.campaign.budget import run_budget
    from dropsim.io.scenario_reader import load_scenario

    d = tmp_path_factory.mktemp("budget")
    (d / "budget.yaml").write_text(BUDGET_YAML)
    run_budget(load_scenario(d / "budget.yaml"), n_drops=6, root_seed=5, jobs=1, out_dir=d / "out")
    return d / "out"


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report") / "report.html"
    res = invoke("report", str(PAPER), "--out", str(out))
    assert res.exit_code == 0, res.output
    return out


def test_report_is_self_contained_and_complete(report: Path) -> None:
    text = report.read_text(encoding="utf-8")
    # no attribute points anywhere but into the file itself, no style sheet import
    refs = re.findall(r'(?:src|href|action|poster)\s*=\s*"([^"]*)"', text)
    assert refs and all(r.startswith("data:image/png;base64,") for r in refs), refs[:3]
    assert "@import" not in text and "url(" not in text and "<script" not in text
    assert "<link" not in text
    df, meta = read_impacts(PAPER)
    s = campaign_stats(df, meta.root_seed)
    for expected in (
        f"{s.cep_m:.2f} m",
        f"95 % CI {s.cep_ci_low_m:.2f}-{s.cep_ci_high_m:.2f} m",
        f"{s.r90_m:.2f} / {s.r95_m:.2f} m",
        f"<dd>{meta.root_seed}</dd>",
        "# dropsim scenario, resolved (every default explicit): slegers2011_montecarlo",
        "None: every drop landed.",
    ):
        assert expected in text, expected
    worst = int(df.sort_values("miss_m").iloc[-1]["drop_id"])
    assert f'<tr><td class="l">{worst}</td>' in text


@pytest.mark.slow
def test_report_in_headless_chromium(report: Path, tmp_path: Path) -> None:
    exe = chromium()
    if exe is None:
        pytest.skip("no Chromium on this machine (.ci/run installs Debian's 'chromium')")
    probed = tmp_path / "probed.html"
    probed.write_text(
        report.read_text(encoding="utf-8").replace("<head>", "<head>" + PROBE, 1),
        encoding="utf-8",
    )
    proc = subprocess.run(
        [*browser_args(exe), "--dump-dom", probed.as_uri()],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    found = re.search(r'<pre id="probe-result">(.*?)</pre>', proc.stdout, re.S)
    assert found, proc.stdout[-2000:]
    probe = json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&"))
    assert probe["errors"] == [] and probe["console"] == []
    assert probe["resources"] == []  # no request at all: every image is a data: URI
    assert len(probe["images"]) == 2
    for img in probe["images"]:
        assert img["complete"] and img["w"] > 0 and img["h"] > 0, img
    console = [ln for ln in proc.stderr.splitlines() if ":CONSOLE" in ln]
    assert console == []
    # and a screenshot renders (look at it: docs/guide/report-screenshot.png is one)
    shot = tmp_path / "report.png"
    subprocess.run(
        [*browser_args(exe), "--hide-scrollbars", "--window-size=1200,1600",
         f"--screenshot={shot}", report.as_uri()],
        capture_output=True, timeout=120, check=True,
    )  # fmt: skip
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 50_000


def test_report_budget_in_its_own_order_with_the_residual_share_and_intervals(
    budget_dir: Path, tmp_path: Path
) -> None:
    """Issue 21: --budget ordered the variants alphabetically (all first) and left out the
    residual's share. The table keeps the budget's order (the residual, each source alone,
    each removed, all) and the page gives the budget's conclusions, each difference with its
    interval; a budget of another scenario is refused in one line."""
    out = tmp_path / "r.html"
    res = invoke("report", str(budget_dir / "all"), "--out", str(out), "--budget", str(budget_dir))
    assert res.exit_code == 0, res.output
    text = out.read_text(encoding="utf-8")
    section = text[text.index("<h2>Error budget</h2>") :]
    labels = re.findall(r'<tr><td class="l">([^<]*)</td>', section)
    assert labels == ["none (guidance residual)", "release alone", "wind magnitude W alone",
                      "without release", "without wind magnitude W", "all sources"]  # fmt: skip
    none, _ = read_impacts(budget_dir / "none")
    every, _ = read_impacts(budget_dir / "all")
    residual = campaign_stats(none, 5).cep_m
    total = campaign_stats(every, 5).cep_m
    assert (
        f"guidance residual (no error at all): {residual:.2f} m of the {total:.2f} m CEP with "
        f"every source ({100 * residual / total:.0f} %)"
    ) in section
    alone = re.search(
        r"<li>largest CEP alone: [^<]*95 % CI \[[-+][0-9.]+, [-+][0-9.]+\] m", section
    )
    assert alone, section[:2000]
    assert re.search(r"<li>largest CEP reduction when removed: [^<]*95 % CI", section)
    res = invoke("report", str(PAPER), "--out", str(out), "--budget", str(budget_dir))
    assert res.exit_code == 2 and res.stderr.count("\n") == 1 and "Traceback" not in res.output
    assert "not the budget of" in res.stderr and "slegers2011_montecarlo" in res.stderr


def test_budget_verdict_gives_intervals_and_names_sources_it_cannot_tell_apart(
    budget_dir: Path,
) -> None:
    """Issue 21: the budget named as "largest" a source whose effect was 0.01 m. Every
    difference has its paired interval; two tables of the very same drops cannot be told
    apart (a difference of exactly 0 with the interval [0, 0])."""
    from dropsim.campaign.budget import verdict_lines

    tables = {n: read_impacts(budget_dir / n)[0] for n in ("none", "all")}
    same = tables["none"]
    tables |= {"alone_release": same, "alone_wind_speed": same}
    ceps = {n: campaign_stats(df, 5).cep_m for n, df in tables.items()}
    lines = verdict_lines(tables, ceps, 5)
    assert lines[0].startswith("largest CEP alone: release (")
    assert "+0.00 m, 95 % CI [+0.00, +0.00] m over the residual" in lines[0]
    assert "with 6 drops not told apart from the residual" in lines[0]
    assert lines[1] == (
        "  cannot be told apart from it with 6 drops: wind magnitude W (+0.00 m, 95 % CI "
        "[+0.00, +0.00] m)"
    )


def test_report_errors_are_one_line(tmp_path: Path) -> None:
    res = invoke("report", str(tmp_path / "none.parquet"), "--out", str(tmp_path / "r.html"))
    assert res.exit_code == 2 and res.stderr.count("\n") == 1 and "no such impacts" in res.stderr
    res = invoke("report", str(PAPER), "--out", str(tmp_path / "r.html"), "--budget", str(tmp_path))
    assert res.exit_code == 2 and "holds no variant" in res.stderr
    res = invoke("report", str(PAPER), "--out", str(tmp_path / "no" / "r.html"))
    assert res.exit_code == 3 and "cannot write" in res.stderr
