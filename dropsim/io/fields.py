"""The typed field reader of scenario and vehicle files, and the errors it raises.

Every value of a file passes through :class:`FieldReader`, which names the file and the dotted
key in the file's own terms when something is wrong (:class:`ScenarioError`). The sections
that mirror a frozen dataclass (:func:`dataclass_section`) take their keys from its fields: a
field ``x_rad`` is the key ``x_deg`` and ``x_radps`` is ``x_degps`` (:func:`yaml_name`), and
a wind direction is read from ``towards_deg`` or ``from_deg`` (:data:`DIRECTION_FIELDS`).
The sections themselves are in :mod:`dropsim.io.sections`.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import difflib
import math
import reprlib
import types
import typing
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, TypeVar

from dropsim.errors import ParameterError
from dropsim.frames import wrap_angle
from dropsim.io.input_files import InputFiles
from dropsim.io.safe_yaml import (
    YamlFileError,
    cut,
    read_yaml_file,
)
from dropsim.truth.wind import (
    RampWind,
)

#: The version of the scenario and parafoil schema this module reads and writes.
SCHEMA_VERSION = 1

DEG = math.pi / 180.0
_T = TypeVar("_T")


#: Largest magnitude of a number in a scenario or parafoil file: no SI quantity of an airdrop
#: comes near it, and below it every sum and product stays far from overflow.
MAX_MAGNITUDE = 1e9
#: Smallest non-zero magnitude of a number: below it a value is indistinguishable from 0 at
#: any resolution a drop is simulated with (and subnormal floats overflow when divided).
MIN_MAGNITUDE = 1e-12
#: True while a results file's resolved scenario is read back: its numbers are dropsim's own
#: (a position computed from a geodetic one or a bearing can be 1e-15 m from zero), so what
#: dropsim wrote is read as written; the floor above is for the numbers people type.
_READING_OWN_TEXT: contextvars.ContextVar[bool] = contextvars.ContextVar(
    "reading_own_text", default=False
)


@contextlib.contextmanager
def reading_own_text() -> Iterator[None]:
    """While reading text dropsim itself stored, tiny magnitudes are read as written."""
    token = _READING_OWN_TEXT.set(True)
    try:
        yield
    finally:
        _READING_OWN_TEXT.reset(token)


#: Integers (counts, seeds) are signed 64-bit.
_MAX_INTEGER = 2**63 - 1
_MAX_KEY_ECHO = 120
_MAX_REASON = 1000


class ScenarioError(ValueError):
    """A malformed scenario or parafoil file.

    ``str(error)`` is one line: ``<file>: <dotted key>: <what was expected>``.

    Attributes
    ----------
    path : str
        The file, as it was named to the loader.
    key : str
        Dotted key in the file's terms (``wind.table[2].altitude_m``), or a location such as
        ``line 3, column 5`` for a syntax error; '' for the file as a whole.
    reason : str
        What was wrong and what was expected.
    """

    def __init__(self, path: str, key: str, reason: str) -> None:
        self.path = path
        self.key = cut(key, _MAX_KEY_ECHO)
        self.reason = cut(reason, _MAX_REASON)
        parts = [p for p in (path, key, self.reason) if p]
        super().__init__(": ".join(parts))


# -- YAML reading ---------------------------------------------------------------------------------


def read_yaml(path: Path) -> tuple[Any, str]:
    """Every YAML file goes through the bounded safe loader of :mod:`dropsim.io.safe_yaml`."""
    try:
        return read_yaml_file(path)
    except YamlFileError as exc:
        raise ScenarioError(str(path), exc.where, exc.reason) from None


# -- small typed readers --------------------------------------------------------------------------


_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxset = 2, 4, 4, 4
_SHORT.maxstring, _SHORT.maxlong, _SHORT.maxother = 40, 40, 40


def short_repr(value: Any) -> str:
    """A short repr of any parsed value: never longer than a line, and computed without
    walking all of a large (or alias-shared) structure."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 128:
        digits = int((value.bit_length() - 1) * math.log10(2)) + 1  # repr() may refuse to print it
        return f"an integer of about {digits} digits"
    return cut(_SHORT.repr(value))


