"""Landing-zone statistics: CEP radii about the mean landing point and dispersion ellipses.

CEP_p is the empirical p-quantile (numpy's default linear interpolation) of the radial
distances of the landing points from their mean (SPEC §4, PHYSICS.md §6). The k-σ ellipse of
a bivariate normal scatter has semi-axes k·√λ of the sample covariance (ddof = 1) and
contains 1 − exp(−k²/2) of the points.

A map (KML, landing scatter) draws a ring or an ellipse only where it describes an area: from
at least ``MIN_ZONE_LANDINGS`` landings (two put every CEP at half their separation and flatten
the ellipses into a line), never a ring of 0 m nor an ellipse without width.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from srtfs.errors import InputError, RunError

DEFAULT_LEVELS: tuple[float, ...] = (25, 50, 75, 90, 95, 99)
DEFAULT_SIGMAS: tuple[float, ...] = (1, 2, 3)
MIN_ZONE_LANDINGS = 3  # landings a map needs to draw CEP rings and dispersion ellipses
MIN_LEVEL = 1.0  # a level below 1 % is surely a fraction written for a percentage (0.5 for 50)


def level_key(level: float) -> str:
    """The JSON key of a CEP level: ``50`` → ``"50"``, ``99.9`` → ``"99.9"``."""
    return f"{float(level):g}"


def check_levels(levels: Sequence[float]) -> tuple[float, ...]:
    """Sorted, de-duplicated levels, each a percentage from 1 to below 100; one level may be
    given alone (``50``), and a text as the command line takes it (``"50,90"``). A level
    between 0 and 1 is refused as a fraction written for a percentage (0.5 for 50)."""
    if isinstance(levels, str):
        levels = [v for v in levels.split(",") if v.strip()]
    elif np.ndim(levels) == 0:
        levels = [levels]
    try:
        out = sorted({float(v) for v in levels})
    except (TypeError, ValueError):
        raise InputError(f"CEP levels: expected percentages, e.g. 50,90, got {levels!r}") from None
    if not out:
        raise InputError("CEP levels: expected at least one percentage, e.g. 50,90")
    bad = [v for v in out if not (0.0 < v < 100.0) or not np.isfinite(v)]
    if bad:
        raise InputError(f"CEP levels: {bad[0]:g} is not a percentage between 0 and 100")
    fractions = [v for v in out if v < MIN_LEVEL]
    if fractions:
        v = fractions[0]
        raise InputError(f"CEP levels: {v:g} reads as {v:g} % (levels are percentages, at least "
                         f"{MIN_LEVEL:g}); did you mean {100.0 * v:g}?")
    return tuple(out)


def _finite_pairs(east_m, north_m) -> tuple[np.ndarray, np.ndarray]:
    """The landings with both coordinates finite; InputError naming an argument that is no
    array of numbers (None, text, a results object) or lengths that differ."""
    arrays = []
    for name, values in (("east_m", east_m), ("north_m", north_m)):
        try:
            if values is None:
                raise TypeError
            arrays.append(np.asarray(values, dtype=float).ravel())
        except (TypeError, ValueError):
            raise InputError(f"{name}: expected an array of landing positions in metres, got "
                             f"{type(values).__name__}") from None
    east, north = arrays
    if east.shape != north.shape:
        raise InputError(f"east_m ({east.size} values) and north_m ({north.size}) differ in length")
    keep = np.isfinite(east) & np.isfinite(north)
    return east[keep], north[keep]


def cep(east_m, north_m, levels: Sequence[float] = DEFAULT_LEVELS) -> dict:
    """Mean landing point and CEP radii (m) about it; NaN landings are ignored."""
    east, north = _finite_pairs(east_m, north_m)
    if east.size == 0:
        raise RunError("no landing point to compute a CEP from")
    levels = check_levels(levels)
    mean_e, mean_n = float(east.mean()), float(north.mean())
    radius_m = np.hypot(east - mean_e, north - mean_n)
    radii = np.quantile(radius_m, np.asarray(levels) / 100.0)
    return {
        "mean_landing": {"east_m": mean_e, "north_m": mean_n},
        "cep_m": {level_key(p): float(r) for p, r in zip(levels, radii, strict=True)},
    }


def ellipse_probability(sigma: float) -> float:
    """Probability inside the k-σ ellipse of a bivariate normal: 1 − exp(−k²/2)."""
    return float(1.0 - np.exp(-0.5 * float(sigma) ** 2))


def dispersion_ellipses(east_m, north_m, sigmas: Sequence[float] = DEFAULT_SIGMAS) -> list[dict]:
    """k-σ ellipses of the sample covariance (ddof=1); orientation is the compass bearing
    of the major axis, 0–180° (NaN axes with fewer than two landing points)."""
    east, north = _finite_pairs(east_m, north_m)
    if east.size >= 2:
        cov = np.cov(np.vstack([east, north]), ddof=1)
        eigval, eigvec = np.linalg.eigh(cov)  # ascending
        lam_minor, lam_major = np.clip(eigval, 0.0, None)
        if lam_minor <= 64.0 * np.finfo(float).eps * lam_major:
            lam_minor = 0.0  # landings on one line (two always are): no width, not rounding noise
        v_east, v_north = eigvec[:, 1]
        # rounded so an axis a hair west of north reads 0°, not 180°
        bearing_deg = float(np.round(np.degrees(np.arctan2(v_east, v_north)), 9) % 180.0)
    else:
        lam_minor = lam_major = bearing_deg = float("nan")
    return [
        {
            "sigma": k,
            "probability": ellipse_probability(k),
            "semi_major_m": float(k * np.sqrt(lam_major)),
            "semi_minor_m": float(k * np.sqrt(lam_minor)),
            "orientation_deg": bearing_deg,
        }
        for k in sigmas
    ]


def successful_landings(results) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(east_m, north_m, flight index) of the successful flights with a finite landing point."""
    east = np.asarray(results.events["landing_east_m"], dtype=float)
    north = np.asarray(results.events["landing_north_m"], dtype=float)
    ok = (np.asarray(results.status) == 0) & np.isfinite(east) & np.isfinite(north)
    index = np.flatnonzero(ok)
    if index.size == 0:
        where = getattr(results, "path", None) or "the results"
        raise RunError(f"{where}: no successful landing to compute a landing zone from")
    return east[index], north[index], index


