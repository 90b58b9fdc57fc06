"""Dotted config paths: read, write, list, and the SI unit of each (recovery devices by name)."""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import os
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from pydantic import BaseModel

from srtfs.config.units import Unit
from srtfs.errors import ConfigError, InputError

# Sections whose numbers feed shared tables or the numerics, not per-flight parameters: they may be
# swept (with_values rebuilds the tables) but are not dispersion targets.
NOT_DISPERSIBLE = ("simulation", "uncertainty", "rocket.geometry", "wind.table", "name")
# Inside a stage (``stages.<name>.<path>``): what feeds the stage's tables or the staging logic.
NOT_DISPERSIBLE_IN_STAGE = ("rocket.geometry", "name", "separation", "ignition", "tumble_cd_area")
# Motor fields whose default comes from the motor file: path -> Motor property.
MOTOR_FALLBACKS = {
    "propellant_mass": "propellant_mass_kg",
    "propellant_cg": "propellant_cg_m",
    "diameter": "diameter_m",
    "length": "length_m",
}


def _unit_in(annotation: Any) -> Unit | None:
    for meta in getattr(annotation, "__metadata__", ()):
        if isinstance(meta, Unit):
            return meta
    for arg in typing.get_args(annotation):
        found = _unit_in(arg)
        if found is not None:
            return found
    return None


