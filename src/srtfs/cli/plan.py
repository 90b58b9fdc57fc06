"""Landing-zone planning commands: sweep and optimize (SPEC §1)."""

from __future__ import annotations

import math
import pathlib
import re

import typer
from rich.table import Table

from srtfs.cli.app import app, err_console, out_console, show_table
from srtfs.cli.outputs import output_file
from srtfs.cli.outputs import print_json as _print_json
from srtfs.config.models_sim import MAX_FLIGHTS
from srtfs.config.paths import input_files
from srtfs.errors import InputError, RunError

CONFIG_ARG = typer.Argument(..., metavar="CONFIG", help="The YAML config.", show_default=False)


def _fmt(value, digits: int = 0) -> str:
    from srtfs.render import whole

    return "—" if value is None or not math.isfinite(value) else whole(value, digits)  # (no "-0")


def _vary_texts(vary: list[str], extra: list[str]) -> list[str]:
    """Unquoted units land in ``extra`` (``--vary wind.speed=0:10:2 m/s``): attach them."""
    if not extra:
        return vary
    if len(vary) == 1:
        return [" ".join([vary[0], *extra])]
    raise InputError(f"unexpected argument {' '.join(extra)!r}; with several --vary options "
                     "quote each one: --vary 'wind.speed=0:10:2 m/s'")


def _sobol_note(cfg, flights: int | None) -> None:
    """A Sobol design flies N·(D+2) flights a point or batch: said once, as `srtfs run` says it."""
    if cfg.uncertainty.design == "sobol":
        from srtfs.cli.run import _sobol_flights

        _sobol_flights(cfg, flights or cfg.simulation.flights)


def sweep_table(result: dict, body: str | None = None):
    """Apogee mean ± 2σ, mean landing point, landing distance and CEP50/90 per point: of the top
    stage, or of the lower body ``body`` of a multi-stage sweep. The CEP of a point of fewer than
    3 successful landings is no landing zone: marked, and a note under the table names them."""
    from srtfs.config import quantity_unit
    from srtfs.render import FEW_MARK, few_landings

    keys = list(result["points"][0]["vary"]) if result["points"] else []
    heads = [key.replace(".", ". ") + (f" ({quantity_unit(key)})" if quantity_unit(key) not in ("", "1") else "")
             for key in keys]  # (a dotted key may break after its dots)
    heads += ["apogee (m)", "± 2σ (m)", "east (m)", "north (m)", "range (m)", "CEP50 (m)", "CEP90 (m)"]
    rows, few = [], []
    for point in result["points"]:
        p = {**point, **point["bodies"][body]} if body is not None else point
        two_sigma = 2 * p["apogee_agl_m"]["std"] if p["apogee_agl_m"]["std"] is not None else None
        no_zone = few_landings(p.get("succeeded"))
        if no_zone:
            few.append((", ".join(f"{k}={p['vary'][k]:g}" for k in keys), p["succeeded"]))
        rows.append([*(f"{p['vary'][k]:g}" for k in keys),
                     _fmt(p["apogee_agl_m"]["mean"]), _fmt(two_sigma),
                     _fmt(p["mean_landing"]["east_m"]), _fmt(p["mean_landing"]["north_m"]),
                     _fmt(p["landing_distance_m"]["mean"]),
                     *((FEW_MARK,) * 2 if no_zone else (_fmt(p["cep_m"]["50"]), _fmt(p["cep_m"]["90"])))])
    whose = f"the {body}'s " if body is not None else ""
    table = _number_table(f"Sweep ({whose}east, north: the mean landing point; range: the mean landing "
                          "distance)", heads, rows)
    return _with_few_note(table, f"{whose}CEP of fewer than {{n}} successful landings is no landing zone",
                          few)


def _with_few_note(table: Table, subject: str, few: list[tuple[str, int]]):
    """The table, and under it the note on its cells of too few landings (``render.few_landings_note``)."""
    from rich.console import Group
    from rich.text import Text

    from srtfs.render import few_landings_note

    note = few_landings_note(subject, "0 m from one landing, half their separation from two", few)
    return table if note is None else Group(table, Text(note))


