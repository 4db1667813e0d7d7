"""The objective of ``dropsim tune``: the CEP of a trial's drops counting the drops that
did not land as misses beyond any radius, or the share within a radius, with its bootstrap
interval (see :mod:`dropsim.campaign.tune`)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from dropsim.campaign.stats import STATUS_COLUMN, X_COLUMN, Y_COLUMN, bootstrap_rng, landed_mask

#: Resamples and level of every bootstrap interval.
N_BOOTSTRAP = 2000
CI_LEVEL = 0.95


class TuneError(ValueError):
    """A search that cannot be set up (bad key, bounds or objective); the message is one line."""


# -- objective ---------------------------------------------------------------------------------


def _median_counting_failures(miss: NDArray[np.float64]) -> NDArray[np.float64]:
    """The median of each row of ``miss`` (numpy's linear rule) where ``inf`` (a failed drop)
    sorts last: infinite once the middle reaches a failure, exact otherwise."""
    s = np.sort(miss, axis=-1)
    n = s.shape[-1]
    lo, hi = s[..., (n - 1) // 2], s[..., n // 2]
    with np.errstate(invalid="ignore"):
        return np.where(lo == hi, lo, 0.5 * (lo + hi))


@dataclass(frozen=True, kw_only=True)
class Objective:
    """What a trial is scored by.

    Attributes
    ----------
    kind : {"cep", "p_within"}
        ``"cep"``: the median radial miss about the target [m], to minimise; ``"p_within"``:
        the share of drops that land within ``radius_m`` of it [-], to maximise. A drop that
        did not land is a miss beyond any radius in both.
    radius_m : float
        The radius of ``"p_within"`` [m] (NaN for ``"cep"``).
    """

    kind: Literal["cep", "p_within"]
    radius_m: float = math.nan

    def __post_init__(self) -> None:
        if self.kind not in ("cep", "p_within"):
            raise TuneError(f"objective: expected cep or p_within:R, got {self.kind!r}")
        if self.kind == "p_within" and not (math.isfinite(self.radius_m) and self.radius_m > 0):
            raise TuneError(f"objective: p_within:R needs a radius R > 0 m, got {self.radius_m!r}")

    @property
    def name(self) -> str:
        """As the command line spells it: ``cep`` or ``p_within:25``."""
        return "cep" if self.kind == "cep" else f"p_within:{self.radius_m:g}"

    @property
    def label(self) -> str:
        """For people: ``CEP`` or ``p(miss <= 25 m)``."""
        return "CEP" if self.kind == "cep" else f"p(miss <= {self.radius_m:g} m)"

    @property
    def unit(self) -> str:
        return " m" if self.kind == "cep" else ""

    @property
    def minimize(self) -> bool:
        return self.kind == "cep"

    def values(self, miss_m: ArrayLike) -> NDArray[np.float64]:
        """The objective of each row of ``miss_m`` (shape (..., n) radial misses [m], ``inf``
        for a drop that did not land)."""
        m = np.asarray(miss_m, dtype=float)
        if self.kind == "cep":
            return _median_counting_failures(m)
        return np.asarray(np.mean(m <= self.radius_m, axis=-1), dtype=float)

    def value(self, miss_m: ArrayLike) -> float:
        """The objective of one trial's drops (NaN for no drop)."""
        m = np.asarray(miss_m, dtype=float)
        return float(self.values(m)) if m.size else math.nan

    def better(self, a: float, b: float) -> bool:
        """Whether objective ``a`` is strictly better than ``b``."""
        return a < b if self.minimize else a > b

    def format(self, value: float) -> str:
        return f"{value:.2f} m" if self.kind == "cep" else f"{value:.3f}"


def parse_objective(text: str) -> Objective:
    """``cep`` or ``p_within:R`` (R in metres).

    Raises
    ------
    TuneError
    """
    t = str(text).strip()
    if t == "cep":
        return Objective(kind="cep")
    head, sep, radius = t.partition(":")
    if head == "p_within" and sep:
        try:
            r = float(radius)
        except ValueError:
            r = math.nan
        if math.isfinite(r) and r > 0:
            return Objective(kind="p_within", radius_m=r)
    raise TuneError(f"--objective: expected cep or p_within:R (R > 0, in m), got {text!r}")


def misses(df: pd.DataFrame) -> NDArray[np.float64]:
    """Radial misses about the target [m] of an impacts table, by drop id, ``inf`` for a drop
    that did not land."""
    df = df.sort_values("drop_id")
    x, y = df[X_COLUMN].to_numpy(dtype=float), df[Y_COLUMN].to_numpy(dtype=float)
    ok = landed_mask(df[STATUS_COLUMN].to_numpy(), x, y)
    return np.where(ok, np.hypot(np.where(ok, x, 0.0), np.where(ok, y, 0.0)), np.inf)


def _bootstrap(
    statistic: Callable[[NDArray[np.int64]], NDArray[np.float64]],
    n: int,
    rng: np.random.Generator,
) -> tuple[float, float]:
    """Percentile interval (:data:`CI_LEVEL`, :data:`N_BOOTSTRAP` resamples) of a statistic
    of resampled drop indices (it gets an index matrix, one resample a row)."""
    if n < 2:
        return (math.nan, math.nan)
    block = max(1, 500_000 // n)
    boot = np.empty(N_BOOTSTRAP)
    for start in range(0, N_BOOTSTRAP, block):
        stop = min(N_BOOTSTRAP, start + block)
        boot[start:stop] = statistic(rng.integers(0, n, size=(stop - start, n)))
    alpha = 1.0 - CI_LEVEL
    with np.errstate(invalid="ignore"):
        low, high = np.quantile(boot, [alpha / 2.0, 1.0 - alpha / 2.0], method="linear")
    return (float(low), float(high))


def objective_ci(
    objective: Objective, miss_m: NDArray[np.float64], root_seed: int
) -> tuple[float, float]:
    """Bootstrap interval of a trial's objective, resampling its drops (seeded from the root
    seed, so every trial resamples the same drop ids)."""
    return _bootstrap(
        lambda idx: objective.values(miss_m[idx]), miss_m.size, bootstrap_rng(root_seed)
    )
