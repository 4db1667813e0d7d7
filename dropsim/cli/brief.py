"""``dropsim brief``: the crew's briefing card of a release plan, one printable HTML page."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from dropsim.cli._common import EXIT_OUTPUT_ERROR, fail


def brief(
    plan_dir: Annotated[
        Path, typer.Argument(help="The folder of 'dropsim plan'.", show_default=False)
    ],
    scenario: Annotated[
        Path,
        typer.Option("--scenario", help="The scenario the plan was made from.", show_default=False),
    ],
    out: Annotated[
        Path | None,
        typer.Option("--out", help="The HTML file to write (default: PLAN_DIR/card.html)."),
    ] = None,
    site: Annotated[
        str | None,
        typer.Option(
            "--site",
            help="LAT,LON[,ELEV]: WGS84 position of the NED origin when the scenario has no "
            "site (degrees; ELEV metres above the ellipsoid).",
        ),
    ] = None,
    wind_time: Annotated[
        str | None,
        typer.Option("--wind-time", help="The time of the forecast the plan used, as printed."),
    ] = None,
) -> None:
    """Write the briefing card of a plan: the CARP and the release window's ends (decimal
    degrees, DMS, MGRS), the run-in's heading and speeds, the release altitude above sea level
    and the ground, the winds used, p with its interval, the dispersion at the CARP and the map
    with the LAR, the track and the window.
    """
    from dropsim.brief import briefing_card, write_card
    from dropsim.campaign.plan import PlanError
    from dropsim.cli.export import resolve_site
    from dropsim.io.fields import ScenarioError
    from dropsim.io.grid_refs import GridRefError
    from dropsim.io.scenario_reader import load_scenario

    try:
        sc = load_scenario(scenario)
    except ScenarioError as exc:
        fail(str(exc))
    where = resolve_site(site, sc, plan_dir)
    try:
        card = briefing_card(sc, plan_dir, where, wind_time=wind_time)
    except (PlanError, GridRefError) as exc:
        fail(str(exc))
    path = out if out is not None else plan_dir / "card.html"
    try:
        write_card(card, path)
    except OSError as exc:
        fail(f"{path}: cannot write ({exc.strerror or exc})", code=EXIT_OUTPUT_ERROR)
    from dropsim.campaign.release_window import window_line

    print(window_line(card.window))
    print(f"CARP {card.carp.mgrs} ({card.carp.dms}); window {card.enter.mgrs} to {card.leave.mgrs}")
    print(f"briefing card: {path}")
