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


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("control", "model"): (
        "choice",
        "`plant`",
        (
            "The MPC's linear roll/yaw model: `plant` linearises this parafoil at the control "
            "period; `paper_eq35` is the paper's eq. (35) with B / 0.221 ([roll-yaw "
            "model](../model/mpc.md#roll-yaw-model))."
        ),
    ),
}
