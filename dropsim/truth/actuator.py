"""The brake servo: what the flight software commands and what the canopy gets.

A first-order lag with a rate limit, stepped at the plant's RK4 step. It is part of the truth:
the flight software only commands (docs/reference/vehicle.md#actuator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class ServoSettings:
    """Brake servo dynamics (scenario section ``actuator``).

    Attributes
    ----------
    time_constant_s : float
        First-order time constant tau [s]; 0 follows the command at once.
    rate_limit_per_s : float or None
        Largest change of the normalised brake per second [1/s]; ``None``: unlimited.
    """

    time_constant_s: float = 0.0
    rate_limit_per_s: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.time_constant_s) and self.time_constant_s >= 0.0):
            raise ParameterError(
                "time_constant_s", f"expected a finite number >= 0 s, got {self.time_constant_s!r}"
            )
        r = self.rate_limit_per_s
        if r is not None and not (math.isfinite(r) and r > 0.0):
            raise ParameterError("rate_limit_per_s", f"expected > 0 per s or null, got {r!r}")

    def step_response(self, dt_s: float) -> tuple[float, float]:
        """Per plant step of ``dt_s``: the fraction of the gap to the command closed,
        ``1 - exp(-dt / tau)`` (1 without a lag), and the largest change, the rate limit
        times ``dt_s`` (inf without one)."""
        tau, rate = self.time_constant_s, self.rate_limit_per_s
        gain = 1.0 if tau == 0.0 else -math.expm1(-dt_s / tau)
        return gain, math.inf if rate is None else rate * dt_s


class Servo:
    """The state of one servo during a drop: its position (normalised brake).

    Each plant step of length dt moves the position towards the command by the exact
    first-order response, ``y += (cmd - y) (1 - exp(-dt / tau))``, the change clipped to
    ``rate_limit_per_s * dt``; the step's new position is the brake applied over that step.
    """

    def __init__(self, settings: ServoSettings, position: float = 0.0) -> None:
        self.settings = settings
        self.position = float(position)

    def deliver(self, command: float, n_steps: int, dt_s: float) -> FloatArray:
        """Brake applied on each of the next ``n_steps`` plant steps [-], shape (n_steps,)."""
        gain, max_step = self.settings.step_response(dt_s)
        out = np.empty(n_steps)
        y = self.position
        for k in range(n_steps):
            change = (command - y) * gain
            if gain == 1.0 and abs(change) <= max_step:
                y = command
            else:
                y += min(max_step, max(-max_step, change))
            out[k] = y
        self.position = y
        return out
