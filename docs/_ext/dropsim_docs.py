"""Sphinx extension of dropsim's docs: generated references and executed examples.

At ``builder-inited`` it

* runs every script in ``docs/examples/*.py`` (``python SCRIPT OUT_DIR`` from the repository
  root), which write their figures and text into ``docs/_generated/``; a script that fails
  fails the build, so no example can rot;
* writes ``docs/_generated/scenario_keys.md`` and ``vehicle_keys.md``, the key references.
  The keys are the ones the YAML reader accepts: its key checks are recorded while it parses
  the compact example of ``docs/reference/scenario-keys.md`` and a few variants of it that
  reach every branch. Defaults, types, allowed values and descriptions come from the
  parameter dataclasses (their numpydoc ``Attributes``/``Parameters``); the few keys that no
  dataclass mirrors are described by the reader's module that owns them (its ``KEY_DOCS``,
  gathered in :data:`MANUAL`). A key the reader accepts without
  a description, or a description of a key the reader no longer accepts, is a build warning
  (an error with ``-W``), so the reference cannot drift from the code.

``cli_command`` is the click command behind the Typer app, for sphinx-click.
"""

from __future__ import annotations

import copy
import datetime
import logging as pylogging
import dataclasses
import inspect
import math
import re
import subprocess
import sys
import types
import typing
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml
from sphinx.application import Sphinx
from sphinx.errors import ExtensionError
from sphinx.util import logging

from dropsim.gnc.guidance.derived import DERIVED_GUIDANCE
from dropsim.scenario import DISTRIBUTIONS

DOCS = Path(__file__).resolve().parents[1]
ROOT = DOCS.parent
GENERATED = DOCS / "_generated"
EXAMPLES = DOCS / "examples"
#: Longest an example may run [s] (they take seconds; a hang must not stall CI).
EXAMPLE_TIMEOUT_S = 600

logger = logging.getLogger(__name__)


def write_cli_reference() -> None:
    """``docs/_generated/cli.md``: Typer's own Markdown docs of the app (``typer dropsim.cli
    utils docs``), headings demoted one level to sit under the page's title."""
    GENERATED.mkdir(exist_ok=True)
    target = GENERATED / "cli_raw.md"
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "typer",
            "dropsim.cli",
            "utils",
            "docs",
            "--name",
            "dropsim",
            "--output",
            str(target),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=EXAMPLE_TIMEOUT_S,
        check=False,
    )
    if done.returncode != 0:
        raise ExtensionError(f"typer utils docs failed: {done.stderr.strip()[-2000:]}")
    lines = target.read_text("utf-8").splitlines()
    fence = False
    out = []
    for line in lines:
        if line.startswith("```"):
            fence = not fence
        out.append("#" + line if line.startswith("#") and not fence else line)
    (GENERATED / "cli.md").write_text("\n".join(out) + "\n", "utf-8")
    target.unlink()


# -- examples ---------------------------------------------------------------------------------


def run_examples() -> list[str]:
    """Run every example script; return their names. Raises ExtensionError on a failure."""
    GENERATED.mkdir(exist_ok=True)
    names = []
    for script in sorted(p for p in EXAMPLES.glob("*.py") if not p.name.startswith("_")):
        try:
            done = subprocess.run(
                [sys.executable, str(script), str(GENERATED)],
                cwd=ROOT,
                capture_output=True,
                text=True,
                timeout=EXAMPLE_TIMEOUT_S,
                check=False,
            )
        except subprocess.TimeoutExpired:
            raise ExtensionError(
                f"{script.relative_to(ROOT)}: example still running after {EXAMPLE_TIMEOUT_S} s"
            ) from None
        if done.returncode != 0:
            tail = "\n".join((done.stderr or done.stdout).strip().splitlines()[-15:])
            raise ExtensionError(
                f"{script.relative_to(ROOT)}: example failed (exit {done.returncode}):\n{tail}"
            )
        names.append(script.name)
    return names


# -- key discovery ------------------------------------------------------------------------------

