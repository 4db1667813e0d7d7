"""Figures of dropsim results, one module per family of figures:

* :mod:`dropsim.plots.dispersion`: a campaign's impacts with the CEP and the containment
  ellipses (:func:`cep_plot`), the histogram of the radial miss (:func:`miss_histogram`);
* :mod:`dropsim.plots.comparison`: two campaigns overlaid (:func:`comparison_plot`);
* :mod:`dropsim.plots.trajectory`: one drop's track and time histories (:func:`trajectory_plot`);
* :mod:`dropsim.plots.plan`: the launch acceptability region (:func:`plan_plot`);
* :mod:`dropsim.plots.sweep`: the CEP against a swept value (:func:`sweep_plot`);
* :mod:`dropsim.plots.dz`: impacts on a drop zone, its boundary, hazards and terrain
  (:func:`drop_zone_plot`; :func:`draw_drop_zone` draws the polygons on other maps).

Every function takes data (arrays, tables, the results of :mod:`dropsim.summaries`), draws on
the given ``ax`` or on a new figure, and returns the figure; none shows or saves. Figures are
built with :class:`matplotlib.figure.Figure` directly (not ``pyplot``), so they need no GUI
backend and leave no global state behind; ``fig.savefig(path)`` writes them.
"""

from dropsim.plots.comparison import comparison_plot
from dropsim.plots.dispersion import cep_plot, miss_histogram
from dropsim.plots.dz import draw_drop_zone, drop_zone_plot
from dropsim.plots.plan import plan_plot
from dropsim.plots.sweep import sweep_plot
from dropsim.plots.trajectory import PHASE_LABELS, PHASE_STYLES, ZOOM_RADIUS_M, trajectory_plot

__all__ = [
    "PHASE_LABELS",
    "PHASE_STYLES",
    "ZOOM_RADIUS_M",
    "cep_plot",
    "comparison_plot",
    "draw_drop_zone",
    "drop_zone_plot",
    "miss_histogram",
    "plan_plot",
    "sweep_plot",
    "trajectory_plot",
]