def _model_in(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    for arg in typing.get_args(annotation):
        found = _model_in(arg)
        if found is not None:
            return found
    return None


def _marker_of(field) -> Unit | None:
    for meta in field.metadata:
        if isinstance(meta, Unit):
            return meta
    return _unit_in(field.annotation)


def _schema_walk(dotted: str):
    """(model class, field name) of a dotted path, or None when the path is not in the schema."""
    from srtfs.config.models import Config, RecoveryDevice, Stage

    parts, model = dotted.split("."), Config
    i = 0
    while i < len(parts):
        name = parts[i]
        if name not in model.model_fields:
            return None
        if model in (Config, Stage) and name == "recovery":
            if len(parts) != i + 3:
                return None
            model, i = RecoveryDevice, i + 2
            continue
        if model is Config and name == "stages":  # stages.<stage name>.<path in the stage>
            if len(parts) < i + 3:
                return None
            model, i = Stage, i + 2
            continue
        if i == len(parts) - 1:
            return model, name
        sub = _model_in(model.model_fields[name].annotation)
        if sub is None:
            return None
        model, i = sub, i + 1
    return None


def schema_paths(cfg=None) -> list[str]:
    """Every leaf path of the schema (recovery devices by the names in ``cfg``, else '<name>')."""
    from srtfs.config.models import Config, RecoveryDevice, Stage

    def walk(model, prefix):
        for name, field in model.model_fields.items():
            sub = _model_in(field.annotation)
            if model is Config and name == "recovery":  # every stage's devices, by name
                names = [d.name for d in cfg.all_recovery()] if cfg is not None else ["<name>"]
                for device in names:
                    yield from walk(RecoveryDevice, f"recovery.{device}.")
            elif model is Stage and name == "recovery":
                continue  # a stage's devices are recovery.<name>.<field>, as above
            elif model is Config and name == "stages":
                stages = ([st.name for st in cfg.stages or []] if cfg is not None
                          else ["<name>"])
                for stage in stages:
                    yield from walk(Stage, f"stages.{stage}.")
            elif sub is not None and name not in ("dispersions", "noise"):
                yield from walk(sub, f"{prefix}{name}.")
            else:
                yield f"{prefix}{name}"

    return list(walk(Config, ""))


def in_schema(dotted: str) -> bool:
    """Whether a dotted path names a field of the schema (recovery devices and stages by any
    name): ``get_path`` of a path outside it raises, with a did-you-mean list that costs time."""
    return _schema_walk(dotted) is not None


def nominal(cfg, dotted: str):
    """The value at a dotted path, or None where the config sets none (a key outside the schema,
    such as ``recovery.<name>.failed``, a per-flight draw: without ``get_path``'s did-you-mean)."""
    if not in_schema(dotted):
        return None
    try:
        return get_path(cfg, dotted)
    except ConfigError:
        return None


def _unknown(dotted: str, candidates: list[str]) -> ConfigError:
    close = difflib.get_close_matches(dotted, candidates, n=3, cutoff=0.5)
    hint = f" (did you mean {', '.join(close)}?)" if close else ""
    return ConfigError(None, dotted, f"unknown config key{hint}")


def field_marker(dotted: str) -> Unit | None:
    """The quantity marker of a path (None for plain numbers, text and flags)."""
    found = _schema_walk(dotted)
    if found is None:
        raise _unknown(dotted, schema_paths())
    model, name = found
    return _marker_of(model.model_fields[name])


def number_paths() -> list[str]:
    """The schema's leaves that hold one number (a quantity, a count, a tolerance): what
    ``--vary`` may sweep, and what its unknown-key hint suggests (not a name or a file)."""
    def holds_number(path: str) -> bool:
        if field_marker(path) is not None:
            return True
        model, name = _schema_walk(path)
        kinds = typing.get_args(model.model_fields[name].annotation) or (model.model_fields[name].annotation,)
        return any(k in (int, float) for k in kinds)

    return [path for path in schema_paths() if holds_number(path)]


def number_unit(dotted: str) -> str:
    """``quantity_unit`` of a path that must hold a number: an unknown one suggests numbers only."""
    if _schema_walk(dotted) is None:
        raise _unknown(dotted, number_paths())
    return quantity_unit(dotted)


def quantity_unit(dotted: str) -> str:
    """The SI unit of a dotted path: "kg", "m", "deg", "m/s", "K", ... ("" for pure numbers)."""
    marker = field_marker(dotted)
    return marker.unit if marker is not None else ""


def _child(node: Any, name: str, dotted: str) -> Any:
    if isinstance(node, list):  # recovery devices or stages, by name
        for item in node:
            if getattr(item, "name", None) == name:
                return item
        names = ", ".join(getattr(item, "name", "?") for item in node) or "none"
        what = "stage" if dotted.split(".")[:2] == ["stages", name] else "recovery device"
        raise ConfigError(None, dotted, f"no {what} named {name!r} (names: {names})")
    if name == "recovery" and hasattr(node, "all_recovery"):  # the config: every stage's
        return node.all_recovery()
    return getattr(node, name)


def _motor_fallback(parts: list[str]) -> bool:
    """``motor.<field>`` or ``stages.<name>.motor.<field>`` whose default is the motor file's."""
    return (len(parts) in (2, 4) and parts[-2] == "motor" and parts[-1] in MOTOR_FALLBACKS
            and (len(parts) == 2 or parts[0] == "stages"))


def get_path(cfg, dotted: str) -> float:
    """The SI value at a dotted path (motor defaults from the motor file are resolved)."""
    if _schema_walk(dotted) is None:
        raise _unknown(dotted, schema_paths(cfg))
    node, parts = cfg, dotted.split(".")
    for name in parts[:-1]:
        node = _child(node, name, dotted)
        if node is None:  # a section this config has not (a stages config's top-level motor)
            raise ConfigError(None, dotted, f"is not set in this config (it has no {name} section)")
    value = getattr(node, parts[-1])
    if value is None and _motor_fallback(parts):
        try:
            value = getattr(node, MOTOR_FALLBACKS[parts[-1]])
        except (ValueError, AttributeError):
            value = None
    if value is None:
        raise ConfigError(None, dotted, "is not set in this config")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(None, dotted, f"is not a number (it is {value!r})")
    return float(value)


def set_path(data: dict, dotted: str, value: Any) -> dict:
    """Set ``value`` at a dotted path of the plain config dict (creating missing sections);
    returns the section that holds it."""
    parts, node = dotted.split("."), data
    if parts[0] == "recovery" and isinstance(data.get("stages"), list) and len(parts) == 3:
        for stage in data["stages"]:  # a stage's device: in that stage's recovery list
            devices = stage.get("recovery") or [] if isinstance(stage, dict) else []
            if any(isinstance(d, dict) and d.get("name") == parts[1] for d in devices):
                node = stage
                break
    for i, name in enumerate(parts[:-1]):
        if isinstance(node, list):
            match = [item for item in node if isinstance(item, dict) and item.get("name") == name]
            if not match:
                names = [item.get("name") for item in node if isinstance(item, dict) and item.get("name")]
                what = "stage" if parts[0] == "stages" else "recovery device"
                close = difflib.get_close_matches(name, names, n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise ConfigError(None, dotted, f"no {what} named {name!r}{hint} (names: "
                                                f"{', '.join(names) or 'none'})")
            node = match[0]
            continue
        default: Any = [] if (i == 0 and name == "recovery") else {}
        node = node.setdefault(name, default)
    node[parts[-1]] = value
    return node


def constant_cd_note(section: dict, dotted: str) -> str | None:
    """A constant ``cd`` set into an aerodynamics ``section`` (a sweep's, ``with_values``'):
    it flies instead of the section's CD tables, which are dropped (a config file may not
    give both), and instead of a RASAero export's CD or the drag build-up. The note saying
    so, or None when the section's drag was a constant already."""
    if not dotted.endswith("aerodynamics.cd") or section.get("cd") is None:
        return None
    tables = [name for name in ("cd_power_off", "cd_power_on") if section.pop(name, None) is not None]
    replaced = ([f"the {' and '.join(tables)} table{'s' * (len(tables) > 1)}"] if tables else []) + (
        ["the rasaero export's CD"] if section.get("rasaero") is not None else [])
    if not replaced and section.get("barrowman"):
        replaced = ["the drag build-up of rocket.geometry"]
    if not replaced:
        return None
    return f"{dotted}: the constant cd flies instead of {' and '.join(replaced)} of the config"


def numeric_paths(cfg) -> list[str]:
    """Every numeric leaf a user may disperse or sweep per flight, including the scale knobs."""
    out = []
    for path in schema_paths(cfg):
        if path.startswith(NOT_DISPERSIBLE) or field_marker(path) is None:
            continue
        if path.startswith("stages.") and path.split(".", 2)[2].startswith(
                NOT_DISPERSIBLE_IN_STAGE):
            continue
        parts = path.split(".")
        node = cfg
        for name in parts[:-1]:
            node = _child(node, name, path)
            if node is None:
                break
        if node is None:
            continue
        value = getattr(node, parts[-1])
        fallback = _motor_fallback(parts)
        if value is not None or (fallback and node.type == "solid"):
            out.append(path)
    return out


def per_stage_hint(cfg, path: str) -> str | None:
    """For ``rocket.*``/``motor.*`` on a stages config (which has no top-level rocket or motor):
    where the key lives there instead, else None."""
    stages = getattr(cfg, "stages", None)
    section = path.split(".", 1)[0]
    if not stages or section not in ("rocket", "motor"):
        return None
    names = [st.name for st in stages]
    return (f"a stages config has no top-level {section}: give it per stage, as "
            f"stages.<name>.{path} (stages: {', '.join(names)}; e.g. stages.{names[-1]}.{path})")


def with_values(cfg, values: dict[str, Any]):
    """A re-validated copy of ``cfg`` with ``values`` (numbers in SI or strings with units).

    A changed key that is also dispersed takes its distribution along: the levels written as
    numbers (``mean``, ``low``, ``high``, ``mode``, ``values``) move by as much as the nominal
    did, so a sweep's point flies its dispersion about the swept value. Levels left out follow
    the nominal anyway, and ``%`` levels are re-resolved against it."""
    from srtfs.config.loader import revalidate
    from srtfs.config.models import Config
    from srtfs.config.plausible import key_range

    if not isinstance(cfg, Config):
        raise InputError(f"with_values: expected a Config (srtfs.load_config(PATH)), got {type(cfg).__name__}")
    if not isinstance(values, Mapping) or not all(isinstance(k, str) for k in values):
        raise InputError(f"with_values: expected a mapping of dotted keys to values, got {values!r}")
    data = cfg.user_dict()
    candidates = schema_paths(cfg)
    notes: list[str] = []  # (a constant cd in place of CD tables)
    values = {k: (v.item() if hasattr(v, "item") and not isinstance(v, (str, list)) else v)
              for k, v in values.items()}  # numpy numbers (np.arange's) as Python's
    for dotted, value in values.items():
        hint = per_stage_hint(cfg, dotted)
        if hint is not None:
            raise ConfigError(cfg.source_name, dotted, hint)
        if _schema_walk(dotted) is None or (
            dotted.startswith("recovery.") and dotted not in candidates
        ):
            raise _unknown(dotted, candidates)
        replaced = constant_cd_note(set_path(data, dotted, value), dotted)
        if replaced and replaced not in notes:
            notes.append(replaced)
    new = revalidate(cfg, data)
    new._notes.extend(notes)
    moved, clips = [], []
    for dotted in values:
        spec = cfg.uncertainty.dispersions.get(dotted)
        if spec is None:
            continue
        try:
            old, now = get_path(cfg, dotted), get_path(new, dotted)
        except ConfigError:
            continue  # no nominal to move from
        raw = data["uncertainty"]["dispersions"][dotted]
        fields = [f for f in LEVELS if now != old and f in raw and not _percent(raw[f])]
        for field in fields:
            level = getattr(spec, field)
            raw[field] = [v + now - old for v in level] if field == "values" else level + now - old
        if fields:
            moved.append(f"{dotted} from {old:g} to {now:g}")
            clipped = _clip_bounds(raw, key_range(new, dotted))
            if clipped:
                clips.append(f"uncertainty.dispersions.{dotted}: its bounds moved with it to {clipped[0]} and "
                             f"were clipped to the valid {clipped[1]} ({quantity_unit(dotted) or '1'})")
    if not moved:
        return new
    try:
        moved_cfg = revalidate(cfg, data)
        moved_cfg._notes.extend(notes + clips)  # (srtfs sweep prints them for the point)
        return moved_cfg
    except ConfigError as exc:
        raise ConfigError(exc.file, exc.key, f"{exc.message} (its levels moved with {moved[0]}; "
                                             "give them about the nominal instead: half_width, %)") from None


LEVELS = ("mean", "low", "high", "mode", "values")  # a dispersion's levels (not its spreads)


def _clip_bounds(raw: dict, valid) -> tuple[str, str] | None:
    """A moved dispersion's ``low``/``high`` kept inside the key's valid range (a wind speed
    swept to 0 with a uniform of ±3 m/s about it draws from [0, 3] m/s); its ``mean`` and
    ``mode`` inside the bounds. Only bounds written as numbers; an empty range is left to fail.
    Returns (the moved bounds, the clipped ones) as text when it clipped, else None."""
    low, high = raw.get("low"), raw.get("high")
    if not all(isinstance(v, (int, float)) for v in (low, high)):
        return None
    was = f"[{float(low):g}, {float(high):g}]"
    inner_low = math.nextafter(valid.low, math.inf) if valid.low_open else valid.low  # (> 0: just above it)
    inner_high = math.nextafter(valid.high, -math.inf) if valid.high_open else valid.high
    low, high = max(float(low), inner_low), min(float(high), inner_high)
    if not low < high:
        return None
    changed = (low, high) != (raw["low"], raw["high"])
    raw["low"], raw["high"] = low, high
    for field in ("mean", "mode"):
        if isinstance(raw.get(field), (int, float)):
            raw[field] = min(max(float(raw[field]), low), high)
    left = f"({valid.low:g}" if low == inner_low and valid.low_open else f"[{low:g}"  # (an open bound as such)
    right = f"{valid.high:g})" if high == inner_high and valid.high_open else f"{high:g}]"
    return (was, f"{left}, {right}") if changed else None


def _percent(raw) -> bool:
    """A level written in % of the nominal (``uncertainty._is_percent``; a list: any of it)."""
    from srtfs.config.uncertainty import _is_percent

    return any(_is_percent(v) for v in raw) if isinstance(raw, list) else _is_percent(raw)


def input_files(cfg) -> list[Path]:
    """Every file a loaded config reads (motors, aero tables, weather and wind files, of every
    stage): the absolute paths of its resolved data that name files. No output may replace one,
    and a resumed store checks that none changed (``input_digests``)."""
    found: list[Path] = []

    def walk(node) -> None:
        if isinstance(node, dict):
            for value in node.values():
                walk(value)
        elif isinstance(node, (list, tuple)):
            for value in node:
                walk(value)
        elif isinstance(node, str) and os.path.isabs(node) and os.path.isfile(node):
            found.append(Path(node))

    walk(cfg.model_dump(mode="json"))
    return found


def refuse_output_over_inputs(cfg, out) -> None:
    """InputError when the store ``out`` would replace the config's own file or a file it
    reads (the command line says it in its terms first)."""
    sources = ([cfg.source_path] if cfg.source_path is not None else []) + input_files(cfg)
    target = Path(out)
    for source in sources:
        try:
            same = target.exists() and os.path.samefile(target, source)
        except OSError:
            same = False
        if same:
            what = "the config itself" if source == cfg.source_path else f"a file the config reads ({source})"
            raise InputError(f"{out}: is {what}; a store there would replace it; choose another name")


def input_digests(cfg) -> dict[str, str]:
    """{absolute path: SHA-256 of its bytes} of the files the config reads (``input_files``)."""
    return {str(path): hashlib.sha256(path.read_bytes()).hexdigest() for path in input_files(cfg)}


def changed_inputs(stored: dict | None, cfg) -> list[str]:
    """The files ``cfg`` reads whose bytes differ from ``stored`` (``input_digests``, as
    ``moved_inputs`` reads them from a store; none recorded, by an earlier version: none)."""
    if not stored:
        return []
    now = input_digests(cfg)
    return [path for path, digest in stored.items() if path in now and now[path] != digest]


def moved_inputs(stored, store_folder, out, config_yaml: str) -> tuple[dict | None, str]:
    """A store's input files found again after its project folder moved: (the digests by the
    paths now, the stored config's text with those paths). A file missing at its recorded path
    is looked for at the same place relative to the store as when the store was begun; the
    digests then check it is the same file. Nothing recorded, or nothing moved: as stored."""
    if not stored or not store_folder:
        return (json.loads(str(stored)) if stored else None), config_yaml
    digests, now_folder = json.loads(str(stored)), Path(out).parent.resolve()
    found = {}
    for path in digests:
        if not os.path.exists(path):
            again = now_folder / os.path.relpath(path, str(store_folder))
            if again.is_file():
                found[path] = str(again)
    for path, again in found.items():
        config_yaml = config_yaml.replace(path, again)
    return {found.get(path, path): digest for path, digest in digests.items()}, config_yaml