def _manual() -> dict[tuple[str, str], tuple[str, str, str]]:
    """The descriptions of the keys that no parameter dataclass mirrors, from the modules of
    the reader that own them (``KEY_DOCS``): (section, key) -> (type, default, description).
    Section "" is the top level; "dist:<name>" a dispersion distribution's parameters."""
    from dropsim.io import scenario_reader
    from dropsim.io.sections import (
        control,
        dispersions,
        dz,
        guidance,
        placement,
        sensors,
        sweep,
        vehicle,
        wind,
    )
    from dropsim.io.sections import atmosphere as atmosphere_section

    out: dict[tuple[str, str], tuple[str, str, str]] = {}
    for module in (scenario_reader, placement, atmosphere_section, guidance, control, sensors,
                   wind, dispersions, sweep, vehicle, dz):  # fmt: skip
        out.update(module.KEY_DOCS)
    return out


MANUAL = _manual()

#: Mapping sections that mirror a parameter dataclass: section -> (module, class, key renames).
DATACLASS_SECTIONS: dict[str, tuple[str, str, dict[str, str]]] = {
    "guidance": ("dropsim.gnc.guidance", "GuidanceParams", {}),
    "guidance.idvd": ("dropsim.gnc.idvd", "IdvdSettings", {}),
    "control": ("dropsim.gnc.mpc", "MpcSettings", {}),
    "navigation": ("dropsim.gnc.navigation", "NavigationSettings", {}),
    "sensors": ("dropsim.truth.sensors", "SensorErrors", {}),
    "wind": ("dropsim.truth.wind", "RampWind", {}),
    "wind.gusts": ("dropsim.truth.wind", "DrydenGusts", {}),
    "campaign": ("dropsim.scenario", "CampaignSettings", {"drops": "n_drops", "seed": "root_seed"}),
    "simulation": ("dropsim.sim", "SimSettings", {}),
    "actuator": ("dropsim.truth.actuator", "ServoSettings", {}),
    "deployment": ("dropsim.truth.deployment", "Deployment", {}),
    "bundles": ("dropsim.truth.aircraft", "Bundles", {}),
    "parafoil": ("dropsim.truth.parafoil", "ParafoilParams", {}),
    "vehicle": ("dropsim.truth.parafoil", "ParafoilParams", {}),
}

#: Order and titles of the scenario reference's sections.
SCENARIO_SECTIONS: dict[str, str] = {
    "": "Top level",
    "target": "target",
    "release": "release",
    "guidance": "guidance",
    "guidance.idvd": "guidance.idvd",
    "control": "control",
    "navigation": "navigation",
    "sensors": "sensors",
    "wind": "wind",
    "wind.table[]": "wind.table rows",
    "wind.gusts": "wind.gusts",
    "prior": "prior",
    "prior.wind": "prior.wind",
    "dispersions": "dispersions",
    "dispersions.release": "dispersions.release",
    "dispersions.wind": "dispersions.wind",
    "dispersions.parafoil": "dispersions.parafoil",
    "dist:fixed": "Distribution fixed",
    "dist:normal": "Distribution normal",
    "dist:uniform": "Distribution uniform",
    "campaign": "campaign",
    "simulation": "simulation",
    "actuator": "actuator",
    "deployment": "deployment",
    "bundles": "bundles",
    "sweep": "sweep",
    "parafoil": "parafoil (inline)",
}

_UNITS = (
    ("_mps_per_rts", "m/s/√s"),
    ("_m_per_rts", "m/√s"),
    ("_kgpm3", "kg/m³"),
    ("_kgm2", "kg m²"),
    ("_mps2", "m/s²"),
    ("_degps", "deg/s"),
    ("_mps", "m/s"),
    ("_deg", "deg"),
    ("_kg", "kg"),
    ("_m2", "m²"),
    ("_m", "m"),
    ("_s", "s"),
)


def unit_of(key: str) -> str:
    """The unit a key's suffix names ('' when it names none)."""
    for suffix, unit in _UNITS:
        if key.endswith(suffix):
            return unit
    return ""


def _section_of(key: str) -> str:
    """Normalise a dotted key of the reader to a section name (list indices as [])."""
    return re.sub(r"\[\d+\]", "[]", key)


