"""The airframe of an OpenRocket design for our Barrowman and drag build-up, and its drag files.

Our geometry has one nose, one fin set and one boattail on a body of one diameter; whatever
else the design holds is approximated and said in the notes. CD against Mach comes from our
drag build-up (``srtfs.core.barrowman.drag_buildup``, with the design's surface finish) plus
OpenRocket's launch-lug and rail-button pressure drag, or, with ``drag_from_simulation``, from a
stored simulation's own ``Drag coefficient`` against ``Mach number``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from srtfs.core import barrowman as bm
from srtfs.core.atmosphere import dynamic_viscosity_pa_s, standard_atmosphere
from srtfs.formats.openrocket import Placed, Simulation, walk
from srtfs.formats.openrocket.layout import (
    fin_count,
    fin_points,
    polygon_area_centroid,
    profile,
    shape_of,
)

# OpenRocket ExternalComponent.Finish: roughness in metres.
FINISH_ROUGHNESS_M = {
    "rough": 500e-6, "roughunfinished": 250e-6, "unfinished": 150e-6, "normal": 60e-6,
    "smooth": 20e-6, "optimum": 5e-6, "polished": 2e-6, "finishpolished": 0.5e-6, "mirror": 0.0,
}
# OpenRocket RailButtonCalc: CD of a button against the local Mach number.
_BUTTON_MACH = [0.0, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 1.0, 1.6, 2.0, 2.8, 100.0]
_BUTTON_CD = [1.2, 1.22, 1.25, 1.3, 1.4, 1.5, 1.6, 2.1, 1.5, 1.45, 1.33, 1.33]
DRAG_MACH = np.unique(np.concatenate([np.arange(0.0, 1.5, 0.02), np.arange(1.5, 3.0001, 0.1)]))
MIN_MACH = 0.01
_NOSE_SHAPES = {"conical": "conical", "ogive": "ogive", "ellipsoid": "elliptical",
                "parabolic": "parabolic", "haack": "haack"}


@dataclass
class Airframe:
    """The config's ``rocket`` geometry (SI) and what was approximated to get it."""

    diameter_m: float
    length_m: float
    nose: dict
    fins: dict | None
    boattail: dict | None
    roughness_m: float
    lugs: list[Placed] = field(default_factory=list, repr=False)
    buttons: list[Placed] = field(default_factory=list, repr=False)
    notes: list[str] = field(default_factory=list)
    fin_section: str = "square"  # OpenRocket cross-section of the fins in the geometry
    extra_fins: list[tuple[dict, str]] = field(default_factory=list)  # a stack's other fin sets

    def geometry(self) -> dict:
        """The config's ``rocket.geometry``, without ``roughness``: the import writes a CD
        table (the build-up with the design's finish), so srtfs's build-up, its only reader,
        does not run."""
        out = {"nose": dict(self.nose)}
        if self.fins:
            out["fins"] = dict(self.fins)
        if self.boattail:
            out["boattail"] = dict(self.boattail)
        return out

    def core(self) -> bm.Airframe:
        d, nose = self.diameter_m, self.nose
        core_nose = bm.Nose(nose["shape"], nose["length"], d, nose.get("shape_parameter"))
        fins = None
        if self.fins:
            f = self.fins
            fins = bm.Fins(f["count"], f["root_chord"], f["tip_chord"], f["span"], f["sweep"],
                           f["position"], f["thickness"], d)
        tail = None
        if self.boattail:
            b = self.boattail
            tail = bm.Boattail(b["length"], d, b["aft_diameter"], b["position"])
        return bm.Airframe(d, self.length_m, core_nose, fins, tail, self.roughness_m)


