"""The ``campaign`` section: the default drop count and root seed."""

from __future__ import annotations

from typing import Any

from dropsim.io.fields import FieldReader, join_key
from dropsim.scenario import (
    CampaignSettings,
)


def campaign_section(r: FieldReader, node: Any, key: str) -> CampaignSettings:
    m = r.mapping(node, key, optional=True)
    r.check_keys(m, key, ("drops", "seed"), ())
    values: dict[str, int] = {}
    if "drops" in m:
        values["n_drops"] = r.integer(m["drops"], join_key(key, "drops"))
    if "seed" in m:
        values["root_seed"] = r.integer(m["seed"], join_key(key, "seed"))
    return r.build(
        key,
        lambda: CampaignSettings(**values),
        {"n_drops": join_key(key, "drops"), "root_seed": join_key(key, "seed")},
    )
