"""Dispersion statistics against closed-form values of the circular and elliptical normal.

Sources: for a circular normal with per-axis standard deviation sigma, the radial miss is
Rayleigh distributed, so the radius holding a fraction p is ``sigma * sqrt(-2 ln(1 - p))``
(R50 = CEP = 1.1774 sigma, R90 = 2.1460 sigma, R95 = 2.4477 sigma; e.g. Papoulis &
Pillai, *Probability, Random Variables and Stochastic Processes*, 4th ed., Rayleigh
distribution). The chi-square quantile with 2 degrees of freedom is ``-2 ln(1 - p)`` (same
identity). The CEP definition is that of Slegers & Yakimenko (2011), section 6.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from dropsim.campaign import stats

SIGMA = 10.0


def circular(n: int, seed: int, sigma: float = SIGMA) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.normal(0.0, sigma, n), rng.normal(0.0, sigma, n)


def landed(n: int) -> np.ndarray:
    return np.full(n, "landed")


@pytest.mark.parametrize(
    ("p", "factor"), [(0.5, 1.1774), (0.9, 2.1460), (0.95, 2.4477), (0.99, 3.0349)]
)
def test_rayleigh_quantile_identity(p: float, factor: float) -> None:
    """sqrt(-2 ln(1-p)) is the tabulated Rayleigh quantile, to the 4 decimals quoted."""
    assert math.sqrt(stats.chi2_2dof_scale(p)) == pytest.approx(factor, abs=5e-5)


def test_cep_r90_r95_of_circular_normal() -> None:
    """200,000 impacts: the sample quantiles have a relative standard error below 0.3 %
    (asymptotic quantile variance p(1-p)/(n f^2)), so 1 % is a 3-sigma-plus tolerance."""
    x, y = circular(200_000, seed=1)
    s = stats.dispersion_stats(x, y, landed(x.size), np.random.default_rng(0), n_bootstrap=50)
    assert s.cep_m == pytest.approx(1.1774 * SIGMA, rel=0.01)
    assert s.r90_m == pytest.approx(2.1460 * SIGMA, rel=0.01)
    assert s.r95_m == pytest.approx(2.4477 * SIGMA, rel=0.01)
    # Unbiased impacts: the CEP about the MPI equals the CEP about the target.
    assert s.cep_mpi_m == pytest.approx(s.cep_m, rel=0.01)
    assert s.std_x_m == pytest.approx(SIGMA, rel=0.01)
    assert s.std_y_m == pytest.approx(SIGMA, rel=0.01)


def test_cep_interpolation_rule() -> None:
    """The stated rule: even count -> mean of the two middle radii, odd -> the middle one."""
    assert stats.cep([1.0, 2.0, 3.0, 10.0]) == 2.5
    assert stats.cep([5.0, 1.0, 3.0]) == 3.0
    r = np.arange(1.0, 101.0)  # 100 radii: exactly 50 strictly inside the CEP circle
    c = stats.cep(r)
    assert np.count_nonzero(r < c) == 50
    assert math.isnan(stats.cep([]))
    with pytest.raises(ValueError, match="non-finite"):
        stats.cep([1.0, math.nan])


def test_bias_moves_the_mpi_not_the_cep_about_it() -> None:
    """A constant offset is the MPI; the CEP about the MPI is the unbiased CEP."""
    x, y = circular(100_000, seed=2)
    s = stats.dispersion_stats(
        x + 30.0, y - 5.0, landed(x.size), np.random.default_rng(0), n_bootstrap=20
    )
    assert s.mpi_x_m == pytest.approx(30.0, abs=0.2)  # 5 standard errors of the mean
    assert s.mpi_y_m == pytest.approx(-5.0, abs=0.2)
    assert s.cep_mpi_m == pytest.approx(1.1774 * SIGMA, rel=0.01)
    assert s.cep_m > 25.0


def test_bootstrap_interval_coverage() -> None:
    """Percentile-bootstrap 95 % interval of the CEP of 100 impacts covers the true
    1.1774 sigma in about 95 % of seeded repetitions. 300 repetitions: binomial standard
    error 1.3 %; the percentile bootstrap of a median is known to be slightly liberal or
    conservative at n = 100, so [0.90, 0.99] is the accepted band."""
    truth = 1.1774 * SIGMA
    master = np.random.SeedSequence(2011)
    covered = 0
    reps = 300
    for child in master.spawn(reps):
        data_rng, boot_rng = (np.random.default_rng(s) for s in child.spawn(2))
        r = np.hypot(data_rng.normal(0, SIGMA, 100), data_rng.normal(0, SIGMA, 100))
        low, high = stats.bootstrap_cep_ci(r, boot_rng, n_bootstrap=1000)
        covered += low <= truth <= high
    assert 0.90 <= covered / reps <= 0.99


def test_bootstrap_is_seeded_and_blocked() -> None:
    """Same generator state, same interval; blocks of resamples do not change the draw
    order (n = 30,000 uses blocks of 16 resamples)."""
    x, y = circular(30_000, seed=3)
    r = np.hypot(x, y)
    a = stats.bootstrap_cep_ci(r, np.random.default_rng(5), n_bootstrap=200)
    b = stats.bootstrap_cep_ci(r, np.random.default_rng(5), n_bootstrap=200)
    assert a == b
    assert a[0] < stats.cep(r) < a[1]


@pytest.mark.parametrize("p", [0.5, 0.95])
def test_ellipse_containment_of_correlated_normal(p: float) -> None:
    """Correlated normal (sigmas 20 and 5 m along a 30 deg axis): the p ellipse holds a
    fraction p of the points (binomial standard error < 0.2 % at n = 50,000; 1 % allowed)
    and its axes are sqrt(chi2_2(p)) times the principal sigmas."""
    rng = np.random.default_rng(4)
    n = 50_000
    u, v = rng.normal(0, 20.0, n), rng.normal(0, 5.0, n)
    ang = math.radians(30.0)
    x = 3.0 + math.cos(ang) * u - math.sin(ang) * v
    y = -2.0 + math.sin(ang) * u + math.cos(ang) * v
    e = stats.containment_ellipse(x, y, p)
    assert np.mean(e.contains(x, y)) == pytest.approx(p, abs=0.01)
    k = math.sqrt(-2.0 * math.log(1.0 - p))
    assert e.semi_major_m == pytest.approx(k * 20.0, rel=0.02)
    assert e.semi_minor_m == pytest.approx(k * 5.0, rel=0.02)
    assert math.degrees(e.orientation_rad) == pytest.approx(30.0, abs=1.0)
    assert (e.center_x_m, e.center_y_m) == pytest.approx((3.0, -2.0), abs=0.3)
    assert e.label == f"{100 * p:g} % ellipse"


def test_failed_drops_are_excluded_and_counted() -> None:
    """Failures (and 'landed' rows with a NaN impact) are left out of every statistic."""
    x, y = circular(400, seed=6)
    status = landed(400).astype(object)
    status[:7] = "error"
    status[7:10] = "diverged"
    status[10] = "timeout"
    x = x.copy()
    x[:11] = 1e6  # would dominate the CEP if included
    x[11] = math.nan  # 'landed' but no impact
    s = stats.dispersion_stats(x, y, status, np.random.default_rng(0), n_bootstrap=100)
    assert s.n_drops == 400
    assert s.n_landed == 388
    assert s.n_failed == 12
    assert dict(s.failures) == {"error": 7, "diverged": 3, "timeout": 1, "landed_nonfinite": 1}
    ok = np.ones(400, bool)
    ok[:12] = False
    assert s.cep_m == stats.cep(np.hypot(x[ok], y[ok]))
    text = "\n".join(s.lines())
    assert "excluded from the CEP" in text
    assert "failed: 12" in text


def test_cep_by_wind_ratio_bins() -> None:
    """Bins <0.5, 0.5-0.75, 0.75-1.0, >=1.0 with edges in the upper bin; one empty bin."""
    r = np.array([1.0, 2.0, 3.0, 10.0, 20.0, 100.0])
    w = np.array([0.1, 0.2, 0.5, 0.74, 1.0, 3.0])
    bins = stats.cep_by_wind_ratio(r, w)
    assert [b.label for b in bins] == ["<0.5", "0.5-0.75", "0.75-1.0", ">=1.0"]
    assert [b.n_landed for b in bins] == [2, 2, 0, 2]
    assert bins[0].cep_m == 1.5
    assert bins[1].cep_m == 6.5
    assert math.isnan(bins[2].cep_m)
    assert bins[3].cep_m == 60.0


def test_stats_from_columns_and_empty_table() -> None:
    cols = {
        "miss_downwind_m": np.array([3.0, 4.0, math.nan]),
        "miss_crosswind_m": np.array([4.0, 3.0, math.nan]),
        "status": np.array(["landed", "landed", "error"]),
        "wind_to_airspeed_ratio": np.array([0.3, 0.9, 0.9]),
    }
    s = stats.stats_from_columns(cols, np.random.default_rng(0), n_bootstrap=10)
    assert s.cep_m == 5.0
    assert [b.n_landed for b in s.by_wind_ratio] == [1, 0, 1, 0]
    with pytest.raises(KeyError, match="status"):
        stats.stats_from_columns({"miss_downwind_m": [], "miss_crosswind_m": []}, None)  # type: ignore[arg-type]
    none = stats.dispersion_stats([], [], [], np.random.default_rng(0))
    assert none.n_landed == 0
    assert math.isnan(none.cep_m)
    assert none.lines()  # prints without raising
