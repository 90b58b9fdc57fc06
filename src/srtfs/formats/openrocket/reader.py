"""Read an OpenRocket design (.ork): the component tree and the stored simulations.

A .ork is a zip holding ``rocket.ork`` (OpenRocket 15.03 to 24.12), a gzip-compressed XML
(older versions) or bare XML. Only the standard library reads it (``zipfile``, ``gzip``,
``xml.etree``). Values stay as OpenRocket writes them: SI units, rod angles in degrees, wind
directions in radians. The mass model is in :mod:`srtfs.formats.openrocket.mass`.
"""

from __future__ import annotations

import gzip
import io
import xml.etree.ElementTree as ET
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from srtfs.errors import FormatError
from srtfs.formats.files import not_regular

# Component elements the reader knows, by OpenRocket's XML tag.
BODY_KINDS = ("nosecone", "transition", "bodytube")
FIN_KINDS = ("trapezoidfinset", "ellipticalfinset", "freeformfinset")
RING_KINDS = ("innertube", "tubecoupler", "centeringring", "bulkhead", "engineblock")
MASS_KINDS = ("masscomponent", "shockcord", "parachute", "streamer")
EXTERNAL_KINDS = ("launchlug", "railbutton")
ASSEMBLY_KINDS = ("stage",)
KNOWN_KINDS = BODY_KINDS + FIN_KINDS + RING_KINDS + MASS_KINDS + EXTERNAL_KINDS + ASSEMBLY_KINDS
# A component's number fields are SI values of a model rocket's size; anything larger (1e308
# overflows the mass model) or not finite is a damaged or hand-made file, refused.
LARGEST_FIELD = 1e6
# The document versions OpenRocket reads (DocumentConfig.SUPPORTED_VERSIONS); it reads any other
# "attempting to read file anyway", and so does the importer, with a warning.
FILE_VERSIONS = tuple(f"1.{minor}" for minor in range(12))
AXIAL_METHODS = ("top", "middle", "bottom", "after", "absolute")  # OpenRocket's AxialMethod
SIGNED_FIELDS = ("axialoffset", "position", "sweeplength", "cant", "overridecg", "overhang", "finpoints x", "finpoints y")  # the others are sizes, counts, masses: >= 0
# Kinds that are refused: the flight model has no place for them.
REFUSED_KINDS = {
    "tubefinset": "tube fins",
    "podset": "pods",
    "parallelstage": "parallel (strap-on) stages",
    "boosterset": "parallel (strap-on) stages",
}


@dataclass
class Material:
    name: str
    kind: str  # bulk (kg/m^3) | surface (kg/m^2) | line (kg/m)
    density: float


