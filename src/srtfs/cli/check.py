"""`srtfs check CONFIG`: validate the config and its files, print the resolved rocket."""

from __future__ import annotations

import math
from pathlib import Path

import typer
from rich.table import Table

from srtfs.cli.app import app, err_console, show_table
from srtfs.cli.outputs import print_json


def _fmt(value: float, digits: int = 3) -> str:
    return (
        "—"
        if value is None or (isinstance(value, float) and math.isnan(value))
        else f"{value:.{digits}g}"
    )


def _short_sources(text: str) -> str:
    """File names instead of absolute paths in the aerodynamics source text."""
    return "; ".join(Path(p).name if Path(p).is_absolute() else p for p in text.split("; "))


def _rows(s: dict) -> list[tuple[str, str]]:
    m = s["motor"]
    rows = [
        ("liftoff / burnout mass", f"{s['liftoff_mass_kg']:.3f} / {s['burnout_mass_kg']:.3f} kg"),
        ("propellant mass", f"{s['propellant_mass_kg']:.3f} kg"),
        (
            "CG at liftoff / burnout",
            f"{s['cg_liftoff_m']:.3f} / {s['cg_burnout_m']:.3f} m from the nose tip",
        ),
        (f"CP at Mach {s['check_mach']:g}", f"{s['cp_m']:.3f} m from the nose tip"),
        (
            "static margin liftoff / burnout",
            f"{s['static_margin_liftoff_cal']:.2f} / {s['static_margin_burnout_cal']:.2f} cal",
        ),
        ("aerodynamics", _short_sources(s["aerodynamics_source"])),
        ("motor", f"{m['designation']} {m['manufacturer']}".strip() + f" ({m['type']})"),
        ("total impulse", f"{m['total_impulse_ns']:.0f} N s, class {m['impulse_class_label']}"),
        ("burn time", f"{m['burn_time_s']:.2f} s"),
        ("average / max thrust", f"{m['average_thrust_n']:.0f} / {m['max_thrust_n']:.0f} N"),
        (
            "thrust-to-weight max / average",
            f"{s['thrust_to_weight_max']:.1f} / {s['thrust_to_weight_average']:.1f}",
        ),
        (
            "rail exit speed (no drag)",
            f"{_fmt(s['rail_exit_speed_mps'])} m/s after {_fmt(s['rail_exit_time_s'])} s "
            f"on {s['rail_length_m']:.2f} m",
        ),
    ]
    for st in s.get("stages", []):
        rows.append((
            f"stage {st['name']}",
            f"{st['dry_mass_kg']:.3f} kg dry + {st['propellant_mass_kg']:.3f} kg propellant, "
            f"{st['motor']['designation']} class {st['motor']['impulse_class_label']}, "
            f"margin {st['static_margin_ignition_cal']:.2f} cal at ignition",
        ))
    for path, d in s.get("uncertainty", {}).get("dispersions", {}).items():
        rows.append((f"dispersion {path}", _spec_text(d)))
    for path, d in s.get("uncertainty", {}).get("noise", {}).items():
        rows.append((f"noise {path}", _spec_text(d)))
    for d in s["recovery"]:
        rows.append(
            (
                f"recovery {d['name']}" + (f" ({d['stage']})" if "stage" in d else ""),
                f"Cd·A {d['cd_area_m2']:.3g} m², {d['deploy']}, "
                f"descent {d['descent_rate_sea_level_mps']:.1f} m/s at sea level",
            )
        )
    return rows


def _spec_text(d: dict) -> str:
    """'normal: σ 0.25 kg about the nominal 42 kg' from an ``uncertainty_summary`` entry."""
    unit = f" {d['unit']}" if d["unit"] else ""
    names = {"mean": "mean", "low": "low", "mode": "mode", "high": "high", "sigma": "σ", "half_width": "±"}
    per = "/√s" if d.get("process") == "wiener" else ""  # a walk's σ is per square root of a second
    parts = [f"{names[k]} {d[k]:.4g}{unit}{per if k == 'sigma' else ''}" for k in names if d.get(k) is not None]
    if d.get("values") is not None:
        parts.append("values " + ", ".join(f"{v:.4g}" for v in d["values"]) + unit)
    text = f"{d.get('distribution') or d.get('process')}: " + ", ".join(parts)
    centred = d.get("distribution") is not None and d.get("mean") is None and d.get("low") is None
    if centred and d.get("values") is None and d.get("nominal") is not None:
        text += f" about the nominal {d['nominal']:.4g}{unit}"
    return text


def uncertainty_summary(cfg) -> dict:
    """Every dispersion and noise as resolved (SI values, the unit, the nominal it is about)."""
    from srtfs.config import quantity_unit
    from srtfs.config.paths import nominal as nominal_of

    def entry(spec, path, fields) -> dict:
        nominal = nominal_of(cfg, path)
        out = {k: getattr(spec, k) for k in fields if getattr(spec, k) is not None}
        return {**out, "unit": quantity_unit(path) if quantity_unit(path) != "1" else "",
                "nominal": float(nominal) if isinstance(nominal, int | float) else None}

    unc = cfg.uncertainty
    return {"design": unc.design,
            "dispersions": {p: {"distribution": d.distribution,
                                **entry(d, p, ("mean", "sigma", "low", "high", "half_width", "mode", "values"))}
                            for p, d in unc.dispersions.items()},
            "noise": {p: {"process": n.process, **entry(n, p, ("sigma", "half_width"))}
                      for p, n in unc.noise.items()}}


@app.command()
def check(
    config: Path = typer.Argument(
        ..., metavar="CONFIG", help="The YAML config file.", show_default=False
    ),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as one JSON object."),
) -> None:
    """Validate a config and every file it names; print the resolved rocket without flying it.

    Prints masses, CG, CP and static margin at Mach 0.3, the motor's impulse class,
    thrust-to-weight and a rail exit speed estimate, and warns about unusual values.

    Example: srtfs check configs/example.yaml
    """
    from srtfs.analysis.rocket import rocket_summary
    from srtfs.config import load_config
    from srtfs.config.plausible import step_warnings
    from srtfs.flight import check_dispersible

    cfg = load_config(config)
    check_dispersible(cfg, cfg.uncertainty.dispersions)  # as `srtfs run` refuses them
    summary = rocket_summary(cfg)
    summary["uncertainty"] = uncertainty_summary(cfg)
    summary["notes"] = cfg.notes  # (keys read but unused, dispersions that change no flight)
    summary["warnings"] = [*summary["warnings"], *step_warnings(cfg)]
    if json_out:
        print_json(summary)
    else:
        table = Table(title=f"{summary['name']}: {config}", show_header=False, title_justify="left")
        table.add_column("quantity", style="bold")
        table.add_column("value")
        for label, value in _rows(summary):
            table.add_row(label, value)
        show_table(table)
    for warning in summary["warnings"]:
        err_console.print(f"warning: {warning}", style="yellow", markup=False)
    for note in cfg.notes:
        err_console.print(f"note: {note}", markup=False)
