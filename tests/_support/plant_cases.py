"""Wind and density tables of the kinds a drop gives the plant, and states to fly through
them, for the tests of the plant's table lookups (tests/unit/test_wind_interp.py, also in a
subprocess with numba's JIT off)."""

from __future__ import annotations

import numpy as np

from dropsim.truth import trim
from dropsim.truth.atmosphere import Atmosphere
from dropsim.truth.dynamics import IX_D, DensityTable, WindTable
from dropsim.truth.parafoil import parafoil_by_name
from dropsim.truth.wind import DrydenGusts, ProfileWind, RampWind, with_gusts

#: own_drop_1500m.yaml's sheared and veering sounding (altitude m, speed m/s, from deg).
SOUNDING = np.array(
    [
        [0.0, 3.0, 250.0],
        [300.0, 4.5, 260.0],
        [600.0, 6.0, 270.0],
        [900.0, 7.0, 275.0],
        [1200.0, 8.0, 285.0],
        [1500.0, 9.0, 290.0],
    ]
)
RELEASE_M = 1500.0


def tables() -> dict[str, tuple[WindTable, DensityTable]]:
    """Wind and density tables by name: the paper's (a uniform wind or a two-node ramp, the
    constant density), the own drop's sounding with Dryden gusts (1 m nodes, ~1,600 of
    them) and the ISA density above a 420 m site, a ramp under the ISA, and a short sounding
    the release is above (its top holds)."""
    profile = ProfileWind(
        altitude_m=SOUNDING[:, 0],
        speed_mps=SOUNDING[:, 1],
        from_direction_rad=np.radians(SOUNDING[:, 2]),
    )
    gusts = DrydenGusts(w20_mps=profile.surface_speed_mps()).realise(
        np.random.default_rng(20110336),
        top_altitude_m=RELEASE_M + 100.0,
        airspeed_mps=7.9,
        sink_rate_mps=4.6,
    )
    isa = DensityTable(
        *Atmosphere(model="isa").table(ground_elevation_m=420.0, top_altitude_m=RELEASE_M + 100.0)
    )
    constant = DensityTable.constant(1.225)
    ramp = RampWind(speed_mps=4.75, towards_rad=0.3, ground_increment_mps=-1.5)
    short = ProfileWind(
        altitude_m=np.array([0.0, 150.0, 400.0]),
        speed_mps=np.array([2.0, 5.0, 6.5]),
        from_direction_rad=np.radians([200.0, 240.0, 300.0]),
    )
    return {
        "uniform": (WindTable.uniform(4.75, 0.0), constant),
        "ramp at the TIP": (WindTable(*ramp.arrays(212.5)), constant),
        "sounding + gusts, ISA": (WindTable(*with_gusts(profile.arrays(None), gusts)), isa),
        "ramp, ISA": (WindTable(*ramp.arrays(300.0)), isa),
        "short sounding": (WindTable(*short.arrays(None)), DensityTable(
            np.array([0.0, 700.0]), np.array([1.18, 1.11])
        )),
    }  # fmt: skip


def release_state() -> np.ndarray:
    """The slegers2011 canopy trimmed, at :data:`RELEASE_M`."""
    x0 = trim.trim(parafoil_by_name("slegers2011")).state.copy()
    x0[IX_D] = -RELEASE_M
    return x0


def brake_steps(n_steps: int) -> np.ndarray:
    """A brake for each RK4 step: turns both ways and held spells (seeded)."""
    rng = np.random.default_rng(7)
    held = np.repeat(rng.uniform(-0.6, 0.6, n_steps // 40 + 1), 40)[:n_steps]
    return np.ascontiguousarray(held + 0.2 * np.sin(np.arange(n_steps) * 0.01))
