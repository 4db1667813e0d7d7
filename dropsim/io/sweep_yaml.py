"""Sweeps of a scenario file: a grid of values of some of its keys, times guidance laws.

A sweep is made of the scenario file and changes to it, never of code: each grid point and
law is the file's own data with a few keys set, read again by the scenario reader, so every
value is checked as in any scenario and each point's campaign stores the text it flew.

* ``--vary KEY=START:STOP:N`` fixes the key at each grid value. When the key is a dispersed
  quantity's (``wind.speed_mps`` for ``dispersions.wind.speed_mps``, ``release.north_m`` for
  ``dispersions.release.north_offset_m``), its dispersion is removed, and the sweep says so.
* ``--vary-mean KEY=START:STOP:N`` shifts the mean of a dispersed quantity and keeps its
  spread (a normal's ``mean``, a uniform's centre, a fixed value; for a release offset the
  nominal release point moves), so drop ``i`` is offset from the mean by the same draw at
  every point.
* ``wind_to_airspeed_ratio`` stands for ``wind.speed_mps`` in units of the parafoil's trim
  horizontal airspeed Vh (the ratio W / Vh of the impacts table's column of that name).
* A law is a guidance section: ``slegers2011``, ``spiral``, ``constant_rate_turn`` (any
  registered law name), or a label of the file's ``sweep.laws`` with the guidance keys it
  changes (``adaptive: {frame: estimated_wind, ...}``).

The random numbers are common to every point and law: every campaign has the same root seed
and drop ids, and a drop's draws depend only on (root seed, drop id, quantity)
(:mod:`dropsim.scenario`), so drop ``i`` meets the same release, wind and sensor errors
everywhere except in the swept key. See ``docs/guide/sweeps.md``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from dropsim.gnc.guidance import GUIDANCE_LAWS
from dropsim.io.fields import ScenarioError
from dropsim.io.scenario_reader import load_scenario, parse_scenario, read_scenario_data
from dropsim.io.sections.sweep import (
    MAX_GRID_POINTS,
    MAX_LAWS,
    RATIO_KEY,
    Axis,
    LawVariant,
    SweepError,
    check_label,
    grid_values,
    guidance_mapping,
    law_variant,
    sweep_section,
)
from dropsim.scenario import DISPERSED, DispersedQuantity, Scenario

__all__ = [
    "MAX_GRID_POINTS",
    "RATIO_KEY",
    "Axis",
    "LawVariant",
    "SweepDesign",
    "SweepError",
    "SweepPoint",
    "load_sweep",
    "parse_axis",
    "set_key",
    "unshared",
]


def parse_axis(text: str, *, mean_only: bool = False) -> Axis:
    """An :class:`Axis` from the command line's ``KEY=START:STOP:N`` (or ``KEY=V1,V2,...``).

    Raises
    ------
    SweepError
        A malformed option, a key that is not a dotted key, a bad grid.
    """
    flag = "--vary-mean" if mean_only else "--vary"
    key, sep, spec = str(text).partition("=")
    key = key.strip()
    if not sep or not key or not spec.strip():
        raise SweepError(flag, f"expected KEY=START:STOP:N, got {text!r}")
    try:
        return Axis(key=key, values=grid_values(spec.strip(), key), mean_only=mean_only)
    except SweepError as exc:
        raise SweepError(f"{flag} {exc.key}", exc.reason) from None


@dataclass(frozen=True, kw_only=True)
class SweepPoint:
    """One grid point.

    Attributes
    ----------
    index : int
        Its place in the grid (the first axis varies slowest).
    values : tuple of (str, float)
        Each axis's key and value at this point.
    """

    index: int
    values: tuple[tuple[str, float], ...]

    def label(self) -> str:
        """``key=value key=value`` for people."""
        return " ".join(f"{k}={v:g}" for k, v in self.values)


# -- the design --------------------------------------------------------------------------------


def unshared(node: Any) -> Any:
    """A copy of a parsed document in which no two keys share a mapping or a list (YAML
    aliases do), so that setting one key changes no other; the reader bounds what aliases
    add, so the copy is bounded too."""
    if isinstance(node, Mapping):
        return {k: unshared(v) for k, v in node.items()}
    if isinstance(node, list):
        return [unshared(v) for v in node]
    return node


def _describe_dist(node: Any) -> str:
    if isinstance(node, Mapping):
        return "{" + ", ".join(f"{k}: {v}" for k, v in node.items()) + "}"
    return repr(node)


def _quantity(key: str) -> tuple[DispersedQuantity, tuple[str, ...]] | None:
    """The dispersed quantity whose nominal is the scenario key ``key``, and the keys of its
    dispersion under ``dispersions.<group>`` (both spellings of a direction)."""
    group, _, leaf = key.rpartition(".")
    for q in DISPERSED:
        if q.from_wind_section or q.group != group:
            continue
        spellings = tuple(k for k in (q.yaml_key, q.from_key) if k)
        nominal = tuple(k.replace("_offset_m", "_m") for k in spellings) if q.offset else spellings
        if leaf in nominal:
            return q, spellings
    return None


def _wrong_wind(axis: Axis, q: DispersedQuantity) -> str:
    """Why ``axis`` cannot be swept with this scenario's kind of wind, and what can be."""
    if q.group == "forecast":
        return (
            f"{axis.key}: acts on a wind profile (wind.model: profile or ensemble), and this "
            "scenario's wind is a ramp: vary wind.speed_mps or wind_to_airspeed_ratio instead"
        )
    return (
        f"{axis.key}: this scenario's wind is a profile (a sounding or table: every altitude "
        f"has its own speed and direction), so there is no single {q.yaml_key} to fix; to "
        "scale every speed of the profile, disperse dispersions.forecast.speed_scale and sweep "
        "its mean (--vary-mean forecast.speed_scale=START:STOP:N), or give the wind as "
        "wind.model: ramp"
    )


