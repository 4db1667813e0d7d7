"""Guidance laws by name.

Built-in laws are listed in :data:`GUIDANCE_LAWS`. A law outside dropsim is named
``"package.module:ClassName"`` or by the name of an installed entry point of the group
:data:`ENTRY_POINT_GROUP`; :func:`guidance_law` imports it. Whether a scenario file may name
such a law is decided where the file is read (a scenario never imports code by itself, see
docs/model/guidance-laws.md).
"""

from __future__ import annotations

import importlib
import importlib.metadata
from typing import Any

from dropsim.errors import ParameterError
from dropsim.gnc.guidance.constant_rate_turn import ConstantRateTurn
from dropsim.gnc.guidance.slegers2011 import Slegers2011
from dropsim.gnc.guidance.spiral import Spiral
from dropsim.gnc.guidance.unguided import Unguided

#: Entry-point group under which installed packages register guidance laws.
ENTRY_POINT_GROUP = "dropsim.guidance_laws"

#: The built-in guidance laws.
GUIDANCE_LAWS: dict[str, type[Any]] = {
    "slegers2011": Slegers2011,
    "constant_rate_turn": ConstantRateTurn,
    "spiral": Spiral,
    "unguided": Unguided,
}


def entry_point_laws() -> dict[str, str]:
    """Installed entry points of :data:`ENTRY_POINT_GROUP`: name -> ``module:Class``."""
    return {ep.name: ep.value for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def _check_law(cls: Any, name: str) -> type[Any]:
    params = getattr(cls, "Params", None)
    if (
        not isinstance(cls, type)
        or not isinstance(params, type)
        or not callable(getattr(cls, "update", None))
    ):
        raise ParameterError(
            "law",
            f"{name!r} is not a guidance law (expected a class with a Params dataclass "
            "and an update(estimate) method, see docs/model/guidance-laws.md)",
        )
    return cls


def guidance_law(name: str) -> type[Any]:
    """The law class of that name: built in, an installed entry point, or
    ``"package.module:ClassName"`` (imported).

    Raises
    ------
    ValueError
        Unknown name, a module that does not import, or a class that is not a law.
    """
    if name in GUIDANCE_LAWS:
        return GUIDANCE_LAWS[name]
    target = name
    if ":" not in name:
        installed = entry_point_laws()
        if name not in installed:
            valid = ", ".join([*GUIDANCE_LAWS, *sorted(installed)])
            raise ParameterError(
                "law",
                f"unknown guidance law {name!r} (expected one of: {valid}; "
                "or package.module:ClassName)",
            )
        target = installed[name]
    module_name, _, attr = target.partition(":")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise ParameterError(
            "law", f"cannot import module {module_name!r} of {name!r} ({exc})"
        ) from None
    try:
        obj = getattr(module, attr) if attr else None
    except AttributeError:
        obj = None
    if obj is None:
        raise ParameterError("law", f"module {module_name!r} has no class {attr!r}")
    return _check_law(obj, name)
