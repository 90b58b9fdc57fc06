"""Where each OpenRocket component sits and what shape it has, as OpenRocket defines them.

Positions are metres from the nose tip, aft positive. Body components (nose cones,
transitions, body tubes) follow one another inside each stage, stages follow one another;
every other component is placed against its parent by its axial method (top, middle, bottom,
absolute, after). Automatic radii are resolved as OpenRocket does when it flies: a body
component's from its neighbours (the value saved after ``auto`` can be stale), a ring's outer
from its parent's inner radius, a centering ring's inner from the largest inner tube it
overlaps. Facts from
OpenRocket's ``RocketComponent``, ``AxialMethod``, ``Transition``, ``RingComponent`` sources.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from srtfs.formats.openrocket.reader import BODY_KINDS, Design, Part

CLIP_PRECISION_M = 1e-4  # OpenRocket Transition.CLIP_PRECISION
MIN_FEATURE_M = 1e-3  # OpenRocket Transition.MINFEATURE: shorter shoulders are ignored
CLIPPABLE = ("ellipsoid", "power", "haack")
DEFAULT_RADIUS_M = 0.025  # OpenRocket SymmetricComponent.DEFAULT_RADIUS: an unresolvable auto


@dataclass
class Placed:
    part: Part
    x_m: float  # front of the component from the nose tip
    length_m: float
    stage: int
    parent: Placed | None = field(default=None, repr=False)
    children: list[Placed] = field(default_factory=list, repr=False)

    @property
    def kind(self) -> str:
        return self.part.kind


def part_length_m(part: Part) -> float:
    kind = part.kind
    if kind in ("trapezoidfinset", "ellipticalfinset"):
        return part.number("rootchord")
    if kind == "freeformfinset":
        points = fin_points(part)
        return max(x for x, _ in points) - min(x for x, _ in points) if points else 0.0
    if kind == "railbutton":
        return 0.0
    if kind in ("masscomponent", "shockcord", "parachute", "streamer"):
        return part.number("packedlength")
    if kind == "stage":
        return sum(part_length_m(c) for c in part.children if c.kind in BODY_KINDS)
    return part.number("length")


def _relative_x_m(method: str, offset: float, length: float, parent_length: float) -> float:
    if method == "middle":
        return offset + (parent_length - length) / 2.0
    if method == "bottom":
        return offset + parent_length - length
    if method == "after":
        return parent_length + offset
    return offset  # top (absolute is handled by the caller)


def _place(part: Part, parent: Placed, x_m: float, stage: int) -> Placed:
    node = Placed(part, x_m, part_length_m(part), stage, parent)
    body_x = x_m
    for child in part.children:
        if child.kind in BODY_KINDS and part.kind == "stage":
            node.children.append(_place(child, node, body_x, stage))
            body_x += part_length_m(child)
            continue
        method, offset = child.axial()
        length = part_length_m(child)
        if method == "absolute":
            child_x = offset
        else:
            child_x = x_m + _relative_x_m(method, offset, length, node.length_m)
        node.children.append(_place(child, node, child_x, stage))
    return node


def place(design: Design) -> list[Placed]:
    """One placed tree per stage, top stage first (stages follow one another)."""
    out, x_m = [], 0.0
    root = Placed(design.rocket, 0.0, 0.0, -1)
    for index, stage in enumerate(design.stages):
        method, offset = stage.axial()
        stage_x = offset if method == "absolute" else x_m
        out.append(_place(stage, root, stage_x, index))
        x_m = stage_x + part_length_m(stage)
    resolve_auto_radii([n.part for tree in out for n in tree.children if n.kind in BODY_KINDS])
    return out


def _ends(part: Part) -> list[tuple[float, bool]]:
    """[(fore radius, auto), (aft radius, auto)] as written."""
    if part.kind == "bodytube":
        end = part.auto_number("radius")
        return [end, end]
    if part.kind == "nosecone":
        aft = part.auto_number("aftradius")
        return [aft, (0.0, False)] if part.flag("isflipped") else [(0.0, False), aft]
    return [part.auto_number("foreradius"), part.auto_number("aftradius")]


def resolve_auto_radii(bodies: list[Part]) -> None:
    """Resolve ``auto`` radii from the neighbours, as OpenRocket does when it flies.

    An automatic end takes the facing end of the previous (fore) or next (aft) body
    component, looking through automatic body tubes; a body tube tries its previous
    neighbour first, then its next. Where nothing fixed is found, the value OpenRocket wrote
    after ``auto`` stays (it may be stale in a saved file: OpenRocket resolves it again).
    """
    ends = [_ends(p) for p in bodies]

    def search(i: int, step: int) -> float | None:
        j = i + step
        while 0 <= j < len(bodies):
            value, auto = ends[j][1 if step < 0 else 0]
            if not auto:
                return value
            if bodies[j].kind != "bodytube":
                return None
            j += step
        return None

    for i, part in enumerate(bodies):
        (fore, fore_auto), (aft, aft_auto) = ends[i]
        if part.kind == "bodytube" and fore_auto:
            found = search(i, -1)
            found = search(i, +1) if found is None else found
            fore = aft = fore if found is None else found
        else:
            if fore_auto and (found := search(i, -1)) is not None:
                fore = found
            if aft_auto and (found := search(i, +1)) is not None:
                aft = found
        if part.kind != "nosecone" or part.flag("isflipped"):
            fore = fore if fore > 0 or not fore_auto else DEFAULT_RADIUS_M
        if part.kind != "nosecone" or not part.flag("isflipped"):
            aft = aft if aft > 0 or not aft_auto else DEFAULT_RADIUS_M
        part.radii_m = (fore, aft)


def walk(node: Placed):
    """Every placed component of a tree, depth first."""
    yield node
    for child in node.children:
        yield from walk(child)


# --- symmetric components: radii and profile ---------------------------------------------------


def is_filled(part: Part) -> bool:
    return (part.text("thickness") or "").lower() == "filled" or part.flag("filled")


def end_radii_m(part: Part) -> tuple[float, float]:
    """(fore, aft) outer radius of a nose cone, transition or body tube."""
    if part.radii_m is not None:
        return part.radii_m
    if part.kind == "bodytube":
        r = part.number("radius")
        return r, r
    if part.kind == "nosecone":
        aft = part.number("aftradius", part.number("radius"))
        return (aft, 0.0) if part.flag("isflipped") else (0.0, aft)
    return part.number("foreradius"), part.number("aftradius")


def shape_radius(shape: str, x: float, radius: float, length: float, param: float) -> float:
    """OpenRocket's ``Transition.Shape.getRadius``: profile of a nose of base ``radius``."""
    x = min(max(x, 0.0), length)
    if shape == "conical":
        return radius * x / length
    if shape == "ogive":
        if length < radius:
            x, length = x * radius / length, radius
        if param < MIN_FEATURE_M:
            return radius * x / length
        big_r = math.sqrt(
            (length**2 + radius**2) * (((2 - param) * length) ** 2 + (param * radius) ** 2)
            / (4 * (param * radius) ** 2)
        )
        big_l = length / param
        y0 = math.sqrt(max(big_r**2 - big_l**2, 0.0))
        return math.sqrt(max(big_r**2 - (big_l - x) ** 2, 0.0)) - y0
    if shape == "ellipsoid":
        x = x * radius / length
        return math.sqrt(max(2 * radius * x - x * x, 0.0))
    if shape == "power":
        if param <= 1e-5:
            return 0.0 if x <= 1e-5 else radius
        return radius * (x / length) ** param
    if shape == "parabolic":
        return radius * ((2 * x / length - param * (x / length) ** 2) / (2 - param))
    if shape == "haack":
        theta = math.acos(min(max(1 - 2 * x / length, -1.0), 1.0))
        inner = theta - math.sin(2 * theta) / 2 + param * math.sin(theta) ** 3
        return radius * math.sqrt(max(inner / math.pi, 0.0))
    return radius * x / length


