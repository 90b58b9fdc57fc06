"""Read a YAML config, validate it, read every file it names; errors become one ConfigError."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from pydantic import ValidationError

from srtfs.config.messages import naming as _naming
from srtfs.config.messages import translate
from srtfs.config.models import Config
from srtfs.errors import ConfigError, FormatError

MAX_CONFIG_BYTES = 10_000_000


def _yaml_loader():
    import yaml

    class UniqueKeyLoader(yaml.SafeLoader):
        """SafeLoader that refuses a key given twice in one mapping (YAML keeps the last). A
        merge key (``<<: *defaults``) still works: the keys written beside it override it."""

        def construct_mapping(self, node, deep=False):
            seen = set()
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue
                key = self.construct_object(key_node, deep=deep)
                if isinstance(key, (dict, list, set)):
                    raise yaml.constructor.ConstructorError(
                        None, None, f"a key must be a name, not a {type(key).__name__}",
                        key_node.start_mark,
                    )
                if key in seen:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"key {key!r} is given twice", key_node.start_mark
                    )
                seen.add(key)
            self.flatten_mapping(node)
            return super().construct_mapping(node, deep=deep)

    return yaml, UniqueKeyLoader


def _parse_yaml(text: str, source_name: str) -> dict:
    yaml, loader = _yaml_loader()
    try:
        data = yaml.load(text, Loader=loader)  # noqa: S506 - a SafeLoader subclass
    except (yaml.YAMLError, RecursionError) as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{source_name}:{mark.line + 1}" if mark is not None else source_name
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(where, None, f"invalid YAML: {problem}") from None
    if data is None:
        raise ConfigError(source_name, None, "the config file is empty")
    if not isinstance(data, dict):
        raise ConfigError(
            source_name, None, f"expected a mapping of keys at the top, got {type(data).__name__}"
        )
    return data


def _validate(data: dict, base_dir: Path | None, source_name: str | None) -> Config:
    try:
        return Config.model_validate(data, context={"base_dir": base_dir})
    except ValidationError as exc:
        raise translate(exc, data, source_name) from None


def load_config(path: str | Path) -> Config:
    """The validated config at ``path``, with its motor, aero and sounding files read."""
    from srtfs.formats.files import not_regular

    if isinstance(path, str) and ("\n" in path or len(path) > 4096):  # YAML text, not a file name
        raise ConfigError("<text>", None, "load_config takes a config file's path; for YAML text use "
                          "srtfs.config.load_config_text(text, base_dir)")
    if not isinstance(path, (str, os.PathLike)):
        raise ConfigError(repr(path)[:60], None, f"load_config takes a config file's path (str or "
                          f"pathlib.Path), not {type(path).__name__}")
    path = Path(path)
    problem = not_regular(path, "a YAML config file")
    if problem == "no such file":
        raise ConfigError(str(path), None, "config file not found")
    if problem:
        raise ConfigError(str(path), None, problem)
    if path.stat().st_size > MAX_CONFIG_BYTES:
        raise ConfigError(str(path), None, "is larger than 10 MB; not a config file")
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(str(path), None, "config file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(str(path), None, f"cannot read the config file ({exc})") from None
    return load_config_text(text, path.resolve().parent, str(path), source_path=path.resolve())


def load_config_text(
    text: str,
    base_dir: str | Path | None = None,
    source_name: str = "<config>",
    source_path: Path | None = None,
) -> Config:
    """A config from YAML text; relative paths are taken against ``base_dir``."""
    data = _parse_yaml(text, source_name)
    if "name" not in data:
        stem = Path(source_name).stem if source_path is not None else ""
        data = {"name": stem or "srtfs", **data}
    base = Path(base_dir).resolve() if base_dir is not None else None
    cfg = _validate(data, base, source_name)
    cfg._source_path, cfg._base_dir = source_path, base
    cfg._source_name = source_name if source_path is not None else None
    return attach_files(cfg, source_name).checked()


def revalidate(cfg: Config, data: dict) -> Config:
    """A config from changed plain data, reusing ``cfg``'s files where they did not change."""
    source = cfg.source_name
    new = _validate(data, cfg.base_dir, source)
    new._source_path, new._base_dir, new._source_name = cfg.source_path, cfg.base_dir, cfg._source_name
    new.wind._written = cfg.wind.written
    before = dict(_stage_pairs(cfg))  # a geometry's: its source's keys and those now changed
    for prefix, stage in _stage_pairs(new):
        geo, old = stage.rocket.geometry, before.get(prefix)
        if geo is not None and old is not None and old.rocket.geometry is not None:
            was = old.rocket.geometry
            changed = {f for f in type(geo).model_fields if getattr(geo, f) != getattr(was, f)}
            geo._written = was.written | changed
    return attach_files(new, source, previous=cfg).checked()


def _same(a, b, fields: tuple[str, ...]) -> bool:
    return all(getattr(a, f) == getattr(b, f) for f in fields)


def _read_motor(motor, key: str, source: str | None):
    from srtfs.formats import motor_from_table, read_motor

    curve = motor.thrust_curve
    if isinstance(curve, str):
        return read_motor(curve, name=motor.name)
    return motor_from_table(curve, source=f"{source or '<config>'}: {key}.thrust_curve")


