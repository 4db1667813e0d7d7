"""Tests of the navigator on synthetic kinematic flights and on the 6-DoF plant.

The kinematic flights follow the paper's kinematic model (eq. 2, 11): constant horizontal
airspeed Vh and descent rate Vv in a known constant wind, with straight legs and constant-rate
turns, in a clockwise pattern like the energy-management box of section 2. The plant flights
(``dropsim.truth.dynamics``) add what that model leaves out: the canopy skids in turns, by an
angle that grows with the yaw rate (docs/model/plant.md#steady-turns). Measurements come from the
Table 1 sensor
model (``dropsim.truth.sensors.measure``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from dropsim.frames import dcm_ned_to_body
from dropsim.gnc.navigation import Estimate, NavigationSettings, Navigator
from dropsim.truth.dynamics import IX_D, IX_PSI, IX_R, Plant, WindTable
from dropsim.truth.parafoil import ParafoilParams
from dropsim.truth.sensors import SensorBiases, SensorErrors, draw_biases, measure
from dropsim.truth.trim import trim

G = 9.81
VH = 6.62  # m/s, trim of the Appendix 2 model (docs/model/plant.md#trim)
VV = 3.49  # m/s
WIND = (4.0, 1.5)  # m/s, NED; 4.3 m/s, near the paper's mean of 4.75 m/s (section 6)
PRIOR: dict[str, Any] = {
    "prior_wind_ned_mps": (4.75, 0.0),
    "prior_airspeed_h_mps": 6.82,
    "prior_sink_rate_mps": 3.05,
}
DT = 0.5  # s, the 2 Hz sample rate
TURN_RATE = math.radians(10.0)  # rad/s, about the R = 37.5 m turn (Vh / R = 10.4 deg/s)


def em_pattern(cycles: int = 3) -> list[tuple[float, float]]:
    """(duration_s, turn_rate_radps) segments: a 20 s leg, then clockwise box cycles."""
    segments = [(20.0, 0.0)]
    for _ in range(cycles):
        segments += [(9.0, TURN_RATE), (6.0, 0.0), (9.0, TURN_RATE), (30.0, 0.0)]
    return segments


def kinematic_flight(
    segments: list[tuple[float, float]],
    vh: float = VH,
    vv: float = VV,
    wind: tuple[float, float] = WIND,
    theta: float = 0.0013,
) -> tuple[np.ndarray, np.ndarray]:
    """Sample times (n,) [s] and true states (n, 12) of a constant-airspeed flight.

    Positions are integrated exactly over each constant-rate interval. Bank is coordinated
    (tan phi = Vh psi_dot / g) and pitch constant. u, v, w are the ground velocity in body axes,
    and p, q, r the body rates of the Euler-angle motion.
    """
    north, east, down, psi, t = 0.0, 0.0, -700.0, 0.0, 0.0

    def state(rate: float) -> np.ndarray:
        phi = math.atan(vh * rate / G)
        v_ned = np.array([vh * math.cos(psi) + wind[0], vh * math.sin(psi) + wind[1], vv])
        uvw = dcm_ned_to_body(phi, theta, psi) @ v_ned
        pqr = (
            -math.sin(theta) * rate,
            math.sin(phi) * math.cos(theta) * rate,
            math.cos(phi) * math.cos(theta) * rate,
        )
        return np.array([north, east, down, phi, theta, psi, *uvw, *pqr])

    times, states = [t], [state(segments[0][1])]
    for duration, rate in segments:
        for _ in range(round(duration / DT)):
            if rate == 0.0:
                north += vh * math.cos(psi) * DT
                east += vh * math.sin(psi) * DT
            else:
                north += vh / rate * (math.sin(psi + rate * DT) - math.sin(psi))
                east -= vh / rate * (math.cos(psi + rate * DT) - math.cos(psi))
            north += wind[0] * DT
            east += wind[1] * DT
            down += vv * DT
            psi += rate * DT
            t += DT
            times.append(t)
            states.append(state(rate))
    return np.array(times), np.array(states)


def fly(
    times: np.ndarray,
    states: np.ndarray,
    errors: SensorErrors,
    rng: np.random.Generator,
    biases: SensorBiases | None = None,
    settings: NavigationSettings | None = None,
) -> tuple[Navigator, list[Estimate]]:
    b = draw_biases(errors, rng) if biases is None else biases
    nav = Navigator(settings or NavigationSettings(), **PRIOR)
    return nav, [
        nav.update(t, measure(x, b, errors, rng)) for t, x in zip(times, states, strict=True)
    ]


@pytest.fixture(scope="module")
def pattern() -> tuple[np.ndarray, np.ndarray]:
    return kinematic_flight(em_pattern())


# --- validation ---------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("gps_noise_m", 0.0),
        ("wind_random_walk_mps_per_rts", -0.1),
        ("sink_rate_time_constant_s", math.nan),
        ("position_time_constant_s", -1.0),
        ("prior_skid_gain_sigma_m", -1.0),
        ("skid_gain_random_walk_m_per_rts", math.inf),
    ],
)
def test_settings_reject_bad_values_naming_the_field(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=field):
        NavigationSettings(**{field: value})


def test_navigator_rejects_bad_priors_and_inputs() -> None:
    with pytest.raises(ValueError, match="prior_sink_rate_mps"):
        Navigator(NavigationSettings(), **{**PRIOR, "prior_sink_rate_mps": 0.0})
    with pytest.raises(ValueError, match="prior_wind_ned_mps"):
        Navigator(NavigationSettings(), **{**PRIOR, "prior_wind_ned_mps": (1.0, 2.0, 3.0)})
    nav = Navigator(NavigationSettings(), **PRIOR)
    z = np.zeros(12)
    z[2] = 500.0
    nav.update(0.0, z)
    with pytest.raises(ValueError, match="time_s"):
        nav.update(0.0, z)
    with pytest.raises(ValueError, match="measurement"):
        nav.update(1.0, np.zeros(11))
    z[4] = math.nan
    with pytest.raises(ValueError, match="non-finite"):
        nav.update(1.0, z)


# --- perfect sensors ----------------------------------------------------------------------------


def test_perfect_sensors_give_exact_estimates_after_convergence(pattern) -> None:
    times, states = pattern
    _, est = fly(times, states, SensorErrors.none(), np.random.default_rng(0))
    last = est[-1]
    # The fit model is exact on this flight (chord-corrected turns), but the random-walk
    # model discounts old data, so the prior's error (1.7 m/s) decays geometrically rather than
    # vanishing: 2e-3 m/s left after three box cycles. Bound 0.01 m/s (0.2 % of the wind).
    np.testing.assert_allclose(last.wind_ned_mps, WIND, atol=0.01)
    assert last.airspeed_h_mps == pytest.approx(VH, abs=0.01)
    # The descent-rate low-pass forgets its prior as exp(-t / 10 s): 1e-8 after 180 s.
    assert last.sink_rate_mps == pytest.approx(VV, abs=1e-6)
    assert last.wind_converged
    for e, x in zip(est, states, strict=True):
        # Attitude and rates pass through; the velocity is the exact rotation (round-off).
        np.testing.assert_allclose(e.euler_rad[:2], x[3:5], atol=1e-15)
        assert math.remainder(e.euler_rad[2] - x[5], 2 * math.pi) == pytest.approx(0, abs=1e-12)
        np.testing.assert_allclose(e.rate_body_radps, x[9:12], atol=1e-15)
        v_true = dcm_ned_to_body(*x[3:6]).T @ x[6:9]
        np.testing.assert_allclose(e.velocity_ned_mps, v_true, atol=1e-12)
        # Position: the trapezoid of the velocity cuts the chord of a turn by ~1 cm per sample
        # at 10 deg/s; the GPS pull leaves less than 2 cm (bound 5 cm).
        np.testing.assert_allclose(e.position_ned_m, x[:3], atol=0.05)


def test_a_converged_fit_with_trusted_data_is_exact(pattern) -> None:
    # Telling the filter the data are (almost) perfect makes it converge to round-off level.
    times, states = pattern
    settings = NavigationSettings(gps_noise_m=1e-4, heading_noise_rad=1e-7)
    _, est = fly(times, states, SensorErrors.none(), np.random.default_rng(0), settings=settings)
    # Residual: the prior's error after the random-walk discounting, ~1e-4 m/s (bound 5e-4).
    np.testing.assert_allclose(est[-1].wind_ned_mps, WIND, atol=5e-4)
    assert est[-1].airspeed_h_mps == pytest.approx(VH, abs=5e-4)


def test_wind_needs_a_heading_change_to_converge(pattern) -> None:
    times, states = pattern
    _, est = fly(times, states, SensorErrors(), np.random.default_rng(1))
    flags = np.array([e.wind_converged for e in est])
    # On the first straight leg (20 s) the wind cannot be told from the airspeed.
    assert not flags[times <= 20.0].any()
    # Converged within the first 90 deg turn (20-29 s), and it stays converged.
    first = times[np.argmax(flags)]
    assert 20.0 < first <= 29.0
    assert flags[times >= first].all()


# --- Table 1 errors -----------------------------------------------------------------------------


def test_table1_errors_wind_airspeed_and_sink_rate_converge(pattern) -> None:
    times, states = pattern
    rows = []
    for seed in range(40):
        _, est = fly(times, states, SensorErrors(), np.random.default_rng(100 + seed))
        arr = np.array(
            [
                np.concatenate(
                    [e.position_ned_m, e.wind_ned_mps, [e.airspeed_h_mps, e.sink_rate_mps]]
                )
                for e in est
            ]
        )
        assert np.all(np.isfinite(arr))  # no NaN anywhere along the flight
        assert np.all(arr[:, -1] > 0.0)
        last = est[-1]
        rows.append(
            [*(last.wind_ned_mps - WIND), last.airspeed_h_mps - VH, last.sink_rate_mps - VV]
        )
    errs = np.array(rows)
    # Wind: the Table 1 biases do not enter the fit (GPS bias cancels in the differences,
    # yaw bias is absorbed by the crab term), so what is left is GPS noise: 0.03 m/s (1 sigma,
    # 200 seeds). A fit that ignored the yaw bias would be off by Vh x 2 deg = 0.23 m/s per
    # sigma of bias; the bound of 0.15 m/s per drop separates the two.
    assert np.all(np.abs(errs[:, :2]) < 0.15)
    assert np.all(np.abs(errs[:, :2].mean(axis=0)) < 0.03)  # no systematic error (5 sigma/sqrt(40))
    # Vh: 0.007 m/s (1 sigma); bound 0.05 m/s, 0.75 % of Vh.
    assert np.all(np.abs(errs[:, 2]) < 0.05)
    # Vv: the altimeter-difference low-pass leaves 0.05 m/s (1 sigma, tau = 10 s); bound 0.25
    # m/s per drop (5 sigma, 7 % of Vv) and 0.05 m/s on the mean (the altimeter bias cancels).
    assert np.all(np.abs(errs[:, 3]) < 0.25)
    assert abs(errs[:, 3].mean()) < 0.05


@pytest.mark.parametrize("yaw_bias_deg", [-5.0, 5.0])
def test_yaw_bias_does_not_rotate_the_wind(pattern, yaw_bias_deg: float) -> None:
    times, states = pattern
    noise_only = SensorErrors(
        gps_bias_m=0.0,
        altitude_bias_m=0.0,
        euler_bias_rad=0.0,
        velocity_bias_mps=0.0,
        rate_bias_radps=0.0,
    )
    bias = np.zeros(12)
    bias[5] = math.radians(yaw_bias_deg)  # 2.5 Table 1 sigmas
    bias[3:5] = math.radians(2.0)  # roll and pitch biases too
    bias[6:9] = 0.1  # and the body velocities
    nav, est = fly(times, states, noise_only, np.random.default_rng(3), biases=SensorBiases(bias))
    # A 5 deg rotation of the wind would be a 0.38 m/s error; the same noise-limited bound as
    # the Table 1 test applies.
    np.testing.assert_allclose(est[-1].wind_ned_mps, WIND, atol=0.15)
    assert est[-1].airspeed_h_mps == pytest.approx(VH, abs=0.05)
    # The crab term has found the bias: the air velocity lies -bias from the measured heading
    # (0.5 deg: the GPS-noise-limited resolution of c / Vh, 0.06 m/s).
    assert math.degrees(nav.crab_angle_rad) == pytest.approx(-yaw_bias_deg, abs=0.5)


def test_yaw_bias_rotates_the_inertial_velocity(pattern) -> None:
    # Documented: velocity_ned_mps is the measured body velocity rotated by the measured
    # angles, so a yaw bias b rotates it by b about the vertical. Perfect sensors otherwise.
    times, states = pattern
    b = math.radians(3.0)
    bias = np.zeros(12)
    bias[5] = b
    _, est = fly(
        times, states, SensorErrors.none(), np.random.default_rng(6), biases=SensorBiases(bias)
    )
    rot = np.array(
        [[math.cos(b), -math.sin(b), 0.0], [math.sin(b), math.cos(b), 0.0], [0.0, 0.0, 1.0]]
    )
    for e, x in zip(est, states, strict=True):
        v_true = dcm_ned_to_body(*x[3:6]).T @ x[6:9]
        np.testing.assert_allclose(e.velocity_ned_mps, rot @ v_true, atol=1e-12)  # round-off


# --- freezing -----------------------------------------------------------------------------------


def test_freeze_holds_air_data_and_unfreeze_resumes() -> None:
    # Fly the pattern, then change the wind (a new flight from the same end point would do;
    # here the second half simply has a different wind).
    times, states = kinematic_flight(em_pattern(2))
    t2, s2 = kinematic_flight(em_pattern(2), wind=(2.0, 3.0))
    s2[:, :3] += states[-1, :3] - s2[0, :3]
    t2 = t2[1:] + times[-1]
    s2 = s2[1:]
    errors = SensorErrors()
    rng = np.random.default_rng(4)
    b = draw_biases(errors, rng)
    nav = Navigator(NavigationSettings(), **PRIOR)
    for t, x in zip(times, states, strict=True):
        held = nav.update(t, measure(x, b, errors, rng))
    nav.freeze_air_data()
    assert nav.air_data_frozen
    n_frozen = len(t2) // 2
    for t, x in zip(t2[:n_frozen], s2[:n_frozen], strict=True):
        e = nav.update(t, measure(x, b, errors, rng))
        # Held exactly while frozen ...
        np.testing.assert_array_equal(e.wind_ned_mps, held.wind_ned_mps)
        assert e.airspeed_h_mps == held.airspeed_h_mps
        assert e.sink_rate_mps == held.sink_rate_mps
        # ... while position still follows the GPS (bias 2 m 1 sigma, so 10 m is generous).
        assert np.all(np.abs(e.position_ned_m - x[:3]) < 10.0)
    nav.unfreeze_air_data()
    for t, x in zip(t2[n_frozen:], s2[n_frozen:], strict=True):
        e = nav.update(t, measure(x, b, errors, rng))
    # After unfreezing it re-converges on the new wind (bound as in the Table 1 test, plus
    # the shorter, half-cycle record since unfreezing: 0.3 m/s).
    np.testing.assert_allclose(e.wind_ned_mps, (2.0, 3.0), atol=0.3)


def test_estimate_arrays_are_independent_copies(pattern) -> None:
    times, states = pattern
    nav = Navigator(NavigationSettings(), **PRIOR)
    errors = SensorErrors.none()
    rng = np.random.default_rng(5)
    b = draw_biases(errors, rng)
    first = nav.update(times[0], measure(states[0], b, errors, rng))
    kept = first.position_ned_m.copy()
    first.position_ned_m[:] = 1e9
    second = nav.update(times[1], measure(states[1], b, errors, rng))
    assert np.all(np.abs(second.position_ned_m - states[1, :3]) < 1.0)
    np.testing.assert_array_equal(kept, states[0, :3])


# --- the 6-DoF plant: skidding turns ------------------------------------------------------------

PLANT_WIND = (4.0, 1.5)  # m/s, NED, as for the kinematic flights
PLANT_DT = 0.05  # s, the RK4 step of the closed loop (section 6)
# (duration_s, brake delta_a / d) segments. First an energy-management-like history: a 20 s
# leg and four 90 deg right turns at about 10 deg/s (brake 0.37, docs/model/plant.md#steady-turns),
# during which
# the wind, Vh and the skid gain are learned (116 s) ...
LEARN = [(20.0, 0.0)] + [(9.0, 0.37), (15.0, 0.0)] * 4
# ... then the turns under test, left and right, from 7 deg/s to full brake (28 deg/s), each
# followed by a 15 s leg; the last one is final-turn-like (180 deg at 10 deg/s).
TURNS = [(4.5, -0.7), (15.0, 0.0), (3.0, 1.0), (15.0, 0.0), (12.0, -0.25), (15.0, 0.0)]
TURNS += [(6.0, 0.5), (15.0, 0.0), (3.0, -1.0), (15.0, 0.0), (18.0, 0.37), (15.0, 0.0)]
T_LEARNED = sum(d for d, _ in LEARN)
#: The four-parameter fit of earlier versions: the skid term switched off.
NO_SKID = NavigationSettings(prior_skid_gain_sigma_m=0.0)


def plant_flight(
    segments: list[tuple[float, float]], wind: tuple[float, float] = PLANT_WIND
) -> tuple[np.ndarray, np.ndarray]:
    """Sample times (n,) [s] and true states (n, 12) of the 6-DoF plant under constant brakes.

    Starts from the trim glide carried by the wind, high enough never to land, and samples
    the state every ``DT`` (2 Hz).
    """
    params = ParafoilParams()
    plant = Plant(params)
    table = WindTable.uniform(*wind)
    x = trim(params).state.copy()
    x[IX_D] = -3000.0
    x[6:9] += dcm_ned_to_body(x[3], x[4], x[5]) @ np.array([wind[0], wind[1], 0.0])
    n_sub = round(DT / PLANT_DT)
    states = [x.copy()]
    for duration, brake in segments:
        for _ in range(round(duration / DT)):
            out, _ = plant.propagate(x, brake, n_sub, PLANT_DT, table)
            x = out[n_sub].copy()
            states.append(x)
    return DT * np.arange(len(states)), np.array(states)


def plant_skid_gain(brake: float) -> float:
    """The plant's own ``d``: horizontal air velocity across the heading per unit body yaw
    rate in a settled turn, still air [m/s per rad/s]."""
    _, states = plant_flight([(40.0, brake)], wind=(0.0, 0.0))
    x = states[-1]
    v = dcm_ned_to_body(*x[3:6]).T @ x[6:9]
    lateral = -math.sin(x[IX_PSI]) * v[0] + math.cos(x[IX_PSI]) * v[1]
    return lateral / x[IX_R]


@pytest.fixture(scope="module")
def plant_turns() -> tuple[np.ndarray, np.ndarray]:
    return plant_flight(LEARN + TURNS)


def plant_errors(
    times: np.ndarray,
    states: np.ndarray,
    settings: NavigationSettings,
    errors: SensorErrors,
    seed: int,
) -> tuple[Navigator, np.ndarray, np.ndarray]:
    """Largest wind error |W_est - W| and Vh error |Vh_est - Vh_trim| [m/s] once learned.

    Vh is compared with the trim glide's 6.625 m/s (docs/model/plant.md#trim): the navigator reports
    the
    airspeed of straight flight, and the plant's own horizontal airspeed in turns is at most
    0.06 m/s above it (full brake, docs/model/plant.md#steady-turns).
    """
    nav, est = fly(times, states, errors, np.random.default_rng(seed), settings=settings)
    vh_trim = trim(ParafoilParams()).Vh_mps
    after = times > T_LEARNED
    wind = np.array([e.wind_ned_mps for e in est])[after]
    vh = np.array([e.airspeed_h_mps for e in est])[after]
    return nav, np.hypot(*(wind - PLANT_WIND).T), np.abs(vh - vh_trim)


def test_plant_skid_is_proportional_to_the_yaw_rate() -> None:
    # The premise of the skid term: the plant's lateral air velocity per unit yaw rate is
    # nearly the same at every turn rate, -3.9 m at 7 deg/s to -4.3 m at 28 deg/s (sideslip
    # plus the banked vertical airspeed), and it is symmetric left and right.
    gains = [plant_skid_gain(b) for b in (0.25, 0.5, 1.0)]
    assert all(-4.5 < g < -3.7 for g in gains)
    assert plant_skid_gain(-0.5) == pytest.approx(gains[1], rel=1e-6)


def test_skid_term_keeps_wind_and_vh_through_plant_turns(plant_turns) -> None:
    # Perfect sensors isolate the model error. With the skid term what is left is the lag of
    # the skid behind the yaw rate (the lateral mode, tau = 1.3 s, docs/model/plant.md#modes) and
    # the
    # along-heading airspeed drop of hard turns (0.28 m/s at full brake), which the fit does
    # not model: 0.05 m/s of wind and 0.025 m/s of Vh over the whole sequence (bounds 0.08
    # and 0.04 m/s).
    times, states = plant_turns
    nav, wind_err, vh_err = plant_errors(
        times, states, NavigationSettings(), SensorErrors.none(), 0
    )
    assert wind_err.max() < 0.08
    assert vh_err.max() < 0.04
    # The fitted gain agrees with the plant's own (-3.9 to -4.3 m, previous test) to the
    # nonlinearity of that range: the fit found it from the flight, it was not told.
    assert -4.5 < nav.skid_gain_m < -3.8
    # Without the term the crab parameter must chase the skid of every turn: 0.29 m/s of wind
    # and 0.07 m/s of Vh error (bounds 0.2 and 0.05 m/s, above the new fit's 0.08 and 0.04).
    old, old_wind, old_vh = plant_errors(times, states, NO_SKID, SensorErrors.none(), 0)
    assert old.skid_gain_m == 0.0
    assert old_wind.max() > 0.2
    assert old_vh.max() > 0.05


def test_skid_term_with_table1_errors_through_plant_turns(plant_turns) -> None:
    times, states = plant_turns
    new, old, gains = [], [], []
    for seed in range(40):
        nav, w, v = plant_errors(times, states, NavigationSettings(), SensorErrors(), 200 + seed)
        new.append((w.max(), v.max()))
        gains.append(nav.skid_gain_m)
        _, w, v = plant_errors(times, states, NO_SKID, SensorErrors(), 200 + seed)
        old.append((w.max(), v.max()))
    new_a, old_a = np.array(new), np.array(old)
    # Wind: the largest error over the 137 s of turns is 0.10-0.17 m/s per drop: GPS noise
    # (0.03 m/s per component at any one time, see the Table 1 test above; this is the
    # largest of some ten independent values) on top of the 0.05 m/s model residual of the
    # perfect-sensor run. Bound 0.25 m/s per drop. The old fit reaches 0.30-0.37 m/s, and is
    # worse in every drop with the same noise.
    assert np.all(new_a[:, 0] < 0.25)
    assert np.median(old_a[:, 0]) > 0.25
    assert np.all(new_a[:, 0] < old_a[:, 0])
    # Vh: 0.03-0.08 m/s per drop (bound 0.1 m/s, 1.5 % of Vh) against a median of 0.09 m/s
    # for the old fit; the new median is 0.55 of the old (bound 0.65).
    assert np.all(new_a[:, 1] < 0.1)
    assert np.median(new_a[:, 1]) < 0.65 * np.median(old_a[:, 1])
    # The gain is found in every drop: -4.14 m mean, 0.18 m spread (bound: the plant's range
    # widened by 0.6 m, 3 sigma). A yaw-rate bias b shifts only the crab term, by -d b.
    assert np.all((np.array(gains) > -4.9) & (np.array(gains) < -3.3))


def test_zero_prior_sigma_removes_the_skid_term(plant_turns) -> None:
    times, states = plant_turns
    a = NavigationSettings(prior_skid_gain_sigma_m=0.0, skid_gain_random_walk_m_per_rts=0.0)
    b = NavigationSettings(prior_skid_gain_sigma_m=0.0, skid_gain_random_walk_m_per_rts=1.0)
    nav_a, est_a = fly(times, states, SensorErrors(), np.random.default_rng(7), settings=a)
    nav_b, est_b = fly(times, states, SensorErrors(), np.random.default_rng(7), settings=b)
    # d stays exactly 0 with zero variance, whatever its random walk.
    assert nav_a.skid_gain_m == nav_b.skid_gain_m == 0.0
    assert nav_a.skid_gain_sigma_m == nav_b.skid_gain_sigma_m == 0.0
    for ea, eb in zip(est_a, est_b, strict=True):
        np.testing.assert_array_equal(ea.wind_ned_mps, eb.wind_ned_mps)
        assert ea.airspeed_h_mps == eb.airspeed_h_mps


def test_skid_term_is_harmless_without_skid(pattern) -> None:
    # On the kinematic flights (no skid) the gain stays near 0: 0.007 m with perfect sensors,
    # the leftover of the prior's error, which the fit shares out over its parameters.
    times, states = pattern
    nav, _ = fly(times, states, SensorErrors.none(), np.random.default_rng(0))
    assert abs(nav.skid_gain_m) < 0.05


# -- the compiled step ------------------------------------------------------------------------

_REPLAY = """
import json, math, sys
import numpy as np
from dropsim.gnc.navigation import NavigationSettings, Navigator

def replay():
    rng = np.random.default_rng(5)
    out = []
    for trial in range(6):
        settings = NavigationSettings(
            position_time_constant_s=(1.0, 0.0)[trial % 2],
            prior_skid_gain_sigma_m=(5.0, 0.0)[trial % 3 == 0],
        )
        nav = Navigator(settings, prior_wind_ned_mps=(rng.normal(), rng.normal()),
                        prior_airspeed_h_mps=6.8, prior_sink_rate_mps=3.05)
        psi = n = e = 0.0
        alt = 700.0
        for k in range(300):
            r = 0.3 * math.sin(0.05 * k + trial)
            psi = (psi + 0.5 * r + math.pi) % (2.0 * math.pi) - math.pi
            n += 0.5 * (6.6 * math.cos(psi) + 3.0) + rng.normal(0.0, 0.5)
            e += 0.5 * 6.6 * math.sin(psi) + rng.normal(0.0, 0.5)
            alt -= 1.5 + rng.normal(0.0, 0.1)
            m = np.array([n, e, alt, rng.normal(0, 0.05), rng.normal(0, 0.05), psi, 6.6,
                          rng.normal(0, 0.3), 3.0, 0.01, 0.02, r])
            if k == 120:
                nav.freeze_air_data()
            if k == 170:
                nav.unfreeze_air_data()
            est = nav.update(0.5 * k, m)
            out.append([est.time_s, *est.position_ned_m.tolist(), *est.velocity_ned_mps.tolist(),
                        *est.euler_rad.tolist(), *est.rate_body_radps.tolist(),
                        *est.wind_ned_mps.tolist(), est.airspeed_h_mps, est.sink_rate_mps,
                        float(est.wind_converged)])
        out.append(nav.fit_covariance.ravel().tolist() + [nav.skid_gain_m, nav.crab_angle_rad])
    return out

if __name__ == "__main__":
    print(json.dumps([[repr(v) for v in row] for row in replay()]))
"""


def test_the_compiled_step_is_the_interpreted_one_to_the_last_bit(tmp_path) -> None:
    """The navigator's step is compiled by numba (no fast-math); run by the interpreter
    (NUMBA_DISABLE_JIT=1, the same source) it gives the same floats bit for bit, over
    straight flight, turns, a frozen interval and both skid settings (1,800 updates)."""
    import json
    import os
    import subprocess
    import sys

    script = tmp_path / "replay.py"
    script.write_text(_REPLAY)

    def run(jit: bool) -> list[list[str]]:
        env = dict(os.environ)
        if not jit:
            env["NUMBA_DISABLE_JIT"] = "1"
        done = subprocess.run(
            [sys.executable, str(script)], env=env, capture_output=True, text=True, check=True
        )
        return json.loads(done.stdout)

    compiled, interpreted = run(True), run(False)
    assert len(compiled) == 6 * 301
    assert compiled == interpreted
