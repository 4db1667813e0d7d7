"""``dropsim brief``: the crew's briefing card of a release plan, one printable HTML page."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dropsim.cli._common import EXIT_OUTPUT_ERROR, fail
from dropsim.cli._options import exit_codes

_PlanArgument = Annotated[
    Path, typer.Argument(help="The folder of 'dropsim plan'.", show_default=False)
]
_ScenarioOption = Annotated[
    Path,
    typer.Option("--scenario", help="The scenario the plan was made from.", show_default=False),
]
_OutOption = Annotated[
    Path | None,
    typer.Option("--out", help="The HTML file to write (default: PLAN_DIR/card.html)."),
]
_SiteOption = Annotated[
    str | None,
    typer.Option(
        "--site",
        help="LAT,LON[,ELEV]: WGS84 position of the NED origin when the scenario has no "
        "site (degrees; ELEV metres above the ellipsoid).",
    ),
]
_WindTimeOption = Annotated[
    str | None,
    typer.Option("--wind-time", help="The time of the forecast the plan used, as printed."),
]


def brief(
    plan_dir: _PlanArgument,
    scenario: _ScenarioOption,
    out: _OutOption = None,
    site: _SiteOption = None,
    wind_time: _WindTimeOption = None,
) -> None:
    """Write the briefing card of a plan: the CARP and the release window's ends (decimal
    degrees, DMS, MGRS), the run-in's heading and speeds, the release altitude above sea level
    and the ground, the winds used, p with its interval, the dispersion at the CARP and the map
    with the LAR, the track and the window.
    """
    from dropsim.brief import briefing_card, write_card
    from dropsim.campaign.release_window import window_line
    from dropsim.cli.export import resolve_site
    from dropsim.io.grid_refs import GridRefError
    from dropsim.io.scenario_reader import load_scenario

    with exit_codes():
        sc = load_scenario(scenario)
    where = resolve_site(site, sc, plan_dir)
    with exit_codes():
        try:
            card = briefing_card(sc, plan_dir, where, wind_time=wind_time)
        except GridRefError as exc:
            fail(str(exc))
    path = out if out is not None else plan_dir / "card.html"
    try:
        write_card(card, path)
    except OSError as exc:
        fail(f"{path}: cannot write ({exc.strerror or exc})", code=EXIT_OUTPUT_ERROR)
    print(window_line(card.window))
    print(f"CARP {card.carp.mgrs} ({card.carp.dms}); window {card.enter.mgrs} to {card.leave.mgrs}")
    print(f"briefing card: {path}")