def _other_spelling(leaf: str) -> str | None:
    if leaf.endswith("towards_deg"):
        return leaf[: -len("towards_deg")] + "from_deg"
    if leaf.endswith("from_deg"):
        return leaf[: -len("from_deg")] + "towards_deg"
    return None


def set_key(data: dict[str, Any], key: str, value: float, where: str) -> None:
    """Set the dotted ``key`` of the raw document (creating missing sections); a direction
    replaces its other spelling (``from_deg`` for ``towards_deg``)."""
    node: Any = data
    parts = key.split(".")
    for i, part in enumerate(parts[:-1]):
        child = node.get(part)
        if child is None:
            child = node[part] = {}
        if not isinstance(child, dict):
            path = ".".join(parts[: i + 1])
            raise SweepError(
                where,
                f"cannot set {key}: {path} is {child!r} in the file, not a mapping of keys",
            )
        node = child
    leaf = parts[-1]
    other = _other_spelling(leaf)
    if other is not None and other in node:
        value = (value + 180.0) % 360.0 if isinstance(value, float) else value
        node[other] = value
        return
    node[leaf] = value


def _shift_mean(node: Any, value: float, where: str) -> Any:
    """A distribution mapping with its mean moved to ``value``, spread kept."""
    if isinstance(node, int | float) and not isinstance(node, bool):
        return value
    if not isinstance(node, Mapping):
        raise SweepError(where, f"expected a distribution mapping, got {node!r}")
    out = dict(node)
    kind = out.get("distribution")
    if kind == "normal":
        out["mean"] = value
    elif kind == "uniform":
        low, high = float(out["low"]), float(out["high"])
        shift = value - 0.5 * (low + high)
        out["low"], out["high"] = low + shift, high + shift
    elif kind == "fixed":
        out["value"] = value
    else:
        raise SweepError(
            where,
            f"--vary-mean moves the mean of a normal, uniform or fixed distribution, "
            f"not of {kind!r}",
        )
    return out


