"""Commands that read a results store: stats, cep, kml, plot, compare (SPEC §1)."""

from __future__ import annotations

import math
import pathlib

import numpy as np
import typer

from srtfs.cli.app import app, err_console, out_console, show_table
from srtfs.cli.outputs import output_file, output_folder
from srtfs.cli.outputs import print_json as _print_json
from srtfs.errors import InputError, RunError, StoreError

RESULTS_ARG = typer.Argument(..., metavar="RESULTS.h5", help="A results store written by srtfs run.",
                             show_default=False)
BODY_HELP = "A body of a multi-stage flight (default: the top stage); see srtfs safety."
DEFAULT_LEVELS_TEXT = "25,50,75,90,95,99"
PLOT_VARS = ("altitude_agl_m", "speed_mps", "acceleration_mps2")
PLOT_FILES = (*(f"{v}.png" for v in PLOT_VARS), "landing_scatter.png", "apogee_histogram.png")
OVERWRITE = typer.Option(False, "--overwrite", help="Replace output files that already exist.")


# --- helpers ---------------------------------------------------------------------------------

def fail(message: str) -> None:
    """A usage error: one line on stderr, exit code 2 (through the app's error boundary)."""
    raise InputError(message)


def _open(path: pathlib.Path):
    from srtfs.formats.files import kind
    from srtfs.store import open_results

    what = kind(path)
    if what == "missing":
        raise StoreError(f"{path}: no such results file (write one with `srtfs run CONFIG`)")
    if what is not None:
        raise StoreError(f"{path}: is {what}, expected a results file (.h5)")
    res = open_results(path)
    res.verify()  # trajectory checksums: a damaged store is named, never half read
    _say_incomplete(res, path)
    return res


def _say_incomplete(res, path) -> None:
    """A warning (stderr) that the numbers come from part of the batch: an interrupted run."""
    flown = np.asarray(res.flown)
    if 0 < flown.sum() < flown.size:
        err_console.print(f"warning: {path} is incomplete: {int(flown.sum())} of {flown.size} "
                          f"flights flown, the numbers are theirs (`srtfs run -o {path} --resume` "
                          "flies the rest)", markup=False)


def body_option(help_text: str = BODY_HELP):
    return typer.Option(None, "--body", metavar="NAME", help=help_text)


def store_inputs(path: pathlib.Path) -> list[pathlib.Path]:
    """The store and the files its run read (its config, motor, tables, weather: the
    ``config_file`` and ``input_digests`` attributes), which no output of a report replaces;
    a store that cannot be read gives itself alone (its open then names what is wrong)."""
    import json

    from srtfs.errors import SrtfsError
    from srtfs.store import open_results

    try:
        attrs = open_results(path).attrs
        named = [attrs.get("config_file") or "", *json.loads(attrs.get("input_digests") or "{}")]
    except (SrtfsError, ValueError, TypeError):
        return [path]
    return [path, *(pathlib.Path(str(name)) for name in named if name)]


def _body_name(res) -> str | None:
    """The name of the body ``res`` is, on a multi-stage store (None on a one-body store)."""
    store = getattr(res, "_results", res)
    if len(store.bodies) < 2:
        return None
    return getattr(res, "name", None) if res is not store else store.bodies[0]


def _open_body(path: pathlib.Path, body: str | None):
    """The store's top stage, or the body ``--body NAME`` names (exit 2 listing the bodies)."""
    res = _open(path)
    if body is None:
        return res
    try:
        return res.body(body)
    except KeyError:
        fail(f"--body: {path} has no body named {body!r} (bodies: {', '.join(res.bodies)})")
    raise AssertionError  # unreachable: fail() exits


MAX_LEVELS = 1000  # a start:stop:step range of more CEP levels is surely a typo


