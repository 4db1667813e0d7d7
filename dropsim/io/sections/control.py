"""The ``control`` section: the MPC settings and the controller's model."""

from __future__ import annotations

from typing import Any

from dropsim.gnc.mpc import MpcSettings
from dropsim.io.fields import FieldReader, dataclass_section, join_key


def control_section(r: FieldReader, node: Any, key: str) -> tuple[MpcSettings, str]:
    m = r.mapping(node, key, optional=True)
    model = "plant"
    if "model" in m:
        model = r.choice(m["model"], join_key(key, "model"), ("plant", "paper_eq35"))
    return dataclass_section(r, MpcSettings, m, key, extra=("model",)), model
