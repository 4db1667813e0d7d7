"""The ``sweep`` section of a scenario file: its keys, their check, and the law variants.

``dropsim validate`` checks the section here (:func:`check_sweep_section`), each law's
guidance keys included, and :mod:`dropsim.io.sweep_yaml` builds the sweep from the section
this module reads (docs/guide/sweeps.md#the-sweep-section).
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from dropsim.errors import ParameterError
from dropsim.gnc.guidance import GUIDANCE_LAWS, guidance_law
from dropsim.io.fields import FieldReader
from dropsim.io.sections.guidance import guidance_keys, guidance_section, law_allowed

__all__ = [
    "MAX_GRID_POINTS",
    "MAX_LAWS",
    "RATIO_KEY",
    "Axis",
    "LawVariant",
    "SweepError",
    "check_label",
    "check_sweep_section",
    "grid_values",
    "guidance_mapping",
    "law_variant",
    "sweep_section",
]


#: The pseudo-key of the wind speed in units of the trim horizontal airspeed, W / Vh.
RATIO_KEY = "wind_to_airspeed_ratio"
#: Most grid points of one sweep (all axes together).
MAX_GRID_POINTS = 10_000
#: Most laws of one sweep.
MAX_LAWS = 50
_KEY = re.compile(r"[a-z][a-z0-9_]*(\.[a-z][a-z0-9_]*)*")
_LABEL = re.compile(r"[A-Za-z0-9][A-Za-z0-9_\-]{0,39}")
_SWEEP_KEYS = ("laws", "vary", "vary_mean", "drops")


class SweepError(ValueError):
    """A sweep that cannot be set up; ``str(error)`` is one line, ``<key>: <reason>``.

    Attributes
    ----------
    key : str
        Where: a dotted key of the file (``sweep.vary.wind.speed_mps``), an option
        (``--law``) or the file itself.
    reason : str
        What was wrong and what was expected.
    """

    def __init__(self, key: str, reason: str) -> None:
        self.key = key
        self.reason = reason
        super().__init__(f"{key}: {reason}")


# -- grid --------------------------------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class Axis:
    """One swept key and its grid values.

    Attributes
    ----------
    key : str
        A dotted scenario key (``wind.speed_mps``) or :data:`RATIO_KEY`; values are in the
        key's own unit (degrees for a ``_deg`` key).
    values : tuple of float
        The grid, in order.
    mean_only : bool
        False: the key is fixed at each value (``--vary``); True: a dispersed quantity's
        mean is moved to it (``--vary-mean``).
    """

    key: str
    values: tuple[float, ...]
    mean_only: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.key, str) or not _KEY.fullmatch(self.key):
            raise SweepError(
                f"{self.key!r}",
                f"expected a dotted scenario key such as wind.speed_mps "
                f"(lower-case words joined by '.') or {RATIO_KEY}",
            )
        if not self.values:
            raise SweepError(self.key, "expected at least one grid value")
        for v in self.values:
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise SweepError(self.key, f"expected finite grid values, got {v!r}")
        if len(set(self.values)) != len(self.values):
            raise SweepError(self.key, "the grid repeats a value")

    @property
    def column(self) -> str:
        """The sweep table's column of this axis's value: ``point_<key>``."""
        return f"point_{self.key}"

    @property
    def flag(self) -> str:
        """The command-line option that sets such an axis."""
        return "--vary-mean" if self.mean_only else "--vary"


def grid_values(spec: str, key: str) -> tuple[float, ...]:
    """``START:STOP:N`` (N values, ends included) or ``V1,V2,...``."""
    try:
        if ":" in spec:
            parts = spec.split(":")
            if len(parts) != 3:
                raise ValueError
            start, stop, n_text = float(parts[0]), float(parts[1]), parts[2].strip()
            n = int(n_text)
            if str(n) != n_text.lstrip("+") or n < 1:
                raise ValueError
            if n == 1:
                if start != stop:
                    raise SweepError(key, f"one grid value needs START = STOP, got {spec!r}")
                return (start,)
            if n > MAX_GRID_POINTS:
                raise SweepError(key, f"at most {MAX_GRID_POINTS} grid values, got {n}")
            step = (stop - start) / (n - 1)
            # printed to 12 significant digits so that 0:1.5:11 gives 0.15, not 0.15000000000000002
            return tuple(float(f"{start + i * step:.12g}") for i in range(n))
        return tuple(float(v) for v in spec.split(","))
    except SweepError:
        raise
    except ValueError:
        raise SweepError(
            key, f"expected START:STOP:N (N an integer >= 1) or a list V1,V2,..., got {spec!r}"
        ) from None


@dataclass(frozen=True, kw_only=True)
class LawVariant:
    """A law flown at every grid point: a label and the guidance keys it changes.

    Attributes
    ----------
    label : str
        The ``law`` column of the sweep table.
    law : str
        The guidance law's registered name.
    changes : mapping
        Guidance keys (the file's spelling) that replace the scenario's own.
    """

    label: str
    law: str
    changes: Mapping[str, Any]


# -- the section ------------------------------------------------------------------------------


def guidance_mapping(node: Any, law: LawVariant, plugins: Sequence[str] = ()) -> dict[str, Any]:
    """The guidance section of a law variant: the file's keys that the law reads, then the
    variant's changes."""
    base = dict(node) if isinstance(node, Mapping) else {}
    base_law = base.get("law", "slegers2011")
    if law.law != base_law:
        if ":" in law.law and not law_allowed(law.law, plugins):
            accepted: set[str] = set()  # not imported: the scenario reader says how to allow it
        else:
            try:
                accepted = set(guidance_keys(guidance_law(law.law)))
            except ParameterError as exc:
                raise SweepError(f"sweep.laws.{law.label}.law", exc.reason) from None
        base = {k: v for k, v in base.items() if k in accepted}
    return {**base, **law.changes, "law": law.law}


def law_variant(label: str, entry: Mapping[str, Any], base_law: str) -> LawVariant:
    law = entry.get("law", label if label in GUIDANCE_LAWS else base_law)
    if not isinstance(law, str):
        raise SweepError(f"sweep.laws.{label}.law", f"expected a law's name, got {law!r}")
    return LawVariant(label=label, law=law, changes={k: v for k, v in entry.items() if k != "law"})


def check_label(label: Any, where: str) -> str:
    if not isinstance(label, str) or not _LABEL.fullmatch(label):
        raise SweepError(
            where,
            f"a law's label must be a short name (letters, digits, '_' and '-', at most "
            f"40 characters), got {label!r}",
        )
    return label


def sweep_section(node: Any, where: str) -> dict[str, Any]:
    """The ``sweep`` section of a scenario file, checked: ``laws`` (label -> guidance keys),
    ``vary`` and ``vary_mean`` (key -> ``START:STOP:N`` or a list of values) and ``drops``.

    Raises
    ------
    SweepError
        ``"<key>: <what was expected>"`` (the caller adds the file).
    """
    if node is None:
        return {}
    if not isinstance(node, Mapping):
        raise SweepError(where, f"expected a mapping of keys, got {node!r}")
    out: dict[str, Any] = {}
    for k in node:
        if k not in _SWEEP_KEYS:
            raise SweepError(
                f"{where}.{k}", f"unknown key (expected one of: {', '.join(_SWEEP_KEYS)})"
            )
    if node.get("laws") is not None:
        out["laws"] = _laws(node["laws"], f"{where}.laws")
    for name, mean_only in (("vary", False), ("vary_mean", True)):
        if node.get(name) is not None:
            out[name] = _axes(node[name], f"{where}.{name}", mean_only)
    if "drops" in node:
        drops = node["drops"]
        if isinstance(drops, bool) or not isinstance(drops, int) or drops < 1:
            raise SweepError(f"{where}.drops", f"expected an integer >= 1, got {drops!r}")
        out["drops"] = drops
    return out


def _laws(laws: Any, where: str) -> dict[str, dict[str, Any]]:
    """``sweep.laws`` (at ``where``): label -> the guidance keys the law changes."""
    if not isinstance(laws, Mapping) or not laws:
        raise SweepError(where, "expected a mapping of labels to guidance keys")
    if len(laws) > MAX_LAWS:
        raise SweepError(where, f"at most {MAX_LAWS} laws, got {len(laws)}")
    checked = {}
    for label, entry in laws.items():
        check_label(label, where)
        if entry is None:
            entry = {}
        if not isinstance(entry, Mapping) or not all(isinstance(k, str) for k in entry):
            raise SweepError(
                f"{where}.{label}", f"expected a mapping of guidance keys (or {{}}), got {entry!r}"
            )
        checked[label] = dict(entry)
    return checked


def _axes(grid: Any, where: str, mean_only: bool) -> list[Axis]:
    """``sweep.vary`` or ``sweep.vary_mean`` (at ``where``): key -> ``START:STOP:N`` or a
    list of values."""
    if not isinstance(grid, Mapping) or not grid:
        raise SweepError(where, "expected a mapping of keys to START:STOP:N")
    axes = []
    for key, spec in grid.items():
        if isinstance(spec, list):
            values = tuple(spec)
        elif isinstance(spec, str):
            try:
                values = grid_values(spec, str(key))
            except SweepError as exc:
                raise SweepError(f"{where}.{exc.key}", exc.reason) from None
        else:
            raise SweepError(
                f"{where}.{key}", f"expected START:STOP:N or a list of values, got {spec!r}"
            )
        try:
            axes.append(Axis(key=str(key), values=values, mean_only=mean_only))
        except SweepError as exc:
            raise SweepError(where, str(exc)) from None
    return axes


def check_sweep_section(r: FieldReader, top: Mapping[str, Any], plugins: Sequence[str]) -> None:
    """Check ``sweep:`` (docs/guide/sweeps.md#the-sweep-section), each law's guidance keys
    included, so that ``dropsim validate`` finds its mistakes before a sweep flies."""
    m = r.mapping(top["sweep"], "sweep", optional=True)
    r.check_keys(m, "sweep", ("laws", "vary", "vary_mean", "drops"), ())
    try:
        section = sweep_section(m, "sweep")
        given = r.mapping(top.get("guidance"), "guidance", optional=True)
        base_law = given.get("law", "slegers2011")
        for label, entry in section.get("laws", {}).items():
            merged = guidance_mapping(given, law_variant(label, entry, base_law), plugins)
            guidance_section(r, merged, f"sweep.laws.{label}", plugins)
    except SweepError as exc:
        raise r.error(exc.key, exc.reason) from None


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("sweep", "vary"): (
        "mapping",
        "none",
        (
            "Keys fixed at each grid value, as `KEY: START:STOP:N` (a string) or a list of "
            "values; a dispersed quantity's dispersion is removed. `wind_to_airspeed_ratio` is "
            "`wind.speed_mps` in units of the trim Vh. The command line's `--vary` replaces it."
        ),
    ),
    ("sweep", "vary_mean"): (
        "mapping",
        "none",
        (
            "Dispersed quantities whose mean moves to each grid value, spread kept (same form "
            "as `vary`); the command line's `--vary-mean` replaces it."
        ),
    ),
    ("sweep", "laws"): (
        "mapping",
        "the scenario's law",
        (
            "Label -> guidance keys that change the scenario's `guidance` (`{}`: as it is; "
            "`law:` another law, whose own keys only are kept; a label that is a law's name "
            "flies that law). The command line's `--law` picks labels or law names."
        ),
    ),
    ("sweep", "drops"): (
        "int",
        "`campaign.drops`",
        "Drops per grid point and law; `--drops` overrides it.",
    ),
}
