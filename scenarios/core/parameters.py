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
import difflib
import functools
import io
import stat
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


#: a plausibility range: (lowest, highest, its source or reason)
Range = tuple[float, float, str]


def check_ranges(model: BaseModel, ranges: dict[str, Range]) -> None:
    """``ValueError`` naming the first field of ``model`` outside its plausible range (for model validators).

    The ranges are physical plausibility, wider than any preset: they catch a unit or a typing error (a
    1e-9 kg m^2 inertia, a CG 100 m high) before it reaches the dynamics.
    """
    for name, (low, high, why) in ranges.items():
        value = getattr(model, name)
        if value is not None and not low <= value <= high:
            raise ValueError(f"{name}: {value:g} is outside the plausible range {low:g} to {high:g} ({why})")


def format_validation_error(err: ValidationError, prefix: str = "") -> str:
    """One line naming the first failing field path and the problem; where fields are missing, every
    missing field (a file written before a field was added lacks them all)."""
    errors = err.errors()
    first = errors[0]
    path = ".".join(str(part) for part in first["loc"])
    where = f"{prefix}.{path}" if prefix and path else (prefix or path)
    message = first["msg"].removeprefix("Value error, ")
    others = [".".join(str(part) for part in e["loc"]) for e in errors[1:] if e["type"] == "missing"]
    if first["type"] == "missing" and others:
        message += f" (also missing: {', '.join(others)})"
    return f"{where}: {message}"


#: Largest YAML file read [bytes]: 256 KiB, 35 times the largest bundled file (plant_paper.yaml, 7.3 kB).
#: Checked before the file is read, so a huge file is refused at once (pure-Python YAML parses about
#: 1 MB/s: a 50 MB file would take a minute).
MAX_YAML_BYTES = 256 * 1024
#: Deepest nesting of YAML collections: the bundled files nest at most 5 levels (a sourced vehicle preset:
#: axles, axle, value); 32 leaves room and stays far below Python's recursion limit.
MAX_YAML_DEPTH = 32
#: Expansion budget of YAML aliases: the nodes all aliases of a file add when each is expanded in place.
#: A reused block (a geometry, a list of events) adds tens; an alias bomb ("billion laughs") adds 10^9.
MAX_YAML_ALIAS_NODES = 10_000
#: Largest CSV file read (measured rig logs, recoil tables) [bytes]: a 1 kHz log of 4 columns over the
#: 600 s longest scenario (and the measured-log span bound) is about 25 MB.
MAX_CSV_BYTES = 32 * 1024 * 1024


class _YamlLimit(yaml.MarkedYAMLError):
    """A YAML file beyond one of the reader's limits (one line, with the line number)."""

    def __init__(self, message: str, mark) -> None:
        super().__init__(problem=message, problem_mark=mark)
        self.message = message


