"""Loading of parameter presets: YAML files whose every value carries its source.

A preset file maps each parameter name to ``{value: ..., source: "..."}``. The
source is mandatory (paper table, public data set, or "assumed: ..., because ...").
:func:`load_sourced_yaml` strips the sources, validates the values with the
subsystem's pydantic model (unknown, missing, non-finite and out-of-range values
are rejected with the field named) and returns the frozen model together with the
sources, so reports can cite them.
"""

from __future__ import annotations

import copy
import csv
import functools
from pathlib import Path
from typing import Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

ModelT = TypeVar("ModelT", bound=BaseModel)


class ParameterError(ValueError):
    """A parameter file or value is invalid; the message names the field."""


class FrozenParams(BaseModel):
    """Base class of every parameter model: frozen, unknown keys rejected, finite numbers only."""

    model_config = ConfigDict(frozen=True, extra="forbid", allow_inf_nan=False, strict=False)


def format_validation_error(err: ValidationError, prefix: str = "") -> str:
    """One line naming the first failing field path and the problem."""
    first = err.errors()[0]
    path = ".".join(str(part) for part in first["loc"])
    where = f"{prefix}.{path}" if prefix and path else (prefix or path)
    message = first["msg"].removeprefix("Value error, ")
    return f"{where}: {message}"


@functools.lru_cache(maxsize=256)
def _parse_yaml(text: str) -> Any:
    """YAML parsed once per distinct text (keyed by the file's content, so an edited file is reparsed;
    callers get a deep copy). A sweep worker reads the same presets for every run: parsing them was
    0.13-0.25 s of each run."""
    return yaml.safe_load(text)


def read_yaml_mapping(path: Path) -> dict[str, Any]:
    """Read a YAML file that must hold a mapping; errors name the file."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read file ({exc.strerror})") from None
    try:
        data = copy.deepcopy(_parse_yaml(text))
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        raise ParameterError(f"{path}:{where} malformed YAML") from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: expected a mapping at the top level")
    return data


def read_csv_rows(path: Path) -> list[list[str]]:
    """All rows of a UTF-8 CSV file; unreadable or malformed files raise :class:`ParameterError`."""
    try:
        with Path(path).open(newline="", encoding="utf-8") as handle:
            return list(csv.reader(handle))
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read file ({exc.strerror})") from None
    except (csv.Error, UnicodeDecodeError):
        raise ParameterError(f"{path}: malformed CSV") from None


def split_sourced(data: dict[str, Any], context: str) -> tuple[dict[str, Any], dict[str, str]]:
    """Split ``{name: {value, source}}`` (nested mappings allowed) into values and sources."""
    values: dict[str, Any] = {}
    sources: dict[str, str] = {}
    for name, entry in data.items():
        where = f"{context}.{name}" if context else str(name)
        if isinstance(entry, dict) and "value" in entry:
            extra = set(entry) - {"value", "source"}
            if extra:
                raise ParameterError(f"{where}: unknown key(s) {sorted(extra)} (expected value, source)")
            source = entry.get("source")
            if not isinstance(source, str) or not source.strip():
                raise ParameterError(f"{where}: missing 'source' (cite the origin or the reason)")
            values[name] = entry["value"]
            sources[where] = source
        elif isinstance(entry, dict):
            sub_values, sub_sources = split_sourced(entry, where)
            values[name] = sub_values
            sources.update(sub_sources)
        elif isinstance(entry, list):
            items = []
            for i, item in enumerate(entry):
                if not isinstance(item, dict):
                    raise ParameterError(f"{where}[{i}]: expected a mapping of sourced values")
                sub_values, sub_sources = split_sourced(item, f"{where}[{i}]")
                items.append(sub_values)
                sources.update(sub_sources)
            values[name] = items
        else:
            raise ParameterError(f"{where}: expected {{value: ..., source: ...}}")
    return values, sources


def validate_model(model: type[ModelT], values: dict[str, Any], context: str) -> ModelT:
    """Validate ``values`` against ``model``; raise :class:`ParameterError` naming the field."""
    try:
        return model.model_validate(values)
    except ValidationError as err:
        raise ParameterError(format_validation_error(err, context)) from None


def load_sourced_yaml(path: Path, model: type[ModelT]) -> tuple[ModelT, dict[str, str]]:
    """Load a sourced preset file and validate it; returns (parameters, sources)."""
    data = read_yaml_mapping(path)
    data.pop("description", None)
    values, sources = split_sourced(data, "")
    return validate_model(model, values, Path(path).stem), sources
