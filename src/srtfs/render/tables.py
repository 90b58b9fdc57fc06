"""rich tables of the analysis results (stats, CEP, history, compare): formatting only."""

from __future__ import annotations

import math

import numpy as np
from rich import box
from rich.console import Group
from rich.table import Table
from rich.text import Text

from srtfs.render import landings_text, offset_text, unsigned_zero, zone_note

M_PER_FT = 0.3048  # international foot, exact (1959 international yard and pound agreement)
HISTORY_ROWS = 25  # rows of a subsampled history table

EVENT_LABELS: dict[str, tuple[str, str]] = {  # name -> (label, unit)
    "apogee_agl_m": ("apogee AGL", "m"),
    "apogee_time_s": ("time to apogee", "s"),
    "max_speed_mps": ("max speed", "m/s"),
    "max_mach": ("max Mach", ""),
    "max_acceleration_mps2": ("max accel.", "m/s²"),
    "rail_exit_speed_mps": ("rail exit speed", "m/s"),
    "burnout_time_s": ("burnout time", "s"),
    "landing_time_s": ("landing time", "s"),
    "landing_distance_m": ("landing distance", "m"),
    "altitude_agl_m": ("altitude AGL", "m"),
    "max_dynamic_pressure_pa": ("max q", "Pa"),
}
_SUFFIX_UNITS = (("_mps2", "m/s²"), ("_mps", "m/s"), ("_deg", "°"), ("_pa", "Pa"), ("_m", "m"),
                 ("_s", "s"), ("_n", "N"), ("_kg", "kg"))


GEODETIC = ("_latitude_deg", "_longitude_deg")  # coordinates: 6 decimals (0.1 m), own table
BIG = 1e5  # numbers this large are shown without decimals: a column stays 8 characters wide


def geodetic(name: str) -> bool:
    return name.endswith(GEODETIC)


def digits(name: str, unit: str, values) -> int:
    """Decimals of a row: 6 for a latitude or longitude, 3 for a number without unit, 1
    otherwise, and none once the row holds a number of ``BIG`` or more (``max q 177918``)."""
    if geodetic(name):
        return 6
    finite = [abs(float(v)) for v in values if v is not None and math.isfinite(float(v))]
    if finite and max(finite) >= BIG:
        return 0
    return 3 if unit == "" else 1


def _unit(name: str) -> str:
    return next((u for suffix, u in _SUFFIX_UNITS if name.endswith(suffix)), "")


def _label(name: str) -> tuple[str, str]:
    if name in EVENT_LABELS:
        return EVENT_LABELS[name]
    unit = _unit(name)
    suffix = next((s for s, u in _SUFFIX_UNITS if u == unit and name.endswith(s)), "")
    return name[: len(name) - len(suffix)].replace("_", " "), unit


def fmt(value, digits: int = 1) -> str:
    """A number for a table: fixed digits, '—' for NaN/None."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return f"{value:d}"
    return unsigned_zero(f"{float(value):.{digits}f}")  # no "-0.0"


def _table(title: str) -> Table:
    return Table(title=Text(title), title_justify="left", box=box.SIMPLE_HEAD, pad_edge=False,
                 collapse_padding=True)


def apogee_line(stats: dict) -> Text:
    """'apogee 2675.2 m ± 96.0 m (2σ) = 8777 ft ± 315 ft'."""
    a = stats["events"].get("apogee_agl_m")
    if not a or not a["count"]:
        return Text("apogee: no successful flight")
    two_sigma = 2 * a["std"] if math.isfinite(a["std"]) else float("nan")
    return Text.assemble(
        ("apogee ", "bold"), (f"{fmt(a['mean'])} m ± {fmt(two_sigma)} m (2σ)", "bold cyan"),
        f"  =  {fmt(a['mean'] / M_PER_FT, 0)} ft ± {fmt(two_sigma / M_PER_FT, 0)} ft",
    )


def _with_unit(label: str, unit: str) -> str:
    return f"{label} ({unit})" if unit else label


STATS_KEYS = ("mean", "std", "min", "p2_5", "p97_5", "max")
STATS_HEADS = ("mean", "std", "min", "2.5 %", "97.5 %", "max")  # the median is in --json


def label_column(table: Table, head: str = "event") -> None:
    """The row labels: folded onto more lines when the numbers need the width (never cut)."""
    table.add_column(head, overflow="fold")


def stats_table(stats: dict, failures: dict[str, int] | None = None) -> Group:
    """Counts, the apogee 'mean ± 2σ' line, a table of every event's statistics and the
    landing point's latitude and longitude (degrees, 6 decimals) in a table of their own."""
    counts = f"{stats['flights']} flights: {stats['succeeded']} succeeded, {stats['failed']} failed"
    if stats.get("not_flown"):
        counts += f", {stats['not_flown']} not flown yet (incomplete store)"
    parts: list = [Text(counts)]
    for reason, n in (failures or {}).items():
        parts.append(Text(f"  {n} × {reason}", style="yellow"))
    parts.append(apogee_line(stats))
    table = _table("Event statistics over the successful flights")
    label_column(table)
    for col in STATS_HEADS:
        table.add_column(col, justify="right", no_wrap=True)
    coordinates = {}
    for name, s in stats["events"].items():
        if geodetic(name):
            coordinates[name] = s
            continue
        label, unit = _label(name)
        n = digits(name, unit, (s[k] for k in STATS_KEYS))
        table.add_row(Text(_with_unit(label, unit)), *(fmt(s[k], n) for k in STATS_KEYS))
    parts.append(table)
    if coordinates:
        parts.append(coordinates_table(coordinates))
    return Group(*parts)


