"""rich table of the range-safety report (`srtfs safety`): formatting only."""

from __future__ import annotations

from rich.console import Group
from rich.text import Text

from srtfs.render.tables import M_PER_FT, _table, fmt


def _length(value_m) -> str:
    if value_m is None:
        return "—"
    return f"{fmt(value_m, 0)} m ({fmt(value_m / M_PER_FT, 0)} ft)"


def safety_table(report: dict, path) -> Group:
    """One column per body: the regulatory figures, then the outcome counts."""
    bodies = report["bodies"]
    table = _table(f"range safety: {path}")
    table.add_column("")
    for name in bodies:
        table.add_column(name, justify="right")
    rows = [
        ("flights / landings", lambda b: f"{b['flights']} / {b['landings']}"),
        ("apogee AGL, 99th percentile", lambda b: _length(b["apogee_agl_m_p99"])),
        ("quarter-altitude radius [101.25(g)]", lambda b: _length(b["quarter_altitude_radius_m"])),
        ("3σ ellipse semi-axes [101.29(b)(7)]", lambda b: (
            f"{fmt(b['ellipse_3sigma']['semi_major_m'], 0)} × "
            f"{fmt(b['ellipse_3sigma']['semi_minor_m'], 0)} m")),
        ("3σ ellipse bearing", lambda b: f"{fmt(b['ellipse_3sigma']['orientation_deg'], 0)}°"),
        ("3σ ellipse centre E / N", lambda b: (
            f"{fmt(b['ellipse_3sigma']['center_east_m'], 0)} / "
            f"{fmt(b['ellipse_3sigma']['center_north_m'], 0)} m")),
        ("largest landing distance", lambda b: _length(b["max_landing_distance_m"])),
    ]
    if "keep_in" in report:
        rows.append(("outside the keep-in zone", lambda b: (
            "—" if b["outside_keep_in"] is None else f"{100 * b['outside_keep_in']:.2f} %")))
    for label, cell in rows:
        table.add_row(label, *(cell(b) for b in bodies.values()))
    names = []
    for body in bodies.values():
        names += [n for n in body["outcomes"] if n not in names]
    for name in names:
        table.add_row(f"outcome: {name}", *(fmt(b["outcomes"].get(name, 0)) for b in bodies.values()))
    parts = [table]
    if "keep_in" in report:
        parts.append(Text(f"keep-in zone: {report['keep_in']}"))
    parts.append(Text("radius = max(¼ × 99th-percentile apogee, 1,500 ft), 14 CFR 101.25(g); "
                      "impact area within 3σ, 14 CFR 101.29(b)(7); every flight counts, "
                      "failures included"))
    return Group(*parts)
