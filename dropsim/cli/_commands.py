"""Registration of the commands (each module defines one function of the same name)."""

from __future__ import annotations

import importlib

import typer

#: (module, function) of every command, in the order ``--help`` lists them.
COMMANDS = (
    ("dropsim.cli.run", "run"),
    ("dropsim.cli.cep", "cep"),
    ("dropsim.cli.fly", "fly"),
    ("dropsim.cli.validate", "validate"),
    ("dropsim.cli.trim", "trim"),
    ("dropsim.cli.budget", "budget"),
    ("dropsim.cli.export", "export"),
    ("dropsim.cli.report", "report"),
    ("dropsim.cli.compare", "compare"),
    ("dropsim.cli.plan", "plan"),
    ("dropsim.cli.brief", "brief"),
    ("dropsim.cli.sweep", "sweep"),
    ("dropsim.cli.tune", "tune"),
)
#: (module, name) of the command groups: each module's ``app`` is a typer app of subcommands.
GROUPS = (("dropsim.cli.weather", "weather"),)


def register(app: typer.Typer) -> None:
    """Attach every command to the app (a missing module is an error, not a quiet skip)."""
    for module_name, func_name in COMMANDS:
        module = importlib.import_module(module_name)
        app.command(name=func_name)(getattr(module, func_name))
    for module_name, group_name in GROUPS:
        app.add_typer(importlib.import_module(module_name).app, name=group_name)