def landing_zone(results, levels: Sequence[float] = DEFAULT_LEVELS) -> dict:
    """The ``srtfs cep --json`` object (SPEC §4) of a results store."""
    from srtfs import geo

    east, north, _ = successful_landings(results)
    out = cep(east, north, levels)
    site = results.site
    lat, lon = geo.enu_to_geodetic(
        site["latitude_deg"], site["longitude_deg"],
        out["mean_landing"]["east_m"], out["mean_landing"]["north_m"],
    )
    out["mean_landing"]["latitude_deg"] = float(np.ravel(lat)[0])
    out["mean_landing"]["longitude_deg"] = float(np.ravel(lon)[0])
    distance_m = np.hypot(east, north)
    std = float(distance_m.std(ddof=1)) if distance_m.size > 1 else float("nan")
    return {
        "flights": int(east.size),
        "mean_landing": out["mean_landing"],
        "cep_m": out["cep_m"],
        "ellipses": dispersion_ellipses(east, north),
        "landing_distance_m": {
            "mean": float(distance_m.mean()), "std": std, "max": float(distance_m.max()),
        },
    }


def drawn_rings(zone: dict) -> list[tuple[str, float]]:
    """(level key, radius_m) of the CEP rings a map draws, smallest first: none from fewer
    than ``MIN_ZONE_LANDINGS`` landings, none of 0 m (every landing at the mean point)."""
    return rings_to_draw(zone["cep_m"], zone.get("flights"))


def rings_to_draw(cep_m: dict, landings: int | None = None) -> list[tuple[str, float]]:
    """``drawn_rings`` of CEP radii by level from ``landings`` successful landings (None: not
    known, drawn), a sweep point's or a pointing's: finite, above 0 m, smallest first."""
    if landings is not None and landings < MIN_ZONE_LANDINGS:
        return []
    rings = sorted(cep_m.items(), key=lambda kv: kv[1])
    return [(level, float(r)) for level, r in rings if np.isfinite(r) and r > 0.0]


def drawn_ellipses(zone: dict) -> list[dict]:
    """The dispersion ellipses a map draws: none from fewer than ``MIN_ZONE_LANDINGS``
    landings, none without width (landings on one line or at one point)."""
    if zone.get("flights", MIN_ZONE_LANDINGS) < MIN_ZONE_LANDINGS:
        return []
    return [e for e in zone.get("ellipses", [])
            if np.isfinite(e["semi_major_m"]) and np.isfinite(e["semi_minor_m"])
            and e["semi_minor_m"] > 0.0]


def ring_index(east_m, north_m, zone: dict) -> np.ndarray:
    """Index (in ``drawn_rings(zone)`` order, by radius) of the smallest drawn CEP ring holding
    each point; the number of drawn rings for points outside every ring (or when none is)."""
    mean = zone["mean_landing"]
    radius_m = np.hypot(np.asarray(east_m) - mean["east_m"], np.asarray(north_m) - mean["north_m"])
    radii = np.asarray([r for _, r in drawn_rings(zone)], dtype=float)
    return np.searchsorted(radii, radius_m, side="left")


def landing_geodetic(results, index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(latitude_deg, longitude_deg) of the flights ``index``: stored values, else via geo."""
    from srtfs import geo

    ev = results.events
    east = np.asarray(ev["landing_east_m"], dtype=float)[index]
    north = np.asarray(ev["landing_north_m"], dtype=float)[index]
    if "landing_latitude_deg" in ev and "landing_longitude_deg" in ev:
        lat = np.asarray(ev["landing_latitude_deg"], dtype=float)[index]
        lon = np.asarray(ev["landing_longitude_deg"], dtype=float)[index]
        if np.all(np.isfinite(lat) & np.isfinite(lon)):
            return lat, lon
    site = results.site
    lat, lon = geo.enu_to_geodetic(site["latitude_deg"], site["longitude_deg"], east, north)
    return np.asarray(lat, dtype=float), np.asarray(lon, dtype=float)


def mean_trajectory_geodetic(results) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """(lon_deg, lat_deg, altitude_msl_m) of the mean path (from /history), or None."""
    from srtfs import geo

    hist = results.history
    if not all(v in hist for v in ("east_m", "north_m", "altitude_agl_m")):
        return None
    east, north, up = (np.asarray(hist[v]["mean"], dtype=float) for v in
                       ("east_m", "north_m", "altitude_agl_m"))
    keep = np.isfinite(east) & np.isfinite(north) & np.isfinite(up)
    if keep.sum() < 2:
        return None
    site = results.site
    lat, lon = geo.enu_to_geodetic(site["latitude_deg"], site["longitude_deg"],
                                   east[keep], north[keep])
    alt_msl_m = up[keep] + float(site.get("elevation_m", 0.0))
    return np.asarray(lon, dtype=float), np.asarray(lat, dtype=float), alt_msl_m
