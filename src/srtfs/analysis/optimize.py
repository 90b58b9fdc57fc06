"""Rail pointing for a landing zone: elevation and azimuth at the config's wind.

Objectives (each a number to minimise):

- ``target``: distance from the mean landing point to a recovery point;
- ``keep_in``: the worst excursion of the CEP99 ring outside the zone polygon(s), times
  ``KEEP_IN_WEIGHT``, plus the distance from the mean landing point to the zone's centroid
  (the tie-break once the ring is inside);
- ``avoid``: minus the clearance between the CEP99 ring and the nearest hazard polygon.

On a multi-stage config a keep-in or avoid objective is about every body that comes down (the
worst body's excursion or clearance counts), a target about the top stage; ``Objective.body``
names one body instead (``--body``).

Search: a coarse grid (azimuth every ``azimuth_step_deg``, elevation at the range's ends and
middle), then a bounded Nelder–Mead refinement from the best grid point. Every candidate flies
the same seed, so flight i has the same random draws everywhere (common random numbers) and the
comparison between candidates is not Monte Carlo noise.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from srtfs.analysis import zones
from srtfs.analysis.cep import MIN_ZONE_LANDINGS
from srtfs.errors import InputError, RunError

DEFAULT_FLIGHTS = 100  # per candidate unless given: at most simulation.flights
ZONE_LEVEL = 99  # the CEP ring a keep-in / avoid objective is about
LEVELS = (50, 90, ZONE_LEVEL)
KEEP_IN_WEIGHT = 1000.0  # metres of excursion outweigh any centroid-distance tie-break
LOST_WEIGHT = 1e9  # per unit share of flights lost (10,000 km per 1 %): fewer lost flights come first
ANGLE_DECIMALS = 3  # candidates closer than 0.001° are the same batch (memo key)
REFINE_EVALUATIONS = 16
REFINE_XATOL_DEG = 0.25
AIM_TOL_M = 0.5  # a mean landing point this close to the aim is on it (100 flights: CEP50 ~ 100 m)
AIMED_SIMPLEX_DEG = 0.5  # the simplex's step after Newton steps aimed the landing point
POLISH_EVALUATIONS = 4  # of the refinement, kept for the simplex after the Newton steps


@dataclass
class Objective:
    """What the pointing should achieve; positions in metres east/north of the pad."""

    kind: str  # "target" | "keep_in" | "avoid"
    target_east_m: float = float("nan")
    target_north_m: float = float("nan")
    target_deg: tuple[float, float] | None = None  # (latitude, longitude) for --target
    polygons: list = field(default_factory=list)  # zones.Polygon with east_m/north_m
    body: str | None = None  # the one body scored (None: every body for keep_in/avoid, the top for target)


def _site(cfg) -> dict:
    return {"latitude_deg": cfg.site.latitude, "longitude_deg": cfg.site.longitude,
            "elevation_m": cfg.site.elevation}


def check_body(cfg, body: str | None) -> str | None:
    """``body`` if the config has a body of that name (InputError listing them), else None."""
    if body is None:
        return None
    names = [stage.name for stage in reversed(cfg.stage_list())]  # top stage first, as stores list them
    if body not in names:
        raise InputError(f"--body: the config has no body named {body!r} (bodies: {', '.join(names)})")
    return body


def target_objective(cfg, latitude_deg: float, longitude_deg: float, body: str | None = None) -> Objective:
    """Bring the mean landing point (of the top stage, or ``body``) close to (latitude_deg,
    longitude_deg)."""
    from srtfs import geo
    from srtfs.analysis.safety import check_lat_lon

    check_lat_lon(float(latitude_deg), float(longitude_deg), "--target")  # (NaN too)
    site = _site(cfg)
    east, north = geo.geodetic_to_enu(site["latitude_deg"], site["longitude_deg"],
                                      latitude_deg, longitude_deg)
    return Objective("target", float(np.ravel(east)[0]), float(np.ravel(north)[0]),
                     (float(latitude_deg), float(longitude_deg)), body=check_body(cfg, body))


def zone_objective(cfg, kind: str, kml_path, body: str | None = None) -> Objective:
    """``keep_in`` or ``avoid`` the polygons of a KML file, with every body (or ``body``)."""
    if kind not in ("keep_in", "avoid"):
        raise ValueError(f"kind must be keep_in or avoid, got {kind!r}")
    body = check_body(cfg, body)
    polygons = zones.to_enu(zones.read_polygons(kml_path), _site(cfg))
    east, north = zones.centroid_m(polygons) if kind == "keep_in" else (math.nan, math.nan)
    return Objective(kind, east, north, None, polygons, body)


def _body_zone(results) -> dict:
    """A body's landing zone (of its successful flights) and its failures by reason; a body
    without one successful landing has ``flights`` 0 and no zone."""
    from srtfs.analysis.cep import landing_zone
    from srtfs.analysis.stats import failure_breakdown

    failures = failure_breakdown(results)
    try:
        zone = landing_zone(results, LEVELS)
    except RunError:  # (no successful landing, as ``cep.successful_landings`` tells one)
        return {"mean_landing": None, "cep_m": None, "flights": 0, "failures": failures}
    return {"mean_landing": zone["mean_landing"], "cep_m": zone["cep_m"], "flights": zone["flights"],
            "failures": failures}


def zone_of(zone: dict, body: str | None) -> dict:
    """The landing zone of ``body`` (None: the top stage) in a ``LandingEvaluator`` batch."""
    return zone if body is None or body == zone["body"] else zone["bodies"][body]


class LandingEvaluator:
    """Landing zone of a pointing, one Monte Carlo batch per distinct (elevation, azimuth)."""

    def __init__(self, cfg, flights: int, seed: int, workers: int | None = 1):
        self.cfg, self.flights, self.seed, self.workers = cfg, int(flights), int(seed), workers
        self.memo: dict[tuple[float, float], dict] = {}

    @staticmethod
    def key(elevation_deg: float, azimuth_deg: float) -> tuple[float, float]:
        return (round(float(elevation_deg), ANGLE_DECIMALS),
                round(float(azimuth_deg) % 360.0, ANGLE_DECIMALS) % 360.0)

    def __call__(self, elevation_deg: float, azimuth_deg: float) -> dict:
        k = self.key(elevation_deg, azimuth_deg)
        if k not in self.memo:
            self.memo[k] = self._fly(*k)
        return self.memo[k]

    def _fly(self, elevation_deg: float, azimuth_deg: float) -> dict:
        """The top stage's landing zone, with ``body`` its name and ``bodies`` every lower
        body's (a multi-stage config)."""
        from srtfs.config import with_values
        from srtfs.runner import simulate

        cfg = with_values(self.cfg, {"launch.elevation": elevation_deg,
                                     "launch.azimuth": azimuth_deg})
        res = simulate(cfg, flights=self.flights, seed=self.seed, workers=self.workers)
        try:
            zone = {**_body_zone(res), "body": res.top_body,
                    "bodies": {name: _body_zone(res.body(name)) for name in res.bodies[1:]}}
        finally:
            res.close()  # the batch's temporary store is removed now, not at exit
        return zone


