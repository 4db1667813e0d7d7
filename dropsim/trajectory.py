"""The recorded time history of one drop: :class:`Trajectory`.

``simulate_drop(..., record=True)`` returns one in :attr:`dropsim.sim.DropResult.trajectory`:
one sample per control period, from release (or the turn initiation point) to the last
period before the impact. Every consumer (the Parquet writer in :mod:`dropsim.io.trajectory`,
the plot in :mod:`dropsim.plots`, a notebook) reads the same named fields instead of decoding
a dictionary of arrays.

Adding a signal is one line in ``dropsim.sim._record`` (a keyword of
:meth:`TrajectoryRecorder.add`, its unit in its name) and one entry in ``SIGNALS`` (its
meaning); ``tests/test_trajectory.py`` fails until both agree. The trajectory table and the
documentation follow from them.

This module sits beside :mod:`dropsim.sim` (numpy only): it is part of the numerical core.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dropsim.errors import ParameterError

FloatArray = NDArray[np.float64]

#: Labels of the 12 plant states, in the order of the columns of :attr:`Trajectory.state`
#: (the order of ``dropsim.truth.dynamics``): NED position of the payload [m], the Euler
#: angles roll, pitch, yaw [rad], the body-axis velocity [m/s] and the body rates [rad/s].
STATE_LABELS: tuple[str, ...] = (
    "north_m", "east_m", "down_m", "phi_rad", "theta_rad", "psi_rad",
    "u_mps", "v_mps", "w_mps", "p_radps", "q_radps", "r_radps",
)  # fmt: skip

#: Meaning of every recorded signal, by name (the unit is in the name's suffix; ``brake`` is
#: dimensionless). Values are sampled at the start of each control period, before the plant
#: is propagated over it.
SIGNALS: Mapping[str, str] = MappingProxyType(
    {
        "est_north_m": "navigation estimate of the north position (NED) [m]",
        "est_east_m": "navigation estimate of the east position (NED) [m]",
        "est_down_m": "navigation estimate of the down position (NED) [m]",
        "est_phi_rad": "navigation estimate of the roll angle [rad]",
        "est_theta_rad": "navigation estimate of the pitch angle [rad]",
        "est_psi_rad": "navigation estimate of the yaw angle (heading, clockwise from north) [rad]",
        "est_wind_north_mps": "navigation estimate of the wind velocity, north component "
        "(the direction it blows towards) [m/s]",
        "est_wind_east_mps": "navigation estimate of the wind velocity, east component "
        "(the direction it blows towards) [m/s]",
        "est_airspeed_h_mps": "navigation estimate of the horizontal airspeed Vh [m/s]",
        "est_sink_rate_mps": "navigation estimate of the sink rate Vv (positive down) [m/s]",
        "wind_north_mps": "true mean-plus-gust wind at the payload, north component "
        "(towards) [m/s]",
        "wind_east_mps": "true mean-plus-gust wind at the payload, east component (towards) [m/s]",
        "brake": "asymmetric brake command delta_a / d held over the period "
        "(positive turns right) [-]",
        "heading_ref_rad": "heading commanded by guidance for the period (clockwise from "
        "north) [rad]",
        "frame_heading_rad": "heading of the target frame guidance flies in: the direction "
        "the assumed wind blows towards (clockwise from north) [rad]",
    }
)


def _frozen(values: ArrayLike, dtype: type) -> NDArray[Any]:
    # a copy, so that the caller's buffer cannot change it
    out: NDArray[Any] = np.array(values, dtype=dtype)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, kw_only=True, eq=False)
class PlanRecord:
    """A final-turn plan made by guidance (the initial solution or a trajectory update), as
    recorded in a :class:`Trajectory` (a read-only copy of the guidance's ``TurnPlan``).

    Attributes
    ----------
    time_s : float
        Time since release at which the plan was made [s].
    north_m, east_m : ndarray, shape (k,)
        The planned path, NED [m].
    """

    time_s: float
    north_m: FloatArray
    east_m: FloatArray

    def __post_init__(self) -> None:
        north = _frozen(self.north_m, np.float64)
        east = _frozen(self.east_m, np.float64)
        if north.ndim != 1 or north.shape != east.shape:
            raise ValueError(
                f"north_m, east_m: expected two 1-D arrays of one length, got shapes "
                f"{north.shape} and {east.shape}"
            )
        object.__setattr__(self, "time_s", float(self.time_s))
        object.__setattr__(self, "north_m", north)
        object.__setattr__(self, "east_m", east)


@dataclass(frozen=True, kw_only=True, eq=False)
class Trajectory:
    """Time history of one drop, one sample per control period (arrays are read-only).

    Attributes
    ----------
    time_s : ndarray, shape (n,)
        Time since release [s].
    state : ndarray, shape (n, 12)
        True plant state; column ``k`` is ``STATE_LABELS`` ``[k]`` (use :meth:`true`).
    phase : ndarray of str, shape (n,)
        Guidance phase flown during the period (``"energy_management"``, ``"homing"``,
        ``"final_turn"``, ``"final_approach"``).
    signals : mapping of str to ndarray, shape (n,)
        Named signals, ``SIGNALS`` (navigation estimates, true wind, commands).
    plans : tuple of PlanRecord
        Final-turn plans in the order they were made (empty if no turn was planned).

    Examples
    --------
    >>> import numpy as np
    >>> tr = Trajectory(time_s=[0.0, 0.5], state=np.zeros((2, 12)),
    ...                 phase=["homing", "homing"], signals={"brake": [0.0, 0.1]})
    >>> len(tr), tr.true("psi_rad").tolist(), tr.signal("brake").tolist()
    (2, [0.0, 0.0], [0.0, 0.1])
    """

    time_s: FloatArray
    state: FloatArray
    phase: NDArray[np.str_]
    signals: Mapping[str, FloatArray] = field(default_factory=dict)
    plans: tuple[PlanRecord, ...] = ()

    def __post_init__(self) -> None:
        t = _frozen(self.time_s, np.float64)
        state = _frozen(self.state, np.float64)
        phase = _frozen(self.phase, np.str_)
        n = t.shape[0] if t.ndim == 1 else -1
        if t.ndim != 1:
            raise ParameterError("time_s", f"expected a 1-D array, got shape {t.shape}")
        if state.shape != (n, len(STATE_LABELS)):
            raise ParameterError(
                "state", f"expected shape ({n}, {len(STATE_LABELS)}), got {state.shape}"
            )
        if phase.shape != (n,):
            raise ParameterError("phase", f"expected {n} names, got shape {phase.shape}")
        signals: dict[str, FloatArray] = {}
        for name, values in self.signals.items():
            arr = _frozen(values, np.float64)
            if arr.shape != (n,):
                raise ValueError(f"signals[{name!r}]: expected shape ({n},), got {arr.shape}")
            signals[str(name)] = arr
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "state", state)
        object.__setattr__(self, "phase", phase)
        object.__setattr__(self, "signals", MappingProxyType(signals))
        object.__setattr__(self, "plans", tuple(self.plans))

    def __len__(self) -> int:
        return int(self.time_s.shape[0])

    def true(self, label: str) -> FloatArray:
        """One true state by label (``STATE_LABELS``, e.g. ``"psi_rad"``), shape (n,)."""
        try:
            k = STATE_LABELS.index(label)
        except ValueError:
            raise KeyError(
                f"no state {label!r}; expected one of: {', '.join(STATE_LABELS)}"
            ) from None
        return self.state[:, k]

    def signal(self, name: str) -> FloatArray:
        """One recorded signal by name (``SIGNALS``), shape (n,)."""
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(
                f"no signal {name!r}; expected one of: {', '.join(self.signals)}"
            ) from None

    def columns(self) -> dict[str, NDArray[np.generic]]:
        """Every sample as flat named columns: ``time_s``, ``true_<label>`` for the 12
        states, each signal, and ``phase`` (the layout of the trajectory table)."""
        cols: dict[str, NDArray[np.generic]] = {"time_s": self.time_s}
        for k, label in enumerate(STATE_LABELS):
            cols[f"true_{label}"] = self.state[:, k]
        cols.update(self.signals)
        cols["phase"] = self.phase
        return cols


class TrajectoryRecorder:
    """Collects samples during a drop and freezes them into a :class:`Trajectory`."""

    def __init__(self) -> None:
        self._time: list[float] = []
        self._state: list[FloatArray] = []
        self._phase: list[str] = []
        self._signals: dict[str, list[float]] = {}
        self._plans: list[PlanRecord] = []

    def add(self, time_s: float, state: FloatArray, phase: str, **signals: float) -> None:
        """Record one sample; every sample must name the same signals."""
        if self._time and signals.keys() != self._signals.keys():
            raise ParameterError(
                "signals", f"expected {sorted(self._signals)}, got {sorted(signals)}"
            )
        self._time.append(float(time_s))
        self._state.append(np.array(state, dtype=float))
        self._phase.append(str(phase))
        for name, value in signals.items():
            self._signals.setdefault(name, []).append(float(value))

    def add_plan(self, time_s: float, north_m: ArrayLike, east_m: ArrayLike) -> None:
        """Record a final-turn plan, NED [m]."""
        self._plans.append(
            PlanRecord(time_s=time_s, north_m=np.asarray(north_m), east_m=np.asarray(east_m))
        )

    def result(self) -> Trajectory:
        """The samples so far as a :class:`Trajectory`."""
        n = len(self._time)
        return Trajectory(
            time_s=np.asarray(self._time, dtype=float),
            state=np.asarray(self._state, dtype=float).reshape(n, len(STATE_LABELS)),
            phase=np.asarray(self._phase, dtype=np.str_),
            signals={k: np.asarray(v, dtype=float) for k, v in self._signals.items()},
            plans=tuple(self._plans),
        )
