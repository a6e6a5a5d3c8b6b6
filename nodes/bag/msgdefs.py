"""Message definitions and type hashes from the installed ROS interface packages.

The MCAP ``ros2msg`` schema of a type is its ``.msg`` text followed by every type it depends on, each
under an ``=`` rule and a ``MSG: pkg/Type`` line (the rosbag2 / Foxglove convention). The texts and the
RIHS01 type hashes are read from the packages' ``share/<pkg>/msg/`` files, found on
``AMENT_PREFIX_PATH`` (a ROS install) or under ``sys.prefix`` (the PyPI wheels).
"""

from __future__ import annotations

import functools
import json
import os
import re
import sys
from pathlib import Path

PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16", "int32", "uint32",
    "int64", "uint64", "string", "wstring",
}  # fmt: skip
RULE = "=" * 80


def _prefixes() -> list[Path]:
    paths = [Path(p) for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    return [*paths, Path(sys.prefix)]


@functools.cache
def _interface_file(type_name: str, suffix: str) -> Path:
    package, _, name = type_name.split("/")
    for prefix in _prefixes():
        path = prefix / "share" / package / "msg" / f"{name}{suffix}"
        if path.is_file():
            return path
    searched = ", ".join(str(p / "share") for p in _prefixes())
    raise FileNotFoundError(f"no {package}/msg/{name}{suffix} under {searched}")


def msg_text(type_name: str) -> str:
    """The installed ``.msg`` text of ``pkg/msg/Type``."""
    return _interface_file(type_name, ".msg").read_text()


def _dependencies(type_name: str, text: str) -> list[str]:
    package = type_name.split("/")[0]
    deps = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        field_type = re.split(r"[\[<\s]", line, maxsplit=1)[0]
        base = field_type.split("<=")[0]
        if base in PRIMITIVES:  # constants are always of primitive types
            continue
        pkg, _, name = base.rpartition("/")
        deps.append(f"{pkg or package}/msg/{name}")
    return deps


@functools.cache
def message_definition(type_name: str) -> str:
    """Concatenated ``ros2msg`` definition of ``type_name`` with all its dependencies."""
    root = msg_text(type_name)
    parts, seen, queue = [root], {type_name}, _dependencies(type_name, root)
    while queue:
        dep = queue.pop(0)
        if dep in seen:
            continue
        seen.add(dep)
        text = msg_text(dep)
        pkg, _, name = dep.split("/")
        parts.append(f"{RULE}\nMSG: {pkg}/{name}\n{text}")
        queue.extend(_dependencies(dep, text))
    return "\n".join(parts)


@functools.cache
def type_hash(type_name: str) -> str:
    """The RIHS01 type-description hash of ``type_name`` (as in ``topic_type_hash``)."""
    data = json.loads(_interface_file(type_name, ".json").read_text())
    for entry in data["type_hashes"]:
        if entry["type_name"] == type_name:
            return entry["hash_string"]
    raise KeyError(f"{type_name}: no type hash in {_interface_file(type_name, '.json')}")