def _number_table(title: str, heads: list[str], rows: list[list[str]]) -> Table:
    """A table whose cells are never cut (each column at least as wide as its widest cell and
    its header's longest word); the headers wrap at their spaces instead."""
    from rich import box

    # (no vertical rules and one space of padding: nine columns of 7-digit numbers fit 80 columns)
    table = Table(title=title, show_lines=False, box=box.SIMPLE_HEAD, padding=(0, 0, 0, 1), pad_edge=False)
    for k, head in enumerate(heads):
        widest = max([len(r[k]) for r in rows] + [len(w) for w in head.split()])
        table.add_column(head, justify="right", width=widest, overflow="fold")
    for r in rows:
        table.add_row(*r)
    return table


@app.command(context_settings={"allow_extra_args": True})
def sweep(
    ctx: typer.Context,
    config: pathlib.Path = CONFIG_ARG,
    vary: list[str] = typer.Option(..., "--vary", metavar="KEY=LIST",
                                   help="A config key and its values: a,b,c or start:stop:step "
                                        "with optional units; repeatable (product grid)."),
    output: pathlib.Path | None = typer.Option(None, "-o", "--output", metavar="SWEEP.h5",
                                               help="The sweep file (default <name>_sweep.h5)."),
    flights: int | None = typer.Option(None, "--flights", min=1, max=MAX_FLIGHTS,
                                       help="Flights per point (default: simulation.flights)."),
    seed: int | None = typer.Option(None, "--seed", min=0,
                                    help="Seed shared by every point (default: simulation.seed)."),
    workers: int | None = typer.Option(None, "--workers", min=1, help="Threads of the flight kernel (default: the cores)."),
    kml: pathlib.Path | None = typer.Option(None, "--kml", metavar="OUT.kml",
                                            help="Also write a KML folder per point."),
    as_json: bool = typer.Option(False, "--json", help='Print only {"points": [...]}.'),
    overwrite: bool = typer.Option(False, "--overwrite",
                                   help="Replace an existing sweep file, its point stores and KML."),
    resume: bool = typer.Option(False, "--resume",
                                help="Go on with an interrupted sweep: keep its finished points."),
    body: str | None = typer.Option(None, "--body", metavar="NAME",
                                    help="The table of this body of a multi-stage config (default: "
                                         "the top stage; --json has every body)."),
) -> None:
    """A Monte Carlo batch per point of a grid of config keys; apogee, landing point and CEP.

    Example: srtfs sweep configs/example.yaml --vary wind.speed=0:10:2 --vary wind.direction=0:315:45
    """
    from srtfs.analysis.sweep import parse_vary, point_text, run_sweep
    from srtfs.config import load_config
    from srtfs.montecarlo.arguments import refuse_overwrite_with_resume

    refuse_overwrite_with_resume(overwrite, resume)
    texts = _vary_texts(list(vary), list(ctx.args))
    grid = {}
    for text in texts:
        key, values = parse_vary(text)
        if key in grid:
            raise InputError("--vary: each key may be given once")
        grid[key] = list(dict.fromkeys(values))  # (a value given twice would fly its point twice)
        if len(grid[key]) < len(values):
            err_console.print(f"note: --vary {key}: a value given more than once is flown once", markup=False)
    cfg = load_config(config)
    from srtfs.analysis.optimize import check_body

    lower = check_body(cfg, body) if body != cfg.stage_list()[-1].name else None  # (the top: the default)
    _sobol_note(cfg, flights)
    out = output or pathlib.Path(f"{cfg.name}_sweep.h5")
    inputs = [config, *input_files(cfg)]
    output_file(out, "-o", inputs=inputs, overwrite=overwrite or resume)
    output_file(kml, "--kml", inputs=[*inputs, out], overwrite=overwrite or resume)
    _points_free(out, [*inputs, kml], overwrite or resume)

    def progress(i: int, n: int, point: dict) -> None:
        if point["succeeded"] == 0:
            err_console.print(f"warning: point {i + 1} ({point_text(point['vary'])}): every flight failed",
                              markup=False)
        if not as_json:
            err_console.print(f"point {i + 1}/{n} done", markup=False)

    def note(i: int | None, point: dict | None, text: str) -> None:
        where = "" if i is None else f"point {i + 1} ({point_text(point)}): "  # (None: every point's)
        err_console.print(f"note: {where}{text}", markup=False)

    from srtfs.cli.run import _sigterm_as_interrupt

    with _sigterm_as_interrupt():  # a batch system's stop ends the point in flight as Ctrl-C does
        result = run_sweep(cfg, grid, flights=flights, seed=seed, out=out, workers=workers,
                           on_point=progress, resume=resume, overwrite=True,  # (checked above)
                           on_note=note)
    from srtfs.analysis.sweep import unmoved_keys

    for key in unmoved_keys(result):
        err_console.print(f"note: --vary {key}: every value gave the same results, to the bit: the key "
                          "changes no flight of this config (a fin thickness where a CD table gives the "
                          "drag, say)", markup=False)
    if kml is not None:
        from srtfs.render.plan_kml import sweep_kml

        sweep_kml(kml, result, _site(cfg), name=f"{cfg.name} sweep")
    if as_json:
        _print_json(result)
    else:
        show_table(sweep_table(result, lower))
        out_console.print(f"wrote {out}" + (f" and {kml}" if kml else ""), markup=False)
    if not any(p["succeeded"] for p in result["points"]):  # (the files are written: for a look)
        raise RunError(f"{out}: every flight of every point failed; see `srtfs check {config}`")