@dataclass(frozen=True)
class SweepDesign:
    """A scenario file, the axes of its grid and the laws flown at every point.

    Use :func:`load_sweep`; :meth:`scenario` gives the scenario of one point and law.

    Attributes
    ----------
    path : Path
        The scenario file.
    text : str
        Its text.
    data : dict
        Its parsed document (never modified).
    base : Scenario
        The scenario as the file gives it.
    axes : tuple of Axis
    laws : tuple of LawVariant
    points : tuple of SweepPoint
        The grid: every combination of the axes' values, first axis slowest.
    n_drops : int or None
        The file's ``sweep.drops`` (``None``: not given).
    notes : tuple of str
        What the sweep changes besides the swept values (removed dispersions, a forecast
        that does not follow), one line each, for the command to print.
    plugins : tuple of str
    """

    path: Path
    text: str
    data: dict[str, Any]
    base: Scenario
    axes: tuple[Axis, ...]
    laws: tuple[LawVariant, ...]
    points: tuple[SweepPoint, ...]
    n_drops: int | None
    notes: tuple[str, ...]
    plugins: tuple[str, ...] = ()
    _built: dict[tuple[int, str], Scenario] = field(default_factory=dict, compare=False, repr=False)

    def scenario(self, point: SweepPoint, law: LawVariant) -> Scenario:
        """The scenario of one grid point flown by one law (built once, then kept).

        Raises
        ------
        SweepError
            The changed document is not a valid scenario (the message names the point), or
            its truth depends on the guidance law.
        """
        built = self._built.get((point.index, law.label))
        if built is None:
            built = self._built[(point.index, law.label)] = self._build(point, law)
        return built

    def _build(self, point: SweepPoint, law: LawVariant) -> Scenario:
        where = f"{self.path}: sweep point {point.label()}, law {law.label}"
        data = unshared(self.data)
        data.pop("sweep", None)
        data["guidance"] = guidance_mapping(data.get("guidance"), law, self.plugins)
        for axis, (_, value) in zip(self.axes, point.values, strict=True):
            self._apply(data, axis, value, where)
        header = (
            f"# dropsim sweep of {self.path} ({self.base.name}): point {point.index} "
            f"({point.label()}), law {law.label}\n"
        )
        text = header + yaml.safe_dump(data, sort_keys=False, width=96)
        try:
            sc = parse_scenario(data, path=self.path, text=text, plugins=self.plugins)
        except ScenarioError as exc:
            raise SweepError(where, str(exc)) from None
        why = sc.truth_law_dependence()
        if why:
            raise SweepError(str(self.path), f"a sweep needs a truth that no law changes: {why}")
        return sc

    def _apply(self, data: dict[str, Any], axis: Axis, value: float, where: str) -> None:
        key = axis.key
        if key == RATIO_KEY:
            key, value = "wind.speed_mps", value * self.base.trim_Vh_mps
        found = _quantity(key)
        wind = self.base.nominal.wind
        if found is not None and found[0].winds and not isinstance(wind, found[0].winds):
            raise SweepError(where, _wrong_wind(axis, found[0]))
        if not axis.mean_only:
            set_key(data, key, value, where)
            if found is not None:
                q, spellings = found
                group = (data.get("dispersions") or {}).get(q.group)
                if isinstance(group, dict):
                    for k in spellings:
                        group.pop(k, None)
            return
        if found is None:
            raise SweepError(where, f"--vary-mean {axis.key}: not a dispersed quantity's key")
        q, spellings = found
        group = (data.get("dispersions") or {}).get(q.group)
        given = [k for k in spellings if isinstance(group, dict) and k in group]
        if not given:
            raise SweepError(
                where,
                f"--vary-mean {axis.key}: the scenario does not disperse it (no "
                f"dispersions.{q.group}.{spellings[0]}); use --vary to fix it",
            )
        assert isinstance(group, dict)
        if q.group != "forecast":  # (a forecast's factors act on the profile: no nominal key)
            set_key(data, key, value, where)  # the nominal (and so a forecast prior) follows
        if not q.offset:
            k = given[0]
            mean = value if k == key.rpartition(".")[2] else (value + 180.0) % 360.0
            group[k] = _shift_mean(group[k], mean, f"{where}: dispersions.{q.group}.{k}")