def scored_bodies(objective: Objective, zone: dict) -> list[str]:
    """The bodies whose rings an objective weighs: ``objective.body``, else the top stage for a
    target and every body for a keep-in or avoid (a booster must come down inside the zone too)."""
    if objective.body is not None:
        return [objective.body]
    return [zone["body"]] + ([] if objective.kind == "target" else list(zone["bodies"]))


def score(objective: Objective, zone: dict) -> tuple[float, dict]:
    """(value to minimise, metrics) of a batch's landing zones under the objective, plus
    ``LOST_WEIGHT`` times the share of its flights that failed: a pointing that loses flights
    (an upper stage inhibited by its tilt) ranks behind every one that loses fewer, since
    the drawn failures are the same flights at every pointing (common random numbers). A keep-in
    or avoid over several bodies counts the worst one; ``bodies`` has each one's measure. A body
    without a successful landing has no ring to weigh."""
    value, metrics = _measure(objective, zone)
    lost = sum(zone["failures"].values())
    return (value if lost == 0 else value + LOST_WEIGHT * lost / (lost + zone["flights"])), metrics


def _measure(objective: Objective, zone: dict) -> tuple[float, dict]:
    """``score`` without the lost flights' weight."""
    aimed = zone_of(zone, objective.body)
    if not aimed["flights"]:  # every flight of the aimed body lost: no zone, behind every pointing with one
        return math.inf, {"target_distance_m": None,
                          **({"excursion_m": None} if objective.kind == "keep_in" else {}),
                          **({"clearance_m": None} if objective.kind == "avoid" else {})}
    east, north = aimed["mean_landing"]["east_m"], aimed["mean_landing"]["north_m"]
    distance_m = math.hypot(east - objective.target_east_m, north - objective.target_north_m)
    if objective.kind == "target":
        return distance_m, {"target_distance_m": distance_m,
                            "bodies": {objective.body or zone["body"]: {"target_distance_m": distance_m}}}
    measure = zones.ring_excursion_m if objective.kind == "keep_in" else zones.ring_clearance_m
    per_body = {}
    for name in scored_bodies(objective, zone):
        body = zone_of(zone, name)
        if body["flights"]:
            ring = (body["mean_landing"]["east_m"], body["mean_landing"]["north_m"],
                    body["cep_m"][str(ZONE_LEVEL)])
            per_body[name] = measure(*ring, objective.polygons)
    key = "excursion_m" if objective.kind == "keep_in" else "clearance_m"
    metrics = {"bodies": {name: {key: v} for name, v in per_body.items()}}
    # a ring of 1 or 2 landings (0 m, half their separation) is no zone: behind every pointing with one
    degenerate = any(0 < zone_of(zone, name)["flights"] < MIN_ZONE_LANDINGS for name in per_body)
    if objective.kind == "keep_in":
        excursion_m = max(per_body.values())
        return (math.inf if degenerate else KEEP_IN_WEIGHT * excursion_m + distance_m,
                {"target_distance_m": distance_m, "excursion_m": excursion_m, **metrics})
    clearance_m = min(per_body.values())
    return math.inf if degenerate else -clearance_m, {"target_distance_m": None, "clearance_m": clearance_m, **metrics}


