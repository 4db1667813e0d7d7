"""Wind and Vh errors of the navigator through turns on the 6-DoF plant, and its cost.

The parafoil skids in turns: its horizontal air velocity leans outwards of the heading by an
angle that grows with the yaw rate (sideslip plus the banked vertical airspeed; about -6 deg
at 10 deg/s, -18 deg at full brake, docs/model/plant.md#steady-turns). The circle fit of
``dropsim.gnc.navigation`` models it by a lateral air velocity ``d r``; this script compares
the fit with that term (the default) and without it (``prior_skid_gain_sigma_m = 0``, the
four-parameter fit of earlier versions).

Two manoeuvres, each after the same energy-management-like history (20 s straight, then four
90 deg right turns at 10 deg/s with 15 s legs, 116 s, during which the wind and the skid gain
are learned), in a constant (4.0, 1.5) m/s wind:

* a final-turn-like turn: brake 0.36 (about 10 deg/s) for 18 s, then 20 s straight;
* a full-brake turn: brake 1.0 for 3 s (about 80 deg), then 20 s straight.

For each it prints the wind error |W_est - W| and the Vh error |Vh_est - Vh_trim| at the start
of the turn, their largest values during it and in the 20 s after it, with perfect sensors and
with the Table 1 errors (mean over seeds of each run's value). ``Vh`` is reported as the
straight-flight airspeed, so it is compared with the trim glide's 6.625 m/s
(docs/model/plant.md#trim).
The cost of ``Navigator.update`` is timed in ``control_nav.py``.

Run:  python benchmarks/nav_turns.py
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dropsim.frames import dcm_ned_to_body
from dropsim.gnc.navigation import NavigationSettings, Navigator
from dropsim.truth.dynamics import IX_D, IX_PSI, IX_R, Plant, WindTable
from dropsim.truth.parafoil import ParafoilParams
from dropsim.truth.sensors import SensorErrors, draw_biases, measure
from dropsim.truth.trim import trim

FloatArray = NDArray[np.float64]

WIND_NED_MPS = (4.0, 1.5)
PERIOD_S = 0.5  # navigation sample period [s]
DT_S = 0.05  # RK4 step [s]
HISTORY = [(20.0, 0.0)] + [(9.0, 0.36), (15.0, 0.0)] * 4  # (duration_s, brake)
MANOEUVRES = {
    "final-turn-like, brake 0.36 for 18 s": (18.0, 0.36),
    "full brake for 3 s": (3.0, 1.0),
}
AFTER_S = 20.0
N_SEEDS = 20
SETTINGS = {
    "with skid term": NavigationSettings(),
    "without (old fit)": NavigationSettings(prior_skid_gain_sigma_m=0.0),
}
PRIOR: dict[str, Any] = {"prior_wind_ned_mps": (4.75, 0.0), "prior_airspeed_h_mps": 6.82}


def plant_flight(segments: list[tuple[float, float]]) -> tuple[FloatArray, FloatArray]:
    """Fly the 6-DoF plant through ``(duration_s, brake)`` segments in the constant wind.

    Returns
    -------
    times : ndarray, shape (n,)
        Sample times [s], every ``PERIOD_S``.
    states : ndarray, shape (n, 12)
        True plant states at those times.
    """
    params = ParafoilParams()
    plant = Plant(params)
    wind = WindTable.uniform(*WIND_NED_MPS)
    x = trim(params).state.copy()
    x[IX_D] = -3000.0  # high enough never to land
    x[6:9] += dcm_ned_to_body(x[3], x[4], x[5]) @ np.array([*WIND_NED_MPS, 0.0])
    n_sub = round(PERIOD_S / DT_S)
    states = [x.copy()]
    for duration, brake in segments:
        for _ in range(round(duration / PERIOD_S)):
            out, _ = plant.propagate(x, brake, n_sub, DT_S, wind)
            x = out[n_sub].copy()
            states.append(x)
    return PERIOD_S * np.arange(len(states), dtype=np.float64), np.array(states)


def errors_along(
    times: FloatArray,
    states: FloatArray,
    settings: NavigationSettings,
    errors: SensorErrors,
    seed: int,
) -> tuple[FloatArray, FloatArray]:
    """Wind error |W_est - W| [m/s] and Vh error |Vh_est - Vh_trim| [m/s] at each sample."""
    rng = np.random.default_rng(seed)
    biases = draw_biases(errors, rng)
    nav = Navigator(settings, **PRIOR, prior_sink_rate_mps=3.05)
    vh_trim = trim(ParafoilParams()).Vh_mps
    wind_err = np.empty(len(times))
    vh_err = np.empty(len(times))
    for k, (t, x) in enumerate(zip(times, states, strict=True)):
        est = nav.update(float(t), measure(x, biases, errors, rng))
        wind_err[k] = math.hypot(*(est.wind_ned_mps - WIND_NED_MPS))
        vh_err[k] = abs(est.airspeed_h_mps - vh_trim)
    return wind_err, vh_err


def main() -> None:
    t_start = sum(d for d, _ in HISTORY)
    print(f"Wind (4.0, 1.5) m/s, history {t_start:.0f} s. Errors [m/s], wind / Vh: at the turn's")
    print(f"start, largest during it, largest in the {AFTER_S:.0f} s after. Table 1: mean over")
    print(f"{N_SEEDS} seeds of each run's value.")
    for name, (duration, brake) in MANOEUVRES.items():
        times, states = plant_flight([*HISTORY, (duration, brake), (AFTER_S, 0.0)])
        during = (times > t_start) & (times <= t_start + duration + 1e-9)
        after = times > t_start + duration + 1e-9
        start = np.isclose(times, t_start)
        dpsi = np.unwrap(states[:, IX_PSI])
        turned = math.degrees(dpsi[during][-1] - dpsi[~during & ~after][-1])
        rate = math.degrees(float(np.mean(states[during, IX_R])))
        print(f"\n{name}: {turned:.0f} deg at a mean body yaw rate of {rate:.1f} deg/s")
        for label, settings in SETTINGS.items():
            perfect = [errors_along(times, states, settings, SensorErrors.none(), 0)]
            table1 = [
                errors_along(times, states, settings, SensorErrors(), 1000 + s)
                for s in range(N_SEEDS)
            ]
            for sensors, runs in (("perfect", perfect), ("Table 1", table1)):
                cells = []
                for pick in (start, during, after):
                    w = np.mean([r[0][pick].max() for r in runs])
                    v = np.mean([r[1][pick].max() for r in runs])
                    cells.append(f"{w:.3f} / {v:.3f}")
                print(f"  {label:18s} {sensors:8s} " + " | ".join(cells))


if __name__ == "__main__":
    main()