@dataclass(frozen=True)
class Profile:
    """Outer radius along a nose cone or transition (OpenRocket's clipping included)."""

    shape: str
    param: float
    length_m: float
    fore_m: float
    aft_m: float
    clipped: bool

    def radius_m(self, x: float) -> float:
        r1, r2, length = self.fore_m, self.aft_m, self.length_m
        if x < 0:
            return r1
        if x >= length:
            return r2
        if r1 == r2:
            return r1
        if r1 > r2:
            x, r1, r2 = length - x, r2, r1
        if self.clipped and self.shape in CLIPPABLE:
            clip = self._clip(r1, r2)
            return shape_radius(self.shape, clip + x, r2, clip + length, self.param)
        return r1 + shape_radius(self.shape, x, r2 - r1, length, self.param)

    def _clip(self, r1: float, r2: float) -> float:
        """Bisection for the clip length (OpenRocket ``calculateClip``)."""
        if r1 == 0 or self.length_m <= 0:
            return 0.0
        low, high, length = 0.0, self.length_m, self.length_m
        for _ in range(11):
            if shape_radius(self.shape, high, r2, high + length, self.param) - r1 >= 0:
                break
            low, high = high, high * 2
        while high - low >= CLIP_PRECISION_M:
            mid = (low + high) / 2
            if shape_radius(self.shape, mid, r2, mid + length, self.param) - r1 > 0:
                high = mid
            else:
                low = mid
        return (low + high) / 2


SHAPES = ("conical", "ogive", "ellipsoid", "power", "parabolic", "haack")  # OpenRocket's Transition.Shape


def shape_of(part: Part) -> str:
    """A nose cone's or transition's shape (conical when the file gives none); refused when it
    is none of OpenRocket's."""
    shape = (part.text("shape") or "conical").lower()
    if shape not in SHAPES:
        raise part.refuse(f"<shape> {shape!r} is none of OpenRocket's ({', '.join(SHAPES)})")
    return shape


def profile(part: Part) -> Profile:
    fore, aft = end_radii_m(part)
    shape = "conical" if part.kind == "bodytube" else shape_of(part)
    clipped = (part.text("clipped") or "true").lower() != "false"
    return Profile(shape, part.number("shapeparameter"), part.number("length"), fore, aft, clipped)


