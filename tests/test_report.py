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
from dropsim.io.results import read_impacts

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


@pytest.fixture(scope="module")
def budget_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A budget directory laid out as `dropsim budget` writes it (one campaign directory per
    variant). The variants' tables are copies of the paper campaign: this checks that the
    report finds, orders and tabulates variants, not the budget's physics (test_budget.py)."""
    d = tmp_path_factory.mktemp("budget")
    for name in ("none", "alone_release", "all", "without_release"):
        (d / name).mkdir()
        shutil.copy(PAPER / "impacts.parquet", d / name / "impacts.parquet")
    return d


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory, budget_dir: Path) -> Path:
    out = tmp_path_factory.mktemp("report") / "report.html"
    res = invoke("report", str(PAPER), "--out", str(out), "--budget", str(budget_dir))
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
        "<h2>Error budget</h2>",
        "# dropsim scenario, resolved (every default explicit): slegers2011_montecarlo",
        "None: every drop landed.",
    ):
        assert expected in text, expected
    worst = int(df.sort_values("miss_m").iloc[-1]["drop_id"])
    assert f'<tr><td class="l">{worst}</td>' in text
    # budget rows in the budget's order: all, alone, without, none
    labels = re.findall(r'<tr><td class="l">([^<]*)</td><td>15\.51</td>', text)
    assert labels == ["all sources", "release alone", "without release",
                      "none (guidance residual)"]  # fmt: skip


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


def test_report_errors_are_one_line(tmp_path: Path) -> None:
    res = invoke("report", str(tmp_path / "none.parquet"), "--out", str(tmp_path / "r.html"))
    assert res.exit_code == 2 and res.stderr.count("\n") == 1 and "no such impacts" in res.stderr
    res = invoke("report", str(PAPER), "--out", str(tmp_path / "r.html"), "--budget", str(tmp_path))
    assert res.exit_code == 2 and "holds no variant" in res.stderr
    res = invoke("report", str(PAPER), "--out", str(tmp_path / "no" / "r.html"))
    assert res.exit_code == 3 and "cannot write" in res.stderr
