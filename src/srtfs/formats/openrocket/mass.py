"""Mass, CG and pitch inertia of an OpenRocket design, component by component, as OpenRocket
weighs them (facts from its ``SymmetricComponent``, ``Transition``, ``BodyTube``,
``RingComponent``, ``FinSet``, ``LaunchLug``, ``RailButton``, ``MassObject``, ``Parachute``,
``Streamer``, ``ShockCord`` and ``MassCalculation`` sources).

Materials: bulk densities (kg/m^3) times volume; surface densities (kg/m^2) times canopy area;
line densities (kg/m) times cord or shroud length. Overrides: a component's override mass
replaces its own (with "override subcomponents" it stands for its whole subtree's mass, while
the parts keep their own inertias at their own masses, as OpenRocket's ``MassCalculation``
does; an assembly's override sits at its children's CG); an override CG is measured from the component's front
(with "override subcomponents" the subtree's mass moves there too). Pitch inertia is about
an axis through the CG, perpendicular to the rocket axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from srtfs.formats.openrocket.layout import (
    MIN_FEATURE_M,
    Placed,
    body_radius_at_m,
    end_radii_m,
    fin_count,
    fin_points,
    is_filled,
    polygon_area_centroid,
    profile,
    ring_radii_m,
)

DIVISIONS = 128  # OpenRocket SymmetricComponent.DIVISIONS
CROSS_SECTION_VOLUME = {"square": 1.0, "rounded": 0.99, "airfoil": 0.85}  # FinSet.CrossSection


@dataclass(frozen=True)
class Body:
    """A point mass with its own pitch inertia about its CG. ``weightless``: counted in the
    pitch inertia (its own and, with its mass, the parallel-axis term) but not in the mass or
    CG, as OpenRocket counts the parts an override with "override subcomponents" stands for."""

    mass_kg: float
    x_m: float
    inertia_kgm2: float = 0.0
    weightless: bool = False


@dataclass
class MassProperties:
    mass_kg: float
    cg_m: float
    pitch_inertia_kgm2: float  # about the CG
    bodies: list[Body] = field(default_factory=list, repr=False)


def combine(bodies: list[Body]) -> MassProperties:
    weighed = [b for b in bodies if not b.weightless]
    mass = sum(b.mass_kg for b in weighed)
    if mass <= 0:
        return MassProperties(0.0, 0.0, 0.0, bodies)
    cg = sum(b.mass_kg * b.x_m for b in weighed) / mass
    inertia = sum(b.inertia_kgm2 + b.mass_kg * (b.x_m - cg) ** 2 for b in bodies)
    return MassProperties(mass, cg, inertia, bodies)


# --- each component's own mass (x from its front) --------------------------------------------------


def _density(node: Placed, tag: str = "material") -> float:
    material = node.part.material(tag)
    return material.density if material is not None else 0.0


def _ring(outer: float, inner: float, length: float, density: float, x0: float) -> Body:
    mass = math.pi * max(outer**2 - inner**2, 0.0) * length * density
    inertia = mass * (3 * (outer**2 + inner**2) + length**2) / 12
    return Body(mass, x0 + length / 2, inertia)


def outer_samples(prof) -> tuple[np.ndarray, np.ndarray]:
    """(x, outer radius) at OpenRocket's ``DIVISIONS`` + 1 stations along a symmetric component."""
    x = np.linspace(0.0, prof.length_m, DIVISIONS + 1)
    return x, np.array([prof.radius_m(v) for v in x])


def _symmetric(node: Placed) -> Body:
    """Shell (or filled solid) of revolution by OpenRocket's 128 frusta, plus shoulders."""
    part, prof = node.part, profile(node.part)
    length, density = prof.length_m, _density(node)
    thickness, filled = part.number("thickness"), is_filled(part)
    bodies = []
    if length > 0:
        x, r = outer_samples(prof)
        dx = np.diff(x)
        r1o, r2o = r[:-1], r[1:]
        height = thickness * np.hypot(r2o - r1o, dx) / dx
        r1i = np.zeros_like(r1o) if filled else np.maximum(r1o - height, 0.0)
        r2i = np.zeros_like(r2o) if filled else np.maximum(r2o - height, 0.0)

        def frustum(a, b):
            sq = a * a + a * b + b * b
            vol = dx * sq
            with np.errstate(invalid="ignore", divide="ignore"):
                cg = np.where(sq > 0, dx * (a * a + 2 * a * b + 3 * b * b) / (4 * sq), dx / 2)
            return vol * math.pi / 3, cg

        v_out, c_out = frustum(r1o, r2o)
        v_in, c_in = frustum(r1i, r2i)
        dv = v_out - v_in
        with np.errstate(invalid="ignore", divide="ignore"):
            dcg = np.where(dv > 0, (c_out * v_out - c_in * v_in) / dv, dx / 2)
        xs = x[:-1] + dcg
        ro2 = ((r1o + r2o) / 2) ** 2
        ri2 = ((r1i + r2i) / 2) ** 2
        masses = dv * density
        own = masses * ((ro2 + ri2) / 4 + dx**2 / 12)
        bodies += [Body(float(m), node.x_m + float(p), float(i)) for m, p, i in zip(masses, xs, own, strict=False)]
    for end in ("fore", "aft"):
        s_len = part.number(f"{end}shoulderlength")
        if s_len <= MIN_FEATURE_M:
            continue
        s_r, s_t = part.number(f"{end}shoulderradius"), part.number(f"{end}shoulderthickness")
        inner = max(s_r - s_t, 0.0)
        start = -s_len if end == "fore" else length
        bodies.append(_ring(s_r, inner, s_len, density, node.x_m + start))
        if part.flag(f"{end}shouldercapped"):
            cap_x = start if end == "fore" else start + s_len - s_t
            bodies.append(_ring(inner, 0.0, s_t, density, node.x_m + cap_x))
    props = combine(bodies)
    return Body(props.mass_kg, props.cg_m if props.mass_kg > 0 else node.x_m + length / 2,
                props.pitch_inertia_kgm2)