@dataclass
class Part:
    """One component: its XML tag, name, element (for its fields) and children."""

    kind: str
    name: str
    element: ET.Element = field(repr=False)
    children: list[Part] = field(default_factory=list)
    radii_m: tuple[float, float] | None = None  # (fore, aft) once auto radii are resolved
    source: str = ""  # the design file, for errors

    def refuse(self, what: str) -> FormatError:
        """The error naming this component and ``what`` is wrong in it."""
        return FormatError(self.source, None, f"{self.kind} '{self.name}': {what}")

    def text(self, tag: str, default: str | None = None) -> str | None:
        value = self.element.findtext(tag)
        return default if value is None else value.strip()

    def number(self, tag: str, default: float = 0.0) -> float:
        """A number field; 'auto 0.0125' gives 0.0125 (the value OpenRocket resolved)."""
        value, _ = self.auto_number(tag, default)
        return value

    def auto_number(self, tag: str, default: float = 0.0) -> tuple[float, bool]:
        """(value, is_auto): 'auto' alone gives (default, True). A value that is no finite number
        of at most ``LARGEST_FIELD`` (negative but for ``SIGNED_FIELDS``) is refused."""
        raw = self.text(tag)
        if raw is None:
            return default, False
        auto = raw.lower().startswith("auto")
        rest = raw[4:].strip() if auto else raw
        if rest == "" and auto:
            return default, auto
        if rest.lower() == "filled":
            return default, auto
        return self.checked(tag, rest), auto

    def checked(self, tag: str, raw: str) -> float:
        """``raw`` of the field ``tag`` as a number, or the error naming the component."""
        try:
            value = float(raw)
        except ValueError:
            raise self.refuse(f"<{tag}> {raw!r} is not a number (OpenRocket writes SI numbers with "
                              "a decimal point, e.g. 0.3)") from None
        if not abs(value) <= LARGEST_FIELD:
            raise self.refuse(f"<{tag}> {raw!r} is not a finite number of at most {LARGEST_FIELD:g}")
        if value < 0.0 and tag not in SIGNED_FIELDS:
            raise self.refuse(f"<{tag}> {raw!r} is negative")
        return value

    def flag(self, tag: str) -> bool:
        return (self.text(tag) or "").lower() == "true"

    def material(self, tag: str = "material") -> Material | None:
        el = self.element.find(tag)
        if el is None:
            return None
        if el.get("density") is None:
            raise self.refuse(f"<{tag}> '{(el.text or '').strip()}' has no density")
        density = self.checked(f"{tag} density", el.get("density"))
        return Material((el.text or "").strip(), el.get("type", "bulk"), density)

    def axial(self) -> tuple[str, float]:
        """(method, offset) of the axial position relative to the parent."""
        for tag, attr in (("axialoffset", "method"), ("position", "type")):
            el = self.element.find(tag)
            if el is not None:
                method = el.get(attr, "top").lower()
                if method not in AXIAL_METHODS:
                    raise self.refuse(f"<{tag} {attr}={method!r}> is none of OpenRocket's ({', '.join(AXIAL_METHODS)})")
                return method, self.checked(tag, (el.text or "0").strip() or "0")
        return "after", 0.0


@dataclass
class Simulation:
    name: str
    conditions: ET.Element = field(repr=False)
    summary: dict[str, float]  # flightdata attributes: maxaltitude, timetoapogee, ...
    series: dict[str, np.ndarray]  # first databranch (the sustainer): type -> values
    events: list[tuple[float, str]]
    status: str = ""  # OpenRocket's: uptodate, loaded, outdated, ... (outdated: the design changed since)

    def condition(self, tag: str, default: float | None = None) -> float | None:
        value = self.conditions.findtext(tag)
        try:
            return float(value) if value is not None else default
        except ValueError:
            return default

    @property
    def config_id(self) -> str | None:
        return (self.conditions.findtext("configid") or "").strip() or None


@dataclass
class Design:
    """A read .ork: rocket name, stages (each a Part tree), simulations, what was skipped."""

    path: str
    name: str
    creator: str
    version: str | None  # the <openrocket version> attribute, None when absent
    rocket: Part
    stages: list[Part]
    simulations: list[Simulation]
    unknown: list[str]  # "tag 'name'" of components not read
    refused: list[str]  # "what 'name'" of components that cannot be imported

    def simulation(self, name: str | None) -> Simulation | None:
        """The named stored simulation (case-insensitive), or the first one when name is None."""
        if name is None:
            return self.simulations[0] if self.simulations else None
        same = [i for i, sim in enumerate(self.simulations) if sim.name.strip().lower() == name.strip().lower()]
        if len(same) > 1:
            raise FormatError(self.path, None, f"{len(same)} stored simulations are named {name!r} (the "
                              f"{', '.join(_ordinal(i + 1) for i in same)}); rename them apart in OpenRocket")
        if same:
            return self.simulations[same[0]]
        names = ", ".join(repr(s.name) for s in self.simulations) or "none"
        raise FormatError(self.path, None, f"no simulation named {name!r}; stored: {names}")


def _ordinal(n: int) -> str:
    return f"{n}{'th' if 10 <= n % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th')}"