def describe_value(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"{value!r} (a boolean)"
    if isinstance(value, str):
        return f"{short_repr(value)} (a string)"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return short_repr(value)


def join_key(key: str, child: str) -> str:
    return f"{key}.{child}" if key else child


class FieldReader:
    """Typed access to the parsed YAML with errors that name the file and the dotted key.

    ``inputs`` reads and records the files the keys name; ``rel_dir`` is this file's folder
    relative to the scenario's (a vehicle file named by the scenario has its own) and
    ``scope`` the scenario key that led to it (``parafoil:``), for the records.
    """

    def __init__(
        self,
        display: str,
        base_dir: Path,
        inputs: InputFiles | None = None,
        *,
        rel_dir: str = "",
        scope: str = "",
    ) -> None:
        self.display = display
        self.base_dir = base_dir
        self.inputs = inputs if inputs is not None else InputFiles()
        self.rel_dir = rel_dir
        self.scope = scope
        #: What the sections derived rather than read (one line each, for the commands).
        self.notes: list[str] = []

    def error(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(self.display, key, reason)

    def mapping(self, value: Any, key: str, *, optional: bool = False) -> dict[str, Any]:
        if value is None and optional:
            return {}
        if not isinstance(value, Mapping):
            raise self.error(key, f"expected a mapping of keys, got {describe_value(value)}")
        for k in value:
            if not isinstance(k, str):
                raise self.error(key, f"expected text keys, got the key {short_repr(k)}")
        return dict(value)

    def check_keys(
        self, node: Mapping[str, Any], key: str, allowed: Sequence[str], required: Sequence[str]
    ) -> None:
        for k in node:
            if k not in allowed:
                hint = difflib.get_close_matches(k, allowed, n=1) if len(k) <= 100 else []
                guess = f"; did you mean {hint[0]}?" if hint else ""
                raise self.error(
                    join_key(key, cut(k)),
                    f"unknown key (expected one of: {', '.join(allowed)}){guess}",
                )
        for k in required:
            if k not in node:
                raise self.error(join_key(key, k), "missing required key")

    def number(self, value: Any, key: str) -> float:
        """Every number of a file passes here: a finite int or float of magnitude 0 or
        within [MIN_MAGNITUDE, MAX_MAGNITUDE], checked before any arithmetic."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"expected a number, got {describe_value(value)}")
        if isinstance(value, int) and abs(value) > MAX_MAGNITUDE:  # exact: no float overflow
            raise self.error(
                key, f"expected a magnitude <= {MAX_MAGNITUDE:g}, got {short_repr(value)}"
            )
        if not math.isfinite(value):
            raise self.error(key, f"expected a finite number, got {value!r}")
        if abs(value) > MAX_MAGNITUDE:
            raise self.error(key, f"expected a magnitude <= {MAX_MAGNITUDE:g}, got {value!r}")
        if value != 0 and abs(value) < MIN_MAGNITUDE and not _READING_OWN_TEXT.get():
            raise self.error(key, f"expected 0 or a magnitude >= {MIN_MAGNITUDE:g}, got {value!r}")
        return float(value)

    def integer(self, value: Any, key: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"expected an integer, got {describe_value(value)}")
        if abs(value) > _MAX_INTEGER:
            raise self.error(
                key, f"expected an integer of magnitude <= 2**63 - 1, got {short_repr(value)}"
            )
        return value

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {describe_value(value)}")
        return value

    def string(self, value: Any, key: str) -> str:
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {describe_value(value)}")
        return value

    def choice(self, value: Any, key: str, options: Sequence[str]) -> str:
        if not isinstance(value, str) or value not in options:
            got = short_repr(value) if isinstance(value, str) else describe_value(value)
            raise self.error(key, f"expected one of: {', '.join(options)}; got {got}")
        return value

    def build(self, key: str, make: Callable[[], _T], fields: Mapping[str, str]) -> _T:
        """Call a dataclass constructor; a :class:`~dropsim.errors.ParameterError` of a
        field in ``fields`` (field name -> dotted YAML key) is re-raised at that key, any
        other ``ValueError`` at ``key``."""
        try:
            return make()
        except ParameterError as exc:
            yaml_key = fields.get(exc.field)
            if yaml_key is None:
                raise self.error(key, str(exc)) from None
            note = ""
            if exc.field.endswith(("_rad", "_radps")) and not yaml_key.endswith(exc.field):
                note = " (checked after conversion from degrees to radians)"
            raise self.error(yaml_key, exc.reason + note) from None
        except ValueError as exc:
            raise self.error(key, str(exc)) from None


# -- dataclass sections ---------------------------------------------------------------------------


def yaml_name(field_name: str) -> tuple[str, float]:
    """YAML key of a dataclass field and the factor from the key's unit to the field's."""
    for si, yml in (("_radps", "_degps"), ("_rad", "_deg")):
        if field_name.endswith(si):
            return field_name[: -len(si)] + yml, DEG
    return field_name, 1.0


# -- wind directions ------------------------------------------------------------------------------

#: Wind-direction fields of the dataclass sections (a direction the air moves towards, [rad])
#: and the stem of their YAML keys: the field is read from ``<stem>towards_deg`` or
#: ``<stem>from_deg`` (180 deg apart); ``<stem>heading_deg`` is refused with a hint.
DIRECTION_FIELDS: Mapping[tuple[type, str], str] = {
    (RampWind, "towards_rad"): "",
}


def direction_hint(stem: str) -> str:
    return (
        f"ambiguous wind direction: give {stem}towards_deg (the direction the air moves "
        f"towards, clockwise from north) or {stem}from_deg (meteorological, where it comes from)"
    )


def towards_from(from_rad: float) -> float:
    """The direction towards [rad] of a meteorological direction from [rad]."""
    return float(wrap_angle(from_rad + math.pi))


def direction_keys(cls: type, field_name: str) -> tuple[str, str] | None:
    stem = DIRECTION_FIELDS.get((cls, field_name))
    if stem is None:
        return None
    return f"{stem}towards_deg", f"{stem}from_deg"


def init_fields(cls: type) -> list[dataclasses.Field[Any]]:
    return [f for f in dataclasses.fields(cls) if f.init]


def field_keys(cls: type, key: str) -> dict[str, str]:
    out = {}
    for f in init_fields(cls):
        keys = direction_keys(cls, f.name)
        out[f.name] = join_key(key, keys[0] if keys else yaml_name(f.name)[0])
    return out


def section_keys(cls: type, extra: Sequence[str] = ()) -> list[str]:
    out = [*extra]
    for f in init_fields(cls):
        keys = direction_keys(cls, f.name)
        out.extend(keys if keys else (yaml_name(f.name)[0],))
    return out


def _convert(r: FieldReader, hint: Any, value: Any, key: str, factor: float) -> Any:
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if value is None and len(args) < len(typing.get_args(hint)):
            return None
        if len(args) == 1:
            return _convert(r, args[0], value, key, factor)
    if origin is Literal:
        return r.choice(value, key, [str(a) for a in typing.get_args(hint)])
    if hint is float:
        return r.number(value, key) * factor
    if hint is bool:
        return r.boolean(value, key)
    if hint is int:
        return r.integer(value, key)
    if hint is str:
        return r.string(value, key)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return dataclass_section(r, hint, value, key)
    raise TypeError(f"{key}: no YAML reading for a field of type {hint!r}")  # a dropsim bug


def dataclass_values(
    r: FieldReader,
    cls: type,
    node: Mapping[str, Any],
    key: str,
    *,
    extra: Sequence[str] = (),
    require_all: bool = True,
) -> dict[str, Any]:
    """Field values from a mapping whose keys are the fields' YAML names (plus ``extra``
    keys, handled by the caller). Fields without a default are required unless
    ``require_all`` is false (the caller then starts from a complete base object)."""
    hints = typing.get_type_hints(cls)
    by_key = {}
    required = []
    from_keys = set()
    for f in init_fields(cls):
        no_default = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        directions = direction_keys(cls, f.name)
        if directions is not None:
            towards, from_ = directions
            stem = DIRECTION_FIELDS[(cls, f.name)]
            if f"{stem}heading_deg" in node:
                raise r.error(join_key(key, f"{stem}heading_deg"), direction_hint(stem))
            if towards in node and from_ in node:
                raise r.error(join_key(key, from_), f"give either {towards} or {from_}, not both")
            if require_all and no_default and towards not in node and from_ not in node:
                raise r.error(join_key(key, towards), f"missing required key (or {from_})")
            by_key[towards] = (f.name, DEG)
            by_key[from_] = (f.name, DEG)
            from_keys.add(from_)
            continue
        name, factor = yaml_name(f.name)
        by_key[name] = (f.name, factor)
        if require_all and no_default:
            required.append(name)
    r.check_keys(node, key, section_keys(cls, extra), required)
    values: dict[str, Any] = {}
    for k, v in node.items():
        if k in extra:
            continue
        field_name, factor = by_key[k]
        value = _convert(r, hints[field_name], v, join_key(key, k), factor)
        values[field_name] = towards_from(value) if k in from_keys else value
    return values


def dataclass_section(
    r: FieldReader,
    cls: type[_T],
    node: Any,
    key: str,
    *,
    base: _T | None = None,
    extra: Sequence[str] = (),
) -> _T:
    mapping = r.mapping(node, key, optional=True)
    values = dataclass_values(r, cls, mapping, key, extra=extra, require_all=base is None)
    if base is not None:
        complete: Any = base
        replaced: _T = r.build(
            key, lambda: dataclasses.replace(complete, **values), field_keys(cls, key)
        )
        return replaced
    return r.build(key, lambda: cls(**values), field_keys(cls, key))


def check_schema_version(r: FieldReader, top: Mapping[str, Any]) -> None:
    if "schema_version" not in top:
        raise r.error(
            "schema_version",
            f"missing required key (expected schema_version: {SCHEMA_VERSION} at the top)",
        )
    version = top["schema_version"]
    if isinstance(version, bool) or version != SCHEMA_VERSION:
        raise r.error(
            "schema_version",
            f"unsupported version {describe_value(version)} (this dropsim reads {SCHEMA_VERSION})",
        )


def point_values(
    r: FieldReader, node: Any, key: str, required: Sequence[str], optional: Sequence[str]
) -> dict[str, float]:
    m = r.mapping(node, key)
    r.check_keys(m, key, [*required, *optional], required)
    return {k: r.number(v, join_key(key, k)) for k, v in m.items()}


def direction_value(r: FieldReader, m: Mapping[str, Any], key: str, stem: str = "") -> float:
    """A direction towards [rad] from ``<stem>towards_deg`` or ``<stem>from_deg`` of ``m``
    (exactly one of them; ``<stem>heading_deg`` refused with a hint)."""
    towards, from_ = f"{stem}towards_deg", f"{stem}from_deg"
    if f"{stem}heading_deg" in m:
        raise r.error(join_key(key, f"{stem}heading_deg"), direction_hint(stem))
    if towards in m and from_ in m:
        raise r.error(join_key(key, from_), f"give either {towards} or {from_}, not both")
    if towards in m:
        return r.number(m[towards], join_key(key, towards)) * DEG
    if from_ in m:
        return towards_from(r.number(m[from_], join_key(key, from_)) * DEG)
    raise r.error(join_key(key, towards), f"missing required key (or {from_})")


#: Key of a resolved scenario that records the digest of the files it names (never a key of
#: a scenario file: :func:`scenario_from_stored_text` checks it against a campaign's copies).
INPUT_FILES_KEY = "input_files"
