"""The ``dispersions`` section: a distribution for every dispersed quantity of the registry."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from dropsim.io.fields import FieldReader, describe_value, direction_hint, join_key, short_repr
from dropsim.scenario import (
    DISPERSED,
    DISPERSION_GROUPS,
    DISTRIBUTIONS,
    Dispersions,
    Distribution,
    Fixed,
    distribution_by_name,
)


def _distribution(r: FieldReader, node: Any, key: str, factor: float) -> Distribution:
    if isinstance(node, int | float) and not isinstance(node, bool):
        return Fixed(value=r.number(node, key) * factor)
    if not isinstance(node, Mapping):
        raise r.error(
            key,
            "expected a number or a mapping with a distribution "
            f"({', '.join(sorted(DISTRIBUTIONS))}) and its parameters, got {describe_value(node)}",
        )
    m = r.mapping(node, key)
    if "distribution" not in m:
        raise r.error(
            join_key(key, "distribution"),
            f"missing required key (one of: {', '.join(sorted(DISTRIBUTIONS))})",
        )
    name = m["distribution"]
    if not isinstance(name, str) or name not in DISTRIBUTIONS:
        raise r.error(
            join_key(key, "distribution"),
            f"unknown distribution {short_repr(name)} "
            f"(expected one of: {', '.join(sorted(DISTRIBUTIONS))})",
        )
    params = {k: v for k, v in m.items() if k != "distribution"}
    _, names = DISTRIBUTIONS[name]
    r.check_keys(params, key, ["distribution", *names], names)
    numbers = {k: r.number(v, join_key(key, k)) for k, v in params.items()}
    dist = r.build(
        key, lambda: distribution_by_name(name, numbers), {p: join_key(key, p) for p in names}
    )
    return dist.scaled(factor)


def dispersions_section(r: FieldReader, node: Any, key: str) -> Dispersions:
    """``dispersions.<group>.<yaml_key>`` for every quantity of the registry
    :data:`~dropsim.scenario.DISPERSED` (a direction also as its ``from_key``)."""
    m = r.mapping(node, key, optional=True)
    r.check_keys(m, key, DISPERSION_GROUPS, ())
    values: dict[str, Distribution] = {}
    for group in DISPERSION_GROUPS:
        gkey = join_key(key, group)
        g = r.mapping(m.get(group), gkey, optional=True)
        rows = [q for q in DISPERSED if q.group == group and not q.from_wind_section]
        for q in rows:
            for old in q.refused_keys:
                if old in g:
                    raise r.error(join_key(gkey, old), direction_hint(""))
            if q.from_key and q.yaml_key in g and q.from_key in g:
                raise r.error(
                    join_key(gkey, q.from_key),
                    f"give either {q.yaml_key} or {q.from_key}, not both",
                )
        allowed = [k for q in rows for k in (q.yaml_key, q.from_key) if k]
        r.check_keys(g, gkey, allowed, ())
        for q in rows:
            if q.yaml_key in g:
                qkey = join_key(gkey, q.yaml_key)
                dist = _distribution(r, g[q.yaml_key], qkey, q.factor)
                if not isinstance(dist, q.accepts):
                    names = ", ".join(n for n, (c, _) in DISTRIBUTIONS.items() if c in q.accepts)
                    raise r.error(qkey, f"expected a distribution of: {names}")
                values[q.field] = dist
            elif q.from_key and q.from_key in g:
                dist = _distribution(r, g[q.from_key], join_key(gkey, q.from_key), q.factor)
                if not isinstance(dist, q.accepts):
                    raise r.error(join_key(gkey, q.from_key), "expected a scalar distribution")
                values[q.field] = dist.shifted(math.pi)  # towards = from + 180 deg
    return Dispersions(**values)


def dispersion_keys() -> dict[str, str]:
    """The dotted YAML key of every dispersed quantity, by field (for error messages)."""
    return {q.field: f"dispersions.{q.group}.{q.yaml_key}" for q in DISPERSED}


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("dispersions", "release"): (
        "mapping",
        "none",
        "Offsets added to the nominal release point.",
    ),
    ("dispersions", "wind"): (
        "mapping",
        "none",
        "The true ramp wind of each drop (values, not offsets).",
    ),
    ("dispersions.release", "north_offset_m"): (
        "distribution [m]",
        "none",
        "Offset of the release north of the nominal point.",
    ),
    ("dispersions.release", "east_offset_m"): (
        "distribution [m]",
        "none",
        "Offset east.",
    ),
    ("dispersions.release", "altitude_offset_m"): (
        "distribution [m]",
        "none",
        "Offset of the release altitude.",
    ),
    ("dispersions", "forecast"): (
        "mapping",
        "none",
        "Uncertainty of a profile forecast (docs/model/atmosphere-and-site.md).",
    ),
    ("dispersions.forecast", "speed_scale"): (
        "distribution [1]",
        "none",
        "Factor on every speed of the profile, per drop.",
    ),
    ("dispersions.forecast", "rotation_deg"): (
        "distribution [deg]",
        "none",
        "Clockwise rotation of every direction, per drop.",
    ),
    ("dispersions.forecast", "error_profile"): (
        "gauss_markov [m/s]",
        "none",
        "Gauss-Markov error profile in altitude (std, correlation_length_m).",
    ),
    ("dispersions.wind", "speed_mps"): (
        "distribution [m/s]",
        "none",
        "W, the wind speed aloft.",
    ),
    ("dispersions.wind", "towards_deg"): (
        "distribution [deg]",
        "none",
        "The true direction the wind blows towards.",
    ),
    ("dispersions.wind", "from_deg"): (
        "distribution [deg]",
        "none",
        "The same as the direction it blows from.",
    ),
    ("dispersions.wind", "ground_increment_mps"): (
        "distribution [m/s]",
        "none",
        "WF, the increment of the ramp at the ground.",
    ),
    ("dispersions", "parafoil"): (
        "mapping",
        "none",
        "Per-drop draws of the true parafoil (the flight software is not told them).",
    ),
    ("dispersions.parafoil", "mass_kg"): (
        "distribution [kg]",
        "none",
        "The system mass of each drop, a truth-only dispersion.",
    ),
    ("dist:fixed", "value"): (
        "float",
        "required",
        "The value (a bare number means the same).",
    ),
    ("dist:normal", "mean"): (
        "float",
        "required",
        "Mean, in the unit of the key.",
    ),
    ("dist:normal", "std"): (
        "float",
        "required",
        "Standard deviation, >= 0.",
    ),
    ("dist:uniform", "low"): (
        "float",
        "required",
        "Lower bound.",
    ),
    ("dist:uniform", "high"): (
        "float",
        "required",
        "Upper bound, >= low.",
    ),
}
