"""Scenario and parafoil YAML files <-> the frozen dataclasses of the numerical core.

Schema version 1. Every key carries its unit (``altitude_m``, ``towards_deg``,
``psidot_max_degps``). Degrees exist only in keys that say so and are converted to radians
here: a dataclass field ``x_rad`` is the key ``x_deg`` and ``x_radps`` is ``x_degps``. Every
wind direction says its convention in its key: ``towards_deg`` (where the air moves) or
``from_deg`` (meteorological, where it comes from); the ambiguous ``heading_deg`` of a wind is
refused with a hint (:data:`_DIRECTION_FIELDS`). The keys
of the sections that mirror a dataclass (parafoil, guidance, idvd, control, navigation,
sensors, ramp wind, simulation) are derived from its fields, so the schema cannot drift from
the code.

Every problem with a file is a :class:`ScenarioError`: one line naming the file, the dotted
key in the file's own terms and what was expected, e.g.::

    scenarios/x.yaml: wind.sped_mps: unknown key (expected one of: model, speed_mps, ...)

A scenario, in brief (see ``scenarios/*.yaml`` for complete, commented files)::

    schema_version: 1                      # required
    name: example                          # optional, default: the file's stem
    parafoil: slegers2011                  # a variant, a file, or {base|file: .., <fields>}
    target: {north_m: 0.0, east_m: 0.0}
    release: {north_m: -760.0, east_m: 0.0, altitude_m: 700.0, heading_deg: 0.0}
    start: release                         # or tip
    guidance: {law: slegers2011, turn_radius_m: 37.5, idvd: {n_nodes: 25}}  # the law's keys
    control: {model: plant, horizon_steps: 10}
    navigation: {}
    sensors: table1                        # or none, or {preset: table1, <fields>}
    wind: {model: ramp, speed_mps: 4.75, towards_deg: 0.0, ground_increment_mps: 0.0,
           gusts: {model: dryden, intensity: light}}  # gusts optional; or w20_mps: 7.7
    prior: {wind: forecast, airspeed_h_mps: null}  # or calm, true_wind, {speed_mps, towards_deg}
    dispersions:
      release: {north_offset_m: {distribution: normal, mean: 0.0, std: 50.0}}
      wind: {speed_mps: {distribution: normal, mean: 4.75, std: 2.0}}
    campaign: {drops: 100, seed: 20110301}
    simulation: {dt_s: 0.05, control_period_s: 0.5, max_time_s: 1200.0}
    actuator: {time_constant_s: 0.2, rate_limit_per_s: null}  # optional brake servo
    deployment: {aircraft_speed_mps: 40.0, opening_time_s: 3.0, altitude_loss_m: 30.0}  # optional
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import difflib
import hashlib
import json
import math
import os
import posixpath
import reprlib
import stat
import types
import typing
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, Literal, Protocol, TypeVar

import numpy as np
import yaml

from dropsim.frames import Site, wrap_angle
from dropsim.gnc.guidance import entry_point_laws, guidance_law
from dropsim.gnc.guidance.derived import (
    DERIVED_GUIDANCE,
    TURN_BRAKE_FRACTIONS,
    DerivedPattern,
    choose_pattern,
    derive_pattern,
)
from dropsim.gnc.mpc import MpcSettings
from dropsim.gnc.navigation import NavigationSettings
from dropsim.io.geodesy import geodetic_to_ned
from dropsim.io.safe_yaml import (
    MAX_FILE_BYTES,
    YamlFileError,
    cut,
    parse_yaml,
    read_text_file,
    read_yaml_file,
)
from dropsim.scenario import (
    DISPERSED,
    DISPERSION_GROUPS,
    DISTRIBUTIONS,
    CampaignSettings,
    Dispersions,
    Distribution,
    Fixed,
    FromFiles,
    GaussMarkov,
    InputFile,
    Normal,
    Scenario,
    Uniform,
    distribution_by_name,
    input_files_digest,
    mean_wind_below_ned_mps,
)
from dropsim.sim import DropConfig, SimSettings
from dropsim.truth.actuator import ServoSettings
from dropsim.truth.aircraft import Bundles
from dropsim.truth.atmosphere import (
    PROFILE_DENSITY_RANGE_KGPM3,
    Atmosphere,
    density_from_temperature_pressure_kgpm3,
)
from dropsim.truth.deployment import Deployment
from dropsim.truth.parafoil import (
    PARAFOIL_VARIANTS,
    POSITION_FIELDS,
    REQUIRED_FIELDS,
    MassPart,
    ParafoilParams,
    combine_parts,
)
from dropsim.truth.sensors import SensorErrors
from dropsim.truth.wind import (
    DRYDEN_INTENSITIES_W20_MPS,
    DrydenGusts,
    ProfileWind,
    RampWind,
)

__all__ = [
    "SCHEMA_VERSION",
    "ScenarioError",
    "VehicleFile",
    "load_parafoil",
    "load_scenario",
    "parafoil_provenance",
    "parse_scenario",
    "read_parafoil",
    "resolved_summary",
    "scenario_to_text",
]

#: The version of the scenario and parafoil schema this module reads and writes.
SCHEMA_VERSION = 1

_DEG = math.pi / 180.0
_T = TypeVar("_T")

_TOP_KEYS = (
    "schema_version",
    "name",
    "description",
    "parafoil",
    "site",
    "atmosphere",
    "target",
    "release",
    "start",
    "guidance",
    "control",
    "navigation",
    "sensors",
    "wind",
    "prior",
    "dispersions",
    "campaign",
    "simulation",
    "actuator",
    "deployment",
    "bundles",
    "sweep",
)
_REQUIRED_TOP_KEYS = ("target", "release", "wind")
_SENSOR_PRESETS = ("table1", "none")
_WIND_MODELS = ("ramp", "profile", "ensemble")
_GUST_MODELS = ("dryden",)
_PROFILE_COLUMNS = ("altitude_m", "speed_mps", "from_deg")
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
def _reading_own_text() -> Iterator[None]:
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


def _read_yaml(path: Path) -> tuple[Any, str]:
    """Every YAML file goes through the bounded safe loader of :mod:`dropsim.io.safe_yaml`."""
    try:
        return read_yaml_file(path)
    except YamlFileError as exc:
        raise ScenarioError(str(path), exc.where, exc.reason) from None


# -- small typed readers --------------------------------------------------------------------------


_SHORT = reprlib.Repr()
_SHORT.maxlevel, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxset = 2, 4, 4, 4
_SHORT.maxstring, _SHORT.maxlong, _SHORT.maxother = 40, 40, 40


def _shown(value: Any) -> str:
    """A short repr of any parsed value: never longer than a line, and computed without
    walking all of a large (or alias-shared) structure."""
    if isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 128:
        digits = int((value.bit_length() - 1) * math.log10(2)) + 1  # repr() may refuse to print it
        return f"an integer of about {digits} digits"
    return cut(_SHORT.repr(value))


def _describe(value: Any) -> str:
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return f"{value!r} (a boolean)"
    if isinstance(value, str):
        return f"{_shown(value)} (a string)"
    if isinstance(value, Mapping):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    return _shown(value)


def _join(key: str, child: str) -> str:
    return f"{key}.{child}" if key else child


class _InputFiles:
    """The one place a scenario's files are read: every file a key names (a sounding, an
    ensemble member, a vehicle file, and any file a later key names) is read here and
    recorded as an :class:`~dropsim.scenario.InputFile`, in the order the scenario names
    them.

    A scenario read from a campaign folder (``copies``) reads no file of its own: each name
    is looked up among the folder's copies (``inputs.zip``, :mod:`dropsim.io.results`),
    which must hold it with the same digest.

    Parameters
    ----------
    copies : InputSource or None
        The copies, for a scenario read from a campaign folder.
    """

    def __init__(self, copies: InputSource | None = None) -> None:
        self.source = copies
        self.copies = None if copies is None else {f.name: f for f in copies.files}
        self.files: list[InputFile] = []

    @staticmethod
    def name_of(written: str, rel_dir: str) -> str:
        """The name a key's value resolves to: relative to the scenario's folder, normalised
        (absolute names stay absolute)."""
        if posixpath.isabs(written) or not rel_dir:
            return posixpath.normpath(written or ".")
        return posixpath.normpath(posixpath.join(rel_dir, written))

    def read_text(
        self, r: _Reader, written: str, key: str, *, max_bytes: int, what: str, limit: str
    ) -> tuple[Path, str]:
        """The path read (for messages) and the UTF-8 text of the file ``written`` names at
        ``key``; a file that cannot be read is a :class:`ScenarioError` at that key."""
        name = self.name_of(written, r.rel_dir)
        if self.source is not None and self.copies is not None:
            expected = self.copies.get(name)
            if expected is None:
                raise r.error(
                    key, f"{what} {cut(name, 200)}: not among the campaign folder's input copies"
                )
            path = Path(expected.path)
            data = self.source.read(expected)
            digest = hashlib.sha256(data).hexdigest()
            if digest != expected.sha256:
                raise r.error(
                    key,
                    f"{path}: this copy of the input file {cut(name, 200)} differs from the "
                    "digest the campaign recorded (edited or damaged)",
                )
            if len(data) > max_bytes:
                raise r.error(key, f"{what} {path}: larger than {max_bytes} bytes ({limit})")
            try:
                text = data.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise r.error(key, f"{what} {path}: not UTF-8 text (byte {exc.start})") from None
        else:
            path = Path(written) if Path(written).is_absolute() else r.base_dir / written
            try:
                text = read_text_file(path, max_bytes=max_bytes, what=what, limit=limit)
            except YamlFileError as exc:
                raise r.error(key, f"{what} {cut(str(path), 200)}: {exc.reason}") from None
            data = text.encode("utf-8")  # the file's very bytes: it decoded as strict UTF-8
            digest = hashlib.sha256(data).hexdigest()
        self.files.append(
            InputFile(
                key=r.scope + key, name=name, sha256=digest, size_bytes=len(data), path=str(path)
            )
        )
        return path, text

    def csv_names(self, r: _Reader, written: str, key: str) -> tuple[Path, list[str]]:
        """The folder ``written`` names at ``key`` (for messages) and the names of its
        ``*.csv`` files relative to it, sorted."""
        folder = self.name_of(written, r.rel_dir)
        if self.copies is not None:
            names = sorted(
                posixpath.basename(n)
                for n in self.copies
                if posixpath.dirname(n) == folder and n.endswith(".csv")
            )
            return Path(folder), names
        path = Path(written) if Path(written).is_absolute() else r.base_dir / written
        if not path.is_dir():
            raise r.error(key, f"no such folder {str(path)!r} (expected a list or a folder)")
        return path, sorted(f.name for f in path.glob("*.csv"))


class InputSource(Protocol):
    """Copies of a scenario's input files (a campaign folder's ``inputs.zip``,
    :class:`dropsim.io.results.InputCopies`)."""

    @property
    def files(self) -> Sequence[InputFile]:
        """Every input file, in the order the scenario names them."""
        ...

    def read(self, f: InputFile) -> bytes:
        """The bytes of the copy of ``f``."""
        ...


class _Reader:
    """Typed access to the parsed YAML with errors that name the file and the dotted key.

    ``inputs`` reads and records the files the keys name; ``rel_dir`` is this file's folder
    relative to the scenario's (a vehicle file named by the scenario has its own) and
    ``scope`` the scenario key that led to it (``parafoil:``), for the records.
    """

    def __init__(
        self,
        display: str,
        base_dir: Path,
        inputs: _InputFiles | None = None,
        *,
        rel_dir: str = "",
        scope: str = "",
    ) -> None:
        self.display = display
        self.base_dir = base_dir
        self.inputs = inputs if inputs is not None else _InputFiles()
        self.rel_dir = rel_dir
        self.scope = scope

    def error(self, key: str, reason: str) -> ScenarioError:
        return ScenarioError(self.display, key, reason)

    def mapping(self, value: Any, key: str, *, optional: bool = False) -> dict[str, Any]:
        if value is None and optional:
            return {}
        if not isinstance(value, Mapping):
            raise self.error(key, f"expected a mapping of keys, got {_describe(value)}")
        for k in value:
            if not isinstance(k, str):
                raise self.error(key, f"expected text keys, got the key {_shown(k)}")
        return dict(value)

    def check_keys(
        self, node: Mapping[str, Any], key: str, allowed: Sequence[str], required: Sequence[str]
    ) -> None:
        for k in node:
            if k not in allowed:
                hint = difflib.get_close_matches(k, allowed, n=1) if len(k) <= 100 else []
                guess = f"; did you mean {hint[0]}?" if hint else ""
                raise self.error(
                    _join(key, cut(k)),
                    f"unknown key (expected one of: {', '.join(allowed)}){guess}",
                )
        for k in required:
            if k not in node:
                raise self.error(_join(key, k), "missing required key")

    def number(self, value: Any, key: str) -> float:
        """Every number of a file passes here: a finite int or float of magnitude 0 or
        within [MIN_MAGNITUDE, MAX_MAGNITUDE], checked before any arithmetic."""
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.error(key, f"expected a number, got {_describe(value)}")
        if isinstance(value, int) and abs(value) > MAX_MAGNITUDE:  # exact: no float overflow
            raise self.error(key, f"expected a magnitude <= {MAX_MAGNITUDE:g}, got {_shown(value)}")
        if not math.isfinite(value):
            raise self.error(key, f"expected a finite number, got {value!r}")
        if abs(value) > MAX_MAGNITUDE:
            raise self.error(key, f"expected a magnitude <= {MAX_MAGNITUDE:g}, got {value!r}")
        if value != 0 and abs(value) < MIN_MAGNITUDE and not _READING_OWN_TEXT.get():
            raise self.error(key, f"expected 0 or a magnitude >= {MIN_MAGNITUDE:g}, got {value!r}")
        return float(value)

    def integer(self, value: Any, key: str) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(key, f"expected an integer, got {_describe(value)}")
        if abs(value) > _MAX_INTEGER:
            raise self.error(
                key, f"expected an integer of magnitude <= 2**63 - 1, got {_shown(value)}"
            )
        return value

    def boolean(self, value: Any, key: str) -> bool:
        if not isinstance(value, bool):
            raise self.error(key, f"expected true or false, got {_describe(value)}")
        return value

    def string(self, value: Any, key: str) -> str:
        if not isinstance(value, str):
            raise self.error(key, f"expected a string, got {_describe(value)}")
        return value

    def choice(self, value: Any, key: str, options: Sequence[str]) -> str:
        if not isinstance(value, str) or value not in options:
            got = _shown(value) if isinstance(value, str) else _describe(value)
            raise self.error(key, f"expected one of: {', '.join(options)}; got {got}")
        return value

    def build(self, key: str, make: Callable[[], _T], fields: Mapping[str, str]) -> _T:
        """Call a dataclass constructor; a ``ValueError`` naming a field is re-raised with
        the field's dotted YAML key (``fields`` maps field names to keys)."""
        try:
            return make()
        except ValueError as exc:
            message = str(exc)
            head, sep, rest = message.partition(": ")
            if sep and head in fields:
                yaml_key = fields[head]
                note = ""
                if head.endswith(("_rad", "_radps")) and not yaml_key.endswith(head):
                    note = " (checked after conversion from degrees to radians)"
                raise self.error(yaml_key, rest + note) from None
            raise self.error(key, message) from None


