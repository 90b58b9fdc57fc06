"""pydantic's ValidationError → one ConfigError naming the file, the dotted key and the fix."""

from __future__ import annotations

import difflib
import re
import unicodedata
from typing import Any

from pydantic import ValidationError

from srtfs.errors import ConfigError, FormatError

_KEYED = re.compile(r"^([A-Za-z_][\w.\-]*(?:\[\d+\])?): (.+)$", re.S)


def _key_parts(loc: tuple, data: Any, error_type: str) -> list[str]:
    """Names along ``loc`` that exist in the input (union tags dropped; recovery items by name)."""
    parts, node = [], data
    for i, item in enumerate(loc):
        last = i == len(loc) - 1
        if isinstance(node, dict) and item in node:
            parts.append(str(item))
            node = node[item]
        elif isinstance(node, list) and isinstance(item, int) and 0 <= item < len(node):
            name = node[item].get("name") if isinstance(node[item], dict) else None
            by_name = parts in (["recovery"], ["stages"]) or (
                len(parts) == 3 and parts[0] == "stages" and parts[2] == "recovery")
            if by_name and isinstance(name, str) and name:
                parts.append(name)
            elif parts:
                parts[-1] += f"[{item + 1}]"
            node = node[item]
        elif last and error_type == "missing" and isinstance(item, str):
            parts.append(item)
    return parts


def _expected_keys(parts: list[str]) -> list[str]:
    from srtfs.config.paths import _model_in, _schema_walk

    if not parts:
        from srtfs.config.models import Config

        return list(Config.model_fields)
    if parts[:2] in (["uncertainty", "dispersions"], ["uncertainty", "noise"]) and len(parts) > 2:
        from srtfs.config.models_sim import Dispersion, Noise  # (a dispersed key holds dots)

        return list((Dispersion if parts[1] == "dispersions" else Noise).model_fields)
    found = _schema_walk(".".join(parts))
    if found is None and parts[0] == "recovery" and len(parts) == 2:
        from srtfs.config.models import RecoveryDevice

        return list(RecoveryDevice.model_fields)
    if found is None and parts[0] == "stages" and len(parts) == 2:
        from srtfs.config.models import Stage

        return list(Stage.model_fields)
    if found is None:
        return []
    model, name = found
    sub = _model_in(model.model_fields[name].annotation)
    return list(sub.model_fields) if sub is not None else []


def _unit_of(parts: list[str]) -> str:
    from srtfs.config.paths import quantity_unit

    try:
        return quantity_unit(".".join(parts))
    except ConfigError:
        return ""


def _message(error: dict, parts: list[str]) -> str:
    kind, msg, given = error["type"], error["msg"], error.get("input")
    if kind == "extra_forbidden":
        expected = _expected_keys(parts[:-1])
        close = difflib.get_close_matches(parts[-1], expected, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        return f"unknown key{hint} (expected one of: {', '.join(expected)})" if expected else "unknown key"
    if kind == "missing":
        return "required key is missing"
    if kind in ("value_error", "assertion_error"):
        return msg.removeprefix("Value error, ").removeprefix("Assertion failed, ")
    msg = msg.replace("Input should be", "must be")
    if kind == "int_from_float":  # pydantic's own text already says "got a number with ..."
        return f"must be a whole number, got {given!r}"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return f"expected a mapping of keys, got {_short(given)}"
    if isinstance(given, float):
        unit = _unit_of(parts)
        return f"{msg}, got {given:g}{' ' + unit if unit else ''}"
    return f"{msg}, got {_short(given)}"


def _short(value: Any, limit: int = 80) -> str:
    """repr of a value the user gave, cut to ``limit`` characters (a whole section stays one line)."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _visible(name: str) -> str:
    """A key as text a user can read: invisible or look-alike characters escaped."""
    if all(c.isascii() and c.isprintable() for c in name):
        return name
    if all(unicodedata.category(c)[0] in "LNP" or c in "_-." for c in name):
        return name  # letters of another script are shown as they are (errors quote them)
    return "".join(c if unicodedata.category(c)[0] in "LNPS" or c in "_-." else
                   c.encode("unicode_escape").decode("ascii") for c in name)


def _misspelt(errors: list[dict], error: dict, data: Any) -> str:
    """'; found 'rail_lenght': did you mean 'rail_length'?' for a missing key spelt wrong."""
    loc = tuple(error["loc"])
    for other in errors:
        oloc = tuple(other["loc"])
        if other["type"] == "extra_forbidden" and oloc[:-1] == loc[:-1] and isinstance(oloc[-1], str):
            if difflib.get_close_matches(str(loc[-1]), [oloc[-1]], n=1, cutoff=0.6):
                return f"; found '{_visible(oloc[-1])}': did you mean {loc[-1]!r}?"
    return ""


def translate(exc: ValidationError, data: Any, file: str | None) -> ConfigError:
    """The first error of ``exc`` as a ConfigError(file, 'dotted.key', message)."""
    errors = exc.errors(include_url=False)
    error = errors[0]
    parts = _key_parts(tuple(error["loc"]), data, error["type"])
    message = _message(error, parts)
    if error["type"] == "missing":
        message += _misspelt(errors, error, data)
    parts = [_visible(p) for p in parts]
    keyed = _KEYED.match(message)
    if error["type"] == "value_error" and keyed:
        parts = [*parts, *keyed.group(1).split(".")]
        message = keyed.group(2)
    return ConfigError(file, ".".join(parts) or None, message)


def naming(key: str, source: str | None, read, *args):
    """``read(*args)``; a FormatError also names the config key (and file) that pointed at it:
    ``m.eng:3: ... (named by motor.thrust_curve in c.yaml)``."""
    try:
        return read(*args)
    except FormatError as exc:
        if "(named by " in exc.message or key in exc.path:  # named already (an inline table: its key)
            raise
        where = f"{key} in {source}" if source else key
        raise FormatError(exc.path, exc.line, f"{exc.message} (named by {where})") from None
