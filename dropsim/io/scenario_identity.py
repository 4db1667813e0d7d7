"""A campaign's stored scenario: its resolved text read back, the drop identity and its digest,
the keys that changed, and a scenario read with a new wind.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from dropsim.io.fields import (
    INPUT_FILES_KEY,
    FieldReader,
    ScenarioError,
    join_key,
    read_yaml,
    reading_own_text,
)
from dropsim.io.input_files import InputSource
from dropsim.io.safe_yaml import (
    YamlFileError,
    parse_yaml,
)
from dropsim.io.scenario_reader import parse_scenario, parse_scenario_document
from dropsim.io.scenario_writer import ScenarioDumper, scenario_mapping
from dropsim.io.weather import weather_file_kind
from dropsim.scenario import (
    Scenario,
    input_files_digest,
)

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
        (:func:`dropsim.io.campaign_folder.read_input_copies`): a scenario that names files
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
        with reading_own_text():
            return parse_scenario_document(
                data, path=Path(source), display=source, text=stored_text, plugins=()
            )
    r = FieldReader(source, Path(source).parent)
    m = r.mapping(recorded, INPUT_FILES_KEY)
    r.check_keys(m, INPUT_FILES_KEY, ("files", "sha256"), ("files", "sha256"))
    n = r.integer(m["files"], join_key(INPUT_FILES_KEY, "files"))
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
    with reading_own_text():
        return parse_scenario_document(
            data, path=Path(source), display=source, text=stored_text, plugins=(), copies=copies
        )


def drop_identity_text(scenario: Scenario) -> str:
    """The resolved scenario without what no drop depends on (the ``campaign`` defaults).

    Two scenarios with the same text here fly the same drop for the same (root seed, drop
    index), whatever their comments, formatting or key order: this is what a resumed
    campaign compares.
    """
    mapping = {k: v for k, v in scenario_mapping(scenario).items() if k not in _NOT_DROP_IDENTITY}
    header = f"# dropsim drop identity (resolved scenario): {scenario.name}\n"
    return header + yaml.dump(mapping, Dumper=ScenarioDumper, sort_keys=False, width=96)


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
                walk(a.get(k, _MISSING), b.get(k, _MISSING), join_key(key, str(k)))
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


def _new_wind_section(w: Path, data: dict[Any, Any]) -> dict[str, Any]:
    """The wind section a re-plan's wind file stands for: a sounding (CSV, Wyoming, EOL cls)
    as ``{model: profile, file}``, a GRIB or netCDF forecast as ``{model: gridded, file}``
    at the scenario's own ``wind.time_utc``, or the YAML wind section the file holds."""
    if w.suffix.lower() == ".csv" or weather_file_kind(w) == "sounding":
        if not w.is_file():
            raise ScenarioError(str(w), "", "no such sounding file (expected a CSV file)")
        return {"model": "profile", "file": str(w.resolve())}
    if weather_file_kind(w) == "gridded":
        old = data.get("wind")
        when = old.get("time_utc") if isinstance(old, dict) else None
        if when is None:
            raise ScenarioError(
                str(w),
                "wind",
                "a forecast file needs the drop's time (expected the "
                "scenario's wind.time_utc, or a YAML wind section {model: gridded, file, "
                "time_utc})",
            )
        return {"model": "gridded", "file": str(w.resolve()), "time_utc": when}
    doc, _ = read_yaml(w)
    section = doc.get("wind") if isinstance(doc, dict) and "wind" in doc else doc
    if not isinstance(section, dict) or "model" not in section:
        raise ScenarioError(str(w), "wind", "expected a wind section (a mapping with model: ...)")
    section = dict(section)
    if section.get("file") is not None:  # relative to the wind file's folder
        section["file"] = str((w.parent / str(section["file"])).resolve())
    return section


def scenario_with_wind(
    path: str | Path, wind_path: str | Path, *, plugins: Sequence[str] = ()
) -> tuple[Scenario, list[str]]:
    """A scenario file read with its forecast replaced by a new wind (a re-plan's).

    ``wind_path`` is a sounding (a CSV, Wyoming or EOL cls file, read as ``wind: {model:
    profile, file: ...}``), a GRIB or netCDF forecast (read as ``wind: {model: gridded,
    ...}`` at the scenario's ``wind.time_utc``) or a YAML file holding a ``wind`` section
    (or the section itself). The section replaces the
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
    data, _ = read_yaml(p)
    if not isinstance(data, dict):
        return parse_scenario(data, path=p), []  # its own error
    section = _new_wind_section(w, data)
    old = data.get("wind")
    if isinstance(old, dict) and "gusts" in old and "gusts" not in section:
        section["gusts"] = old["gusts"]
    changed = dict(data)
    changed["wind"] = section
    dispersions = data.get("dispersions")
    if isinstance(dispersions, dict) and isinstance(dispersions.get("wind"), dict):
        changed["dispersions"] = {
            **dispersions,
            "wind": _wind_group_following(dispersions["wind"], section),
        }
    notes = _own_wind_notes(p, data)
    text = yaml.safe_dump(changed, sort_keys=False)
    return parse_scenario(changed, path=p, text=text, plugins=plugins), notes


def _wind_group_following(group: dict[str, Any], section: Mapping[str, Any]) -> dict[str, Any]:
    """``dispersions.wind`` with the ``mean`` of each distribution whose key the new wind
    ``section`` gives set to that value."""
    followed = {}
    for key, dist in group.items():
        if isinstance(dist, dict) and "mean" in dist and key in section:
            dist = {**dist, "mean": section[key]}
        followed[key] = dist
    return followed


def _own_wind_notes(p: Path, data: Mapping[str, Any]) -> list[str]:
    """A line for each wind the scenario ``p`` states itself, which a new forecast does not
    change: the guidance's assumed wind and the prior wind."""
    notes = []
    guidance = data.get("guidance")
    if isinstance(guidance, dict) and any(k.startswith("assumed_wind_") for k in guidance):
        notes.append(
            f"{p}: guidance's assumed wind is the scenario's own, not the forecast's: kept "
            "under the new wind"
        )
    prior = data.get("prior")
    if isinstance(prior, dict) and isinstance(prior.get("wind"), dict):
        notes.append(f"{p}: prior.wind is the scenario's own, not the forecast: kept")
    return notes
