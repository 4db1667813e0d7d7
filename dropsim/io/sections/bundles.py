"""The ``bundles`` section: a stick of bundles released one after the other on each pass.

``bundles: {count: N, interval_s: T}`` (:class:`dropsim.truth.aircraft.Bundles`; how a pass
is flown is ``dropsim.campaign.bundles``). A stick leaves an aircraft, so it needs the
aircraft's speed and the canopies' opening: the ``deployment`` section.
"""

from __future__ import annotations

from typing import Any

from dropsim.io.fields import FieldReader, dataclass_section
from dropsim.truth.aircraft import Bundles
from dropsim.truth.deployment import Deployment

#: The section's line in the generated key reference: (type, default, description).
KEY_DOC = (
    "mapping",
    "none (one bundle a pass)",
    (
        "A stick of bundles released one after the other on each pass, sharing its wind and "
        "aircraft errors; needs `deployment` ([run-in and "
        "sticks](../guide/run-in-and-briefing.md#a-stick-of-bundles-a-pass))."
    ),
)


def bundles_section(
    r: FieldReader, top: dict[str, Any], deployment: Deployment | None
) -> Bundles | None:
    """The scenario's stick (``None`` when the file gives no ``bundles``).

    Raises
    ------
    ScenarioError
        A malformed section, or a stick without a ``deployment`` section.
    """
    if top.get("bundles") is None:
        return None
    bundles = dataclass_section(r, Bundles, top["bundles"], "bundles")
    if deployment is None:
        raise r.error(
            "bundles",
            "a stick is released from an aircraft: give its speed and the canopies' opening "
            "(deployment: {aircraft_speed_mps, opening_time_s, altitude_loss_m})",
        )
    return bundles
