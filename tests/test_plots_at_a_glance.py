"""Plots read at a glance, ``--about mpi`` everywhere, and the CSV in degrees (issue 15 item 4).

The dispersion plot names the scenario, shows north when the axes follow the wind and names
its ellipses; the trajectory plot has a zoom panel of the last 150 m to the target beside the
whole track and the heading wrapped to +-180 deg; with ``--about mpi`` the printed radii and
the histogram are about the mean point of impact.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.text import Annotation

from dropsim.campaign.stats import campaign_stats, radius_quantile
from dropsim.io.impacts_table import read_impacts, write_csv
from dropsim.io.scenario_reader import load_scenario
from dropsim.plots import ZOOM_RADIUS_M, cep_plot, miss_histogram, trajectory_plot
from dropsim.sim import simulate_drop

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "results" / "slegers2011_montecarlo"


@pytest.fixture(scope="module")
def paper() -> tuple[pd.DataFrame, object]:
    df, meta = read_impacts(PAPER)
    return df, campaign_stats(df, meta.root_seed)


def north_arrow(fig: object) -> tuple[float, float]:
    """Page direction (right, up) of the plot's north arrow."""
    ax = fig.axes[0]  # type: ignore[attr-defined]
    (arrow,) = [a for a in ax.texts if isinstance(a, Annotation) and a.get_text() == ""]
    (x1, y1), (x0, y0) = arrow.xy, arrow.xyann
    n = math.hypot(x1 - x0, y1 - y0)
    return (x1 - x0) / n, (y1 - y0) / n


def test_dispersion_plot_names_scenario_north_and_ellipses(paper: tuple) -> None:
    df, stats = paper
    x, y = df["miss_downwind_m"], df["miss_crosswind_m"]
    fig = cep_plot(x, y, stats, scenario_name="slegers2011_montecarlo", wind_towards_rad=0.0)
    ax = fig.axes[0]
    assert ax.get_title().startswith("slegers2011_montecarlo: impact dispersion (100 of 100")
    labels = ax.get_legend_handles_labels()[1]
    assert "50 % ellipse (about MPI)" in labels and "95 % ellipse (about MPI)" in labels
    assert [t.get_text() for t in ax.texts if t.get_text() == "N"] == ["N"]
    # wind towards north: north is up the page; towards east (90 deg): north is to the left
    assert north_arrow(fig) == pytest.approx((0.0, 1.0), abs=1e-12)
    east = cep_plot(x, y, stats, wind_towards_rad=math.pi / 2)
    assert north_arrow(east) == pytest.approx((-1.0, 0.0), abs=1e-12)
    assert not [t for t in cep_plot(x, y, stats).axes[0].texts if t.get_text() == "N"]
    # coloured by the wind-to-airspeed ratio: one colour per point, with a colour bar
    coloured = cep_plot(x, y, stats, colour_by=df["wind_to_airspeed_ratio"])
    assert len(coloured.axes) == 2 and "W/Vh" in coloured.axes[1].get_ylabel()
    scatter = coloured.axes[0].collections[0]
    assert np.array_equal(scatter.get_array(), df["wind_to_airspeed_ratio"].to_numpy())


def test_about_mpi_in_the_text_and_the_histogram(paper: tuple) -> None:
    df, stats = paper
    x = df["miss_downwind_m"].to_numpy()
    y = df["miss_crosswind_m"].to_numpy()
    r = np.hypot(x - stats.mpi_x_m, y - stats.mpi_y_m)
    assert stats.r90_mpi_m == radius_quantile(r, 0.90)
    assert stats.r95_mpi_m == radius_quantile(r, 0.95)
    lines = stats.lines(about="mpi")
    assert lines[2].startswith("CEP about mean point of impact")
    assert lines[4].startswith(f"R90: {stats.r90_mpi_m:.2f} m  R95: {stats.r95_mpi_m:.2f} m")
    fig = miss_histogram(df["miss_m"], stats, about="mpi", downrange_m=x, crossrange_m=y)
    ax = fig.axes[0]
    marks = sorted(float(ln.get_xdata()[0]) for ln in ax.get_lines())
    assert marks == sorted([stats.cep_mpi_m, stats.r90_mpi_m, stats.r95_mpi_m])
    assert "mean point of impact" in ax.get_xlabel()
    drawn = sum(p.get_height() for p in ax.patches)
    assert drawn == len(r)
    with pytest.raises(ValueError, match="downrange_m"):
        miss_histogram(df["miss_m"], stats, about="mpi")


@pytest.mark.slow
def test_trajectory_plot_zoom_and_wrapped_heading() -> None:
    """Drop 3 of the paper campaign (a 730 m release, heading through several turns)."""
    sc = load_scenario(ROOT / "scenarios" / "slegers2011_montecarlo.yaml")
    drop = sc.sample(sc.campaign.root_seed, 3)
    result = simulate_drop(drop.config, drop.rng, record=True)
    assert result.trajectory is not None
    g = drop.config.guidance
    fig = trajectory_plot(
        result.trajectory,
        [(e.name, e.time_s, e.north_m, e.east_m, e.altitude_m) for e in result.events],
        away_distance_m=g.away_distance_m,
        cycle_distance_m=g.cycle_distance_m,
        turn_radius_m=g.turn_radius_m,
    )
    whole, zoom, _, heading, _ = fig.axes
    # the zoom holds the track from where it last came within 150 m of the target
    tracks = [ln.get_xydata() for ln in zoom.get_lines() if ln.get_linestyle() == "-"]
    pts = np.vstack([t[np.all(np.isfinite(t), axis=1)] for t in tracks])
    assert np.hypot(pts[:, 0], pts[:, 1]).max() <= ZOOM_RADIUS_M + 1e-9
    assert np.ptp(zoom.get_ylim()) < 0.4 * np.ptp(whole.get_ylim())
    # the heading is wrapped: within +-180 deg, while unwrapped it turns through > 360 deg
    psi = heading.get_lines()[0].get_ydata()
    assert np.nanmax(np.abs(psi)) <= 180.0
    turned = np.degrees(np.ptp(np.unwrap(result.trajectory.true("psi_rad"))))
    assert turned > 360.0


def test_csv_in_degrees_without_duplicates(tmp_path: Path) -> None:
    df, _ = read_impacts(PAPER)
    path = write_csv(df, tmp_path / "impacts.csv")
    back = pd.read_csv(path)
    assert not [c for c in back.columns if c.endswith(("_rad", "_radps"))]
    assert len(set(back.columns)) == len(back.columns) and "drop_index" not in back.columns
    assert np.array_equal(back["wind_towards_deg"], np.degrees(df["wind_towards_rad"]))
    assert np.array_equal(back["sensor_bias_p_degps"], np.degrees(df["sensor_bias_p_radps"]))
    assert np.array_equal(back["miss_m"], df["miss_m"])  # full precision, metres untouched
    assert list(back["drop_id"]) == list(range(100))
