"""The public Python API, re-exported by :mod:`dropsim` (provisional while dropsim is 0.x).

Each function imports what it needs when it is called, so that ``import dropsim`` stays
light. Everything here is a thin layer over the internal modules; the internal modules
themselves may change without notice.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from dropsim.errors import ParameterError

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from dropsim.campaign.runner import CampaignSummary, Progress
    from dropsim.io.impacts_table import ImpactsMetadata
    from dropsim.scenario import Scenario
    from dropsim.sim import DropResult
    from dropsim.summaries import Comparison, DispersionStats, ErrorBudget
    from dropsim.trajectory import Trajectory

PathLike = str | os.PathLike[str]


def _scenario(scenario: Scenario | PathLike) -> Scenario:
    from dropsim.scenario import Scenario

    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, str | os.PathLike):
        return load_scenario(scenario)
    raise TypeError(
        f"scenario: expected a Scenario or the path of a scenario file, got "
        f"{type(scenario).__name__}"
    )


def load_scenario(path: PathLike) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or path-like
        The YAML scenario; a parafoil ``file`` inside it is relative to its directory.

    Returns
    -------
    Scenario
        The nominal drop (SI units inside: metres [m], seconds [s], radians [rad]), the
        dispersions around it and the campaign settings (``scenario.campaign.n_drops``,
        ``scenario.campaign.root_seed``).

    Raises
    ------
    ScenarioError
        One line naming the file, the dotted key and what was expected.

    Examples
    --------
    >>> import dropsim
    >>> sc = dropsim.load_scenario("scenarios/slegers2011_montecarlo.yaml")
    >>> sc.campaign.n_drops, sc.nominal.release_altitude_m  # drops, release altitude [m]
    (100, 700.0)
    """
    from dropsim.io.scenario_reader import load_scenario as _load

    return _load(Path(path))


def fly(
    scenario: Scenario | PathLike,
    *,
    drop: int = 0,
    root_seed: int | None = None,
    nominal: bool = False,
    perfect_sensors: bool = False,
    record: bool = True,
) -> DropResult:
    """Fly one drop of a scenario and return its outcome and time history.

    Parameters
    ----------
    scenario : Scenario or str or path-like
        A scenario, or the path of a scenario file.
    drop : int
        Index of the campaign drop to fly (>= 0): its dispersed release, wind and sensors,
        bit for bit the row ``run_campaign`` writes for it.
    root_seed : int or None
        Campaign root seed; ``None``: the scenario's ``campaign.root_seed``.
    nominal : bool
        Fly the drop without dispersion of release and wind instead (sensor errors as
        configured, with the biases and noise of drop 0).
    perfect_sensors : bool
        With ``nominal``: no sensor errors at all.
    record : bool
        Keep the time history in ``result.trajectory`` (one sample per control period).

    Returns
    -------
    DropResult
        ``status`` ("landed", "timeout", "diverged" or "error"), the impact point
        ``impact_north_m``, ``impact_east_m`` [m] (NED), the miss ``miss_m`` [m] and its
        components along and across the assumed wind ``miss_downwind_m``,
        ``miss_crosswind_m`` [m], the phase ``events`` (time [s], position [m]) and, with
        ``record``, the :class:`Trajectory` (``None`` for a drop that did not land).

    Raises
    ------
    ScenarioError
        The scenario file is malformed.
    ValueError
        A bad argument (a negative ``drop``, ``perfect_sensors`` without ``nominal``).

    Examples
    --------
    >>> import dropsim
    >>> result = dropsim.fly("scenarios/slegers2011_fig7.yaml", nominal=True)
    >>> result.status, round(result.miss_m, 1)  # miss distance [m]
    ('landed', 0.1)
    >>> [(e.name, round(e.altitude_m)) for e in result.events]  # altitude [m]
    [('release', 93), ('tip', 93), ('fa_start', 42), ('impact', 0)]
    >>> tr = result.trajectory
    >>> len(tr), str(tr.phase[0]), float(tr.time_s[-1])  # samples, phase, time [s]
    (53, 'final_turn', 26.0)
    """
    from dropsim.sim import simulate_drop

    if isinstance(drop, bool) or not isinstance(drop, int) or drop < 0:
        raise ParameterError("drop", f"expected an index >= 0, got {drop!r}")
    if perfect_sensors and not nominal:
        raise ParameterError(
            "perfect_sensors", "only with nominal=True (a campaign drop has its own)"
        )
    sc = _scenario(scenario)
    root = sc.campaign.root_seed if root_seed is None else root_seed
    if nominal:
        sampled = sc.nominal_drop(sensor_errors=not perfect_sensors, root_seed=root)
    else:
        sampled = sc.sample(root, drop)
    return simulate_drop(sampled.config, sampled.rng, record=record)