def _level_range(text: str) -> list[float]:
    """``"10:90:20"`` → [10, 30, 50, 70, 90]: the stop is included when it lands on the grid."""
    items = [item.strip() for item in text.split(":")]
    if len(items) != 3:
        fail(f"--levels: a range is start:stop:step (e.g. 10:90:10), got {text.strip()!r}")
    try:
        start, stop, step = (float(item) for item in items)
    except ValueError:
        fail(f"--levels: {text.strip()!r} is not a range of numbers; expected start:stop:step "
             "(e.g. 10:90:10)")
    if not all(math.isfinite(v) for v in (start, stop, step)):
        fail(f"--levels: expected finite numbers in {text.strip()!r}")
    from srtfs.analysis.sweep import grid_count  # (the grammar of --vary's ranges)

    count = grid_count(start, stop, step)
    if count is None:
        fail(f"--levels: step {items[2]!r} never reaches the stop {items[1]!r}")
    if count > MAX_LEVELS:
        fail(f"--levels: {text.strip()!r} gives {count} levels; at most {MAX_LEVELS}")
    return [round(start + i * step, 12) for i in range(count)]


def parse_levels(text: str) -> tuple[float, ...]:
    """``"25,50,90"`` → (25.0, 50.0, 90.0), or a range ``"10:90:20"`` → (10, 30, 50, 70, 90);
    usage errors name ``--levels``."""
    from srtfs.analysis.cep import check_levels

    values = []
    if ":" in text:
        values = _level_range(text)
    else:
        for item in text.split(","):
            try:
                values.append(float(item.strip()))
            except ValueError:
                fail(f"--levels: {item.strip()!r} is not a number; expected percentages like "
                     "50,90 or a range like 10:90:10")
    try:
        return check_levels(values)
    except InputError as exc:
        fail(f"--levels: {str(exc).removeprefix('CEP levels: ')}")
    raise AssertionError  # unreachable: fail() exits


def parse_length_m(text: str, option: str) -> float:
    """A length with optional units (``8777 ft``, ``2.6 km``; metres when bare), read as the
    config reads its lengths (a decimal comma is no number)."""
    from srtfs.config import parse_quantity

    try:
        value_m = parse_quantity(text.strip(), "m")
    except InputError as exc:
        if "(a " in str(exc):  # a unit of another kind: named ("got '5 kg' (a mass)")
            fail(f"{option}: {exc}")
        fail(f"{option}: expected a length such as 2675 or '8777 ft' (a decimal point, not a comma), "
             f"got {text!r}")
    if not value_m > 0.0:
        fail(f"{option}: expected more than 0 m (a height above the pad), got {text!r}")
    return value_m


def _ci_level(ci: str | None) -> float | None:
    """``--ci 95`` (or ``"95 %"``) → 0.95 (None without --ci); InputError outside 50..100 %."""
    if ci is None:
        return None
    from srtfs.analysis.intervals import check_level

    return check_level(ci)


def require_flown(res, path) -> None:
    """Exit 1 for a store none of whose flights is stored yet (interrupted before its first
    chunk): there is nothing to analyse, and --resume flies them."""
    flown = np.asarray(res.flown)
    if not flown.any():
        raise RunError(f"{path}: no flight flown yet (0 of {flown.size}); "
                       f"`srtfs run -o {path} --resume` flies them")


def _require_success(res, path) -> None:
    from srtfs.analysis.stats import failure_breakdown, failure_text

    status = np.asarray(res.status)
    if not np.any(status == 0):
        require_flown(res, path)
        unflown = int(np.sum(~np.asarray(res.flown)))
        reasons = ", ".join(filter(None, [failure_text(failure_breakdown(res)),
                                          f"{unflown} not flown yet" if unflown else ""]))
        raise RunError(f"{path}: no successful flight among {status.size}"
                       + (f" ({reasons})" if reasons else ""))


def _kml_body(res, name: str | None, levels) -> dict:
    from srtfs.analysis.cep import (
        landing_geodetic,
        landing_zone,
        mean_trajectory_geodetic,
        ring_index,
        successful_landings,
    )
    from srtfs.analysis.safety import failure_landings

    view = res.body(name)
    if not view.ok.any():  # (a body that never came down well: its failures)
        return {"name": name or res.bodies[0], "zone": None, "landings": None, "trajectory": None,
                "failures": failure_landings(res, name)}
    zone = landing_zone(view, levels)
    east, north, index = successful_landings(view)
    lat, lon = landing_geodetic(view, index)
    return {"name": name or res.bodies[0], "zone": zone,
            "landings": (lat, lon, ring_index(east, north, zone), index),
            "trajectory": mean_trajectory_geodetic(view), "failures": failure_landings(res, name)}


