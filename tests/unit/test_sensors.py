"""Tests of the Table 1 sensor model (Slegers & Yakimenko 2011, section 6, Table 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from dropsim.frames import wrap_angle
from dropsim.truth.sensors import (
    IM_ALT,
    IM_PSI,
    MEASUREMENT_NAMES,
    N_CHANNELS,
    SensorBiases,
    SensorErrors,
    SensorSampler,
    draw_biases,
    measure,
)

# Table 1, one sigma, in its own units: (bias, noise) per group.
TABLE_1 = {
    "gps": (2.0, 0.5),  # m
    "altitude": (2.0, 0.5),  # m
    "euler": (2.0, 1.0),  # deg
    "velocity": (0.1, 0.2),  # m/s
    "rate": (1.0, 1.0),  # deg/s
}
GROUP_OF_CHANNEL = ["gps"] * 2 + ["altitude"] + ["euler"] * 3 + ["velocity"] * 3 + ["rate"] * 3
IN_SI = {
    "gps": 1.0,
    "altitude": 1.0,
    "euler": math.pi / 180,
    "velocity": 1.0,
    "rate": math.pi / 180,
}

# Sample size of the statistical tests and the false-alarm probability of each check. The
# tolerances are derived from these (chi-square quantiles for variances, normal for means).
N = 4000
P_FALSE = 1e-6


def expected_sigmas(column: int) -> np.ndarray:
    return np.array([TABLE_1[g][column] * IN_SI[g] for g in GROUP_OF_CHANNEL])


def a_state(rng: np.random.Generator, psi: float | None = None) -> np.ndarray:
    """A plausible flight state: [n, e, d, phi, theta, psi, u, v, w, p, q, r]."""
    x = np.array(
        [
            rng.uniform(-800, 800),
            rng.uniform(-800, 800),
            -rng.uniform(0, 700),
            rng.normal(0, 0.1),
            rng.normal(0, 0.05),
            rng.uniform(-math.pi, math.pi) if psi is None else psi,
            rng.normal(6.6, 0.5),
            rng.normal(0, 1.0),
            rng.normal(3.5, 0.3),
            rng.normal(0, 0.1),
            rng.normal(0, 0.1),
            rng.normal(0, 0.3),
        ]
    )
    return x


def truth_as_measured(x: np.ndarray) -> np.ndarray:
    z = x.copy()
    z[IM_ALT] = -x[2]
    if not -math.pi < x[5] <= math.pi:  # documented: a heading in range is passed as is
        z[IM_PSI] = wrap_angle(float(x[5]))
    return z


def variance_bounds(n: int) -> tuple[float, float]:
    """Two-sided bounds on s^2 / sigma^2 for n normal samples, from chi-square(n - 1)."""
    lo = stats.chi2.ppf(P_FALSE / 2, n - 1) / (n - 1)
    hi = stats.chi2.ppf(1 - P_FALSE / 2, n - 1) / (n - 1)
    return float(lo), float(hi)


Z_MEAN = float(stats.norm.ppf(1 - P_FALSE / 2))  # bound on |mean| in units of sigma / sqrt(n)


# --- defaults and validation --------------------------------------------------------------------


def test_defaults_are_table_1_in_si() -> None:
    e = SensorErrors()
    np.testing.assert_allclose(e.bias_sigmas(), expected_sigmas(0), rtol=1e-15)
    np.testing.assert_allclose(e.noise_sigmas(), expected_sigmas(1), rtol=1e-15)
    assert e.euler_bias_rad == pytest.approx(math.radians(2.0), rel=1e-15)
    assert e.rate_noise_radps == pytest.approx(math.radians(1.0), rel=1e-15)
    # All sensors at the 2 Hz guidance/control rate (the paper gives no rates).
    assert e.sample_period_s == 0.5
    assert len(MEASUREMENT_NAMES) == N_CHANNELS == 12


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("gps_bias_m", -1.0),
        ("euler_noise_rad", math.nan),
        ("velocity_bias_mps", math.inf),
        ("sample_period_s", 0.0),
        ("rate_noise_radps", "1"),
    ],
)
def test_errors_reject_bad_values_naming_the_field(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=field):
        SensorErrors(**{field: value})  # type: ignore[arg-type]


def test_biases_validate_shape_and_are_read_only() -> None:
    with pytest.raises(ValueError, match="values"):
        SensorBiases(np.zeros(11))
    with pytest.raises(ValueError, match="values"):
        SensorBiases(np.full(12, math.nan))
    b = SensorBiases(np.ones(12))
    with pytest.raises(ValueError):
        b.values[0] = 2.0


# --- perfect sensors ----------------------------------------------------------------------------


def test_zero_sigmas_measure_the_truth_exactly() -> None:
    rng = np.random.default_rng(1)
    errors = SensorErrors.none()
    biases = draw_biases(errors, rng)
    assert np.all(biases.values == 0.0)
    for psi in (None, 0.3, math.pi, -math.pi + 1e-9, 7.0, -10.0, 3 * math.pi, -3 * math.pi):
        x = a_state(rng, psi)
        z = measure(x, biases, errors, rng)
        # Exact: bias and noise are exactly zero, so nothing may perturb the truth.
        expected = truth_as_measured(x)
        if -math.pi < x[5] <= math.pi:
            np.testing.assert_array_equal(z, expected)
        else:  # wrapped: equal to frames.wrap_angle to a few ulp of pi
            np.testing.assert_array_equal(np.delete(z, IM_PSI), np.delete(expected, IM_PSI))
            assert z[IM_PSI] == pytest.approx(expected[IM_PSI], abs=4 * np.spacing(math.pi))
        assert -math.pi < z[IM_PSI] <= math.pi


def test_altitude_is_minus_down_and_channels_do_not_leak() -> None:
    # Noise on the GPS only: every other channel is exact; altitude is -down.
    rng = np.random.default_rng(2)
    errors = SensorErrors(
        gps_noise_m=0.5,
        **{
            f: 0.0
            for f in (
                "gps_bias_m",
                "altitude_bias_m",
                "altitude_noise_m",
                "euler_bias_rad",
                "euler_noise_rad",
                "velocity_bias_mps",
                "velocity_noise_mps",
                "rate_bias_radps",
                "rate_noise_radps",
            )
        },
    )
    x = a_state(rng, 0.5)
    z = measure(x, SensorBiases.zero(), errors, rng)
    np.testing.assert_array_equal(z[2:], truth_as_measured(x)[2:])
    assert z[IM_ALT] == -x[2]
    assert np.all(z[:2] != x[:2])


# --- statistics ---------------------------------------------------------------------------------


def test_biases_match_the_configured_sigmas() -> None:
    errors = SensorErrors()
    rng = np.random.default_rng(3)
    draws = np.array([draw_biases(errors, rng).values for _ in range(N)])
    sigma = errors.bias_sigmas()
    lo, hi = variance_bounds(N)
    ratio = draws.var(axis=0, ddof=1) / sigma**2
    assert np.all((lo < ratio) & (ratio < hi)), ratio
    assert np.all(np.abs(draws.mean(axis=0)) < Z_MEAN * sigma / math.sqrt(N))
    # Independent across channels: |r| < z / sqrt(N) for a zero true correlation.
    corr = np.corrcoef(draws, rowvar=False)
    assert np.all(np.abs(corr[~np.eye(12, dtype=bool)]) < Z_MEAN / math.sqrt(N))


def test_bias_is_held_for_the_whole_drop() -> None:
    errors = SensorErrors()
    rng = np.random.default_rng(4)
    biases = draw_biases(errors, rng)
    no_noise = SensorErrors(
        gps_noise_m=0.0,
        altitude_noise_m=0.0,
        euler_noise_rad=0.0,
        velocity_noise_mps=0.0,
        rate_noise_radps=0.0,
    )
    x = a_state(rng, 0.2)
    for _ in range(5):
        z = measure(x, biases, no_noise, rng)
        # x + b - x is b to round-off of the state's magnitude (800 m: ~1e-13 m).
        np.testing.assert_allclose(z - truth_as_measured(x), biases.values, atol=1e-12)


def test_noise_matches_the_configured_sigmas_and_is_white() -> None:
    errors = SensorErrors()
    rng = np.random.default_rng(5)
    biases = draw_biases(errors, rng)
    x = a_state(rng, 0.0)  # heading far from the +-pi cut, so wrapping plays no part
    truth = truth_as_measured(x) + biases.values
    res = np.array([measure(x, biases, errors, rng) - truth for _ in range(N)])
    sigma = errors.noise_sigmas()
    lo, hi = variance_bounds(N)
    ratio = res.var(axis=0, ddof=1) / sigma**2
    assert np.all((lo < ratio) & (ratio < hi)), ratio
    assert np.all(np.abs(res.mean(axis=0)) < Z_MEAN * sigma / math.sqrt(N))
    bound = Z_MEAN / math.sqrt(N)  # zero true correlation
    corr = np.corrcoef(res, rowvar=False)
    assert np.all(np.abs(corr[~np.eye(12, dtype=bool)]) < bound)
    lag1 = np.array([np.corrcoef(res[1:, i], res[:-1, i])[0, 1] for i in range(12)])
    assert np.all(np.abs(lag1) < bound)


def test_measured_heading_is_wrapped_near_the_cut() -> None:
    errors = SensorErrors()
    rng = np.random.default_rng(6)
    biases = draw_biases(errors, rng)
    x = a_state(rng, math.pi - 1e-3)
    psi = np.array([measure(x, biases, errors, rng)[IM_PSI] for _ in range(500)])
    assert np.all((psi > -math.pi) & (psi <= math.pi))
    assert np.any(psi < 0.0) and np.any(psi > 0.0)  # both sides of the cut occur


# --- randomness ---------------------------------------------------------------------------------


def _sequence(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    errors = SensorErrors()
    biases = draw_biases(errors, rng)
    x = a_state(np.random.default_rng(99), 1.0)
    return np.array([measure(x, biases, errors, rng) for _ in range(20)])


def test_same_seed_same_measurements() -> None:
    np.testing.assert_array_equal(_sequence(7), _sequence(7))
    assert not np.array_equal(_sequence(7), _sequence(8))


def test_randomness_only_through_the_generator() -> None:
    legacy = np.random.get_state()  # noqa: NPY002 - checking that nobody touches it
    rng = np.random.default_rng(9)
    twin = np.random.default_rng(9)
    errors = SensorErrors()
    biases = draw_biases(errors, rng)
    measure(a_state(np.random.default_rng(0)), biases, errors, rng)
    # Exactly 12 normals for the biases and 12 per sample, whatever the sigmas.
    twin.standard_normal(24)
    assert rng.bit_generator.state == twin.bit_generator.state
    after = np.random.get_state()  # noqa: NPY002
    assert legacy[0] == after[0] and np.array_equal(legacy[1], after[1])


def test_biases_compare_by_value() -> None:
    a = draw_biases(SensorErrors(), np.random.default_rng(10))
    b = draw_biases(SensorErrors(), np.random.default_rng(10))
    assert a == b and hash(a) == hash(b)
    assert a != SensorBiases.zero()


@pytest.mark.parametrize("n_samples", [0, 1, 7, 64, 65, 200])
def test_block_sampler_equals_one_draw_per_sample(n_samples: int) -> None:
    """SensorSampler (the closed loop's noise drawn 64 samples at a time) gives exactly the
    measurements of one measure() call per sample, and close() leaves the generator in the
    state those calls would: the per-drop sensor stream is the same, bit for bit."""
    errors = SensorErrors()
    rng_a, rng_b = np.random.default_rng(7), np.random.default_rng(7)
    biases = draw_biases(errors, rng_a)
    assert draw_biases(errors, rng_b) == biases
    sampler = SensorSampler(errors, biases, rng_b)
    state = np.linspace(-3.0, 3.0, N_CHANNELS)
    for k in range(n_samples):
        state[5] = 0.4 * k  # psi passes the wrap at pi
        assert np.array_equal(sampler.measure(state), measure(state, biases, errors, rng_a))
    sampler.close()
    assert rng_b.bit_generator.state == rng_a.bit_generator.state
    assert rng_b.standard_normal() == rng_a.standard_normal()
