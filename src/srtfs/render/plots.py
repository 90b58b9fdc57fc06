"""PNG figures: time-history envelopes, landing scatter, apogee histogram, log overlay."""

from __future__ import annotations

import pathlib

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Ellipse

DPI = 120
RING_COLOURS = ("#1a9850", "#91cf60", "#d9ef8b", "#fee08b", "#fc8d59", "#d73027")
ELLIPSE_COLOURS = ("#08519c", "#3182bd", "#6baed6")
SCATTER_POINTS_MAX = 20000  # points drawn in the scatter (evenly spaced); rings use every flight
FEW_LANDINGS = 50  # a scatter of fewer landings draws larger points


def subplots(*args, figsize, **kwargs):
    """``plt.subplots`` without pyplot, (figure, axes): no backend is chosen for the user's
    session (a notebook keeps its inline figures), and a Figure saves through Agg itself."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*args, **kwargs)


def _save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    fig.tight_layout()
    partial = path.with_name(f".{path.name}.partial")  # an interruption leaves no half a PNG
    try:
        fig.savefig(partial, dpi=DPI, format="png")  # (a Figure saves through the Agg canvas itself)
        partial.replace(path)
    finally:
        partial.unlink(missing_ok=True)
    return path


def _label(var: str, unit: str) -> str:
    words = var.rsplit("_", 1)[0] if var.endswith(("_m", "_s", "_mps", "_mps2", "_deg", "_pa",
                                                     "_n", "_kg")) else var
    return f"{words.replace('_', ' ')} [{unit}]" if unit else words.replace("_", " ")


def _envelope(ax, time_s, stats, label: str) -> None:
    """The min–max and ±σ bands and the mean line; a band of no width (one flight: σ
    undefined, min = max) is not drawn nor named in the legend."""
    t = np.asarray(time_s, dtype=float)
    mean, std = np.asarray(stats["mean"], float), np.asarray(stats["std"], float)
    low, high = np.asarray(stats["min"], float), np.asarray(stats["max"], float)
    if np.any(high > low):
        ax.fill_between(t, low, high, color="#c6dbef", label="min–max", lw=0)
    if np.any(std > 0):
        ax.fill_between(t, mean - std, mean + std, color="#6baed6", label="mean ± σ", lw=0)
    ax.plot(t, mean, color="#08306b", lw=1.5, label=label)


def _whose(body: str | None) -> str:
    return f" of the {body}" if body else ""


def _one_flight(stats: dict) -> bool:
    """Whether an envelope is of one flight: never more than one flying (its ``count``), or,
    without counts, a σ undefined at every time."""
    if "count" in stats:
        count = np.asarray(stats["count"])
        return count.size > 0 and int(count.max()) == 1
    return not np.isfinite(np.asarray(stats["std"], float)).any()


def envelope_figure(time_s, stats: dict, var: str, unit: str, path,
                    body: str | None = None) -> pathlib.Path:
    """Mean line, ±σ band and min/max band of ``var`` against time; ``body`` names the body of
    a multi-stage store in the title, which says "the flight" of an envelope of one flight."""
    fig, ax = subplots(figsize=(8, 4.5))
    _envelope(ax, time_s, stats, "mean")
    ax.set_xlabel("time since launch [s]")
    ax.set_ylabel(_label(var, unit))
    whom = "the flight" if _one_flight(stats) else "every flight still flying"
    ax.set_title(f"{_label(var, '')}{_whose(body)}: {whom}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return _save(fig, path)


def landing_scatter(east_m, north_m, zone: dict, path, body: str | None = None) -> pathlib.Path:
    """Landing points, CEP rings and dispersion ellipses about the mean, the pad, equal axes;
    ``body`` names the body of a multi-stage store in the title. Only the rings and ellipses
    with an area are drawn (``analysis.cep.drawn_rings``, ``drawn_ellipses``), the rest said
    under the axes (``render.zone_note``)."""
    from srtfs.analysis.cep import drawn_ellipses, drawn_rings
    from srtfs.render import landings_text, zone_note

    east, north = np.asarray(east_m, float), np.asarray(north_m, float)
    if east.size > SCATTER_POINTS_MAX:
        pick = np.linspace(0, east.size - 1, SCATTER_POINTS_MAX).round().astype(int)
        east, north = east[pick], north[pick]
    fig, ax = subplots(figsize=(9, 7))
    few = east.size < FEW_LANDINGS  # drawn larger: a lone landing is not lost under the mean mark
    ax.scatter(east, north, s=36 if few else 4, color="#525252", alpha=0.8 if few else 0.5, lw=0,
               label="landings", zorder=3)
    mean = zone["mean_landing"]
    centre = (mean["east_m"], mean["north_m"])
    rings = drawn_rings(zone)
    for i, (level, radius_m) in enumerate(rings):
        colour = RING_COLOURS[round(i * (len(RING_COLOURS) - 1) / max(len(rings) - 1, 1))]
        ax.add_patch(Circle(centre, radius_m, fill=False, color=colour, lw=1.5,
                            label=f"CEP{level} {radius_m:.0f} m"))
    for i, e in enumerate(drawn_ellipses(zone)):
        ax.add_patch(Ellipse(centre, 2 * e["semi_major_m"], 2 * e["semi_minor_m"],
                             angle=90.0 - e["orientation_deg"], fill=False, ls="--", lw=1.2,
                             color=ELLIPSE_COLOURS[min(i, 2)], label=f"{e['sigma']:g}σ ellipse"))
    ax.plot([0], [0], marker="^", ms=10, color="black", ls="none", label="launch pad")
    ax.plot([centre[0]], [centre[1]], marker="+", ms=12, color="#d73027", ls="none",
            label="mean landing")
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("east of the pad [m]")
    ax.set_ylabel("north of the pad [m]")
    ax.set_title(f"Landing zone{_whose(body)} ({landings_text(zone['flights'])})")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small")
    note = zone_note(zone)
    if note:
        import textwrap

        ax.text(0.01, 0.01, textwrap.fill(note, 70), transform=ax.transAxes, fontsize="small",
                va="bottom", bbox={"facecolor": "white", "alpha": 0.8, "lw": 0})
    return _save(fig, path)


def apogee_histogram(apogee_m, path, measured_m: float | None = None,
                     body: str | None = None) -> pathlib.Path:
    """Histogram of apogees with the mean and mean ± 2σ lines (and a measurement if given);
    ``body`` names the body of a multi-stage store in the title."""
    from srtfs.analysis.stats import summary

    x = np.asarray(apogee_m, float)
    x = x[np.isfinite(x)]
    s = summary(x)
    fig, ax = subplots(figsize=(8, 4.5))
    ax.hist(x, bins=min(60, max(10, int(np.sqrt(max(x.size, 1))))), color="#9ecae1",
            edgecolor="#4292c6")
    ax.axvline(s["mean"], color="#08306b", lw=2, label=f"mean {s['mean']:.0f} m")
    if np.isfinite(s["std"]):
        for sign in (-1, 1):
            ax.axvline(s["mean"] + sign * 2 * s["std"], color="#08306b", ls="--", lw=1.2,
                       label="mean ± 2σ" if sign < 0 else None)
    if measured_m is not None:
        ax.axvline(measured_m, color="#d73027", lw=2, label=f"measured {measured_m:.0f} m")
    ax.set_xlabel("apogee above the pad [m]")
    ax.set_ylabel("flights")
    ax.set_title(f"Apogee{_whose(body)} ({s['count']} flights)")
    ax.legend(loc="best")
    return _save(fig, path)


PAD_SHOWN_S = 1.0  # of a log shifted to its lift-off, the pad time drawn before it


def log_overlay(time_s, stats: dict, log, path, body: str | None = None,
                time_shift_s: float = 0.0) -> pathlib.Path:
    """A flight log's altitude over the predicted altitude envelope (of ``body``, named in the
    title, on a multi-stage store); the log's times moved by ``time_shift_s`` (compare's, for a
    log that began on the pad: its time there before the last PAD_SHOWN_S is left out)."""
    fig, ax = subplots(figsize=(8, 4.5))
    _envelope(ax, time_s, stats, "predicted mean")
    t = np.asarray(log.time_s, float) + time_shift_s
    shown = t >= -PAD_SHOWN_S if time_shift_s != 0.0 else np.ones(t.size, bool)
    ax.plot(t[shown], np.asarray(log.altitude_m, float)[shown], color="#d73027", lw=1.2, label="measured")
    ax.set_xlabel("time since launch [s]")
    ax.set_ylabel("altitude above the pad [m]")
    ax.set_title(f"Measured flight against the prediction{_whose(body)}")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best")
    return _save(fig, path)