def parse_range(text: str, option: str, low: float, high: float) -> tuple[float, float]:
    """``"80:90"`` → (80.0, 90.0); ``"85"`` → (85.0, 85.0); degrees within [low, high]. Values
    may carry units, a unit after the last value applying to bare ones (``"1.4:1.5 rad"``)."""
    from srtfs.config.units import parse_option, split_number

    parts = [split_number(p) for p in str(text).split(":")]
    if len(parts) not in (1, 2) or not all(parts):
        raise InputError(f"{option}: expected degrees as LOW:HIGH or one value, got {text!r}")
    unit = parts[-1][1]
    values = [parse_option(f"{number} {own or unit}", "deg", option) for number, own in parts]
    if not all(map(math.isfinite, values)):
        raise InputError(f"{option}: expected degrees as LOW:HIGH or one value, got {text!r}")
    lo, hi = values[0], values[-1]
    if not (low <= lo <= hi <= high):
        raise InputError(f"{option}: {text!r} must satisfy {low:g} <= LOW <= HIGH <= {high:g}")
    return lo, hi


def coarse_grid(elevation_deg, azimuth_deg, azimuth_step_deg: float) -> list[tuple[float, float]]:
    """Elevations at the ends and middle of the range; azimuths every ``azimuth_step_deg``."""
    e_lo, e_hi = elevation_deg
    a_lo, a_hi = azimuth_deg
    elevations = [e_lo] if e_hi == e_lo else [e_lo, 0.5 * (e_lo + e_hi), e_hi]
    if a_hi - a_lo >= 360.0:
        azimuths = list(np.arange(a_lo, a_lo + 360.0 - 1e-9, azimuth_step_deg))
    elif a_hi == a_lo:
        azimuths = [a_lo]
    else:
        n = max(1, math.ceil((a_hi - a_lo) / azimuth_step_deg))
        azimuths = list(np.linspace(a_lo, a_hi, n + 1))
    return [(float(e), float(a)) for e in elevations for a in azimuths]


