"""rich tables and the tornado chart of sensitivity and confidence intervals: formatting only."""

from __future__ import annotations

import pathlib

from rich.console import Group
from rich.text import Text

from srtfs.render.tables import (
    CI_HEADS,
    _label,
    _table,
    _with_unit,
    ci_pairs,
    coordinates_table,
    digits,
    fmt,
    geodetic,
    label_column,
)

BAR_WIDTH = 10  # characters of a share of 1 in the table's bar


def _bar(value) -> str:
    if value is None or not value == value:
        return ""
    n = int(round(max(0.0, min(1.0, value)) * BAR_WIDTH))
    return "█" * n


def _pm(value, pair) -> str:
    """``0.602 ±0.213``: an index and its interval's half-width (SALib's are symmetric)."""
    if value is None or not pair:
        return "—"
    return f"{fmt(value, 3)} ±{fmt((pair[1] - pair[0]) / 2.0, 3)}"


def sensitivity_tables(out: dict, ranked) -> Group:
    """One table per target: inputs ranked by share (SRC² or Sobol indices with intervals)."""
    sobol = out["design"] == "sobol"
    flights = f"{out['flights']} flight" + ("" if out["flights"] == 1 else "s")
    parts: list = [Text(f"{flights}, {out['design']} design"
                        + (f" (N = {out['base_samples']} base samples)" if sobol else ""))]
    for target, entry in out["targets"].items():
        label, unit = _label(target)
        r2 = entry["r2"]
        title = f"{_with_unit(label, unit)}: linear fit R² = {fmt(r2, 3)}"
        if entry["low_r2"]:
            title += " (low: the linear shares are not to be trusted)"
        rows = []
        for name, e in ranked(entry):
            row = [name, fmt(e["src"], 3), fmt(e["share"], 3)]
            if sobol:
                row += [_pm(e["sobol_first"], e.get("sobol_first_ci")),
                        _pm(e["sobol_total"], e.get("sobol_total_ci"))]
            rows.append(row + [_bar(e["sobol_total"] if sobol else e["share"])])
        heads = ["SRC", "share"] + ([f"{c} ±{100 * out['level']:g} %" for c in ("S first", "S total")] if sobol else [])
        table = _table(title)
        # the numbers are never cut (a CI log is 80 columns wide): a long input name folds onto
        # a second line and the bar gives way first
        table.add_column("input", overflow="fold", min_width=min(24, max(len(r[0]) for r in rows)))
        for k, head in enumerate(heads, start=1):
            table.add_column(head, justify="right", no_wrap=True,
                             min_width=max([len(head)] + [len(r[k]) for r in rows]))
        table.add_column("", overflow="crop", max_width=BAR_WIDTH)
        for row in rows:
            table.add_row(*row)
        parts.append(table)
    for note in out.get("notes", []):
        parts.append(Text(f"note: {note}", style="yellow"))
    return Group(*parts)


def stats_ci_table(stats: dict) -> Group:
    """Each event's mean, σ and percentiles with their confidence intervals: the low end on a
    row's first line, the high end on its second, so no number is cut at 80 columns; the
    landing latitude and longitude (6 decimals) in a table of their own."""
    level = next((s["ci"]["level"] for s in stats["events"].values() if "ci" in s), 0.95)
    table = _table(f"{100 * level:g} % confidence intervals over the successful flights")
    label_column(table)
    table.add_column("", no_wrap=True)
    for col in CI_HEADS:
        table.add_column(col, justify="right", no_wrap=True)
    coordinates = {}
    bounds = []
    for name, s in stats["events"].items():
        if geodetic(name):
            coordinates[name] = s
            continue
        label, unit = _label(name)
        pairs = ci_pairs(s)
        bounds += [v for pair in pairs for v in pair]
        n = digits(name, unit, [v for pair in pairs for v in pair])
        table.add_row(Text(_with_unit(label, unit)), "low\nhigh",
                      *(f"{fmt(lo, n)}\n{fmt(hi, n)}" for lo, hi in pairs))
    parts: list = [table]
    if coordinates:
        parts.append(coordinates_table(coordinates, ci=True))
    return Group(*parts, *_unbounded_note(bounds, UNBOUNDED))