def _nose(node: Placed, notes: list[str]) -> dict:
    part = node.part
    shape = shape_of(part)
    param = part.number("shapeparameter")
    out = {"length": part.number("length")}
    if not out["length"] > 0.0:  # (the drag build-up and Barrowman need a nose to measure)
        raise part.refuse(f"<length> {out['length']:g} m: a nose cone needs a length above 0")
    if shape == "haack":
        out["shape"] = "von_karman" if param < 1e-6 else "haack"
        if param >= 1e-6:
            out["shape_parameter"] = param
    elif shape == "parabolic":
        out.update(shape="parabolic", shape_parameter=param)
    elif shape == "ogive":
        out["shape"] = "ogive"
        if param < 1 - 1e-6:
            notes.append(f"nose '{part.name}': secant ogive (parameter {param:g}) flown as a "
                         "tangent ogive")
    elif shape == "power":
        # Power series r ~ x^n: the volume ratio 1/(2n+1) picks the nearest of our shapes.
        ratio = 1 / (2 * param + 1) if param > 0 else 1.0
        shapes = {"conical": 1 / 3, "parabolic": 8 / 15, "elliptical": 2 / 3}
        out["shape"] = min(shapes, key=lambda s: abs(shapes[s] - ratio))
        notes.append(f"nose '{part.name}': power series (n = {param:g}) flown as "
                     f"{out['shape']} (closest volume, hence CP)")
    else:
        out["shape"] = _NOSE_SHAPES.get(shape, "conical")
    if part.flag("isflipped"):
        notes.append(f"nose '{part.name}' is flipped (a tail cone): its aerodynamics are not modelled")
    return out


def _fin_dict(node: Placed, body_radius_m: float, notes: list[str]) -> dict:
    part = node.part
    count = fin_count(part)
    thickness = part.number("thickness")
    if part.kind == "trapezoidfinset":
        root, tip = part.number("rootchord"), part.number("tipchord")
        sweep, span = part.number("sweeplength"), part.number("height")
    else:
        points = fin_points(part)
        area, _, _ = polygon_area_centroid(points)
        root = node.length_m
        span = max(y for _, y in points)
        tip = max(2 * area / span - root, 0.0) if span > 0 else 0.0
        if part.kind == "freeformfinset":  # to the leading point of the outermost edge
            sweep = min(x for x, y in points if y >= span - 1e-9)
        else:  # elliptical: symmetric about the mid-chord
            sweep = (root - tip) / 2
        notes.append(
            f"fins '{part.name}': {part.kind.replace('finset', '')} fins approximated by a "
            f"trapezoid of the same root chord, span and area (tip chord {tip:.4g} m, sweep "
            f"{sweep:.4g} m)"
        )
    if not (root > 0.0 and span > 0.0):
        raise part.refuse(f"fins of no size (root chord {root:g} m, span {span:g} m)")
    if abs(part.number("cant")) > 1e-9:
        notes.append(f"fins '{part.name}': cant {part.number('cant'):g} deg ignored (no roll)")
    if body_radius_m <= 0:
        notes.append(f"fins '{part.name}': not on a body tube")
    return {"count": count, "root_chord": root, "tip_chord": tip, "span": span,
            "sweep": sweep, "position": node.x_m, "thickness": thickness}


def _roughness(bodies: list[Placed], notes: list[str]) -> float:
    finishes: dict[str, float] = {}
    for node in bodies:
        finish = (node.part.text("finish") or "normal").lower()
        if finish not in FINISH_ROUGHNESS_M:
            raise node.part.refuse(f"<finish> {finish!r} is none of OpenRocket's ({', '.join(FINISH_ROUGHNESS_M)})")
        finishes[finish] = finishes.get(finish, 0.0) + node.length_m
    if not finishes:
        return FINISH_ROUGHNESS_M["normal"]
    finish = max(finishes, key=finishes.get)
    if len(finishes) > 1:
        notes.append(f"surface finish: mixed ({', '.join(sorted(finishes))}); the longest, "
                     f"'{finish}', is used for the whole body")
    return FINISH_ROUGHNESS_M[finish]