def _free(elevation_deg, azimuth_deg) -> list[bool]:
    return [elevation_deg[1] > elevation_deg[0], azimuth_deg[1] > azimuth_deg[0]]


def _refine(f, start, elevation_deg, azimuth_deg, step_deg, evaluations: int) -> dict:
    """Bounded Nelder–Mead over the free angles, from ``start`` (f memoises); returns
    {"evaluations": the refinement's objective calls, "converged": whether it met its tolerance}.

    With both angles free it searches the rail's tilt from vertical as a vector, (90° − e)
    (sin a, cos a) in degrees: the landing point is nearly linear in that vector, whereas near
    vertical a degree of azimuth moves the rail by only cos(e) of a degree, which stalls a
    simplex in (e, a)."""
    from scipy.optimize import minimize

    free = _free(elevation_deg, azimuth_deg)
    if not any(free):  # both angles fixed: nothing to search
        return {"evaluations": 0, "converged": True}
    if evaluations <= 0:
        return {"evaluations": 0, "converged": False}
    options = {"maxfev": evaluations, "xatol": REFINE_XATOL_DEG, "fatol": 0.5}
    if all(free):
        result = minimize(lambda x: f(*_pointing(x, start, elevation_deg, azimuth_deg)),
                          _tilt(start), method="Nelder-Mead",
                          options={**options, "initial_simplex": _tilt_simplex(start, step_deg[0])})
        return {"evaluations": int(result.nfev), "converged": bool(result.success)}
    periodic = azimuth_deg[1] - azimuth_deg[0] >= 360.0
    bounds_all = [elevation_deg, (None, None) if periodic else azimuth_deg]
    x0 = np.array([v for v, on in zip(start, free, strict=True) if on])
    bounds = [b for b, on in zip(bounds_all, free, strict=True) if on]
    steps = [min(step_deg[0], elevation_deg[1] - elevation_deg[0]), step_deg[1]]
    steps = [s for s, on in zip(steps, free, strict=True) if on]
    simplex = [x0] + [x0 + np.eye(x0.size)[i] * steps[i] * 0.5 for i in range(x0.size)]
    simplex = [np.clip(s, [b[0] if b[0] is not None else -np.inf for b in bounds],
                       [b[1] if b[1] is not None else np.inf for b in bounds]) for s in simplex]
    if x0.size == 1 and simplex[1][0] == x0[0]:
        simplex[1] = x0 - steps[0] * 0.5

    def objective(x):
        angles = list(start)
        it = iter(x)
        angles = [next(it) if on else a for a, on in zip(angles, free, strict=True)]
        return f(*angles)

    result = minimize(objective, x0, method="Nelder-Mead", bounds=bounds,
                      options={**options, "initial_simplex": np.array(simplex)})
    return {"evaluations": int(result.nfev), "converged": bool(result.success)}


