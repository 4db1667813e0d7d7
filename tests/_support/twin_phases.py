"""Run the compiled twins of twins/common.py, frame_state.py, phases.py, spiral.py and
unguided.py over a set of inputs, for tests/unit/test_twin_phases.py.

The test calls :func:`evaluate` in its own process (compiled) and runs this file in a
subprocess with ``NUMBA_DISABLE_JIT=1`` (the same source, interpreted):
``python tests/_support/twin_phases.py INPUTS.npz OUTPUTS.npz``. The inputs are the arrays
:func:`evaluate` documents; the outputs are one array per twin and argument grid, the layout
the test's Python reference builds too.
"""

from __future__ import annotations

import itertools
import sys
from collections.abc import Mapping
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from dropsim.gnc.guidance.twins import common, frame_state, phases, spiral, unguided
from dropsim.gnc.guidance.twins.layout import MAX_EVENTS, N_OUT, N_S, O_FAIL, S_PSI

FloatArray = NDArray[np.float64]

#: Arguments the state functions are evaluated with (the same in the Python reference).
BACKING_DT_S = (0.5, 0.25)
SIDES = (1, -1)
TURN_RADII_M = (37.5, 150.0)
LINES = ((0.0, 0.0), (np.pi, 0.0), (np.pi, 75.0), (0.0, -450.0), (np.pi, 450.0))
TURN_CHANGES_RAD = (-3.0, -0.4, 0.0, 1.2, 2.9, 7.0)
#: The horizon of the state functions' references (the paper's Hp = 10, dt = 0.5 s).
OFFSETS_S = np.arange(1, 11) * 0.5
#: The law twins replayed: name, module.
LAWS = (("spiral", spiral), ("unguided", unguided))