CI_KEYS = ("mean", "std", "p2_5", "p50", "p97_5")
CI_HEADS = ("mean", "std", "2.5 %", "50 %", "97.5 %")


def ci_pairs(s: dict) -> list:
    """The (low, high) intervals of an event's ``ci`` entry, in ``CI_KEYS`` order."""
    ci = s.get("ci", {})
    return [tuple(ci.get(k) or (None, None)) for k in CI_KEYS]


def coordinates_table(events: dict, ci: bool = False) -> Table:
    """Latitudes and longitudes (one column each), the statistics as rows: six decimals
    (0.11 m of latitude) do not fit beside each other in 80 columns. With ``ci``, their
    confidence intervals instead, the low end above the high end."""
    title = "Landing point over the successful flights (degrees)"
    if ci:
        level = next((s["ci"]["level"] for s in events.values() if "ci" in s), 0.95)
        title = f"{100 * level:g} % confidence intervals of the landing point (degrees)"
    table = _table(title)
    table.add_column("", no_wrap=True)
    if ci:
        table.add_column("", no_wrap=True)
    for name in events:
        table.add_column(_label(name)[0], justify="right", no_wrap=True)
    if ci:
        pairs = {name: ci_pairs(s) for name, s in events.items()}
        for i, head in enumerate(CI_HEADS):
            table.add_row(head, "low\nhigh", *(f"{fmt(p[i][0], 6)}\n{fmt(p[i][1], 6)}"
                                               for p in pairs.values()))
        return table
    for key, head in zip(STATS_KEYS, STATS_HEADS, strict=True):
        table.add_row(head, *(fmt(s[key], 6) for s in events.values()))
    return table


def cep_table(zone: dict) -> Group:
    """Mean landing point, CEP radii and dispersion ellipses; a line on what a map leaves out
    (a zone of too few landings, rings of 0 m: ``render.zone_note``)."""
    m = zone["mean_landing"]
    head = Text(
        f"{landings_text(zone['flights'])}; mean landing point {offset_text(m['east_m'], m['north_m'])} "
        f"({m.get('latitude_deg', float('nan')):.6f}, {m.get('longitude_deg', float('nan')):.6f})"
    )
    rings = _table("CEP about the mean landing point")
    for col in ("level", "radius (m)", "radius (ft)"):
        rings.add_column(col, justify="right")
    for level, r in zone["cep_m"].items():
        rings.add_row(f"CEP{level}", fmt(r), fmt(r / M_PER_FT, 0))
    ell = _table("Dispersion ellipses")
    for col in ("σ", "contains", "semi-major (m)", "semi-minor (m)", "major-axis bearing"):
        ell.add_column(col, justify="right")
    for e in zone.get("ellipses", []):
        ell.add_row(f"{e['sigma']:g}", f"{100 * e['probability']:.2f} %", fmt(e["semi_major_m"]),
                    fmt(e["semi_minor_m"]), f"{fmt(e['orientation_deg'])}°")
    parts = [head, rings, ell]
    d = zone.get("landing_distance_m")
    if d:
        parts.append(Text(f"distance from the pad: mean {fmt(d['mean'])} m, "
                          f"std {fmt(d['std'])} m, max {fmt(d['max'])} m"))
    note = zone_note(zone)
    if note:
        parts.append(Text(note))
    return Group(*parts)