def _aim(evaluator, value, start, aim, flown, elevation_deg, azimuth_deg,
         evaluations: int, body: str | None = None) -> tuple[int, bool]:
    """Newton steps on the mean landing point toward ``aim`` (east, north m) in tilt coordinates,
    the Jacobian fitted to the pointings ``flown`` so far and updated by Broyden's rule; stops
    within 0.5 m of the aim, on a step below 0.001°, or after ``evaluations`` batches. The
    landing point is a smooth, nearly linear function of the tilt (common random numbers), so
    a few batches land on the aim where a simplex creeps along the objective's cone. Returns
    (the batches flown, whether the landing point reached the aim). ``body``: whose landing
    point (None: the top stage's). A step to a pointing that loses more flights than the start
    (an upper stage its tilt inhibits) ends the steps there, the aim not reached: the landing
    point of the flights left is no landing of the batch, and the refinement takes over."""
    def landing(key) -> np.ndarray | None:
        m = zone_of(evaluator(*key), body)["mean_landing"]
        return None if m is None else np.array([m["east_m"], m["north_m"]])

    def lost(key) -> int:  # (the flights' failures: the top stage's status)
        return sum(evaluator(*key)["failures"].values())

    x, at = _tilt(start), landing(start)
    flown = [k for k in flown if landing(k) is not None]  # (a pointing that lost every flight: no landing)
    if at is None or len(flown) < 3:
        return 0, False
    tilts = np.array([_tilt(k) - x for k in flown])
    fit = np.linalg.lstsq(np.c_[tilts, np.ones(len(flown))], np.array([landing(k) for k in flown]),
                          rcond=None)[0]
    jac, used = fit[:2].T, 0
    while used < evaluations and np.hypot(*(aim - at)) > AIM_TOL_M:
        try:
            step = np.linalg.solve(jac, aim - at)
        except np.linalg.LinAlgError:
            break
        key = evaluator.key(*_pointing(x + step, start, elevation_deg, azimuth_deg))
        moved = _tilt(key) - x
        if np.hypot(*moved) < 10.0 ** -ANGLE_DECIMALS:
            break
        value(*key)
        used += 1
        now = landing(key)
        if now is None or lost(key) > lost(start):  # (a landing of fewer flights: off the smooth model,
            break                                    # and behind the start in the ranking: not reached)
        jac = jac + np.outer(now - at - jac @ moved, moved) / (moved @ moved)
        x, at = x + moved, now
    return used, bool(np.hypot(*(aim - at)) <= AIM_TOL_M)


def _tilt(pointing) -> np.ndarray:
    """(elevation, azimuth) deg → the tilt vector (90° − e)(sin a, cos a) deg."""
    tilt, azimuth = 90.0 - pointing[0], math.radians(pointing[1])
    return np.array([tilt * math.sin(azimuth), tilt * math.cos(azimuth)])


def _pointing(x, start, elevation_deg, azimuth_deg) -> tuple[float, float]:
    """A tilt vector back to (elevation, azimuth), held inside the searched ranges (the
    azimuth of a vertical rail: the start's)."""
    tilt = min(max(math.hypot(x[0], x[1]), 90.0 - elevation_deg[1]), 90.0 - elevation_deg[0])
    azimuth = math.degrees(math.atan2(x[0], x[1])) % 360.0 if math.hypot(x[0], x[1]) > 1e-9 else start[1]
    a_lo, a_hi = azimuth_deg
    if a_hi - a_lo < 360.0 and (azimuth - a_lo) % 360.0 > a_hi - a_lo:  # outside: the nearer end
        past_hi, before_lo = (azimuth - a_hi) % 360.0, (a_lo - azimuth) % 360.0
        azimuth = a_hi if past_hi <= before_lo else a_lo
    return 90.0 - tilt, azimuth


def _tilt_simplex(start, step_deg: float) -> np.ndarray:
    """The first simplex: the start and a step of half the elevation range east and north."""
    x0, half = _tilt(start), 0.5 * step_deg
    return np.array([x0, x0 + (half, 0.0), x0 + (0.0, half)])


def feasible_elevations(cfg, elevation_deg) -> tuple[float, float]:
    """The searched elevation range, shrunk so that the config's ``launch.elevation`` dispersion,
    centred on each candidate, never draws outside the key's valid range (0, 90] deg: with the
    example's normal of σ 0.5 deg (a ±5σ band) the search stops at 87.5 deg. A dispersion with
    its own mean or bounds does not follow the candidate and leaves the range as it is."""
    from srtfs.config.plausible import key_range
    from srtfs.config.uncertainty import _support

    lo, hi = (float(v) for v in elevation_deg)
    spec = cfg.uncertainty.dispersions.get("launch.elevation")
    if spec is None or spec.mean is not None or spec.mode is not None or spec.low is not None:
        return lo, hi
    nominal = float(cfg.launch.elevation)
    support = _support(spec, nominal)
    if support is None:
        return lo, hi
    below, above = nominal - support[0], support[1] - nominal
    valid = key_range(cfg, "launch.elevation")
    new_lo = max(lo, valid.low + below + (1e-9 if valid.low_open else 0.0))
    new_hi = min(hi, valid.high - above - (1e-9 if valid.high_open else 0.0))
    if new_lo > new_hi:
        raise InputError(f"uncertainty.dispersions.launch.elevation: its {support[2]} "
                         f"({below + above:g} deg wide) leaves no elevation in [{lo:g}, {hi:g}] deg "
                         f"whose draws stay in {valid.text('deg')}")
    return new_lo, new_hi