def evaluate(inputs: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    """The twins' outputs over ``inputs``:

    - ``states`` (n, N_S): target-frame states; every state function is evaluated on each,
      over the argument grids above;
    - ``gu_states`` (m, N_S), ``gu_mem`` (m, 2): ``give_up``'s state and reach memory;
    - ``crt_states`` (k, N_S), ``crt_mem`` (k, 4), ``crt_params`` (k, 3: R, tpre, Kturn),
      ``crt_offsets`` (k, H), ``crt_h`` (k,): the constant-rate turn's refs and done;
    - ``crt_start_states`` (j, N_S), ``crt_start_r`` (j,): its start;
    - ``est`` (i, N_EST), ``est_frame`` (i, 3: target north, east, frame heading):
      ``target_state``;
    - ``<law>_lp_<d>``, ``<law>_lm_<d>``, ``<law>_est_<d>`` (T, N_EST), ``<law>_h_<d>``: a law
      replayed over the estimates of drop ``d`` from its packed parameters and memory.
    """
    res = _state_functions(inputs["states"])
    gu = np.zeros((inputs["gu_states"].shape[0], 3))
    for i, (s, mem) in enumerate(zip(inputs["gu_states"], inputs["gu_mem"], strict=True)):
        rm = mem.copy()
        gu[i, 0] = float(phases.give_up(s, rm))
        gu[i, 1:] = rm
    res["give_up"] = gu
    res.update(_constant_rate_turn(inputs))
    res.update(_frames(inputs))
    for name, module in LAWS:
        d = 0
        while f"{name}_est_{d}" in inputs:
            res.update(_replay(name, module, d, inputs))
            d += 1
    return res


def _state_functions(states: FloatArray) -> dict[str, FloatArray]:
    n, h = states.shape[0], OFFSETS_S.shape[0]
    res: dict[str, FloatArray] = {
        "planning_wind": np.array([common.planning_wind_mps(s) for s in states]),
        "fa_offset": np.array([common.fa_offset_rad(s) for s in states]),
        "final_approach": np.array([common.final_approach(s) for s in states]),
        "line_heading": np.array(
            [[common.line_heading(s, d, o) for d, o in LINES] for s in states]
        ).reshape(n, len(LINES)),
        "follow_line": np.array(
            [[common.follow_line(s, d, o) for d, o in LINES] for s in states]
        ).reshape(n, len(LINES)),
        "reach_gap": np.array([phases.reach_gap_m(s) for s in states]).reshape(n, 3),
        "within_reach_again": np.array([phases.within_reach_again(s) for s in states], float),
        "turn_refs": np.zeros((n, len(TURN_CHANGES_RAD), len(SIDES), len(TURN_RADII_M), h)),
        "backing_due": np.zeros((n, 2, 2)),
        "backing_approach": np.zeros((n, len(SIDES), len(BACKING_DT_S), 3)),
        "min_miss": np.zeros((n, len(TURN_RADII_M), 2 + h)),
    }
    for i, s in enumerate(states):
        for (a, change), (b, direction), (c, radius) in itertools.product(
            enumerate(TURN_CHANGES_RAD), enumerate(SIDES), enumerate(TURN_RADII_M)
        ):
            common.turn_refs(
                s, s[S_PSI] + change, direction, radius, OFFSETS_S, res["turn_refs"][i, a, b, c]
            )
        for (a, on), (b, past) in itertools.product(enumerate((True, False)), repeat=2):
            res["backing_due"][i, a, b] = phases.backing_due(s, on, past)
        for (a, side), (b, dt) in itertools.product(enumerate(SIDES), enumerate(BACKING_DT_S)):
            res["backing_approach"][i, a, b] = phases.backing_approach(s, side, dt)
        for a, radius in enumerate(TURN_RADII_M):
            refs = np.zeros(h)
            ramped, psi = phases.min_miss(s, radius, OFFSETS_S, refs)
            res["min_miss"][i, a, 0] = float(ramped)
            res["min_miss"][i, a, 1] = psi if not ramped else 0.0
            res["min_miss"][i, a, 2:] = refs
    return res


def _constant_rate_turn(inputs: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    k = inputs["crt_states"].shape[0]
    hmax = inputs["crt_offsets"].shape[1]
    refs = np.zeros((k, hmax + 2))
    for i in range(k):
        s = inputs["crt_states"][i]
        radius, lead_time, gain = inputs["crt_params"][i]
        offsets = inputs["crt_offsets"][i, : int(inputs["crt_h"][i])]
        out = np.zeros(offsets.shape[0])
        refs[i, 0] = phases.crt_refs(s, radius, lead_time, gain, inputs["crt_mem"][i], offsets, out)
        refs[i, 1] = float(phases.crt_done(s, inputs["crt_mem"][i]))
        refs[i, 2 : 2 + out.shape[0]] = out
    starts = inputs["crt_start_states"]
    mem = np.zeros((starts.shape[0], phases.CRT_MEM_SIZE))
    for i, s in enumerate(starts):
        phases.crt_start(s, inputs["crt_start_r"][i], mem[i])
    return {"crt_refs": refs, "crt_start": mem}


def _frames(inputs: Mapping[str, FloatArray]) -> dict[str, FloatArray]:
    est = inputs["est"]
    out = np.zeros((est.shape[0], N_S + 1))
    mirror = np.zeros((est.shape[0], N_S))
    for i, (e, (tn, te, chi)) in enumerate(zip(est, inputs["est_frame"], strict=True)):
        out[i, N_S] = frame_state.target_state(e, tn, te, chi, out[i, :N_S])
        frame_state.mirrored(out[i, :N_S], mirror[i])
    return {"target_state": out, "mirrored": mirror}


def _replay(
    name: str, module: object, d: int, inputs: Mapping[str, FloatArray]
) -> dict[str, FloatArray]:
    lp = inputs[f"{name}_lp_{d}"].copy()
    lm = inputs[f"{name}_lm_{d}"].copy()
    est = inputs[f"{name}_est_{d}"]
    h = int(inputs[f"{name}_h_{d}"])
    refs = np.zeros((est.shape[0], h))
    outs = np.zeros((est.shape[0], N_OUT))
    events = np.zeros((est.shape[0], MAX_EVENTS, 2))
    update = module.update  # type: ignore[attr-defined]
    for t, e in enumerate(est):
        update(lp, lm, e, refs[t], outs[t], events[t])
        if outs[t, O_FAIL] != 0.0:  # the rest would be flown in Python
            break
    return {f"{name}_refs_{d}": refs, f"{name}_out_{d}": outs, f"{name}_events_{d}": events}


def main() -> None:
    """``python twin_phases.py INPUTS.npz OUTPUTS.npz``."""
    src, dst = sys.argv[1:3]
    with np.load(src) as data:
        inputs = {key: data[key] for key in data.files}
    np.savez(Path(dst), **evaluate(inputs))


if __name__ == "__main__":
    main()