def _fins(node: Placed) -> Body:
    part = node.part
    count = fin_count(part)
    thickness, density = part.number("thickness"), _density(node)
    section = CROSS_SECTION_VOLUME.get((part.text("crosssection") or "square").lower(), 1.0)
    area, cx, cy = polygon_area_centroid(fin_points(part))
    fin = [Body(area * thickness * section * density, cx)]
    tab_h, tab_l = part.number("tabheight"), part.number("tablength")
    if tab_h > 0 and tab_l > 0:
        fin.append(Body(tab_h * tab_l * thickness * density, _tab_front_m(node) + tab_l / 2))
    fillet = part.number("filletradius")
    body_r = body_radius_at_m(node.parent, node.x_m - node.parent.x_m) if node.parent else 0.0
    if fillet > 0 and body_r > 0:
        hyp = fillet + body_r
        inner_a, outer_a = math.asin(fillet / hyp), math.acos(fillet / hyp)
        section_area = 2 * (math.tan(outer_a) * fillet**2 / 2 - outer_a * fillet**2 / 2
                            - inner_a * body_r**2 / 2)
        fin.append(Body(section_area * node.length_m * _density(node, "filletmaterial"),
                        node.length_m / 2))
    one = combine(fin)
    span = max((y for _, y in fin_points(part)), default=0.0)
    arm = body_r + cy
    inertia = one.mass_kg * count * ((node.length_m**2 + span**2) / 12 + arm**2 / 2)
    return Body(one.mass_kg * count, node.x_m + one.cg_m, inertia)


def _tab_front_m(node: Placed) -> float:
    el = node.part.element.find("tabposition")
    offset = float(el.text) if el is not None and el.text else 0.0
    relative = (el.get("relativeto", "front") if el is not None else "front").lower()
    tab_l, fin_l = node.part.number("tablength"), node.length_m
    if "center" in relative or "middle" in relative:
        return offset + (fin_l - tab_l) / 2
    if "end" in relative or "bottom" in relative:
        return offset + fin_l - tab_l
    return offset


def _instances(node: Placed) -> tuple[int, float]:
    return int(node.part.number("instancecount", 1) or 1), node.part.number("instanceseparation")


def _ring_component(node: Placed) -> Body:
    outer, inner = ring_radii_m(node)
    count, separation = _instances(node)
    if node.kind == "innertube":
        count, separation = cluster_count(node.part.text("clusterconfiguration")), 0.0
    one = _ring(outer, inner, node.length_m, _density(node), node.x_m)
    bodies = [Body(one.mass_kg, one.x_m + i * separation, one.inertia_kgm2) for i in range(count)]
    return _as_body(combine(bodies))


CLUSTERS = {"single": 1, "double": 2, "3-row": 3, "3-ring": 3, "4-row": 4, "4-ring": 4,
            "5-ring": 5, "6-ring": 6, "7-ring": 7, "8-ring": 8, "9-ring": 9, "1-2-1": 4,
            "2-2-2": 6, "3-3": 6, "1-6": 7, "1-8": 9}


def cluster_count(name: str | None) -> int:
    return CLUSTERS.get((name or "single").lower(), 1)


def _as_body(props: MassProperties) -> Body:
    return Body(props.mass_kg, props.cg_m, props.pitch_inertia_kgm2)


def _lug(node: Placed) -> Body:
    part = node.part
    r, t = part.number("radius"), part.number("thickness")
    count, separation = _instances(node)
    mass = node.length_m * math.pi * (r**2 - max(r - t, 0.0) ** 2) * count * _density(node)
    return Body(mass, node.x_m + node.length_m / 2 + separation * (count - 1) / 2)