def run_campaign(
    scenario: Scenario | PathLike,
    out_dir: PathLike,
    *,
    n_drops: int | None = None,
    root_seed: int | None = None,
    jobs: int = -1,
    backend: str = "loky",
    resume: bool = False,
    progress: Callable[[Progress], None] | None = None,
    engine: str = "auto",
) -> CampaignSummary:
    """Fly a Monte Carlo campaign in parallel and write ``out_dir/impacts.parquet``.

    Parameters
    ----------
    scenario : Scenario or str or path-like
        A scenario, or the path of a scenario file.
    out_dir : str or path-like
        Output directory: the parts as they finish, then the impacts table.
    n_drops : int or None
        Number of drops; ``None``: the scenario's ``campaign.n_drops``.
    root_seed : int or None
        Root seed of every drop's seed sequence; ``None``: ``campaign.root_seed``.
    jobs : int
        Worker processes (-1: every core; 1: in this process). The results do not depend
        on it.
    backend : {"loky", "dask"}
        Local processes, or joblib's dask backend on a local cluster.
    resume : bool
        Continue an interrupted campaign in ``out_dir``, flying only the missing drops.
    progress : callable or None
        Called with a ``Progress`` (drops done, failed, rate [1/s], remaining time [s])
        after each chunk of drops is written.
    engine : {"auto", "python", "compiled"}
        The loop that flies each drop; the table does not depend on it.

    Returns
    -------
    CampaignSummary
        ``impacts_path``, the counts, the wall time ``wall_time_s`` [s] and ``stats``, the
        :class:`DispersionStats` of the table (CEP ``cep_m`` [m] and its bootstrap
        interval, R90, R95 [m], the mean point of impact [m], containment ellipses).

    Raises
    ------
    CampaignInterrupted
        Ctrl-C or a lost worker; the finished drops are saved and ``resume=True`` completes
        the campaign.
    CampaignError
        A bad argument.
    ResultsError
        ``out_dir`` already holds a campaign (without ``resume``) or another campaign.

    Examples
    --------
    >>> import tempfile, dropsim
    >>> out = tempfile.mkdtemp()
    >>> summary = dropsim.run_campaign("scenarios/slegers2011_montecarlo.yaml", out,
    ...                                n_drops=4, jobs=1)
    >>> summary.n_drops, summary.n_failed, summary.stats.cep_m > 0  # CEP [m]
    (4, 0, True)
    """
    from dropsim.campaign.runner import run_campaign as _run

    sc = _scenario(scenario)
    return _run(
        sc,
        n_drops=sc.campaign.n_drops if n_drops is None else n_drops,
        root_seed=sc.campaign.root_seed if root_seed is None else root_seed,
        jobs=jobs,
        out_dir=Path(out_dir),
        backend=backend,
        resume=resume,
        progress=progress,
        engine=engine,
    )


@dataclass(frozen=True, kw_only=True, eq=False)
class Impacts:
    """An impacts table read from disk, with its self-description.

    Attributes
    ----------
    path : Path
        The ``impacts.parquet`` file.
    frame : pandas.DataFrame
        One row per drop, sorted by ``drop_id``; the columns (SI units, in their names:
        ``miss_m`` [m], ``impact_time_s`` [s], ``wind_towards_rad`` [rad], ...) are those
        of :func:`impact_columns`.
    metadata : ImpactsMetadata
        The campaign: ``scenario_text``, ``root_seed``, ``n_drops``, ``dropsim_version``,
        ``schema_version``.
    """

    path: Path
    frame: pd.DataFrame
    metadata: ImpactsMetadata

    def plot(self, *, about: str = "target", ax: Axes | None = None) -> Figure:
        """:func:`plot_impacts` of this table: the impacts [m] with the CEP circle."""
        return plot_impacts(self, about=about, ax=ax)