def _write_kml(res, out: pathlib.Path, name: str, levels, body: str | None = None) -> pathlib.Path:
    """One body's landing zone (``body``, or a one-body store), else a folder per body."""
    from srtfs.render.kml import bodies_kml, landing_kml

    top = getattr(res, "_results", res)  # a body view's store
    if body is not None or len(top.bodies) == 1:
        b = _kml_body(top, body, levels)
        named = f"{name}: {body}" if body is not None and len(top.bodies) > 1 else name
        return landing_kml(out, b["zone"], top.site, b["landings"], b["trajectory"], named,
                           failures=b["failures"])
    return bodies_kml(out, top.site, [_kml_body(top, n, levels) for n in top.bodies], name)


# --- commands --------------------------------------------------------------------------------

@app.command()
def stats(
    results: pathlib.Path = RESULTS_ARG,
    as_json: bool = typer.Option(False, "--json", help="Print only one JSON object (keys in docs/results.md)."),
    history: str | None = typer.Option(None, "--history", metavar="VAR",
                                       help="Also the envelope over time of VAR, e.g. altitude_agl_m."),
    plot: pathlib.Path | None = typer.Option(None, "--plot", metavar="OUT.png",
                                             help="With --history: write the envelope figure."),
    ci: str | None = typer.Option(None, "--ci", metavar="LEVEL",
                                    help="Also confidence intervals at LEVEL % (95 or '95 %') on the mean, σ and percentiles."),
    body: str | None = body_option(),
    overwrite: bool = OVERWRITE,
) -> None:
    """Apogee and event statistics over the successful flights of a results store.

    Example: srtfs stats example.h5 --history altitude_agl_m --ci 95
    """
    from srtfs.analysis.stats import (
        event_statistics,
        event_values,
        failure_breakdown,
        history_envelope,
    )

    if plot is not None and history is None:
        fail("--plot needs --history VAR (the variable to plot)")
    output_file(plot, "--plot", inputs=store_inputs(results), overwrite=overwrite)
    level = _ci_level(ci)
    res = _open_body(results, body)
    _require_success(res, results)
    out = event_statistics(res)
    named = _body_name(res)
    if named is not None:
        out["body"] = named
    if level is not None:
        from srtfs.analysis.intervals import event_intervals

        ok = np.asarray(res.status) == 0
        values = event_values(res)
        for name, entry in out["events"].items():
            entry["ci"] = event_intervals(np.asarray(values[name], float)[ok], level)
    envelope = history_envelope(res, history) if history else None
    if plot is not None:
        from srtfs.core.records import TRAJECTORY_UNITS
        from srtfs.render.plots import envelope_figure

        envelope_figure(envelope["time_s"], envelope, history, TRAJECTORY_UNITS.get(history, ""), plot,
                        named)
    if as_json:
        if envelope is not None:
            out["history"] = {"variable": history, **envelope}
        _print_json(out)
        return
    from srtfs.render.tables import history_table, stats_table

    if named is not None:
        out_console.print(f"body: {named}", markup=False)
    show_table(stats_table(out, failure_breakdown(res)))
    if level is not None:
        from srtfs.render.sensitivity import stats_ci_table

        show_table(stats_ci_table(out))
    if envelope is not None:
        show_table(history_table(envelope, history))
    if plot is not None:
        out_console.print(f"wrote {plot}")


