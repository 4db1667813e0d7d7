"""The files a scenario names, as read: each file's digest and the values read from them."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "FromFiles",
    "InputFile",
    "input_files_digest",
]


@dataclass(frozen=True, kw_only=True)
class InputFile:
    """A file a scenario names (a sounding, an ensemble member, a vehicle file), as read.

    Attributes
    ----------
    key : str
        The scenario key that names it (``wind.file``, ``wind.members``, ``parafoil``; a
        file named inside another is ``parafoil:base``).
    name : str
        What the key resolves to: the file's name relative to the scenario file's folder
        ('/'-separated, normalised), or its absolute path where the scenario gives one.
    sha256 : str
        SHA-256 of the file's bytes (hex).
    size_bytes : int
        The file's size.
    path : str
        Where it was read: the file itself, or a campaign folder's copy of it.
    """

    key: str
    name: str
    sha256: str
    size_bytes: int
    path: str = field(default="", compare=False)


def input_files_digest(files: Sequence[InputFile]) -> str:
    """SHA-256 (hex) of a scenario's input files: of their keys, names and digests, in the
    order the scenario names them (the one digest its resolved text records)."""
    listing = [[f.key, f.name, f.sha256] for f in files]
    canonical = json.dumps(listing, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


@dataclass(frozen=True, kw_only=True)
class FromFiles:
    """A value of a scenario read from input files, and the keys that named them.

    A resolved scenario writes ``keys`` (as the scenario wrote them, e.g.
    ``{"file": "soundings/site.csv"}``) in ``section`` instead of the value's data, as long
    as the scenario still holds this very value (compared by identity: a value replaced in
    code, a budget's calm wind say, is written out in full).

    Attributes
    ----------
    section : str
        The scenario section (``wind``, ``atmosphere``).
    keys : mapping
        The keys of that section that name the files, with their values as written.
    value : object
        The value they were read into (a ``ProfileWind``, the ensemble's members, an
        ``Atmosphere``).
    """

    section: str
    keys: Mapping[str, Any]
    value: object = field(compare=False)