def read_impacts(path: PathLike) -> Impacts:
    """Read a campaign's impacts table, checked against the declared schema.

    Parameters
    ----------
    path : str or path-like
        An ``impacts.parquet``, or the campaign directory holding one.

    Returns
    -------
    Impacts
        ``frame`` (a pandas DataFrame, one row per drop; units in the column names, e.g.
        ``miss_m`` [m]; see :func:`impact_columns`) and ``metadata``.

    Raises
    ------
    ResultsError
        One line naming the file (and the column, for a column that is missing, unknown
        or of the wrong type).

    Examples
    --------
    >>> import dropsim
    >>> impacts = dropsim.read_impacts("results/slegers2011_montecarlo")
    >>> len(impacts.frame), impacts.metadata.root_seed
    (100, 20110336)
    >>> round(float(impacts.frame["miss_m"].max()), 2)  # largest miss [m]
    139.36
    """
    from dropsim.io.impacts_table import IMPACTS
    from dropsim.io.impacts_table import read_impacts as _read

    p = Path(path)
    frame, meta = _read(p)
    return Impacts(path=p / IMPACTS if p.is_dir() else p, frame=frame, metadata=meta)


def dispersion_stats(
    impacts: Impacts | PathLike, *, n_bootstrap: int = 2000, ci_level: float = 0.95
) -> DispersionStats:
    """Dispersion statistics of a campaign: CEP, its bootstrap interval, R90, ellipses.

    Failed drops are counted and excluded. The bootstrap is seeded from the campaign's root
    seed, so the interval is the one ``dropsim cep`` prints.

    Parameters
    ----------
    impacts : Impacts or str or path-like
        A table from :func:`read_impacts`, or its path.
    n_bootstrap : int
        Bootstrap resamples of the CEP interval (>= 1).
    ci_level : float
        Level of that interval, in (0, 1) [-].

    Returns
    -------
    DispersionStats
        ``cep_m`` [m] (about the target), ``cep_ci_low_m``, ``cep_ci_high_m`` [m],
        ``cep_mpi_m`` [m] (about the mean point of impact), ``r90_m``, ``r95_m`` [m], the
        mean point of impact ``mpi_x_m`` (down range), ``mpi_y_m`` (cross range) [m], the
        50 % and 95 % ``ellipses`` [m, rad] and the CEP by wind-to-airspeed ratio.

    Examples
    --------
    >>> import dropsim
    >>> stats = dropsim.dispersion_stats("results/slegers2011_montecarlo")
    >>> stats.n_landed, round(stats.cep_m, 2)  # CEP about the target [m]
    (100, 15.51)
    """
    from dropsim.campaign.stats import bootstrap_rng, stats_from_columns

    table = impacts if isinstance(impacts, Impacts) else read_impacts(impacts)
    df = table.frame
    columns = {str(c): df[c].to_numpy() for c in df.columns}
    return stats_from_columns(
        columns,
        bootstrap_rng(table.metadata.root_seed),
        n_bootstrap=n_bootstrap,
        ci_level=ci_level,
    )