class _GuardedLoader(yaml.SafeLoader):
    """PyYAML's safe loader that refuses duplicate keys, deep nesting and aliases beyond the budget."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._expanded: dict[int, int] = {}  # id(node) -> nodes of its subtree with aliases expanded
        self._alias_nodes = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.AliasEvent):
            event = self.peek_event()
            target = self.anchors.get(event.anchor)
            if target is not None:
                size = self._expanded.get(id(target))
                if size is None:
                    raise _YamlLimit(f"alias *{event.anchor} refers to a node that contains it "
                                     f"(recursive aliases are not allowed)", event.start_mark)
                self._alias_nodes += size
                if self._alias_nodes > MAX_YAML_ALIAS_NODES:
                    raise _YamlLimit(f"aliases expand to more than {MAX_YAML_ALIAS_NODES} nodes "
                                     f"(alias *{event.anchor}; write the values out or use fewer aliases)",
                                     event.start_mark)
            return super().compose_node(parent, index)
        self._depth += 1
        if self._depth > MAX_YAML_DEPTH:
            raise _YamlLimit(f"nested more than {MAX_YAML_DEPTH} levels deep", self.peek_event().start_mark)
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
        if isinstance(node, yaml.MappingNode):
            seen: set[tuple[str, str]] = set()
            for key, _ in node.value:
                if isinstance(key, yaml.ScalarNode) and key.tag != "tag:yaml.org,2002:merge":
                    if (key.tag, key.value) in seen:
                        raise _YamlLimit(f"duplicate key {key.value!r} (each key at most once in a mapping)",
                                         key.start_mark)
                    seen.add((key.tag, key.value))
            size = 1 + sum(self._expanded.get(id(k), 1) + self._expanded.get(id(v), 1) for k, v in node.value)
        elif isinstance(node, yaml.SequenceNode):
            size = 1 + sum(self._expanded.get(id(v), 1) for v in node.value)
        else:
            size = 1
        self._expanded[id(node)] = size
        return node


@functools.lru_cache(maxsize=256)
def _parse_yaml(text: str) -> Any:
    """YAML parsed once per distinct text (keyed by the file's content, so an edited file is reparsed;
    callers get a deep copy). A sweep worker reads the same presets for every run: parsing them was
    0.13-0.25 s of each run."""
    loader = _GuardedLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def read_text_file(path: Path, limit_bytes: int, kind: str) -> str:
    """A regular UTF-8 text file of at most ``limit_bytes``; every refusal is one :class:`ParameterError`
    naming the file (the size is checked before anything is read)."""
    path = Path(path)
    try:
        info = path.stat()
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read file ({exc.strerror})") from None
    if not stat.S_ISREG(info.st_mode):
        raise ParameterError(f"{path}: not a regular file (expected a {kind} file)")
    if info.st_size > limit_bytes:
        raise ParameterError(f"{path}: {info.st_size} bytes, larger than the {limit_bytes // 1024} KiB a {kind} "
                             f"file may have")
    try:
        with path.open("rb") as handle:
            raw = handle.read(limit_bytes + 1)
    except OSError as exc:
        raise ParameterError(f"{path}: cannot read file ({exc.strerror})") from None
    if len(raw) > limit_bytes:
        raise ParameterError(f"{path}: larger than the {limit_bytes // 1024} KiB a {kind} file may have")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{path}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); "
                             f"expected a UTF-8 {kind} file") from None


def read_yaml_mapping(path: Path) -> dict[str, Any]:
    """Read a YAML file that must hold a mapping; errors name the file (and the line where there is one).

    Refused, one line each: a file over :data:`MAX_YAML_BYTES`, not UTF-8, nested deeper than
    :data:`MAX_YAML_DEPTH`, aliases expanding to more than :data:`MAX_YAML_ALIAS_NODES` nodes, a key
    given twice in one mapping, malformed YAML.
    """
    text = read_text_file(path, MAX_YAML_BYTES, "YAML")
    try:
        data = copy.deepcopy(_parse_yaml(text))
    except _YamlLimit as exc:
        raise ParameterError(f"{path}: line {exc.problem_mark.line + 1}: {exc.message}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}:" if mark is not None else ""
        problem = getattr(exc, "problem", None)
        raise ParameterError(f"{path}:{where} malformed YAML" + (f" ({problem})" if problem else "")) from None
    if not isinstance(data, dict):
        raise ParameterError(f"{path}: expected a mapping at the top level")
    return data


def read_csv_rows(path: Path) -> list[list[str]]:
    """All rows of a UTF-8 CSV file of at most :data:`MAX_CSV_BYTES`; problems raise :class:`ParameterError`."""
    text = read_text_file(path, MAX_CSV_BYTES, "CSV")
    try:
        return list(csv.reader(io.StringIO(text, newline="")))
    except csv.Error as exc:
        raise ParameterError(f"{path}: malformed CSV ({exc})") from None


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


def mutable_dump(model: BaseModel) -> dict[str, Any]:
    """``model.model_dump()`` with its tuples turned into lists, so that :func:`set_dotted` can replace items."""

    def lists(node: Any) -> Any:
        if isinstance(node, dict):
            return {k: lists(v) for k, v in node.items()}
        if isinstance(node, (list, tuple)):
            return [lists(v) for v in node]
        return node

    return lists(model.model_dump())


def set_dotted(data: dict[str, Any], dotted: str, value: Any, prefix: str = "", whole_groups: bool = False) -> None:
    """Set field ``dotted`` of a model dump in place (an integer segment indexes a list: ``axles.0.x_m``).

    An unknown field raises :class:`ParameterError` ``{prefix}{dotted}: unknown field`` (with a close match);
    a group (mapping or list) is replaced whole only with ``whole_groups``.
    """

    def member(node: Any, key: str) -> Any:
        if isinstance(node, dict):
            return node.get(key)
        if isinstance(node, list) and key.isdigit() and int(key) < len(node):
            return node[int(key)]
        return None

    target: Any = data
    parts = dotted.split(".")
    for part in parts[:-1]:
        target = member(target, part)
        if target is None:
            raise ParameterError(f"{prefix}{dotted}: unknown field")
    last: Any = parts[-1]
    if isinstance(target, list):
        if not (last.isdigit() and int(last) < len(target)):
            raise ParameterError(f"{prefix}{dotted}: unknown field")
        last = int(last)
    elif not isinstance(target, dict) or last not in target:
        close = difflib.get_close_matches(last, list(target) if isinstance(target, dict) else [], n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ParameterError(f"{prefix}{dotted}: unknown field{hint}")
    if not whole_groups and isinstance(target[last], (dict, list)):
        raise ParameterError(f"{prefix}{dotted}: is a group; override its fields one by one")
    target[last] = value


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