@contextmanager
def _recording(reader: type) -> Iterator[tuple[dict[str, list[str]], dict[str, list[str]]]]:
    """Record the reader's key checks and choices: section -> allowed keys, key -> options."""
    sections: dict[str, list[str]] = {}
    choices: dict[str, list[str]] = {}
    check_keys: Callable[..., Any] = reader.check_keys
    choice: Callable[..., Any] = reader.choice

    def record_keys(
        self: Any, node: Any, key: str, allowed: Sequence[str], required: Sequence[str]
    ) -> Any:
        keys = list(allowed)
        section = _section_of(key)
        if keys and keys[0] == "distribution":  # a distribution's parameters
            keys = keys[1:]
            names = [n for n, (_, params) in DISTRIBUTIONS.items() if list(params) == keys]
            section = f"dist:{names[0] if names else '+'.join(keys)}"
        listed = sections.setdefault(section, [])
        listed += [k for k in keys if k not in listed]
        return check_keys(self, node, key, allowed, required)

    def record_choice(self: Any, value: Any, key: str, options: Sequence[str]) -> Any:
        choices.setdefault(_section_of(key), list(options))
        return choice(self, value, key, options)

    reader.check_keys = record_keys  # type: ignore[method-assign]
    reader.choice = record_choice  # type: ignore[method-assign]
    try:
        yield sections, choices
    finally:
        reader.check_keys = check_keys  # type: ignore[method-assign]
        reader.choice = choice  # type: ignore[method-assign]


def compact_example() -> dict[str, Any]:
    """The compact example of every section, from ``docs/reference/scenario-keys.md``."""
    text = (DOCS / "reference" / "scenario-keys.md").read_text("utf-8")
    match = re.search(r"A compact example of every section:\n\n```yaml\n(.*?)```", text, re.S)
    if match is None:
        raise ExtensionError("docs/reference/scenario-keys.md: the compact example is missing")
    data = yaml.safe_load(match.group(1))
    if not isinstance(data, dict):
        raise ExtensionError("docs/reference/scenario-keys.md: the compact example is no mapping")
    return data


def coverage_variants(base: dict[str, Any]) -> list[dict[str, Any]]:
    """The compact example and variants of it that reach every branch of the reader."""
    a = copy.deepcopy(base)
    a["parafoil"] = {"base": "slegers2011"}
    a["sensors"] = {"preset": "table1"}
    a["navigation"] = {}
    a["start"] = "tip"
    a["prior"] = {"wind": "calm"}
    a["wind"] = {
        **{k: v for k, v in a["wind"].items() if k != "gusts"},
        "gusts": {"model": "dryden", "w20_mps": 5.0, "altitude_step_m": 1.0},
    }
    rel = dict(a["dispersions"].get("release", {}))
    first = next(iter(rel), None)
    if first is not None:
        rel[first] = {"distribution": "uniform", "low": -1.0, "high": 1.0}
    wind = dict(a["dispersions"].get("wind", {}))
    first = next(iter(wind), None)
    if first is not None:
        wind[first] = {"distribution": "fixed", "value": 1.0}
    a["dispersions"] = {"release": rel, "wind": wind}
    b = copy.deepcopy(base)
    b["dispersions"] = {}
    rows = yaml.safe_load(
        "[{altitude_m: 0.0, speed_mps: 4.9, from_deg: 310.0},"
        " {altitude_m: 800.0, speed_mps: 6.7, from_deg: 310.0}]"
    )
    b["wind"] = {"model": "profile", "table": rows}
    b["prior"] = {"wind": {"speed_mps": 4.0, "towards_deg": 0.0}}
    c = copy.deepcopy(base)
    c["prior"] = {"wind": "true_wind"}
    return [base, a, b, c, *_weather_variants(base)]


def _weather_variants(base: dict[str, Any]) -> list[dict[str, Any]]:
    """A gridded wind and atmosphere (a GRIB2 file written here, which needs the weather
    extra) and a Wyoming sounding with its format named."""
    try:
        from dropsim.io.weather.synthetic import write_grib2
    except ImportError:  # pragma: no cover - the extra is part of every docs build
        raise ExtensionError(
            "the key reference of wind: {model: gridded} needs the weather extra: "
            "pip install -e '.[weather]'"
        ) from None
    folder = GENERATED / "coverage"
    folder.mkdir(parents=True, exist_ok=True)

    def field(name: str, lat: Any, lon: Any, level: float, step: float, member: int) -> Any:
        height = 44_330.8 * (1.0 - (level / 1013.25) ** 0.190263) + 0.0 * lat
        return {"u": 3.0 + 0.0 * lat, "v": 1.0 + 0.0 * lat, "t": 288.0 - 0.0065 * height,
                "gh": height}[name]  # fmt: skip

    run = datetime.datetime(2026, 12, 24, 12, tzinfo=datetime.UTC)
    grib = write_grib2(
        folder / "forecast.grib2", field, lats=(48.0, 47.0), lons=(8.0, 9.0),
        levels=(1013.25, 900.0, 800.0), names=("u", "v", "t", "gh"), run=run,
    )  # fmt: skip
    d = copy.deepcopy(base)
    d["dispersions"] = {}  # the ramp's wind dispersions do not apply to a profile
    d["site"] = {"latitude_deg": 47.5, "longitude_deg": 8.5, "elevation_m": 0.0}
    d["wind"] = {"model": "gridded", "file": str(grib), "time_utc": "2026-12-24T12:00Z",
                 "member": "all"}  # fmt: skip
    d["atmosphere"] = {"model": "profile", "file": str(grib), "time_utc": "2026-12-24T12:00Z"}
    e = copy.deepcopy(d)
    del e["atmosphere"]
    e["site"] = {"latitude_deg": 46.81, "longitude_deg": 6.94, "elevation_m": 491.0}
    sounding = EXAMPLES / "weather" / "wyoming_example.txt"
    e["wind"] = {"model": "profile", "file": str(sounding), "format": "wyoming"}
    return [d, e]