def history_table(envelope: dict, var: str, rows: int = HISTORY_ROWS) -> Table:
    """A subsampled table of a history envelope (about ``rows`` evenly spaced times)."""
    t = np.asarray(envelope["time_s"])
    count = np.asarray(envelope.get("count", np.ones(t.size, int)))
    flying = np.flatnonzero(count > 0)
    pick = (np.unique(np.linspace(flying[0], flying[-1], min(rows, flying.size)).round()
                      .astype(int)) if flying.size else np.array([], dtype=int))
    label, unit = _label(var)
    digits = 3 if unit == "" else 1
    table = _table(f"{_with_unit(label, unit)} over time, every flight still flying "
                   f"({pick.size} of {t.size} samples)")
    for col in ("time (s)", "mean", "std", "min", "max", "flying"):
        table.add_column(col, justify="right")
    for i in pick.tolist():
        table.add_row(fmt(t[i], 2), *(fmt(envelope[k][i], digits) for k in
                                      ("mean", "std", "min", "max")), fmt(int(count[i])))
    return table


def compare_table(result: dict) -> Group:
    """Measured against predicted (apogee, and for a log its apogee time and RMS)."""
    table = _table("Measured flight against the prediction")
    table.add_column("quantity", no_wrap=True)
    for col in ("measured", "predicted ± 2σ", "2.5–97.5 %", "pctl", "in 2σ"):
        table.add_column(col, justify="right", no_wrap=True)

    def row(label: str, r: dict, factor: float = 1.0) -> None:
        p = r["predicted"]
        n = digits("", "m", (r["measured"] / factor, p["p2_5"] / factor, p["p97_5"] / factor))
        table.add_row(label, fmt(r["measured"] / factor, n),
                      f"{fmt(p['mean'] / factor, n)} ± {fmt(2 * p['std'] / factor, n)}",
                      f"{fmt(p['p2_5'] / factor, n)} – {fmt(p['p97_5'] / factor, n)}",
                      f"{r['percentile']:.1f}",
                      Text("yes", style="green") if r["within_2sigma"] else Text("no", style="red"))

    row("apogee (m)", result)
    row("apogee (ft)", result, M_PER_FT)
    if "apogee_time_s" in result:
        row("apogee time (s)", result["apogee_time_s"])
    parts: list = [table]
    if "altitude_rms_m" in result:
        parts.append(Text(f"RMS of measured − predicted mean altitude: "
                          f"{fmt(result['altitude_rms_m'])} m over {result['rms_samples']} samples"))
    if result.get("time_shift_s"):
        parts.append(Text(f"the log's times shifted by {result['time_shift_s']:+.2f} s: its lift-off from "
                          "the pad set at the prediction's"))
    return Group(*parts)


def run_summary_line(path, stats: dict, zone: dict | None, elapsed_s: float, flown: int | None = None) -> str:
    """The few lines `srtfs run` ends with: apogee mean ± 2σ, CEP50/90, failures, speed
    (of the ``flown`` flights this process flew: a resume's, else all)."""
    ap = stats["events"].get("apogee_agl_m", {})
    flown = stats["flights"] if flown is None else flown
    now = "" if flown == stats["flights"] else f" ({flown:,} flown now)"
    rate = flown / max(elapsed_s, 1e-9)  # (under 10 a second: two figures, not "0 flights/s")
    total = stats["flights"]
    lines = [f"{total} flight{'' if total == 1 else 's'}{now} in {elapsed_s:.1f} s "
             f"({f'{rate:,.0f}' if rate >= 10 else f'{rate:.2g}'} flights/s) -> {path}"]
    if ap and ap.get("mean") is not None and math.isfinite(ap["mean"]):  # (none: every flight failed)
        m, s = ap["mean"], ap.get("std")
        if s is not None and math.isfinite(s):
            lines.append(f"apogee {m:,.0f} m ± {2 * s:,.0f} m (2σ)  =  {m / 0.3048:,.0f} ft ± "
                         f"{2 * s / 0.3048:,.0f} ft AGL")
        else:  # one successful flight: no spread
            lines.append(f"apogee {m:,.0f} m  =  {m / 0.3048:,.0f} ft AGL (one successful flight: no spread)")
    if zone is not None:
        c = zone["cep_m"]
        ml = zone["mean_landing"]
        from srtfs.analysis.cep import MIN_ZONE_LANDINGS

        n = zone.get("flights", MIN_ZONE_LANDINGS)
        where = offset_text(ml["east_m"], ml["north_m"])
        if n == 1:
            lines.append(f"landing: {where} (one landing: no CEP)")
        elif n < MIN_ZONE_LANDINGS:
            lines.append(f"landing: mean {where} ({n} landings: no CEP, it needs at least "
                         f"{MIN_ZONE_LANDINGS})")
        else:
            lines.append(f"landing: mean {where}; CEP50 {c['50']:,.0f} m, CEP90 {c['90']:,.0f} m")
    lines.append(f"failures: {stats['failed']} of {stats['flights']}")
    return "\n".join(lines)