# -- dataclass sections ---------------------------------------------------------------------------


def _yaml_name(field_name: str) -> tuple[str, float]:
    """YAML key of a dataclass field and the factor from the key's unit to the field's."""
    for si, yml in (("_radps", "_degps"), ("_rad", "_deg")):
        if field_name.endswith(si):
            return field_name[: -len(si)] + yml, _DEG
    return field_name, 1.0


# -- wind directions ------------------------------------------------------------------------------

#: Wind-direction fields of the dataclass sections (a direction the air moves towards, [rad])
#: and the stem of their YAML keys: the field is read from ``<stem>towards_deg`` or
#: ``<stem>from_deg`` (180 deg apart); ``<stem>heading_deg`` is refused with a hint.
_DIRECTION_FIELDS: Mapping[tuple[type, str], str] = {
    (RampWind, "towards_rad"): "",
}


def _direction_hint(stem: str) -> str:
    return (
        f"ambiguous wind direction: give {stem}towards_deg (the direction the air moves "
        f"towards, clockwise from north) or {stem}from_deg (meteorological, where it comes from)"
    )


def _towards_from(from_rad: float) -> float:
    """The direction towards [rad] of a meteorological direction from [rad]."""
    return float(wrap_angle(from_rad + math.pi))


def _direction_keys(cls: type, field_name: str) -> tuple[str, str] | None:
    stem = _DIRECTION_FIELDS.get((cls, field_name))
    if stem is None:
        return None
    return f"{stem}towards_deg", f"{stem}from_deg"


def _init_fields(cls: type) -> list[dataclasses.Field[Any]]:
    return [f for f in dataclasses.fields(cls) if f.init]


def _field_keys(cls: type, key: str) -> dict[str, str]:
    out = {}
    for f in _init_fields(cls):
        keys = _direction_keys(cls, f.name)
        out[f.name] = _join(key, keys[0] if keys else _yaml_name(f.name)[0])
    return out


def _section_keys(cls: type, extra: Sequence[str] = ()) -> list[str]:
    out = [*extra]
    for f in _init_fields(cls):
        keys = _direction_keys(cls, f.name)
        out.extend(keys if keys else (_yaml_name(f.name)[0],))
    return out


def _convert(r: _Reader, hint: Any, value: Any, key: str, factor: float) -> Any:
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
        return _dataclass_section(r, hint, value, key)
    raise TypeError(f"{key}: no YAML reading for a field of type {hint!r}")  # a dropsim bug


