"""The aircraft's stick: several bundles released a fixed interval apart on one pass.

The scenario section ``bundles: {count: N, interval_s: T}``; how a pass is flown is
:mod:`dropsim.campaign.bundles`. (The aircraft's heading, altitude and speed are the
``release`` section's and the deployment's, :mod:`dropsim.truth.deployment`.)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from dropsim.errors import ParameterError

#: Most bundles in one pass.
MAX_BUNDLES = 50
#: Longest interval between two bundles [s].
MAX_INTERVAL_S = 60.0


@dataclass(frozen=True, kw_only=True)
class Bundles:
    """A stick released on every pass (scenario section ``bundles``).

    Attributes
    ----------
    count : int
        Bundles a pass (1 to 50, :data:`MAX_BUNDLES`).
    interval_s : float
        Time between two bundles leaving the aircraft [s] (more than 0 up to 60,
        :data:`MAX_INTERVAL_S`; 0 allowed for a stick of one).
    """

    count: int
    interval_s: float

    def __post_init__(self) -> None:
        n = self.count
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_BUNDLES:
            raise ParameterError("count", f"expected an integer from 1 to {MAX_BUNDLES}, got {n!r}")
        t = self.interval_s
        if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
            raise ParameterError("interval_s", f"expected a number of seconds, got {t!r}")
        if not (0.0 < t <= MAX_INTERVAL_S or (t == 0.0 and n == 1)):
            raise ParameterError(
                "interval_s", f"expected more than 0 to {MAX_INTERVAL_S:g} s, got {t!r}"
            )

    def drop_id(self, pass_id: int, bundle: int) -> int:
        """The row's ``drop_id``: ``pass_id * count + bundle``."""
        return pass_id * self.count + bundle

    def pass_of(self, drop_id: int) -> tuple[int, int]:
        """``(pass_id, bundle)`` of a row's ``drop_id``."""
        return divmod(drop_id, self.count)