def load_sweep(
    path: str | Path,
    *,
    axes: Sequence[Axis] = (),
    laws: Sequence[str] = (),
    plugins: Sequence[str] = (),
) -> SweepDesign:
    """Read a scenario file and set up its sweep.

    Parameters
    ----------
    path : str or Path
        The scenario file.
    axes : sequence of Axis
        The grid (the command line's ``--vary`` / ``--vary-mean``); empty: the file's
        ``sweep.vary`` and ``sweep.vary_mean``.
    laws : sequence of str
        Labels of ``sweep.laws`` or registered law names; empty: every label of
        ``sweep.laws``, or the scenario's own law.
    plugins : sequence of str
        Modules from which a guidance law outside dropsim may be loaded (``--plugin``).

    Returns
    -------
    SweepDesign
        Every point's scenario is built once here, so that a bad point, a law the file
        cannot fly or a truth that depends on the law is refused before anything flies.

    Raises
    ------
    SweepError, dropsim.io.fields.ScenarioError
    """
    p = Path(path)
    base = load_scenario(p, plugins=plugins)
    data, text = read_scenario_data(p)
    section = sweep_section(data.get("sweep"), "sweep")
    chosen_axes = tuple(axes) or (*section.get("vary", ()), *section.get("vary_mean", ()))
    if not chosen_axes:
        raise SweepError(
            str(p), "nothing to sweep: give --vary KEY=START:STOP:N (or the file's sweep.vary)"
        )
    keys = [("wind.speed_mps" if a.key == RATIO_KEY else a.key) for a in chosen_axes]
    if len(set(keys)) != len(keys):
        raise SweepError(str(p), f"a key is swept twice ({', '.join(keys)})")
    n_points = math.prod(len(a.values) for a in chosen_axes)
    if n_points > MAX_GRID_POINTS:
        raise SweepError(str(p), f"at most {MAX_GRID_POINTS} grid points, got {n_points}")
    guidance = data.get("guidance")
    base_law = (
        guidance.get("law", "slegers2011") if isinstance(guidance, Mapping) else "slegers2011"
    )
    defined = section.get("laws", {})
    names = list(laws) or list(defined) or [base_law]
    if len(set(names)) != len(names):
        raise SweepError("--law", f"a law is named twice ({', '.join(names)})")
    if len(names) > MAX_LAWS:
        raise SweepError("--law", f"at most {MAX_LAWS} laws, got {len(names)}")
    variants = [_law_of(name, defined, base_law) for name in names]
    points = tuple(
        SweepPoint(index=i, values=tuple(zip((a.key for a in chosen_axes), combo, strict=True)))
        for i, combo in enumerate(itertools.product(*(a.values for a in chosen_axes)))
    )
    notes = [line for axis in chosen_axes for line in _axis_notes(axis, data, base)]
    design = SweepDesign(
        path=p,
        text=text,
        data=data,
        base=base,
        axes=chosen_axes,
        laws=tuple(variants),
        points=points,
        n_drops=section.get("drops"),
        notes=tuple(notes),
        plugins=tuple(plugins),
    )
    for point in design.points:  # every error before anything flies
        for variant in design.laws:
            design.scenario(point, variant)
    return design


def _law_of(name: str, defined: Mapping[str, Any], base_law: str) -> LawVariant:
    """The law ``name`` of ``--law`` (or of the file): a label of ``sweep.laws`` or a
    registered law."""
    check_label(name, "--law")
    if name in defined:
        return law_variant(name, defined[name], base_law)
    if name not in GUIDANCE_LAWS:
        valid = ", ".join([*defined, *(n for n in GUIDANCE_LAWS if n not in defined)])
        raise SweepError(f"--law {name}", f"not a law of sweep.laws nor a guidance law ({valid})")
    return LawVariant(label=name, law=name, changes={})


def _axis_notes(axis: Axis, data: Mapping[str, Any], base: Scenario) -> list[str]:
    """What sweeping ``axis`` changes besides its values, one line each."""
    notes = []
    key = "wind.speed_mps" if axis.key == RATIO_KEY else axis.key
    unit = f" (x Vh = {base.trim_Vh_mps:.4g} m/s)" if axis.key == RATIO_KEY else ""
    found = _quantity(key)
    disp = (data.get("dispersions") or {}).get(found[0].group) if found else None
    given = [k for k in (found[1] if found else ()) if isinstance(disp, dict) and k in disp]
    if not axis.mean_only and given:
        notes.append(
            f"{axis.key}{unit}: fixed at each grid value; its dispersion "
            f"dispersions.{found[0].group}.{given[0]} {_describe_dist(disp[given[0]])} "  # type: ignore[index]
            "is removed"
        )
    elif axis.mean_only:
        notes.append(f"{axis.key}{unit}: the mean of its dispersion moves, its spread stays")
    prior = data.get("prior")
    if (
        key.startswith("wind.")
        and isinstance(prior, Mapping)
        and isinstance(prior.get("wind"), Mapping)
    ):
        notes.append(
            f"warning: prior.wind is fixed in the file ({_describe_dist(prior['wind'])}): "
            "the flight software's forecast does not follow the swept wind (prior: {wind: "
            "forecast} would)"
        )
    return notes
