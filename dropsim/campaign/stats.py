"""Dispersion statistics of a campaign's impacts: CEP, R90, R95, ellipses, wind bins.

Everything here is plain numpy on arrays of impacts expressed in the assumed-wind target frame
of :mod:`dropsim.frames` (x *down range*, the direction the assumed wind blows towards; y
*cross range*, to its right; origin at the target). Radii about the target are the same in
any horizontal frame centred on the target, so the CEP does not depend on that choice; the
frame matters for the mean point of impact, the ellipses and the along/across-wind misses.

Definitions
-----------
CEP
    "The radius which includes 50 per cent of the impacts" (Slegers & Yakimenko 2011,
    section 6, Fig. 9). Computed as the empirical 0.5 quantile of the radial misses with
    linear interpolation between order statistics (numpy's ``method="linear"``, Hyndman &
    Fan type 7): for an even count it is the mean of the two middle radii, so exactly half the
    impacts lie strictly inside the circle; for an odd count it is the middle radius.
R90, R95
    The 0.90 and 0.95 quantiles of the radial miss, same interpolation rule.
Failed drops
    Rows whose status is not ``"landed"`` or whose impact is not finite (timeout, diverged,
    error) are excluded from every statistic and reported as a count by status
    (``dropsim.campaign.stats.FAILURE_POLICY``). The CEP is therefore conditional on landing.

References
----------
N. Slegers and O. A. Yakimenko, "Terminal guidance of autonomous parafoils in high
wind-to-airspeed ratios", Proc. IMechE G 225 (2011) 336-346, section 6 and Fig. 9
(CEP = 16.8 m from 100 drops).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dropsim.errors import ParameterError
from dropsim.summaries import DispersionStats, Ellipse, RatioBin

FloatArray = NDArray[np.float64]

#: How failed drops are treated, printed with every summary.
FAILURE_POLICY = (
    "drops that did not land (timeout, diverged, error) are excluded from the CEP and every "
    "other statistic, and counted separately"
)
#: The interpolation rule of every radius quantile.
INTERPOLATION = "linear interpolation between order statistics (numpy 'linear', type 7)"
#: Bin edges of the wind-to-airspeed ratio W / Vh [-]: <0.5, 0.5-0.75, 0.75-1.0, >=1.0.
WIND_RATIO_EDGES = (0.5, 0.75, 1.0)
#: Containment probabilities of the reported ellipses.
ELLIPSE_CONTAINMENTS = (0.5, 0.95)


def radius_quantile(radius_m: ArrayLike, q: float) -> float:
    """Radius holding a fraction ``q`` of the impacts.

    Parameters
    ----------
    radius_m : array_like, shape (n,)
        Radial misses [m]; non-finite values are an error (filter failed drops first).
    q : float
        Fraction of impacts inside the radius, 0 <= q <= 1 [-].

    Returns
    -------
    float
        The ``q`` quantile of ``radius_m`` with linear interpolation [m]; NaN when empty.
    """
    r = np.asarray(radius_m, dtype=float)
    if not 0.0 <= q <= 1.0:
        raise ParameterError("q", f"expected a fraction in [0, 1], got {q!r}")
    if r.size == 0:
        return math.nan
    if not np.all(np.isfinite(r)):
        raise ParameterError("radius_m", "contains non-finite values; exclude failed drops first")
    return float(np.quantile(r, q, method="linear"))


def cep(radius_m: ArrayLike) -> float:
    """Circular error probable: the radius holding 50 % of the impacts [m].

    Parameters
    ----------
    radius_m : array_like, shape (n,)
        Radial misses about the chosen centre [m].

    Returns
    -------
    float
        Median radial miss (linear interpolation) [m]; NaN when empty.

    References
    ----------
    Slegers & Yakimenko (2011), section 6: "defined by the radius which includes 50 per cent
    of the impacts".
    """
    return radius_quantile(radius_m, 0.5)


def bootstrap_cep_ci(
    radius_m: ArrayLike,
    rng: np.random.Generator,
    *,
    n_bootstrap: int = 2000,
    level: float = 0.95,
) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of the CEP.

    Parameters
    ----------
    radius_m : array_like, shape (n,)
        Radial misses [m].
    rng : numpy.random.Generator
        Source of the resampling indices; the same generator state gives the same interval.
    n_bootstrap : int
        Number of resamples (with replacement, size n each).
    level : float
        Two-sided confidence level, 0 < level < 1 [-].

    Returns
    -------
    (float, float)
        Lower and upper bounds [m]: the ``(1 - level) / 2`` and ``(1 + level) / 2``
        quantiles of the resampled CEPs. ``(nan, nan)`` for fewer than two impacts.

    Notes
    -----
    Resamples are drawn in blocks of about 500,000 indices, so memory stays near 16 MB
    whatever n.
    """
    r = np.asarray(radius_m, dtype=float)
    if n_bootstrap < 1:
        raise ParameterError("n_bootstrap", f"expected >= 1, got {n_bootstrap!r}")
    if not 0.0 < level < 1.0:
        raise ParameterError("level", f"expected 0 < level < 1, got {level!r}")
    n = r.size
    if n < 2:
        return (math.nan, math.nan)
    block = max(1, 500_000 // n)
    ceps = np.empty(n_bootstrap)
    for start in range(0, n_bootstrap, block):
        stop = min(n_bootstrap, start + block)
        idx = rng.integers(0, n, size=(stop - start, n))
        ceps[start:stop] = np.quantile(r[idx], 0.5, axis=1, method="linear")
    alpha = 1.0 - level
    low, high = np.quantile(ceps, [alpha / 2.0, 1.0 - alpha / 2.0], method="linear")
    return (float(low), float(high))


def chi2_2dof_scale(containment: float) -> float:
    """Squared Mahalanobis radius holding ``containment`` of a bivariate normal [-].

    For 2 degrees of freedom the chi-square quantile is closed-form: ``-2 ln(1 - p)``.
    """
    if not 0.0 < containment < 1.0:
        raise ParameterError("containment", f"expected 0 < p < 1, got {containment!r}")
    return -2.0 * math.log1p(-containment)


def containment_ellipse(x_m: ArrayLike, y_m: ArrayLike, containment: float) -> Ellipse:
    """Ellipse holding ``containment`` of a bivariate normal fitted to the points.

    Parameters
    ----------
    x_m, y_m : array_like, shape (n,)
        Down-range and cross-range impact coordinates [m], n >= 3.
    containment : float
        Fraction inside, 0 < p < 1 [-].

    Returns
    -------
    Ellipse
        Centred on the mean, axes along the eigenvectors of the sample covariance
        (``ddof=1``), semi-axes ``sqrt(k2 * lambda_i)`` with ``k2 = -2 ln(1 - p)``, the
        chi-square quantile with 2 degrees of freedom. NaN geometry for fewer than 3 points.
    """
    x = np.asarray(x_m, dtype=float)
    y = np.asarray(y_m, dtype=float)
    k2 = chi2_2dof_scale(containment)
    if x.size < 3:
        nan = math.nan
        return Ellipse(
            containment=containment,
            center_x_m=float(np.mean(x)) if x.size else nan,
            center_y_m=float(np.mean(y)) if y.size else nan,
            semi_major_m=nan,
            semi_minor_m=nan,
            orientation_rad=nan,
        )
    cov = np.cov(np.vstack([x, y]), ddof=1)
    eigval, eigvec = np.linalg.eigh(cov)  # ascending
    eigval = np.clip(eigval, 0.0, None)
    major = eigvec[:, 1]
    angle = math.atan2(float(major[1]), float(major[0]))
    if angle <= -math.pi / 2.0:
        angle += math.pi
    elif angle > math.pi / 2.0:
        angle -= math.pi
    return Ellipse(
        containment=containment,
        center_x_m=float(np.mean(x)),
        center_y_m=float(np.mean(y)),
        semi_major_m=math.sqrt(k2 * float(eigval[1])),
        semi_minor_m=math.sqrt(k2 * float(eigval[0])),
        orientation_rad=angle,
    )


def cep_by_wind_ratio(radius_m: ArrayLike, wind_ratio: ArrayLike) -> tuple[RatioBin, ...]:
    """CEP in the bins <0.5, 0.5-0.75, 0.75-1.0 and >=1.0 of wind-to-airspeed ratio.

    Parameters
    ----------
    radius_m : array_like, shape (n,)
        Radial misses about the target [m] (landed drops only).
    wind_ratio : array_like, shape (n,)
        Wind-to-airspeed ratio of the same drops [-]. Non-finite ratios fall in no bin.

    Returns
    -------
    tuple of RatioBin
        Four bins, lowest first.
    """
    r = np.asarray(radius_m, dtype=float)
    w = np.asarray(wind_ratio, dtype=float)
    if r.shape != w.shape:
        raise ParameterError("wind_ratio", f"expected shape {r.shape}, got {w.shape}")
    edges = (-math.inf, *WIND_RATIO_EDGES, math.inf)
    labels = ("<0.5", "0.5-0.75", "0.75-1.0", ">=1.0")
    bins = []
    for label, lo, hi in zip(labels, edges[:-1], edges[1:], strict=True):
        inside = (w >= lo) & (w < hi)
        bins.append(
            RatioBin(
                label=label,
                lower=lo,
                upper=hi,
                n_landed=int(np.count_nonzero(inside)),
                cep_m=cep(r[inside]),
            )
        )
    return tuple(bins)


def landed_mask(status: ArrayLike, x_m: ArrayLike, y_m: ArrayLike) -> NDArray[np.bool_]:
    """Rows included in the statistics: status ``"landed"`` and a finite impact."""
    s = np.asarray(status).astype(str)
    x = np.asarray(x_m, dtype=float)
    y = np.asarray(y_m, dtype=float)
    return np.asarray((s == "landed") & np.isfinite(x) & np.isfinite(y))


def dispersion_stats(
    x_m: ArrayLike,
    y_m: ArrayLike,
    status: ArrayLike,
    rng: np.random.Generator,
    *,
    wind_ratio: ArrayLike | None = None,
    n_bootstrap: int = 2000,
    ci_level: float = 0.95,
) -> DispersionStats:
    """All dispersion statistics of a set of impacts.

    Parameters
    ----------
    x_m, y_m : array_like, shape (n,)
        Miss down range and cross range of the target, in the assumed-wind target frame
        (the table's ``miss_downwind_m`` and ``miss_crosswind_m``) [m].
    status : array_like of str, shape (n,)
        Drop status; only ``"landed"`` rows with finite misses are used.
    rng : numpy.random.Generator
        Generator for the bootstrap.
    wind_ratio : array_like, shape (n,), optional
        Wind-to-airspeed ratio of each drop [-], for the CEP by ratio bin.
    n_bootstrap : int
        Bootstrap resamples of the CEP interval.
    ci_level : float
        Confidence level of that interval [-].

    Returns
    -------
    DispersionStats
    """
    x_all = np.asarray(x_m, dtype=float)
    y_all = np.asarray(y_m, dtype=float)
    status_all = np.asarray(status).astype(str)
    if not (x_all.shape == y_all.shape == status_all.shape) or x_all.ndim != 1:
        raise ValueError(
            f"x_m, y_m, status: expected equal 1-D shapes, got "
            f"{x_all.shape}, {y_all.shape}, {status_all.shape}"
        )
    ok = landed_mask(status_all, x_all, y_all)
    x, y = x_all[ok], y_all[ok]
    failed_status, failed_counts = np.unique(
        np.where(status_all[~ok] == "landed", "landed_nonfinite", status_all[~ok]),
        return_counts=True,
    )
    r = np.hypot(x, y)
    low, high = bootstrap_cep_ci(r, rng, n_bootstrap=n_bootstrap, level=ci_level)
    n = x.size
    mpi_x = float(np.mean(x)) if n else math.nan
    mpi_y = float(np.mean(y)) if n else math.nan
    by_ratio: tuple[RatioBin, ...] = ()
    if wind_ratio is not None:
        w = np.asarray(wind_ratio, dtype=float)
        if w.shape != x_all.shape:
            raise ParameterError("wind_ratio", f"expected shape {x_all.shape}, got {w.shape}")
        by_ratio = cep_by_wind_ratio(r, w[ok])
    return DispersionStats(
        n_drops=int(x_all.size),
        n_landed=int(n),
        failures=tuple((str(s), int(c)) for s, c in zip(failed_status, failed_counts, strict=True)),
        failure_policy=FAILURE_POLICY,
        interpolation=INTERPOLATION,
        cep_m=cep(r),
        cep_ci_low_m=low,
        cep_ci_high_m=high,
        ci_level=ci_level,
        n_bootstrap=n_bootstrap,
        mean_miss_m=float(np.mean(r)) if n else math.nan,
        r90_m=radius_quantile(r, 0.90),
        r95_m=radius_quantile(r, 0.95),
        mpi_x_m=mpi_x,
        mpi_y_m=mpi_y,
        std_x_m=float(np.std(x, ddof=1)) if n > 1 else math.nan,
        std_y_m=float(np.std(y, ddof=1)) if n > 1 else math.nan,
        cep_mpi_m=cep(np.hypot(x - mpi_x, y - mpi_y)),
        r90_mpi_m=radius_quantile(np.hypot(x - mpi_x, y - mpi_y), 0.90),
        r95_mpi_m=radius_quantile(np.hypot(x - mpi_x, y - mpi_y), 0.95),
        ellipses=tuple(containment_ellipse(x, y, p) for p in ELLIPSE_CONTAINMENTS),
        by_wind_ratio=by_ratio,
    )


#: Columns of the impacts table read by :func:`stats_from_columns`.
X_COLUMN = "miss_downwind_m"
Y_COLUMN = "miss_crosswind_m"
STATUS_COLUMN = "status"
#: The per-drop wind-to-airspeed ratio, for the ratio bins (when the table has it).
WIND_RATIO_COLUMN = "wind_to_airspeed_ratio"


def stats_from_columns(
    columns: Mapping[str, ArrayLike],
    rng: np.random.Generator,
    *,
    n_bootstrap: int = 2000,
    ci_level: float = 0.95,
) -> DispersionStats:
    """:func:`dispersion_stats` of an impacts table given as a mapping of columns.

    Parameters
    ----------
    columns : mapping of str to array_like
        Must hold ``miss_downwind_m``, ``miss_crosswind_m`` and ``status``;
        ``wind_to_airspeed_ratio``, if present, gives the ratio bins.
    rng : numpy.random.Generator
        Generator for the bootstrap.
    n_bootstrap, ci_level
        As in :func:`dispersion_stats`.
    """
    missing = [c for c in (X_COLUMN, Y_COLUMN, STATUS_COLUMN) if c not in columns]
    if missing:
        raise KeyError(f"impacts table lacks column(s) {', '.join(missing)}")
    return dispersion_stats(
        columns[X_COLUMN],
        columns[Y_COLUMN],
        columns[STATUS_COLUMN],
        rng,
        wind_ratio=columns.get(WIND_RATIO_COLUMN),
        n_bootstrap=n_bootstrap,
        ci_level=ci_level,
    )


def bootstrap_rng(root_seed: int) -> np.random.Generator:
    """The CEP bootstrap generator of a campaign: a stream apart from every drop's.

    Drops draw from ``SeedSequence(root_seed, spawn_key=(i, ...))``; the bootstrap uses the
    entropy ``[root_seed, 0x43455020]`` ("CEP "), which no drop stream shares.
    """
    return np.random.default_rng(np.random.SeedSequence([int(root_seed), 0x43455020]))


def campaign_stats(df: Any, root_seed: int) -> DispersionStats:
    """Statistics of an impacts table with the campaign's seeded bootstrap.

    Parameters
    ----------
    df : pandas.DataFrame
        The table of :func:`dropsim.io.impacts_table.read_impacts` (only its columns are read,
        as numpy arrays).
    root_seed : int
        Its root seed (from the file metadata), which seeds the bootstrap.
    """
    columns = {str(c): df[c].to_numpy() for c in df.columns}
    return stats_from_columns(columns, bootstrap_rng(root_seed))
