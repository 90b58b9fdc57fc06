"""Event statistics over the successful flights, and time-history envelopes from /history."""

from __future__ import annotations

import numpy as np

from srtfs.core.records import STATUS_CODES, STATUS_NOT_FLOWN, STATUS_OK
from srtfs.errors import InputError

# The events SPEC §4 lists first, in this order; any other finite event follows.
MAIN_EVENTS: tuple[str, ...] = (
    "apogee_agl_m", "apogee_time_s", "max_speed_mps", "max_mach", "max_acceleration_mps2",
    "rail_exit_speed_mps", "burnout_time_s", "landing_time_s", "landing_distance_m",
)
ENVELOPE_KEYS: tuple[str, ...] = ("mean", "std", "min", "max", "count")
# A spread below this fraction of the values' magnitude is round-off, not spread: the sample
# standard deviation of a constant is a few ulps, not zero, once its mean is summed.
SPREAD_RTOL = 1e-12
SPREAD_ATOL = 1e-9  # SI (a nanometre, a nanosecond): the round-off of a value that is 0 in every flight


def summary(values) -> dict:
    """mean, std (ddof=1), min, max, 2.5/50/97.5 % quantiles and count of the finite values."""
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    nan = float("nan")
    if x.size == 0:
        return {"mean": nan, "std": nan, "min": nan, "max": nan,
                "p2_5": nan, "p50": nan, "p97_5": nan, "count": 0}
    p2_5, p50, p97_5 = np.quantile(x, [0.025, 0.5, 0.975])
    lo, hi = float(x.min()), float(x.max())
    std = (0.0 if lo == hi else float(x.std(ddof=1))) if x.size > 1 else nan
    return {
        "mean": min(max(float(x.mean()), lo), hi),  # a constant's mean is the constant
        "std": std,
        "min": lo,
        "max": hi,
        "p2_5": float(p2_5),
        "p50": float(p50),
        "p97_5": float(p97_5),
        "count": int(x.size),
    }


def no_spread(values) -> bool:
    """True when the finite values are one number, to within ``SPREAD_RTOL`` of their size or
    ``SPREAD_ATOL`` (False when there is none)."""
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    if x.size == 0:
        return False
    lo, hi = float(x.min()), float(x.max())
    return hi - lo <= max(SPREAD_RTOL * max(abs(lo), abs(hi)), SPREAD_ATOL)


def event_values(results) -> dict[str, np.ndarray]:
    """Per-flight event arrays plus ``landing_distance_m`` (hypot of the landing east/north)."""
    ev = {k: np.asarray(v) for k, v in results.events.items() if k != "status"}
    if "landing_east_m" in ev and "landing_north_m" in ev:
        ev["landing_distance_m"] = np.hypot(ev["landing_east_m"].astype(float),
                                            ev["landing_north_m"].astype(float))
    return ev


def event_statistics(results) -> dict:
    """The ``srtfs stats --json`` object (SPEC §4); statistics over the successful flights."""
    status = np.asarray(results.status)
    ok = status == 0
    values = event_values(results)
    names = [n for n in MAIN_EVENTS if n in values]
    names += [n for n in values if n not in names and np.isfinite(values[n][ok]).any()]
    out = {
        "flights": int(status.size),
        "succeeded": int(ok.sum()),
        "failed": int((status > 0).sum()),
    }
    not_flown = int((status < 0).sum())
    if not_flown:
        out["not_flown"] = not_flown
    out["events"] = {n: summary(np.asarray(values[n], dtype=float)[ok]) for n in names}
    return out


def failure_breakdown(results) -> dict[str, int]:
    """Number of flights per failure reason (status > 0), most frequent first."""
    status = np.asarray(results.status)
    codes, counts = np.unique(status[status > 0], return_counts=True)
    order = np.argsort(-counts, kind="stable")
    return {STATUS_CODES.get(int(codes[i]), f"failure code {int(codes[i])}"): int(counts[i])
            for i in order}


def failure_text(counts: dict[str, int]) -> str:
    """'2 never left the rail, 1 non-finite state' (``failure_breakdown``'s counts)."""
    return ", ".join(f"{n} {reason}" for reason, n in counts.items())


def history_envelope(results, var: str) -> dict:
    """{time_s, mean, std, min, max, count} of ``var`` over every flight still flying."""
    hist = results.history
    if var not in hist:
        known = ", ".join(sorted(hist)) or "none stored"
        raise InputError(f"unknown history variable {var!r}; expected one of: {known}")
    time_s = np.asarray(results.time_s, dtype=float)
    stats = {k: np.asarray(hist[var][k]) for k in ENVELOPE_KEYS if k in hist[var]}
    n = min([time_s.size] + [v.size for v in stats.values()])
    out = {"time_s": time_s[:n]}
    out.update({k: v[:n] for k, v in stats.items()})
    return out


