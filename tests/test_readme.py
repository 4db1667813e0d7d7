"""The README: its scenario example is a valid scenario, its quick-start commands are the ones
CI runs, it stays a two-minute read, and its links into docs/ resolve."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from dropsim.io.scenario_reader import parse_scenario

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

QUICK_START = (
    "python3 -m venv .venv && .venv/bin/pip install -e . && .venv/bin/dropsim run "
    "scenarios/slegers2011_montecarlo.yaml --out results/quickstart && .venv/bin/dropsim cep "
    "results/quickstart/impacts.parquet --plot results/quickstart/cep.png"
)
DOCS_COMMAND = (
    ".venv/bin/pip install -c constraints.txt -e '.[docs]' && "
    ".venv/bin/sphinx-build -W --keep-going -b html docs docs/_build/html"
)
TEST_COMMAND = (
    "python3 -m venv .venv && .venv/bin/pip install -c constraints.txt -e '.[test]' && "
    ".venv/bin/python -m pytest"
)


def test_readme_scenario_example_parses() -> None:
    text = README.read_text()
    match = re.search(r"## A scenario\n.*?```yaml\n(.*?)```", text, re.S)
    assert match is not None
    block = match.group(1)
    scenario = parse_scenario(yaml.safe_load(block), path=Path("README.md"), text=block)
    assert scenario.name == "my_drop"
    assert scenario.campaign.n_drops == 100
    assert scenario.nominal.release_altitude_m == 700.0


def test_readme_quick_start_commands_are_the_ones_ci_runs() -> None:
    text = README.read_text()
    assert f"```bash\n{QUICK_START}\n```" in text
    assert f"```bash\n{TEST_COMMAND}\n```" in text
    assert f"```bash\n{DOCS_COMMAND}\n```" in text
    ci = (ROOT / ".ci" / "run").read_text()
    assert TEST_COMMAND in ci
    assert DOCS_COMMAND in ci


def test_readme_is_a_two_minute_read() -> None:
    # Issue 9: under 10 KB; everything else lives in docs/.
    assert len(README.read_bytes()) < 10_000


def test_readme_links_resolve() -> None:
    text = README.read_text()
    links = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text)
    assert links, "the README links into docs/"
    for link in links:
        assert (ROOT / link).exists(), f"README links to missing {link}"
    for src in re.findall(r'<img src="([^"]+)"', text):
        assert (ROOT / src).is_file(), f"README shows missing {src}"
