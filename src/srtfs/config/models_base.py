"""Shared pieces of the config models: the strict base model, file paths, inline tables."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, BeforeValidator, ConfigDict, PrivateAttr, ValidationInfo

from srtfs.config.units import KINDS, Unit, UnitMismatch, convert


class StrictModel(BaseModel):
    """extra="forbid"; equality compares the user's config only (not the files read for it)."""

    model_config = ConfigDict(extra="forbid", validate_default=True)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BaseModel):
            return NotImplemented
        return type(self) is type(other) and self.model_dump() == other.model_dump()

    __hash__ = None  # type: ignore[assignment]


class WrittenKeys(StrictModel):
    """A section that remembers the keys the user wrote (its notes on keys nothing reads): a
    config derived by ``with_values`` is given its source's (the loader's ``revalidate``), as its
    own ``model_fields_set`` holds every field."""

    _written: frozenset | None = PrivateAttr(default=None)

    @property
    def written(self) -> frozenset:
        """The keys of this section the user wrote in the config."""
        return self._written if self._written is not None else frozenset(self.model_fields_set)


def resolve_path(value: Any, info: ValidationInfo) -> str:
    """A file path made absolute against the config file's folder (``context["base_dir"]``)."""
    if not isinstance(value, (str, Path)) or not str(value).strip():
        raise ValueError(f"expected a file path, got {value!r}")
    path = Path(str(value).strip()).expanduser()
    base = (info.context or {}).get("base_dir")
    if not path.is_absolute() and base is not None:
        path = Path(base) / path
    # Absolute and normalised, but not through symbolic links: errors name the path as written.
    return os.path.normpath(str(path)) if path.is_absolute() else str(path)


FilePath = Annotated[str, BeforeValidator(resolve_path)]


def _pairs(value: Any, units: tuple[str, str], what: str) -> list[list[float]]:
    """[[x, y], ...] with values converted to SI (each value may carry units)."""
    if not isinstance(value, list) or not value:
        raise ValueError(f"expected a file path or a non-empty list of {what} pairs")
    rows = []
    for i, row in enumerate(value):
        if not isinstance(row, (list, tuple)) or len(row) != 2:
            raise ValueError(f"row {i + 1}: expected a pair [{what}], got {row!r}")
        try:
            rows.append(
                [
                    convert(row[0], Unit(units[0], *KINDS[units[0]])),
                    convert(row[1], Unit(units[1], *KINDS[units[1]])),
                ]
            )
        except UnitMismatch as exc:
            raise ValueError(f"row {i + 1}: {exc}") from None
    return rows


def curve_spec(units: tuple[str, str], what: str):
    """A validator for 'a CSV/motor file path or inline [[x, y], ...]' fields."""

    def validate(value: Any, info: ValidationInfo) -> str | list[list[float]]:
        if isinstance(value, (str, Path)):
            return resolve_path(value, info)
        return _pairs(value, units, what)

    return validate


def table_spec(value: Any, info: ValidationInfo) -> str | dict | list:
    """A table: a CSV path, inline ``{mach: [...], value: [...]}`` or [[mach, v], ...]."""
    if isinstance(value, (str, Path)):
        return resolve_path(value, info)
    if isinstance(value, dict):
        if set(value) != {"mach", "value"}:
            raise ValueError(f"an inline table has keys 'mach' and 'value', got {sorted(value)}")
        mach, val = value["mach"], value["value"]
        if not (
            isinstance(mach, list) and isinstance(val, list) and mach and len(mach) == len(val)
        ):
            raise ValueError("an inline table needs lists 'mach' and 'value' of the same length")
        return {"mach": [_number(m) for m in mach], "value": [_number(v) for v in val]}
    if isinstance(value, list):
        return _pairs(value, ("", ""), "mach, value")
    raise ValueError(f"expected a CSV path or an inline table, got {value!r}")


def _number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"expected a number, got {value!r}")
    return float(value)


TableSpec = Annotated[Any, BeforeValidator(table_spec)]
