"""`srtfs run`: validate, fly the batch, write the store, print a short summary."""

from __future__ import annotations

import contextlib
import signal
import sys
import time
from pathlib import Path

import typer

from srtfs.cli.app import app, err_console, out_console
from srtfs.cli.outputs import output_file
from srtfs.config.models_sim import MAX_FLIGHTS
from srtfs.config.paths import input_files

LINE_EVERY_S = 5.0  # plain progress lines (not a terminal): at most this often ...
LINE_EVERY_FRACTION = 0.1  # ... or whenever another tenth of the batch is done


class _Display:
    """A rich progress bar on a terminal, plain lines otherwise, nothing with --quiet."""

    def __init__(self, total: int, quiet: bool, start_done: int = 0):
        self.quiet, self.total, self.start_done = quiet, total, start_done
        self.tty = sys.stderr.isatty()
        self.bar = None
        self.last_line = time.monotonic()
        self.last_done = start_done
        if not quiet and self.tty:
            from rich.progress import (
                BarColumn,
                MofNCompleteColumn,
                Progress,
                TextColumn,
                TimeRemainingColumn,
            )

            self.bar = Progress(
                TextColumn("flying"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[rate]} flights/s"), TextColumn("ETA"), TimeRemainingColumn(),
                TextColumn("{task.fields[widths]}"), console=err_console, transient=True,
            )
            self.task = self.bar.add_task("run", total=total, completed=start_done, rate="-", widths="")
            self.bar.start()

    def _line_due(self, done: int) -> bool:
        return (
            done == self.total
            or time.monotonic() - self.last_line >= LINE_EVERY_S
            or done - self.last_done >= LINE_EVERY_FRACTION * self.total
        )

    def __call__(self, p) -> None:
        rate = (p.done - self.start_done) / p.elapsed_s if p.elapsed_s > 0 else 0.0
        check = getattr(p, "convergence", None)
        widths = ""
        if check:
            from srtfs.render.sensitivity import widths_text

            widths = "until " + widths_text(check)
        if self.bar is not None:
            self.bar.update(self.task, completed=p.done, rate=f"{rate:,.0f}", widths=widths)
        elif not self.quiet and (self._line_due(p.done) or check):
            self.last_line, self.last_done = time.monotonic(), p.done
            eta = (p.total - p.done) / rate if rate > 0 else float("nan")
            line = f"{p.done}/{p.total} flights, {rate:,.1f} flights/s, ETA {eta:,.0f} s, {p.failed} failed"
            line += f"; {widths}" if widths else ""
            print(line, file=sys.stderr, flush=True)  # one write: safe against a Ctrl-C mid-line

    def close(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _raise_interrupt(signum, frame) -> None:
    from srtfs.montecarlo.stops import stop_requested

    stop_requested.set()  # (the run checks it after every chunk: a swallowed interrupt still stops it)
    raise KeyboardInterrupt


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM (a batch system's stop) saves the store like Ctrl-C does; both also set the
    runner's stop flag."""
    from srtfs.montecarlo.stops import stop_requested

    stop_requested.clear()  # (a stop from now on is this run's)
    try:
        previous = {sig: signal.signal(sig, _raise_interrupt) for sig in (signal.SIGTERM, signal.SIGINT)}
    except ValueError:  # not the main thread
        yield
        return
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        stop_requested.clear()  # (said by now: it does not outlive the command)


@app.command()
def run(
    config: Path = typer.Argument(None, help="The YAML config (not needed with --resume)."),
    out: Path = typer.Option(None, "-o", "--output", "--out", help="The HDF5 store to write (default <name>.h5)."),
    flights: int = typer.Option(None, "--flights", min=1, max=MAX_FLIGHTS, help="Number of flights (default: simulation.flights)."),
    seed: int = typer.Option(None, "--seed", min=0, max=2**63 - 1,
                             help="Random seed, 0 to 2**63-1 (default: simulation.seed)."),
    workers: int = typer.Option(None, "--workers", min=1, help="Threads of the flight kernel (default: the cores)."),
    scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler address, e.g. tcp://host:8786."),
    resume: bool = typer.Option(False, "--resume", help="Complete an interrupted store: fly only its missing flights."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing store."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress and no summary (warnings and notes still show)."),
    until: list[str] = typer.Option(None, "--until", metavar="STAT:TOL",
                                    help="Fly chunks until the 95 % interval half-width of STAT is within TOL "
                                         "(repeatable; e.g. apogee_agl_m.mean:0.5%, cep90:5%, apogee_agl_m.p99:10 m); "
                                         "--flights is the cap."),
    force: bool = typer.Option(False, "--force", help="Fly even when the store or the run may not "
                               "fit on the disk or in memory."),
    as_json: bool = typer.Option(False, "--json", help="End with one JSON object instead of the summary "
                                 "(keys in docs/results.md; also with --quiet)."),
) -> None:
    """Fly a Monte Carlo batch and write the HDF5 store.

    Example: srtfs run configs/example.yaml -o example.h5 --flights 2000 --seed 7

    Example: srtfs run configs/example.yaml --until apogee_agl_m.mean:0.5% --until cep90:5% --flights 50000
    """
    from srtfs.analysis.rocket import flight_warnings
    from srtfs.config import load_config
    from srtfs.config.plausible import step_warnings
    from srtfs.errors import InputError
    from srtfs.montecarlo.arguments import refuse_overwrite_with_resume
    from srtfs.montecarlo.executors import scheduler_address
    from srtfs.runner import run as run_batch
    from srtfs.store import StoreWriter

    refuse_overwrite_with_resume(overwrite, resume)
    criteria = _until(until) if until else None
    scheduler_address(scheduler)
    if resume:
        given = load_config(config) if config is not None else None
        if out is None:
            if given is None:
                raise InputError("--resume needs the store: srtfs run CONFIG -o OUT.h5 --resume")
            out = Path(f"{given.name}.h5")
        with StoreWriter.resume(out, flights=flights, seed=seed, repair_now=False) as w:
            total, start_done = w.flights, w.done_flights
            stored = w.attrs.get("until")
            stored_config = w.attrs.get("config_yaml")
        if given is not None and given.resolved_yaml() != stored_config:
            err_console.print(f"warning: {config} differs from the config {out} was started with; a "
                              "resume flies the stored one (a new run of CONFIG needs --overwrite)", markup=False)
        if stored:  # an interrupted --until run goes on converging on its own criteria
            import json

            if criteria is not None and criteria.specs != json.loads(stored):
                raise InputError(f"{out}: --resume keeps the stored --until {' '.join(json.loads(stored))}")
            criteria = _until(json.loads(stored))
        elif criteria is not None:
            raise InputError(f"{out}: this run was not started with --until; resume it without")
        cfg = None
    else:
        if config is None:
            raise InputError("missing CONFIG: srtfs run CONFIG [-o OUT.h5]")
        cfg = load_config(config)
        for note in cfg.notes:  # (notes and warnings even with --quiet: it silences progress and summary)
            err_console.print(f"note: {note}", markup=False)
        out = out or Path(f"{cfg.name}.h5")
        if out.exists() and config.exists() and out.samefile(config):
            raise InputError(f"-o {out}: is the config itself; choose another name")
        output_file(out, "-o", inputs=input_files(cfg), overwrite=True)  # a motor, aero or weather file
        if out.exists() and not overwrite:  # (the writer's own refusal, before any compile notice)
            raise InputError(f"{out} exists; use --overwrite or --resume")
        total, start_done = flights or cfg.simulation.flights, 0
        if cfg.uncertainty.design == "sobol":
            total = _sobol_flights(cfg, total)
    if not quiet:
        _compile_notice()
    for warning in [*step_warnings(cfg), *flight_warnings(cfg)] if cfg is not None else ():
        err_console.print(f"warning: {warning}", markup=False)  # (a resume: shown at its start)
    from srtfs.montecarlo.stops import signals_deferred, stop_requested
    from srtfs.runner import interrupted_at_the_end

    t0 = time.perf_counter()
    with _sigterm_as_interrupt():
        display = _Display(total, quiet, start_done)
        try:
            path = _resume_safely(resume, out, lambda: run_batch(
                cfg, out, flights=flights, seed=seed, workers=workers, scheduler=scheduler,
                resume=resume, overwrite=overwrite, on_progress=display, until=criteria, force=force))
        except KeyboardInterrupt:  # a stop as the run returned, its store complete: say so
            if _complete(out):
                raise interrupted_at_the_end(total, out) from None
            raise
        finally:
            display.close()
        with signals_deferred(deliver=False):  # a stop while the summary prints: said after it
            try:
                from srtfs.store import open_results

                res = open_results(path)  # (read once: the summary's and the warnings' numbers)
                if as_json or not quiet:
                    _summary(path, time.perf_counter() - t0, start_done, as_json, res)
                _after_the_flights(path, cfg, res)
            except KeyboardInterrupt:  # (one raised all the same)
                stop_requested.set()
        if stop_requested.is_set():
            raise interrupted_at_the_end(total, out)
    _all_failed(path, res)


def _complete(out: Path) -> bool:
    from srtfs.store import open_results

    try:
        return open_results(out).complete
    except Exception:  # noqa: BLE001 - not a readable store: not complete
        return False


def _after_the_flights(path: Path, cfg, res=None) -> None:
    """Warn (with --quiet and --json too) of canopies that opened while their motor burned, of
    an upper motor lit after its body's apogee, of flights that reached the ground burning, and
    of a static margin lost at the Mach flown
    (``res``: the store's ``Results`` when already read)."""
    import numpy as np

    from srtfs.analysis.rocket import mach_margin_warning
    from srtfs.analysis.stats import landed_under_thrust, lit_after_apogee, opened_under_thrust
    from srtfs.store import open_results

    res = res if res is not None else open_results(path)
    cfg = cfg if cfg is not None else res.config  # (a resume: the stored config)
    mach = np.asarray(res.events["max_mach"], dtype=float)[res.ok]  # (the top stage's flights that flew)
    mach = mach[np.isfinite(mach)]
    warning = mach_margin_warning(cfg, float(mach.max())) if cfg is not None and mach.size else None
    if warning:
        err_console.print(f"warning: {warning}", markup=False)
    whose = (lambda name: "the ") if len(res.bodies) == 1 else (lambda name: f"the {name}'s ")
    for name, hit in opened_under_thrust(res).items():
        hit["device"] = _named_devices(cfg, name, hit["device"])
        if hit["burning_at_landing"] == hit["flights"]:
            until = "still burning when it landed"
        else:
            until = f"burnout at {hit['burnout_s']:.2f} s"
        err_console.print(
            f"warning: in {hit['flights']} of {hit['of']} flights {whose(name)}{hit['device']} opened while its "
            f"motor burned (from {hit['earliest_s']:.2f} s; {until}): the thrust then pushes along the "
            "flight path, a rough model of such a flight; a later deployment (its deploy or delay) "
            "avoids it", markup=False)
    for name, hit in lit_after_apogee(res).items():
        err_console.print(
            f"warning: in {hit['flights']} of {hit['of']} flights the {name}'s motor lit after its apogee "
            f"(from {hit['earliest_s']:.2f} s; apogee at {hit['apogee_s']:.2f} s): it fires on the way down; "
            f"a shorter stages.{name}.ignition delay or time, or its max_tilt inhibit, keeps it from lighting "
            "so", markup=False)
    for name, hit in landed_under_thrust(res).items():
        who = "the rocket" if len(res.bodies) == 1 else f"the {name}"
        err_console.print(
            f"warning: in {hit['flights']} of {hit['of']} flights {who} reached the ground with its motor "
            f"still burning (landing by {hit['latest_s']:.2f} s): the flight ends at the ground, its motor's "
            "burn longer than the flight; `srtfs check` shows the burn time and thrust-to-weight ratio",
            markup=False)


def _named_devices(cfg, body: str, slots: str) -> str:
    """'drogue or main' (the store's event slots) as the config names those devices of
    ``body`` (``core.engine.drogue_and_main``: 'booster_chute'), the slots where it cannot."""
    from srtfs.core.engine import drogue_and_main

    if cfg is None:
        return slots
    stage = next((st for st in cfg.stage_list() if st.name == body), None)
    devices = list(stage.recovery if stage is not None and cfg.stages is not None else cfg.recovery)
    if not devices:
        return slots
    index = dict(zip(("drogue", "main"), drogue_and_main(tuple(d.name for d in devices),
                                                          tuple(d.cd_area for d in devices)), strict=True))
    return " or ".join(devices[index[s]].name if index.get(s, -1) >= 0 else s for s in slots.split(" or "))


def _resume_safely(resume: bool, out: Path, fly):
    """A resumed store whose damage shows only while it is written is named, not a crash."""
    from srtfs.errors import SrtfsError, StoreError

    if not resume:
        return fly()
    try:
        return fly()
    except (SrtfsError, KeyboardInterrupt):
        raise
    except Exception as exc:  # noqa: BLE001 - h5py's errors on a damaged file
        raise StoreError(f"damaged store: {out}: cannot be resumed ({type(exc).__name__}: {exc}); "
                         "fly it again with `srtfs run CONFIG -o OUT --overwrite`") from None


def _failed_hints() -> dict[int, str]:
    """What to try when every flight failed, by the most frequent reason (its status code)."""
    from srtfs.core import phases as ph

    inhibited = ("the upper stage's ignition inhibits (stages.*.ignition max_tilt, min_speed, "
                 "min_altitude) held it back; `srtfs check` shows the stack at its ignition")
    return {
        ph.ST_NAN: "a smaller simulation.dt, or simulation.integrator: rkf45-adaptive, may fly them",
        ph.ST_TIMEOUT: "a longer simulation.max_time lets them land (a descent under a large canopy is slow)",
        **dict.fromkeys((ph.ST_INHIBIT_TILT, ph.ST_INHIBIT_SPEED, ph.ST_INHIBIT_ALTITUDE), inhibited),
        ph.ST_IGNITION_FAILED: "stages.*.ignition.failure_probability failed them all",
        ph.ST_NO_SEPARATION: "the separation (stages.*.separation) comes after the stack lands",
    }


def _rail_separation_hint(res, code: int | None) -> str | None:
    """The hint when a stack that never left the rail (or whose upper stage never lit) has its
    bottom stage separate on the rail: the separation's time, not margins or inhibits."""
    from srtfs.core import phases as ph

    if code not in (ph.ST_RAIL, ph.ST_INHIBIT_TILT, ph.ST_INHIBIT_SPEED, ph.ST_INHIBIT_ALTITUDE):
        return None
    cfg = res.config
    if cfg is None or getattr(cfg, "stages", None) is None:
        return None
    from srtfs.analysis.rocket import rocket_summary
    from srtfs.analysis.stack import rail_separation

    stages = cfg.stage_list()
    on_rail = rail_separation(stages[0], rocket_summary(cfg)["stages"][0])
    if on_rail is None:
        return None
    when, exit_s = on_rail
    return (f"stages.{stages[0].name}.separation at {when:g} s comes before the stack leaves the rail "
            f"(at {exit_s:.3g} s): the {stages[1].name} separates on the rail; separate it after the "
            "rail exit (a later separation.time, or trigger: burnout)")


def _all_failed(path: Path, res=None) -> None:
    """Exit 1 (a run that failed) when no flight succeeded (``res``: the store's ``Results`` when
    already read, as the summary read it); the store is kept for inspection."""
    from srtfs.store import open_results

    res = res if res is not None else open_results(path)
    if res.ok.any():
        return
    import numpy as np

    from srtfs.analysis.stats import failure_breakdown, failure_text
    from srtfs.core.phases import ST_NO_APOGEE
    from srtfs.core.records import STATUS_CODES
    from srtfs.errors import RunError

    counts = failure_breakdown(res)
    reasons = failure_text(counts)
    code = {text: c for c, text in STATUS_CODES.items()}.get(next(iter(counts), None))
    hint = _failed_hints().get(code, "see `srtfs check` for the rocket's margins and thrust-to-weight")
    if code == ST_NO_APOGEE and not np.isfinite(np.asarray(res.events["landing_time_s"], float)).any():
        hint = ("they were still climbing when simulation.max_time ended them: a longer max_time lets "
                "them reach apogee and land")
    hint = _rail_separation_hint(res, code) or hint
    raise RunError(f"{path}: every flight failed ({reasons or res.flights}); {hint}")


def _compile_notice() -> None:
    """Say so when this run compiles the flight engine (the first run on a machine, or after an
    upgrade); later runs load it from the cache (docs/performance.md)."""
    from srtfs.core import engine

    if engine.needs_compiling():
        err_console.print("compiling the flight engine (first run only; a minute or two)", markup=False)


def _sobol_flights(cfg, asked: int) -> int:
    """A Sobol design flies N·(D+2) flights: say when that rounds the asked number up (a note:
    with --quiet too)."""
    from srtfs.montecarlo import design

    inputs = design.inputs(cfg)
    n = design.base_samples(asked, len(inputs))
    total = n * (len(inputs) + 2)
    if total != asked:
        err_console.print(f"note: a Sobol design over {len(inputs)} inputs ({', '.join(inputs)}) flies "
                          f"N·(D+2) = {n}·{len(inputs) + 2} = {total} flights (asked {asked})", markup=False)
    return total


def _until(specs):
    from srtfs.analysis.convergence import Until

    return Until(list(specs))


def run_report(path: Path, elapsed_s: float, start_done: int = 0, res=None) -> tuple[dict, dict, dict | None]:
    """What a run ends with (``--json``; the summary lines print the same numbers): the store,
    the flights (those this process flew: a resume's), failures by reason, the apogee's
    statistics, the mean landing point and CEP50/90 of the top stage, the --until criteria;
    with the event statistics and the landing zone they came from (``res``: the store's
    ``Results`` when already read)."""
    from srtfs.analysis.cep import landing_zone
    from srtfs.analysis.stats import event_statistics, failure_breakdown
    from srtfs.store import open_results

    res = res if res is not None else open_results(path)
    stats = event_statistics(res)
    zone = landing_zone(res, (50, 90)) if res.ok.any() else None
    flown = stats["flights"] - start_done
    report = {"output": str(path), "flights": stats["flights"], "flown": flown,
              "succeeded": stats["succeeded"], "failed": stats["failed"], "failures": failure_breakdown(res),
              "elapsed_s": elapsed_s, "flights_per_s": flown / max(elapsed_s, 1e-9),
              "apogee_agl_m": stats["events"].get("apogee_agl_m"),
              "mean_landing": zone["mean_landing"] if zone else None, "cep_m": zone["cep_m"] if zone else None}
    if len(res.bodies) > 1:  # whose figures (the top stage's), as stats and cep say
        report["body"] = res.bodies[0]
    if res.convergence:
        import json

        conv = dict(res.convergence)
        if isinstance(conv.get("until"), str):  # (the store keeps the criteria as a JSON list)
            conv["until"] = json.loads(conv["until"])
        report["convergence"] = conv
    return report, stats, zone


def _summary(path: Path, elapsed_s: float, start_done: int, as_json: bool, res) -> None:
    """The run's closing lines (or its --json object) from ``res``, the store's ``Results``."""
    from srtfs.render.tables import run_summary_line

    report, stats, zone = run_report(path, elapsed_s, start_done, res)
    if as_json:
        from srtfs.cli.outputs import print_json

        print_json(report)
        return
    out_console.print(run_summary_line(path, stats, zone, elapsed_s, report["flown"]), markup=False)
    if "body" in report:
        others = ", ".join(n for n in res.bodies if n != report["body"])
        out_console.print(f"(apogee, landing and failures of the top stage, {report['body']}; "
                          f"`srtfs stats --body NAME` for the others{': ' + others if others else ''})",
                          markup=False)
    if report.get("convergence"):
        from srtfs.render.sensitivity import convergence_line

        out_console.print(convergence_line(report["convergence"]), markup=False)