def _dataclass_values(
    r: _Reader,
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
    for f in _init_fields(cls):
        no_default = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        directions = _direction_keys(cls, f.name)
        if directions is not None:
            towards, from_ = directions
            stem = _DIRECTION_FIELDS[(cls, f.name)]
            if f"{stem}heading_deg" in node:
                raise r.error(_join(key, f"{stem}heading_deg"), _direction_hint(stem))
            if towards in node and from_ in node:
                raise r.error(_join(key, from_), f"give either {towards} or {from_}, not both")
            if require_all and no_default and towards not in node and from_ not in node:
                raise r.error(_join(key, towards), f"missing required key (or {from_})")
            by_key[towards] = (f.name, _DEG)
            by_key[from_] = (f.name, _DEG)
            from_keys.add(from_)
            continue
        name, factor = _yaml_name(f.name)
        by_key[name] = (f.name, factor)
        if require_all and no_default:
            required.append(name)
    r.check_keys(node, key, _section_keys(cls, extra), required)
    values: dict[str, Any] = {}
    for k, v in node.items():
        if k in extra:
            continue
        field_name, factor = by_key[k]
        value = _convert(r, hints[field_name], v, _join(key, k), factor)
        values[field_name] = _towards_from(value) if k in from_keys else value
    return values


def _dataclass_section(
    r: _Reader,
    cls: type[_T],
    node: Any,
    key: str,
    *,
    base: _T | None = None,
    extra: Sequence[str] = (),
) -> _T:
    mapping = r.mapping(node, key, optional=True)
    values = _dataclass_values(r, cls, mapping, key, extra=extra, require_all=base is None)
    if base is not None:
        complete: Any = base
        return r.build(key, lambda: dataclasses.replace(complete, **values), _field_keys(cls, key))
    return r.build(key, lambda: cls(**values), _field_keys(cls, key))


def _bundles_section(r: _Reader, node: Any, deployment: Deployment | None) -> Bundles:
    """``bundles: {count, interval_s}``: a stick needs the aircraft's speed (deployment)."""
    bundles = _dataclass_section(r, Bundles, node, "bundles")
    if deployment is None:
        raise r.error(
            "bundles",
            "a stick is released from an aircraft: give its speed and the canopies' opening "
            "(deployment: {aircraft_speed_mps, opening_time_s, altitude_loss_m})",
        )
    return bundles


# -- parafoil -------------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class VehicleFile:
    """A parafoil as read from a file or a scenario's ``parafoil`` section.

    Attributes
    ----------
    params : ParafoilParams
    base : str or None
        The named variant or file it builds on (``None``: complete on its own).
    inherited : tuple of str
        The required keys it takes from its base (YAML names).
    warnings : tuple of str
        One line each, ``<key>: <why it is probably wrong>``.
    """

    params: ParafoilParams
    base: str | None = None
    inherited: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()


_PARTS = ("payload", "canopy")
_INERTIA_KEYS = ("Ixx_kgm2", "Iyy_kgm2", "Izz_kgm2", "Ixz_kgm2")
#: The share a base's mass may move by before keeping its inertia earns a warning.
MASS_OVERRIDE_WARNING = 0.10


def _parafoil_variant(r: _Reader, name: Any, key: str) -> ParafoilParams:
    if isinstance(name, str) and name in PARAFOIL_VARIANTS:
        return PARAFOIL_VARIANTS[name]
    valid = ", ".join(sorted(PARAFOIL_VARIANTS))
    raise r.error(key, f"unknown parafoil variant {_shown(name)} (expected one of: {valid})")


def _part(r: _Reader, node: Any, key: str) -> MassPart:
    m = r.mapping(node, key)
    allowed = ("mass_kg", "x_m", "z_m", "box_m", *_INERTIA_KEYS)
    r.check_keys(m, key, allowed, ("mass_kg", "z_m"))
    values = {k: r.number(v, _join(key, k)) for k, v in m.items() if k != "box_m"}
    fields = {k: _join(key, k) for k in allowed}
    if "box_m" in m:
        if any(k in m for k in _INERTIA_KEYS):
            raise r.error(_join(key, "box_m"), "give either box_m or the inertia keys, not both")
        edges = m["box_m"]
        if not isinstance(edges, list) or len(edges) != 3:
            raise r.error(_join(key, "box_m"), f"expected [x, y, z] in m, got {_describe(edges)}")
        size = tuple(r.number(e, _join(key, "box_m")) for e in edges)
        return r.build(key, lambda: MassPart.box(size_m=size, **values), fields)
    return r.build(key, lambda: MassPart(**values), fields)


def _parts(r: _Reader, node: Any, key: str) -> tuple[float, float, float, Any]:
    m = r.mapping(node, key)
    r.check_keys(m, key, _PARTS, _PARTS)
    return combine_parts(tuple(_part(r, m[k], _join(key, k)) for k in _PARTS))


def _parafoil_mapping(
    r: _Reader, node: Mapping[str, Any], key: str, *, allow_file: bool
) -> VehicleFile:
    extra = ["base", "parts", "file"] if allow_file else ["name", "description", "base", "parts"]
    if not allow_file:
        extra.insert(0, "schema_version")
    if "variant" in node:
        raise r.error(
            _join(key, "variant"), "renamed: name the parameter set to start from with base:"
        )
    values = _dataclass_values(r, ParafoilParams, node, key, extra=extra, require_all=False)
    if "base" in node and "file" in node:
        raise r.error(_join(key, "file"), "give either base or file, not both")
    base: ParafoilParams | None = None
    base_name: str | None = None
    for k in ("base", "file"):
        if k in node:
            name = r.string(node[k], _join(key, k))
            if k == "base" and name in PARAFOIL_VARIANTS:
                base = PARAFOIL_VARIANTS[name]
            elif name.endswith((".yaml", ".yml")):
                base = _parafoil_file(r, name, _join(key, k)).params
            else:
                base = _parafoil_variant(r, name, _join(key, k))
            base_name = name
    for k in ("name", "description"):
        if k in node:
            r.string(node[k], _join(key, k))
    given = {_yaml_name(f)[0] for f in values}
    if "parts" in node:
        clash = [k for k in ("mass_kg", *_INERTIA_KEYS) if k in node]
        if clash:
            raise r.error(
                _join(key, clash[0]),
                "give the mass and inertia either as parts or as mass_kg and I.._kgm2, not both",
            )
        unplaced = [k for k in ("xBM_m", "zBM_m") if k not in node]
        if unplaced:
            raise r.error(
                _join(key, unplaced[0]),
                "missing: with parts every position is from the parts' reference point, so "
                "the apparent-mass centre must be given too",
            )
        mass, x_cg, z_cg, inertia = _parts(r, node["parts"], _join(key, "parts"))
        values.update(
            mass_kg=mass,
            Ixx_kgm2=float(inertia[0, 0]),
            Iyy_kgm2=float(inertia[1, 1]),
            Izz_kgm2=float(inertia[2, 2]),
            Ixz_kgm2=float(inertia[0, 2]),
        )
        for f in POSITION_FIELDS:  # from the reference point to the mass centre
            if f in values:
                values[f] -= x_cg if f.startswith("x") or "_x_" in f else z_cg
        given |= {"mass_kg", *_INERTIA_KEYS}
    required = [_yaml_name(f)[0] for f in REQUIRED_FIELDS]
    missing = [k for k in required if k not in given]
    if base is None and missing:
        raise r.error(
            key,
            f"missing required keys: {', '.join(missing)} (give them, or name a parameter set "
            "to start from, e.g. base: slegers2011)",
        )
    start = base if base is not None else ParafoilParams()
    params = r.build(
        key,
        lambda: dataclasses.replace(start, **values),
        _field_keys(ParafoilParams, key),
    )
    warnings = []
    if (
        base is not None
        and "mass_kg" in node
        and not any(k in node for k in _INERTIA_KEYS)
        and abs(params.mass_kg / base.mass_kg - 1.0) > MASS_OVERRIDE_WARNING
    ):
        change = params.mass_kg / base.mass_kg - 1.0
        warnings.append(
            f"{_join(key, 'mass_kg')}: {change:+.0%} from the base's {base.mass_kg:g} kg with "
            "the base's inertia kept (give Ixx_kgm2 .. Ixz_kgm2, or the mass as parts)"
        )
    return VehicleFile(
        params=params,
        base=base_name,
        inherited=tuple(missing) if base is not None else (),
        warnings=tuple(warnings),
    )


#: The vehicle files being read, outermost first: a ``base:`` naming one of them is a cycle.
_VEHICLES_BEING_READ: contextvars.ContextVar[tuple[str, ...]] = contextvars.ContextVar(
    "vehicles_being_read", default=()
)
#: Most vehicle files in one chain of ``base:`` references.
MAX_BASE_DEPTH = 16


def _parafoil_file(r: _Reader, rel: str, key: str) -> VehicleFile:
    """The parafoil file named at ``key``: a problem with the file as a whole (missing, not a
    regular file, too large, not YAML) is reported by the scenario at that key; a file that
    is its own base, directly or through others, is refused here."""
    path = Path(rel) if Path(rel).is_absolute() else r.base_dir / rel
    chain = _VEHICLES_BEING_READ.get()
    if os.path.realpath(path) in chain:
        files = [*chain[chain.index(os.path.realpath(path)) :], os.path.realpath(path)]
        loop = " -> ".join(cut(Path(f).name, 80) for f in files)
        what = "names itself" if len(files) == 2 else f"closes a cycle of bases ({loop})"
        raise r.error(
            key,
            f"{cut(str(path), 200)}: the vehicle {what}; a base must be a parameter set "
            "or another vehicle file",
        )
    if len(chain) >= MAX_BASE_DEPTH:
        raise r.error(key, f"more than {MAX_BASE_DEPTH} vehicle files in one chain of bases")
    path, text = r.inputs.read_text(
        r, rel, key, max_bytes=MAX_FILE_BYTES, what="parafoil file", limit=_YAML_LIMIT
    )
    name = r.inputs.name_of(rel, r.rel_dir)
    inner = _Reader(
        str(path),
        path.parent,
        r.inputs,
        rel_dir=posixpath.dirname(name),
        scope=f"{r.scope}{key}:",
    )
    try:
        return _vehicle(inner, text)
    except ScenarioError as exc:
        if exc.path != str(path) or (exc.key and not exc.key.startswith("line ")):
            raise  # a key inside the parafoil file: that file names it
        where = f" at {exc.key}" if exc.key else ""
        raise r.error(key, f"parafoil file {cut(str(path), 200)}{where}: {exc.reason}") from None


#: The bound of a YAML input file, as its messages name it.
_YAML_LIMIT = "dropsim.io.safe_yaml.MAX_FILE_BYTES"


def _vehicle(r: _Reader, text: str) -> VehicleFile:
    """A vehicle file's text read by ``r`` (whose display is the file)."""
    try:
        data = parse_yaml(text)
    except YamlFileError as exc:
        raise r.error(exc.where, exc.reason) from None
    top = r.mapping(data, "")
    _check_schema_version(r, top)
    token = _VEHICLES_BEING_READ.set((*_VEHICLES_BEING_READ.get(), os.path.realpath(r.display)))
    try:
        vehicle = _parafoil_mapping(r, top, "", allow_file=False)
    finally:
        _VEHICLES_BEING_READ.reset(token)
    _check_glides(r, vehicle.params, "")
    return vehicle


def _parafoil_section(r: _Reader, node: Any, key: str) -> VehicleFile:
    if node is None:
        return VehicleFile(PARAFOIL_VARIANTS["slegers2011"], base="slegers2011")
    if isinstance(node, str):
        if node in PARAFOIL_VARIANTS:
            return VehicleFile(PARAFOIL_VARIANTS[node], base=node)
        if node.endswith((".yaml", ".yml")):
            return _parafoil_file(r, node, key)
        valid = ", ".join(sorted(PARAFOIL_VARIANTS))
        raise r.error(
            key,
            f"unknown parafoil variant {_shown(node)} (expected one of: {valid}; "
            "or a file ending in .yaml)",
        )
    return _parafoil_mapping(r, r.mapping(node, key), key, allow_file=True)


def read_parafoil(path: str | Path) -> VehicleFile:
    """Read a vehicle (parafoil) file, with what it inherits and its warnings.

    The file holds ``schema_version: 1``, optionally ``name`` and ``description``, and
    either every required key (:data:`~dropsim.truth.parafoil.REQUIRED_FIELDS`, YAML names)
    or ``base:`` (a named parameter set or another vehicle file) whose values it takes for
    the keys it leaves out. ``parts: {payload: .., canopy: ..}`` may replace ``mass_kg`` and
    the inertia. Every key is listed in ``docs/reference/vehicle.md``.

    Raises
    ------
    ScenarioError
        Naming the file and key; also when the vehicle has no plausible, stable trim glide.
    """
    p = Path(path)
    r = _Reader(str(p), p.parent)
    try:
        text = read_text_file(p, what="YAML file")
    except YamlFileError as exc:
        raise r.error(exc.where, exc.reason) from None
    return _vehicle(r, text)


def _check_glides(r: _Reader, params: ParafoilParams, key: str) -> None:
    from dropsim.truth.dynamics import TrimError, trim

    try:
        trim(params)
    except TrimError as exc:
        raise r.error(key or "trim", str(exc)) from None


def load_parafoil(path: str | Path) -> ParafoilParams:
    """Read a parafoil file (see :func:`read_parafoil`).

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    ParafoilParams

    Raises
    ------
    ScenarioError
        Naming the file and key.
    """
    return read_parafoil(path).params


def parafoil_provenance(path: str | Path) -> VehicleFile:
    """The vehicle of a scenario file with its base, inherited keys and warnings."""
    p = Path(path)
    data, _ = _read_yaml(p)
    r = _Reader(str(p), p.parent)
    top = r.mapping(data, "")
    return _parafoil_section(r, top.get("parafoil"), "parafoil")


# -- guidance geometry from the vehicle ---------------------------------------------------------


def derive_guidance(
    parafoil: ParafoilParams,
    release_altitude_m: float,
    wind: RampWind | ProfileWind,
    assumed_towards_rad: float,
) -> DerivedPattern:
    """The pattern's values from the vehicle, the release and the forecast
    (:func:`dropsim.gnc.guidance.derived.derive_pattern`, docs/model/guidance.md).

    The forecast is the scenario's wind before any turn initiation point (a section 6 ramp
    is its W aloft), resolved along and across the assumed wind direction the target frame
    is laid on.

    Raises
    ------
    TrimError
        If the vehicle has no trim glide or no steady turn at the planned brake.
    """
    from dropsim.truth.dynamics import steady_turn, trim

    glide = trim(parafoil)
    alt, north, east = wind.arrays(None)
    c, s = math.cos(assumed_towards_rad), math.sin(assumed_towards_rad)
    vh = float(glide.Vh_mps)
    candidates = []
    for brake in TURN_BRAKE_FRACTIONS:
        derived = derive_pattern(
            Vh_mps=vh,
            Vv_mps=float(glide.Vv_mps),
            turn_radius_m=float(steady_turn(parafoil, brake).radius_m),
            release_altitude_m=release_altitude_m,
            altitude_m=alt,
            W_mps=-(north * c + east * s),  # eq. (2): negative when the air moves towards +x
            W_cross_mps=-north * s + east * c,
        )
        candidates.append(dataclasses.replace(derived, turn_brake=brake))
    return choose_pattern(candidates, vh, release_altitude_m)


# -- scenario sections ----------------------------------------------------------------------------


def _check_schema_version(r: _Reader, top: Mapping[str, Any]) -> None:
    if "schema_version" not in top:
        raise r.error(
            "schema_version",
            f"missing required key (expected schema_version: {SCHEMA_VERSION} at the top)",
        )
    version = top["schema_version"]
    if isinstance(version, bool) or version != SCHEMA_VERSION:
        raise r.error(
            "schema_version",
            f"unsupported version {_describe(version)} (this dropsim reads {SCHEMA_VERSION})",
        )


def _point(
    r: _Reader, node: Any, key: str, required: Sequence[str], optional: Sequence[str]
) -> dict[str, float]:
    m = r.mapping(node, key)
    r.check_keys(m, key, [*required, *optional], required)
    return {k: r.number(v, _join(key, k)) for k, v in m.items()}


@dataclasses.dataclass(frozen=True)
class _Placement:
    site: Site | None
    ground_elevation_m: float | None
    target_north_m: float
    target_east_m: float
    release_north_m: float
    release_east_m: float
    release_altitude_m: float
    release_heading_rad: float


def _site_section(r: _Reader, node: Any, key: str) -> Site:
    m = r.mapping(node, key)
    names = ("latitude_deg", "longitude_deg", "elevation_m")
    r.check_keys(m, key, names, names)
    v = {k: r.number(m[k], _join(key, k)) for k in names}
    return r.build(
        key,
        lambda: Site.from_degrees(v["latitude_deg"], v["longitude_deg"], v["elevation_m"]),
        {"latitude": _join(key, "latitude_deg"), "longitude": _join(key, "longitude_deg"),
         "elevation": _join(key, "elevation_m")},
    )  # fmt: skip


def _horizontal(
    r: _Reader, m: Mapping[str, Any], key: str, site: Site | None, height_m: float
) -> tuple[float, float] | None:
    """North/east from ``north_m``/``east_m`` or ``latitude_deg``/``longitude_deg`` (with a
    site); ``None`` when neither pair is given."""
    has_ne = "north_m" in m or "east_m" in m
    has_ll = "latitude_deg" in m or "longitude_deg" in m
    if has_ne and has_ll:
        raise r.error(key, "give either north_m/east_m or latitude_deg/longitude_deg, not both")
    if has_ne:
        for k in ("north_m", "east_m"):
            if k not in m:
                raise r.error(_join(key, k), "missing required key")
        return r.number(m["north_m"], _join(key, "north_m")), r.number(
            m["east_m"], _join(key, "east_m")
        )
    if has_ll:
        for k in ("latitude_deg", "longitude_deg"):
            if k not in m:
                raise r.error(_join(key, k), "missing required key")
        if site is None:
            raise r.error(
                _join(key, "latitude_deg"),
                "a geodetic position needs a site (site: latitude_deg, longitude_deg, elevation_m)",
            )
        lat = r.number(m["latitude_deg"], _join(key, "latitude_deg"))
        lon = r.number(m["longitude_deg"], _join(key, "longitude_deg"))
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise r.error(
                key,
                f"expected latitude -90 to 90 and longitude -180 to 180 deg, got {lat!r}, {lon!r}",
            )
        n, e, _ = geodetic_to_ned(math.radians(lat), math.radians(lon), height_m, site)
        if math.hypot(float(n), float(e)) > MAX_SITE_DISTANCE_M:
            raise r.error(
                key,
                f"{math.hypot(float(n), float(e)) / 1000:.1f} km from the site (expected within "
                f"{MAX_SITE_DISTANCE_M / 1000:g} km: the frame is a flat-Earth NED at the site)",
            )
        return float(n), float(e)
    return None


#: Farthest a geodetic target or release may lie from the site [m].
MAX_SITE_DISTANCE_M = 50_000.0


def _placement(r: _Reader, top: Mapping[str, Any]) -> _Placement:
    """Site, target and release: NED offsets (the paper's), geodetic positions about a
    site, or the release as a bearing and range from the target; altitudes above the
    ground (``altitude_m`` = ``altitude_agl_m``) or above sea level."""
    site = _site_section(r, top["site"], "site") if "site" in top else None
    tm = r.mapping(top["target"], "target")
    r.check_keys(
        tm, "target", ("north_m", "east_m", "latitude_deg", "longitude_deg", "elevation_m"), ()
    )
    elevation: float | None = site.height_m if site is not None else None
    if "elevation_m" in tm:
        elevation = r.number(tm["elevation_m"], "target.elevation_m")
        if not -500.0 <= elevation <= 9000.0:
            raise r.error("target.elevation_m", f"expected -500 to 9000 m, got {elevation!r}")
    height = elevation if elevation is not None else 0.0
    target = _horizontal(r, tm, "target", site, height)
    if target is None:
        raise r.error("target.north_m", "missing required key (or latitude_deg/longitude_deg)")
    rm = r.mapping(top["release"], "release")
    r.check_keys(
        rm,
        "release",
        ("north_m", "east_m", "latitude_deg", "longitude_deg", "bearing_deg", "range_m",
         "altitude_m", "altitude_agl_m", "altitude_msl_m", "heading_deg"),
        (),
    )  # fmt: skip
    alt_keys = [k for k in ("altitude_m", "altitude_agl_m", "altitude_msl_m") if k in rm]
    if not alt_keys:
        raise r.error(
            "release.altitude_m",
            "missing required key (altitude_m or altitude_agl_m above the target's ground, "
            "or altitude_msl_m above sea level)",
        )
    if len(alt_keys) > 1:
        raise r.error(
            _join("release", alt_keys[1]), f"give only one release altitude ({alt_keys[0]} given)"
        )
    altitude = r.number(rm[alt_keys[0]], _join("release", alt_keys[0]))
    if alt_keys[0] == "altitude_msl_m":
        if elevation is None:
            raise r.error(
                "release.altitude_msl_m",
                "an altitude above sea level needs the ground's elevation (site or "
                "target.elevation_m)",
            )
        altitude -= elevation
    if not altitude > 0.0:
        raise r.error(
            _join("release", alt_keys[0]),
            "expected > 0 m above the target's ground level (release below ground), "
            f"got {altitude!r} m above it",
        )
    polar = "bearing_deg" in rm or "range_m" in rm
    release = _horizontal(r, rm, "release", site, height + altitude)
    if polar:
        if release is not None:
            raise r.error("release.bearing_deg", "give a position or bearing_deg/range_m, not both")
        for k in ("bearing_deg", "range_m"):
            if k not in rm:
                raise r.error(_join("release", k), "missing required key")
        bearing = r.number(rm["bearing_deg"], "release.bearing_deg") * _DEG
        rng = r.number(rm["range_m"], "release.range_m")
        if not 0.0 <= rng <= MAX_SITE_DISTANCE_M:
            raise r.error(
                "release.range_m", f"expected 0 to {MAX_SITE_DISTANCE_M:g} m, got {rng!r}"
            )
        release = (target[0] + rng * math.cos(bearing), target[1] + rng * math.sin(bearing))
    if release is None:
        raise r.error(
            "release.north_m",
            "missing required key (or latitude_deg/longitude_deg, or bearing_deg/range_m)",
        )
    return _Placement(
        site=site,
        ground_elevation_m=elevation,
        target_north_m=target[0],
        target_east_m=target[1],
        release_north_m=release[0],
        release_east_m=release[1],
        release_altitude_m=altitude,
        release_heading_rad=r.number(rm.get("heading_deg", 0.0), "release.heading_deg") * _DEG,
    )


def _atmosphere_section(
    r: _Reader, node: Any, key: str, ground_elevation_m: float | None, release_altitude_m: float
) -> Atmosphere:
    m = r.mapping(node, key)
    if "model" not in m:
        raise r.error(_join(key, "model"), "missing required key (one of: constant, isa, profile)")
    model = r.choice(m["model"], _join(key, "model"), ("constant", "isa", "profile"))
    if model == "constant":
        r.check_keys(m, key, ("model", "density_kgpm3"), ("density_kgpm3",))
        rho = r.number(m["density_kgpm3"], _join(key, "density_kgpm3"))
        return r.build(key, lambda: Atmosphere(model="constant", density_kgpm3=rho),
                       {"density_kgpm3": _join(key, "density_kgpm3")})  # fmt: skip
    if model == "profile":
        r.check_keys(m, key, ("model", "table", "file"), ())
        if ("table" in m) == ("file" in m):
            raise r.error(
                key, "expected exactly one of table (inline rows) or file (a CSV sounding)"
            )
        if "table" in m:
            where, label = _join(key, "table"), ""
            alt, rho_rows = _density_table(r, m["table"], where)
        else:
            where, label = _join(key, "file"), f"{_shown(m['file'])}: "
            alt, rho_rows = _density_sounding(r, m["file"], where, ground_elevation_m)
        if alt[0] > 0.0:
            raise r.error(
                where,
                f"{label}the profile starts {alt[0]:g} m above the ground (expected a row at or "
                "below the ground)",
            )
        if alt[-1] < release_altitude_m:
            raise r.error(
                where,
                f"{label}the profile stops at {alt[-1]:g} m above the ground, below the release at "
                f"{release_altitude_m:g} m (expected it to cover the release altitude)",
            )
        if alt[0] < 0.0:  # rows below the ground: one row at the ground, interpolated
            rho0 = float(np.interp(0.0, alt, rho_rows))
            keep = [i for i, a in enumerate(alt) if a > 0.0]
            alt = [0.0, *(alt[i] for i in keep)]
            rho_rows = [rho0, *(rho_rows[i] for i in keep)]
        return r.build(
            key,
            lambda: Atmosphere(
                model="profile",
                profile_altitude_m=tuple(alt),
                profile_density_kgpm3=tuple(rho_rows),
            ),
            {"profile_density_kgpm3": where, "profile_altitude_m": where},
        )
    r.check_keys(m, key, ("model", "temperature_offset_K"), ())
    dt = r.number(m.get("temperature_offset_K", 0.0), _join(key, "temperature_offset_K"))
    return r.build(key, lambda: Atmosphere(model="isa", temperature_offset_K=dt),
                   {"temperature_offset_K": _join(key, "temperature_offset_K")})  # fmt: skip


def _density_table(r: _Reader, node: Any, key: str) -> tuple[list[float], list[float]]:
    """Inline density rows: ``altitude_m`` (above the ground) with either ``density_kgpm3``
    or ``temperature_K`` and ``pressure_Pa``."""
    if not isinstance(node, list) or not node:
        raise r.error(
            key,
            "expected a non-empty list of rows {altitude_m, density_kgpm3} or "
            f"{{altitude_m, temperature_K, pressure_Pa}}, got {_describe(node)}",
        )
    alt: list[float] = []
    rho: list[float] = []
    for i, row in enumerate(node):
        rk = f"{key}[{i}]"
        given = r.mapping(row, rk)
        if "density_kgpm3" in given:
            values = _point(r, row, rk, ("altitude_m", "density_kgpm3"), ())
            density = values["density_kgpm3"]
        else:
            values = _point(r, row, rk, ("altitude_m", "temperature_K", "pressure_Pa"), ())
            density = _density_of(r, rk, values["temperature_K"], values["pressure_Pa"])
        if alt and not values["altitude_m"] > alt[-1]:
            raise r.error(
                f"{rk}.altitude_m",
                "expected strictly increasing altitudes, got "
                f"{values['altitude_m']!r} after {alt[-1]!r}",
            )
        alt.append(values["altitude_m"])
        rho.append(_checked_density(r, rk, density))
    return alt, rho


#: Accepted temperature [K] and pressure [Pa] of a sounding row (about -100 to +60 C; the
#: pressure at 30 km to above a deep valley's).
_SOUNDING_T_RANGE_K = (170.0, 335.0)
_SOUNDING_P_RANGE_PA = (1_000.0, 110_000.0)


def _density_of(r: _Reader, where: str, temperature_K: float, pressure_Pa: float) -> float:
    lo, hi = _SOUNDING_T_RANGE_K
    if not lo <= temperature_K <= hi:
        raise r.error(
            where, f"temperature {temperature_K:g} K not physical (expected {lo:g} to {hi:g} K)"
        )
    plo, phi = _SOUNDING_P_RANGE_PA
    if not plo <= pressure_Pa <= phi:
        raise r.error(
            where, f"pressure {pressure_Pa:g} Pa not physical (expected {plo:g} to {phi:g} Pa)"
        )
    return float(density_from_temperature_pressure_kgpm3(temperature_K, pressure_Pa))


def _checked_density(r: _Reader, where: str, density: float) -> float:
    lo, hi = PROFILE_DENSITY_RANGE_KGPM3
    if not lo <= density <= hi:
        raise r.error(
            where, f"density {density:g} kg/m^3 not physical (expected {lo:g} to {hi:g} kg/m^3)"
        )
    return density


def _density_sounding(
    r: _Reader, node: Any, key: str, ground_elevation_m: float | None
) -> tuple[list[float], list[float]]:
    """The density of a CSV sounding: its altitude column with ``density_kgpm3`` or with a
    temperature (``temperature_K``/``temperature_C``) and a pressure (``pressure_Pa``/
    ``pressure_hPa``) column, by the ideal-gas law of dry air. Wind columns are ignored."""
    expected = (
        f"a header with one of {', '.join(_SOUNDING_ALTITUDES)} and either density_kgpm3 or "
        f"one of {', '.join(_SOUNDING_TEMPERATURES)} and one of {', '.join(_SOUNDING_PRESSURES)}"
    )
    known = (*_SOUNDING_ALTITUDES, *_SOUNDING_SPEEDS, "from_deg", *_SOUNDING_THERMO)
    csv = _read_csv(r, node, key, known, expected)
    alt = _csv_altitudes_agl(r, csv, key, ground_elevation_m, expected)
    t_col = csv.column(tuple(_SOUNDING_TEMPERATURES))
    p_col = csv.column(tuple(_SOUNDING_PRESSURES))
    has_rho = _SOUNDING_DENSITY in csv.header
    if has_rho == (t_col is not None and p_col is not None) or (has_rho and (t_col or p_col)):
        raise r.error(
            key,
            f"{csv.path}: line {csv.header_line}: no density, or more than one way to it "
            f"(expected {expected})",
        )
    rho: list[float] = []
    for lineno, values in csv.rows:
        where = f"{key} ({csv.path}: line {lineno})"
        if has_rho:
            density = values[csv.header.index(_SOUNDING_DENSITY)]
        else:
            assert t_col is not None and p_col is not None
            a, b = _SOUNDING_TEMPERATURES[t_col]
            t_k = values[csv.header.index(t_col)] * a + b
            p_pa = values[csv.header.index(p_col)] * _SOUNDING_PRESSURES[p_col]
            density = _density_of(r, where, t_k, p_pa)
        rho.append(_checked_density(r, where, density))
    return alt, rho


def _sensor_preset(r: _Reader, name: Any, key: str) -> SensorErrors:
    preset = r.choice(name, key, _SENSOR_PRESETS)
    return SensorErrors() if preset == "table1" else SensorErrors.none()


def _sensors_section(r: _Reader, node: Any, key: str) -> SensorErrors:
    if node is None:
        return SensorErrors()
    if isinstance(node, str):
        return _sensor_preset(r, node, key)
    m = r.mapping(node, key)
    base = SensorErrors()
    if "preset" in m:
        base = _sensor_preset(r, m["preset"], _join(key, "preset"))
    return _dataclass_section(r, SensorErrors, m, key, base=base, extra=("preset",))


def _control_section(r: _Reader, node: Any, key: str) -> tuple[MpcSettings, str]:
    m = r.mapping(node, key, optional=True)
    model = "plant"
    if "model" in m:
        model = r.choice(m["model"], _join(key, "model"), ("plant", "paper_eq35"))
    return _dataclass_section(r, MpcSettings, m, key, extra=("model",)), model


def _profile_table(r: _Reader, node: Any, key: str) -> ProfileWind:
    if not isinstance(node, list) or not node:
        raise r.error(
            key,
            f"expected a non-empty list of rows {{{', '.join(_PROFILE_COLUMNS)}}}, "
            f"got {_describe(node)}",
        )
    alt: list[float] = []
    speed: list[float] = []
    from_rad: list[float] = []
    for i, row in enumerate(node):
        rk = f"{key}[{i}]"
        values = _point(r, row, rk, _PROFILE_COLUMNS, ())
        if values["altitude_m"] < 0.0:
            raise r.error(
                f"{rk}.altitude_m",
                f"expected an altitude >= 0 m above ground, got {values['altitude_m']!r}",
            )
        if alt and not values["altitude_m"] > alt[-1]:
            raise r.error(
                f"{rk}.altitude_m",
                "expected strictly increasing altitudes, got "
                f"{values['altitude_m']!r} after {alt[-1]!r}",
            )
        if values["speed_mps"] < 0.0:
            raise r.error(f"{rk}.speed_mps", f"expected >= 0 m/s, got {values['speed_mps']!r}")
        alt.append(values["altitude_m"])
        speed.append(values["speed_mps"])
        from_rad.append(values["from_deg"] * _DEG)
    return r.build(
        key,
        lambda: ProfileWind(
            altitude_m=np.array(alt),
            speed_mps=np.array(speed),
            from_direction_rad=np.array(from_rad),
        ),
        {},
    )


#: Header spellings of a sounding file's columns: factor to SI and whether above sea level.
_SOUNDING_ALTITUDES: Mapping[str, tuple[float, bool]] = {
    "altitude_agl_m": (1.0, False),
    "altitude_msl_m": (1.0, True),
    "altitude_agl_ft": (0.3048, False),
    "altitude_msl_ft": (0.3048, True),
}
_SOUNDING_SPEEDS: Mapping[str, float] = {
    "speed_mps": 1.0,
    "speed_kt": 1852.0 / 3600.0,
    "speed_kmh": 1.0 / 3.6,
}
#: Largest wind speed of a sounding row accepted [m/s] (about 190 kt, a jet-stream core).
MAX_SOUNDING_SPEED_MPS = 100.0
#: Largest sounding file read [bytes].
MAX_SOUNDING_BYTES = 1_000_000


#: Temperature and pressure columns of a sounding (the atmosphere's ``profile``): to SI.
_SOUNDING_TEMPERATURES: Mapping[str, tuple[float, float]] = {  # K = value * a + b
    "temperature_K": (1.0, 0.0),
    "temperature_C": (1.0, 273.15),
}
_SOUNDING_PRESSURES: Mapping[str, float] = {"pressure_Pa": 1.0, "pressure_hPa": 100.0}
_SOUNDING_DENSITY = "density_kgpm3"
_SOUNDING_THERMO = (*_SOUNDING_TEMPERATURES, *_SOUNDING_PRESSURES, _SOUNDING_DENSITY)


def _not_a_regular_file(path: Path) -> str:
    """What ``path`` is when it is not a regular file (after symlinks), or ''."""
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        return "no such file" if not path.is_symlink() else "a broken symbolic link"
    except OSError as exc:
        return f"cannot be read ({exc.strerror or exc})"
    if stat.S_ISREG(mode):
        return ""
    kinds = (
        (stat.S_ISDIR, "a folder"),
        (stat.S_ISCHR, "a character device"),
        (stat.S_ISBLK, "a block device"),
        (stat.S_ISFIFO, "a named pipe"),
        (stat.S_ISSOCK, "a socket"),
    )
    kind = next((word for test, word in kinds if test(mode)), "not a regular file")
    link = f" (a symbolic link to {cut(os.path.realpath(path), 120)})" if path.is_symlink() else ""
    return f"{kind}{link}, not a file"


@dataclasses.dataclass(frozen=True)
class _Csv:
    """A sounding file's numeric rows: ``rows`` are ``(line number, values)``."""

    path: Path
    header_line: int
    header: list[str]
    rows: list[tuple[int, list[float]]]

    def column(self, names: Sequence[str]) -> str | None:
        """The one header column among ``names`` (``None`` if none)."""
        found = [h for h in self.header if h in names]
        return found[0] if len(found) == 1 else None


def _read_csv(r: _Reader, node: Any, key: str, known: Sequence[str], expected: str) -> _Csv:
    """The numeric table of a sounding file: ``#`` comment lines, a header of ``known``
    columns (each at most once), then one row of finite numbers per line."""
    name = r.string(node, key)
    if r.inputs.copies is None:
        path = Path(name) if Path(name).is_absolute() else r.base_dir / name
        not_a_file = _not_a_regular_file(path)
        if not_a_file:
            raise r.error(key, f"sounding file {str(path)!r}: {not_a_file} (expected a CSV file)")
    path, text = r.inputs.read_text(
        r,
        name,
        key,
        max_bytes=MAX_SOUNDING_BYTES,
        what="sounding file",
        limit="dropsim.io.scenario_yaml.MAX_SOUNDING_BYTES",
    )
    # A byte-order mark (as spreadsheet programs write) is not part of the header.
    text = text.removeprefix("\ufeff")
    lines = [
        (i + 1, ln.strip())
        for i, ln in enumerate(text.splitlines())
        if ln.strip() and not ln.lstrip().startswith("#")
    ]
    if not lines:
        raise r.error(key, f"{path}: empty sounding (expected a header and rows)")
    header = [h.strip() for h in lines[0][1].split(",")]
    unknown = [h for h in header if h not in known]
    if unknown or len(set(header)) != len(header):
        what = f"unknown column {_shown(unknown[0])}" if unknown else "repeated columns"
        raise r.error(key, f"{path}: line {lines[0][0]}: {what} (expected {expected})")
    rows: list[tuple[int, list[float]]] = []
    for lineno, ln in lines[1:]:
        cells = [c.strip() for c in ln.split(",")]
        if len(cells) != len(header):
            raise r.error(
                key, f"{path}: line {lineno}: expected {len(header)} values, got {len(cells)}"
            )
        try:
            values = [float(c) for c in cells]
        except ValueError:
            shown = _shown(ln)
            raise r.error(key, f"{path}: line {lineno}: expected numbers, got {shown}") from None
        if not all(math.isfinite(v) for v in values):
            raise r.error(key, f"{path}: line {lineno}: expected finite numbers, got {_shown(ln)}")
        rows.append((lineno, values))
    if not rows:
        raise r.error(key, f"{path}: no rows after the header")
    return _Csv(path, lines[0][0], header, rows)


def _csv_altitudes_agl(
    r: _Reader, csv: _Csv, key: str, ground_elevation_m: float | None, expected: str
) -> list[float]:
    """The altitude column of a sounding, above the ground [m], strictly increasing."""
    col = csv.column(tuple(_SOUNDING_ALTITUDES))
    if col is None:
        raise r.error(
            key,
            f"{csv.path}: line {csv.header_line}: missing or repeated columns "
            f"(expected {expected})",
        )
    factor, msl = _SOUNDING_ALTITUDES[col]
    if msl and ground_elevation_m is None:
        raise r.error(
            key,
            f"{csv.path}: altitudes above sea level need the ground's elevation "
            "(give site.elevation_m or target.elevation_m, or use altitude_agl_m)",
        )
    offset = ground_elevation_m if msl and ground_elevation_m is not None else 0.0
    i = csv.header.index(col)
    alt: list[float] = []
    for lineno, values in csv.rows:
        a = values[i] * factor - offset
        if alt and not a > alt[-1]:
            word = "duplicate" if a == alt[-1] else "unsorted"
            raise r.error(
                key,
                f"{csv.path}: line {lineno}: {word} altitude {values[i]!r} (expected strictly "
                "increasing altitudes)",
            )
        alt.append(a)
    return alt


def _sounding_file(
    r: _Reader, node: Any, key: str, ground_elevation_m: float | None
) -> ProfileWind:
    """A sounding from a CSV file: ``#`` comment lines, a header naming an altitude column
    (``altitude_agl_m``/``altitude_msl_m``, or ``_ft``), a speed column (``speed_mps``,
    ``speed_kt`` or ``speed_kmh``) and ``from_deg`` (meteorological, clockwise from
    north), one row per level, strictly increasing altitude. Temperature, pressure and
    density columns (the atmosphere's) may be present; the wind does not read them."""
    expected = (
        f"a header with one of {', '.join(_SOUNDING_ALTITUDES)}, one of "
        f"{', '.join(_SOUNDING_SPEEDS)} and from_deg"
    )
    known = (*_SOUNDING_ALTITUDES, *_SOUNDING_SPEEDS, "from_deg", *_SOUNDING_THERMO)
    csv = _read_csv(r, node, key, known, expected)
    path = csv.path
    alt = _csv_altitudes_agl(r, csv, key, ground_elevation_m, expected)
    speed_col = csv.column(tuple(_SOUNDING_SPEEDS))
    if speed_col is None or "from_deg" not in csv.header:
        raise r.error(
            key,
            f"{path}: line {csv.header_line}: missing or repeated columns (expected {expected})",
        )
    i_speed, i_dir = csv.header.index(speed_col), csv.header.index("from_deg")
    speed: list[float] = []
    from_rad: list[float] = []
    for lineno, values in csv.rows:
        v = values[i_speed] * _SOUNDING_SPEEDS[speed_col]
        d = values[i_dir]
        if not 0.0 <= v <= MAX_SOUNDING_SPEED_MPS:
            raise r.error(
                key,
                f"{path}: line {lineno}: speed {values[i_speed]!r} not physical (expected 0 to "
                f"{MAX_SOUNDING_SPEED_MPS:g} m/s)",
            )
        if not 0.0 <= d <= 360.0:
            raise r.error(
                key, f"{path}: line {lineno}: from_deg {d!r} (expected 0 to 360 deg, from north)"
            )
        speed.append(v)
        from_rad.append(d * _DEG)
    wind = ProfileWind(
        altitude_m=np.array(alt), speed_mps=np.array(speed), from_direction_rad=np.array(from_rad)
    )
    if alt[0] < 0.0 and alt[-1] > 0.0:
        # Rows below the ground (a sounding from a lower station): replaced by one row at
        # the ground, interpolated in components like every other altitude.
        tab, tn, te = wind.arrays(None)
        n0, e0 = float(np.interp(0.0, tab, tn)), float(np.interp(0.0, tab, te))
        above = wind.altitude_m > 0.0
        wind = ProfileWind(
            altitude_m=np.concatenate(([0.0], wind.altitude_m[above])),
            speed_mps=np.concatenate(([math.hypot(n0, e0)], wind.speed_mps[above])),
            from_direction_rad=np.concatenate(
                ([math.atan2(-e0, -n0) % (2.0 * math.pi)], wind.from_direction_rad[above])
            ),
        )
    return wind


def _check_covers(r: _Reader, wind: ProfileWind, key: str, release_altitude_m: float) -> None:
    """A profile must reach the release altitude (and start at or below the ground)."""
    top = float(wind.altitude_m[-1])
    if top < release_altitude_m:
        raise r.error(
            key,
            f"the profile stops at {top:g} m above the ground, below the release at "
            f"{release_altitude_m:g} m (expected it to cover the release altitude)",
        )
    if float(wind.altitude_m[0]) > 0.0:
        raise r.error(
            key,
            f"the profile starts at {float(wind.altitude_m[0]):g} m above the ground "
            "(expected a row at or below the ground)",
        )


def _profile_source(
    r: _Reader, m: Mapping[str, Any], key: str, ground_elevation_m: float | None
) -> ProfileWind:
    """``table: [...]`` or ``file: sounding.csv`` (exactly one)."""
    if ("table" in m) == ("file" in m):
        raise r.error(key, "expected exactly one of table (inline rows) or file (a CSV sounding)")
    if "table" in m:
        return _profile_table(r, m["table"], _join(key, "table"))
    return _sounding_file(r, m["file"], _join(key, "file"), ground_elevation_m)


def ensemble_mean(members: Sequence[ProfileWind]) -> ProfileWind:
    """The component mean of profiles on the union of their altitudes (the forecast the
    flight software is told when each drop flies one member)."""
    arrays = [w.arrays(None) for w in members]
    grid = np.unique(np.concatenate([a[0] for a in arrays]))
    north = np.mean([np.interp(grid, a, n) for a, n, _ in arrays], axis=0)
    east = np.mean([np.interp(grid, a, e) for a, _, e in arrays], axis=0)
    return ProfileWind(
        altitude_m=grid,
        speed_mps=np.hypot(north, east),
        from_direction_rad=np.arctan2(-east, -north),
    )


def _ensemble_members(
    r: _Reader, node: Any, key: str, ground_elevation_m: float | None
) -> tuple[ProfileWind, ...]:
    """``members``: a list of files or ``{table: [...]}`` mappings, or a folder of CSV files."""
    if isinstance(node, str):
        folder, names = r.inputs.csv_names(r, node, key)
        if r.inputs.copies is None:
            for n in names:  # a member is a sounding file: anything else named *.csv is refused
                not_a_file = _not_a_regular_file(folder / n)
                if not_a_file:
                    raise r.error(
                        key, f"{folder / n}: {not_a_file} (every *.csv of the folder is a member)"
                    )
        if len(names) < 2:
            raise r.error(
                key,
                f"{folder}: an ensemble needs at least 2 members, found {len(names)} CSV "
                f"sounding{'' if len(names) == 1 else 's'}",
            )
        return tuple(
            _sounding_file(r, posixpath.join(node, n), key, ground_elevation_m) for n in names
        )
    if not isinstance(node, list):
        raise r.error(
            key,
            f"expected a list of members (files or {{table: [...]}}) or a folder, got "
            f"{_describe(node)}",
        )
    if len(node) < 2:
        raise r.error(
            key,
            f"an ensemble needs at least 2 members, got {len(node)} (for one profile use "
            "wind: {model: profile, ...})",
        )
    out = []
    for i, item in enumerate(node):
        ik = f"{key}[{i}]"
        if isinstance(item, str):
            out.append(_sounding_file(r, item, ik, ground_elevation_m))
        elif isinstance(item, list):
            raise r.error(
                ik,
                "expected a member (a sounding file or {table: [...]}), got a list: members "
                "are not nested",
            )
        else:
            mm = r.mapping(item, ik)
            r.check_keys(mm, ik, ("table", "file"), ())
            out.append(_profile_source(r, mm, ik, ground_elevation_m))
    return tuple(out)


def _gusts_section(r: _Reader, node: Any, key: str) -> DrydenGusts | None:
    """``gusts: none`` or ``{model: dryden, intensity: light|moderate|severe|surface_wind}``
    or ``{model: dryden, w20_mps: 7.7}`` (with an optional ``altitude_step_m``)."""
    if node == "none":
        return None
    if not isinstance(node, Mapping):
        raise r.error(
            key, f"expected none or a mapping {{model: dryden, ...}}, got {_describe(node)}"
        )
    m = r.mapping(node, key)
    r.check_keys(m, key, ("model", "intensity", "w20_mps", "altitude_step_m"), ("model",))
    r.choice(m["model"], _join(key, "model"), _GUST_MODELS)
    if ("intensity" in m) == ("w20_mps" in m):
        raise r.error(key, "expected exactly one of intensity or w20_mps")
    w20: float | None
    if "intensity" in m:
        levels = (*DRYDEN_INTENSITIES_W20_MPS, "surface_wind")
        level = r.choice(m["intensity"], _join(key, "intensity"), levels)
        w20 = DRYDEN_INTENSITIES_W20_MPS.get(level)  # surface_wind: None, the drop's own
    else:
        w20 = r.number(m["w20_mps"], _join(key, "w20_mps"))
    extra: dict[str, float] = {}
    if "altitude_step_m" in m:
        extra["altitude_step_m"] = r.number(m["altitude_step_m"], _join(key, "altitude_step_m"))
    return r.build(
        key,
        lambda: DrydenGusts(w20_mps=w20, **extra),
        {name: _join(key, name) for name in ("w20_mps", "altitude_step_m")},
    )


def _wind_section(
    r: _Reader,
    node: Any,
    key: str,
    ground_elevation_m: float | None = None,
    release_altitude_m: float | None = None,
) -> tuple[RampWind | ProfileWind, DrydenGusts | None, tuple[ProfileWind, ...]]:
    m = r.mapping(node, key)
    if "model" not in m:
        raise r.error(
            _join(key, "model"), f"missing required key (one of: {', '.join(_WIND_MODELS)})"
        )
    model = r.choice(m["model"], _join(key, "model"), _WIND_MODELS)
    gusts = _gusts_section(r, m["gusts"], _join(key, "gusts")) if "gusts" in m else None
    if model == "ramp":
        return _dataclass_section(r, RampWind, m, key, extra=("model", "gusts")), gusts, ()
    if model == "ensemble":
        r.check_keys(m, key, ("model", "members", "gusts"), ("members",))
        mkey = _join(key, "members")
        members = _ensemble_members(r, m["members"], mkey, ground_elevation_m)
        return ensemble_mean(members), gusts, members
    r.check_keys(m, key, ("model", "table", "file", "gusts"), ())
    wind = _profile_source(r, m, key, ground_elevation_m)
    return wind, gusts, ()


@dataclasses.dataclass(frozen=True)
class _Prior:
    wind_ned_mps: tuple[float, float] | None = None
    wind_from_truth: bool = False
    wind_from_forecast: bool = True
    airspeed_h_mps: float | None = None
    sink_rate_mps: float | None = None


#: The spellings of ``prior.wind`` other than a mapping.
_PRIOR_WINDS = ("forecast", "calm", "true_wind")


def _direction_value(r: _Reader, m: Mapping[str, Any], key: str, stem: str = "") -> float:
    """A direction towards [rad] from ``<stem>towards_deg`` or ``<stem>from_deg`` of ``m``
    (exactly one of them; ``<stem>heading_deg`` refused with a hint)."""
    towards, from_ = f"{stem}towards_deg", f"{stem}from_deg"
    if f"{stem}heading_deg" in m:
        raise r.error(_join(key, f"{stem}heading_deg"), _direction_hint(stem))
    if towards in m and from_ in m:
        raise r.error(_join(key, from_), f"give either {towards} or {from_}, not both")
    if towards in m:
        return r.number(m[towards], _join(key, towards)) * _DEG
    if from_ in m:
        return _towards_from(r.number(m[from_], _join(key, from_)) * _DEG)
    raise r.error(_join(key, towards), f"missing required key (or {from_})")


def _prior_section(r: _Reader, node: Any, key: str) -> _Prior:
    m = r.mapping(node, key, optional=True)
    r.check_keys(m, key, ("wind", "airspeed_h_mps", "sink_rate_mps"), ())
    speeds: dict[str, float | None] = {}
    for k in ("airspeed_h_mps", "sink_rate_mps"):
        v = m.get(k)
        if v is not None:
            v = r.number(v, _join(key, k))
            if not v > 0.0:
                raise r.error(_join(key, k), f"expected > 0 m/s or null, got {v!r}")
        speeds[k] = v
    wkey = _join(key, "wind")
    wind = m.get("wind", "forecast")
    ned: tuple[float, float] | None = None
    from_truth = False
    forecast = False
    if isinstance(wind, str) or wind is None:
        choice = r.choice(wind, wkey, _PRIOR_WINDS)
        from_truth = choice == "true_wind"
        forecast = choice == "forecast"
    else:
        w = r.mapping(wind, wkey)
        if "heading_deg" in w:
            raise r.error(_join(wkey, "heading_deg"), _direction_hint(""))
        r.check_keys(w, wkey, ("speed_mps", "towards_deg", "from_deg"), ("speed_mps",))
        speed = r.number(w["speed_mps"], _join(wkey, "speed_mps"))
        if speed < 0.0:
            raise r.error(_join(wkey, "speed_mps"), f"expected >= 0 m/s, got {speed!r}")
        h = _direction_value(r, w, wkey)
        ned = (speed * math.cos(h), speed * math.sin(h))
    return _Prior(
        wind_ned_mps=ned,
        wind_from_truth=from_truth,
        wind_from_forecast=forecast,
        airspeed_h_mps=speeds["airspeed_h_mps"],
        sink_rate_mps=speeds["sink_rate_mps"],
    )


def _distribution(r: _Reader, node: Any, key: str, factor: float) -> Distribution:
    if isinstance(node, int | float) and not isinstance(node, bool):
        return Fixed(value=r.number(node, key) * factor)
    if not isinstance(node, Mapping):
        raise r.error(
            key,
            "expected a number or a mapping with a distribution "
            f"({', '.join(sorted(DISTRIBUTIONS))}) and its parameters, got {_describe(node)}",
        )
    m = r.mapping(node, key)
    if "distribution" not in m:
        raise r.error(
            _join(key, "distribution"),
            f"missing required key (one of: {', '.join(sorted(DISTRIBUTIONS))})",
        )
    name = m["distribution"]
    if not isinstance(name, str) or name not in DISTRIBUTIONS:
        raise r.error(
            _join(key, "distribution"),
            f"unknown distribution {_shown(name)} "
            f"(expected one of: {', '.join(sorted(DISTRIBUTIONS))})",
        )
    params = {k: v for k, v in m.items() if k != "distribution"}
    _, names = DISTRIBUTIONS[name]
    r.check_keys(params, key, ["distribution", *names], names)
    numbers = {k: r.number(v, _join(key, k)) for k, v in params.items()}
    dist = r.build(
        key, lambda: distribution_by_name(name, numbers), {p: _join(key, p) for p in names}
    )
    return dist.scaled(factor)


def _dispersions_section(r: _Reader, node: Any, key: str) -> Dispersions:
    """``dispersions.<group>.<yaml_key>`` for every quantity of the registry
    :data:`~dropsim.scenario.DISPERSED` (a direction also as its ``from_key``)."""
    m = r.mapping(node, key, optional=True)
    r.check_keys(m, key, DISPERSION_GROUPS, ())
    values: dict[str, Distribution] = {}
    for group in DISPERSION_GROUPS:
        gkey = _join(key, group)
        g = r.mapping(m.get(group), gkey, optional=True)
        rows = [q for q in DISPERSED if q.group == group and not q.from_wind_section]
        for q in rows:
            for old in q.refused_keys:
                if old in g:
                    raise r.error(_join(gkey, old), _direction_hint(""))
            if q.from_key and q.yaml_key in g and q.from_key in g:
                raise r.error(
                    _join(gkey, q.from_key), f"give either {q.yaml_key} or {q.from_key}, not both"
                )
        allowed = [k for q in rows for k in (q.yaml_key, q.from_key) if k]
        r.check_keys(g, gkey, allowed, ())
        for q in rows:
            if q.yaml_key in g:
                qkey = _join(gkey, q.yaml_key)
                dist = _distribution(r, g[q.yaml_key], qkey, q.factor)
                if not isinstance(dist, q.accepts):
                    names = ", ".join(n for n, (c, _) in DISTRIBUTIONS.items() if c in q.accepts)
                    raise r.error(qkey, f"expected a distribution of: {names}")
                values[q.field] = dist
            elif q.from_key and q.from_key in g:
                dist = _distribution(r, g[q.from_key], _join(gkey, q.from_key), q.factor)
                if not isinstance(dist, q.accepts):
                    raise r.error(_join(gkey, q.from_key), "expected a scalar distribution")
                values[q.field] = dist.shifted(math.pi)  # towards = from + 180 deg
    return Dispersions(**values)


def _dispersion_keys() -> dict[str, str]:
    """The dotted YAML key of every dispersed quantity, by field (for error messages)."""
    return {q.field: f"dispersions.{q.group}.{q.yaml_key}" for q in DISPERSED}


def _campaign_section(r: _Reader, node: Any, key: str) -> CampaignSettings:
    m = r.mapping(node, key, optional=True)
    r.check_keys(m, key, ("drops", "seed"), ())
    values: dict[str, int] = {}
    if "drops" in m:
        values["n_drops"] = r.integer(m["drops"], _join(key, "drops"))
    if "seed" in m:
        values["root_seed"] = r.integer(m["seed"], _join(key, "seed"))
    return r.build(
        key,
        lambda: CampaignSettings(**values),
        {"n_drops": _join(key, "drops"), "root_seed": _join(key, "seed")},
    )


_GUIDANCE_COMMON_KEYS = ("law", "assumed_wind_towards_deg", "assumed_wind_from_deg")


def _law_allowed(name: str, plugins: Sequence[str]) -> bool:
    """A law outside dropsim named in a file loads only from a module the command line
    allowed, or as an installed entry point (a scenario never imports code by itself)."""
    module = name.partition(":")[0]
    return module in plugins or name in entry_point_laws().values()


def _guidance_section(
    r: _Reader, node: Any, key: str, plugins: Sequence[str]
) -> tuple[str, Any, float | None]:
    """(law name, its parameters, assumed wind direction towards [rad] or ``None`` when the
    file does not give one) of ``guidance:``."""
    m = r.mapping(node, key, optional=True)
    law = "slegers2011"
    if "law" in m:
        law = r.string(m["law"], _join(key, "law"))
        if ":" in law and not _law_allowed(law, plugins):
            module = law.partition(":")[0]
            raise r.error(
                _join(key, "law"),
                f"{law!r} is code outside dropsim, and a scenario file does not import code "
                f"by itself: allow it with --plugin {module}, or install it as an entry point "
                "of the group dropsim.guidance_laws",
            )
    try:
        cls = guidance_law(law)
    except ValueError as exc:
        raise r.error(_join(key, "law"), str(exc).removeprefix("law: ")) from None
    heading: float | None = None  # not given: the forecast's, decided by the caller
    if any(k in m for k in ("assumed_wind_towards_deg", "assumed_wind_from_deg")) or (
        "assumed_wind_heading_deg" in m
    ):
        heading = _direction_value(r, m, key, "assumed_wind_")
    params = _dataclass_section(r, cls.Params, m, key, extra=_GUIDANCE_COMMON_KEYS)
    return law, params, heading


def guidance_keys(cls: type) -> list[str]:
    """Every key of a ``guidance`` section flown by the law class ``cls``."""
    return _section_keys(cls.Params, extra=_GUIDANCE_COMMON_KEYS)  # type: ignore[attr-defined]


def _sweep_section(r: _Reader, top: Mapping[str, Any], plugins: Sequence[str]) -> None:
    """Check ``sweep:`` (docs/guide/sweeps.md#the-sweep-section), each law's guidance keys
    included, so that ``dropsim validate`` finds its mistakes before a sweep flies."""
    from dropsim.io.sweep_yaml import SweepError, _guidance_mapping, _variant, sweep_section

    m = r.mapping(top["sweep"], "sweep", optional=True)
    r.check_keys(m, "sweep", ("laws", "vary", "vary_mean", "drops"), ())
    try:
        section = sweep_section(m, "sweep")
        given = r.mapping(top.get("guidance"), "guidance", optional=True)
        base_law = given.get("law", "slegers2011")
        for label, entry in section.get("laws", {}).items():
            merged = _guidance_mapping(given, _variant(label, entry, base_law), plugins)
            _guidance_section(r, merged, f"sweep.laws.{label}", plugins)
    except SweepError as exc:
        head, sep, rest = str(exc).partition(": ")
        raise r.error(head if sep else "sweep", rest if sep else str(exc)) from None


def read_scenario_data(path: str | Path) -> tuple[Any, str]:
    """The parsed document and the text of a scenario file, read as :func:`load_scenario`
    reads it (for the sweep, which changes keys and reads the document again)."""
    return _read_yaml(Path(path))


def parse_scenario(
    data: Any, *, path: str | Path, text: str = "", plugins: Sequence[str] = ()
) -> Scenario:
    """Build a scenario from already-parsed YAML data.

    Parameters
    ----------
    data : object
        The parsed document (a mapping of sections).
    path : str or Path
        The file the data came from: named in errors, and the directory of relative
        parafoil files.
    text : str
        The document's text, kept as ``Scenario.source_text``.
    plugins : sequence of str
        Modules from which ``guidance.law`` may load a law outside dropsim
        (``package.module:ClassName``); the command line's ``--plugin``.

    Raises
    ------
    ScenarioError
    """
    return _parse(data, path=Path(path), display=str(path), text=text, plugins=plugins)


def _parse(
    data: Any,
    *,
    path: Path,
    display: str,
    text: str,
    plugins: Sequence[str],
    copies: InputSource | None = None,
) -> Scenario:
    """:func:`parse_scenario`; with ``copies`` (a campaign folder's input copies) every file
    a key names is read from them, and they are the scenario's ``input_files``."""
    inputs = _InputFiles(copies)
    r = _Reader(display, path.parent, inputs)
    if data is None:
        raise r.error("", "empty file (expected a mapping of sections, schema_version first)")
    top = r.mapping(data, "")
    _check_schema_version(r, top)
    if INPUT_FILES_KEY in top:
        raise r.error(
            INPUT_FILES_KEY,
            "written by dropsim in a campaign's stored scenario (the digest of the files it "
            "names), not a key of a scenario file: remove it",
        )
    r.check_keys(top, "", _TOP_KEYS, _REQUIRED_TOP_KEYS)
    from_files: list[FromFiles] = []  # the sections read from files, for the resolved text

    name = path.stem
    if "name" in top:
        name = r.string(top["name"], "name")
        if not name.strip():
            raise r.error("name", "expected a non-empty string")
    if "description" in top:
        r.string(top["description"], "description")

    vehicle = _parafoil_section(r, top.get("parafoil"), "parafoil")
    parafoil = vehicle.params
    place = _placement(r, top)
    target = {"north_m": place.target_north_m, "east_m": place.target_east_m}
    release = {
        "north_m": place.release_north_m,
        "east_m": place.release_east_m,
        "altitude_m": place.release_altitude_m,
    }
    atmosphere = None
    if "atmosphere" in top:
        n_read = len(inputs.files)
        atmosphere = _atmosphere_section(
            r, top["atmosphere"], "atmosphere", place.ground_elevation_m, release["altitude_m"]
        )
        if len(inputs.files) > n_read:
            from_files.append(_from_files("atmosphere", top["atmosphere"], atmosphere))
    start = "release"
    if "start" in top:
        start = r.choice(top["start"], "start", ("release", "tip"))
    law, guidance, assumed_heading = _guidance_section(r, top.get("guidance"), "guidance", plugins)
    control, control_model = _control_section(r, top.get("control"), "control")
    navigation = _dataclass_section(r, NavigationSettings, top.get("navigation"), "navigation")
    sensors = _sensors_section(r, top.get("sensors"), "sensors")
    n_read = len(inputs.files)
    wind, gusts, ensemble = _wind_section(
        r, top["wind"], "wind", place.ground_elevation_m, release["altitude_m"]
    )
    if len(inputs.files) > n_read:
        from_files.append(_from_files("wind", top["wind"], ensemble or wind))
    prior = _prior_section(r, top.get("prior"), "prior")
    # The flight software starts from the forecast (the scenario's mean wind below the
    # release, weighted by descent time) unless the file says otherwise: never from calm
    # and north by default.
    forecast = mean_wind_below_ned_mps(
        wind,
        release["altitude_m"],
        atmosphere=atmosphere,
        ground_elevation_m=place.ground_elevation_m or 0.0,
    )
    prior_wind = forecast if prior.wind_from_forecast else prior.wind_ned_mps
    if assumed_heading is None:  # calm: no direction to assume, north
        assumed_heading = math.atan2(forecast[1], forecast[0]) if math.hypot(*forecast) else 0.0
    notes: list[str] = []
    given = r.mapping(top.get("guidance"), "guidance", optional=True)
    law_fields = {f.name for f in _init_fields(type(guidance))}
    absent = [k for k in DERIVED_GUIDANCE if k in law_fields and k not in given]
    if absent:
        from dropsim.truth.dynamics import TrimError

        try:
            derived = derive_guidance(parafoil, release["altitude_m"], wind, assumed_heading)
        except TrimError as exc:
            raise r.error("parafoil", str(exc)) from None
        chosen: dict[str, Any] = {k: getattr(derived, k) for k in absent}
        base_guidance = guidance
        guidance = r.build(
            "guidance",
            lambda: dataclasses.replace(base_guidance, **chosen),
            _field_keys(type(guidance), "guidance"),
        )
        notes.append(
            "guidance derived from the vehicle (not set in the scenario): "
            + ", ".join(f"{k} {v:.4g}" for k, v in chosen.items())
            + f" ({derived.reason()})"
        )
    dispersions = _dispersions_section(r, top.get("dispersions"), "dispersions")
    campaign = _campaign_section(r, top.get("campaign"), "campaign")
    sim = _dataclass_section(r, SimSettings, top.get("simulation"), "simulation")
    if "sweep" in top:  # used by `dropsim sweep` only; checked here like every section
        _sweep_section(r, top, plugins)
    actuator = None
    if top.get("actuator") is not None:  # truth-side brake servo; absent: instant
        actuator = _dataclass_section(r, ServoSettings, top["actuator"], "actuator")
    deployment = None
    if top.get("deployment") is not None:  # the canopy's opening; absent: guided from release
        deployment = _dataclass_section(r, Deployment, top["deployment"], "deployment")
    bundles = None
    if top.get("bundles") is not None:  # a stick a pass; absent: one bundle
        bundles = _bundles_section(r, top["bundles"], deployment)

    nominal = r.build(
        "",
        lambda: DropConfig(
            parafoil=parafoil,
            target_north_m=target["north_m"],
            target_east_m=target["east_m"],
            release_north_m=release["north_m"],
            release_east_m=release["east_m"],
            release_altitude_m=release["altitude_m"],
            release_heading_rad=place.release_heading_rad,
            wind=wind,
            guidance_law=law,
            guidance=guidance,
            assumed_wind_towards_rad=assumed_heading,
            control=control,
            control_model=typing.cast(Literal["plant", "paper_eq35"], control_model),
            navigation=navigation,
            sensors=sensors,
            start=typing.cast(Literal["release", "tip"], start),
            prior_wind_ned_mps=prior_wind,
            prior_airspeed_h_mps=prior.airspeed_h_mps,
            prior_sink_rate_mps=prior.sink_rate_mps,
            atmosphere=atmosphere,
            ground_elevation_m=place.ground_elevation_m or 0.0,
            sim=sim,
            actuator=actuator,
            deployment=deployment,
        ),
        {
            "release_altitude_m": "release.altitude_m",
            "release_heading_rad": "release.heading_deg",
            "assumed_wind_towards_rad": "guidance.assumed_wind_towards_deg",
            "control_model": "control.model",
            "start": "start",
        },
    )
    try:
        scenario = r.build(
            "",
            lambda: Scenario(
                name=name,
                nominal=nominal,
                dispersions=dispersions,
                campaign=campaign,
                prior_wind_from_truth=prior.wind_from_truth,
                gusts=gusts,
                site=place.site,
                wind_ensemble=ensemble,
                bundles=bundles,
                source_text=text,
                input_files=tuple(inputs.files if copies is None else copies.files),
                from_files=tuple(from_files),
                notes=tuple(notes),
                vehicle_warnings=vehicle.warnings,
            ),
            {
                **_dispersion_keys(),
                "name": "name",
                "altitude_step_m": "wind.gusts.altitude_step_m",
            },
        )
    except RuntimeError as exc:  # the parafoil has no trim glide (TrimError)
        raise r.error("parafoil", str(exc)) from None
    wm = top["wind"]
    if ensemble:
        for i, w in enumerate(ensemble):
            _check_covers(r, w, f"wind.members[{i}]", release["altitude_m"])
    elif isinstance(wind, ProfileWind):
        where = "wind.file" if isinstance(wm, Mapping) and "file" in wm else "wind.table"
        _check_covers(r, wind, where, release["altitude_m"])
    return scenario


#: The keys of a section that name its data's files (written as the scenario wrote them).
_FILE_KEYS = ("file", "members")


def _from_files(section: str, node: Mapping[str, Any], value: object) -> FromFiles:
    """The record that ``section`` (which read files) is written by its file keys."""
    return FromFiles(
        section=section, keys={k: node[k] for k in _FILE_KEYS if k in node}, value=value
    )


def load_scenario(path: str | Path, *, plugins: Sequence[str] = ()) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        The YAML file; a parafoil ``file`` inside it is relative to its directory.
    plugins : sequence of str
        Modules from which ``guidance.law`` may load a law outside dropsim.

    Returns
    -------
    Scenario
        With the file's text in ``source_text``.

    Raises
    ------
    ScenarioError
        One line naming the file, the dotted key and what was expected.
    """
    p = Path(path)
    data, text = _read_yaml(p)
    return parse_scenario(data, path=p, text=text, plugins=plugins)


# -- writing --------------------------------------------------------------------------------------


class _Flow(dict[str, Any]):
    """A short mapping, written on one line."""


class _Dumper(yaml.SafeDumper):
    """Safe dumper that writes :class:`_Flow` mappings in flow style."""


def _represent_flow(dumper: yaml.SafeDumper, data: _Flow) -> yaml.Node:
    return dumper.represent_mapping("tag:yaml.org,2002:map", data, flow_style=True)


_Dumper.add_representer(_Flow, _represent_flow)


def _out_float(value: float, factor: float) -> float:
    if factor == 1.0:
        return float(value)
    return float(f"{value / factor:.12g}")  # degrees: drop the last-ulp noise of rad -> deg


def _dataclass_to_yaml(obj: Any, skip: Sequence[str] = ()) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in _init_fields(type(obj)):
        if f.name in skip:
            continue
        name, factor = _yaml_name(f.name)
        directions = _direction_keys(type(obj), f.name)
        if directions is not None:
            name = directions[0]  # written towards, as the field holds it
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value) and not isinstance(value, type):
            out[name] = _dataclass_to_yaml(value)
        elif isinstance(value, bool) or value is None or isinstance(value, int | str):
            out[name] = value
        else:
            out[name] = _out_float(value, factor)
    return out


def _distribution_to_yaml(dist: Distribution, factor: float) -> dict[str, Any]:
    if isinstance(dist, Normal):
        return _Flow(
            distribution="normal",
            mean=_out_float(dist.mean, factor),
            std=_out_float(dist.std, factor),
        )
    if isinstance(dist, Uniform):
        return _Flow(
            distribution="uniform",
            low=_out_float(dist.low, factor),
            high=_out_float(dist.high, factor),
        )
    if isinstance(dist, GaussMarkov):
        return _Flow(
            distribution="gauss_markov",
            std=_out_float(dist.std, factor),
            correlation_length_m=dist.correlation_length_m,
        )
    return _Flow(distribution="fixed", value=_out_float(dist.value, factor))


def _profile_rows(wind: ProfileWind) -> list[_Flow]:
    return [
        _Flow(altitude_m=float(a), speed_mps=float(s), from_deg=_out_float(d, _DEG))
        for a, s, d in zip(wind.altitude_m, wind.speed_mps, wind.from_direction_rad, strict=True)
    ]


def _scenario_mapping(scenario: Scenario) -> dict[str, Any]:
    nom = scenario.nominal
    out: dict[str, Any] = {"schema_version": SCHEMA_VERSION, "name": scenario.name}
    variant = [k for k, v in sorted(PARAFOIL_VARIANTS.items()) if v == nom.parafoil]
    out["parafoil"] = variant[0] if variant else _dataclass_to_yaml(nom.parafoil)
    site = scenario.site
    if site is not None:
        out["site"] = _Flow(
            latitude_deg=math.degrees(site.latitude_rad),
            longitude_deg=math.degrees(site.longitude_rad),
            elevation_m=site.height_m,
        )
    if nom.atmosphere is not None:
        a = nom.atmosphere
        named = _file_keys(scenario, "atmosphere", a)
        if named is not None:
            out["atmosphere"] = _Flow(model="profile", **named)
        elif a.model == "isa":
            out["atmosphere"] = _Flow(model="isa", temperature_offset_K=a.temperature_offset_K)
        elif a.model == "profile":
            rows = zip(a.profile_altitude_m, a.profile_density_kgpm3, strict=True)
            out["atmosphere"] = _Flow(
                model="profile",
                table=[_Flow(altitude_m=z, density_kgpm3=rho) for z, rho in rows],
            )
        else:
            out["atmosphere"] = _Flow(model="constant", density_kgpm3=a.density_kgpm3)
    out["target"] = _Flow(north_m=nom.target_north_m, east_m=nom.target_east_m)
    if (site is not None and nom.ground_elevation_m != site.height_m) or (
        site is None and nom.ground_elevation_m != 0.0
    ):
        out["target"]["elevation_m"] = nom.ground_elevation_m
    out["release"] = _Flow(
        north_m=nom.release_north_m,
        east_m=nom.release_east_m,
        altitude_m=nom.release_altitude_m,
        heading_deg=_out_float(nom.release_heading_rad, _DEG),
    )
    out["start"] = nom.start
    out["guidance"] = {
        "law": nom.guidance_law,
        "assumed_wind_towards_deg": _out_float(nom.assumed_wind_towards_rad, _DEG),
        **_dataclass_to_yaml(nom.guidance),
    }
    out["control"] = {"model": nom.control_model, **_dataclass_to_yaml(nom.control)}
    out["navigation"] = _dataclass_to_yaml(nom.navigation)
    if nom.sensors == SensorErrors():
        out["sensors"] = "table1"
    elif nom.sensors == SensorErrors.none():
        out["sensors"] = "none"
    else:
        out["sensors"] = _dataclass_to_yaml(nom.sensors)
    wind = nom.wind
    if isinstance(wind, RampWind):
        out["wind"] = {"model": "ramp", **_dataclass_to_yaml(wind)}
    elif scenario.wind_ensemble:
        named = _file_keys(scenario, "wind", scenario.wind_ensemble)
        members = [{"table": _profile_rows(w)} for w in scenario.wind_ensemble]
        out["wind"] = {"model": "ensemble", **(named or {"members": members})}
    else:
        named = _file_keys(scenario, "wind", wind)
        out["wind"] = {"model": "profile", **(named or {"table": _profile_rows(wind)})}
    g = scenario.gusts
    if g is not None:
        level = {"intensity": "surface_wind"} if g.w20_mps is None else {"w20_mps": g.w20_mps}
        out["wind"]["gusts"] = _Flow(model="dryden", **level, altitude_step_m=g.altitude_step_m)
    prior: dict[str, Any] = {}
    if scenario.prior_wind_from_truth:
        prior["wind"] = "true_wind"
    elif nom.prior_wind_ned_mps is None:
        prior["wind"] = "calm"
    else:
        north, east = nom.prior_wind_ned_mps
        prior["wind"] = _Flow(
            speed_mps=math.hypot(north, east),
            towards_deg=_out_float(math.atan2(east, north), _DEG),
        )
    prior["airspeed_h_mps"] = nom.prior_airspeed_h_mps
    prior["sink_rate_mps"] = nom.prior_sink_rate_mps
    out["prior"] = prior
    disp: dict[str, Any] = {}
    for q, dist in scenario.dispersions.items():
        if dist is not None and not q.from_wind_section:  # not dispersed: not written
            disp.setdefault(q.group, {})[q.yaml_key] = _distribution_to_yaml(dist, q.factor)
    out["dispersions"] = disp
    out["campaign"] = _Flow(drops=scenario.campaign.n_drops, seed=scenario.campaign.root_seed)
    out["simulation"] = _dataclass_to_yaml(nom.sim)
    if nom.actuator is not None:
        out["actuator"] = _Flow(_dataclass_to_yaml(nom.actuator))
    if nom.deployment is not None:
        out["deployment"] = _Flow(_dataclass_to_yaml(nom.deployment))
    if scenario.bundles is not None:
        out["bundles"] = _Flow(_dataclass_to_yaml(scenario.bundles))
    if scenario.input_files:
        out[INPUT_FILES_KEY] = _Flow(
            files=len(scenario.input_files), sha256=input_files_digest(scenario.input_files)
        )
    return out


#: Key of a resolved scenario that records the digest of the files it names (never a key of
#: a scenario file: :func:`scenario_from_stored_text` checks it against a campaign's copies).
INPUT_FILES_KEY = "input_files"


def _file_keys(scenario: Scenario, section: str, value: object) -> dict[str, Any] | None:
    """The keys that named the files ``value`` was read from, as written, while the
    scenario still holds that very value (None: write the value itself)."""
    for f in scenario.from_files:
        if f.section == section and f.value is value:
            return dict(f.keys)
    return None


def scenario_to_text(scenario: Scenario) -> str:
    """The scenario as a complete, resolved YAML document (schema version 1).

    Every value is explicit (defaults filled in, a parafoil file's values written out), in
    the YAML's units, so the text describes the campaign on its own, e.g. in the metadata of
    a results file. A section read from files (a sounding, ensemble members) is written as
    the keys that named them, and the text ends with ``input_files``, the digest of every
    file the scenario names (:data:`INPUT_FILES_KEY`; docs/reference/campaign-folder.md).
    :func:`load_scenario` reads a text without files back to the same scenario, and
    :func:`scenario_from_stored_text` one with files, from a campaign folder's copies
    (angles to within 1e-12 relative: they are written in degrees with 12 significant
    digits). The original file is in ``scenario.source_text``.
    """
    header = f"# dropsim scenario, resolved (every default explicit): {scenario.name}\n"
    body = yaml.dump(_scenario_mapping(scenario), Dumper=_Dumper, sort_keys=False, width=96)
    return header + body


def _trim_air(scenario: Scenario) -> str:
    """Which air the trim glide (the Vh of W/Vh) is computed in, when the scenario flies
    another: the vehicle's own density, against the scenario's atmosphere at the release."""
    nom = scenario.nominal
    rho = nom.parafoil.air_density_kgpm3
    atm = nom.atmosphere
    if atm is None or (atm.model == "constant" and atm.density_kgpm3 == rho):
        return ""
    ground = nom.ground_elevation_m
    at_release = atm.density_at_kgpm3(ground + nom.release_altitude_m, ground_elevation_m=ground)
    return (
        f" in the vehicle's air, {rho:.3f} kg/m^3 (not the scenario's {atm.model} atmosphere: "
        f"{at_release:.3f} kg/m^3 at the release, where the glide is "
        f"{math.sqrt(rho / at_release):.2f} x as fast)"
    )


def resolved_summary(scenario: Scenario) -> str:
    """Multi-line text for people: a few derived figures, then the resolved YAML."""
    nom = scenario.nominal
    d = scenario.dispersions
    w = nom.wind.speed_at_release_mps()
    lines = [
        f"scenario {scenario.name}: {scenario.campaign.n_drops} drops, root seed "
        f"{scenario.campaign.root_seed}, start at {nom.start}",
        f"trim glide of the parafoil: Vh = {scenario.trim_Vh_mps:.3f} m/s{_trim_air(scenario)}; "
        f"nominal wind {w:.2f} m/s, wind-to-airspeed ratio {w / scenario.trim_Vh_mps:.2f}",
    ]
    dispersed = [
        f"{q.label} {dist.expected_mean / q.factor:+.4g} +- "
        f"{dist.expected_std / q.factor:.4g} {q.unit}"
        for q, dist in d.items()
        if dist is not None and not (isinstance(dist, Fixed) and dist.value == 0.0)
    ]
    lines.append("dispersed (mean +- std): " + ("; ".join(dispersed) if dispersed else "nothing"))
    lines.extend(scenario.notes)
    g = scenario.gusts
    if g is not None:
        w20 = "each drop's surface wind" if g.w20_mps is None else f"{g.w20_mps:.3g} m/s"
        lines.append(f"gusts: low-altitude Dryden, horizontal, W20 = {w20}")
    lines.append("")
    lines.append(scenario_to_text(scenario).rstrip("\n"))
    return "\n".join(lines)


# -- the resolved scenario of a results file ------------------------------------------------------

#: First line of :func:`scenario_to_text` (up to the scenario name).
RESOLVED_HEADER = "# dropsim scenario, resolved (every default explicit): "
#: Sections of the resolved scenario that no drop depends on (the default drop count and
#: seed: a campaign's own are its root seed and drop count, compared on their own).
_NOT_DROP_IDENTITY = ("campaign",)


def resolved_part(stored_text: str) -> str | None:
    """The resolved scenario inside a results file's scenario text, or None.

    A campaign stores the source file followed by :func:`scenario_to_text`; the resolved
    part is the text from the last :data:`RESOLVED_HEADER` on.
    """
    at = stored_text.rfind(RESOLVED_HEADER)
    return stored_text[at:] if at >= 0 else None


def scenario_from_stored_text(
    stored_text: str, source: str, *, copies: InputSource | None = None
) -> Scenario:
    """The scenario of a results file, rebuilt from its resolved text.

    Parameters
    ----------
    stored_text : str
        The ``scenario_text`` of an impacts table's metadata.
    source : str
        The file it came from, named in errors.
    copies : InputSource or None
        The campaign folder's copies of the scenario's input files
        (:func:`dropsim.io.results.read_input_copies`): a scenario that names files
        (``input_files`` in its resolved text) reads them from these, and they must be the
        files it recorded.

    Raises
    ------
    ScenarioError
        No resolved scenario in the text, one this dropsim cannot read, or one that names
        files without their copies (or with copies that are not the files it recorded).
    """
    part = resolved_part(stored_text)
    if part is None:
        raise ScenarioError(source, "scenario_text", "no resolved scenario in the metadata")
    try:
        data = parse_yaml(part)
    except YamlFileError as exc:
        raise ScenarioError(source, "scenario_text", f"unreadable YAML ({exc})") from None
    recorded = data.pop(INPUT_FILES_KEY, None) if isinstance(data, dict) else None
    if recorded is None:
        with _reading_own_text():
            return _parse(data, path=Path(source), display=source, text=stored_text, plugins=())
    r = _Reader(source, Path(source).parent)
    m = r.mapping(recorded, INPUT_FILES_KEY)
    r.check_keys(m, INPUT_FILES_KEY, ("files", "sha256"), ("files", "sha256"))
    n = r.integer(m["files"], _join(INPUT_FILES_KEY, "files"))
    if copies is None:
        raise r.error(
            INPUT_FILES_KEY,
            f"the scenario names {n} input files: read it from its campaign folder, whose "
            "inputs.zip keeps their copies",
        )
    if input_files_digest(copies.files) != m["sha256"] or len(copies.files) != n:
        raise r.error(
            INPUT_FILES_KEY,
            "the campaign folder's input copies are not the files this scenario recorded "
            "(inputs/ edited, or from another campaign)",
        )
    with _reading_own_text():
        return _parse(
            data, path=Path(source), display=source, text=stored_text, plugins=(), copies=copies
        )


def drop_identity_text(scenario: Scenario) -> str:
    """The resolved scenario without what no drop depends on (the ``campaign`` defaults).

    Two scenarios with the same text here fly the same drop for the same (root seed, drop
    index), whatever their comments, formatting or key order: this is what a resumed
    campaign compares.
    """
    mapping = {k: v for k, v in _scenario_mapping(scenario).items() if k not in _NOT_DROP_IDENTITY}
    header = f"# dropsim drop identity (resolved scenario): {scenario.name}\n"
    return header + yaml.dump(mapping, Dumper=_Dumper, sort_keys=False, width=96)


def _identity_mapping(resolved_text: str) -> Any:
    data = parse_yaml(resolved_text)
    if isinstance(data, dict):
        data = {k: v for k, v in data.items() if k not in _NOT_DROP_IDENTITY}
    return data


def drop_identity_digest(resolved_text: str) -> str:
    """SHA-256 of a resolved scenario's drop identity (see :func:`drop_identity_text`).

    Computed on the parsed document (canonical JSON), so the YAML layout does not matter;
    the ``campaign`` section is left out whether or not the text has it.
    """
    try:
        data = _identity_mapping(resolved_text)
    except YamlFileError:
        data = resolved_text
    canonical = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def changed_keys(old_text: str, new_text: str) -> list[str]:
    """Dotted keys whose values differ between two resolved scenario texts (the
    ``campaign`` section, which no drop depends on, left out).

    Returns
    -------
    list of str
        E.g. ``["dispersions.wind.speed_mps.std"]``; empty when the documents are equal.
    """
    try:
        old = _identity_mapping(old_text)
        new = _identity_mapping(new_text)
    except YamlFileError:
        return ["(unreadable scenario text)"]
    out: list[str] = []

    def walk(a: Any, b: Any, key: str) -> None:
        if isinstance(a, dict) and isinstance(b, dict):
            for k in [*a, *(k for k in b if k not in a)]:
                walk(a.get(k, _MISSING), b.get(k, _MISSING), _join(key, str(k)))
        elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
            for i, (x, y) in enumerate(zip(a, b, strict=True)):
                walk(x, y, f"{key}[{i}]")
        elif a != b:
            out.append(key or "(document)")

    walk(old, new, "")
    return out


_MISSING = object()


def name_and_wind_heading(resolved_text: str) -> tuple[str | None, float | None]:
    """Scenario name and assumed wind heading (towards, clockwise from north) [rad] of a
    resolved scenario text, for labelling figures; (None, None) where absent or unreadable.
    """
    try:
        doc = parse_yaml(resolved_part(resolved_text) or resolved_text)
    except YamlFileError:
        return None, None
    if not isinstance(doc, dict):
        return None, None
    name = doc.get("name")
    guidance = doc.get("guidance")
    heading = guidance.get("assumed_wind_towards_deg") if isinstance(guidance, dict) else None
    return (
        str(name) if name is not None else None,
        math.radians(heading) if isinstance(heading, int | float) else None,
    )


def scenario_with_wind(
    path: str | Path, wind_path: str | Path, *, plugins: Sequence[str] = ()
) -> tuple[Scenario, list[str]]:
    """A scenario file read with its forecast replaced by a new wind (a re-plan's).

    ``wind_path`` is a sounding CSV (read as ``wind: {model: profile, file: ...}``) or a YAML
    file holding a ``wind`` section (or the section itself). The section replaces the
    scenario's; the scenario's gusts stay unless the new section gives its own. What the
    scenario derives from the forecast follows it: the prior wind (``prior.wind: forecast``,
    the default), the assumed wind (no ``guidance.assumed_wind_*``), the dispersions of a
    profile (relative to it: ``dispersions.forecast``); the ``mean`` of a ramp's dispersed
    ``dispersions.wind.<key>`` becomes the new section's ``<key>``.

    Returns
    -------
    (Scenario, list of str)
        The scenario (its ``source_text`` the changed document) and a line for each value the
        scenario states itself, which the new wind does not change.

    Raises
    ------
    ScenarioError
        Either file cannot be read, or the changed scenario is invalid (named by key).
    """
    p, w = Path(path), Path(wind_path)
    data, _ = _read_yaml(p)
    if not isinstance(data, dict):
        return parse_scenario(data, path=p), []  # its own error
    if w.suffix.lower() == ".csv":
        if not w.is_file():
            raise ScenarioError(str(w), "", "no such sounding file (expected a CSV file)")
        section: Any = {"model": "profile", "file": str(w.resolve())}
    else:
        doc, _ = _read_yaml(w)
        section = doc.get("wind") if isinstance(doc, dict) and "wind" in doc else doc
        if not isinstance(section, dict) or "model" not in section:
            raise ScenarioError(
                str(w), "wind", "expected a wind section (a mapping with model: ...)"
            )
        section = dict(section)
        if section.get("file") is not None:  # relative to the wind file's folder
            section["file"] = str((w.parent / str(section["file"])).resolve())
    old = data.get("wind")
    if isinstance(old, dict) and "gusts" in old and "gusts" not in section:
        section["gusts"] = old["gusts"]
    changed = dict(data)
    changed["wind"] = section
    notes = []
    dispersions = data.get("dispersions")
    if isinstance(dispersions, dict) and isinstance(dispersions.get("wind"), dict):
        group = {}
        for key, dist in dispersions["wind"].items():
            if isinstance(dist, dict) and "mean" in dist and key in section:
                dist = {**dist, "mean": section[key]}
            group[key] = dist
        changed["dispersions"] = {**dispersions, "wind": group}
    guidance = data.get("guidance")
    if isinstance(guidance, dict) and any(k.startswith("assumed_wind_") for k in guidance):
        notes.append(
            f"{p}: guidance's assumed wind is the scenario's own, not the forecast's: kept "
            "under the new wind"
        )
    prior = data.get("prior")
    if isinstance(prior, dict) and isinstance(prior.get("wind"), dict):
        notes.append(f"{p}: prior.wind is the scenario's own, not the forecast: kept")
    text = yaml.safe_dump(changed, sort_keys=False)
    return parse_scenario(changed, path=p, text=text, plugins=plugins), notes