def discover_scenario_keys() -> tuple[dict[str, list[str]], dict[str, list[str]]]:
    """Every mapping section of a scenario with the keys the reader accepts, and the options
    of every choice, recorded while the reader parses the coverage variants."""
    from dropsim.io import fields, scenario_reader

    reader = getattr(fields, "FieldReader", None)
    if reader is None or not hasattr(reader, "check_keys") or not hasattr(reader, "choice"):
        raise ExtensionError(
            "docs/_ext/dropsim_docs.py: dropsim.io.fields.FieldReader.check_keys/choice "
            "are gone; teach the key reference how the reader checks keys now"
        )
    with _recording(reader) as (sections, choices):
        for i, data in enumerate(coverage_variants(compact_example())):
            try:
                scenario_reader.parse_scenario(data, path=DOCS / "reference" / f"coverage-{i}.yaml")
            except ValueError as exc:
                raise ExtensionError(
                    f"docs/_ext/dropsim_docs.py: coverage scenario {i} (the compact example of "
                    f"docs/reference/scenario-keys.md, varied) no longer parses: {exc}"
                ) from None
    return sections, choices


def discover_vehicle_keys(tmp: Path) -> tuple[list[str], dict[str, list[str]]]:
    """The keys of a parafoil file, recorded while the reader loads one."""
    from dropsim.io.fields import FieldReader
    from dropsim.io.sections.vehicle import load_parafoil

    path = tmp / "coverage-vehicle.yaml"
    path.write_text("schema_version: 1\nname: coverage\nbase: slegers2011\n", "utf-8")
    with _recording(FieldReader) as (sections, choices):
        load_parafoil(path)
    path.unlink()
    return sections.get("", []), choices


# -- dataclass documentation -------------------------------------------------------------------


@dataclasses.dataclass
class KeyDoc:
    key: str
    type: str
    unit: str
    default: str
    allowed: str
    description: str


def _rst_to_md(text: str) -> str:
    text = re.sub(r":[\w:]+:`~?([^`<]*?)\s*<[^>]*>`", r"\1", text)
    text = re.sub(r":[\w:]+:`~?(?:[\w.]*\.)?([^`.]+)`", r"`\1`", text)
    text = text.replace("``", "`")
    text = text.replace("|", "\\|")
    return " ".join(text.split())


_TYPE_TEXT = re.compile(
    r"^(float|int|bool|str|ndarray|array|tuple|list|dict|mapping|sequence|\{|[A-Z]\w*$)"
)


def _field_docs(cls: type) -> dict[str, tuple[str, str]]:
    """field name -> (type text, description) from the class's numpydoc sections."""
    from numpydoc.docscrape import NumpyDocString

    order = [f.name for f in dataclasses.fields(cls)]
    out: dict[str, tuple[str, str]] = {}
    entries = []
    for klass in cls.__mro__:  # a subclass's own documentation first, then its bases'
        if dataclasses.is_dataclass(klass):
            doc = NumpyDocString(inspect.getdoc(klass) or "")
            entries += [*doc["Attributes"], *doc["Parameters"]]
    for entry in entries:
        type_text, desc = entry.type, " ".join(entry.desc)
        if not _TYPE_TEXT.match(type_text):  # "name : description" without a type
            type_text, desc = "", f"{type_text} {desc}".strip()
        names = [n.strip() for n in entry.name.split(",")]
        if len(names) == 1 and "..." in names[0]:
            lo, _, hi = (s.strip() for s in names[0].partition("..."))
            if lo in order and hi in order:
                names = order[order.index(lo) : order.index(hi) + 1]
        for n in names:
            out.setdefault(n, (type_text, desc))
    return out


