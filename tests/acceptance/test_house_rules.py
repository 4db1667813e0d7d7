"""The bounds the code keeps (docs/reference/design.md#the-bounds-ci-keeps).

The refactor that split the file readers and the command line left every module under
1,000 lines, every command function short and simple, and the layers drawn in the design
page equal to the import contracts. These tests keep it so: a change that grows a module
past the bound, or a command past 60 lines or mccabe complexity 8, or that moves a layer
without redrawing the page, fails here with the name of what to split. mccabe's limit of
12 for every other function is ruff's C901 (``pyproject.toml``), run by CI's ruff step.
"""

from __future__ import annotations

import inspect
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from _support import ROOT

PACKAGE = ROOT / "dropsim"
MAX_MODULE_LINES = 1000
MAX_COMMAND_LINES = 60
MAX_COMMAND_COMPLEXITY = 8


def test_no_module_is_over_a_thousand_lines() -> None:
    long = {
        str(p.relative_to(ROOT)): n
        for p in sorted(PACKAGE.rglob("*.py"))
        if (n := len(p.read_text(encoding="utf-8").splitlines())) > MAX_MODULE_LINES
    }
    assert not long, f"modules over {MAX_MODULE_LINES} lines (split them by topic): {long}"


def _command_callbacks() -> list[tuple[str, object]]:
    import typer.main

    from dropsim.cli import app

    group = typer.main.get_command(app)
    found: list[tuple[str, object]] = []

    def walk(cmd: object, prefix: str) -> None:
        callback = getattr(cmd, "callback", None)
        subcommands = getattr(cmd, "commands", None)
        if subcommands:
            for name, sub in subcommands.items():
                walk(sub, f"{prefix} {name}".strip())
        elif callback is not None:
            found.append((prefix, inspect.unwrap(callback)))

    walk(group, "")
    return found


def test_every_command_function_is_short() -> None:
    callbacks = _command_callbacks()
    assert len(callbacks) >= 12, [name for name, _ in callbacks]  # every registered command
    long = {}
    for name, func in callbacks:
        lines, _ = inspect.getsourcelines(func)  # type: ignore[arg-type]
        if len(lines) > MAX_COMMAND_LINES:
            long[name] = len(lines)
    assert not long, f"command functions over {MAX_COMMAND_LINES} lines: {long}"


@pytest.mark.skipif(
    shutil.which("ruff", path=str(Path(sys.executable).parent)) is None,
    reason="ruff is installed with the test extra",
)
def test_every_command_function_is_simple() -> None:
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent))
    files = sorted({inspect.getsourcefile(func) for _, func in _command_callbacks()})  # type: ignore[arg-type]
    out = subprocess.run(
        [
            ruff,
            "check",
            "--select",
            "C901",
            "--output-format",
            "concise",
            "--config",
            f"lint.mccabe.max-complexity={MAX_COMMAND_COMPLEXITY}",
            *files,
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    names = {name.split()[-1] for name, _ in _command_callbacks()}
    too_complex = [
        line
        for line in out.stdout.splitlines()
        if (m := re.search(r"`(\w+)` is too complex", line)) and m.group(1) in names
    ]
    assert not too_complex, "\n".join(too_complex)


def _drawn_layers() -> list[set[str]]:
    text = (ROOT / "docs" / "reference" / "design.md").read_text(encoding="utf-8")
    block = re.search(r"## Layers\n\n```\n(.*?)```", text, re.S)
    assert block, "docs/reference/design.md has no drawing under '## Layers'"
    layers = []
    for line in block.group(1).splitlines():
        if line.startswith(" "):  # a layer's description continued
            continue
        names = re.match(r"^([\w.]+(?: \| [\w.]+)*)\s{2,}", line)
        assert names, f"design.md layer line without a module column: {line!r}"
        layers.append({n.strip() for n in names.group(1).split("|")})
    return layers


def test_the_drawn_layers_are_the_import_contracts() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    contract = next(c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers")
    declared = [
        {name.strip().removeprefix("dropsim.") for name in layer.split("|")}
        for layer in contract["layers"]
    ]
    assert _drawn_layers() == declared


def test_no_import_circle() -> None:
    """No two modules import each other, directly or through others (lazy imports inside
    functions count; imports under ``TYPE_CHECKING`` do not): Tarjan's strongly connected
    components of grimp's import graph are all single modules."""
    import grimp

    graph = grimp.build_graph("dropsim", exclude_type_checking_imports=True)
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    circles: list[list[str]] = []

    def visit(module: str) -> None:
        index[module] = low[module] = len(index)
        stack.append(module)
        on_stack.add(module)
        for imported in graph.find_modules_directly_imported_by(module):
            if imported not in index:
                visit(imported)
                low[module] = min(low[module], low[imported])
            elif imported in on_stack:
                low[module] = min(low[module], index[imported])
        if low[module] == index[module]:
            component = []
            while True:
                top = stack.pop()
                on_stack.discard(top)
                component.append(top)
                if top == module:
                    break
            if len(component) > 1:
                circles.append(sorted(component))

    for module in sorted(graph.modules):
        if module not in index:
            visit(module)
    assert not circles, f"import circles: {circles}"
