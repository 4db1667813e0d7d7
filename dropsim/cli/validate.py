"""``dropsim validate``: check a scenario file and print its resolved values."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dropsim.cli._common import (
    STRICT_HELP,
    PluginOption,
    fail,
    report_nominal_warnings,
    report_warnings,
)

_PathArgument = Annotated[
    Path,
    typer.Argument(help="Scenario YAML file to check.", show_default=False),
]


def validate(
    path: _PathArgument,
    strict: Annotated[bool, typer.Option("--strict", help=STRICT_HELP)] = False,
    plugin: PluginOption = None,
) -> None:
    """Check a scenario file and print every resolved value (YAML units, angles in degrees).

    A malformed file ends with a one-line error naming the file and the key, exit code 2.
    Legal but probably wrong values get a one-line warning each on stderr (errors with
    --strict). It flies the nominal drop (a few seconds of CPU) to warn when its turn
    initiation point is too low, energy management never ends or it misses by more than
    30 m.
    """

    from dropsim.io.fields import ScenarioError
    from dropsim.io.scenario_reader import load_scenario
    from dropsim.io.scenario_writer import resolved_summary
    from dropsim.io.sections.vehicle import parafoil_provenance

    try:
        scenario = load_scenario(path, plugins=plugin or ())
        vehicle = parafoil_provenance(path)
    except ScenarioError as exc:
        fail(str(exc))
    report_warnings(path, scenario, strict=strict)
    report_nominal_warnings(path, scenario, strict=strict)
    print(resolved_summary(scenario))
    if vehicle.base is not None:
        listed = ", ".join(vehicle.inherited) if vehicle.inherited else "none"
        print(f"parafoil: base {vehicle.base}; inherited keys: {listed}")
    print(f"{path}: valid (schema version 1)")
