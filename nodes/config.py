"""One way to read configuration: YAML files, their fields, and parameter dataclasses built from mappings.

Every file kind (scenario, sweep, lincov, node parameters) is read with :func:`load_yaml` and checked
through :class:`Fields`; a parameter section becomes its dataclass through :func:`parameters`, each
field checked against its annotation. A problem is one line, ``<file>: <field>: <value>: <problem>``
(:class:`nodes.errors.ConfigError`, exit status 2). Numbers are YAML numbers: text is never a number,
and floats are read as an engineer writes them (``1e-14``, ``1.0e6``, ``5.184e5``), which PyYAML's YAML
1.1 rules would read as text.

Model classes check their own values with :func:`require`, which raises :class:`FieldError` (field,
value, problem); the reader that knows the file and the section's place in it turns it into the line.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
import stat
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

import yaml

from nodes.errors import ConfigError

T = TypeVar("T")
REQUIRED: Any = type("Required", (), {"__repr__": lambda self: "REQUIRED"})()


class FieldError(ValueError):
    """A bad value of a field, found where the file is not known: ``field: value: problem``."""

    def __init__(self, field: str, value: Any, problem: str) -> None:
        super().__init__(f"{field}: {value!r}: {problem}")
        self.field, self.value, self.problem = field, value, problem

    def within(self, prefix: str) -> FieldError:
        """The same error, its field under ``prefix`` (``"spacecraft[mms1].receiver"``)."""
        return FieldError(f"{prefix}.{self.field}" if prefix else self.field, self.value, self.problem)


def require(condition: bool, where: str, value: Any, what: str) -> None:
    """Raise ``FieldError(where, value, "must be <what>")`` unless ``condition``."""
    if not condition:
        raise FieldError(where, value, f"must be {what}")


# ---- YAML ---------------------------------------------------------------------------------------------
SEED_MAX = 2**63 - 1  # seeds are ROS integer parameters: int64
MAX_FILE_BYTES = 1 << 20  # a configuration file is text an engineer writes: the largest shipped is 9 kB
MAX_DEPTH = 64  # nesting of mappings and lists (the deepest shipped file has 6 levels)
MAX_VALUES = 100_000  # values after aliases are expanded (an anchor "bomb" expands to billions)


class _Loader(yaml.SafeLoader):
    """Safe YAML, plus: floats as engineers write them (YAML 1.1 wants a dot and a signed exponent); a
    repeated key is an error instead of the last one silently winning; keys are text; bounded nesting
    and alias expansion, so that no file can exhaust the stack or the memory of what reads it."""

    depth = 0

    def compose_node(self, parent, index):
        self.depth += 1
        try:
            if self.depth > MAX_DEPTH:
                raise yaml.composer.ComposerError(
                    None, None, f"nested deeper than {MAX_DEPTH} levels", self.peek_event().start_mark
                )
            return super().compose_node(parent, index)
        finally:
            self.depth -= 1

    def get_single_node(self):
        node = super().get_single_node()
        if node is not None and _expanded_size(node, {}) > MAX_VALUES:
            raise yaml.composer.ComposerError(
                None, None, f"expands to more than {MAX_VALUES} values through its aliases", node.start_mark
            )
        return node

    def construct_mapping(self, node, deep=False):
        seen = set()
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode):
                kind = "list" if isinstance(key_node, yaml.SequenceNode) else "mapping"
                raise yaml.constructor.ConstructorError(
                    None, None, f"a {kind} as a key (field names are text)", key_node.start_mark
                )
            key = self.construct_object(key_node, deep=deep)
            if not isinstance(key, str):
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is not text (field names are text)", key_node.start_mark
                )
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"duplicate key {key!r}", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep)


def _expanded_size(node, sizes: dict[int, int]) -> int:
    """The number of values ``node`` stands for with every alias expanded (shared nodes counted once per
    use, each computed once); a node inside itself (a recursive alias) counts as too many."""
    if id(node) in sizes:
        return sizes[id(node)]
    sizes[id(node)] = MAX_VALUES + 1  # while its children are counted: a cycle is too many
    children = node.value if isinstance(node, yaml.SequenceNode) else []
    if isinstance(node, yaml.MappingNode):
        children = [n for pair in node.value for n in pair]
    total = 1
    for child in children:
        total += _expanded_size(child, sizes)
        if total > MAX_VALUES:
            break
    sizes[id(node)] = total
    return total


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"),
    list("-+0123456789"),
)


def parse_yaml(text: str, source: str | Path) -> Any:
    """The YAML document ``text`` (from ``source``, for the error line)."""
    try:
        return yaml.load(text, Loader=_Loader)  # a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise ConfigError(
            f"{source}: malformed YAML: {where}{getattr(exc, 'problem', None) or exc}"
        ) from None


def load_yaml(path: str | Path) -> Any:
    """A YAML file's content, or a ConfigError naming the file. Only a regular file of UTF-8 text up to
    MAX_FILE_BYTES is read (not a device, a FIFO, a directory or a binary file)."""
    try:
        with open(path, "rb", opener=lambda p, flags: os.open(p, flags | os.O_NONBLOCK)) as f:
            info = os.fstat(f.fileno())
            if not stat.S_ISREG(info.st_mode):
                raise ConfigError(f"{path}: not a regular file")
            if info.st_size > MAX_FILE_BYTES:
                raise ConfigError(
                    f"{path}: {info.st_size} bytes: larger than {MAX_FILE_BYTES} (not a configuration file?)"
                )
            data = f.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read: {exc.strerror}") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: byte {exc.start}: {data[exc.start]:#04x}: not UTF-8 text (save the file as UTF-8)"
        ) from None
    if "\0" in text:
        raise ConfigError(f"{path}: byte {text.index(chr(0))}: 0x00: a binary file, not YAML text")
    return parse_yaml(text, path)


def load_mapping(path: str | Path, what: str) -> Fields:
    """The top-level mapping of a configuration file (``what`` it should hold, for the error)."""
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of {what} at the top level")
    return Fields(path, data)


def output_directory(out: Path, what: str, option: str = "--out", hint: str = "") -> Path:
    """``out`` as a directory ``what`` can be written to, created if need be, before any work starts;
    else a ConfigError naming the option (none for a default) and the path (``hint`` added to the line)."""
    out = Path(out)
    named = f"{option} {out}" if option else str(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{named}: exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"{named}: cannot write {what} there: {exc.strerror}{hint}") from None
    if not os.access(out, os.W_OK):
        raise ConfigError(f"{named}: cannot write {what} there: not writable{hint}")
    return out


# ---- values -------------------------------------------------------------------------------------------
def check_value(value: Any, kind: Any, field: str) -> Any:
    """``value`` as the annotation ``kind`` wants it (ints as floats for a float field, lists as tuples
    for a tuple field), or FieldError. Understood: float, int, bool, str, X | None, tuple[X, ...],
    tuple[X, Y, ...], list[X], dict/Mapping, Any; anything else passes unchecked."""
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        rest = [a for a in args if a is not type(None)]
        if len(rest) == 1:
            return check_value(value, rest[0], field)
        return value
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not _finite(value):
            raise FieldError(field, _shown(value), "expected a finite number" + _unit_hint(field, value))
        return float(value)
    if kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise FieldError(field, value, "expected a whole number")
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise FieldError(field, value, "expected true or false")
        return value
    if kind is str:
        if not isinstance(value, str):
            raise FieldError(field, value, "expected text")
        return value
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            raise FieldError(field, value, f"expected a list of {_name(args[0]) if args else 'values'}")
        if origin is tuple and args and args[-1] is not Ellipsis and len(value) != len(args):
            raise FieldError(field, value, f"expected a list of {len(args)} {_name(args[0])}s")
        kinds = [args[0]] * len(value) if origin is list or args[-1:] == (Ellipsis,) else list(args)
        items = [
            check_value(v, k, f"{field}[{i}]") for i, (v, k) in enumerate(zip(value, kinds, strict=True))
        ]
        return tuple(items) if origin is tuple else items
    if kind in (dict, Mapping) or origin in (dict, Mapping):
        if not isinstance(value, Mapping):
            raise FieldError(field, value, "expected a mapping")
        return dict(value)
    if kind is list:
        if not isinstance(value, list):
            raise FieldError(field, value, "expected a list")
        return value
    if isinstance(kind, tuple):  # one of several plain types, e.g. (str, int)
        if isinstance(value, bool) or not isinstance(value, kind):
            raise FieldError(field, value, f"expected {' or '.join(_name(k) for k in kind)}")
        return value
    return value


def _finite(value: int | float) -> bool:
    try:
        return math.isfinite(value)
    except OverflowError:  # an int beyond the float range (a 400-digit number)
        return False


def _shown(value: Any) -> Any:
    """A value as an error line shows it: a number of hundreds of digits by its magnitude."""
    if isinstance(value, int) and not isinstance(value, bool) and abs(value) > 10**30:
        return f"{'-' if value < 0 else ''}<{len(str(abs(value)))}-digit number>"
    return value


def _name(kind: Any) -> str:
    return {float: "number", int: "whole number", str: "text", bool: "true/false"}.get(kind, str(kind))


def _unit_hint(field: str, value: Any) -> str:
    """A hint for ``"6 days"`` in ``duration_s``: the unit is in the name, the value a plain number."""
    unit = field.rsplit("_", 1)[-1] if "_" in field else ""
    return (
        f" (a plain number, in the unit the name gives: '{unit}')" if isinstance(value, str) and unit else ""
    )


def parameters(cls: type[T], mapping: Mapping[str, Any] | None, section: str = "") -> T:
    """``cls(**mapping)`` for a parameter dataclass, every field checked against its annotation; unknown
    fields and bad values raise FieldError with the field relative to the section (the class's own
    checks may name it ``<section>.<field>``)."""
    mapping = dict(mapping or {})
    hints = typing.get_type_hints(cls)
    known = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    for name in mapping:
        if name not in known:
            raise FieldError(name, mapping[name], f"unknown field (known: {', '.join(sorted(known))})")
    values = {name: check_value(v, hints[name], name) for name, v in mapping.items()}
    try:
        return cls(**values)
    except FieldError as exc:
        field = exc.field.removeprefix(f"{section}.") if section else exc.field
        raise FieldError(field, exc.value, exc.problem) from None


def with_case(cls: type[T], mapping: Mapping[str, Any] | None, section: str, cases: Mapping[str, tuple], fields: tuple[str, ...]) -> T:  # fmt: skip
    """A parameter dataclass from a section whose ``case:`` selects a row of a table (``cases``: case ->
    the values of ``fields``), its other fields overriding the row."""
    mapping = dict(mapping or {})
    case = mapping.pop("case", "baseline")
    if case not in cases:
        raise FieldError("case", case, f"must be one of {sorted(cases)}")
    return parameters(cls, dict(zip(fields, cases[case], strict=True)) | mapping, section)


# ---- files --------------------------------------------------------------------------------------------
class Fields:
    """Typed access to one mapping of a configuration file; every problem is a ConfigError
    ``<file>: <field>: <value>: <problem>`` naming the field by its path in the file."""

    def __init__(self, source: str | Path, data: Mapping[str, Any], where: str = "") -> None:
        self.source, self.data, self.where = source, data, where

    def path(self, key: str | int) -> str:
        """The field ``key`` of this mapping by its path in the file (a ``where`` ending in ": " names a
        mapping read like a file of its own, e.g. ``variants[0].set: orbit.raan_deg``)."""
        if isinstance(key, int):
            return f"{self.where}[{key}]"
        return f"{self.where}.{key}" if self.where and not self.where.endswith(": ") else f"{self.where}{key}"

    def fail(self, key: str | int, problem: str, value: Any = REQUIRED) -> typing.NoReturn:
        where = self.path(key) if key != "" else self.where or "top level"
        text = problem if value is REQUIRED else f"{value!r}: {problem}"
        raise ConfigError(f"{self.source}: {where}: {text}")

    def error(self, exc: FieldError) -> typing.NoReturn:
        """A FieldError of this mapping's section, as the file's error line."""
        where = exc.within(self.where)
        raise ConfigError(f"{self.source}: {where.field}: {where.value!r}: {where.problem}") from None

    def call(self, key: str, fn, *args, **kwargs):
        """``fn(*args, **kwargs)``: a FieldError it raises names a field of this mapping; another
        ValueError is reported at ``key``."""
        try:
            return fn(*args, **kwargs)
        except FieldError as exc:
            self.error(exc)
        except (ValueError, TypeError) as exc:
            self.fail(key, str(exc))

    def known(self, allowed) -> None:
        for key in self.data:
            if key not in allowed:
                self.fail(key, f"unknown field (known: {', '.join(sorted(allowed))})", self.data[key])

    def get(
        self, key: str, kind: Any, default: Any = REQUIRED, check=None, problem: str = "invalid value"
    ) -> Any:
        """The value at ``key`` as the annotation ``kind`` wants it (``default`` when missing or null),
        and, if ``check`` is given, for which ``check(value)`` holds (else ``key: value: problem``)."""
        if key not in self.data or (self.data[key] is None and default is not REQUIRED):
            if default is REQUIRED:
                self.fail(key, "missing (required)")
            return default
        try:
            value = check_value(self.data[key], kind, key)
        except FieldError as exc:
            self.error(exc)
        if check is not None and not check(value):
            self.fail(key, problem, value)
        return value

    def number(self, key: str, default: Any = REQUIRED, check=None, problem: str = "invalid value") -> float:
        return self.get(key, float, default, check, problem)

    def names(self, key: str, allowed, default: Any = REQUIRED) -> tuple[str, ...]:
        """A list of names at ``key``, each one of ``allowed``."""
        value = self.get(key, list, default)
        for v in value:
            if v not in allowed:
                self.fail(key, f"entries must be among {', '.join(allowed)}", v)
        return tuple(value)

    def check(self, key: str, value: Any, ok: bool, problem: str) -> Any:
        """``value`` (read from ``key``) if ``ok``, else the error ``key: value: problem``."""
        if not ok:
            self.fail(key, problem, value)
        return value

    def at(self, key: str | int) -> Fields:
        """This mapping's field ``key`` as a location (for errors), whatever it holds."""
        value = self.data.get(key) if isinstance(key, str) else None
        return Fields(self.source, value if isinstance(value, Mapping) else {}, self.path(key))

    def sub(self, key: str, default: Any = REQUIRED) -> Fields:
        """The mapping at ``key`` (``default``: a mapping used when it is missing)."""
        return Fields(self.source, self.get(key, dict, default), self.path(key))

    def each(self, key: str, default: Any = REQUIRED) -> list[Fields]:
        """The mappings of the list at ``key``."""
        items = self.get(key, list, default)
        out = []
        for i, item in enumerate(items):
            if not isinstance(item, Mapping):
                Fields(self.source, {}, self.path(key)).fail(i, "expected a mapping", item)
            out.append(Fields(self.source, item, f"{self.path(key)}[{i}]"))
        return out

    def build(self, make):
        """``make(mapping)`` of this mapping (a parameters object), its errors at their field here."""
        try:
            return make(self.data)
        except FieldError as exc:
            self.error(exc)
        except (ValueError, TypeError) as exc:
            self.fail("", str(exc))

    def params(self, cls: type[T], section: str = "") -> T:
        """This mapping as the parameter dataclass ``cls`` (see :func:`parameters`)."""
        return self.build(lambda mapping: parameters(cls, mapping, section))
