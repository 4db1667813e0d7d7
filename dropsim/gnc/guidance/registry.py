"""Guidance laws by name.

Built-in laws are listed in :data:`GUIDANCE_LAWS`. A law outside dropsim is named
``"package.module:ClassName"`` or by the name of an installed entry point of the group
:data:`ENTRY_POINT_GROUP`; :func:`guidance_law` imports it. Whether a scenario file may name
such a law is decided where the file is read (a scenario never imports code by itself, see
docs/model/guidance-laws.md).
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.metadata
import inspect
from dataclasses import dataclass
from typing import cast

from dropsim.errors import ParameterError
from dropsim.gnc.guidance.base import GuidanceLaw
from dropsim.gnc.guidance.constant_rate_turn import ConstantRateTurn
from dropsim.gnc.guidance.slegers2011 import Slegers2011
from dropsim.gnc.guidance.spiral import Spiral
from dropsim.gnc.guidance.unguided import Unguided

#: Entry-point group under which installed packages register guidance laws.
ENTRY_POINT_GROUP = "dropsim.guidance_laws"

#: The built-in guidance laws.
GUIDANCE_LAWS: dict[str, type[GuidanceLaw]] = {
    "slegers2011": Slegers2011,
    "constant_rate_turn": ConstantRateTurn,
    "spiral": Spiral,
    "unguided": Unguided,
}


def entry_point_laws() -> dict[str, str]:
    """Installed entry points of :data:`ENTRY_POINT_GROUP`: name -> ``module:Class``."""
    return {ep.name: ep.value for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


#: The methods of the :class:`GuidanceLaw` protocol (besides its constructor).
_LAW_METHODS = tuple(
    n for n, v in vars(GuidanceLaw).items() if callable(v) and not n.startswith("_")
)


def _meets_protocol(cls: type) -> bool:
    """Whether the class ``cls`` has every member of :class:`GuidanceLaw`: a ``Params``
    dataclass, the protocol's methods, and a constructor taking ``(params, context)``.

    (``isinstance`` checks an instance and ``issubclass`` refuses a protocol with a data
    member, so the protocol's members are checked one by one.)
    """
    params = getattr(cls, "Params", None)
    if not (isinstance(params, type) and dataclasses.is_dataclass(params)):
        return False
    if not all(callable(getattr(cls, m, None)) for m in _LAW_METHODS):
        return False
    try:
        inspect.signature(cls).bind(None, None)
    except (TypeError, ValueError):
        return False
    return True


def _check_law(obj: object, name: str) -> type[GuidanceLaw]:
    if not (isinstance(obj, type) and _meets_protocol(obj)):
        raise ParameterError(
            "law",
            f"{name!r} is not a guidance law (expected a class with a Params dataclass "
            "and an update(estimate) method, see docs/model/guidance-laws.md)",
        )
    return cast("type[GuidanceLaw]", obj)


@dataclass(frozen=True)
class ResolvedLaw:
    """A guidance law resolved once from the name a scenario gives it, carried by the
    drop's configuration (:attr:`dropsim.sim.DropConfig.law`) so that nothing looks the
    name up again.

    Attributes
    ----------
    name : str
        The name as the scenario gives it (built in, an entry point's, or
        ``"package.module:ClassName"``): what a resolved scenario writes.
    cls : type of GuidanceLaw
        The law's class.
    """

    name: str
    cls: type[GuidanceLaw]


def resolve_law(name: str) -> ResolvedLaw:
    """The law of that name, resolved (see :func:`guidance_law`)."""
    return ResolvedLaw(name=name, cls=guidance_law(name))


def guidance_law(name: str) -> type[GuidanceLaw]:
    """The law class of that name: built in, an installed entry point, or
    ``"package.module:ClassName"`` (imported), checked against the :class:`GuidanceLaw`
    protocol.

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
