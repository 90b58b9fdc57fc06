"""`srtfs safety RESULTS.h5`: the range-safety report of every body (SPEC §7)."""

from __future__ import annotations

import pathlib

import typer

from srtfs.cli.app import app, err_console, show_table
from srtfs.cli.outputs import print_json as _print_json
from srtfs.cli.results import RESULTS_ARG, _open, require_flown


@app.command()
def safety(
    results: pathlib.Path = RESULTS_ARG,
    keep_in: str | None = typer.Option(
        None, "--keep-in", metavar="ZONE",
        help="ZONE.kml (polygons), LAT,LON,RADIUS (a circle) or LAT,LON;LAT,LON;... (a polygon): "
             "report the share of landings outside it."),
    as_json: bool = typer.Option(False, "--json", help="Print only one JSON object (keys in docs/stages.md)."),
) -> None:
    """Range safety per body: quarter-altitude radius, 3σ impact ellipse, farthest landing.

    Every flight counts, recovery and ignition failures included; outcomes are counted per
    body (nominal, <device>_failed, ignition_failed, flight failures).

    Example: srtfs safety two_stage.h5 --keep-in "32.99,-106.97,3 km"
    """
    from srtfs.analysis.safety import keep_in_zone, safety_report

    res = _open(results)
    require_flown(res, results)
    zone = keep_in_zone(keep_in, res.site) if keep_in is not None else None
    report = safety_report(res, zone)
    for name, body in report["bodies"].items():  # (stderr: --json stays one object)
        if body["landings"] == 0:
            err_console.print(f"warning: the {name} landed in none of its {body['flights']} flights "
                              f"({', '.join(f'{n} {k}' for k, n in body['outcomes'].items() if n)}): its "
                              "ellipse and farthest landing are empty, the quarter-altitude radius "
                              "stands alone", markup=False)
    if as_json:
        _print_json(report)
        return
    from srtfs.render.safety import safety_table

    show_table(safety_table(report, results))