def airframe(tree: Placed, every_fin: bool = False) -> Airframe:
    """Our geometry from a placed tree (a stage, or a stack of stages under one root).

    ``every_fin``: the fin sets other than the largest go to ``extra_fins`` (a stack's tables
    sum every fin set) instead of being noted as left out."""
    notes: list[str] = []
    nodes = list(walk(tree))
    bodies = [n for n in nodes if n.kind in ("nosecone", "transition", "bodytube")]
    radii = [max(profile(n.part).fore_m, profile(n.part).aft_m) for n in bodies]
    diameter = 2 * max(radii)
    length = sum(n.length_m for n in bodies)
    noses = [n for n in bodies if n.kind == "nosecone"]
    nose = _nose(noses[0], notes) if noses else {"shape": "conical", "length": 1e-3}
    for other in noses[1:]:  # (a flipped one aft: a tail cone)
        how = " (flipped: a tail cone)" if other.part.flag("isflipped") else ""
        notes.append(f"nose cone '{other.part.name}'{how}: a second nose cone, not in the Barrowman "
                     "geometry (its mass counts)")
    if noses and 2 * profile(noses[0].part).aft_m < diameter * (1 - 1e-6):
        notes.append("nose base is narrower than the widest body: Barrowman uses the widest")
    fin_nodes = [n for n in nodes if n.kind.endswith("finset")]
    fins, extra = None, []
    if fin_nodes:
        largest = max(fin_nodes, key=lambda n: polygon_area_centroid(fin_points(n.part))[0]
                      * n.part.number("fincount", 1))
        fins = _fin_dict(largest, _radius_at(largest), notes)
        section = (largest.part.text("crosssection") or "square").lower()
        for other in fin_nodes:
            if other is not largest and every_fin:
                extra.append((_fin_dict(other, _radius_at(other), notes),
                              (other.part.text("crosssection") or "square").lower()))
            elif other is not largest:
                notes.append(f"fins '{other.part.name}': a second fin set; only "
                             f"'{largest.part.name}' is in the Barrowman geometry (its mass counts)")
    boattail = None
    for index, node in enumerate(bodies):
        if node.kind != "transition":
            continue
        fore, aft = profile(node.part).fore_m, profile(node.part).aft_m
        last = index == len(bodies) - 1
        if last and aft < fore and boattail is None:
            boattail = {"length": node.length_m, "aft_diameter": 2 * aft, "position": node.x_m}
            if abs(2 * fore - diameter) > 1e-6:
                notes.append(f"boattail '{node.part.name}': starts at {2 * fore:.4g} m, flown "
                             f"from the body diameter {diameter:.4g} m")
        else:
            notes.append(f"transition '{node.part.name}' ({2 * fore:.4g} m to {2 * aft:.4g} m) "
                         "is not in the Barrowman geometry (one diameter, one boattail)")
    widths = {round(2 * r, 6) for n, r in zip(bodies, radii, strict=False) if n.kind == "bodytube"}
    if len(widths) > 1:
        notes.append(f"body tubes of several diameters ({', '.join(f'{w:g}' for w in sorted(widths))}"
                     f" m): Barrowman uses one body of {diameter:.4g} m")
    for node in nodes:
        if node.part.text("overridecd") is not None:
            notes.append(f"'{node.part.name}': OpenRocket CD override {node.part.text('overridecd')} "
                         "not in the drag build-up (--drag-from-simulation takes OpenRocket's CD)")
    lugs = [n for n in nodes if n.kind == "launchlug"]
    buttons = [n for n in nodes if n.kind == "railbutton"]
    frame = Airframe(diameter, length, nose, fins, boattail, _roughness(bodies, notes),
                     lugs, buttons, notes)
    if fins:
        frame.fin_section = section
    frame.extra_fins = extra
    return frame


def _radius_at(fin: Placed) -> float:
    parent = fin.parent
    return profile(parent.part).radius_m(fin.x_m - parent.x_m) if parent else 0.0


