"""Building the sensor-model parameter dataclasses from plain mappings (scenario YAML sections).

Errors name the section, the field and the offending value, so a scenario author can fix the file.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, TypeVar

T = TypeVar("T")


def params_from_mapping(cls: type[T], mapping: Mapping[str, Any] | None, section: str) -> T:
    """``cls(**mapping)`` for a parameter dataclass. Numeric and boolean fields are type-checked (None
    only where the annotation allows it); others (strings, tuples) are passed on for the class's own
    ``__post_init__`` checks. Unknown fields and bad values raise ``ValueError`` naming them."""
    mapping = dict(mapping or {})
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(mapping) - set(fields))
    if unknown:
        raise ValueError(f"{section}: unknown field(s) {unknown}; known: {sorted(fields)}")
    values = {}
    for name, value in mapping.items():
        if value is None and "None" in str(fields[name].type):
            values[name] = None
            continue
        default = getattr(cls, name, None)
        values[name] = _coerce(value, default, f"{section}.{name}")
    return cls(**values)


def _coerce(value: Any, default: Any, where: str) -> Any:
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ValueError(f"{where}: expected true/false, got {value!r}")
        return value
    if isinstance(default, float | int) and default is not None:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ValueError(f"{where}: expected a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"{where}: expected a finite number, got {value!r}")
        return float(value) if isinstance(default, float) else value
    return value


def require(condition: bool, where: str, value: Any, what: str) -> None:
    """Raise ``ValueError("<where> = <value>: must be <what>")`` unless ``condition``."""
    if not condition:
        raise ValueError(f"{where} = {value!r}: must be {what}")
