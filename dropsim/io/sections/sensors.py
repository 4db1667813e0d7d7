"""The ``sensors`` section: a preset (``table1``, ``none``) or its fields."""

from __future__ import annotations

from typing import Any

from dropsim.io.fields import FieldReader, dataclass_section, join_key
from dropsim.truth.sensors import SensorErrors

_SENSOR_PRESETS = ("table1", "none")


def _sensor_preset(r: FieldReader, name: Any, key: str) -> SensorErrors:
    preset = r.choice(name, key, _SENSOR_PRESETS)
    return SensorErrors() if preset == "table1" else SensorErrors.none()


def sensors_section(r: FieldReader, node: Any, key: str) -> SensorErrors:
    if node is None:
        return SensorErrors()
    if isinstance(node, str):
        return _sensor_preset(r, node, key)
    m = r.mapping(node, key)
    base = SensorErrors()
    if "preset" in m:
        base = _sensor_preset(r, m["preset"], join_key(key, "preset"))
    return dataclass_section(r, SensorErrors, m, key, base=base, extra=("preset",))


#: The text of the generated key reference (``docs/reference/scenario-keys.md``) for the
#: keys of this section that no parameter dataclass mirrors: (section, key) -> (type,
#: default, description); section "" is the top level, "dist:<name>" a distribution's.
KEY_DOCS: dict[tuple[str, str], tuple[str, str, str]] = {
    ("sensors", "preset"): (
        "choice",
        "`table1`",
        (
            "The errors the listed fields change: `table1` (the paper's Table 1) or `none` "
            "(perfect sensors)."
        ),
    ),
}
