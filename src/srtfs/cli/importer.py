"""`srtfs import DESIGN.ork`: an OpenRocket design → a config, its motor and drag files, notes."""

from __future__ import annotations

from pathlib import Path

import typer

from srtfs.cli.app import app, out_console


@app.command("import")
def import_design(
    design: Path = typer.Argument(
        ..., metavar="DESIGN.ork", help="The OpenRocket design file.", show_default=False
    ),
    simulation: str = typer.Option(
        None, "--simulation", help="Stored simulation whose conditions and motor configuration "
        "to use (default: the first)."
    ),
    motors: Path = typer.Option(
        None, "--motors", help="Folder of .eng/.rse files to find the motor in (by designation)."
    ),
    out: Path = typer.Option(
        Path("."), "-o", "--output", help="Folder to write the config and its files into."
    ),
    drag_from_simulation: bool = typer.Option(
        False, "--drag-from-simulation",
        help="Take OpenRocket's own CD against Mach from the stored simulation instead of "
        "the drag build-up.",
    ),
    overwrite: bool = typer.Option(
        False, "--overwrite", help="Replace files of the -o folder the import would change."
    ),
    as_json: bool = typer.Option(False, "--json", help="Print only one JSON object (keys in docs/import.md)."),
) -> None:
    """Import an OpenRocket design: write a ready config, its motor and drag files and
    IMPORT_NOTES.md listing every approximation; `srtfs check` and `srtfs run` take it as is.

    The motor is looked for in --motors (by designation); otherwise it is rebuilt from the
    stored simulation's Thrust series. A multi-stage design becomes a `stages:` config (one
    entry per stage, bottom first).

    Example: srtfs import rocket.ork -o rocket/ && srtfs check rocket/<name>.yaml (the name it prints)
    """
    from srtfs.importer import import_ork

    result = import_ork(design, out, simulation=simulation, motors_dir=motors,
                        drag_from_simulation=drag_from_simulation, overwrite=overwrite)
    written = [p for p in result.files if p not in result.unchanged]
    if as_json:
        from srtfs.cli.outputs import print_json

        print_json({"config": result.config_path, "notes_file": result.notes_path, "written": written,
                    "unchanged": result.unchanged, "liftoff_mass_kg": result.liftoff_mass_kg,
                    "liftoff_cg_m": result.liftoff_cg_m, "stages": [s.name for s in result.config.stage_list()],
                    "notes": result.notes, "openrocket": result.openrocket})
        return
    if written:
        out_console.print(f"wrote {', '.join(str(p) for p in written)}", markup=False)
    if result.unchanged:
        out_console.print(f"unchanged (already the same): {', '.join(str(p) for p in result.unchanged)}",
                          markup=False)
    out_console.print(
        f"liftoff mass {result.liftoff_mass_kg:.4g} kg, CG {result.liftoff_cg_m:.4g} m from the "
        f"nose tip; {len(result.notes)} notes in {result.notes_path.name}", markup=False
    )
    if "maxaltitude" in result.openrocket:
        out_console.print(f"OpenRocket's apogee: {result.openrocket['maxaltitude']:g} m",
                          markup=False)
    out_console.print(f"next: srtfs check {result.config_path}", markup=False)


__all__ = ["import_design"]