def _points_free(out: pathlib.Path, inputs, overwrite: bool) -> None:
    """The point stores SWEEP_points/p*.h5: replaced only with --overwrite."""
    from srtfs.analysis.sweep import points_dir

    folder = points_dir(out)
    if folder.exists() and not folder.is_dir():
        raise InputError(f"-o {out}: {folder} exists and is not a folder (the point stores go there)")
    for source in inputs:  # --kml or an input inside the points' folder: a point store could replace it
        if source is not None and pathlib.Path(source).parent.resolve() == folder.resolve() and \
                re.fullmatch(r"p\d{4,}\.h5", pathlib.Path(source).name):
            raise InputError(f"{source}: is where the sweep writes a point store; choose another name")
    existing = sorted(folder.glob("p*.h5")) if folder.is_dir() else []
    if existing and not overwrite:
        raise InputError(f"-o {out}: {folder} holds the point stores of an earlier sweep (an interrupted "
                         f"one{'' if out.exists() else f', as {out.name} is missing'}): --resume goes on "
                         "with them, --overwrite replaces them")
    for store in existing:
        output_file(store, "-o", inputs=inputs, overwrite=True)


def _beyond_reach(result: dict, objective) -> str | None:
    """A target (or a keep-in zone) no pointing in the range comes near: the best still misses
    it by more than half its distance from the pad, and by more than twice what the search
    gained on the config's own pointing (the landings move little with the rail, so a longer
    search cannot help); None otherwise."""
    import math

    kind = result["objective"]
    if kind not in ("target", "keep_in"):
        return None
    key = "target_distance_m" if kind == "target" else "excursion_m"
    miss, before = result.get(key), result.get("baseline", {}).get(key)
    away = math.hypot(objective.target_east_m, objective.target_north_m)
    if miss is None or before is None or not (miss > 0.5 * away and miss > REACH_SLACK_M):
        return None
    if before - miss > 0.5 * miss:  # (the search moved the landing well toward it: within reach)
        return None
    what = "the target" if kind == "target" else "the keep-in zone"
    how = "lands" if kind == "target" else "rings its CEP99"
    return (f"{what} lies beyond reach of the pointings searched: {away:,.0f} m from the pad, and the "
            f"best pointing {how} {miss:,.0f} m {'from it' if kind == 'target' else 'outside it'}; a "
            "longer search cannot help (the landings move little with the rail's pointing)")


REACH_SLACK_M = 100.0  # a miss below this is never "beyond reach"


def _batches(n: int) -> str:
    return f"{n} batch" if n == 1 else f"{n} batches"


def _site(cfg) -> dict:
    return {"latitude_deg": cfg.site.latitude, "longitude_deg": cfg.site.longitude,
            "elevation_m": cfg.site.elevation}