def error_budget(
    scenario: Scenario | PathLike,
    out_dir: PathLike,
    *,
    n_drops: int | None = None,
    root_seed: int | None = None,
    jobs: int = -1,
    resume: bool = False,
    engine: str = "auto",
) -> ErrorBudget:
    """Error budget: the CEP with all error sources, each alone, each removed, and none.

    The sources are the release dispersion, the wind magnitude, the wind heading, the
    ground-wind increment, the sensor errors and (if the scenario has them) the gusts.
    Every variant flies the same drops (same root seed), each in its own campaign directory
    ``out_dir/<variant>``.

    Parameters
    ----------
    scenario : Scenario or str or path-like
        A scenario, or the path of a scenario file.
    out_dir : str or path-like
        Parent of the variants' campaign directories.
    n_drops : int or None
        Drops of each variant; ``None``: the scenario's ``campaign.n_drops``.
    root_seed : int or None
        Root seed of every variant; ``None``: ``campaign.root_seed``.
    jobs : int
        Worker processes (-1: every core; 1: in this process).
    resume : bool
        Continue an interrupted budget in ``out_dir``.
    engine : {"auto", "python", "compiled"}
        The loop that flies each drop; the budget does not depend on it.

    Returns
    -------
    ErrorBudget
        ``rows``, one per variant, each with ``cep_m`` [m], its interval
        ``cep_ci_low_m``, ``cep_ci_high_m`` [m], ``mean_miss_m``, ``r90_m`` [m] and the
        campaign's ``wall_time_s`` [s]; ``row(name)`` finds one (``"all"``,
        ``"alone_release"``, ``"without_sensors"``, ``"none"``, ...); ``lines()`` prints it.

    Examples
    --------
    >>> import tempfile, dropsim
    >>> budget = dropsim.error_budget("scenarios/slegers2011_montecarlo.yaml",
    ...                               tempfile.mkdtemp(), n_drops=2, jobs=1)
    >>> budget.row("all").n_drops, budget.row("none").cep_m < 5  # CEP [m]
    (2, True)
    """
    from dropsim.campaign.budget import run_budget

    sc = _scenario(scenario)
    return run_budget(
        sc,
        n_drops=sc.campaign.n_drops if n_drops is None else n_drops,
        root_seed=sc.campaign.root_seed if root_seed is None else root_seed,
        jobs=jobs,
        out_dir=Path(out_dir),
        resume=resume,
        engine=engine,
    )


def trajectory_frame(trajectory: DropResult | Trajectory) -> pd.DataFrame:
    """A drop's time history as a DataFrame, one row per control period.

    Parameters
    ----------
    trajectory : DropResult or Trajectory
        A drop flown with ``record=True`` (as :func:`fly` does), or its trajectory.

    Returns
    -------
    pandas.DataFrame
        ``time_s`` [s]; the true state ``true_north_m``, ``true_east_m``, ``true_down_m``
        [m], ``true_phi_rad``, ``true_theta_rad``, ``true_psi_rad`` [rad], ``true_u_mps``,
        ``true_v_mps``, ``true_w_mps`` [m/s], ``true_p_radps``, ``true_q_radps``,
        ``true_r_radps`` [rad/s]; the navigation estimates ``est_*``, the true wind
        ``wind_north_mps``, ``wind_east_mps`` [m/s], ``brake`` [-], ``heading_ref_rad``,
        ``frame_heading_rad`` [rad]; and ``phase`` (its name).

    Raises
    ------
    ValueError
        The drop was flown without ``record``, or did not land.

    Examples
    --------
    >>> import dropsim
    >>> df = dropsim.trajectory_frame(dropsim.fly("scenarios/slegers2011_fig7.yaml",
    ...                                           nominal=True))
    >>> float(df.loc[0, "time_s"]), float(df.loc[0, "true_down_m"]), df.loc[0, "phase"]
    (0.0, -93.0, 'final_turn')
    """
    from dropsim.io.trajectory import trajectory_frame as _frame

    return _frame(trajectory)


def impact_columns() -> pd.DataFrame:
    """Every column of the impacts table with its type, unit and meaning.

    Returns
    -------
    pandas.DataFrame
        Columns ``name``, ``type`` (int64, float64 or string), ``unit`` (SI: ``m`` [m],
        ``s`` [s], ``rad`` [rad], ``m/s`` [m/s], ``rad/s`` [rad/s]; ``1`` for a
        dimensionless number or count, empty for text), ``meaning`` and ``present_when``
        (empty: every table has it).

    Examples
    --------
    >>> import dropsim
    >>> cols = dropsim.impact_columns().set_index("name")
    >>> cols.loc["miss_m", "unit"], cols.loc["wind_towards_rad", "unit"]  # metres, radians
    ('m', 'rad')
    """
    import pandas as pd

    from dropsim.io.impacts_schema import IMPACT_COLUMNS

    return pd.DataFrame(
        [
            {
                "name": c.name,
                "type": c.dtype,
                "unit": c.unit,
                "meaning": c.meaning,
                "present_when": c.present_when or "",
            }
            for c in IMPACT_COLUMNS
        ]
    )


