"""``dropsim validate``: check a scenario file and print its resolved values."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dropsim.cli._common import PluginOption, fail


def validate(
    path: Annotated[
        Path,
        typer.Argument(help="Scenario YAML file to check.", show_default=False),
    ],
    plugin: PluginOption = None,
) -> None:
    """Check a scenario file and print every resolved value (YAML units, angles in degrees).

    A malformed file ends with a one-line error naming the file and the key, exit code 2.
    """
    from dropsim.io.scenario_yaml import ScenarioError, load_scenario, resolved_summary

    try:
        scenario = load_scenario(path, plugins=plugin or ())
    except ScenarioError as exc:
        fail(str(exc))
    print(resolved_summary(scenario))
    print(f"{path}: valid (schema version 1)")
