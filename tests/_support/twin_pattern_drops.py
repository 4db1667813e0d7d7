"""Real drops recorded for the pattern laws' twins (tests/unit/test_twin_pattern.py).

Each case is a drop of a shipped scenario, or one built like the drops of
tests/integration/test_drop.py, chosen so that together they fly every phase, option and
event of the pattern: the paper's campaign (left, right and best sides, the constant-rate
turn, a wind above the airspeed with and without the backing approach), the own drop with the
forecast drift model, the adaptive options, the min-miss flight (given up, and resumed when
the wind weakens), a start at the TIP, a release below eq. (9)'s exit altitude, and the two
shipped heavy vehicles. :func:`record` flies a case in Python with its law wrapped to keep
every estimate the law is given and every output it returns; :func:`replay` feeds those
estimates to the twin and reports the first sample where anything differs.

Run as a script (``python -m _support.twin_pattern_drops CASE ...``) it prints the replays'
summaries as JSON: the test runs it with ``NUMBA_DISABLE_JIT=1``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from _support import ROOT, SCENARIOS
from dropsim.gnc.forecast import WindForecast
from dropsim.gnc.guidance import GuidanceParams
from dropsim.gnc.guidance.base import GuidanceContext
from dropsim.gnc.guidance.constant_rate_turn import ConstantRateTurn, ConstantRateTurnParams
from dropsim.gnc.guidance.slegers2011 import Slegers2011
from dropsim.gnc.guidance.twins import layout as L
from dropsim.gnc.guidance.twins.dispatch import law_update, twin_for
from dropsim.gnc.guidance.twins.frame_state import estimate_array
from dropsim.gnc.navigation import Estimate
from dropsim.io.scenario_reader import load_scenario
from dropsim.sim import DropConfig, simulate_drop
from dropsim.truth.sensors import SensorErrors
from dropsim.truth.wind import ProfileWind, RampWind

Case = Callable[[Path], tuple[DropConfig, np.random.Generator]]


def _sample(name: str, index: int, **guidance: Any) -> Case:
    def build(tmp: Path) -> tuple[DropConfig, np.random.Generator]:
        sc = load_scenario(SCENARIOS / name)
        drop = sc.sample(sc.campaign.root_seed, index)
        cfg = drop.config
        if guidance:
            cfg = dataclasses.replace(cfg, guidance=dataclasses.replace(cfg.guidance, **guidance))
        return cfg, drop.rng

    return build


def _constant_rate_turn(tmp: Path) -> tuple[DropConfig, np.random.Generator]:
    sc = load_scenario(SCENARIOS / "slegers2011_montecarlo.yaml")
    drop = sc.with_guidance_law("constant_rate_turn").sample(sc.campaign.root_seed, 4)
    return drop.config, drop.rng


def _vehicle(file: str) -> Case:
    """The Toglia scenario (derived guidance) flown with a shipped vehicle."""

    def build(tmp: Path) -> tuple[DropConfig, np.random.Generator]:
        text = (SCENARIOS / "toglia2010_paraglider_montecarlo.yaml").read_text()
        vehicle = ROOT / "vehicles" / file
        text = text.replace(
            "parafoil: ../vehicles/toglia2010_paraglider.yaml", f"parafoil: {vehicle}"
        )
        path = tmp / f"twin_{file}"
        path.write_text(text)
        sc = load_scenario(path)
        drop = sc.sample(sc.campaign.root_seed, 0)
        return drop.config, drop.rng

    return build


def _noise_free(**config: Any) -> Case:
    """A noise-free drop from 700 m whose prior wind is the true one at the release (as
    tests/integration/test_drop.py's min-miss drops)."""
    guidance = config.pop("guidance")

    def build(tmp: Path) -> tuple[DropConfig, np.random.Generator]:
        settings = {"release_altitude_m": 700.0, "sensors": SensorErrors.none(), **config}
        cfg = DropConfig(guidance=guidance, **settings)
        return cfg, np.random.default_rng(0)

    return build


_ACROSS = 0.5 * math.pi
_SHEAR = ProfileWind(
    altitude_m=np.array([0.0, 250.0, 350.0, 2000.0]),
    speed_mps=np.array([2.0, 2.0, 10.0, 10.0]),
    from_direction_rad=np.full(4, math.pi),
)

#: The cases, by name.
CASES: dict[str, Case] = {
    "paper_0": _sample("slegers2011_montecarlo.yaml", 0),
    "paper_1_right": _sample("slegers2011_montecarlo.yaml", 1, final_turn_side="right"),
    "paper_18_best": _sample("slegers2011_montecarlo.yaml", 18, final_turn_side="best"),
    "paper_3_best_estimate": _sample(
        "slegers2011_montecarlo.yaml", 3, final_turn_side="best", air_data_after_tip="estimate"
    ),
    "paper_73_strong_wind": _sample("slegers2011_montecarlo.yaml", 73),
    "paper_73_backing": _sample("slegers2011_montecarlo.yaml", 73, strong_wind_approach="backing"),
    "constant_rate_turn_4": _constant_rate_turn,
    "adaptive_0": _sample("slegers2011_montecarlo_adaptive.yaml", 0),
    "adaptive_5_right": _sample("slegers2011_montecarlo_adaptive.yaml", 5, final_turn_side="right"),
    "own_drop_0": _sample("own_drop_1500m.yaml", 0),
    "own_drop_1_forecast_best": _sample(
        "own_drop_1500m.yaml", 1, drift_model="forecast", final_turn_side="best"
    ),
    "own_drop_2_forecast_right_estimate": _sample(
        "own_drop_1500m.yaml",
        2,
        drift_model="forecast",
        final_turn_side="right",
        air_data_after_tip="estimate",
        frame="estimated_wind",
    ),
    "fig7_tip_start": _sample("slegers2011_fig7.yaml", 0),
    "toglia": _vehicle("toglia2010_paraglider.yaml"),
    "heavy_cargo": _vehicle("heavy_cargo_1555kg.yaml"),
    "min_miss_across": _noise_free(
        guidance=GuidanceParams(unreachable_target="min_miss"),
        release_north_m=0.0,
        release_east_m=-500.0,
        release_heading_rad=_ACROSS,
        wind=RampWind(speed_mps=10.0, towards_rad=_ACROSS),
        prior_wind_ned_mps=(10.0 * math.cos(_ACROSS), 10.0 * math.sin(_ACROSS)),
    ),
    "min_miss_resumed_best": _noise_free(
        guidance=GuidanceParams(unreachable_target="min_miss", final_turn_side="best"),
        release_north_m=-300.0,
        wind=_SHEAR,
        prior_wind_ned_mps=(10.0, 0.0),
    ),
    "min_miss_from_backing": _noise_free(
        guidance=GuidanceParams(unreachable_target="min_miss", strong_wind_approach="backing"),
        release_north_m=-400.0,
        wind=ProfileWind(
            altitude_m=np.array([0.0, 150.0, 300.0, 2000.0]),
            speed_mps=np.array([6.0, 12.0, 8.0, 8.0]),
            from_direction_rad=np.full(4, math.pi),
        ),
        prior_wind_ned_mps=(8.0, 0.0),
    ),
    "em_skipped_best": _noise_free(
        guidance=GuidanceParams(final_turn_side="best"),
        release_north_m=-300.0,
        release_east_m=-120.0,
        release_altitude_m=150.0,
    ),
}


@dataclasses.dataclass
class Recording:
    """What the law saw and said at every sample of one drop."""

    law_cls: type
    params: Any
    context: Any = None
    estimates: list[np.ndarray] = dataclasses.field(default_factory=list)
    outputs: list[Any] = dataclasses.field(default_factory=list)
    sides: list[int] = dataclasses.field(default_factory=list)
    status: str = ""


def record(cfg: DropConfig, rng: np.random.Generator) -> Recording:
    """Fly ``cfg`` in Python, recording its law's inputs and outputs."""
    base = cfg.law.cls
    rec = Recording(base, cfg.guidance)

    class Recorded(base):  # type: ignore[valid-type, misc]
        def __init__(self, params: Any, context: Any) -> None:
            super().__init__(params, context)
            rec.context = context

        def update(self, est: Any) -> Any:
            out = super().update(est)
            rec.estimates.append(estimate_array(est))
            rec.outputs.append(out)
            rec.sides.append(self.side)
            return out

    law = dataclasses.replace(cfg.law, cls=Recorded)
    rec.status = simulate_drop(dataclasses.replace(cfg, law=law), rng).status
    return rec


def _bits(a: Any) -> list[int]:
    return np.asarray(a, dtype=np.float64).view(np.int64).tolist()


def replay(rec: Recording) -> dict[str, Any]:
    """Feed the recorded estimates to the twin: a summary of the drop (samples, phases,
    sides, events) and ``mismatch``, the first sample where the twin's references (bit for
    bit), phase, frame heading, freeze flag or events differ (``None``: none does)."""
    code, lp, lm = twin_for(rec.law_cls, rec.params, rec.context)
    refs = np.empty(rec.context.horizon_steps)
    out = np.empty(L.N_OUT)
    events = np.zeros((L.MAX_EVENTS, 2))
    mismatch = None
    for k, (est, py) in enumerate(zip(rec.estimates, rec.outputs, strict=True)):
        law_update(code, lp, lm, est, refs, out, events)
        if py is None:  # the Python raised: the twin must fail here
            if out[L.O_FAIL] == 0.0:
                mismatch = {"sample": k, "time_s": float(est[L.E_TIME]), "python": "raised"}
            break
        n = int(out[L.O_N_EVENTS])
        twin_events = [(L.EVENT_CODES[int(events[i, 0])], float(events[i, 1])) for i in range(n)]
        py_events = [(ev.name, ev.time_s) for ev in py.events]
        same = (
            out[L.O_FAIL] == 0.0
            and _bits(refs) == _bits(py.heading_refs_rad)
            and out[L.O_PHASE] == py.phase.code
            and _bits(out[L.O_FRAME]) == _bits(py.frame_heading_rad)
            and (out[L.O_FREEZE] != 0.0) == py.freeze_air_data
            and math.isnan(out[L.O_BRAKE])
            and py.brake_command is None
            and twin_events == py_events
        )
        if not same:
            mismatch = {
                "sample": k,
                "time_s": float(est[L.E_TIME]),
                "python_phase": py.phase.value,
                "twin_out": out.tolist(),
                "twin_events": twin_events,
                "python_events": py_events,
            }
            break
    return {
        "status": rec.status,
        "samples": len(rec.estimates),
        "phases": sorted({o.phase.value for o in rec.outputs if o is not None}),
        "sides": sorted(set(rec.sides)),
        "events": [ev.name for o in rec.outputs if o is not None for ev in o.events],
        "mismatch": mismatch,
    }


def run(name: str, tmp: Path) -> dict[str, Any]:
    """Record the case ``name`` (a drop, or ``random_<k>``: :func:`random_recording`) and
    replay it."""
    if name.startswith("random_"):
        return replay(random_recording(int(name.split("_")[1])))
    cfg, rng = CASES[name](tmp)
    return replay(record(cfg, rng))


# -- random estimates ---------------------------------------------------------------------------

_FORECAST = WindForecast(
    altitude_m=np.array([0.0, 200.0, 450.0, 800.0]),
    north_mps=np.array([1.0, 4.0, 7.5, 9.0]),
    east_mps=np.array([0.5, -1.0, 2.0, 0.2]),
)

#: The laws the random sequences are flown with, by the sequence's number modulo their count.
RANDOM_LAWS: list[tuple[type, Any, dict[str, Any]]] = [
    (Slegers2011, GuidanceParams(), {}),
    (Slegers2011, GuidanceParams(final_turn_side="right", frame="estimated_wind"), {}),
    (
        Slegers2011,
        GuidanceParams(
            final_turn_side="best",
            unreachable_target="min_miss",
            strong_wind_approach="backing",
            air_data_after_tip="estimate",
        ),
        {},
    ),
    (
        Slegers2011,
        GuidanceParams(drift_model="forecast", final_turn_side="best", frame="estimated_wind"),
        {"forecast": _FORECAST, "wind_estimate_lag_s": 12.0},
    ),
    (
        Slegers2011,
        GuidanceParams(drift_model="forecast", unreachable_target="min_miss"),
        {"forecast": _FORECAST, "wind_estimate_lag_s": math.inf, "start": "tip"},
    ),
    (
        ConstantRateTurn,
        ConstantRateTurnParams(strong_wind_approach="backing", unreachable_target="min_miss"),
        {},
    ),
]


def random_recording(k: int, n_samples: int = 400) -> Recording:
    """A law of :data:`RANDOM_LAWS` fed a random estimate every sample (positions, heading
    and wind random walks with jumps, a descent, the wind converging and losing it, now and
    then an airspeed or sink rate that makes the Python raise): the Python law's outputs up to
    the first sample where it raises (``status`` "raised"; the twin must fail there)."""
    law_cls, params, extra = RANDOM_LAWS[k % len(RANDOM_LAWS)]
    rng = np.random.default_rng(1000 + k)
    context = GuidanceContext(
        target_north_m=float(rng.normal(0.0, 100.0)),
        target_east_m=float(rng.normal(0.0, 100.0)),
        assumed_wind_towards_rad=float(rng.uniform(-math.pi, math.pi)),
        horizon_steps=int(rng.integers(5, 12)),
        control_period_s=0.5,
        **extra,
    )
    law = law_cls(params, context)
    rec = Recording(law_cls, params, context, status="ended")
    north = context.target_north_m + float(rng.normal(-400.0, 300.0))
    east = context.target_east_m + float(rng.normal(0.0, 300.0))
    alt = float(rng.uniform(100.0, 800.0))
    psi = float(rng.uniform(-math.pi, math.pi))
    wn, we = rng.normal(0.0, 6.0, 2)
    for i in range(n_samples):
        t = 0.5 * i
        if rng.random() < 0.02:  # a jump
            north += float(rng.normal(0.0, 300.0))
            east += float(rng.normal(0.0, 300.0))
            psi = float(rng.uniform(-math.pi, math.pi))
        north += float(rng.normal(wn * 0.5, 3.0))
        east += float(rng.normal(we * 0.5, 3.0))
        psi = math.pi - (math.pi - (psi + float(rng.normal(0.0, 0.15)))) % (2.0 * math.pi)
        wn += float(rng.normal(0.0, 0.3))
        we += float(rng.normal(0.0, 0.3))
        vh = float(rng.normal(6.6, 0.3)) if rng.random() > 0.03 else float(rng.uniform(0.0, 1.5))
        vv = float(rng.normal(3.5, 0.2))
        if rng.random() < 0.004:
            vh, vv = [(0.0, vv), (vh, 0.0), (-1.0, vv), (math.nan, vv)][int(rng.integers(4))]
        alt = max(alt - vv * 0.5, -5.0)
        est = Estimate(
            time_s=t,
            position_ned_m=np.array([north, east, -alt]),
            velocity_ned_mps=rng.normal(0.0, 5.0, 3),
            euler_rad=np.array([rng.normal(0.0, 0.2), rng.normal(0.0, 0.1), psi]),
            rate_body_radps=rng.normal(0.0, 0.2, 3),
            wind_ned_mps=np.array([wn, we]),
            airspeed_h_mps=vh,
            sink_rate_mps=vv,
            wind_converged=bool(i > 20 and rng.random() > 0.05),
        )
        try:
            out = law.update(est)
        except (ValueError, ArithmeticError) as exc:  # what the drop turns into an error row
            rec.estimates.append(estimate_array(est))
            rec.outputs.append(None)
            rec.status = f"raised {type(exc).__name__}"
            break
        rec.estimates.append(estimate_array(est))
        rec.outputs.append(out)
        rec.sides.append(law.side)
    return rec


if __name__ == "__main__":
    tmp_dir = Path(sys.argv[1])
    print(json.dumps({name: run(name, tmp_dir) for name in sys.argv[2:]}))
