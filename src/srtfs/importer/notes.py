"""IMPORT_NOTES.md: what was read, what was approximated, what OpenRocket predicted."""

from __future__ import annotations

READ = (
    "nose cones, transitions, body tubes, trapezoidal/elliptical/free-form fin sets, inner "
    "tubes, couplers, centering rings, bulkheads, engine blocks, launch lugs, rail buttons, "
    "mass components, shock cords, parachutes, streamers; materials, finishes, mass and CG "
    "overrides; the motor configuration, ejection delay and the chosen simulation's conditions"
)


def notes_markdown(design, sim, stage_props, liftoff, dry, notes, config_name,
                   stage_lines: list[str] | None = None) -> str:
    """The notes; ``dry`` None for a multi-stage design, whose ``stage_lines`` table each
    stage of the config."""
    lines = [
        f"# Import notes: {design.name}",
        "",
        f"From `{design.path.split('/')[-1]}` ({design.creator}) by `srtfs import`; the config "
        f"is `{config_name}`."
        + (f" Conditions, motor configuration and comparison figures: simulation '{sim.name}'."
           if sim is not None else " The design holds no stored simulation."),
        "",
        "## Mass model (OpenRocket's rules, component by component)",
        "",
        "| stage | structure mass | CG from the nose tip | pitch inertia about its CG |",
        "|---|---|---|---|",
    ]
    for tree_props, stage in zip(stage_props, design.stages, strict=False):
        lines.append(f"| {stage.name} | {tree_props.mass_kg:.5g} kg | {tree_props.cg_m:.4g} m | "
                     f"{tree_props.pitch_inertia_kgm2:.4g} kg m² |")
    lines.append("")
    if dry is not None:
        lines.append(f"Dry (structure + motor casing): {dry.mass_kg:.5g} kg, CG {dry.cg_m:.4g} m, "
                     f"pitch inertia {dry.pitch_inertia_kgm2:.4g} kg m². Liftoff: "
                     f"{liftoff.mass_kg:.5g} kg, CG {liftoff.cg_m:.4g} m.")
    else:
        lines.append(f"The whole vehicle at liftoff (every stage, its motor loaded): "
                     f"{liftoff.mass_kg:.5g} kg, CG {liftoff.cg_m:.4g} m from the top nose tip.")
    if sim is not None and "Mass" in sim.series and len(sim.series["Mass"]):
        m0, cg0 = sim.series["Mass"][0], sim.series.get("CG location", [float("nan")])[0]
        lines.append(f"OpenRocket at t = 0: {m0:.4g} kg, CG {cg0:.4g} m (stored to three "
                     "significant figures).")
    if sim is not None and sim.summary:
        s = sim.summary
        lines += ["", "## OpenRocket's own prediction (for comparison)", ""]
        for key, label, unit in (("maxaltitude", "apogee", "m"), ("timetoapogee", "time to apogee", "s"),
                                 ("maxvelocity", "max speed", "m/s"), ("maxmach", "max Mach", ""),
                                 ("launchrodvelocity", "rod exit speed", "m/s"),
                                 ("groundhitvelocity", "landing speed", "m/s")):
            if key in s:
                lines.append(f"- {label}: {s[key]:g} {unit}".rstrip())
    lines += stage_lines or []
    lines += ["", "## Approximations and choices", ""]
    lines += [f"- {note}" for note in notes] or ["- none"]
    count = len(stage_props)
    lines += [
        "",
        "## Read",
        "",
        f"{READ}. Components in this design: "
        + ", ".join(sorted({n.kind for stage in design.stages for n in _walk_parts(stage)}))
        + f" ({count} stage(s)).",
        "",
    ]
    return "\n".join(lines)


def _walk_parts(part):
    yield part
    for child in part.children:
        yield from _walk_parts(child)


__all__ = ["notes_markdown"]
