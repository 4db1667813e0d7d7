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