def optimize(cfg, objective: Objective, elevation_deg=(80.0, 90.0), azimuth_deg=(0.0, 360.0),
             flights: int | None = None, seed: int | None = None, workers: int | None = 1, *,
             azimuth_step_deg: float = 30.0, refine_evaluations: int = REFINE_EVALUATIONS,
             evaluator: LandingEvaluator | None = None) -> dict:
    """The best rail pointing and its landing zone, with the config's own pointing as baseline:
    the ``srtfs optimize --json`` object (SPEC §4)."""
    if evaluator is None:
        given = flights is not None
        flights = int(flights or min(cfg.simulation.flights, DEFAULT_FLIGHTS))
        if objective.kind != "target" and flights < MIN_ZONE_LANDINGS and cfg.uncertainty.design != "sobol":
            raise InputError(f"{'--flights' if given else 'simulation.flights'} {flights}: --"
                             f"{objective.kind.replace('_', '-')} weighs each pointing's CEP99 ring, which needs "
                             f"at least {MIN_ZONE_LANDINGS} landings; give --flights {MIN_ZONE_LANDINGS} or more")
        seed = int(cfg.simulation.seed if seed is None else seed)
        evaluator = LandingEvaluator(cfg, flights, seed, workers)
    for option, (lo, hi), bounds in (("--elevation", elevation_deg, (0.0, 90.0)),
                                     ("--azimuth", azimuth_deg, (-360.0, 720.0))):
        parse_range(f"{lo}:{hi}", option, *bounds)  # LOW <= HIGH within the bounds, as on the command line
    elevation_deg = feasible_elevations(cfg, elevation_deg)
    scores: dict[tuple[float, float], tuple[float, dict]] = {}

    def value(elev: float, azim: float) -> float:
        k = evaluator.key(elev, azim)
        if k not in scores:
            scores[k] = score(objective, evaluator(*k))
        return scores[k][0]

    baseline_key = evaluator.key(cfg.launch.elevation, cfg.launch.azimuth)
    value(*baseline_key)
    candidates = coarse_grid(elevation_deg, azimuth_deg, azimuth_step_deg)
    for elev, azim in candidates:
        value(elev, azim)
    best = min((evaluator.key(*c) for c in candidates), key=lambda k: scores[k][0])
    elev_step = (elevation_deg[1] - elevation_deg[0]) / 2 or 1.0
    aimed, reached = 0, False
    if objective.kind in ("target", "keep_in") and all(_free(elevation_deg, azimuth_deg)):
        aimed, reached = _aim(evaluator, value, best, np.array([objective.target_east_m,
                                                               objective.target_north_m]),
                              list(scores), elevation_deg, azimuth_deg,
                              max(refine_evaluations // 2, refine_evaluations - POLISH_EVALUATIONS),
                              objective.body)
        best = min(scores, key=lambda k: scores[k][0])
        elev_step = min(elev_step, 2.0 * AIMED_SIMPLEX_DEG) if aimed else elev_step
    if reached and objective.kind == "target":  # on the target: nothing left to refine
        refined = {"evaluations": 0, "converged": True}
    else:  # (a keep-in's best may lie off its centroid when the ring cannot fit: polish)
        left = refine_evaluations - aimed  # (on the centroid already: a short polish)
        refined = _refine(value, best, elevation_deg, azimuth_deg, (elev_step, azimuth_step_deg),
                          min(left, POLISH_EVALUATIONS) if reached else left)
        refined["converged"] = refined["converged"] or reached
    refined["evaluations"] += aimed
    searched = [k for k in scores if _in_range(k, elevation_deg, azimuth_deg)]
    best = min(searched, key=lambda k: scores[k][0])
    if math.isinf(scores[best][0]):
        _few_everywhere(objective, evaluator, searched, baseline_key)
        whose = f"the {objective.body or evaluator(*baseline_key)['body']}'s"
        raise RunError(f"optimize: {whose} flights failed at every pointing searched ({len(scores)} batches; "
                       f"at the config's: {_failed_text(evaluator(*baseline_key), objective.body)}); no "
                       "landing zone to choose from")
    baseline = {"launch.elevation": baseline_key[0], "launch.azimuth": baseline_key[1],
                **_entry(evaluator(*baseline_key), scores[baseline_key][1], objective.body)}
    return {
        "objective": objective.kind,
        "best": {"launch.elevation": best[0], "launch.azimuth": best[1]},
        **_entry(evaluator(*best), scores[best][1], objective.body),
        "evaluated": len(scores),
        "refine": {**refined, "limit": int(refine_evaluations)},
        "flights": evaluator.flights,
        "baseline": baseline,
    }


def _few_everywhere(objective: Objective, evaluator, searched, baseline_key) -> None:
    """RunError when every pointing searched ranked last for a ring of too few landings (some
    landed, fewer than ``MIN_ZONE_LANDINGS``): no zone to choose from, and more flights help."""
    if not any(zone_of(evaluator(*k), objective.body)["flights"] for k in searched):
        return  # (every flight lost everywhere: said by the caller)
    base = evaluator(*baseline_key)
    few = [n for n in scored_bodies(objective, base) if 0 < zone_of(base, n)["flights"] < MIN_ZONE_LANDINGS]
    name = (few or scored_bodies(objective, base))[0]
    one, lost = zone_of(base, name), sum(zone_of(base, name)["failures"].values())
    failed = f"; {_failed_text(base, name)}" if lost else ""
    raise RunError(f"optimize: the {name}'s CEP99 ring needs at least {MIN_ZONE_LANDINGS} successful landings, "
                   f"and it had fewer at every pointing searched ({len(searched)} batches; at the config's: "
                   f"{one['flights']} of {one['flights'] + lost}{failed}); fly more --flights")


def _failed_text(zone: dict, body: str | None) -> str:
    from srtfs.analysis.stats import failure_text

    return failure_text(zone_of(zone, body)["failures"]) or "no flight"


def _in_range(key, elevation_deg, azimuth_deg) -> bool:
    elev, azim = key
    a_lo, a_hi = azimuth_deg
    tol = 10.0 ** -ANGLE_DECIMALS
    inside_azimuth = (a_hi - a_lo >= 360.0) or ((azim - a_lo) % 360.0 <= a_hi - a_lo + tol) or (
        (azim - a_lo) % 360.0 >= 360.0 - tol)
    return elevation_deg[0] - tol <= elev <= elevation_deg[1] + tol and inside_azimuth


def _entry(zone: dict, metrics: dict, body: str | None = None) -> dict:
    """A pointing's landing zone of ``body`` (None: the top stage; of its successful flights:
    ``succeeded``) and its failures by reason (an inhibited upper stage, a drawn failure: the
    zone leaves them out). A multi-stage batch adds ``body`` (that name) and ``bodies``: every
    body's zone and failures, top stage first, with its measure where the objective weighs it."""
    aimed = zone_of(zone, body)
    weighed = metrics.get("bodies", {})
    metrics = {k: v for k, v in metrics.items() if k != "bodies"}
    out = {"mean_landing": aimed["mean_landing"], **metrics, "cep_m": aimed["cep_m"],
           "succeeded": aimed["flights"], "failures": aimed["failures"]}
    if zone["bodies"]:
        out["body"] = body or zone["body"]
        out["bodies"] = {}
        for name in (zone["body"], *zone["bodies"]):
            one = zone_of(zone, name)
            out["bodies"][name] = {"mean_landing": one["mean_landing"], "cep_m": one["cep_m"],
                                   "succeeded": one["flights"], "failures": one["failures"],
                                   **weighed.get(name, {})}
    return out