@app.command()
def cep(
    results: pathlib.Path = RESULTS_ARG,
    levels: str = typer.Option(DEFAULT_LEVELS_TEXT, "--levels", metavar="P,P,...",
                               help="CEP percentages, comma-separated or start:stop:step."),
    kml: pathlib.Path | None = typer.Option(None, "--kml", metavar="OUT.kml",
                                            help="Also write the landing zone as KML."),
    as_json: bool = typer.Option(False, "--json", help="Print only one JSON object (keys in docs/results.md)."),
    ci: str | None = typer.Option(None, "--ci", metavar="LEVEL",
                                    help="Also confidence intervals at LEVEL % (95 or '95 %') on each CEP radius."),
    body: str | None = body_option(),
    overwrite: bool = OVERWRITE,
) -> None:
    """Landing CEP about the mean landing point and the 1/2/3-σ dispersion ellipses.

    Example: srtfs cep example.h5 --levels 50,90,99 --kml example.kml --ci 95
    """
    from srtfs.analysis.cep import landing_zone

    chosen = parse_levels(levels)
    output_file(kml, "--kml", inputs=store_inputs(results), overwrite=overwrite)
    level = _ci_level(ci)
    res = _open_body(results, body)
    _require_success(res, results)
    zone = landing_zone(res, chosen)
    named = _body_name(res)
    if named is not None:
        zone["body"] = named
    if level is not None:
        from srtfs.analysis.cep import successful_landings
        from srtfs.analysis.intervals import cep_intervals

        east, north, _ = successful_landings(res)
        zone["cep_ci_m"] = cep_intervals(east, north, chosen, level)
        zone["ci_level"] = level
    if kml is not None:
        store = getattr(res, "_results", res)  # the one body this table is about
        _write_kml(store, kml, results.stem, chosen, body or store.bodies[0])
    if as_json:
        _print_json(zone)
        return
    from srtfs.render.tables import cep_table

    if named is not None:
        out_console.print(f"body: {named}", markup=False)
    show_table(cep_table(zone))
    if level is not None:
        from srtfs.render.sensitivity import cep_ci_table

        show_table(cep_ci_table(zone))
    if kml is not None:
        out_console.print(f"wrote {kml}")


@app.command("kml")
def kml_command(
    results: pathlib.Path = RESULTS_ARG,
    output: pathlib.Path = typer.Option(..., "-o", "--output", metavar="OUT.kml",
                                        help="The KML file to write.", show_default=False),
    levels: str = typer.Option(DEFAULT_LEVELS_TEXT, "--levels", metavar="P,P,...",
                               help="CEP rings to draw: percentages, comma-separated or start:stop:step."),
    body: str | None = body_option("Only this body of a multi-stage flight (default: all "
                                   "bodies, a folder each)."),
    overwrite: bool = OVERWRITE,
) -> None:
    """Google Earth KML: launch site, landing points, CEP rings, 1/2/3-σ ellipses, mean path.

    A multi-stage store gets a folder per body; landings of flights whose recovery or
    ignition failed are marked in a "Failure landings" folder.

    Example: srtfs kml example.h5 -o example.kml
    """
    chosen = parse_levels(levels)
    output_file(output, "-o", inputs=store_inputs(results), overwrite=overwrite)
    res = _open(results)
    if body is not None:
        _require_success(_open_body(results, body), results)  # (exit 2 on an unknown body)
    elif not any(res.body(name).ok.any() for name in res.bodies):
        _require_success(res, results)  # no body came down well: nothing to draw
    path = _write_kml(res, output, results.stem, chosen, body)
    out_console.print(f"wrote {path}")