def parse_target(text: str) -> tuple[float, float]:
    """``"32.995,-106.960"`` → (32.995, -106.96), degrees; each may carry an angle's units
    (``"40 deg,-105 deg"``)."""
    from srtfs.analysis.safety import check_lat_lon, lat_lon_text

    try:
        lat, lon = lat_lon_text(text, "--target")
    except ValueError:
        raise InputError(f"--target: expected LAT,LON in degrees, got {text!r}") from None

    check_lat_lon(lat, lon, "--target")
    return lat, lon


def optimize_table(result: dict):
    """Best pointing against the config's own pointing. The CEP of a pointing (a body) of fewer
    than 3 successful landings is no landing zone, nor the keep-in or avoid measure of its CEP99
    ring: marked, and a note under the table names them."""
    from srtfs.render import FEW_MARK, few_landings

    heads = ["", "elev. (°)", "azim. (°)", "east (m)", "north (m)", "CEP50 (m)", "CEP90 (m)", "CEP99 (m)",
             _metric_name(result)]
    base = result["baseline"]
    ring_measure = result["objective"] != "target"  # (a target weighs the mean landing point alone)
    rows, few = [], []
    for label, point, entry in (("best", result["best"], result), ("config", base, base)):
        angles = [f"{point['launch.elevation']:.2f}", f"{point['launch.azimuth']:.2f}"]
        # a multi-stage config: a row per body (its measure where the objective weighs it)
        bodies = entry.get("bodies") or {None: entry}
        for name, one in bodies.items():
            where = one["mean_landing"]
            row_label = label if name is None else f"{label}: {name}"
            no_zone = few_landings(one.get("succeeded"))
            if no_zone:
                few.append((row_label, one["succeeded"]))
            metric = _metric(one, result["objective"])
            rows.append([row_label, *angles,
                         *((_fmt(None),) * 2 if where is None else (_fmt(where["east_m"]), _fmt(where["north_m"]))),
                         *(FEW_MARK if no_zone else _fmt((one["cep_m"] or {}).get(k)) for k in ("50", "90", "99")),
                         FEW_MARK if no_zone and ring_measure and metric is not None else _fmt(metric, 1)])
    table = _number_table(f"Rail pointing ({result['objective'].replace('_', '-')}; east, north: the "
                          "mean landing point)", heads, rows)
    ring = ", nor the measure of its CEP99 ring" if ring_measure else ""
    return _with_few_note(table, f"CEP of fewer than {{n}} successful landings is no landing zone{ring}", few)


def _metric_name(result: dict) -> str:
    return {"target": "to target (m)", "keep_in": "outside zone (m)",
            "avoid": "clearance (m)"}[result["objective"]]


def _metric(entry: dict, kind: str):
    """The objective's measure of a pointing or of one of its bodies (None: a body it does not weigh)."""
    return entry.get({"target": "target_distance_m", "keep_in": "excursion_m",
                      "avoid": "clearance_m"}[kind])


def _worst(entry: dict, kind: str) -> str:
    """' (the booster's)': the body whose ring sets a keep-in's or avoid's measure of a pointing,
    when several count."""
    weighed = {name: _metric(one, kind) for name, one in entry.get("bodies", {}).items()
               if _metric(one, kind) is not None}
    if len(weighed) < 2:
        return ""
    worst = (max if kind == "keep_in" else min)(weighed, key=weighed.get)
    return f" (the {worst}'s)"