def inner_radius_at_m(node: Placed, local_x_m: float) -> float:
    """Inner radius of a radial parent (body component or tube) at ``local_x_m`` from its front."""
    part = node.part
    if part.kind == "bodytube":
        r = end_radii_m(part)[0]
        return 0.0 if is_filled(part) else max(r - part.number("thickness"), 0.0)
    if part.kind in ("nosecone", "transition"):
        if is_filled(part):
            return 0.0
        return max(profile(part).radius_m(local_x_m) - part.number("thickness"), 0.0)
    if part.kind in ("innertube", "tubecoupler", "engineblock"):
        outer = ring_radii_m(node)[0]
        return max(outer - part.number("thickness"), 0.0)
    return 0.0


def body_radius_at_m(node: Placed, local_x_m: float) -> float:
    """Outer radius of a body component at ``local_x_m`` from its front (0 for others)."""
    if node.part.kind in ("nosecone", "transition", "bodytube"):
        return profile(node.part).radius_m(local_x_m)
    return 0.0


def _auto_outer_m(node: Placed) -> float:
    parent = node.parent
    if parent is None:
        return 0.0
    lo = min(max(node.x_m - parent.x_m, 0.0), parent.length_m)
    hi = min(max(node.x_m + node.length_m - parent.x_m, 0.0), parent.length_m)
    return min(inner_radius_at_m(parent, lo), inner_radius_at_m(parent, hi))


def ring_radii_m(node: Placed) -> tuple[float, float]:
    """(outer, inner) radius of an inner tube, coupler, centering ring, bulkhead or engine block."""
    part = node.part
    outer, auto = part.auto_number("outerradius")
    if auto and part.text("outerradius", "").strip().lower() == "auto":
        outer = _auto_outer_m(node)
    if part.kind in ("innertube", "tubecoupler", "engineblock"):
        return outer, max(outer - part.number("thickness"), 0.0)
    if part.kind == "bulkhead":
        return outer, 0.0
    inner, auto_inner = part.auto_number("innerradius")
    if auto_inner and part.text("innerradius", "").strip().lower() == "auto":
        inner = 0.0
        for sibling in node.parent.children if node.parent else []:
            if sibling.kind != "innertube":
                continue
            front = node.x_m - sibling.x_m
            if front + node.length_m < 0 or front > sibling.length_m:
                continue
            inner = max(inner, sibling.part.number("outerradius"))
        inner = min(inner, outer)
    return outer, inner


# --- fins ------------------------------------------------------------------------------------------

ELLIPSE_POINTS = 31  # OpenRocket EllipticalFinSet.POINTS


def fin_count(part: Part) -> int:
    """The fins of a fin set (its ``fincount``, else its ``instancecount``, else one)."""
    count = part.number("fincount", part.number("instancecount", 1))
    if count < 1 or count != int(count):
        raise part.refuse(f"{count:g} fins: a fin set has a whole number of them, at least one")
    return int(count)


def fin_points(part: Part) -> list[tuple[float, float]]:
    """The outline of one fin from the root leading edge (x aft, y outward), root closing it."""
    kind = part.kind
    if kind == "trapezoidfinset":
        root, tip = part.number("rootchord"), part.number("tipchord")
        sweep, height = part.number("sweeplength"), part.number("height")
        points = [(0.0, 0.0), (sweep, height)]
        if tip > 1e-4:
            points.append((sweep + tip, height))
        return [*points, (max(root, 1e-4), 0.0)]
    if kind == "ellipticalfinset":
        root, height = part.number("rootchord"), part.number("height")
        out = []
        for i in range(ELLIPSE_POINTS):
            a = math.pi * (ELLIPSE_POINTS - 1 - i) / (ELLIPSE_POINTS - 1)
            out.append(((math.cos(a) + 1) / 2 * root, math.sin(a) * height))
        out[0], out[-1] = (0.0, 0.0), (root, 0.0)
        return out
    pts_el = part.element.find("finpoints")
    out = []
    for point in [] if pts_el is None else pts_el.findall("point"):
        out.append((part.checked("finpoints x", point.get("x", "0")),
                    part.checked("finpoints y", point.get("y", "0"))))
    if len(out) < 3 or max(y for _, y in out) <= 0.0:
        raise part.refuse(f"<finpoints> gives {len(out)} points and no span: a free-form fin needs at "
                          "least three, one of them off the body")
    x0 = out[0][0]
    return [(x - x0, y) for x, y in out]


def polygon_area_centroid(points: list[tuple[float, float]]) -> tuple[float, float, float]:
    """(area, x_centroid, y_centroid) of the closed outline (shoelace formula)."""
    area = cx = cy = 0.0
    n = len(points)
    for i in range(n):
        x1, y1 = points[i]
        x2, y2 = points[(i + 1) % n]
        cross = x1 * y2 - x2 * y1
        area += cross
        cx += (x1 + x2) * cross
        cy += (y1 + y2) * cross
    if abs(area) < 1e-15:
        return 0.0, 0.0, 0.0
    area *= 0.5
    return abs(area), cx / (6 * area), cy / (6 * area)
