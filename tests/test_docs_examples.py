"""Examples in docs/ that the docs build does not run: the compact scenario of the key
reference parses, and the example vehicle file loads."""

from __future__ import annotations

import re
from pathlib import Path

import yaml

from dropsim.io.scenario_reader import parse_scenario
from dropsim.io.sections.vehicle import load_parafoil

DOCS = Path(__file__).resolve().parents[1] / "docs"


def test_compact_example_of_every_section_parses() -> None:
    page = DOCS / "reference" / "scenario-keys.md"
    text = page.read_text()
    match = re.search(r"A compact example of every section:\n\n```yaml\n(.*?)```", text, re.S)
    assert match is not None
    block = match.group(1)
    scenario = parse_scenario(yaml.safe_load(block), path=page, text=block)
    assert scenario.name == "my_drop"
    assert scenario.campaign.n_drops == 100
    assert scenario.nominal.guidance.turn_radius_m == 37.5


def test_example_vehicle_file_loads() -> None:
    foil = load_parafoil(DOCS / "examples" / "my_foil.yaml")
    assert foil.mass_kg == 2.6
