"""The weather profile as a rich table and a PNG (speed, direction, temperature, hodograph)."""

from __future__ import annotations

import pathlib

import numpy as np
from rich import box
from rich.table import Table

from srtfs.render.plots import _save, subplots

CELSIUS_K = 273.15
MEMBER_LINES_MAX = 60  # ensemble members drawn as thin lines (the band uses all)


def _f(value, fmt: str) -> str:
    return "—" if value is None or value != value else format(value, fmt)  # (None, NaN: no value)


def weather_table(report: dict) -> Table:
    """One row per level: height, pressure, temperature, dew point, wind (and its spread)."""
    kind = report["kind"]
    title = f"{kind} {pathlib.Path(report['source']).name}"
    if report.get("time"):
        title += f" at {report['time']}"
    if report["members"] > 1:
        title += f" (member {report['member']} of {report['members']}; spread over all)"
    table = Table(title=title, box=box.SIMPLE_HEAD)
    for name in ("z MSL [m]", "p [hPa]", "T [°C]", "Td [°C]", "speed [m/s]", "from [°]"):
        table.add_column(name, justify="right", no_wrap=True)
    spread = report.get("spread")
    if spread:
        for name in ("members [m/s]", "dir σ [°]"):
            table.add_column(name, justify="right", no_wrap=True)
    for i, lev in enumerate(report["levels"]):
        t = None if lev["temperature_k"] is None else lev["temperature_k"] - CELSIUS_K
        d = None if lev["dewpoint_k"] is None else lev["dewpoint_k"] - CELSIUS_K
        p = None if lev["pressure_pa"] is None else lev["pressure_pa"] / 100.0
        row = [_f(lev["height_msl_m"], ".0f"), _f(p, ".1f"), _f(t, ".1f"), _f(d, ".1f"),
               _f(lev["speed_mps"], ".1f"), _f(lev["direction_deg"], ".0f")]
        if spread:
            row += [f"{spread['speed_min_mps'][i]:.1f}–{spread['speed_max_mps'][i]:.1f}",
                    _f(spread["direction_std_deg"][i], ".0f")]
        table.add_row(*row)
    return table


def weather_figure(report: dict, path) -> pathlib.Path:
    """Speed and direction against height (members and their band), temperature, hodograph."""
    lev = report["levels"]
    h = np.array([x["height_msl_m"] for x in lev], float) / 1000.0
    speed = np.array([x["speed_mps"] for x in lev], float)
    direction = np.array([x["direction_deg"] for x in lev], float)
    temp = np.array([np.nan if x["temperature_k"] is None else x["temperature_k"] for x in lev])
    dew = np.array([np.nan if x["dewpoint_k"] is None else x["dewpoint_k"] for x in lev])
    fig, axes = subplots(1, 4, figsize=(15, 5))
    ax_s, ax_d, ax_t, ax_h = axes
    spread = report.get("spread")
    if spread:
        members = spread["members"]
        for row in members["speed_mps"][:MEMBER_LINES_MAX]:
            ax_s.plot(row, h, color="#9ecae1", lw=0.6)
        for row in members["direction_deg"][:MEMBER_LINES_MAX]:
            ax_d.plot(row, h, ".", color="#9ecae1", ms=2)
        for e, n in list(zip(members["east_mps"], members["north_mps"], strict=True))[:MEMBER_LINES_MAX]:
            ax_h.plot(e, n, color="#9ecae1", lw=0.6)
        ax_s.fill_betweenx(h, spread["speed_min_mps"], spread["speed_max_mps"], color="#deebf7",
                           label="members min–max", lw=0)
    label = f"member {report.get('member') or 0}" if spread else "wind"
    ax_s.plot(speed, h, color="#08306b", lw=1.6, label=label)
    ax_s.set(xlabel="wind speed [m/s]", ylabel="height MSL [km]", title="speed")
    ax_s.set_xlim(left=0.0)
    ax_s.legend(loc="best", fontsize=8)
    ax_d.plot(direction, h, "o-", color="#08306b", ms=3, lw=1)
    ax_d.set(xlabel="direction from [°]", xlim=(0, 360), xticks=range(0, 361, 90), title="direction")
    ax_t.plot(temp - CELSIUS_K, h, color="#cb181d", label="temperature")
    if np.any(np.isfinite(dew)):
        ax_t.plot(dew - CELSIUS_K, h, color="#2171b5", label="dew point")
    ax_t.set(xlabel="[°C]", title="temperature")
    ax_t.legend(loc="best", fontsize=8)
    rad = np.radians(np.nan_to_num(direction))  # (a calm level has no direction, and no components)
    east, north = -speed * np.sin(rad), -speed * np.cos(rad)
    points = ax_h.scatter(east, north, c=h, cmap="viridis", s=14, zorder=3)
    ax_h.plot(east, north, color="#08306b", lw=1)
    ax_h.axhline(0, color="grey", lw=0.5)
    ax_h.axvline(0, color="grey", lw=0.5)
    ax_h.set(xlabel="toward east [m/s]", ylabel="toward north [m/s]", title="hodograph",
             aspect="equal")
    reach = [np.nanmax(np.abs(np.concatenate([east, north]))) if east.size else 0.0]
    if spread:
        reach.append(float(np.nanmax(spread["speed_max_mps"])))
    lim = 1.1 * max(1.0, *reach)
    ax_h.set(xlim=(-lim, lim), ylim=(-lim, lim))
    fig.colorbar(points, ax=ax_h, label="height MSL [km]")
    for ax in axes:
        ax.grid(alpha=0.3)
    title = pathlib.Path(report["source"]).name + (f" at {report['time']}" if report.get("time") else "")
    fig.suptitle(title)
    return _save(fig, path)