def _fin_edge_correction(frame: Airframe, mach: np.ndarray, ref_m2: float) -> np.ndarray:
    """OpenRocket's rounded/airfoil fin edges less the square edges of our build-up.

    Round leading edge (1 - M^2)^-0.417 - 1 (M < 0.9), 1 - 1.785 (M - 0.9) (M < 1),
    1.214 - 0.502/M^2 + 0.1095/M^4 beyond, times cos^2 of the leading-edge sweep; trailing
    edge: half the base drag (rounded), none (airfoil). OpenRocket ``FinSetCalc``.
    """
    if not frame.fins or frame.fin_section == "square":
        return np.zeros_like(mach)
    f = frame.fins
    cos2 = f["span"] ** 2 / (f["span"] ** 2 + f["sweep"] ** 2)
    m = np.minimum(mach, 0.9 - 1e-9)
    rounded = np.where(
        mach < 0.9, (1 - m**2) ** -0.417 - 1,
        np.where(mach < 1, 1 - 1.785 * (mach - 0.9),
                 1.214 - 0.502 / np.maximum(mach, 1) ** 2 + 0.1095 / np.maximum(mach, 1) ** 4),
    )
    base = bm.base_drag_coefficient(mach)
    trailing = base / 2 if frame.fin_section == "rounded" else 0.0
    square = 0.85 * bm.stagnation_pressure_ratio(mach) * cos2 + base
    area = f["count"] * f["span"] * f["thickness"] / ref_m2
    return (rounded * cos2 + trailing - square) * area


def _air(elevation_m: float) -> tuple[float, float]:
    t, _, rho, a = (float(np.asarray(v).ravel()[0]) for v in standard_atmosphere(elevation_m))
    return a, float(dynamic_viscosity_pa_s(t)) / rho


def _extras_cd(frame: Airframe, mach: np.ndarray, a_mps: float, nu_m2ps: float) -> np.ndarray:
    """OpenRocket's launch-lug, rail-button and fin-edge pressure drag, on our reference area."""
    ref = math.pi * frame.diameter_m**2 / 4
    stagnation = 0.85 * bm.stagnation_pressure_ratio(mach)
    base = bm.base_drag_coefficient(mach)
    cd = _fin_edge_correction(frame, mach, ref)
    for lug in frame.lugs:
        r, t = lug.part.number("radius"), lug.part.number("thickness")
        count = int(lug.part.number("instancecount", 1) or 1)
        frontal = math.pi * (r**2 - max(r - t, 0.0) ** 2) * count
        cd += 0.7 * (stagnation + base) * frontal / ref
    for button in frame.buttons:
        part = button.part
        od, idia, height = part.number("outerdiameter"), part.number("innerdiameter"), part.number("height")
        inner_h = max(height - part.number("flangeheight") - part.number("baseheight"), 0.0)
        area = height * od - (od - idia) * inner_h
        count = int(part.number("instancecount", 1) or 1)
        x = max(button.x_m, 1e-3)
        total = np.zeros_like(mach)
        for i in range(count):
            xi = x + i * part.number("instanceseparation")
            rex = np.maximum(mach, MIN_MACH) * a_mps * xi / nu_m2ps
            delta = 0.37 * xi / rex**0.2  # boundary-layer thickness
            local = np.where(height > delta, (height - 0.5 * delta) / height, 0.5 * height / delta)
            total += np.interp(mach * local, _BUTTON_MACH, _BUTTON_CD) * local**2
        cd += total / count * stagnation * area * count / ref
    return cd