def _read_flow(part, key: str, source: str | None):
    from srtfs.formats import read_table_csv

    if isinstance(part.flow, str):
        time_s, flow_kgps = read_table_csv(part.flow, "mass flow", x_name="time")
    else:
        time_s, flow_kgps = (np.array(c, dtype=float) for c in zip(*part.flow, strict=True))
        if np.any(np.diff(time_s) <= 0):
            raise ConfigError(source, f"{key}.flow", "times must be strictly increasing")
    if np.any(flow_kgps < 0.0):
        raise ConfigError(source, f"{key}.flow", f"a mass flow must not be negative, got "
                          f"{float(flow_kgps[np.flatnonzero(flow_kgps < 0.0)[0]]):g} kg/s")
    if not np.trapezoid(flow_kgps, time_s) > 0.0:
        raise ConfigError(source, f"{key}.flow", "the table integrates to 0 kg: nothing would burn")
    return time_s, flow_kgps


def _attach_motor(motor, key: str, source: str | None, previous) -> None:
    reuse = previous is not None and _same(motor, previous, ("thrust_curve", "name"))
    motor._data = previous.data if reuse else _read_motor(motor, key, source)
    for part in ("oxidizer", "fuel"):  # (a flow file's errors name its own key)
        spec = getattr(motor, part)
        if spec is not None:
            def read(spec=spec, part=part) -> None:
                spec._flow_data = _read_flow(spec, f"{key}.{part}", source)

            _naming(f"{key}.{part}.flow", source, read)
    for field, prop in (
        ("propellant_mass", "propellant_mass_kg"),
        ("propellant_cg", "propellant_cg_m"),
    ):
        try:
            getattr(motor, prop)
        except ValueError as exc:
            name = f"{key}.length" if field == "propellant_cg" else f"{key}.{field}"
            hint = f" (or {key}.propellant_cg)" if field == "propellant_cg" else ""
            raise ConfigError(source, name, f"{exc}{hint}") from None


def _nozzle_diameter_m(motor) -> float:
    try:
        return motor.diameter_m
    except ValueError:
        return 0.0


def _attach_aero(rocket, motor, source: str | None, previous) -> None:
    """``previous``: the (rocket, motor) of the config this one was derived from, or None."""
    from srtfs.config.aero_tables import build_aero_tables

    aero = rocket.aerodynamics
    nozzle_m = _nozzle_diameter_m(motor)
    if (
        previous is not None
        and previous[0].aerodynamics.tables is not None
        and _same(rocket, previous[0], ("diameter", "length", "geometry"))
        and _same(
            aero,
            previous[0].aerodynamics,
            ("rasaero", "cd_power_off", "cd_power_on", "cn_alpha", "cp", "cd", "barrowman"),
        )
        and nozzle_m == _nozzle_diameter_m(previous[1])
    ):
        aero._tables = previous[0].aerodynamics.tables
        return
    aero._tables = build_aero_tables(rocket, None, nozzle_diameter_m=nozzle_m, file=source)


def _stage_pairs(cfg: Config) -> list[tuple[str, object]]:
    """(key prefix, stage) of every stage: "" for a one-stage config, "stages.<name>." else."""
    if cfg.stages is None:
        return [("", stage) for stage in cfg.stage_list()]
    return [(f"stages.{stage.name}.", stage) for stage in cfg.stages]


def _attach_stages(cfg: Config, source: str | None, previous: Config | None) -> None:
    """Read every stage's motor file and build its aerodynamic tables."""
    from srtfs.config.models_stages import check_ignition_times

    before = {}
    if previous is not None:
        before = {prefix: stage for prefix, stage in _stage_pairs(previous)}
    for prefix, stage in _stage_pairs(cfg):
        old = before.get(prefix)
        _naming(f"{prefix}motor.thrust_curve", source, _attach_motor, stage.motor,
                f"{prefix}motor", source, old.motor if old is not None else None)
        _naming(f"{prefix}rocket.aerodynamics", source, _attach_aero, stage.rocket, stage.motor,
                source, (old.rocket, old.motor) if old is not None else None)
    if cfg.stages is not None:
        try:
            check_ignition_times(cfg.stages)
        except ValueError as exc:
            key, _, message = str(exc).partition(": ")
            raise ConfigError(source, key, message) from None


def attach_files(cfg: Config, source: str | None, previous: Config | None = None) -> Config:
    """Read the motor, aerodynamics, sounding, forecast, wind-level and flow files onto ``cfg``."""
    from srtfs.config.uncertainty import resolve_uncertainty

    _attach_stages(cfg, source, previous)
    atm = cfg.atmosphere
    if atm.sounding is not None:
        same = previous is not None and previous.atmosphere.sounding == atm.sounding
        if same:
            atm._sounding_data = previous.atmosphere.sounding_data
        else:
            from srtfs.config.weather import other_model
            from srtfs.formats import read_sounding

            def read() -> None:
                atm._sounding_data = other_model(lambda: read_sounding(atm.sounding), atm.sounding,
                                                 "sounding")
                top_m = float(atm._sounding_data.height_m[-1])
                if top_m <= cfg.site.elevation:
                    raise FormatError(atm.sounding, None, f"the sounding ends at {top_m:g} m above "
                                      f"sea level, not above the pad ({cfg.site.elevation:g} m)")

            _naming("atmosphere.sounding", source, read)
    from srtfs.config.weather import attach_weather

    attach_weather(cfg, source, previous)
    from srtfs.config.aero_tables import unused_drag_notes

    for prefix, stage in _stage_pairs(cfg):
        cfg._notes.extend(unused_drag_notes(stage.rocket, prefix))
    try:
        resolve_uncertainty(cfg, final=True)
    except ValueError as exc:
        key, _, message = str(exc).partition(": ")
        raise ConfigError(source, key, message) from None
    return cfg
