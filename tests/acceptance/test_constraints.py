"""The reference environment: constraints.txt pins every dependency pyproject.toml declares.

Source of the requirement: docs/reference/reproducible-environment.md (CI and the acceptance
test install from constraints.txt, so that the committed campaign's exact comparison runs in a
known environment; an engineer who adds a dependency adds its pin).
"""

from __future__ import annotations

import re
import tomllib

from _support import ROOT
from packaging.requirements import Requirement
from packaging.utils import canonicalize_name


def pins() -> dict[str, str]:
    out = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        match = re.fullmatch(r"([A-Za-z0-9_.-]+)==([A-Za-z0-9_.+!-]+)", line)
        assert match, f"constraints.txt: expected 'name==version', got {line!r}"
        out[canonicalize_name(match.group(1))] = match.group(2)
    return out


def declared() -> list[Requirement]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    reqs = list(project["dependencies"])
    for name, extra in project.get("optional-dependencies", {}).items():
        if name != "docs":  # the docs build's tools do not compute tables (not pinned yet)
            reqs.extend(extra)
    return [Requirement(r) for r in reqs]


def test_every_declared_dependency_is_pinned_within_its_range() -> None:
    pinned = pins()
    for req in declared():
        name = canonicalize_name(req.name)
        assert name in pinned, f"{req.name}: declared in pyproject.toml, not pinned in constraints"
        assert req.specifier.contains(pinned[name], prereleases=True), (
            f"{req.name}: pinned {pinned[name]}, outside the declared {req.specifier}"
        )


def test_the_numerical_core_is_pinned() -> None:
    assert {"numpy", "scipy", "numba", "llvmlite"} <= set(pins())


def test_ci_installs_from_the_constraints() -> None:
    assert "pip install -c constraints.txt -e '.[test]'" in (ROOT / ".ci" / "run").read_text()
