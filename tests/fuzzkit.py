"""Hypothesis strategies for the fuzzing campaign (tests/test_fuzz.py): configs mutated in type,
unit, range, missing and unknown keys and unicode; malformed motor, aero, sounding and log files;
damaged stores (truncated, bytes flipped, datasets and attributes removed)."""

from __future__ import annotations

import copy
import os

from hypothesis import strategies as st

LONG = os.environ.get("SRTFS_FUZZ", "") == "long"
# make test: a few dozen cases; make fuzz (SRTFS_FUZZ=long): 10,000 cases in all.
EXAMPLES = {"config": 6000, "yaml": 1000, "files": 2000, "store": 1000} if LONG else {
    "config": 40, "yaml": 15, "files": 30, "store": 15}

UNITS = ["", "m", "kg", "s", "deg", "rad", "m/s", "N", "K", "degC", "degF", "%", "ft", "lb",
         "kt", "Pa", "hPa", "m^2", "kg m^2", "in", "mm", "um", "µm", "furlong", "parsec", "kg/s",
         "1/s", "m s", "ℓ", "°"]
TEXT = st.text(st.characters(blacklist_categories=("Cs",)), max_size=12)
NUMBERS = st.one_of(
    st.integers(-10**25, 10**25),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -0.0, 1e-300, 1e308, -1e308, 2**63, 2**64, -1, 1e-9, 1e9, 0.5]),
)
QUANTITIES = st.builds(lambda n, u: f"{n} {u}".strip(), NUMBERS, st.sampled_from(UNITS))
VALUES = st.one_of(
    NUMBERS, QUANTITIES, st.booleans(), st.none(), TEXT,
    st.lists(st.one_of(NUMBERS, QUANTITIES), max_size=4),
    st.lists(st.lists(NUMBERS, min_size=0, max_size=3), max_size=3),
    st.dictionaries(TEXT, NUMBERS, max_size=2),
)
DISTRIBUTIONS = st.sampled_from(["normal", "uniform", "triangular", "truncated_normal", "choice",
                                 "lognormal", "", "Normal"])
DISPERSION = st.fixed_dictionaries(
    {"distribution": DISTRIBUTIONS},
    optional={k: st.one_of(NUMBERS, QUANTITIES) for k in ("mean", "sigma", "low", "high",
                                                          "half_width", "mode")}
    | {"values": st.lists(st.one_of(NUMBERS, QUANTITIES), max_size=4), "extra": VALUES},
)
NOISE = st.fixed_dictionaries({"process": st.sampled_from(["gaussian", "uniform", "wiener", "pink"])},
                              optional={"sigma": st.one_of(NUMBERS, QUANTITIES),
                                        "half_width": st.one_of(NUMBERS, QUANTITIES)})
TARGETS = st.sampled_from([
    "rocket.dry_mass", "launch.elevation", "launch.rail_length", "launch.azimuth", "wind.speed",
    "wind.direction", "motor.thrust_scale", "rocket.aerodynamics.cd_scale", "rocket.diameter",
    "recovery.drogue.cd_area", "recovery.drogue.delay", "site.temperature", "site.elevation",
    "site.latitude", "rocket.length", "motor.propellant_mass", "rocket.dry_cg", "nonsense.key",
    "recovery.main.cd_area", "atmosphere.density_scale", "wind.turbulence_intensity",
])


def leaves(node, prefix=()):
    """Every (path to a value) of nested dicts and lists."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield prefix + (key,)
            yield from leaves(value, prefix + (key,))
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield prefix + (i,)
            yield from leaves(value, prefix + (i,))


def _parent(data, path):
    node = data
    for part in path[:-1]:
        node = node[part]
    return node


@st.composite
def mutated_config(draw, base: dict) -> dict:
    """``base`` (a valid config as plain data) with one to three hostile changes."""
    data = copy.deepcopy(base)
    for _ in range(draw(st.integers(1, 3))):
        paths = list(leaves(data))
        op = draw(st.sampled_from(["set", "set", "set", "delete", "add", "typo", "disperse",
                                   "noise", "unicode_key"]))
        if op in ("set", "delete", "typo") and paths:
            path = draw(st.sampled_from(paths))
            parent = _parent(data, path)
            if op == "set":
                parent[path[-1]] = draw(VALUES)
            elif op == "delete":
                del parent[path[-1]]
            elif isinstance(path[-1], str):
                key = path[-1]
                i = draw(st.integers(0, max(0, len(key) - 1)))
                parent[key[:i] + draw(st.sampled_from(["", "_", "e", "s", "ß"])) + key[i + 1:]] = \
                    parent.pop(key)
        elif op in ("add", "unicode_key"):
            maps = [p for p in paths if isinstance(_parent(data, p + ("x",)), dict)] if paths else []
            target = _parent(data, draw(st.sampled_from(maps)) + ("x",)) if maps else data
            key = draw(TEXT) if op == "add" else draw(st.sampled_from(
                ["dry\u200bmass", "ｄry_mass", "dry_mass\u00a0", "Ωmega", "rail_length\ufeff"]))
            target[key] = draw(VALUES)
        elif op == "disperse":
            unc = data.setdefault("uncertainty", {})
            unc = unc if isinstance(unc, dict) else {}
            data["uncertainty"] = unc
            disp = unc.setdefault("dispersions", {})
            if isinstance(disp, dict):
                disp[draw(TARGETS)] = draw(DISPERSION)
        else:
            unc = data.setdefault("uncertainty", {})
            if isinstance(unc, dict):
                noise = unc.setdefault("noise", {})
                if isinstance(noise, dict):
                    noise[draw(TARGETS)] = draw(NOISE)
    return data


@st.composite
def mutated_text(draw, base: str) -> str:
    """A text file with lines deleted, duplicated, cut, or numbers replaced by hostile tokens."""
    lines = base.splitlines()
    tokens = st.one_of(st.sampled_from(["nan", "inf", "-1", "1e308", "-1e308", "", "x", "1,2",
                                        "0", "1e-300", "9" * 40, "<", "\t"]),
                       NUMBERS.map(str), TEXT)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["replace", "replace", "delete", "duplicate", "insert",
                                   "truncate", "swap"]))
        if not lines:
            lines = [draw(TEXT)]
        i = draw(st.integers(0, len(lines) - 1))
        if op == "replace":
            words = lines[i].replace(",", " , ").split(" ")
            j = draw(st.integers(0, max(0, len(words) - 1)))
            if words:
                words[j] = draw(tokens)
            lines[i] = " ".join(words).replace(" , ", ",")
        elif op == "delete":
            del lines[i]
        elif op == "duplicate":
            lines.insert(i, lines[i])
        elif op == "insert":
            lines.insert(i, draw(TEXT))
        elif op == "truncate":
            cut = draw(st.integers(0, len(lines[i])))
            lines = lines[:i] + [lines[i][:cut]]
        else:
            k = draw(st.integers(0, len(lines) - 1))
            lines[i], lines[k] = lines[k], lines[i]
    return "\n".join(lines) + draw(st.sampled_from(["\n", "", "\n\n"]))


BINARY = st.one_of(st.binary(max_size=200), st.just(b"\x00" * 10), st.just(b"\xff\xfe\x00x"))
