"""`srtfs weather FILE`: the wind and temperature profile of a sounding or forecast file."""

from __future__ import annotations

import pathlib

import typer

from srtfs.cli.app import app, out_console, show_table
from srtfs.cli.outputs import output_file, print_json
from srtfs.errors import InputError


def _site(text: str | None) -> tuple[float | None, float | None]:
    if text is None:
        return None, None
    from srtfs.analysis.safety import lat_lon_text

    try:
        lat, lon = lat_lon_text(text, "--at")  # each may carry an angle's units ("40 deg")
    except ValueError:
        raise InputError(f"--at: expected LAT,LON in degrees (e.g. 32.99,-106.97), got {text!r}") from None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 360.0):  # (it had read "outside the grid")
        raise InputError(f"--at: a latitude lies within -90..90 deg and a longitude within -180..360 deg, "
                         f"got {text!r}")
    return lat, lon


def _from_config(path: pathlib.Path):
    """(file, time, member, lat, lon) of a config's atmosphere section."""
    from srtfs.config import load_config

    cfg = load_config(path)
    atm = cfg.atmosphere
    file = atm.file or atm.sounding
    if file is None:
        raise InputError(f"{path}: the config flies the standard atmosphere (no weather file)")
    time = atm.time[0] if isinstance(atm.time, list) else atm.time
    member = 0 if atm.member == "all" else int(atm.member)
    return pathlib.Path(file), time, member, cfg.site.latitude, cfg.site.longitude


@app.command()
def weather(
    file: pathlib.Path = typer.Argument(..., metavar="FILE", show_default=False,
                                        help="A sounding (UWyo text, CSV), a forecast (Open-Meteo "
                                             "JSON, ERA5/GFS netCDF) or a config naming one."),
    time: str | None = typer.Option(None, "--time", metavar="T",
                                    help="UTC time for a forecast, e.g. 2026-06-20T14:00Z "
                                         "(default: the config's, else the file's first hour)."),
    member: int | None = typer.Option(None, "--member", metavar="N",
                                      help="Ensemble member shown in full (0 = control)."),
    at: str | None = typer.Option(None, "--at", metavar="LAT,LON",
                                  help="Site for a gridded netCDF forecast (a config gives its own)."),
    out: pathlib.Path | None = typer.Option(None, "-o", "--output", metavar="PNG",
                                            help="Write the figure: speed, direction, temperature, hodograph."),
    overwrite: bool = typer.Option(False, "--overwrite", help="Replace an existing figure (-o)."),
    as_json: bool = typer.Option(False, "--json", help="Print only one JSON object."),
) -> None:
    """The wind and temperature profile a sounding or forecast file gives, ensemble spread included.

    Example: srtfs weather forecast.json --time 2026-06-20T14:00Z -o forecast.png
    """
    from srtfs.analysis.weather import weather_report

    lat, lon = _site(at)
    config_time, config_member = None, 0
    given = file
    if file.suffix.lower() in (".yaml", ".yml"):
        file, config_time, config_member, lat0, lon0 = _from_config(file)
        lat, lon = (lat0, lon0) if lat is None else (lat, lon)
    output_file(out, "-o", inputs=[given, file], overwrite=overwrite)  # before the report: nothing is lost
    from srtfs.formats.forecast import is_forecast_file

    if file.is_file() and not is_forecast_file(file):  # a sounding: one profile, at no time, of no member
        extra = [opt for opt, value in (("--time", time), ("--member", member), ("--at", at))
                 if value is not None]
        if extra:
            raise InputError(f"{' and '.join(extra)}: {file} is a sounding, one profile; those options "
                             "choose within a forecast")
    if time is not None:
        from srtfs.formats.forecast import utc_time

        try:
            utc_time(time)
        except ValueError as exc:  # a time that does not parse
            raise InputError(f"--time: {exc}") from None
    try:
        report = weather_report(file, time or config_time,
                                config_member if member is None else member, lat, lon)
    except ValueError as exc:  # (the readers name their files; anything else is the file's too)
        raise InputError(f"{file}: {exc}") from None
    if out is not None:
        from srtfs.render.weather import weather_figure

        weather_figure(report, out)
    if as_json:
        print_json(report)
        return
    from srtfs.render.weather import weather_table

    show_table(weather_table(report))
    if out is not None:
        out_console.print(f"wrote {out}")