@app.command()
def plot(
    results: pathlib.Path = RESULTS_ARG,
    output: pathlib.Path = typer.Option(..., "-o", "--output", metavar="DIR",
                                        help="Folder for the PNG files (created).",
                                        show_default=False),
    with_sensitivity: bool = typer.Option(False, "--sensitivity",
                                          help="Also the tornado chart of srtfs sensitivity (sensitivity.png)."),
    body: str | None = body_option(),
    overwrite: bool = OVERWRITE,
) -> None:
    """PNG figures: altitude, speed and acceleration envelopes, landing scatter, apogee histogram.

    Example: srtfs plot example.h5 -o example_plots --sensitivity
    """
    from srtfs.analysis.cep import landing_zone, successful_landings
    from srtfs.analysis.stats import history_envelope
    from srtfs.core.records import TRAJECTORY_UNITS
    from srtfs.render import plots

    names = (*PLOT_FILES, "sensitivity.png") if with_sensitivity else PLOT_FILES
    output_folder(output, "-o", names, inputs=store_inputs(results), overwrite=overwrite)
    res = _open_body(results, body)
    _require_success(res, results)
    zone = landing_zone(res)
    try:
        output.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        fail(f"-o {output}: cannot create the folder ({exc.strerror or exc})")
    written = []
    named = _body_name(res)  # every figure of a multi-stage store says whose it is
    for var in PLOT_VARS:
        env = history_envelope(res, var)
        written.append(plots.envelope_figure(env["time_s"], env, var, TRAJECTORY_UNITS[var],
                                             output / f"{var}.png", named))
    east, north, _ = successful_landings(res)
    written.append(plots.landing_scatter(east, north, zone, output / "landing_scatter.png", named))
    ok = np.asarray(res.status) == 0
    apogee_m = np.asarray(res.events["apogee_agl_m"], float)[ok]
    written.append(plots.apogee_histogram(apogee_m, output / "apogee_histogram.png", body=named))
    if with_sensitivity:
        from srtfs.analysis.sensitivity import ranked, sensitivity
        from srtfs.render.sensitivity import tornado

        written.append(tornado(sensitivity(res), ranked, output / "sensitivity.png"))
    for path in written:
        out_console.print(f"wrote {path}")


@app.command(context_settings={"allow_extra_args": True})
def compare(
    ctx: typer.Context,
    results: pathlib.Path = RESULTS_ARG,
    apogee: str | None = typer.Option(None, "--apogee", metavar="VALUE",
                                      help="Measured apogee above the pad (m when bare; '8777 ft')."),
    flight_log: pathlib.Path | None = typer.Option(None, "--flight-log", metavar="CSV",
                                                   help="Altimeter CSV: time and altitude AGL."),
    as_json: bool = typer.Option(False, "--json", help="Print only one JSON object (keys in docs/results.md)."),
    plot_path: pathlib.Path | None = typer.Option(None, "--plot", metavar="OUT.png",
                                                  help="Write the overlay (or histogram) figure."),
    body: str | None = body_option(),
    overwrite: bool = OVERWRITE,
) -> None:
    """Is a measured flight inside the predicted band? Measured vs predicted mean ± 2σ.

    Example: srtfs compare daedalus.h5 --apogee 8777 ft --plot daedalus_apogee.png
    """
    from srtfs.analysis import compare as comparison

    extra = list(ctx.args)
    if (apogee is None) == (flight_log is None):
        fail("compare: give exactly one of --apogee VALUE or --flight-log CSV")
    if (extra and apogee is None) or len(extra) > 1:
        fail(f"compare: unexpected extra argument {' '.join(extra)!r}")
    output_file(plot_path, "--plot", inputs=[*store_inputs(results), flight_log], overwrite=overwrite)
    res = _open_body(results, body)
    _require_success(res, results)
    named = _body_name(res)  # (whose prediction, on a multi-stage store: as stats and cep say)
    if apogee is not None:
        measured_m = parse_length_m(" ".join([apogee, *extra]), "--apogee")
        out = comparison.compare_apogee(res, measured_m)
        if plot_path is not None:
            from srtfs.render.plots import apogee_histogram

            ok = np.asarray(res.status) == 0
            apogee_histogram(np.asarray(res.events["apogee_agl_m"], float)[ok], plot_path,
                             measured_m=measured_m, body=named)
    else:
        from srtfs.formats import read_flight_log

        log = read_flight_log(flight_log)
        out = comparison.compare_log(res, log)
        for note in out["notes"]:
            err_console.print(f"note: {flight_log}: {note}", markup=False)
        if plot_path is not None:
            from srtfs.analysis.stats import history_envelope
            from srtfs.render.plots import log_overlay

            env = history_envelope(res, "altitude_agl_m")
            log_overlay(env["time_s"], env, log, plot_path, named, out["time_shift_s"])
    if named is not None:
        out["body"] = named
    if as_json:
        _print_json(out)
        return
    from srtfs.render.tables import compare_table

    if named is not None:
        out_console.print(f"body: {named}", markup=False)
    show_table(compare_table(out))
    if plot_path is not None:
        out_console.print(f"wrote {plot_path}")