def _verdict(result: dict) -> str:
    kind = result["objective"]
    best, base = _metric(result, kind), _metric(result["baseline"], kind)
    if kind != "target" and result.get("bodies"):
        weighed = [n for n, one in result["bodies"].items() if _metric(one, kind) is not None]
        if len(weighed) > 1:
            whose = f"every body's ({', '.join(weighed)}) CEP99 ring"
            if kind == "keep_in":
                where = "inside the zone" if best == 0 else f"{best:,.0f} m outside the zone{_worst(result, kind)}"
                return (f"{whose} {where} (config's pointing: {base:,.0f} m outside{_worst(result['baseline'], kind)}"
                        f"{_few_base(result, kind)}); "
                        f"mean landing of the {result['body']} {result['target_distance_m']:,.0f} m from "
                        "the zone's centroid")
            return (f"{whose} clears the hazards by {best:,.0f} m{_worst(result, kind)} (config's pointing: "
                    f"{base:,.0f} m{_worst(result['baseline'], kind)}{_few_base(result, kind)}; negative means overlap)")
    if kind == "target":
        nearer = f"{base - best:,.0f} m closer than" if best <= base else \
            f"{best - base:,.0f} m farther than"  # (the config's pointing outside the range searched)
        return f"lands {best:,.0f} m from the target, {nearer} the config's pointing ({base:,.0f} m)"
    if kind == "keep_in":
        where = "inside the zone" if best == 0 else f"{best:,.0f} m outside the zone"
        return (f"CEP99 ring {where} (config's pointing: {base:,.0f} m outside{_few_base(result, kind)}); "
                f"mean landing {result['target_distance_m']:,.0f} m from the zone's centroid")
    return (f"CEP99 ring clears the hazards by {best:,.0f} m (config's pointing: "
            f"{base:,.0f} m{_few_base(result, kind)}; negative means overlap)")


def _few_base(result: dict, kind: str) -> str:
    """', a ring of 2 landings, fewer than 3: no landing zone' (of a multi-stage config: 'the
    booster's ring of 1 landing ...'): said after the config's pointing's keep-in or avoid measure
    when a ring it weighs is of too few landings (the table's ``FEW_MARK``), else ""."""
    from srtfs.analysis.cep import MIN_ZONE_LANDINGS
    from srtfs.render import few_landings, landings_text

    base = result["baseline"]
    weighed = {name: one for name, one in (base.get("bodies") or {}).items() if _metric(one, kind) is not None}
    if len(weighed) > 1:
        few = [f"the {name}'s ring of {landings_text(one['succeeded'])}" for name, one in weighed.items()
               if few_landings(one.get("succeeded"))]
    else:
        few = [f"a ring of {landings_text(base['succeeded'])}"] if few_landings(base.get("succeeded")) else []
    return f", {' and '.join(few)}, fewer than {MIN_ZONE_LANDINGS}: no landing zone" if few else ""


def _warn_lost(result: dict) -> None:
    """On stderr (with --json too: a pointing that loses flights is the team's to weigh): the
    flights the best pointing lost, of every body of a multi-stage config."""
    from srtfs.analysis.stats import failure_text

    for name, entry in (result.get("bodies") or {None: result}).items():
        failed = sum(entry["failures"].values())  # (a Sobol batch flies more than result["flights"])
        if failed > 0:
            whose = "flights" if name is None else f"flights of the {name}"
            rest = (f"its landing zone is of the {entry['succeeded']} others" if entry["succeeded"]
                    else "none landed")
            err_console.print(f"warning: at the best pointing {failed} of {failed + entry['succeeded']} "
                              f"{whose} failed ({failure_text(entry['failures'])}); {rest}", markup=False)