def _xml_bytes(path: Path) -> bytes:
    problem = not_regular(path, "an OpenRocket design (.ork)")  # (a FIFO would block the read)
    if problem is not None:
        raise FormatError(str(path), None, f"cannot read the design: {problem}")
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise FormatError(str(path), None, f"cannot read the design: {exc.strerror or exc}") from None
    if raw[:2] == b"PK":
        try:
            with zipfile.ZipFile(io.BytesIO(raw)) as archive:
                names = archive.namelist()
                inner = next((n for n in names if n.lower().endswith(".ork")), None)
                inner = inner or next((n for n in names if n.lower().endswith(".xml")), None)
                if inner is None:
                    raise FormatError(
                        str(path), None, "the zip holds no rocket.ork (not an OpenRocket design)"
                    )
                return archive.read(inner)
        except (zipfile.BadZipFile, EOFError, OSError) as exc:
            raise FormatError(str(path), None, f"not a readable zip ({exc})") from None
    if raw[:2] == b"\x1f\x8b":
        try:
            return gzip.decompress(raw)
        except (OSError, EOFError) as exc:
            raise FormatError(str(path), None, f"not a readable gzip file ({exc})") from None
    return raw


def _parse(path: Path) -> ET.Element:
    data = _xml_bytes(path)
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        line = exc.position[0] if exc.position else None
        raise FormatError(str(path), line, f"not well-formed XML ({exc})") from None
    if root.tag != "openrocket":
        raise FormatError(
            str(path), None, f"not an OpenRocket design: the root element is <{root.tag}>"
        )
    return root


def _part(el: ET.Element, unknown: list[str], refused: list[str], source: str = "") -> Part | None:
    name = (el.findtext("name") or el.tag).strip()
    if el.tag in REFUSED_KINDS:
        refused.append(f"{REFUSED_KINDS[el.tag]} '{name}'")
        return None
    if el.tag not in KNOWN_KINDS and el.tag != "rocket":
        unknown.append(f"<{el.tag}> '{name}'")
        return None
    part = Part(el.tag, name, el, source=source)
    subs = el.find("subcomponents")
    if subs is not None:
        for child in subs:
            if isinstance(child.tag, str):
                sub = _part(child, unknown, refused, source)
                if sub is not None:
                    part.children.append(sub)
    return part


def _series(branch: ET.Element) -> tuple[dict[str, np.ndarray], list[tuple[float, str]]]:
    types = [t.strip() for t in (branch.get("types") or "").split(",")]
    rows = []
    for point in branch.iter("datapoint"):
        values = (point.text or "").split(",")
        if len(values) == len(types):
            rows.append([_float(v) for v in values])
    table = np.array(rows, dtype=float).reshape(-1, len(types)) if rows else np.empty((0, 0))
    series = {name: table[:, i] for i, name in enumerate(types)} if rows else {}
    events = []
    for event in branch.iter("event"):
        try:
            events.append((float(event.get("time", "nan")), event.get("type", "")))
        except ValueError:
            continue
    return series, events


def _float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return float("nan")


def _simulations(root: ET.Element) -> list[Simulation]:
    out = []
    sims = root.find("simulations")
    for el in [] if sims is None else sims.findall("simulation"):
        cond = el.find("conditions")
        if cond is None:
            continue
        data = el.find("flightdata")
        summary, series, events = {}, {}, []
        if data is not None:
            summary = {k: _float(v) for k, v in data.attrib.items()}
            branch = data.find("databranch")
            if branch is not None:
                series, events = _series(branch)
        out.append(Simulation((el.findtext("name") or "").strip(), cond, summary, series, events,
                              (el.get("status") or "").strip().lower()))
    return out


def read_ork(path: str | Path) -> Design:
    """Read a .ork design (zip, gzip or bare XML); ``FormatError`` for anything else."""
    path = Path(path)
    root = _parse(path)
    rocket_el = root.find("rocket")
    if rocket_el is None:
        raise FormatError(str(path), None, "the design holds no <rocket> element")
    unknown: list[str] = []
    refused: list[str] = []
    rocket = _part(rocket_el, unknown, refused, str(path))
    stages = [c for c in rocket.children if c.kind == "stage"]
    if not stages:
        raise FormatError(str(path), None, "the rocket has no stage")
    return Design(
        path=str(path),
        name=(rocket_el.findtext("name") or path.stem).strip(),
        creator=root.get("creator", "OpenRocket"),
        version=root.get("version"),
        rocket=rocket,
        stages=stages,
        simulations=_simulations(root),
        unknown=unknown,
        refused=refused,
    )