def _format_default(value: Any, factor: float) -> str:
    if value is dataclasses.MISSING:
        return "required"
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f"`{value}`"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        v = value / factor
        return f"{v:.6g}" if math.isfinite(v) else str(v)
    return "see below" if dataclasses.is_dataclass(value) else repr(value)


def _allowed(hint: Any, type_text: str) -> str:
    origin = typing.get_origin(hint)
    if origin is typing.Literal:
        return ", ".join(f"`{a}`" for a in typing.get_args(hint))
    if origin in (typing.Union, types.UnionType):
        for arg in typing.get_args(hint):
            if typing.get_origin(arg) is typing.Literal:
                return ", ".join(f"`{a}`" for a in typing.get_args(arg))
    m = re.match(r"\{(.*)\}", type_text.strip())
    if m:
        return ", ".join(
            f"`{a.strip().strip(chr(34)).strip(chr(39))}`" for a in m.group(1).split(",")
        )
    return ""


def _type_name(hint: Any) -> str:
    origin = typing.get_origin(hint)
    if origin is typing.Literal:
        return "choice"
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        inner = " or ".join(_type_name(a) for a in args)
        return f"{inner} or null" if len(args) < len(typing.get_args(hint)) else inner
    if isinstance(hint, type):
        if dataclasses.is_dataclass(hint):
            return "mapping"
        return hint.__name__
    return str(hint)


def dataclass_keys(section: str) -> dict[str, KeyDoc]:
    """YAML key -> documentation for a section that mirrors a dataclass."""
    import importlib

    from dropsim.io.fields import yaml_name as field_yaml_name

    module, name, renames = DATACLASS_SECTIONS[section]
    cls = getattr(importlib.import_module(module), name)
    hints = typing.get_type_hints(cls)
    docs = _field_docs(cls)
    yaml_name: Callable[[str], tuple[str, float]] = field_yaml_name
    by_field = {v: k for k, v in renames.items()}
    out: dict[str, KeyDoc] = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        key, factor = yaml_name(f.name)
        key = by_field.get(f.name, key)
        type_text, desc = docs.get(f.name, ("", ""))
        default: Any = f.default
        if default is dataclasses.MISSING and f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        hint = hints.get(f.name)
        shown = _format_default(default, factor)
        if section == "guidance" and f.name in DERIVED_GUIDANCE:
            # the dataclass default is the paper's, used only by code that builds the
            # parameters itself; a scenario that leaves the key out gets the derived value
            shown = (
                f"derived ([rule](../model/guidance.md#derived-pattern-values); "
                f"in code {shown})"
            )
        if factor != 1.0:  # the file says degrees where the field is in radians
            desc = desc.replace("[rad/s]", "[deg/s in the file]").replace(
                "[rad]", "[deg in the file]"
            )
        allowed = _allowed(hint, type_text)
        kind = "choice" if allowed else _type_name(hint)
        out[key] = KeyDoc(
            key=key,
            type=kind,
            unit=unit_of(key),
            default=shown,
            allowed=allowed,
            description=_rst_to_md(desc),
        )
    return out


# -- rendering --------------------------------------------------------------------------------


def _table(rows: list[KeyDoc]) -> list[str]:
    lines = ["| key | type | unit | default | allowed | description |", "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| `{r.key}` | {r.type} | {r.unit or '-'} | {r.default} | {r.allowed or '-'} "
            f"| {r.description or '-'} |"
        )
    return lines


def _section_rows(
    section: str, keys: list[str], choices: Mapping[str, list[str]], problems: list[str]
) -> list[KeyDoc]:
    dc = dataclass_keys(section) if section in DATACLASS_SECTIONS else {}
    rows = []
    for key in keys:
        full = f"{section}.{key}" if section and not section.startswith("dist:") else key
        options = choices.get(_section_of(full), [])
        if key in dc:
            row = dc[key]
        elif (section, key) in MANUAL:
            kind, default, desc = MANUAL[(section, key)]
            row = KeyDoc(key, kind, unit_of(key), default, "", desc)
        else:
            problems.append(f"{section or 'top level'}: key {key!r} has no description")
            row = KeyDoc(key, "", unit_of(key), "", "", "")
        if options and not row.allowed:
            row.allowed = ", ".join(f"`{o}`" for o in options)
        rows.append(row)
    return rows