def _rail_button(node: Placed) -> Body:
    part = node.part
    od, idia = part.number("outerdiameter"), part.number("innerdiameter")
    height, base, flange = part.number("height"), part.number("baseheight"), part.number("flangeheight")
    screw = part.number("screwheight")
    inner_h = max(height - flange - base, 0.0)
    volume = math.pi * ((od / 2) ** 2 * (flange + base) + (idia / 2) ** 2 * inner_h
                        + 2 / 3 * (od / 2) ** 2 * screw)
    count, separation = _instances(node)
    return Body(volume * count * _density(node), node.x_m + separation * (count - 1) / 2)


def _mass_object(node: Placed) -> Body:
    part = node.part
    kind = part.kind
    if kind == "masscomponent":
        mass = part.number("mass")
    elif kind == "shockcord":
        mass = part.number("cordlength") * _density(node)
    elif kind == "parachute":
        area = math.pi * (part.number("diameter") / 2) ** 2
        lines = part.number("linecount") * part.number("linelength") * _density(node, "linematerial")
        mass = area * _density(node) + lines
    else:  # streamer
        mass = part.number("striplength") * part.number("stripwidth") * _density(node)
    radius, length = part.number("packedradius"), node.length_m
    return Body(mass, node.x_m + length / 2, mass * (3 * radius**2 + length**2) / 12)


def own_body(node: Placed) -> Body | None:
    """The component's own mass (children excluded); None for assemblies."""
    kind = node.kind
    if kind in ("nosecone", "transition"):
        return _symmetric(node)
    if kind == "bodytube":
        r = end_radii_m(node.part)[0]
        inner = 0.0 if is_filled(node.part) else max(r - node.part.number("thickness"), 0.0)
        return _ring(r, inner, node.length_m, _density(node), node.x_m)
    if kind in ("trapezoidfinset", "ellipticalfinset", "freeformfinset"):
        return _fins(node)
    if kind in ("innertube", "tubecoupler", "centeringring", "bulkhead", "engineblock"):
        return _ring_component(node)
    if kind == "launchlug":
        return _lug(node)
    if kind == "railbutton":
        return _rail_button(node)
    if kind in ("masscomponent", "shockcord", "parachute", "streamer"):
        return _mass_object(node)
    return None


# --- overrides and the tree --------------------------------------------------------------------------


def _override(node: Placed, what: str) -> tuple[float | None, bool]:
    part = node.part
    value = part.text(f"override{what}")
    if value is None:
        return None, False
    number = part.checked(f"override{what}", value)
    sub = part.text(f"overridesubcomponents{what}")
    sub = part.text("overridesubcomponents") if sub is None else sub
    return number, (sub or "").lower() == "true"


def structure(node: Placed) -> MassProperties:
    """Mass, CG and inertia of a component and everything under it (no motors)."""
    children: list[Body] = []
    for child in node.children:
        children += structure(child).bodies
    own = own_body(node)
    own_bodies = [] if own is None or own.mass_kg <= 0 else [own]
    override_mass, sub_mass = _override(node, "mass")
    override_cg, sub_cg = _override(node, "cg")
    if override_mass is not None:
        if own is None:  # an assembly: the override sits at its children's CG
            kids = combine(children)
            own_bodies = [Body(override_mass, kids.cg_m if kids.mass_kg > 0 else node.x_m)]
        else:
            scale = override_mass / own.mass_kg if own.mass_kg > 0 else 0.0
            inertia = own.inertia_kgm2 * scale if scale else override_mass * node.length_m**2 / 12
            own_bodies = [Body(override_mass, own.x_m, inertia)]
        if sub_mass:  # the parts weigh nothing more but keep their inertias (MassCalculation)
            children = [replace(b, weightless=True) for b in children]
    if override_cg is not None:
        target = node.x_m + override_cg
        own_bodies = [Body(b.mass_kg, target, b.inertia_kgm2) for b in own_bodies]
        kids = combine(children)
        if sub_cg and kids.mass_kg > 0:
            shift = target - kids.cg_m
            children = [b if b.weightless else Body(b.mass_kg, b.x_m + shift, b.inertia_kgm2)
                        for b in children]
    return combine(own_bodies + children)


def overrides(node: Placed) -> list[str]:
    """'name: mass 0.1 kg (subcomponents)' for every override in a tree, for the notes."""
    out = []
    for what, unit in (("mass", "kg"), ("cg", "m from its front")):
        value, sub = _override(node, what)
        if value is not None:
            scope = " for it and its subcomponents" if sub else ""
            out.append(f"{node.part.name}: {what} overridden to {value:g} {unit}{scope}")
    for child in node.children:
        out += overrides(child)
    return out