@app.command()
def optimize(
    config: pathlib.Path = CONFIG_ARG,
    target: str | None = typer.Option(None, "--target", metavar="LAT,LON",
                                      help="Recovery point (degrees): minimise its distance "
                                           "to the mean landing point."),
    keep_in: pathlib.Path | None = typer.Option(None, "--keep-in", metavar="ZONE.kml",
                                                help="Polygon(s) the CEP99 ring must stay in."),
    avoid: pathlib.Path | None = typer.Option(None, "--avoid", metavar="HAZARDS.kml",
                                              help="Polygons the CEP99 ring must stay off."),
    elevation: str = typer.Option("80:90", "--elevation", metavar="RANGE",
                                  help="Rail elevations to search, degrees (LOW:HIGH; units allowed: 1.4:1.5 rad)."),
    azimuth: str = typer.Option("0:360", "--azimuth", metavar="RANGE",
                                help="Rail azimuths to search, degrees (LOW:HIGH; units allowed)."),
    azimuth_step: str = typer.Option("30", "--azimuth-step", metavar="DEG",
                                     help="Coarse-grid azimuth spacing, degrees (at least 1; units allowed: 0.5 rad)."),
    refine: int = typer.Option(16, "--refine", min=0,
                               help="Batches for the Nelder–Mead refinement (0: grid only)."),
    flights: int | None = typer.Option(None, "--flights", min=2, max=MAX_FLIGHTS,
                                       help="Flights per candidate (default: simulation.flights, "
                                            "at most 100)."),
    seed: int | None = typer.Option(None, "--seed", min=0,
                                    help="Seed shared by every candidate."),
    workers: int | None = typer.Option(None, "--workers", min=1, help="Threads of the flight kernel (default: the cores)."),
    kml: pathlib.Path | None = typer.Option(None, "--kml", metavar="OUT.kml",
                                            help="Also write the best zone and the target/zones."),
    body: str | None = typer.Option(None, "--body", metavar="NAME",
                                    help="Score only this body of a multi-stage config (default: "
                                         "the top stage for --target, every body for --keep-in "
                                         "and --avoid)."),
    as_json: bool = typer.Option(False, "--json", help="Print only the result object."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing --kml file."),
) -> None:
    """Rail elevation and azimuth that bring the landing zone to a target, inside a zone or off hazards.

    Example: srtfs optimize configs/example.yaml --target 32.995,-106.960 --elevation 80:90
    """
    from srtfs.analysis import optimize as opt
    from srtfs.config import load_config, parse_option

    given = [v is not None for v in (target, keep_in, avoid)]
    if sum(given) != 1:
        raise InputError("optimize: give exactly one of --target LAT,LON, --keep-in ZONE.kml "
                         "or --avoid HAZARDS.kml")
    elevation_deg = opt.parse_range(elevation, "--elevation", 0.0, 90.0)
    azimuth_deg = opt.parse_range(azimuth, "--azimuth", -360.0, 720.0)
    if elevation_deg[0] <= 0.0:
        raise InputError("--elevation: the rail must point above the horizon (LOW > 0)")
    if azimuth_deg[1] - azimuth_deg[0] > 360.0:
        raise InputError("--azimuth: a range spans at most 360°")
    step_deg = parse_option(azimuth_step, "deg", "--azimuth-step")
    if not step_deg >= 1.0:
        raise InputError(f"--azimuth-step: expected at least 1 deg, got {azimuth_step!r}")
    lat_lon = parse_target(target) if target is not None else None
    cfg = load_config(config)
    _sobol_note(cfg, flights)
    output_file(kml, "--kml", inputs=[config, keep_in, avoid, *input_files(cfg)],
                overwrite=overwrite)
    if lat_lon is not None:
        objective = opt.target_objective(cfg, *lat_lon, body=body)
    else:
        objective = opt.zone_objective(cfg, "keep_in" if keep_in else "avoid", keep_in or avoid, body=body)
    result = opt.optimize(cfg, objective, elevation_deg, azimuth_deg, flights=flights, seed=seed,
                          workers=workers, azimuth_step_deg=step_deg,
                          refine_evaluations=refine)
    if kml is not None:
        from srtfs.render.plan_kml import optimize_kml

        optimize_kml(kml, result, _site(cfg), objective, name=f"{cfg.name} optimize")
    _warn_lost(result)
    beyond = _beyond_reach(result, objective)
    if beyond:
        err_console.print(f"warning: {beyond}", markup=False)
    if as_json:
        _print_json(result)
        return
    show_table(optimize_table(result))
    best = result["best"]
    out_console.print(f"best: elevation {best['launch.elevation']:.2f}°, azimuth "
                      f"{best['launch.azimuth']:.2f}° after {_batches(result['evaluated'])} of "
                      f"{result['flights']} flights; {_verdict(result)}", markup=False)
    refine = result["refine"]
    if refine["limit"] and not refine["converged"] and not beyond:
        out_console.print(f"note: the refinement stopped at its limit of {_batches(refine['limit'])} "
                          f"before settling; --refine {2 * refine['limit']} searches further", markup=False)
    if kml is not None:
        out_console.print(f"wrote {kml}", markup=False)