def plot_impacts(
    impacts: Impacts | PathLike, *, about: str = "target", ax: Axes | None = None
) -> Figure:
    """The impact dispersion around the target with the CEP circle and the ellipses.

    In the style of Slegers & Yakimenko (2011), Fig. 9: cross range [m] to the right, down
    range [m] (along the assumed wind) up, at equal scale. The figure is not shown.

    Parameters
    ----------
    impacts : Impacts or str or path-like
        A table from :func:`read_impacts`, or its path.
    about : {"target", "mpi"}
        Draw the CEP circle about the target or about the mean point of impact.
    ax : matplotlib.axes.Axes or None
        Axes to draw in; ``None``: a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import dropsim
    >>> fig = dropsim.plot_impacts("results/slegers2011_montecarlo")
    >>> fig.axes[0].get_xlabel()
    'Cross range [m]'
    """
    from dropsim.plots import cep_plot

    table = impacts if isinstance(impacts, Impacts) else read_impacts(impacts)
    df = table.frame
    return cep_plot(
        df["miss_downwind_m"].to_numpy(),
        df["miss_crosswind_m"].to_numpy(),
        dispersion_stats(table),
        about=about,
        ax=ax,
    )


def _row(result: object, skip: tuple[str, ...] = ()) -> dict[str, object]:
    """The numbers, words and Nones of a result dataclass, an interval ``x_ci_m = (lo, hi)`` as
    ``x_ci_low_m`` and ``x_ci_high_m``; tuples of anything else are left out."""
    import dataclasses

    row: dict[str, object] = {}
    for f in dataclasses.fields(result):  # type: ignore[arg-type]
        value = getattr(result, f.name)
        if f.name in skip:
            continue
        if f.name.endswith("_ci_m") and isinstance(value, tuple):
            row[f.name[:-2] + "_low_m"], row[f.name[:-2] + "_high_m"] = value
        elif value is None or isinstance(value, bool | int | float | str):
            row[f.name] = value
    return row


def summary_frame(result: DispersionStats | ErrorBudget | Comparison) -> pd.DataFrame:
    """The result of an analysis as a DataFrame, to tabulate, join or save.

    Parameters
    ----------
    result : DispersionStats or ErrorBudget or Comparison
        From :func:`dispersion_stats`, :func:`error_budget`, or ``dropsim compare``'s
        ``dropsim.campaign.compare.compare_tables``.

    Returns
    -------
    pandas.DataFrame
        For statistics, one row: the counts, every radius [m] (``cep_m``, ``r90_m``,
        ``cep_mpi_m``, ...), the mean point of impact [m], and each ellipse's semi-axes [m]
        and orientation [rad] as ``ellipse_50_semi_major_m``, ...; for a budget, one row per
        variant indexed by its name (``none``, ``alone_release``, ..., ``all``) with its
        CEP and interval [m], mean miss and R90 [m] and wall time [s]; for a comparison, one
        row of its counts and statistics [m], each interval as ``*_ci_low_m`` and
        ``*_ci_high_m``. Units are in the column names.

    Examples
    --------
    >>> import dropsim
    >>> stats = dropsim.dispersion_stats("results/slegers2011_montecarlo")
    >>> row = dropsim.summary_frame(stats).iloc[0]
    >>> int(row["n_landed"]), round(float(row["cep_m"]), 2)  # CEP about the target [m]
    (100, 15.51)
    >>> round(float(row["ellipse_95_semi_major_m"]), 1) > round(float(row["r95_m"]), 1) / 2
    True
    """
    import pandas as pd

    from dropsim.summaries import Comparison, DispersionStats, ErrorBudget

    if isinstance(result, ErrorBudget):
        rows = [_row(r, skip=("out_dir", "impacts_path")) for r in result.rows]
        return pd.DataFrame(rows).set_index("name")
    if isinstance(result, DispersionStats):
        row = _row(result, skip=("failure_policy", "interpolation"))
        row["n_failed"] = result.n_failed
        for e in result.ellipses:
            key = f"ellipse_{100.0 * e.containment:g}"
            row[f"{key}_semi_major_m"] = e.semi_major_m
            row[f"{key}_semi_minor_m"] = e.semi_minor_m
            row[f"{key}_orientation_rad"] = e.orientation_rad
        return pd.DataFrame([row])
    if isinstance(result, Comparison):
        return pd.DataFrame([_row(result)])
    raise ParameterError(
        "result", f"expected DispersionStats, ErrorBudget or Comparison, got {type(result)!r}"
    )