def _stale(section_keys: Mapping[str, list[str]], problems: list[str], scope: set[str]) -> None:
    for section, key in MANUAL:
        if section in scope and key not in section_keys.get(section, []):
            problems.append(f"{section or 'top level'}: documented key {key!r} is not accepted")


def scenario_reference() -> tuple[str, list[str]]:
    sections, choices = discover_scenario_keys()
    problems: list[str] = []
    lines = []
    ordered = [s for s in SCENARIO_SECTIONS if s in sections] + sorted(
        s for s in sections if s not in SCENARIO_SECTIONS
    )
    for section in ordered:
        title = SCENARIO_SECTIONS.get(section, section)
        lines += [f"### {title}", ""]
        if section == "parafoil":
            lines += [
                "Besides `base` and `file`, every [vehicle key](vehicle-keys.md).",
                "",
            ]
            keys = [k for k in sections[section] if k in ("base", "file")]
        else:
            keys = sections[section]
        lines += [*_table(_section_rows(section, keys, choices, problems)), ""]
    _stale(sections, problems, set(SCENARIO_SECTIONS) - {"vehicle"})
    return "\n".join(lines), problems


def vehicle_reference(tmp: Path) -> tuple[str, list[str]]:
    from dropsim.truth.parafoil import PARAFOIL_VARIANTS

    keys, _ = discover_vehicle_keys(tmp)
    problems: list[str] = []
    rows = _section_rows("vehicle", keys, {}, problems)
    names = sorted(PARAFOIL_VARIANTS)
    from dropsim.io.fields import yaml_name as _yaml_name
    from dropsim.truth.parafoil import REQUIRED_FIELDS

    required = {_yaml_name(f)[0] for f in REQUIRED_FIELDS}
    for r in rows:
        if r.key == "base":
            r.allowed = ", ".join(f"`{n}`" for n in names) + ", or a `.yaml` file"
        elif r.key in required:  # the default column shows slegers2011's value
            r.default = f"required, or from `base` (slegers2011: {r.default})"
    _stale({"vehicle": keys}, problems, {"vehicle"})
    lines = ["## Keys", "", *_table(rows), "", "## Variants", ""]
    base = PARAFOIL_VARIANTS.get("slegers2011")
    for n in names:
        v = PARAFOIL_VARIANTS[n]
        if base is None or v == base:
            lines.append(f"* `{n}`: the defaults above.")
            continue
        changed = [
            f"`{f.name}` = {getattr(v, f.name):g}"
            for f in dataclasses.fields(v)
            if getattr(v, f.name) != getattr(base, f.name) and isinstance(getattr(v, f.name), float)
        ]
        lines.append(f"* `{n}`: `slegers2011` with {', '.join(changed) or 'other changes'}.")
    return "\n".join(lines) + "\n", problems


def write_references() -> None:
    GENERATED.mkdir(exist_ok=True)
    text, problems = scenario_reference()
    (GENERATED / "scenario_keys.md").write_text(text, "utf-8")
    vtext, vproblems = vehicle_reference(GENERATED)
    (GENERATED / "vehicle_keys.md").write_text(vtext, "utf-8")
    for p in problems + vproblems:
        logger.warning(
            "key reference: %s (describe it in docs/_ext/dropsim_docs.py MANUAL or in the "
            "dataclass's docstring)",
            p,
            type="dropsim",
        )


def _builder_inited(app: Sphinx) -> None:
    write_references()
    write_cli_reference()
    names = run_examples()
    logger.info("dropsim_docs: ran %d examples: %s", len(names), ", ".join(names))


class _ExpectedEmptyGlob(pylogging.Filter):
    """Each folder's index lists its pages in reading order and ends with a glob, so that a
    page added later needs no index edit; until one is added the glob matches nothing, which
    Sphinx reports (without a warning type that ``suppress_warnings`` could name)."""

    def filter(self, record: pylogging.LogRecord) -> bool:
        return "toctree glob pattern '*' didn't match any documents" not in record.getMessage()


def setup(app: Sphinx) -> dict[str, Any]:
    pylogging.getLogger("sphinx.sphinx.directives.other").addFilter(_ExpectedEmptyGlob())
    app.connect("builder-inited", _builder_inited)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