def buildup_cd(frame: Airframe, elevation_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(Mach, CD) from our drag build-up plus lugs and buttons, at the site's air."""
    a_mps, nu = _air(elevation_m)
    mach = np.maximum(DRAG_MACH, MIN_MACH)
    cd_off, _ = bm.drag_buildup(frame.core(), mach, speed_of_sound_mps=a_mps,
                                kinematic_viscosity_m2ps=nu)
    return DRAG_MACH, cd_off + _extras_cd(frame, mach, a_mps, nu)


def _core_fins(f: dict, d: float) -> bm.Fins:
    return bm.Fins(f["count"], f["root_chord"], f["tip_chord"], f["span"], f["sweep"],
                   f["position"], f["thickness"], d)


def stack_tables(frame: Airframe, elevation_m: float, cd: np.ndarray | None = None) -> dict:
    """A stack's tables on ``DRAG_MACH``: CD (the build-up, or ``cd`` given), CN_alpha and CP
    (from the stack's nose tip) summed over the nose, every fin set and the boattail, on the
    reference area of ``frame.diameter_m``.

    Each further fin set adds its normal force (Barrowman, with body interference) at its own
    CP, and its friction and edge drag: the build-up with that fin set less the build-up
    without fins (the body terms cancel)."""
    mach = np.maximum(DRAG_MACH, MIN_MACH)
    d = frame.diameter_m
    nf = bm.normal_force(frame.core(), mach)
    cn, moment = nf.cn_alpha_per_rad.copy(), nf.cn_alpha_per_rad * nf.cp_m
    if cd is None:
        _, cd = buildup_cd(frame, elevation_m)
        cd = cd.copy()
        a_mps, nu = _air(elevation_m)
        kwargs = dict(speed_of_sound_mps=a_mps, kinematic_viscosity_m2ps=nu)
        bare = replace(frame, fins=None, extra_fins=[])
        bare_cd, _ = bm.drag_buildup(bare.core(), mach, **kwargs)
        for fins, section in frame.extra_fins:
            one = replace(frame, fins=fins, fin_section=section, extra_fins=[])
            with_cd, _ = bm.drag_buildup(one.core(), mach, **kwargs)
            ref = math.pi * d**2 / 4
            cd += with_cd - bare_cd + _fin_edge_correction(one, mach, ref)
    for fins, _ in frame.extra_fins:
        core = _core_fins(fins, d)
        extra_cn = bm.fin_cn_alpha_per_rad(core, d, mach)
        cn, moment = cn + extra_cn, moment + extra_cn * bm.fin_cp_m(core)
    return {"mach": DRAG_MACH, "cd": np.asarray(cd, float), "cn_alpha": cn, "cp": moment / cn}


def simulation_cd(sim: Simulation, t_from: float = -math.inf,
                  t_to: float = math.inf) -> tuple[np.ndarray, np.ndarray] | None:
    """(Mach, CD) of a stored simulation's ascent (before apogee), binned by Mach; only the
    samples from ``t_from`` to ``t_to`` (one configuration of a multi-stage flight)."""
    series = sim.series
    if not {"Mach number", "Drag coefficient", "Time"} <= set(series):
        return None
    t, mach, cd = series["Time"], series["Mach number"], series["Drag coefficient"]
    apogee = next((time for time, kind in sim.events if kind == "apogee"), t[-1])
    deploy = next((time for time, kind in sim.events if kind == "recoverydevicedeployment"), t[-1])
    keep = (t <= min(apogee, deploy)) & np.isfinite(mach) & np.isfinite(cd) & (mach > 0)
    keep &= (t > t_from) & (t < t_to)
    if keep.sum() < 2:
        return None
    mach, cd = mach[keep], cd[keep]
    edges = np.unique(np.round(mach, 2))
    out_m, out_cd = [], []
    for m in edges:
        near = np.abs(np.round(mach, 2) - m) < 1e-9
        out_m.append(float(m))
        out_cd.append(float(np.mean(cd[near])))
    mach_out, cd_out = np.array(out_m), np.array(out_cd)
    if mach_out[0] > 0:
        mach_out, cd_out = np.concatenate([[0.0], mach_out]), np.concatenate([[cd_out[0]], cd_out])
    return mach_out, cd_out