UNBOUNDED = "—: too few flights to bound that side (a 97.5 % percentile needs 146 at 95 %)"
UNBOUNDED_CEP = "—: too few landings to bound that side (CEP99's high end needs 368 at 95 %)"


def _unbounded_note(values, text: str) -> list:
    """The legend of "—" when an interval side is missing."""
    missing = any(v is None or (isinstance(v, float) and v != v) for v in values)
    return [Text(text, style="dim")] if missing else []


def cep_ci_table(zone: dict) -> Group:
    level = zone.get("ci_level", 0.95)
    table = _table(f"CEP radii with {100 * level:g} % confidence intervals (order statistics)")
    for col in ("level", "radius (m)", "interval (m)"):
        table.add_column(col, justify="right")
    bounds = []
    for key, r in zone["cep_m"].items():
        lo, hi = zone["cep_ci_m"].get(key, (None, None))
        bounds += [lo, hi]
        table.add_row(f"CEP{key}", fmt(r), f"{fmt(lo)} – {fmt(hi)}")
    return Group(table, *_unbounded_note(bounds, UNBOUNDED_CEP))


def widths_text(check: dict) -> str:
    """``apogee_agl_m.mean ±1.2/0.9 m, cep90 ±14/10 m``: current half-width / tolerance."""
    parts = []
    for r in check["statistics"]:
        unit = "" if r["units"] in ("1", "") else f" {r['units']}"
        mark = " ok" if r["met"] else ""
        parts.append(f"{r['statistic']} ±{r['half_width']:.3g}/{r['tolerance']:.3g}{unit}{mark}")
    return ", ".join(parts)


def convergence_line(conv: dict) -> str:
    return f"{conv['reason']} ({widths_text(conv)})"


def tornado(out: dict, ranked, path) -> pathlib.Path:
    """A tornado chart: per target, the inputs' shares as horizontal bars, largest on top."""
    from srtfs.render.plots import _save, subplots

    targets = list(out["targets"].items())
    sobol = out["design"] == "sobol"
    rows = max(len(e["inputs"]) for _, e in targets) if targets else 1
    fig, axes = subplots(len(targets), 1, figsize=(7.5, 1.2 + 0.45 * rows * len(targets)),
                         squeeze=False)
    for ax, (target, entry) in zip(axes[:, 0], targets, strict=True):
        items = ranked(entry)[::-1]
        names = [n for n, _ in items]
        if sobol:
            first = [e["sobol_first"] or 0.0 for _, e in items]
            total = [e["sobol_total"] or 0.0 for _, e in items]
            err = [[(e["sobol_total"] or 0) - e["sobol_total_ci"][0] if e.get("sobol_total_ci") else 0
                    for _, e in items], [e["sobol_total_ci"][1] - (e["sobol_total"] or 0)
                    if e.get("sobol_total_ci") else 0 for _, e in items]]
            ax.barh(names, total, color="#9ecae1", label="total", xerr=err, capsize=2)
            ax.barh(names, first, color="#08519c", height=0.5, label="first order")
            ax.legend(loc="lower right", fontsize=7)
        else:
            src = [e["src"] or 0.0 for _, e in items]
            ax.barh(names, src, color=["#08519c" if v >= 0 else "#cb181d" for v in src])
            ax.axvline(0.0, color="black", lw=0.8)
        label, unit = _label(target)
        ax.set_title(f"{_with_unit(label, unit)} (R² = {fmt(entry['r2'], 2)})", fontsize=9, loc="left")
        ax.tick_params(labelsize=8)
    axes[-1, 0].set_xlabel("Sobol index" if sobol else "standardised regression coefficient (SRC)")
    return _save(fig, path)
