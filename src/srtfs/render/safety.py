"""rich table of the range-safety report (`srtfs safety`): formatting only."""

from __future__ import annotations

from rich.console import Group
from rich.text import Text

from srtfs.render import FEW_MARK, few_landings, few_landings_note
from srtfs.render.tables import M_PER_FT, _table, fmt


def _length(value_m) -> str:
    if value_m is None:
        return "—"
    return f"{fmt(value_m, 0)} m ({fmt(value_m / M_PER_FT, 0)} ft)"


def safety_table(report: dict, path) -> Group:
    """One column per body: the regulatory figures, then the outcome counts. The 3σ ellipse of a
    body of 1 or 2 landings (none, or a line) is no impact area: marked, and a note names it."""
    bodies = report["bodies"]
    table = _table(f"range safety: {path}")
    table.add_column("")
    for name in bodies:
        table.add_column(name, justify="right")
    rows = [
        ("flights / landings", lambda b: f"{b['flights']} / {b['landings']}"),
        ("apogee AGL, 99th percentile", lambda b: _length(b["apogee_agl_m_p99"])),
        ("quarter-altitude radius [101.25(g)]", lambda b: _length(b["quarter_altitude_radius_m"])),
        ("3σ ellipse semi-axes [101.29(b)(7)]", lambda b: FEW_MARK if few_landings(b["landings"]) else (
            f"{fmt(b['ellipse_3sigma']['semi_major_m'], 0)} × "
            f"{fmt(b['ellipse_3sigma']['semi_minor_m'], 0)} m")),
        ("3σ ellipse bearing", lambda b: FEW_MARK if few_landings(b["landings"]) else
         f"{fmt(b['ellipse_3sigma']['orientation_deg'], 0)}°"),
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
    note = few_landings_note("a 3σ ellipse of fewer than {n} landings is no impact area",
                             "one landing has none, two a line without width",
                             [(name, b["landings"]) for name, b in bodies.items() if few_landings(b["landings"])])
    if note:
        parts.append(Text(note))
    if "keep_in" in report:
        parts.append(Text(f"keep-in zone: {report['keep_in']}"))
    parts.append(Text("radius = max(¼ × 99th-percentile apogee, 1,500 ft), 14 CFR 101.25(g); "
                      "impact area within 3σ, 14 CFR 101.29(b)(7); every flight counts, "
                      "failures included"))
    return Group(*parts)