def _powered_bodies(results):
    """(name, events, flown, burning at landing) of each body with a motor: ``burning`` marks
    the successful flights that landed with no burnout recorded, their motor still burning (an
    upper stage that never lit has no burnout either, and its flight a failure status)."""
    for name in results.bodies:
        body = results.body(name)
        ev = body.events
        if "burnout_time_s" not in ev:
            continue
        status = np.asarray(body.status)
        flown = status != STATUS_NOT_FLOWN
        burnout = np.asarray(ev["burnout_time_s"], dtype=float)
        landed = np.isfinite(np.asarray(ev["landing_time_s"], dtype=float)) if "landing_time_s" in ev \
            else np.zeros(burnout.shape, bool)
        yield name, ev, flown, (status == STATUS_OK) & landed & np.isnan(burnout)


def opened_under_thrust(results) -> dict[str, dict]:
    """Per body: the flights whose drogue or main opened before that body's motor burned out
    (``drogue_time_s`` or ``main_time_s`` < ``burnout_time_s``, or a landing with no burnout: the
    motor still burned), as {"flights", "of", "device", "earliest_s", "burnout_s",
    "burning_at_landing"} (the earliest such opening, the median burnout of those flights that
    saw one, NaN when none did, and how many landed burning); bodies without one are left out.
    Under a canopy the flight engine pushes a burning motor's thrust along the flight path
    (docs/physics.md), a rough model of such a flight."""
    found = {}
    for name, ev, flown, burning in _powered_bodies(results):
        burnout = np.where(burning, np.inf, np.asarray(ev["burnout_time_s"], dtype=float))
        early = {}
        for device in ("drogue", "main"):
            key = f"{device}_time_s"
            if key in ev:
                opened = np.asarray(ev[key], dtype=float)
                with np.errstate(invalid="ignore"):
                    early[device] = flown & np.isfinite(opened) & (opened < burnout)
        hit = np.logical_or.reduce(list(early.values())) if early else np.zeros(0, bool)
        if not hit.any():
            continue
        times = [np.asarray(ev[f"{d}_time_s"], dtype=float)[m] for d, m in early.items() if m.any()]
        first = np.concatenate(times)
        seen = burnout[hit & ~burning]
        found[name] = {
            "flights": int(hit.sum()), "of": int(flown.sum()),
            "device": " or ".join(d for d, m in early.items() if m.any()),
            "earliest_s": float(first.min()),
            "burnout_s": float(np.median(seen)) if seen.size else float("nan"),
            "burning_at_landing": int((hit & burning).sum())}
    return found


def landed_under_thrust(results) -> dict[str, dict]:
    """Per body: the flights that reached the ground with their motor still burning (a landing
    and no burnout: a rocket that flew into the ground under power, or a burn longer than the
    flight), as {"flights", "of", "latest_s"} (the latest such landing); bodies without one are
    left out. The flight ends at the ground whatever the motor does (docs/physics.md)."""
    found = {}
    for name, ev, flown, burning in _powered_bodies(results):
        if burning.any():
            landing = np.asarray(ev["landing_time_s"], dtype=float)[burning]
            found[name] = {"flights": int(burning.sum()), "of": int(flown.sum()),
                           "latest_s": float(landing.max())}
    return found


def lit_after_apogee(results) -> dict[str, dict]:
    """Per body: the flights whose last motor lit after the body's apogee (``ignition_time_s`` >
    ``apogee_time_s``: an upper stage's ignition delay longer than its coast, so it fires on the
    way down), as {"flights", "of", "earliest_s", "apogee_s"} (the earliest such ignition and
    the median apogee of those flights); bodies without one are left out."""
    found = {}
    for name, ev, flown, _ in _powered_bodies(results):
        if "ignition_time_s" not in ev or "apogee_time_s" not in ev:
            continue
        lit, apogee = (np.asarray(ev[k], dtype=float) for k in ("ignition_time_s", "apogee_time_s"))
        with np.errstate(invalid="ignore"):
            late = flown & np.isfinite(lit) & np.isfinite(apogee) & (lit > apogee)
        if late.any():
            found[name] = {"flights": int(late.sum()), "of": int(flown.sum()),
                           "earliest_s": float(lit[late].min()), "apogee_s": float(np.median(apogee[late]))}
    return found
