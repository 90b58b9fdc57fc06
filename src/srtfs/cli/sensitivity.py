"""`srtfs sensitivity`: which dispersed input drives each target's spread (docs/sensitivity.md)."""

from __future__ import annotations

import pathlib

import typer

from srtfs.cli.app import app, out_console, show_table
from srtfs.cli.outputs import output_file
from srtfs.cli.outputs import print_json as _print_json
from srtfs.cli.results import (
    OVERWRITE,
    RESULTS_ARG,
    _body_name,
    _open_body,
    _require_success,
    body_option,
    store_inputs,
)


@app.command()
def sensitivity(
    results: pathlib.Path = RESULTS_ARG,
    target: list[str] = typer.Option(None, "--target", metavar="EVENT",
                                     help="An event to explain (repeatable; default: apogee, landing "
                                          "distance, landing east/north, max Mach, max acceleration)."),
    as_json: bool = typer.Option(False, "--json", help="Print only one JSON object (keys in docs/results.md)."),
    plot: pathlib.Path | None = typer.Option(None, "--plot", metavar="OUT.png",
                                             help="Also write a tornado chart of the shares."),
    body: str | None = body_option(),
    overwrite: bool = OVERWRITE,
) -> None:
    """Each dispersed input's share of each target's variance: standardised regression
    coefficients with R², and Sobol first-order and total indices where the store holds a
    Sobol design (uncertainty.design: sobol).

    Example: srtfs sensitivity example.h5 --target apogee_agl_m --target landing_distance_m
    """
    from srtfs.analysis.sensitivity import check_targets, ranked
    from srtfs.analysis.sensitivity import sensitivity as analyse

    chosen = check_targets(target)
    output_file(plot, "--plot", inputs=store_inputs(results), overwrite=overwrite)
    res = _open_body(results, body)
    _require_success(res, results)
    out = analyse(res, chosen)
    named = _body_name(res) or body  # (the top stage's on a multi-stage store, as stats and cep)
    if named is not None:
        out["body"] = named
    if plot is not None:
        from srtfs.render.sensitivity import tornado

        tornado(out, ranked, plot)
    if as_json:
        _print_json(out)
        return
    from srtfs.render.sensitivity import sensitivity_tables

    if named is not None:
        out_console.print(f"body: {named}", markup=False)
    show_table(sensitivity_tables(out, ranked))
    if plot is not None:
        out_console.print(f"wrote {plot}")
